"""The vehicle's envelope, defined once: effector ranges, command limits, the rotor floor and stop, scale factors.

Effector ranges are GUAM's (``setupActuators.m``, ``setupEngines.m``): lift rotors 0..1600 RPM, pusher
0..2000 RPM, control surfaces -30..30 deg; they are the defaults of ``ActuatorConfig`` (a vehicle's data may
give its own).  The controllers' command limits are the paper's: those ranges with the flap deflecting down only
(-30..0 deg), and the lift rotors within the range the rotor regime gives at the airspeed
(``guamtune.vehicle.regime``: at or above ``ROTOR_FLOOR_RPM`` at low speed, where the polynomial hover and
transition models need it, fading to 0 and stopped when wing-borne).

The normalisation is the paper's Table "Normalization parameters" (``tbl:mpc_scaling``, section "Tuning of
MPC Parameters"): the outputs ``[u, w, q, theta, v, p, r, phi]`` one value each, the 13 effectors ``[N1..N8, N9,
flap, aileron, elevator, rudder]`` a range each.  Its scale factors are MATLAB's MPC ``ScaleFactor``, the *span*
of a variable (maximum minus minimum; MATLAB's "Specify Scale Factors"), so an input's scale factor is the width
of its range: 1600 RPM, 2000 RPM and 60 deg (not the 30 deg of the surfaces' half range).  Units as the
controllers': ft/s, rad/s, rad.  The MPC, the RSLQR design, the linearisation steps and the effort metrics use
this one table.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING

import numpy as np

from guamtune.units import RPM_TO_RAD_S

if TYPE_CHECKING:
    from guamtune.vehicle.config import ActuatorConfig

#: GUAM's effector ranges.
ROTOR_SPEED_RANGE_RPM = (0.0, 1600.0)
PUSHER_SPEED_RANGE_RPM = (0.0, 2000.0)
SURFACE_RANGE_DEG = (-30.0, 30.0)

ROTOR_SPEED_RANGE_RAD_S = (ROTOR_SPEED_RANGE_RPM[0] * RPM_TO_RAD_S, ROTOR_SPEED_RANGE_RPM[1] * RPM_TO_RAD_S)
PUSHER_SPEED_RANGE_RAD_S = (PUSHER_SPEED_RANGE_RPM[0] * RPM_TO_RAD_S, PUSHER_SPEED_RANGE_RPM[1] * RPM_TO_RAD_S)
ROTOR_MAX_RAD_S = ROTOR_SPEED_RANGE_RAD_S[1]  # 167.6 rad/s (the paper's constraint: 168)
PUSHER_MAX_RAD_S = PUSHER_SPEED_RANGE_RAD_S[1]  # 209.4 rad/s
SURFACE_MAX_RAD = math.radians(SURFACE_RANGE_DEG[1])
#: The paper's flap command deflects down only: -30..0 deg.
FLAP_MAX_RAD = 0.0
#: Below 49 kt the hover and transition models have no valid branch with a lift rotor slower than this.
ROTOR_FLOOR_RPM = 550.0
ROTOR_FLOOR_RAD_S = ROTOR_FLOOR_RPM * RPM_TO_RAD_S
#: The hover and transition models' lowest air-relative u, GUAM's edge -5 * 1.02 kt: flying backwards through the
#: air beyond it NASA's model has no answer (unless the optional ``vehicle.rearward_hold_kt`` extends it).
HOVER_MIN_U_KT = -5 * 1.02
#: The largest hold ``vehicle.rearward_hold_kt`` may state: down to 20 kt rearward the buildup model's forces at
#: the hover trim change from their -5.1 kt values by under 10% of the weight (the hold's error; tests/test_model_domain.py).
MAX_REARWARD_HOLD_KT = 20.0


def effector_bounds(rotor_range_rad_s: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """The controllers' lower and upper bounds of the 13 commands: the lift rotors within ``rotor_range_rad_s``
    (the regime's, ``RotorRegime.rotor_bounds_rad_s``), flap -30..0 deg, other surfaces +-30 deg.

    Read-only arrays, built once per distinct range (the controllers ask every step; the range mostly repeats)."""
    r_lo, r_hi = rotor_range_rad_s
    return _effector_bounds(float(r_lo), float(r_hi))


@functools.lru_cache(maxsize=64)
def _effector_bounds(r_lo: float, r_hi: float) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = _BOUNDS_LO.copy(), _BOUNDS_HI.copy()
    lo[:8], hi[:8] = r_lo, min(r_hi, ROTOR_MAX_RAD_S)
    lo.flags.writeable = hi.flags.writeable = False
    return lo, hi


#: The bounds of the 13 commands but the lift rotors' (filled in by ``effector_bounds``).
_BOUNDS_LO = np.array([0.0] * 8 + [0.0, -SURFACE_MAX_RAD, -SURFACE_MAX_RAD, -SURFACE_MAX_RAD, -SURFACE_MAX_RAD])
_BOUNDS_HI = np.array([0.0] * 8 + [PUSHER_MAX_RAD_S, FLAP_MAX_RAD, SURFACE_MAX_RAD, SURFACE_MAX_RAD, SURFACE_MAX_RAD])


def command_limits(actuators: ActuatorConfig) -> np.ndarray:
    """(13, 2) limits of the commands a flight is checked against: the vehicle's effector ranges, the flap
    -30..0 deg."""
    lim = np.empty((13, 2))
    lim[0:8] = actuators.rotor_speed_limit_rad_s
    lim[8:9] = actuators.pusher_speed_limit_rad_s
    lim[9:13] = actuators.surface_limit_rad
    lim[9, 1] = FLAP_MAX_RAD
    return lim


OUTPUT_NAMES = ("u", "w", "q", "theta", "v", "p", "r", "phi")
OUTPUT_SCALE = np.array([
    200.0,                 # u, ft/s
    20.0,                  # w, ft/s
    math.radians(30.0),    # q, 30 deg/s
    math.radians(90.0),    # theta, 90 deg
    20.0,                  # v, ft/s
    math.radians(100.0),   # p, 100 deg/s
    math.radians(30.0),    # r, 30 deg/s
    math.radians(90.0),    # phi, 90 deg
])
#: The spans (maximum - minimum) of the table's input ranges.
INPUT_SCALE = np.r_[
    np.full(8, (ROTOR_SPEED_RANGE_RPM[1] - ROTOR_SPEED_RANGE_RPM[0]) * RPM_TO_RAD_S),  # lift rotors N1..N8: 1600 RPM
    (PUSHER_SPEED_RANGE_RPM[1] - PUSHER_SPEED_RANGE_RPM[0]) * RPM_TO_RAD_S,              # pusher N9: 2000 RPM
    np.full(4, math.radians(SURFACE_RANGE_DEG[1] - SURFACE_RANGE_DEG[0])),              # surfaces: 60 deg
]
