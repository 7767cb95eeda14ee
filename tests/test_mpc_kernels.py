"""The MPC's compiled kernels (issue 17) against the numpy execution they replace and their own pure-Python run."""

from __future__ import annotations

import math
import types

import numpy as np
import pytest

from guamtune._jit import python_reference
from guamtune.control import mpc_kernels
from guamtune.control.condensed import N_U, N_X, CondensedQP
from guamtune.control.mpc import MPCConfig, MPCController
from guamtune.control.outer_loop import OuterLoopGains
from guamtune.control.qp import DAQPSolver, OSQPSolver
from guamtune.trim.linearize import discretize


def small_lti(seed: int = 3):
    """A stable random LTI system of the MPC's size, well scaled in the paper's normalised units."""
    rng = np.random.default_rng(seed)
    sy, su = np.asarray(MPCConfig().output_scale), np.asarray(MPCConfig().input_scale)
    An = rng.normal(scale=0.3, size=(N_X, N_X)) - 1.0 * np.eye(N_X)
    Bn = rng.normal(scale=1.0, size=(N_X, N_U))
    Ad, Bd = discretize(sy[:, None] * An / sy[None, :], sy[:, None] * Bn / su[None, :], 0.05)
    return np.ascontiguousarray(Ad), np.ascontiguousarray(Bd)


def test_vector_norm_is_cpythons_hypot_bit_for_bit():
    rng = np.random.default_rng(0)
    values = rng.normal(size=(3000, 3)) * 10.0 ** rng.integers(-8, 9, size=(3000, 3))
    values[:10, 1] = 0.0
    for a, b, c in values:
        assert mpc_kernels.vector_norm((a, b)) == math.hypot(a, b)
        assert mpc_kernels.vector_norm((a, b, c)) == math.hypot(a, b, c)
    assert mpc_kernels.vector_norm((0.0, -0.0)) == 0.0 and mpc_kernels.vector_norm((3.0, -4.0)) == 5.0
    assert mpc_kernels.vector_norm((1e-310, 1e-310)) == math.hypot(1e-310, 1e-310)  # subnormal


def _condensed(kernels, cfg, Ad, Bd, qy0, qu, qdu):
    hp, hc = cfg.hp, cfg.hc
    n = hc * N_U
    out = [np.empty((hp * N_X, N_X)), np.empty((hp * N_X, N_U)), np.empty((hp * N_X, N_X)), np.empty((hp * N_X, n)),
           np.empty((n, n)), np.empty((2 * hp, n))]
    kernels.condense(Ad, Bd, qy0, qu, qdu, CondensedQP(cfg).counts, hp, hc, *out)
    return out


@pytest.mark.parametrize("hp,hc", [(50, 10), (12, 3)])
def test_condensing_equals_the_numpy_condensing(hp, hc):
    """The block-Toeplitz sums give numpy's prediction matrices and Hessian (to rounding), with regime weights."""
    cfg = MPCConfig(hp=hp, hc=hc, k_flap=3.0, input_weights_wing_borne=(None, None, 90.0, 2.0, None))
    Ad, Bd = small_lti()
    shares = (0.7, 0.4)
    qp = CondensedQP(cfg)
    factors = cfg.output_weight_factors(shares)
    qp.set_regime(factors, shares)
    ref = qp.model(Ad, Bd)
    su = np.asarray(cfg.input_scale)
    qu, qdu = cfg.input_weights(shares) / su**2, cfg.rate_weights(shares) / su**2
    assert not np.allclose(qu, cfg.input_weights() / su**2)  # the regime weights count
    phi, psi, lam, m, h, att = _condensed(mpc_kernels, cfg, Ad, Bd, qp.qy0 * factors, qu, qdu)
    for name, got in (("Phi", phi), ("Psi", psi), ("Lam", lam), ("M", m)):
        np.testing.assert_allclose(got, ref[name], rtol=1e-12, atol=1e-14 * np.abs(ref[name]).max(), err_msg=name)
    np.testing.assert_allclose(h, ref["H"], rtol=0.0, atol=1e-12 * np.abs(ref["H"]).max())
    assert np.array_equal(h, h.T)
    np.testing.assert_array_equal(att, qp.attitude_rows({"M": m}))
    pure = _condensed(python_reference(mpc_kernels), cfg, Ad, Bd, qp.qy0 * factors, qu, qdu)
    for got, want in zip(pure, (phi, psi, lam, m, h, att)):
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-15 * np.abs(want).max())


def test_block_cumsum_is_the_input_rows_product():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(4 * N_U, 4 * N_U))
    rows = np.kron(np.tril(np.ones((4, 4))), np.eye(N_U))
    out = np.empty_like(a)
    mpc_kernels.block_cumsum(a, N_U, out)
    np.testing.assert_allclose(out, rows @ a, rtol=1e-14, atol=1e-14)


def test_daqp_least_distance_form_solves_as_osqp():
    """DAQP given the reduced problem (H = I, A R^-1; the input rows as cumulative sums or as a product) finds
    OSQP's solution of a constrained MPC QP."""
    cfg = MPCConfig()
    Ad, Bd = small_lti(5)
    qp = CondensedQP(cfg)
    m = qp.model(Ad, Bd)
    n = cfg.hc * N_U
    A = np.vstack([qp.lower_tri, qp.attitude_rows(m)])
    rng = np.random.default_rng(2)
    x0 = rng.normal(size=N_X) * np.asarray(cfg.output_scale) * 0.3
    u_prev = np.full(N_U, 0.5)
    q = qp.linear_term(m, qp.free_response(m, x0, u_prev, np.zeros(N_X)), u_prev)
    lo = np.r_[np.tile(np.full(N_U, -0.02), cfg.hc), np.full(2 * cfg.hp, -0.05)]
    hi = -lo
    pattern = A != 0
    osqp = OSQPSolver(n, np.ones_like(pattern), 20000, 1e-10)
    osqp.update_matrices(m["H"], A)
    want = osqp.solve(q, lo, hi, None)
    assert want.solved
    active = (np.abs(A @ want.x - hi) < 1e-6) | (np.abs(A @ want.x - lo) < 1e-6)
    assert active.sum() >= 5  # a constrained solution
    solutions = []
    for block in (N_U, 0):
        daqp = DAQPSolver(n, pattern, 5000, 1e-4, cumulative_block=block)
        daqp.update_matrices(m["H"], A)
        res = daqp.solve(q, lo, hi, None)
        assert res.solved
        solutions.append(res.x)
        np.testing.assert_allclose(res.x, want.x, rtol=0.0, atol=1e-6 * np.abs(want.x).max())
    np.testing.assert_allclose(solutions[0], solutions[1], rtol=0.0, atol=1e-9 * np.abs(solutions[1]).max())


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
    x0 = plant.initial_state(position_ned_ft=(0, 0, -50), euler_rad=(r.phi_rad, r.theta_rad, 0.0),
                             effectors13=r.effectors)
    return lpv, plant, x0, Hover


class _Climb:
    """A sampled reference (the flight's kind: arrays on the controller's grid): hover, then a climbing turn."""

    def __init__(self, duration_s: float, ts: float = 0.05):
        self.ts = ts
        t = np.arange(int(duration_s / ts) + 2) * ts
        speed = np.minimum(t, 4.0)  # ft/s
        self.psi_dot = np.where(t > 0.5, 0.05, 0.0)
        self.psi = np.cumsum(self.psi_dot) * ts
        self.vel = np.c_[speed * np.cos(self.psi), speed * np.sin(self.psi), -0.5 * np.minimum(t, 1.0)]
        self.pos = np.array([0.0, 0.0, -50.0]) + np.cumsum(self.vel, axis=0) * ts

    def sample(self, t_s):
        from guamtune.control.outer_loop import ReferencePoint

        k = min(int(round(t_s / self.ts)), len(self.psi) - 1)
        return ReferencePoint(self.pos[k], self.vel[k], float(self.psi[k]), float(self.psi_dot[k]))

    def preview(self, t_s, n):
        k = int(round(t_s / self.ts))
        idx = np.minimum(np.arange(k + 1, k + 1 + n), len(self.psi) - 1)
        return self.vel[idx], self.psi[idx], self.psi_dot[idx]


class _Generic(_Climb):
    """The same reference behind the bare protocol (``sample``, ``preview``): the compiled controller's other path."""

    def __init__(self, duration_s: float):
        inner = _Climb(duration_s)
        self.sample, self.preview = inner.sample, inner.preview


CLIMB_CONFIG = MPCConfig(outer_loop=OuterLoopGains(ki=0.2))  # the outer loop's integral too


def _fly(lpv, plant, x0, reference, compiled, kernels=None, config=CLIMB_CONFIG, duration_s=1.5, faults=()):
    import guamtune.control.mpc as mpc
    from guamtune.simulation.simulate import simulate

    saved = mpc.kernels
    if kernels is not None:
        mpc.kernels = kernels
    try:
        ctrl = MPCController(lpv, config, reference, faults=faults, compiled=compiled)
        return simulate(plant, ctrl, x0, duration_s), ctrl
    finally:
        mpc.kernels = saved


def test_compiled_controller_flies_as_the_numpy_one(hover):
    """A climbing turn from hover (outer loop with its integral, references, refreshes, the monitor): the compiled
    execution's commands are the numpy one's to rounding, with a sampled and a generic reference, and the kernels'
    pure-Python run is the compiled one's."""
    lpv, plant, x0, _ = hover
    ref_run, ref_ctrl = _fly(lpv, plant, x0, _Climb(1.5), compiled=False)
    assert ref_ctrl.statistics.model_updates >= 2
    turned = np.abs(ref_run.commands - ref_run.commands[0]).max(axis=0)
    assert turned[:9].max() > 1.0  # the commands move (rad/s)
    scale = np.abs(ref_run.commands).max(axis=0) + 1e-3
    for reference in (_Climb(1.5), _Generic(1.5)):
        run, ctrl = _fly(lpv, plant, x0, reference, compiled=True)
        np.testing.assert_allclose(run.commands / scale, ref_run.commands / scale, rtol=0.0, atol=1e-9)
        np.testing.assert_allclose(ctrl.position_integral, ref_ctrl.position_integral, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(ctrl.d, ref_ctrl.d, rtol=1e-6, atol=1e-12)
        assert ctrl.statistics.model_updates == ref_ctrl.statistics.model_updates
        assert ctrl.regime.stopped == ref_ctrl.regime.stopped
    pure = types.SimpleNamespace(**{**vars(mpc_kernels), **vars(python_reference(mpc_kernels))})
    run_pure, _ = _fly(lpv, plant, x0, _Climb(0.3), compiled=True, kernels=pure, duration_s=0.3)
    run_jit, _ = _fly(lpv, plant, x0, _Climb(0.3), compiled=True, duration_s=0.3)
    np.testing.assert_allclose(run_pure.commands / scale, run_jit.commands / scale, rtol=0.0, atol=1e-10)


@pytest.mark.parametrize("knowledge", ["measured", "declared", "estimated"])
def test_compiled_controller_sees_a_failing_rotor_as_the_numpy_one(hover, blended_vehicle, knowledge):
    """N7 turns at half its command from 0.3 s: the compiled controller knows it (the sensors' monitor compiled, the
    declared fault, the estimator in Python) when the numpy one does, with the same reconfigured model."""
    from guamtune.control.mpc import EffectorFaultModel
    from guamtune.simulation.effectors import Fault
    from guamtune.simulation.plant import Plant, PlantOptions

    lpv, _, x0, Hover = hover
    plant = Plant(blended_vehicle, PlantOptions(faults=(Fault("N7", "scale", start_time_s=0.3, factor=0.5),)))
    declared = (EffectorFaultModel(index=6, scale=0.5, start_time_s=0.3),)
    runs = [_fly(lpv, plant, x0, Hover(), compiled=c, config=MPCConfig(fault_knowledge=knowledge), faults=declared)
            for c in (False, True)]
    (ref_run, ref_ctrl), (run, ctrl) = runs
    assert [(f.index, f.scale) for f in ctrl._model_faults] == \
        [(f.index, pytest.approx(f.scale, rel=1e-9)) for f in ref_ctrl._model_faults]
    if knowledge != "estimated":  # (the estimator needs longer than 1.5 s to isolate it)
        assert [f.index for f in ctrl._model_faults] == [6]
    if ctrl.monitor is not None:
        np.testing.assert_allclose(ctrl.monitor.effectiveness, ref_ctrl.monitor.effectiveness, rtol=1e-9)
    np.testing.assert_allclose(ctrl._Bd, ref_ctrl._Bd, rtol=1e-9, atol=1e-14)
    scale = np.abs(ref_run.commands).max(axis=0) + 1e-3
    np.testing.assert_allclose(run.commands / scale, ref_run.commands / scale, rtol=0.0, atol=1e-9)


class _CountingModel:
    """A DAQP model that counts its solves."""

    def __init__(self, model):
        self.__dict__.update(model=model, solves=0)

    def solve(self):
        self.__dict__["solves"] += 1
        return self.model.solve()

    def __getattr__(self, name):
        return getattr(self.model, name)

    def __setattr__(self, name, value):
        setattr(self.model, name, value)


def test_daqp_shortcut_is_daqps_own_answer():
    """A sequence of warm-started MPC problems, constrained and not: with and without the shortcut (the
    unconstrained optimum returned when it is feasible from an empty working set) the same solutions, bit for bit,
    and the same iteration counts; the shortcut is taken."""
    cfg = MPCConfig()
    Ad, Bd = small_lti(7)
    qp = CondensedQP(cfg)
    m = qp.model(Ad, Bd)
    A = np.vstack([qp.lower_tri, qp.attitude_rows(m)])
    n = cfg.hc * N_U
    rng = np.random.default_rng(4)
    solvers = [DAQPSolver(n, A != 0, 5000, 1e-4, cumulative_block=N_U) for _ in range(2)]
    solvers[1].shortcut = False
    for s in solvers:
        s.update_matrices(m["H"], A)
    solvers[0].model = counting = _CountingModel(solvers[0].model)
    results = []
    lo = np.r_[np.tile(np.full(N_U, -10.0), cfg.hc), np.full(2 * cfg.hp, -0.3)]
    for k in range(40):
        x0 = rng.normal(size=N_X) * np.asarray(cfg.output_scale) * (0.1 if k % 5 == 4 else 0.01)
        u_prev = rng.normal(size=N_U) * 0.01
        q = qp.linear_term(m, qp.free_response(m, x0, u_prev, np.zeros(N_X)), u_prev)
        results.append([s.solve(q, lo, -lo, None) for s in solvers])
    for fast, slow in results:
        assert fast.solved and slow.solved and fast.iterations == slow.iterations
        np.testing.assert_array_equal(fast.x, slow.x)
    assert 5 <= counting.solves < 35  # DAQP called for the constrained ones (and the first) only
    assert max(slow.iterations for _, slow in results) > 1
