"""The paper's normalisation (Table "Normalization parameters"): one scale factor per output and input.

Outputs ``[u, w, q, theta, v, p, r, phi]`` and the 13 effectors ``[N1..N8, N9, flap, aileron, elevator,
rudder]``, in SI-obvious units (ft/s, rad/s, rad).  A scale factor is the span of its variable, as in
MATLAB's MPC ``ScaleFactor``: rotors 0-1600 RPM, pusher 0-2000 RPM, surfaces -30..30 deg.
"""

from __future__ import annotations

import math

import numpy as np

RPM_TO_RAD_S = 2.0 * math.pi / 60.0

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
INPUT_SCALE = np.r_[
    np.full(8, 1600.0 * RPM_TO_RAD_S),  # lift rotors N1..N8, 0..1600 RPM
    2000.0 * RPM_TO_RAD_S,              # pusher N9, 0..2000 RPM
    np.full(4, math.radians(60.0)),     # flap, aileron, elevator, rudder, -30..30 deg
]
