"""U.S. Standard Atmosphere 1976 against the standard's tabulated values and hand-worked layer formulas."""

import math

import numpy as np
import pytest

from guamtune.simulation.atmosphere import (
    LAYER_BASE_M,
    atmosphere,
    geopotential_altitude_ft,
    standard_atmosphere,
    standard_atmosphere_nb,
)

KG_M3_PER_SLUG_FT3 = 515.3788184
PA_PER_PSF = 47.88025898


def test_sea_level_matches_guam_constants():
    t_r, p_psf, rho, a = standard_atmosphere(0.0)
    assert t_r == pytest.approx(518.67, abs=1e-9)
    assert p_psf == pytest.approx(2116.2166, abs=1e-4)
    assert round(rho, 7) == 0.0023769  # GUAM's rho_sea_level
    assert rho == pytest.approx(0.00237689, abs=5e-9)
    assert round(a, 2) == 1116.45  # GUAM's speed of sound


def test_troposphere_10000_ft_hand_worked():
    # Geopotential 10,000 ft = 3048 m: T = 288.15 - 0.0065*3048 K; p = p0 (T/T0)^(g0/(R L)) with the standard's
    # R = R*/M0 = 8314.32/28.9644 J/(kg K).
    t_k = 288.15 - 0.0065 * 3048.0
    p_pa = 101325.0 * (t_k / 288.15) ** (9.80665 / (8314.32 / 28.9644 * 0.0065))
    t_r, p_psf, rho, a = standard_atmosphere(10000.0)
    assert t_r == pytest.approx(483.0084, abs=1e-9)
    assert p_psf == pytest.approx(p_pa / PA_PER_PSF, rel=1e-8)
    assert p_psf == pytest.approx(1455.33, abs=0.01)
    assert rho == pytest.approx(0.00175528, rel=1e-5)
    assert a == pytest.approx(1077.39, abs=0.01)


def test_geometric_10000_ft_matches_the_standards_table():
    # The 1976 table at 10,000 ft geometric: 23.36 F, 1455.6 lbf/ft^2, 0.0017556 slug/ft^3, 1077.4 ft/s.
    t_r, p_psf, rho, a = standard_atmosphere(geopotential_altitude_ft(10000.0))
    assert t_r - 459.67 == pytest.approx(23.36, abs=0.01)
    assert p_psf == pytest.approx(1455.6, abs=0.1)
    assert rho == pytest.approx(0.0017556, abs=1e-7)
    assert a == pytest.approx(1077.4, abs=0.1)


def test_geometric_10_km_matches_the_standards_table():
    # The 1976 table at 10 km geometric: 223.252 K, 2.6500e4 Pa, 0.41351 kg/m^3.
    t_r, p_psf, rho, _ = standard_atmosphere(geopotential_altitude_ft(10000.0 / 0.3048))
    assert t_r / 1.8 == pytest.approx(223.252, abs=1e-3)
    assert p_psf * PA_PER_PSF == pytest.approx(26499.9, abs=1.0)
    assert rho * KG_M3_PER_SLUG_FT3 == pytest.approx(0.41351, abs=1e-5)


def test_tropopause_36089_ft():
    # 11 km geopotential: 216.65 K, 22632.06 Pa, 0.36392 kg/m^3, 295.07 m/s.
    t_r, p_psf, rho, a = standard_atmosphere(11000.0 / 0.3048)
    assert t_r == pytest.approx(389.97, abs=1e-9)
    assert p_psf * PA_PER_PSF == pytest.approx(22632.06, abs=0.01)
    assert p_psf == pytest.approx(472.68, abs=0.01)
    assert rho == pytest.approx(0.36392 / KG_M3_PER_SLUG_FT3, rel=2e-5)
    assert a == pytest.approx(968.08, abs=0.01)


def test_isothermal_layer_top_65617_ft():
    # 20 km geopotential: still 216.65 K, p = 22632.06 exp(-g0 9000 / (R 216.65)) = 5474.89 Pa.
    t_r, p_psf, rho, _ = standard_atmosphere(20000.0 / 0.3048)
    assert t_r == pytest.approx(389.97, abs=1e-6)
    assert p_psf * PA_PER_PSF == pytest.approx(5474.89, abs=0.01)
    assert rho * KG_M3_PER_SLUG_FT3 == pytest.approx(0.088035, rel=2e-5)


def test_upper_layers_base_pressures():
    # The standard's base pressures of the 32, 47, 51 and 71 km layers.
    for h_m, p_expected in ((32000.0, 868.0187), (47000.0, 110.9063), (51000.0, 66.93887), (71000.0, 3.956420)):
        p_pa = standard_atmosphere(h_m / 0.3048)[1] * PA_PER_PSF
        assert p_pa == pytest.approx(p_expected, rel=2e-6)


def test_continuous_across_layer_boundaries():
    for h_m in LAYER_BASE_M[1:]:
        below = np.array(standard_atmosphere((h_m - 1e-6) / 0.3048))
        above = np.array(standard_atmosphere((h_m + 1e-6) / 0.3048))
        np.testing.assert_allclose(below, above, rtol=1e-9)


@pytest.mark.parametrize("alt_ft", [500.0, 25000.0, 50000.0, 120000.0, 200000.0])
def test_hydrostatic_balance(alt_ft):
    """dp/dh = -rho g0, with h in geopotential feet (the standard's definition)."""
    h = 0.01
    dp = (standard_atmosphere(alt_ft + h)[1] - standard_atmosphere(alt_ft - h)[1]) / (2 * h)
    rho = standard_atmosphere(alt_ft)[2]
    assert dp == pytest.approx(-rho * 9.80665 / 0.3048, rel=1e-6)


def test_numba_version_is_the_same_function():
    for h in np.linspace(-2000.0, 280000.0, 397):
        assert standard_atmosphere_nb(h) == standard_atmosphere(h)


def test_array_api():
    alt = np.array([[0.0, 10000.0], [36089.0, 60000.0]])
    atm = atmosphere(alt)
    assert atm.density_slug_ft3.shape == (2, 2)
    assert atm.speed_of_sound_ft_s[0, 1] == standard_atmosphere(10000.0)[3]
    assert math.isclose(atmosphere(0.0).density_slug_ft3, standard_atmosphere(0.0)[2])
