"""The paper's normalisation: one scale factor per output and input, the single table the MPC and the metrics use.

Source: the paper's Table "Normalization parameters" (``tbl:mpc_scaling``, section "Tuning of MPC Parameters").
It gives the outputs ``[u, w, q, theta, v, p, r, phi]`` one value each and the 13 effectors ``[N1..N8, N9,
flap, aileron, elevator, rudder]`` a range each: rotors [0, 1600] RPM, pusher [0, 2000] RPM, control surfaces
[-30, 30] deg.  The paper's scale factors are MATLAB's MPC ``ScaleFactor``, which is the *span* of a variable
(its maximum minus its minimum; MATLAB's "Specify Scale Factors"), so an input's scale factor is the width of
its range: 1600 RPM, 2000 RPM and 60 deg (not the 30 deg of the surfaces' half range).  Units as the
controller's: ft/s, rad/s, rad.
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
#: The spans (maximum - minimum) of the table's input ranges.
INPUT_SCALE = np.r_[
    np.full(8, (1600.0 - 0.0) * RPM_TO_RAD_S),  # lift rotors N1..N8, [0, 1600] RPM
    (2000.0 - 0.0) * RPM_TO_RAD_S,              # pusher N9, [0, 2000] RPM
    np.full(4, math.radians(30.0 - (-30.0))),   # flap, aileron, elevator, rudder, [-30, 30] deg: 60 deg
]
