"""Effector bounds the controllers respect: the paper's limits, and the polynomial models' 550 RPM floor."""

from __future__ import annotations

import math

import numpy as np

from guamtune.scaling import RPM_TO_RAD_S

ROTOR_MAX_RAD_S = 1600.0 * RPM_TO_RAD_S  # 167.6 rad/s (the paper's constraint: 168)
PUSHER_MAX_RAD_S = 2000.0 * RPM_TO_RAD_S  # 209.4 rad/s
SURFACE_MAX_RAD = math.radians(30.0)
#: While they turn, lift rotors stay at or above this: below it the hover and transition models have no valid branch.
ROTOR_FLOOR_RAD_S = 550.0 * RPM_TO_RAD_S


def effector_bounds(rotors_on: bool) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of the 13 commands; flap -30..0 deg, other surfaces +-30 deg."""
    lo = np.r_[np.full(8, ROTOR_FLOOR_RAD_S if rotors_on else 0.0), 0.0, -SURFACE_MAX_RAD, -SURFACE_MAX_RAD,
               -SURFACE_MAX_RAD, -SURFACE_MAX_RAD]
    hi = np.r_[np.full(8, ROTOR_MAX_RAD_S if rotors_on else 0.0), PUSHER_MAX_RAD_S, 0.0, SURFACE_MAX_RAD,
               SURFACE_MAX_RAD, SURFACE_MAX_RAD]
    return lo, hi
