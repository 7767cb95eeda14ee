"""The MPC's quadratic program against an independent LQ solution, its constraints, warm start and fallback."""

from __future__ import annotations

import numpy as np
import pytest

from guamtune.control.condensed import N_U, N_X, CondensedQP
from guamtune.control.mpc import MPCConfig
from guamtune.control.qp import SOLVERS, QPResult
from guamtune.trim.linearize import discretize


def small_lti(seed: int = 3):
    """A stable random LTI system of the MPC's size, well scaled in the paper's normalised units."""
    rng = np.random.default_rng(seed)
    sy, su = np.asarray(MPCConfig().output_scale), np.asarray(MPCConfig().input_scale)
    An = rng.normal(scale=0.3, size=(N_X, N_X)) - 1.0 * np.eye(N_X)
    Bn = rng.normal(scale=1.0, size=(N_X, N_U))
    return discretize(sy[:, None] * An / sy[None, :], sy[:, None] * Bn / su[None, :], 0.05)


def dp_first_move(Ad, Bd, qp: CondensedQP, cfg: MPCConfig, x0, u_prev):
    """Finite-horizon LQ by backward Riccati recursion on z = [x; u_prev], du the input for i < hc, 0 after."""
    qy = np.diag(np.asarray(cfg.output_weights) / np.asarray(cfg.output_scale) ** 2)
    qu = np.diag(cfg.input_weights() / np.asarray(cfg.input_scale) ** 2)
    qdu = np.diag(cfg.rate_weights() / np.asarray(cfg.input_scale) ** 2)
    F = np.block([[Ad, Bd], [np.zeros((N_U, N_X)), np.eye(N_U)]])
    G = np.vstack([Bd, np.eye(N_U)])
    S = np.block([[qy, np.zeros((N_X, N_U))], [np.zeros((N_U, N_X)), qu]])
    P = np.zeros((N_X + N_U, N_X + N_U))
    K0 = None
    for i in reversed(range(cfg.hp)):
        W = S + P
        if i < cfg.hc:
            K = np.linalg.solve(G.T @ W @ G + qdu, G.T @ W @ F)
            P = F.T @ W @ F - F.T @ W @ G @ K
            K0 = K
        else:
            P = F.T @ W @ F
    return -K0 @ np.r_[x0, u_prev]


@pytest.mark.parametrize("hp,hc", [(50, 10), (12, 3)])
def test_unconstrained_first_move_equals_finite_horizon_lq(hp, hc):
    cfg = MPCConfig(hp=hp, hc=hc)
    qp = CondensedQP(cfg)
    Ad, Bd = small_lti()
    rng = np.random.default_rng(0)
    x0 = rng.normal(size=N_X) * np.asarray(cfg.output_scale) * 0.05
    u_prev = rng.normal(size=N_U) * np.asarray(cfg.input_scale) * 0.02
    m = qp.model(Ad, Bd)
    q = qp.linear_term(m, qp.free_response(m, x0, u_prev, np.zeros(N_X)), u_prev)
    du = -np.linalg.solve(m["H"], q)
    np.testing.assert_allclose(du[:N_U], dp_first_move(Ad, Bd, qp, cfg, x0, u_prev), rtol=1e-5, atol=1e-9)


def _solver(cfg, warm=True, max_iter=4000, eps=1e-8, kind="osqp"):
    n = cfg.hc * N_U
    pattern = np.ones((n + 2 * cfg.hp, n), dtype=bool)
    pattern[:n] = CondensedQP(cfg).lower_tri != 0
    return SOLVERS[kind](n, pattern, max_iter, eps, warm_start=warm)


def _constraints(qp, m, cfg, u_prev, lo, hi, att_base, lim):
    A = np.vstack([qp.lower_tri, qp.attitude_rows(m)])
    l = np.r_[np.tile(lo - u_prev, cfg.hc), -lim - att_base]
    u = np.r_[np.tile(hi - u_prev, cfg.hc), lim - att_base]
    return A, l, u


@pytest.mark.parametrize("kind", sorted(SOLVERS))
def test_solver_without_active_constraints_matches_the_unconstrained_optimum(kind):
    cfg = MPCConfig(hp=20, hc=5)
    qp = CondensedQP(cfg)
    Ad, Bd = small_lti()
    x0 = 0.01 * np.asarray(cfg.output_scale)
    u_prev = np.zeros(N_U)
    m = qp.model(Ad, Bd)
    q = qp.linear_term(m, qp.free_response(m, x0, u_prev, np.zeros(N_X)), u_prev)
    A, l, u = _constraints(qp, m, cfg, u_prev, np.full(N_U, -1e6), np.full(N_U, 1e6), np.zeros(2 * cfg.hp), 1e6)
    s = _solver(cfg, kind=kind)
    s.update_matrices(m["H"], A)
    res = s.solve(q, l, u, None)
    assert res.solved
    x = res.x
    exact = -np.linalg.solve(m["H"], q)
    np.testing.assert_allclose(x[:N_U], exact[:N_U], rtol=1e-3, atol=1e-6 * np.abs(exact).max())


@pytest.mark.parametrize("kind", sorted(SOLVERS))
def test_active_constraints_are_never_violated(kind):
    """Bounds set inside the unconstrained optimum's range: the solution meets them, some of them exactly."""
    cfg = MPCConfig(hp=30, hc=6)
    qp = CondensedQP(cfg)
    Ad, Bd = small_lti()
    x0 = 0.05 * np.asarray(cfg.output_scale)
    u_prev = np.zeros(N_U)
    m = qp.model(Ad, Bd)
    free = qp.free_response(m, x0, u_prev, np.zeros(N_X))
    base = qp.attitudes(free)
    q = qp.linear_term(m, free, u_prev)
    best = -np.linalg.solve(m["H"], q)
    att_best = base + qp.attitude_rows(m) @ best
    lim = max(0.7 * np.abs(att_best).max(), 1.05 * np.abs(base).reshape(2, cfg.hp)[:, :2].max())
    umax = 0.7 * np.abs(qp.lower_tri @ best).reshape(cfg.hc, N_U).max(axis=0)
    A, l, u = _constraints(qp, m, cfg, u_prev, -umax, umax, base, lim)
    assert np.any((A @ best < l - 1e-9) | (A @ best > u + 1e-9))  # the unconstrained optimum violates them
    s = _solver(cfg, kind=kind)
    s.update_matrices(m["H"], A)
    res = s.solve(q, l, u, None)
    assert res.solved
    ax = A @ res.x
    tol = 1e-6 * np.maximum(1.0, np.abs(u))
    assert np.all(ax >= l - tol) and np.all(ax <= u + tol)
    assert np.sum(np.isclose(ax, l, rtol=1e-4) | np.isclose(ax, u, rtol=1e-4)) >= 3  # some bounds are active


def _drifting_sequence(warm: bool, kind: str = "osqp") -> float:
    cfg = MPCConfig()
    qp = CondensedQP(cfg)
    Ad, Bd = small_lti()
    m = qp.model(Ad, Bd)
    lo, hi = np.full(N_U, -0.3), np.full(N_U, 0.3)
    s = _solver(cfg, kind=kind, warm=warm, eps=1e-3)
    iters = []
    plan = np.zeros(cfg.hc * N_U)
    u_prev = np.zeros(N_U)
    for k in range(40):
        x0 = 0.05 * np.asarray(cfg.output_scale) * np.sin(0.05 * k + np.arange(N_X))
        free = qp.free_response(m, x0, u_prev, np.zeros(N_X))
        A, l, u = _constraints(qp, m, cfg, u_prev, lo, hi, qp.attitudes(free), 0.5)
        if k == 0:
            s.update_matrices(m["H"], A)
        res = s.solve(qp.linear_term(m, free, u_prev), l, u, np.r_[plan[N_U:], np.zeros(N_U)])
        iters.append(res.iterations)
        plan = res.x
    return float(np.mean(iters[1:]))


@pytest.mark.parametrize("kind", sorted(SOLVERS))
def test_warm_start_lowers_iterations(kind):
    cold, warm = _drifting_sequence(False, kind), _drifting_sequence(True, kind)
    assert warm < cold, (warm, cold)


@pytest.mark.parametrize("kind", sorted(SOLVERS))
def test_matrices_updated_in_place_give_the_new_problems_solution(kind):
    """A solver set up on one model and updated to another solves the other, as a fresh solver does."""
    cfg = MPCConfig(hp=20, hc=5)
    qp = CondensedQP(cfg)
    Ad, Bd = small_lti()
    u_prev = np.zeros(N_U)
    x0 = 0.05 * np.asarray(cfg.output_scale)
    lo, hi = np.full(N_U, -0.2), np.full(N_U, 0.2)
    problems = []
    for scale in (1.0, 0.6):
        m = qp.model(Ad, scale * Bd)
        free = qp.free_response(m, x0, u_prev, np.zeros(N_X))
        A, l, u = _constraints(qp, m, cfg, u_prev, lo, hi, qp.attitudes(free), 0.5)
        problems.append((m["H"], A, qp.linear_term(m, free, u_prev), l, u))
    reused = _solver(cfg, kind=kind, eps=1e-7)
    reused.update_matrices(*problems[0][:2])
    reused.solve(*problems[0][2:], None)
    reused.update_matrices(*problems[1][:2])
    reused_res = reused.solve(*problems[1][2:], None)
    fresh = _solver(cfg, kind=kind, eps=1e-7)
    fresh.update_matrices(*problems[1][:2])
    fresh_res = fresh.solve(*problems[1][2:], None)
    first = _solver(cfg, kind=kind, eps=1e-7)
    first.update_matrices(*problems[0][:2])
    x_first = first.solve(*problems[0][2:], None).x
    assert reused_res.solved and fresh_res.solved
    x_reused, x_fresh = reused_res.x, fresh_res.x
    np.testing.assert_allclose(x_reused, x_fresh, atol=1e-4 * np.abs(x_fresh).max())
    assert np.abs(x_first - x_fresh).max() > 1e-2 * np.abs(x_fresh).max()  # the two problems differ


class _FailingSolver:
    """A solver that never succeeds (the failure is forced, not hoped for)."""

    def __init__(self, inner):
        self.inner = inner

    def update_matrices(self, H, A):
        self.inner.update_matrices(H, A)

    def solve(self, q, lo, hi, warm):
        return QPResult(None, False, 0, "forced failure")


@pytest.fixture(scope="module")
def hover(polynomial_vehicle):
    """A two-point LPV model near hover, the plant trimmed in hover at 50 ft, and a hover reference (a class)."""
    from guamtune.control.outer_loop import ReferencePoint
    from guamtune.simulation.plant import Plant
    from guamtune.trim import trim
    from guamtune.trim.lpv import LPVGrid, build_lpv

    lpv = build_lpv(polynomial_vehicle, LPVGrid(u_fps=(0.0, 5.0), w_fps=(0.0,), altitude_ft=(0.0,)))

    class Hover:
        def sample(self, t):
            return ReferencePoint(np.array([0.0, 0.0, -50.0]), np.zeros(3), 0.0, 0.0)

        def preview(self, t, n):
            return np.zeros((n, 3)), np.zeros(n), np.zeros(n)

    plant = Plant(polynomial_vehicle)
    r = trim(polynomial_vehicle, 0.0, plant=plant)
    x0 = plant.initial_state(position_ned_ft=(0, 0, -50), euler_rad=(r.phi_rad, r.theta_rad, 0.0), effectors13=r.effectors)
    return lpv, plant, x0, Hover


def test_forced_solver_failure_falls_back_to_the_shifted_plan(hover):
    from guamtune.control.mpc import MPCController
    from guamtune.simulation.simulate import simulate

    lpv, plant, x0, Hover = hover
    ctrl = MPCController(lpv, MPCConfig(), Hover())
    ctrl.solver = _FailingSolver(ctrl.solver)
    res = simulate(plant, ctrl, x0, 1.0)
    assert ctrl.statistics.fallbacks == len(ctrl.statistics.iterations) == 20
    assert ctrl.stats()["fallbacks"] == ctrl.stats()["solves"] == 20
    assert not res.diverged
    # the plan was empty, so the shifted plan holds the first commands: the effectors never move
    np.testing.assert_allclose(res.commands[-1], res.commands[0], atol=1e-12)


def test_declared_fault_refreshes_the_model_when_it_begins(hover):
    from guamtune.control.mpc import EffectorFaultModel, MPCController
    from guamtune.simulation.simulate import simulate

    lpv, plant, x0, Hover = hover
    n7 = 6  # N7 in the 13-command order
    ctrl = MPCController(lpv, MPCConfig(fault_knowledge="declared"), Hover(),
                         faults=(EffectorFaultModel(index=n7, scale=0.5, start_time_s=0.52),))
    step_times, refreshed_at = [], []
    update, update_model = ctrl.update, ctrl._update_model

    def timed_update(t_s, measurement):
        step_times.append(t_s)
        return update(t_s, measurement)

    def spy(u, w, faults, altitude_ft):
        refreshed_at.append((step_times[-1], len(faults)))
        update_model(u, w, faults, altitude_ft)

    ctrl.update, ctrl._update_model = timed_update, spy
    simulate(plant, ctrl, x0, 0.5)
    nominal_column = ctrl._Bd[:, n7].copy()
    simulate(plant, ctrl, x0, 0.6)  # a fresh flight with the same controller: steps at 0.0 .. 0.55 s
    assert any(abs(t - 0.55) < 1e-9 and n == 1 for t, n in refreshed_at)  # the first step after the fault began
    np.testing.assert_allclose(ctrl._Bd[:, n7], 0.5 * nominal_column, rtol=1e-9, atol=1e-12)


def test_declared_fault_ends_at_its_stop_time(hover):
    from guamtune.control.mpc import EffectorFaultModel, MPCController
    from guamtune.simulation.simulate import simulate

    lpv, plant, x0, Hover = hover
    n7 = 6
    fault = EffectorFaultModel(index=n7, scale=0.5, start_time_s=0.22, stop_time_s=0.42)
    ctrl = MPCController(lpv, MPCConfig(fault_knowledge="declared"), Hover(), faults=(fault,))
    simulate(plant, ctrl, x0, 0.2)
    nominal_column = ctrl._Bd[:, n7].copy()
    # (the model is refreshed where the flight is then: the same column to 1e-3)
    simulate(plant, ctrl, x0, 0.3)  # steps up to 0.25 s: reconfigured
    np.testing.assert_allclose(ctrl._Bd[:, n7], 0.5 * nominal_column, rtol=1e-3, atol=1e-8)
    simulate(plant, ctrl, x0, 0.5)  # steps up to 0.45 s: the fault has ended
    np.testing.assert_allclose(ctrl._Bd[:, n7], nominal_column, rtol=1e-3, atol=1e-8)


def test_told_nothing_the_mpc_keeps_its_nominal_model_through_a_declared_fault(hover):
    from guamtune.control.mpc import EffectorFaultModel, MPCController
    from guamtune.simulation.simulate import simulate

    lpv, plant, x0, Hover = hover
    n7 = 6
    faults = (EffectorFaultModel(index=n7, scale=0.5, start_time_s=0.22),)
    columns = {}
    for mode in ("declared", "none"):
        ctrl = MPCController(lpv, MPCConfig(fault_knowledge=mode), Hover(), faults=faults)
        simulate(plant, ctrl, x0, 0.2)
        before = ctrl._Bd[:, n7].copy()
        simulate(plant, ctrl, x0, 0.3)  # steps up to 0.25 s: after the fault's start
        columns[mode] = ctrl._Bd[:, n7] / before
    np.testing.assert_allclose(columns["declared"], 0.5, rtol=1e-3)
    np.testing.assert_allclose(columns["none"], 1.0, rtol=1e-3)


def test_the_measured_mpc_sees_a_rotor_turn_at_half_its_command(hover, blended_vehicle):
    """The plant's N7 turns at half its command from 0.3 s (nothing is declared): the rotor monitor sees it and the
    model's N7 column is scaled to within the monitor's tolerance of 0.5; before, and on a nominal plant, it is
    exactly the nominal model."""
    from guamtune.control.knowledge import RotorMonitor
    from guamtune.control.mpc import MPCController
    from guamtune.simulation.effectors import Fault
    from guamtune.simulation.plant import Plant, PlantOptions
    from guamtune.simulation.simulate import simulate

    lpv, plant, x0, Hover = hover
    n7 = 6
    nominal = MPCController(lpv, MPCConfig(), Hover())
    simulate(plant, nominal, x0, 1.5)
    assert nominal._model_faults == [] and nominal.monitor.faulted() == {}
    faulted_plant = Plant(blended_vehicle, PlantOptions(faults=(Fault("N7", "scale", start_time_s=0.3, factor=0.5),)))
    ctrl = MPCController(lpv, MPCConfig(), Hover())
    simulate(faulted_plant, ctrl, x0, 0.3)
    np.testing.assert_array_equal(ctrl._Bd, nominal._Bd)  # before the fault: the nominal model (the same hover)
    simulate(faulted_plant, ctrl, x0, 1.5)
    [seen] = ctrl._model_faults
    assert seen.index == n7 and 0.5 <= seen.scale <= 0.5 + RotorMonitor.TOLERANCE
    np.testing.assert_allclose(ctrl._Bd[:, n7], seen.scale * nominal._Bd[:, n7], rtol=1e-6, atol=1e-12)
    assert ctrl.monitor.effectiveness[n7] == pytest.approx(0.5, abs=0.01)
