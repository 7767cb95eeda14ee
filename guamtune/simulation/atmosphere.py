"""U.S. Standard Atmosphere 1976 in U.S. customary units, from sea level to 84,852 m (278,386 ft).

The standard defines its seven layers in *geopotential* altitude.  The plant is flat-Earth with constant
gravity, where geopotential and geometric altitude coincide, so the plant passes its altitude straight in;
``geopotential_altitude_ft`` converts a true (geometric) altitude for comparison with the standard's
geometric tables.  Below sea level the first layer and above the top the last layer are extended.

``standard_atmosphere`` is plain Python (``math`` only) so that the numpy reference plant can call it;
``standard_atmosphere_nb`` is the same function compiled for the numba kernels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from guamtune.units import FT_M, G0_M_S2

# Defining constants of the standard (SI); its standard gravity, G0_M_S2, and the foot are guamtune.units'.
R_STAR_J_KMOL_K = 8.31432e3  # the standard's universal gas constant, J/(kmol K)
M0_KG_KMOL = 28.9644
R_AIR_J_KG_K = R_STAR_J_KMOL_K / M0_KG_KMOL
GAMMA = 1.4
EARTH_RADIUS_M = 6356766.0
T0_K = 288.15
P0_PA = 101325.0

# Exact unit conversions.
LBF_N = 4.4482216152605
SLUG_KG = LBF_N / FT_M  # 1 slug = 1 lbf s^2/ft
PSF_PA = LBF_N / FT_M**2
SLUG_FT3_KG_M3 = SLUG_KG / FT_M**3
RANKINE_PER_K = 1.8

#: Layer base geopotential altitudes (m) and temperature lapse rates (K/m).
LAYER_BASE_M = (0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0)
LAYER_LAPSE_K_M = (-0.0065, 0.0, 0.001, 0.0028, 0.0, -0.0028, -0.002)
TOP_M = 84852.0


def _layer_bases() -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Base temperature (K) and pressure (Pa) of every layer, integrating up from sea level."""
    t_b, p_b = [T0_K], [P0_PA]
    for i in range(len(LAYER_BASE_M) - 1):
        dh, lapse = LAYER_BASE_M[i + 1] - LAYER_BASE_M[i], LAYER_LAPSE_K_M[i]
        t_top = t_b[i] + lapse * dh
        if lapse == 0.0:
            p_top = p_b[i] * math.exp(-G0_M_S2 * dh / (R_AIR_J_KG_K * t_b[i]))
        else:
            p_top = p_b[i] * (t_b[i] / t_top) ** (G0_M_S2 / (R_AIR_J_KG_K * lapse))
        t_b.append(t_top)
        p_b.append(p_top)
    return tuple(t_b), tuple(p_b)


#: Layer base temperatures (K) and pressures (Pa), derived from the definitions above.
LAYER_T_BASE_K, LAYER_P_BASE_PA = _layer_bases()
_N_LAYERS = len(LAYER_BASE_M)


def standard_atmosphere(alt_ft: float) -> tuple[float, float, float, float]:
    """``(temperature_R, pressure_lbf_ft2, density_slug_ft3, speed_of_sound_ft_s)`` at geopotential ``alt_ft``."""
    h_m = alt_ft * FT_M
    i = 0
    while i < _N_LAYERS - 1 and h_m >= LAYER_BASE_M[i + 1]:
        i += 1
    dh, lapse, t_b = h_m - LAYER_BASE_M[i], LAYER_LAPSE_K_M[i], LAYER_T_BASE_K[i]
    t_k = t_b + lapse * dh
    if lapse == 0.0:
        p_pa = LAYER_P_BASE_PA[i] * math.exp(-G0_M_S2 * dh / (R_AIR_J_KG_K * t_b))
    else:
        p_pa = LAYER_P_BASE_PA[i] * (t_b / t_k) ** (G0_M_S2 / (R_AIR_J_KG_K * lapse))
    rho_kg_m3 = p_pa / (R_AIR_J_KG_K * t_k)
    a_m_s = math.sqrt(GAMMA * R_AIR_J_KG_K * t_k)
    return t_k * RANKINE_PER_K, p_pa / PSF_PA, rho_kg_m3 / SLUG_FT3_KG_M3, a_m_s / FT_M


#: ``standard_atmosphere`` compiled for the numba kernels.
standard_atmosphere_nb = njit(cache=True)(standard_atmosphere)


@dataclass(frozen=True)
class AtmosphereState:
    """Standard-atmosphere properties (floats for a scalar altitude, arrays for an array of altitudes)."""

    temperature_R: float | np.ndarray
    pressure_lbf_ft2: float | np.ndarray
    density_slug_ft3: float | np.ndarray
    speed_of_sound_ft_s: float | np.ndarray


def atmosphere(alt_ft: float | np.ndarray) -> AtmosphereState:
    """The standard atmosphere at geopotential altitude(s) ``alt_ft``."""
    if np.ndim(alt_ft) == 0:
        return AtmosphereState(*standard_atmosphere(float(alt_ft)))
    alt = np.asarray(alt_ft, dtype=float)
    table = np.array([standard_atmosphere_nb(h) for h in alt.ravel()]).reshape(alt.shape + (4,))
    return AtmosphereState(*(table[..., k] for k in range(4)))


def geopotential_altitude_ft(geometric_alt_ft: float | np.ndarray) -> float | np.ndarray:
    """Geopotential altitude of a geometric (true) altitude, with the standard's Earth radius."""
    r_ft = EARTH_RADIUS_M / FT_M
    return r_ft * geometric_alt_ft / (r_ft + geometric_alt_ft)
