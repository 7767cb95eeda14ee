"""Unit conversions and standard gravity, defined once; every module imports them from here.

guamtune computes in ft, s, slug, rad: US customary units as GUAM.  This module imports nothing from
guamtune, so that any layer may use it.
"""

from __future__ import annotations

import math

#: Exact: the international foot, in metres.
FT_M = 0.3048
#: Standard gravity (exact, m/s^2) and in ft/s^2.
G0_M_S2 = 9.80665
G_FT_S2 = G0_M_S2 / FT_M
#: One knot in ft/s (1852/3600/0.3048), to the digits GUAM and MODEL.md use.
KNOT_FT_S = 1.68780985710119
#: Rotor speed: revolutions per minute to rad/s, and back.
RPM_TO_RAD_S = 2.0 * math.pi / 60.0
RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)
#: Degrees to radians.
DEG = math.pi / 180.0
