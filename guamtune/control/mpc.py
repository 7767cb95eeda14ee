"""Adaptive LPV model predictive control (the paper's section "Adaptive Model Predictive Control Framework").

At each control step the controller takes the LPV model at the current scheduling parameter (heading-frame
velocity), discretised at ``Ts``, and solves

    min over du(k..k+Hc-1)   sum_{i=1..Hp} sum_j w^y_j ((y_j(k+i) - r_j(k+i)) / s^y_j)^2
                           + sum_{i=0..Hp-1} sum_j w^u_j ((u_j(k+i) - u*_j) / s^u_j)^2
                           + sum_{i=0..Hc-1} sum_j w^du_j (du_j(k+i) / s^u_j)^2
    s.t.  x(k+1) = A_d(p) x(k) + B_d(p) u(k) + d,   y = x,   |theta|, |phi| <= 30 deg,
          -30 <= flap <= 0 deg, |aileron, elevator, rudder| <= 30 deg, 0 <= N1..N8 <= 168 rad/s, 0 <= N9 <= 209 rad/s

with ``du = 0`` after the control horizon, ``s`` the paper's scale factors, ``u*`` the trim effectors and
``d`` a filtered estimate of the one-step model error (the usual output-disturbance model that makes MPC
offset-free).  Weights from the paper's named gains: ``w^y = [w_u, w_w, w_q, w_theta, w_v, w_p, w_r, w_phi]``;
``w^u = k_r`` for the nine propulsors and ``k_a`` for the four surfaces; ``w^du = k_rr`` for the propulsors and
``k_ra`` for the surfaces; ``k_x``, ``k_p`` are the outer loop's gains (``ki``, an integral gain on the
position error, is this project's extension, 0 by default).  While the lift rotors turn they are
held at or above the polynomial models' 550 RPM floor, as in trim.

The QP is condensed (130 variables, 230 constraints at the defaults).  Two solvers, both set up once and
updated in place: DAQP (dense active set, in a persistent workspace; the default, being the faster in
``bench/``) and OSQP.  Their vectors (and the trim the model deviates from) change every step, their matrices
only when the scheduling parameter has moved by more than ``model_update_fps`` (or by a tenth of that over
``model_update_max_steps`` steps) and when a declared fault begins, which spares the factorisations on most
steps.  Every solve is warm-started: DAQP from the previous active set, OSQP from the previous plan, shifted.
A failed or inaccurate solve falls back to that shifted plan and is counted.  A declared fault reconfigures the
controller: a loss of authority scales its effector's column of ``B`` and maps its bounds and trim to command
space; a stuck effector is removed.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
import scipy.sparse as sp

from guamtune.control.outer_loop import OUTER_LOOP_PARAMETERS, OuterLoopGains, Reference, outer_loop, \
    outer_loop_values
from guamtune.control.tracking import lpv_state, turn_reference_states
from guamtune.scenario._yaml import Document, KeySpec, Section
from guamtune.trim.linearize import discretize
from guamtune.trim.lpv import LPVModel
from guamtune.units import G_FT_S2
from guamtune.vehicle.envelope import INPUT_SCALE, OUTPUT_SCALE, ROTOR_STOP_FPS, effector_bounds

N_X, N_U = 8, 13
THETA, PHI = 3, 7
PAPER_OUTPUT_WEIGHTS = (10.0, 5.0, 0.1, 5.0, 1.0, 10.0, 50.0, 0.001)


@dataclass(frozen=True)
class MPCConfig:
    """MPC parameters; the defaults are the paper's Table "Example of MPC tuning parameters"."""

    sample_time_s: float = 0.05
    hp: int = 50
    hc: int = 10
    output_weights: tuple[float, ...] = PAPER_OUTPUT_WEIGHTS  # w_u, w_w, w_q, w_theta, w_v, w_p, w_r, w_phi
    k_a: float = 0.5  # surface magnitude
    k_ra: float = 10.0  # surface rate
    k_r: float = 0.5  # propulsor magnitude
    k_rr: float = 1.0  # propulsor rate
    outer_loop: OuterLoopGains = field(default_factory=OuterLoopGains)
    output_scale: tuple[float, ...] = tuple(OUTPUT_SCALE.tolist())
    input_scale: tuple[float, ...] = tuple(INPUT_SCALE.tolist())
    attitude_limit_deg: float = 30.0
    model_update_fps: float = 2.0
    model_update_max_steps: int = 20
    disturbance_filter: float = 0.8
    solver: str = "daqp"  # "osqp" or "daqp": DAQP measured 3-4x faster per solve here (bench/)
    solver_max_iter: int = 200
    solver_eps: float = 1e-4

    def input_weights(self) -> np.ndarray:
        return np.r_[np.full(9, self.k_r), np.full(4, self.k_a)]

    def rate_weights(self) -> np.ndarray:
        return np.r_[np.full(9, self.k_rr), np.full(4, self.k_ra)]


WEIGHT_NAMES = ("w_u", "w_w", "w_q", "w_theta", "w_v", "w_p", "w_r", "w_phi")  # the order of output_weights
OUTER_GAIN_NAMES = ("kx", "kp", "ki")

#: Every key of a controller file's ``mpc:`` mapping but ``outer_loop`` (and so every parameter a search may
#: vary or fix): its type and valid range.
MPC_PARAMETERS: dict[str, KeySpec] = {
    "sample_time_s": KeySpec("number", 0.005, 1.0),
    "hp": KeySpec("integer", 1, 400),
    "hc": KeySpec("integer", 1, 100),
    **{name: KeySpec("number", 0.0) for name in WEIGHT_NAMES},
    **{name: KeySpec("number", 0.0, 1e6) for name in ("k_a", "k_ra", "k_r", "k_rr")},
    **{name: OUTER_LOOP_PARAMETERS[name] for name in OUTER_GAIN_NAMES},
    "output_scale": KeySpec("vector", 0.0, lo_open=True, length=N_X),
    "input_scale": KeySpec("vector", 0.0, lo_open=True, length=N_U),
    "attitude_limit_deg": KeySpec("number", 1.0, 90.0),
    "model_update_fps": KeySpec("number", 0.0, 1e3),
    "model_update_max_steps": KeySpec("integer", 1, 100000),
    "disturbance_filter": KeySpec("number", 0.0, 0.999),
    "solver": KeySpec("choice", choices=("daqp", "osqp")),
    "solver_max_iter": KeySpec("integer", 1, 100000),
    "solver_eps": KeySpec("number", 1e-9, 1e-1),
}


def mpc_config_from_section(sec: Section) -> MPCConfig:
    """The MPC of a controller file's ``mpc:`` mapping (keys of the paper: w_u..w_phi, k_*, kx, kp, hp, hc, ...):
    every key known, every value finite, of its type and within its range (``MPC_PARAMETERS``)."""
    kw: dict[str, Any] = {}
    weights = list(PAPER_OUTPUT_WEIGHTS)
    outer = outer_loop_values(sec.section("outer_loop"))
    for name in sec.mapping:
        if name not in MPC_PARAMETERS:
            continue
        value = MPC_PARAMETERS[name].read(sec, name)
        if name in WEIGHT_NAMES:
            weights[WEIGHT_NAMES.index(name)] = value
        elif name in OUTER_GAIN_NAMES:
            if name in outer:
                sec.fail(name, "is also given under 'outer_loop': give it once")
            outer[name] = value
        else:
            kw[name] = value
    sec.done([*MPC_PARAMETERS, "outer_loop"])
    hp, hc = kw.get("hp", MPCConfig.hp), kw.get("hc", MPCConfig.hc)
    if hc > hp:
        sec.fail("hc", f"the control horizon must not exceed the prediction horizon hp ({hp}), got {hc}")
    return MPCConfig(**kw, output_weights=tuple(weights), outer_loop=OuterLoopGains(**outer))


def mpc_config_from_mapping(data: Mapping[str, Any], source: str) -> MPCConfig:
    """``mpc_config_from_section`` of a mapping that is no file (a search's candidate); errors name ``source``."""
    return mpc_config_from_section(Document.in_memory(dict(data), source).root())


@dataclass(frozen=True)
class EffectorFaultModel:
    """What the controller knows of a fault: output = ``scale`` * command, or stuck (no authority)."""

    index: int  # 0..12 in the 13-command order
    scale: float = 1.0
    stuck: bool = False
    start_time_s: float = 0.0


class CondensedQP:
    """The condensed MPC quadratic program of one prediction model, in the decision variables ``du``."""

    def __init__(self, cfg: MPCConfig):
        self.cfg = cfg
        hp, hc = cfg.hp, cfg.hc
        sy = np.asarray(cfg.output_scale)
        su = np.asarray(cfg.input_scale)
        self.qy = np.tile(np.asarray(cfg.output_weights) / sy**2, hp)  # (hp*8,)
        qu = cfg.input_weights() / su**2
        qdu = cfg.rate_weights() / su**2
        # input magnitude over the horizon: u(i) = u_prev + sum_{j <= min(i, hc-1)} du_j
        counts = np.array([[hp - max(j, l) for l in range(hc)] for j in range(hc)], dtype=float)
        self.h_u = np.kron(counts, np.diag(qu)) + np.kron(np.eye(hc), np.diag(qdu))
        # linear term of the input magnitude: block j of T^T Qu (1 x du_prev) is (hp - j) Qu du_prev
        self.tq = np.kron(np.array([hp - j for j in range(hc)], dtype=float)[:, None], np.diag(qu))  # (hc*13, 13)
        self.lower_tri = np.kron(np.tril(np.ones((hc, hc))), np.eye(N_U))  # cumulative sums of du
        self.step = np.array([[i + 1 - j for j in range(hc)] for i in range(hp)])  # block (i, j) uses Psi_{i+1-j}
        self.attitude_index = np.r_[np.arange(hp) * N_X + THETA, np.arange(hp) * N_X + PHI]

    def model(self, Ad: np.ndarray, Bd: np.ndarray) -> dict[str, np.ndarray]:
        """Prediction matrices of ``x(i+1) = Ad x(i) + Bd u(i) + d``, i = 0..hp-1."""
        hp, hc = self.cfg.hp, self.cfg.hc
        powers = np.empty((hp + 1, N_X, N_X))
        powers[0] = np.eye(N_X)
        for i in range(1, hp + 1):
            powers[i] = Ad @ powers[i - 1]
        psi = np.zeros((hp + 1, N_X, N_U))  # psi[n] = sum_{t<n} A^t B
        lam = np.zeros((hp + 1, N_X, N_X))
        for n in range(1, hp + 1):
            psi[n] = psi[n - 1] + powers[n - 1] @ Bd
            lam[n] = lam[n - 1] + powers[n - 1]
        blocks = psi[np.clip(self.step, 0, None)] * (self.step >= 1)[:, :, None, None]
        M = blocks.transpose(0, 2, 1, 3).reshape(hp * N_X, hc * N_U)
        H = M.T @ (self.qy[:, None] * M) + self.h_u
        return {"Phi": powers[1:].reshape(hp * N_X, N_X), "Psi": psi[1:].reshape(hp * N_X, N_U),
                "Lam": lam[1:].reshape(hp * N_X, N_X), "M": M, "H": 0.5 * (H + H.T)}

    @staticmethod
    def free_response(m: dict[str, np.ndarray], dx0: np.ndarray, du_prev: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Predicted state deviations ``x(1..hp)`` with the inputs held at ``du_prev`` (stacked)."""
        return m["Phi"] @ dx0 + m["Psi"] @ du_prev + m["Lam"] @ d

    def attitude_rows(self, m: dict[str, np.ndarray]) -> np.ndarray:
        """(2 hp, hc 13) rows of ``M`` predicting theta (first hp) and phi (next hp) over the horizon."""
        hp = self.cfg.hp
        return m["M"].reshape(hp, N_X, -1)[:, [THETA, PHI], :].transpose(1, 0, 2).reshape(2 * hp, -1)

    def attitudes(self, stacked: np.ndarray) -> np.ndarray:
        """theta (first hp) then phi (next hp) of stacked predicted states, in the order of ``attitude_rows``."""
        return stacked[self.attitude_index]

    def linear_term(self, m: dict[str, np.ndarray], output_error: np.ndarray, du_prev: np.ndarray) -> np.ndarray:
        """``q`` of ``0.5 du' H du + q' du``: ``output_error`` is the free response minus the reference (stacked)."""
        return m["M"].T @ (self.qy * output_error) + self.tq @ du_prev


class OSQPSolver:
    """OSQP, set up once with fixed sparsity patterns and updated in place; warm-started."""

    def __init__(self, n: int, pattern_A: np.ndarray, max_iter: int, eps: float, warm_start: bool = True):
        import osqp

        self.warm = warm_start
        self.n = n
        iu = np.triu_indices(n)
        order = np.lexsort((iu[0], iu[1]))  # CSC: by column, then row
        self.p_rows, self.p_cols = iu[0][order], iu[1][order]
        P = sp.csc_matrix((np.ones(self.p_rows.size), (self.p_rows, self.p_cols)), shape=(n, n))
        rows, cols = np.nonzero(pattern_A)
        A = sp.csc_matrix((np.ones(rows.size), (rows, cols)), shape=pattern_A.shape)
        A.sort_indices()
        self.a_rows = A.indices.copy()
        self.a_cols = np.repeat(np.arange(A.shape[1]), np.diff(A.indptr))
        self.m = pattern_A.shape[0]
        self.prob = osqp.OSQP()
        self.prob.setup(P, np.zeros(n), A, -np.ones(self.m), np.ones(self.m), verbose=False, warm_starting=warm_start,
                        polishing=False, max_iter=max_iter, eps_abs=eps, eps_rel=eps, adaptive_rho=True)

    def update_matrices(self, H: np.ndarray, A: np.ndarray) -> None:
        self.prob.update(Px=H[self.p_rows, self.p_cols], Ax=A[self.a_rows, self.a_cols])

    def solve(self, q: np.ndarray, lo: np.ndarray, hi: np.ndarray, warm: np.ndarray | None):
        self.prob.update(q=q, l=lo, u=hi)
        if self.warm and warm is not None:
            self.prob.warm_start(x=warm)
        res = self.prob.solve(raise_error=False)
        status = res.info.status_val
        ok = status == 1  # solved
        return res.x, ok, int(res.info.iter), str(res.info.status)


class DAQPSolver:
    """DAQP (dense active set) in a persistent workspace: matrices set when the model changes, vectors every
    step; each solve starts from the previous solve's active set.  The faster alternative to OSQP here."""

    def __init__(self, n: int, pattern_A: np.ndarray, max_iter: int, eps: float, warm_start: bool = True):
        import daqp

        self.model = daqp.Model()
        self.n, self.max_iter, self.warm = n, max_iter, warm_start
        self.m = pattern_A.shape[0]
        self._matrices: tuple[np.ndarray, np.ndarray] | None = None
        self._set_up = False
        self._cold = np.zeros(self.m, dtype=np.int32)  # no constraint active

    def update_matrices(self, H: np.ndarray, A: np.ndarray) -> None:
        self._matrices = (np.ascontiguousarray(H), np.ascontiguousarray(A))
        if self._set_up:
            self.model.update(H=self._matrices[0], A=self._matrices[1])

    def solve(self, q: np.ndarray, lo: np.ndarray, hi: np.ndarray, warm: np.ndarray | None):
        q, lo, hi = np.ascontiguousarray(q), np.ascontiguousarray(lo), np.ascontiguousarray(hi)
        if not self._set_up:
            H, A = self._matrices
            flag = self.model.setup(H, q, A, hi, lo, self._cold.copy())[0]
            if flag < 0:
                raise RuntimeError(f"DAQP setup failed with exit flag {flag}")
            self.model.settings = {"iter_limit": self.max_iter}
            self._set_up = True
        else:
            self.model.update(f=q, bupper=hi, blower=lo, sense=None if self.warm else self._cold.copy())
        x, _fval, flag, info = self.model.solve()
        ok = flag == 1
        return np.asarray(x), ok, int(info.get("iterations", 0)), "solved" if ok else f"daqp exit flag {flag}"


SOLVERS = {"osqp": OSQPSolver, "daqp": DAQPSolver}


@dataclass
class MPCStatistics:
    """Per-step solver statistics (lists grow by one entry per control step)."""

    iterations: list[int] = field(default_factory=list)
    solve_time_s: list[float] = field(default_factory=list)
    build_time_s: list[float] = field(default_factory=list)
    status: list[str] = field(default_factory=list)
    model_updates: int = 0
    fallbacks: int = 0

    def summary(self) -> dict[str, float]:
        it = np.asarray(self.iterations, dtype=float)
        st = np.asarray(self.solve_time_s)
        bt = np.asarray(self.build_time_s)
        n = max(len(it), 1)
        return {"solves": len(it), "mean_iterations": float(it.mean()) if it.size else 0.0,
                "max_iterations": float(it.max()) if it.size else 0.0,
                "mean_solve_ms": float(st.mean() * 1e3) if st.size else 0.0,
                "max_solve_ms": float(st.max() * 1e3) if st.size else 0.0,
                "mean_build_ms": float(bt.mean() * 1e3) if bt.size else 0.0,
                "model_updates": self.model_updates, "fallbacks": self.fallbacks, "fallback_fraction": self.fallbacks / n}


class MPCController:
    """The adaptive LPV MPC with the outer loop, following ``reference``."""

    def __init__(self, lpv: LPVModel, config: MPCConfig, reference: Reference,
                 faults: Sequence[EffectorFaultModel] = (), rotor_stop_fps: float = ROTOR_STOP_FPS):
        self.lpv, self.cfg, self.reference = lpv, config, reference
        self.sample_time_s = config.sample_time_s
        self.faults = tuple(faults)
        self.rotor_stop_fps = rotor_stop_fps
        self.qp = CondensedQP(config)
        hc, hp = config.hc, config.hp
        self.n = hc * N_U
        pattern = np.zeros((self.n + 2 * hp, self.n), dtype=bool)
        pattern[: self.n] = self.qp.lower_tri != 0
        pattern[self.n:] = True  # attitude rows: dense (their zeros stay structural)
        self.solver = SOLVERS[config.solver](self.n, pattern, config.solver_max_iter, config.solver_eps)
        self.stats = MPCStatistics()
        self._model_p = None
        self._model_faults: list[EffectorFaultModel] = []
        self._model_age = 0
        self._m: dict[str, np.ndarray] | None = None
        self.plan = np.zeros(self.n)
        self.u_prev: np.ndarray | None = None
        self.x_prev: np.ndarray | None = None
        self.d = np.zeros(N_X)
        self.position_integral = np.zeros(3)
        self.last_command: np.ndarray | None = None
        self._nominal_bounds = {on: effector_bounds(on) for on in (False, True)}

    def reset(self, measurement) -> None:
        self.u_prev = np.asarray(measurement_commands_guess(measurement), dtype=float)
        self.plan[:] = 0.0
        self.d[:] = 0.0
        self.x_prev = None

    # -- the model at p, with the faults the controller knows of ---------------------------------------------
    def _active_faults(self, t_s: float):
        return [f for f in self.faults if t_s + 1e-9 >= f.start_time_s]

    def _update_model(self, u: float, w: float, faults: list[EffectorFaultModel]) -> None:
        t0 = time.perf_counter()
        at_p = self.lpv.weights(u, w)
        A = at_p.interpolate(self.lpv.A)
        B = at_p.interpolate(self.lpv.B).copy()
        for f in faults:
            B[:, f.index] *= 0.0 if f.stuck else f.scale
        Ad, Bd = discretize(A, B, self.cfg.sample_time_s)
        self._m = self.qp.model(Ad, Bd)
        self._Ad, self._Bd = Ad, Bd
        A_con = np.vstack([self.qp.lower_tri, self.qp.attitude_rows(self._m)])
        self.solver.update_matrices(self._m["H"], A_con)
        self._model_p = (u, w)
        self._model_faults = faults
        self._model_age = 0
        self.stats.model_updates += 1
        self.stats.build_time_s.append(time.perf_counter() - t0)

    def _bounds(self, rotors_on: bool, faults: list[EffectorFaultModel], u_trim: np.ndarray):
        lo, hi = self._nominal_bounds[rotors_on]
        scaled = [f for f in faults if not f.stuck and f.scale > 0]
        if not scaled:
            return lo, hi, u_trim
        lo, u_trim = lo.copy(), u_trim.copy()
        for f in scaled:  # the controller commands; the effector delivers scale * command
            lo[f.index] = min(lo[f.index] / f.scale, hi[f.index])
            u_trim[f.index] = min(u_trim[f.index] / f.scale, hi[f.index])
        return lo, hi, u_trim

    def _references(self, t_s: float, ref, cmd, psi: float, x_trim: np.ndarray) -> np.ndarray:
        """(hp, 8) output references over the horizon: the outer loop's commands along the reference's preview.

        The position and heading corrections of the outer loop are held; the reference's own velocity, heading
        and heading rate are previewed (when the reference can: ``preview``), else held.  Velocities are taken in
        the heading frame the reference turns to over the horizon, then to body axes at the trim pitch and the
        coordinated-turn bank (``turn_reference_states``).
        """
        hp = self.cfg.hp
        gains = self.cfg.outer_loop
        if hasattr(self.reference, "preview"):
            vel, psi_ref, psi_dot_ref = self.reference.preview(t_s, hp)
        else:
            vel = np.tile(ref.velocity_ned_ft_s, (hp, 1))
            psi_ref, psi_dot_ref = np.full(hp, ref.psi_rad), np.full(hp, ref.psi_dot_rad_s)
        c0, s0 = math.cos(psi), math.sin(psi)
        v_cmd = cmd.velocity_heading_ft_s
        corr_ned = np.array([c0 * v_cmd[0] - s0 * v_cmd[1], s0 * v_cmd[0] + c0 * v_cmd[1], v_cmd[2]])
        vh = np.empty((hp, 3))
        v_ned = vel + (corr_ned - ref.velocity_ned_ft_s)
        heading = psi_ref + (psi - ref.psi_rad)
        ch, sh = np.cos(heading), np.sin(heading)
        vh[:, 0] = ch * v_ned[:, 0] + sh * v_ned[:, 1]
        vh[:, 1] = ch * v_ned[:, 1] - sh * v_ned[:, 0]
        vh[:, 2] = v_ned[:, 2]
        rate_max, bank_max = gains.max_heading_rate_rad_s, gains.max_bank_rad
        psi_dot = np.minimum(np.maximum(psi_dot_ref + (cmd.psi_dot_rad_s - ref.psi_dot_rad_s), -rate_max), rate_max)
        phi = np.minimum(np.maximum(np.arctan(vh[:, 0] * psi_dot / G_FT_S2), -bank_max), bank_max)
        return turn_reference_states(x_trim, vh, psi_dot, phi)

    def update(self, t_s: float, measurement) -> np.ndarray:
        cfg = self.cfg
        ref = self.reference.sample(t_s)
        x8 = lpv_state(measurement.state, measurement.euler_rad)
        psi = float(measurement.euler_rad[2])
        cmd = outer_loop(cfg.outer_loop, measurement.position_ned_ft, psi, ref, self.position_integral,
                         self.sample_time_s)
        vx, vy, vz = cmd.velocity_heading_ft_s
        if self.u_prev is None:
            self.reset(measurement)
        # the model: at the commanded flight condition, refreshed when it has moved enough
        faults = self._active_faults(t_s)
        moved = math.inf if self._m is None else math.hypot(vx - self._model_p[0], vz - self._model_p[1])
        if (moved > cfg.model_update_fps or faults != self._model_faults
                or (self._model_age >= cfg.model_update_max_steps and moved > 0.1 * cfg.model_update_fps)):
            self._update_model(vx, vz, faults)
        self._model_age += 1
        # the trim (the operating point of the deviation model) follows the commanded condition every step
        at_cmd = self.lpv.weights(vx, vz)
        x_trim = at_cmd.interpolate(self.lpv.x_trim)
        u_trim = at_cmd.interpolate(self.lpv.u_trim)
        lo, hi, u_trim = self._bounds(vx < self.rotor_stop_fps, faults, u_trim)
        # one-step model error, filtered (offset-free tracking); the prediction was made with the previous step's
        # model and trim, so a model update does not show up as a disturbance
        dx0 = x8 - x_trim
        if self.x_prev is not None:
            a = cfg.disturbance_filter
            self.d = a * self.d + (1.0 - a) * (x8 - self.x_prev)
        r = self._references(t_s, ref, cmd, psi, x_trim)
        m = self._m
        du_prev = self.u_prev - u_trim
        free_dev = self.qp.free_response(m, dx0, du_prev, self.d)
        q = self.qp.linear_term(m, free_dev + (x_trim[None, :] - r).ravel(), du_prev)
        # input rows: lo - u_prev <= cumsum(du) <= hi - u_prev ; attitude rows: |x_trim + free + M du| <= limit
        lim = math.radians(cfg.attitude_limit_deg)
        base_att = np.repeat(x_trim[[THETA, PHI]], cfg.hp) + self.qp.attitudes(free_dev)
        n_in = self.n
        l_all, u_all = np.empty(n_in + 2 * cfg.hp), np.empty(n_in + 2 * cfg.hp)
        l_all[:n_in].reshape(cfg.hc, N_U)[:] = lo - self.u_prev
        u_all[:n_in].reshape(cfg.hc, N_U)[:] = hi - self.u_prev
        for f in faults:
            if f.stuck:
                l_all[f.index:n_in:N_U] = 0.0
                u_all[f.index:n_in:N_U] = 0.0
        np.subtract(-lim, base_att, out=l_all[n_in:])
        np.subtract(lim, base_att, out=u_all[n_in:])
        warm = np.concatenate((self.plan[N_U:], np.zeros(N_U)))
        t0 = time.perf_counter()
        sol, ok, iters, status = self.solver.solve(q, l_all, u_all, warm)
        self.stats.solve_time_s.append(time.perf_counter() - t0)
        self.stats.iterations.append(iters)
        self.stats.status.append(status)
        if not ok or sol is None or not np.all(np.isfinite(sol)):
            self.stats.fallbacks += 1
            sol = warm
        self.plan = np.asarray(sol, dtype=float)
        u = np.clip(self.u_prev + self.plan[:N_U], lo, hi)
        self.x_prev = x_trim + self._Ad @ dx0 + self._Bd @ (u - u_trim)  # this step's prediction of the next state
        self.u_prev = u
        self.last_command = u
        return u


def measurement_commands_guess(measurement) -> np.ndarray:
    """The 13 commands that reproduce the measured effector positions (the start of a flight)."""
    e = np.asarray(measurement.effectors)
    surf = e[9:14]
    flap = 0.5 * (surf[0] + surf[1])
    aileron = 0.5 * (surf[1] - surf[0])
    elevator = 0.5 * (surf[2] + surf[3])
    return np.r_[e[:9], flap, aileron, elevator, surf[4]]
