"""Closed-loop flight scenarios (YAML, strictly validated) and their reference trajectories."""

from guamtune.scenario.designs import AllRegime, CruiseClimbingTurn, HoverToCruise
from guamtune.scenario.profile import Profile, Ramps, profile_trajectory
from guamtune.scenario.scenario import (
    AbortLimits,
    InitialCondition,
    Scenario,
    Turbulence,
    VehicleSpec,
    Wind,
    designed_scenario,
    load_scenario,
)
from guamtune.scenario.trajectory import (
    HEADING_MIN_SPEED_FT_S,
    ReferenceState,
    Trajectory,
    bezier_trajectory,
    curve_trajectory,
    series_trajectory,
    waypoint_trajectory,
)

__all__ = [
    "AllRegime",
    "CruiseClimbingTurn",
    "HoverToCruise",
    "Profile",
    "Ramps",
    "profile_trajectory",
    "AbortLimits",
    "InitialCondition",
    "Scenario",
    "Turbulence",
    "VehicleSpec",
    "Wind",
    "designed_scenario",
    "load_scenario",
    "HEADING_MIN_SPEED_FT_S",
    "ReferenceState",
    "Trajectory",
    "bezier_trajectory",
    "curve_trajectory",
    "series_trajectory",
    "waypoint_trajectory",
]
