"""Linear models against the nonlinear vehicle, and the LPV model's interpolation and cache."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from guamtune.simulation.plant import Plant
from guamtune.trim import trim
from guamtune.trim.linearize import INPUT_SCALE, STATE_SCALE, discretize, linearize, state_derivative8
from guamtune.trim.lpv import MODEL_MODULES, LPVGrid, LPVModel, build_lpv, load_or_build_lpv, lpv_key

UPPER = np.r_[np.full(8, INPUT_SCALE[0]), INPUT_SCALE[8], 0.0, np.full(3, np.radians(30.0))]


@pytest.fixture(scope="module")
def plant(polynomial_vehicle):
    return Plant(polynomial_vehicle)


def step_errors(plant, r, model, k, frac=0.01, T=1.0):
    """Worst relative error, over the outputs that respond, of the linear prediction of an effector step."""
    du = np.zeros(13)
    du[k] = frac * INPUT_SCALE[k] * (-1.0 if k == 9 else 1.0)
    if r.effectors[k] + du[k] > UPPER[k]:
        du[k] = -du[k]
    ts = np.linspace(0.0, T, 101)
    x0 = r.state8
    nl = solve_ivp(lambda t, x: state_derivative8(plant, x, r.effectors + du, r.rho_slug_ft3, r.a_fps), (0, T), x0,
                   t_eval=ts, rtol=1e-10, atol=1e-12, method="DOP853").y.T - x0
    lin = solve_ivp(lambda t, x: model.A @ x + model.B @ du, (0, T), np.zeros(8), t_eval=ts, rtol=1e-10, atol=1e-12).y.T
    peak = np.abs(nl).max(axis=0)
    responding = peak / STATE_SCALE >= 0.05 * np.max(peak / STATE_SCALE)
    return float(np.max(np.abs(lin - nl).max(axis=0)[responding] / peak[responding]))


def effectors_with_authority(r):
    """Stopped rotors and a pusher at rest have no first-order authority (thrust ~ speed^2)."""
    return [k for k in range(13) if not ((k < 8 and not r.rotors_on) or (k == 8 and r.effectors[8] == 0.0))]


@pytest.mark.parametrize("u_fps", [0.0, 60.0, 100.0, 160.0])
def test_linear_model_predicts_small_effector_steps(polynomial_vehicle, plant, u_fps):
    r = trim(polynomial_vehicle, u_fps, plant=plant)
    model = linearize(plant, r)
    errors = {k: step_errors(plant, r, model, k) for k in effectors_with_authority(r)}
    assert max(errors.values()) <= 0.10, errors


@pytest.mark.parametrize("u_fps", [60.0, 160.0])
def test_central_differences_agree_with_richardson(polynomial_vehicle, plant, u_fps):
    r = trim(polynomial_vehicle, u_fps, plant=plant)
    a, b = linearize(plant, r), linearize(plant, r, "richardson")
    assert np.max(np.abs(a.A - b.A) / (np.abs(b.A).max(axis=1, keepdims=True) + 1e-12)) < 1e-5
    assert np.max(np.abs(a.B - b.B) / (np.abs(b.B).max(axis=1, keepdims=True) + 1e-12)) < 1e-5


def test_kinematic_rows_are_exact(polynomial_vehicle, plant):
    """theta' = q cos(phi) - r sin(phi) and phi' = p + ...: in level flight, dtheta'/dq = 1 and dphi'/dp = 1."""
    model = linearize(plant, trim(polynomial_vehicle, 100.0, plant=plant))
    assert model.A[3, 2] == pytest.approx(np.cos(model.x_trim[7]), abs=1e-8)
    assert model.A[7, 5] == pytest.approx(1.0, abs=1e-8)


def test_discretisation_matches_integration():
    A = np.array([[-1.0, 2.0], [0.0, -3.0]])
    B = np.array([[0.0], [1.0]])
    Ad, Bd = discretize(A, B, 0.05)
    sol = solve_ivp(lambda t, x: A @ x + B[:, 0], (0, 0.05), [1.0, -1.0], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(Ad @ [1.0, -1.0] + Bd[:, 0], sol.y[:, -1], rtol=1e-9)


@pytest.fixture(scope="module")
def small_lpv(polynomial_vehicle, tmp_path_factory):
    grid = LPVGrid(u_fps=(50.0, 60.0, 70.0, 80.0), w_fps=(0.0, 11.7), altitude_ft=(0.0,))  # the default grid's spacing
    folder = tmp_path_factory.mktemp("lpv")
    model, path, cached = load_or_build_lpv(polynomial_vehicle, grid, cache_dir=folder)
    return model, path, cached, folder, grid


def test_lpv_cache_hits_and_key_changes(polynomial_vehicle, small_lpv):
    model, path, cached, folder, grid = small_lpv
    assert not cached and path.is_file()
    again, path2, cached2 = load_or_build_lpv(polynomial_vehicle, grid, cache_dir=folder)
    assert cached2 and path2 == path
    np.testing.assert_array_equal(again.B, model.B)
    other = LPVGrid(u_fps=(50.0, 60.0, 70.0, 80.0), w_fps=(0.0, 11.0), altitude_ft=(0.0,))
    from dataclasses import replace

    from guamtune.trim.equilibrium import TrimSchedule

    assert lpv_key(polynomial_vehicle, other, TrimSchedule(), "central") != model.key
    assert lpv_key(polynomial_vehicle, replace(grid, altitude_ft=(0.0, 5000.0)), TrimSchedule(), "central") != model.key
    assert lpv_key(polynomial_vehicle, grid, TrimSchedule(), "richardson") != model.key


def test_lpv_key_follows_the_trim_cost_and_the_code_of_the_model():
    """The key hashes the modules (the trim module, not the ``trim`` function its package rebinds the name to)."""
    from dataclasses import replace

    from guamtune.trim.lpv import model_sources
    from guamtune.trim.equilibrium import TrimSchedule
    from guamtune.vehicle.buildup import BuildupVehicle

    vehicle, grid, schedule = BuildupVehicle(), LPVGrid(), TrimSchedule()
    sources = model_sources()
    key = lpv_key(vehicle, grid, schedule, "central")
    assert lpv_key(vehicle, grid, schedule, "central", sources) == key
    cost = "return float(np.sum(self.weight * d * d) + self.w_spread * np.sum(spread * spread))"
    assert sources["guamtune.trim.equilibrium"].count(cost) == 1  # the trim cost, a method outside ``trim()``
    changed = dict(sources, **{"guamtune.trim.equilibrium": sources["guamtune.trim.equilibrium"].replace(cost, cost.replace("d * d", "abs(d)"))})
    assert lpv_key(vehicle, grid, schedule, "central", changed) != key
    for name in set(MODEL_MODULES) - {"guamtune.trim.equilibrium"}:
        assert lpv_key(vehicle, grid, schedule, "central", dict(sources, **{name: sources[name] + "#"})) != key
    assert lpv_key(vehicle, grid, replace(schedule, w_spread=11.0), "central") != key
    # the plant's kernels, the envelope (scale factors, rotor floor and stop) and the units make the model too
    assert {"guamtune.simulation.plant_kernels", "guamtune.vehicle.envelope", "guamtune.units"} <= set(MODEL_MODULES)


def _random_lpv(grid: LPVGrid, seed: int = 0) -> LPVModel:
    rng = np.random.default_rng(seed)
    shape = grid.shape
    arrays = {k: rng.normal(size=shape + tail) for k, tail in
              (("A", (8, 8)), ("B", (8, 13)), ("C", (8, 8)), ("D", (8, 13)), ("x_trim", (8,)), ("u_trim", (13,)))}
    return LPVModel(grid=grid, residual=np.zeros(shape), success=np.ones(shape, bool), key="random", **arrays)


@pytest.mark.parametrize("grid", [LPVGrid(), LPVGrid(turn_rate_rps=(-0.1, 0.0, 0.2), altitude_ft=(0.0, 2000.0, 5000.0))],
                         ids=["default", "turning"])
def test_schedule_weights_interpolate_multilinearly_and_clamp_at_the_edges(grid):
    """``LPVModel.weights`` against scipy's multilinear interpolation of the point clipped into the grid, at random
    points inside and outside it, for every array of the model; grid points exactly."""
    from scipy.interpolate import RegularGridInterpolator

    model = _random_lpv(grid)
    axes = (grid.u_fps, grid.w_fps, grid.turn_rate_rps, grid.altitude_ft)
    live = [i for i, ax in enumerate(axes) if len(ax) > 1]
    rng = np.random.default_rng(1)
    lo, hi = np.array([-10.0, -10.0, -0.3, -500.0]), np.array([230.0, 15.0, 0.3, 7000.0])
    for p in rng.uniform(lo, hi, size=(200, 4)):
        wts = model.weights(*p)
        assert sum(wts.weights) == pytest.approx(1.0, abs=1e-14) and min(wts.weights) > 0.0
        clipped = [min(max(v, ax[0]), ax[-1]) for v, ax in zip(p, axes)]
        for name in ("A", "B", "C", "D", "x_trim", "u_trim"):
            arr = getattr(model, name)
            flat = arr[tuple(slice(None) if i in live else 0 for i in range(4))]
            oracle = RegularGridInterpolator([axes[i] for i in live], flat)([clipped[i] for i in live])[0]
            np.testing.assert_allclose(wts.interpolate(arr), oracle, rtol=0.0, atol=1e-12)
        at = model.at(*p)
        np.testing.assert_array_equal(at.B, wts.interpolate(model.B))
    for idx in [(0, 0, 0, 0), (7, 2, 0, 1), (len(grid.u_fps) - 1, 4, len(grid.turn_rate_rps) - 1, 0)]:
        wts = model.weights(*(ax[i] for ax, i in zip(axes, idx)))
        assert wts.indices == (idx,) and wts.weights == (1.0,)
        np.testing.assert_array_equal(wts.interpolate(model.A), model.A[idx])


def test_lpv_reproduces_grid_points_and_interpolates(small_lpv):
    model, *_ = small_lpv
    at60 = model.at(60.0, 0.0)
    np.testing.assert_array_equal(at60.A, model.A[1, 0, 0, 0])
    mid = model.at(65.0, 5.85)
    expected = 0.25 * (model.A[1, 0, 0, 0] + model.A[2, 0, 0, 0] + model.A[1, 1, 0, 0] + model.A[2, 1, 0, 0])
    np.testing.assert_allclose(mid.A, expected, rtol=1e-12, atol=1e-15)
    assert model.success.all() and model.residual.max() < 1e-6


def significant_effectors(r, model):
    """Effectors whose 1% step moves some normalised state at least 1% as fast as the strongest one does."""
    ks = effectors_with_authority(r)
    rate = {k: np.max(np.abs(model.B[:, k] * 0.01 * INPUT_SCALE[k] / STATE_SCALE)) for k in ks}
    top = max(rate.values())
    return [k for k in ks if rate[k] >= 0.01 * top]


@pytest.mark.parametrize("point", [(7.5, 0.0), (82.5, 0.0), (107.5, -1.875), (187.5, 8.775)])
def test_mid_cell_interpolated_model_predicts_steps(polynomial_vehicle, plant, point):
    """Where a fresh linearisation predicts within 10%, the model interpolated from the default grid's
    spacing (5 ft/s; w at -7.5, -3.75, 0, 5.85, 11.7) predicts within 20%.

    Not in cells that straddle an edge of the polynomial model, where its derivatives jump: e.g. at
    (107.5, 2.925) the body w of the corners crosses the transition model's 10 kt clip, Z_w goes from
    -0.51 to about 0 and no interpolation can follow (``test_interpolation_across_a_model_edge``).
    """
    from guamtune.trim.lpv import default_airspeeds

    u, w = point
    speeds = [s for s in default_airspeeds() if abs(s - u) <= 2.5]
    ws = [x for x in LPVGrid().w_fps if abs(x - w) <= 2.93]
    assert len(speeds) == 2 and len(ws) == (1 if w in LPVGrid().w_fps else 2)
    model = build_lpv(polynomial_vehicle, LPVGrid(u_fps=tuple(speeds), w_fps=tuple(ws), altitude_ft=(0.0,)))
    r = trim(polynomial_vehicle, u, w, plant=plant)
    fresh = linearize(plant, r)
    interp = model.at(u, w)
    checked = 0
    for k in significant_effectors(r, fresh):
        if step_errors(plant, r, fresh, k) <= 0.10:
            assert step_errors(plant, r, interp, k) <= 0.20, k
            checked += 1
    assert checked >= (8 if r.rotors_on else 4)


def test_interpolation_across_a_model_edge(polynomial_vehicle, plant):
    """The documented exception: Z_w of the corners of this cell differs because body w crosses 10 kt."""
    zw = [linearize(plant, trim(polynomial_vehicle, 110.0, w, plant=plant)).A[1, 1] for w in (0.0, 5.85)]
    assert zw[0] < -0.3 and abs(zw[1]) < 0.5 * abs(zw[0])
