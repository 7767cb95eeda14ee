"""The weather model: MIL-F-8785C Dryden parameters, the turbulence stream's statistics and reproducibility,
1-cosine gusts and the wind field."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from guamtune.errors import GuamtuneInputError
from guamtune.simulation.weather import (
    MIN_AIRSPEED_FPS,
    DiscreteGust,
    DrydenSpec,
    TurbulenceGenerator,
    WindField,
)

DT_S = 0.005
SPAN_FT = 47.5  # the Lift+Cruise (lift_cruise.json "span", GUAM's SimIn.Model.b)
KT = 1852.0 / 0.3048 / 3600.0  # ft/s per knot, from the definitions


# ------------------------------------------------------------------------------------------------ the spec tables


def test_low_altitude_formulas_by_hand_at_100_ft():
    # h = 100 ft: 0.177 + 0.000823 * 100 = 0.2593; ln 0.2593 = -1.349770.
    # L_u = L_v = 100 / 0.2593^1.2 = 100 / exp(-1.619724) = 100 / 0.197953 = 505.17 ft; L_w = h = 100 ft.
    # light: sigma_w = 0.1 * 15 kt = 1.5 kt = 2.5317 ft/s; sigma_u = sigma_v = 2.5317 / 0.2593^0.4
    #   = 2.5317 / exp(-0.539908) = 2.5317 / 0.582802 = 4.3440 ft/s.
    lengths, sigmas = DrydenSpec("light").parameters(100.0)
    np.testing.assert_allclose(lengths, [505.17, 505.17, 100.0], rtol=2e-5)
    np.testing.assert_allclose(sigmas, [4.3440, 4.3440, 2.5317], rtol=2e-5)
    _, severe = DrydenSpec("severe").parameters(100.0)  # W20 = 45 kt: three times light
    np.testing.assert_allclose(severe, 3.0 * sigmas, rtol=1e-12)


def test_altitude_bands_floor_and_interpolation():
    # Below the spec's 10 ft the formulas are held at 10 ft (L_w = 10 ft).
    np.testing.assert_array_equal(DrydenSpec().parameters(2.0)[0], DrydenSpec().parameters(10.0)[0])
    assert DrydenSpec().parameters(2.0)[0][2] == 10.0
    # At 1,000 ft the low-altitude formulas give L = 1,000 ft and sigma_u = sigma_w = 0.1 W20 (30 kt: moderate).
    lengths, sigmas = DrydenSpec("moderate").parameters(1000.0)
    np.testing.assert_allclose(lengths, 1000.0, rtol=1e-12)
    np.testing.assert_allclose(sigmas, 3.0 * KT, rtol=1e-9)
    # At 2,000 ft: L = 1,750 ft; sigma from fig. 7 between 1,750 ft (6.9) and 3,750 ft (7.4), light (1e-2):
    # 6.9 + 0.5 * 250 / 2000 = 6.9625; severe (1e-5): 17.6 + 5.4 * 0.125 = 18.275.
    lengths, sigmas = DrydenSpec("light").parameters(2000.0)
    np.testing.assert_allclose(lengths, 1750.0)
    np.testing.assert_allclose(sigmas, 6.9625, rtol=1e-12)
    np.testing.assert_allclose(DrydenSpec("severe").parameters(2000.0)[1], 18.275, rtol=1e-12)
    # Moderate (1e-3) at 5,000 ft: 10.6 - 0.5 * 1250 / 3750 = 10.4333.
    np.testing.assert_allclose(DrydenSpec("moderate").parameters(5000.0)[1], 10.6 - 0.5 / 3.0, rtol=1e-12)
    # 1,500 ft: halfway between 1,000 ft (L 1,000, sigma 1.5 kt) and 2,000 ft (L 1,750, sigma 6.9625).
    lengths, sigmas = DrydenSpec("light").parameters(1500.0)
    np.testing.assert_allclose(lengths, 1375.0, rtol=1e-12)
    np.testing.assert_allclose(sigmas, 0.5 * (1.5 * KT + 6.9625), rtol=1e-9)


def test_unknown_specification_or_intensity_is_rejected():
    with pytest.raises(GuamtuneInputError, match="specification 'mil-hdbk-1797' is not one of mil-f-8785c"):
        DrydenSpec("light", "mil-hdbk-1797")
    with pytest.raises(GuamtuneInputError, match="intensity 'extreme'"):
        DrydenSpec("extreme")
    with pytest.raises(GuamtuneInputError, match="span_ft must be finite and > 0"):
        TurbulenceGenerator(DrydenSpec(), 1, DT_S, 0.0)


# ------------------------------------------------------------------------------------------------ the stream


def spectrum_variance(density) -> float:
    """The variance of a one-sided spectrum in rad/s (the spec's convention)."""
    return quad(density, 0.0, np.inf, limit=400)[0]


def phi_vw(w: float, v: float, length: float, sigma: float) -> float:
    """The spec's v and w spectra (MIL-F-8785C, Dryden), one-sided in rad/s at airspeed v."""
    x = length * w / v
    return sigma**2 * length / (math.pi * v) * (1.0 + 3.0 * x * x) / (1.0 + x * x) ** 2


def test_stationary_std_is_the_specs():
    """The discrete filters' stationary law against the spec's variances (the integrals of its spectra)."""
    v, h = 100.0, 500.0
    lengths, sigmas = DrydenSpec("light").parameters(h)
    gen = TurbulenceGenerator(DrydenSpec("light"), 3, DT_S, SPAN_FT)
    lin, ang = gen.stationary_std(v, h)
    np.testing.assert_allclose(lin, sigmas, rtol=1e-6)  # ZOH: (V dt / L)^2 / 12 ~ 1e-7 here
    l_w, s_w, b = lengths[2], sigmas[2], SPAN_FT

    var_p = spectrum_variance(lambda w: s_w**2 / (v * l_w) * 0.8 * (math.pi * l_w / (4.0 * b)) ** (1.0 / 3.0)
                              / (1.0 + (4.0 * b * w / (math.pi * v)) ** 2))
    # closed form: 0.8 sigma_w^2 (pi L_w / 4b)^(1/3) pi^2 / (8 b L_w)
    assert var_p == pytest.approx(0.8 * s_w**2 * (math.pi * l_w / (4 * b)) ** (1 / 3) * math.pi**2 / (8 * b * l_w))
    var_q = spectrum_variance(lambda w: (w / v) ** 2 / (1.0 + (4.0 * b * w / (math.pi * v)) ** 2)
                              * phi_vw(w, v, l_w, s_w))
    var_r = spectrum_variance(lambda w: (w / v) ** 2 / (1.0 + (3.0 * b * w / (math.pi * v)) ** 2)
                              * phi_vw(w, v, lengths[1], sigmas[1]))
    np.testing.assert_allclose(ang, np.sqrt([var_p, var_q, var_r]), rtol=1e-4)


def autocovariance_sd(rho: np.ndarray, lag: int, n: int) -> float:
    """Bartlett: the standard deviation (in units of sigma^2) of the sample autocovariance at ``lag`` of a
    zero-mean Gaussian record of n samples whose autocorrelation at lags 0, 1, ... is ``rho``."""
    def at(k: np.ndarray) -> np.ndarray:
        k = np.abs(k)
        return np.where(k < len(rho), rho[np.minimum(k, len(rho) - 1)], 0.0)

    i = np.arange(-len(rho) + 1, len(rho))
    return math.sqrt(np.sum(at(i) ** 2 + at(i + lag) * at(i - lag)) / n)


def test_long_record_variances_and_autocorrelations_match_the_spec():
    """4e6 steps (20,000 s) at V = 100 ft/s, h = 500 ft, in 8 calls: L_u = 944.7 ft (correlation time 9.4 s),
    L_w = 500 ft (5 s).  Each sample autocovariance is within 4 of its Bartlett standard deviations of the spec's
    (at lag 0: u 3.1 % of sigma^2, v 2.4 %, w 1.8 %, p 0.8 %).  The angular gusts' covariances with the linear
    ones they come from (q with w, r with v) have the spec's sign and size: the cross-spectra
    ``Re(H_q / H_w) Phi_w`` integrated, within 5 % (over seeds they scatter by about 1 %)."""
    v, h, n_calls, n_call = 100.0, 500.0, 8, 500_000
    (l_u, l_v, l_w), sigmas = DrydenSpec("light").parameters(h)
    a_p = math.pi * v / (4.0 * SPAN_FT)
    gen = TurbulenceGenerator(DrydenSpec("light"), 1, DT_S, SPAN_FT)
    lags_s = np.array([0.0, 2.0, 5.0, 10.0, 20.0])
    lags = np.rint(lags_s / DT_S).astype(int)
    sums, pairs, cross = np.zeros((len(lags), 4)), np.zeros(len(lags)), np.zeros(2)
    for _ in range(n_calls):
        lin, ang = gen.advance(n_call, v, h)
        x = np.column_stack([lin, ang[:, 0]])
        cross += [ang[:, 1] @ lin[:, 2], ang[:, 2] @ lin[:, 1]]
        for k, lag in enumerate(lags):
            sums[k] += np.einsum("ij,ij->j", x[: n_call - lag], x[lag:])
            pairs[k] += n_call - lag
    measured = sums / pairs[:, None]
    n = n_calls * n_call
    tau = np.arange(0, 60_000) * DT_S  # 300 s: past every correlation
    rho = {  # the spec's autocorrelations
        "u": np.exp(-v * tau / l_u),
        "v": (1.0 - v * tau / (2.0 * l_v)) * np.exp(-v * tau / l_v),
        "w": (1.0 - v * tau / (2.0 * l_w)) * np.exp(-v * tau / l_w),
        "p": np.exp(-a_p * tau),
    }
    variances = np.append(sigmas**2, gen.stationary_std(v, h)[1][0] ** 2)
    for j, name in enumerate("uvwp"):
        for k, lag in enumerate(lags):
            expected = variances[j] * rho[name][lag]
            tol = 4.0 * autocovariance_sd(rho[name], int(lag), n) * variances[j]
            assert abs(measured[k, j] - expected) < tol, (name, lags_s[k], measured[k, j], expected, tol)
    # w's autocorrelation crosses zero at V tau = 2 L_w (10 s): the second-order form, not an exponential.
    assert abs(measured[3, 2]) < 4.0 * autocovariance_sd(rho["w"], int(lags[3]), n) * variances[2]

    t_q, t_r = 4.0 * SPAN_FT / (math.pi * v), 3.0 * SPAN_FT / (math.pi * v)
    qw = spectrum_variance(lambda w: w * w * t_q / v / (1.0 + (w * t_q) ** 2) * phi_vw(w, v, l_w, sigmas[2]))
    rv = -spectrum_variance(lambda w: w * w * t_r / v / (1.0 + (w * t_r) ** 2) * phi_vw(w, v, l_v, sigmas[1]))
    np.testing.assert_allclose(cross / n, [qw, rv], rtol=0.05)


def test_chunking_does_not_change_the_stream():
    def stream(chunks: int) -> np.ndarray:
        gen = TurbulenceGenerator(DrydenSpec("moderate"), 5, DT_S, SPAN_FT)
        rows = [np.hstack(gen.advance(1000 // chunks, 80.0, 300.0)) for _ in range(chunks)]
        return np.vstack(rows)

    whole = stream(1)
    assert whole.shape == (1000, 6) and np.all(np.std(whole, axis=0) > 0.0)
    for chunks in (10, 50):
        np.testing.assert_allclose(stream(chunks), whole, rtol=0.0, atol=1e-12)


def test_seeds_reset_and_the_hover_floor():
    def first(seed: int, v: float = 60.0) -> np.ndarray:
        return np.hstack(TurbulenceGenerator(DrydenSpec(), seed, DT_S, SPAN_FT).advance(1000, v, 200.0))

    np.testing.assert_array_equal(first(1), first(1))
    assert np.max(np.abs(first(1) - first(2))[:, :3]) > 0.5  # ft/s: a different stream
    gen = TurbulenceGenerator(DrydenSpec(), 1, DT_S, SPAN_FT)
    gen.advance(300, 60.0, 200.0)
    gen.reset()
    np.testing.assert_array_equal(np.hstack(gen.advance(1000, 60.0, 200.0)), first(1))
    # At hover the filters run at the floor airspeed.
    np.testing.assert_array_equal(first(4, 0.0), first(4, MIN_AIRSPEED_FPS))
    assert not np.array_equal(first(4, 0.0), first(4, 2.0 * MIN_AIRSPEED_FPS))


def test_filters_follow_the_airspeed_of_each_call():
    """The states carry over and the noise stays aligned; only the filters change with V."""
    a = TurbulenceGenerator(DrydenSpec(), 9, DT_S, SPAN_FT)
    b = TurbulenceGenerator(DrydenSpec(), 9, DT_S, SPAN_FT)
    np.testing.assert_array_equal(a.advance(100, 100.0, 400.0)[0], b.advance(100, 100.0, 400.0)[0])
    fast, slow = a.advance(200, 100.0, 400.0)[0], b.advance(200, 20.0, 400.0)[0]
    assert fast[0, 0] == slow[0, 0]  # row 0 is the carried-over state
    assert not np.array_equal(fast, slow)


# ------------------------------------------------------------------------------------------------ gusts, wind


def test_one_minus_cosine_gust():
    gust = DiscreteGust(start_time_s=2.0, duration_s=4.0, amplitude_ned_ft_s=(0.0, 10.0, -6.0))
    t = np.array([0.0, 1.999, 2.0, 3.0, 4.0, 5.0, 6.0, 6.001, 9.0])
    wind = gust.ned_at(t)
    np.testing.assert_allclose(wind[:, 0], 0.0)
    # 5 (1 - cos(2 pi (t - 2) / 4)): 0 outside and at the ends, 5 at a quarter, the amplitude at mid-duration.
    np.testing.assert_allclose(wind[:, 1], [0.0, 0.0, 0.0, 5.0, 10.0, 5.0, 0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(wind[:, 2], -0.6 * wind[:, 1], atol=1e-12)
    with pytest.raises(GuamtuneInputError, match="duration_s must be finite and > 0"):
        DiscreteGust(1.0, 0.0, (1.0, 0.0, 0.0))


def test_wind_field_sums_steady_wind_and_gusts():
    gusts = (DiscreteGust(0.0, 2.0, (4.0, 0.0, 0.0)), DiscreteGust(1.0, 2.0, (0.0, 0.0, 2.0)))
    field = WindField((3.0, -1.0, 0.0), gusts)
    np.testing.assert_allclose(field.ned_at([1.0, 2.0, 5.0]), [[7.0, -1.0, 0.0], [3.0, -1.0, 2.0], [3.0, -1.0, 0.0]],
                               atol=1e-12)
    np.testing.assert_allclose(WindField().ned_at(np.zeros(4)), np.zeros((4, 3)))
