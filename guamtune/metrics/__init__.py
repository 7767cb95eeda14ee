"""Metrics of closed-loop runs: tracking, path deviation, damping, effort, comfort, coupling, constraints, energy."""

from guamtune.metrics.log import FlightLog, dcm_from_euler, specific_force_from_velocity
from guamtune.metrics.metrics import (
    ATTITUDE_LIMIT_DEG,
    LIFT_ROTOR_POWER_K,
    PUSHER_POWER_K,
    command_limits,
    compute_metrics,
    path_distance,
)
from guamtune.metrics.labels import METRIC_LABELS, metric_label
from guamtune.metrics.path import PathDistance

__all__ = [
    "FlightLog",
    "dcm_from_euler",
    "specific_force_from_velocity",
    "ATTITUDE_LIMIT_DEG",
    "LIFT_ROTOR_POWER_K",
    "PUSHER_POWER_K",
    "command_limits",
    "compute_metrics",
    "path_distance",
    "PathDistance",
    "METRIC_LABELS",
    "metric_label",
]
