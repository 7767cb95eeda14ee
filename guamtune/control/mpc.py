"""Adaptive LPV model predictive control (the paper's section "Adaptive Model Predictive Control Framework").

At each control step the controller takes the LPV model at the current scheduling parameter (heading-frame
velocity through the air: the state, the commands and their references relative to the steady wind the
measurement gives, as the model is, and the measured altitude), discretised at ``Ts``, and solves

    min over du(k..k+Hc-1)   sum_{i=1..Hp} sum_j w^y_j ((y_j(k+i) - r_j(k+i)) / s^y_j)^2
                           + sum_{i=0..Hp-1} sum_j w^u_j ((u_j(k+i) - u*_j) / s^u_j)^2
                           + sum_{i=0..Hc-1} sum_j w^du_j (du_j(k+i) / s^u_j)^2
    s.t.  x(k+1) = A_d(p) x(k) + B_d(p) u(k) + d,   y = x,   |theta|, |phi| <= 30 deg,
          -30 <= flap <= 0 deg, |aileron, elevator, rudder| <= 30 deg, 0 <= N1..N8 <= 168 rad/s, 0 <= N9 <= 209 rad/s

with ``du = 0`` after the control horizon, ``s`` the paper's scale factors, ``u*`` the trim effectors and
``d`` a filtered estimate of the one-step model error (the usual output-disturbance model that makes MPC
offset-free).  Weights from the paper's named gains: ``w^y = [w_u, w_w, w_q, w_theta, w_v, w_p, w_r, w_phi]``;
``w^u = k_r`` for the nine propulsors and ``k_a`` for the four surfaces (``k_flap`` for the flap if given); ``w^du = k_rr`` for the propulsors and
``k_ra`` for the surfaces; ``k_x``, ``k_p`` are the outer loop's gains (``ki``, an integral gain on the
position error, is this project's extension, 0 by default).  The lift rotors follow the rotor regime
(``guamtune.vehicle.regime``) at the measured airspeed, as the trims do: within its 550 RPM floor and its fading
ceiling while they turn, the model and trim taken from trims with turning rotors
(``RotorRegimeTracker.scheduling_speed``); stopped, they leave the effector set: their columns of ``B`` are zeroed
and their bounds pinned to [0, 0] (the QP keeps its size, so that its structure and warm start survive the
hand-over), so they are commanded exactly 0, and the model and trim are wing-borne ones.  A restarting rotor comes
back from rest through its spin-up.  In a wing-borne turn the pitch reference carries the load factor by angle of
attack (``turn_pitch_rad``).
Every weight may take other values in transition and wing-borne (``<name>_transition``, ``<name>_wing_borne``,
blended on airspeed with the regime's breakpoints: ``guamtune.control.regime_weights``), followed at each model
refresh.  Wing-borne the flight path is held by pitch: the pitch weight grows as the rotors' share of the lift
fades, by default to ``WING_BORNE_THETA_FACTOR`` (50) times its value (with the paper's and the tuned weights, a
pitch error of a few degrees costs next to nothing on the 90 deg scale, and the vehicle sinks at 3-4 ft/s at
185 ft/s).

The QP is condensed (``guamtune.control.condensed``; 130 variables, 230 constraints at the defaults).  Two
solvers (``guamtune.control.qp``), both set up once and updated in place: DAQP (dense active set, in a
persistent workspace; the default, being the faster in ``bench/``) and OSQP.  Their vectors (and the trim the
model deviates from) change every step, their matrices only when the scheduling parameter has moved by more
than ``model_update_fps`` (or by a tenth of that over ``model_update_max_steps`` steps; an altitude change counts
as ``MODEL_UPDATE_FT_PER_FPS`` ft per ft/s) and when a declared fault begins, which spares the factorisations on
most steps.  Every solve is warm-started: DAQP from the
previous active set, OSQP from the previous plan, shifted.  A failed or inaccurate solve falls back to that
shifted plan and is counted.  The per-step work and the condensing run compiled (``guamtune.control.mpc_kernels``:
the same arithmetic, its results equal to rounding); ``compiled=False`` runs the numpy code below, the reference.
A fault the controller knows of reconfigures it: a loss of authority scales its effector's column of ``B`` and maps
its bounds and trim to command space; a stuck effector is removed
(``EffectorFaultModel.of``: which declared faults it models); the reconfiguration ends at the fault's stop time.
What it knows is its ``fault_knowledge`` (``guamtune.control.knowledge``): ``declared``, the scenario's faults;
``measured`` (the default), each rotor's effectiveness the ``RotorMonitor`` sees below 1 by more than its tolerance
(``estimated``: the ``EffectivenessEstimator``'s),
taken at a model refresh, and a refresh when it has moved by more than that tolerance from the model's (so a
nominal flight keeps exactly the nominal model); ``none``, nothing.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from guamtune.control import mpc_kernels as kernels
from guamtune.control.condensed import N_U, N_X, PHI, THETA, CondensedQP
from guamtune.control.knowledge import DEFAULT_FAULT_KNOWLEDGE, FAULT_KNOWLEDGE, RotorMonitor, rotor_monitor
from guamtune.control.outer_loop import OUTER_GAIN_NAMES, OUTER_LOOP_PARAMETERS, OuterLoopGains, Reference, \
    add_top_gain, air_relative, outer_loop, outer_loop_values
from guamtune.control.parameters import Parameter, parameter_table, read_parameters
from guamtune.control.qp import SOLVERS
from guamtune.control.regime_weights import REGIMES, WING_BORNE_THETA_FACTOR, regime_factors, regime_parameters, \
    regime_shares
from guamtune.control.tracking import lpv_state, turn_pitch_rad, turn_reference_states
from guamtune.io.strict_yaml import Section
from guamtune.trim.linearize import discretize
from guamtune.trim.lpv import LPVModel
from guamtune.units import G_FT_S2, RPM_TO_RAD_S
from guamtune.vehicle.envelope import INPUT_SCALE, OUTPUT_SCALE, ROTOR_MAX_RAD_S, effector_bounds
from guamtune.vehicle.numbering import PAPER_ROTOR_NAMES
from guamtune.vehicle.regime import REGIME, SPIN_UP_S, RotorRegime, RotorRegimeTracker

PAPER_OUTPUT_WEIGHTS = (10.0, 5.0, 0.1, 5.0, 1.0, 10.0, 50.0, 0.001)
WEIGHT_NAMES = ("w_u", "w_w", "w_q", "w_theta", "w_v", "w_p", "w_r", "w_phi")  # the order of output_weights
#: The input weights, each of its effectors (13-command order): the flap's magnitude weight is ``k_flap``
#: (``k_a`` unless given), so that it may be penalised on its own (the paper's regime-dependent flap penalty).
INPUT_WEIGHT_NAMES = ("k_r", "k_a", "k_flap", "k_rr", "k_ra")
_UNSET = (None,) * len(WEIGHT_NAMES)
#: A climb or descent of this many feet refreshes the model as a 1 ft/s move of the scheduling velocity does: near
#: 180 ft/s both change the dynamic pressure by about 1% (density falls by 2.8e-5 per ft near sea level).
MODEL_UPDATE_FT_PER_FPS = 400.0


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
    fault_knowledge: str = DEFAULT_FAULT_KNOWLEDGE
    k_flap: float | None = None  # flap magnitude (None: k_a)
    #: Regime values (None: unset; see ``guamtune.control.regime_weights``), in the order of ``output_weights``
    #: and of ``INPUT_WEIGHT_NAMES``.
    output_weights_transition: tuple[float | None, ...] = _UNSET
    output_weights_wing_borne: tuple[float | None, ...] = _UNSET
    input_weights_transition: tuple[float | None, ...] = (None,) * len(INPUT_WEIGHT_NAMES)
    input_weights_wing_borne: tuple[float | None, ...] = (None,) * len(INPUT_WEIGHT_NAMES)

    def input_weights(self, shares: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
        """The magnitude weight of each of the 13 commands at these regime shares (``regime_shares``)."""
        k_r, k_a, k_flap, _, _ = self._input_weights_at(shares)
        return np.r_[np.full(9, k_r), k_flap, np.full(3, k_a)]

    def rate_weights(self, shares: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
        """The rate weight of each of the 13 commands at these regime shares."""
        _, _, _, k_rr, k_ra = self._input_weights_at(shares)
        return np.r_[np.full(9, k_rr), np.full(4, k_ra)]

    def _input_weights_at(self, shares: tuple[float, float]) -> np.ndarray:
        base = [self.k_r, self.k_a, self.k_a if self.k_flap is None else self.k_flap, self.k_rr, self.k_ra]
        # the flap's regime values, unset, are k_a's
        flap = INPUT_WEIGHT_NAMES.index("k_flap")
        tr, wb = list(self.input_weights_transition), list(self.input_weights_wing_borne)
        if self.k_flap is None:
            tr[flap] = tr[flap] if tr[flap] is not None else tr[1]
            wb[flap] = wb[flap] if wb[flap] is not None else wb[1]
        return np.asarray(base) * regime_factors(base, tr, wb, shares)

    def output_weight_factors(self, shares: tuple[float, float]) -> np.ndarray:
        """Each output weight at these regime shares over its base value."""
        default: list[float | None] = [None] * N_X
        default[THETA] = WING_BORNE_THETA_FACTOR
        return regime_factors(self.output_weights, self.output_weights_transition, self.output_weights_wing_borne,
                              shares, default)

    @property
    def regime_dependent_inputs(self) -> bool:
        """Whether any input weight has a regime value (else the input terms are built once)."""
        return any(v is not None for v in (*self.input_weights_transition, *self.input_weights_wing_borne))


_DEFAULT = MPCConfig()
_OUTPUT_NAMES = ("forward velocity u", "vertical velocity w", "pitch rate q", "pitch theta", "lateral velocity v",
                 "roll rate p", "yaw rate r", "bank phi")
_MAGNITUDE_RATE = {"k_a": "surface magnitude", "k_ra": "surface rate", "k_r": "propulsor magnitude",
                   "k_rr": "propulsor rate"}

_WEIGHTS = parameter_table([
    *(Parameter(name, "number", 0.0, default=PAPER_OUTPUT_WEIGHTS[i],
                doc=f"weight of the {what} error (normalised)")
      for i, (name, what) in enumerate(zip(WEIGHT_NAMES, _OUTPUT_NAMES))),
    *(Parameter(name, "number", 0.0, 1e6, default=getattr(_DEFAULT, name), doc=f"weight of the {what} (normalised)")
      for name, what in _MAGNITUDE_RATE.items()),
    Parameter("k_flap", "number", 0.0, 1e6, default=None, doc="weight of the flap magnitude (normalised; unset: k_a, and its regime values k_a's)"),
])
_REGIME_WEIGHTS = parameter_table(
    p for name, base in _WEIGHTS.items()
    for p in regime_parameters(base, f"{WING_BORNE_THETA_FACTOR:g} x w_theta" if name == "w_theta" else None))

#: Every key of a controller file's ``mpc:`` mapping but ``outer_loop`` (and so every parameter a search may
#: vary or fix): its type, valid range, default, unit and meaning.
MPC_PARAMETERS: dict[str, Parameter] = parameter_table([
    Parameter("sample_time_s", "number", 0.005, 1.0, default=_DEFAULT.sample_time_s, unit="s",
              doc="control period (and of the prediction model)"),
    Parameter("hp", "integer", 1, 400, default=_DEFAULT.hp, unit="steps", doc="prediction horizon"),
    Parameter("hc", "integer", 1, 100, default=_DEFAULT.hc, unit="steps",
              doc="control horizon (at most hp; inputs held after it)"),
    *_WEIGHTS.values(),
    *_REGIME_WEIGHTS.values(),
    *(OUTER_LOOP_PARAMETERS[name] for name in OUTER_GAIN_NAMES),
    Parameter("output_scale", "vector", 0.0, default=_DEFAULT.output_scale,
              unit="ft/s, rad/s, rad", lower_open=True, length=N_X,
              doc="normalisation of u, w, q, theta, v, p, r, phi (ft/s: u, w, v; rad/s: q, p, r; rad: theta, phi)"),
    Parameter("input_scale", "vector", 0.0, default=_DEFAULT.input_scale, unit="[rad/s x 9, rad x 4]",
              lower_open=True, length=N_U, doc="normalisation of N1..N9, flap, aileron, elevator, rudder (spans)"),
    Parameter("attitude_limit_deg", "number", 1.0, 90.0, default=_DEFAULT.attitude_limit_deg, unit="deg",
              doc="bound of |theta| and |phi| over the horizon"),
    Parameter("model_update_fps", "number", 0.0, 1e3, default=_DEFAULT.model_update_fps, unit="ft/s",
              doc="move of the scheduling velocity that refreshes the prediction model"),
    Parameter("model_update_max_steps", "integer", 1, 100000, default=_DEFAULT.model_update_max_steps,
              unit="steps", doc="age after which a tenth of that move refreshes it"),
    Parameter("disturbance_filter", "number", 0.0, 0.999, default=_DEFAULT.disturbance_filter,
              doc="filter constant of the one-step model-error estimate"),
    Parameter("solver", "choice", default=_DEFAULT.solver, choices=tuple(sorted(SOLVERS)), doc="QP solver"),
    Parameter("solver_max_iter", "integer", 1, 100000, default=_DEFAULT.solver_max_iter,
              doc="iteration limit of a solve"),
    Parameter("solver_eps", "number", 1e-9, 1e-1, default=_DEFAULT.solver_eps, doc="OSQP's tolerance"),
    FAULT_KNOWLEDGE,
])


def mpc_config_from_section(sec: Section) -> MPCConfig:
    """The MPC of a controller file's ``mpc:`` mapping (keys of the paper: w_u..w_phi, k_*, kx, kp, hp, hc, ...):
    every key known, every value finite, of its type and within its range (``MPC_PARAMETERS``)."""
    kw: dict[str, Any] = {}
    weights = list(PAPER_OUTPUT_WEIGHTS)
    regime: dict[str, float] = {}
    outer = outer_loop_values(sec.section("outer_loop"))
    for name, value in read_parameters(sec, MPC_PARAMETERS).items():
        if name in WEIGHT_NAMES:
            weights[WEIGHT_NAMES.index(name)] = value
        elif name in _REGIME_WEIGHTS:
            regime[name] = value
        elif name in OUTER_GAIN_NAMES:
            add_top_gain(sec, name, value, outer)
        else:
            kw[name] = value
    sec.done([*MPC_PARAMETERS, "outer_loop"])
    hp, hc = kw.get("hp", MPCConfig.hp), kw.get("hc", MPCConfig.hc)
    if hc > hp:
        sec.fail("hc", f"the control horizon must not exceed the prediction horizon hp ({hp}), got {hc}")
    base = dict(zip(WEIGHT_NAMES, weights)) | {k: kw.get(k, getattr(_DEFAULT, k)) for k in _MAGNITUDE_RATE}
    base["k_flap"] = kw.get("k_flap", base["k_a"])
    for name, value in regime.items():
        of = name.removesuffix("_transition").removesuffix("_wing_borne")
        if base[of] == 0.0 and value != 0.0:
            sec.fail(name, f"scales {of}, which is 0 here: give {of} > 0")
    regime_kw = {f"{group}_{r}": tuple(regime.get(f"{n}_{r}") for n in names)
                 for group, names in (("output_weights", WEIGHT_NAMES), ("input_weights", INPUT_WEIGHT_NAMES))
                 for r in REGIMES}
    return MPCConfig(**kw, **regime_kw, output_weights=tuple(weights), outer_loop=OuterLoopGains(**outer))


@dataclass(frozen=True)
class EffectorFaultModel:
    """What the controller knows of a fault: output = ``scale`` * command, or stuck (no authority), from
    ``start_time_s`` until ``stop_time_s``."""

    index: int  # 0..12 in the 13-command order
    scale: float = 1.0
    stuck: bool = False
    start_time_s: float = 0.0
    stop_time_s: float = math.inf

    @classmethod
    def of(cls, fault) -> "EffectorFaultModel | None":
        """The model of a declared ``Fault`` (``guamtune.simulation.effectors``), None for one it does not model.

        Rotors only (a surface's fault is on one of the five physical surfaces, the model's inputs are ganged).
        ``scale`` and ``prescale`` scale the rotor's column of B by their factor (a speed gain; a pre-scale also
        caps the output at the limit: not modelled); ``effectiveness`` (a fraction of the forces at the commanded
        speed) by its equivalent speed gain ``sqrt(factor)``, as the estimator's estimate is consumed
        (``guamtune.control.knowledge``); ``stuck`` removes the rotor, held where it is; ``limits`` and ``bias``
        are not modelled.
        """
        if fault.effector not in PAPER_ROTOR_NAMES or fault.kind not in ("scale", "prescale", "stuck",
                                                                         "effectiveness"):
            return None
        stuck = fault.kind == "stuck"
        factor = float(fault.factor)
        scale = 1.0 if stuck else math.sqrt(factor) if fault.kind == "effectiveness" else factor
        return cls(index=PAPER_ROTOR_NAMES.index(fault.effector), scale=scale,
                   stuck=stuck, start_time_s=float(fault.start_time_s), stop_time_s=float(fault.stop_time_s))


@dataclass
class MPCStatistics:
    """Per-step solver statistics (lists grow by one entry per control step)."""

    iterations: list[int] = field(default_factory=list)
    solve_time_s: list[float] = field(default_factory=list)
    build_time_s: list[float] = field(default_factory=list)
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

    #: Whether controllers run their per-step work and condensing compiled (``guamtune.control.mpc_kernels``) unless
    #: told otherwise; the numpy execution (False) is the reference the compiled one is tested against.
    COMPILED = True

    def __init__(self, lpv: LPVModel, config: MPCConfig, reference: Reference,
                 faults: Sequence[EffectorFaultModel] = (), regime: RotorRegime = REGIME, compiled: bool | None = None):
        self.lpv, self.cfg, self.reference = lpv, config, reference
        self.compiled = self.COMPILED if compiled is None else compiled
        self.sample_time_s = config.sample_time_s
        self.faults = tuple(faults) if config.fault_knowledge == "declared" else ()
        self.monitor = rotor_monitor(config.fault_knowledge, lpv, config.sample_time_s)
        self.regime = RotorRegimeTracker(regime)
        self.regime.turning_limit_fps = lpv.turning_speed_limit_fps()
        self._trims = np.concatenate((lpv.x_trim, lpv.u_trim), axis=-1)  # both trims in one interpolation
        self._model_stopped: bool | None = None
        self._z_w = -1.0
        self.qp = CondensedQP(config)
        hc, hp = config.hc, config.hp
        self.n = hc * N_U
        pattern = np.zeros((self.n + 2 * hp, self.n), dtype=bool)
        pattern[: self.n] = self.qp.lower_tri != 0
        pattern[self.n:] = True  # attitude rows: dense (their zeros stay structural)
        self.solver = SOLVERS[config.solver](self.n, pattern, config.solver_max_iter, config.solver_eps,
                                             cumulative_block=N_U)
        self.statistics = MPCStatistics()
        self._model_p = None
        self._model_faults: list[EffectorFaultModel] = []
        self._model_age = 0
        self._m: dict[str, np.ndarray] | None = None
        self.plan = np.zeros(self.n)
        self.u_prev: np.ndarray | None = None
        self.x_prev: np.ndarray | None = None
        self.d = np.zeros(N_X)
        self.position_integral = np.zeros(3)
        if self.compiled:
            self._compiled_setup()

    def reset(self, measurement) -> None:
        self.u_prev = np.asarray(measurement_commands_guess(measurement), dtype=float)
        self.plan[:] = 0.0
        self.d[:] = 0.0
        self.x_prev = None
        limit = self.regime.turning_limit_fps
        self.regime = RotorRegimeTracker(self.regime.regime)
        self.regime.turning_limit_fps = limit
        if self.monitor is not None:
            self.monitor.reset()
        if self.compiled:
            self._reset_compiled()

    def stats(self) -> dict[str, float]:
        """The solver statistics of the flight (``MPCStatistics.summary``)."""
        return self.statistics.summary()

    # -- the model at p, with the faults the controller knows of ---------------------------------------------
    def _known_faults(self, t_s: float, measurement, refresh: bool) -> list[EffectorFaultModel]:
        """The faults the model is to have now: the declared ones active at ``t_s``, or the monitor's (``measured``,
        the effector speeds now; ``estimated``, the motion): its current view at a ``refresh``, else the model's
        unless the view has moved by more than the monitor's tolerance from it."""
        if self.monitor is None:
            return [f for f in self.faults if f.start_time_s <= t_s + 1e-9 < f.stop_time_s]
        self.monitor.observe(t_s, measurement, self.u_prev, self.regime)
        return self._faults_seen(self.monitor.faulted(), refresh)

    def _faults_seen(self, seen: dict[int, float], refresh: bool) -> list[EffectorFaultModel]:
        """The faults the model is to have given the monitor's view ``seen`` (``_known_faults``)."""
        modelled = {f.index: f.scale for f in self._model_faults}
        if not refresh and seen.keys() == modelled.keys() and all(
                abs(seen[i] - modelled[i]) <= self.monitor.TOLERANCE for i in seen):
            return self._model_faults
        return [EffectorFaultModel(index=i, scale=e) for i, e in sorted(seen.items())]

    def _update_model(self, u: float, w: float, faults: list[EffectorFaultModel], altitude_ft: float) -> None:
        t0 = time.perf_counter()
        at_p = self.lpv.weights(self.regime.scheduling_speed(u), w, altitude_ft=altitude_ft)
        A = at_p.interpolate(self.lpv.A)
        B = at_p.interpolate(self.lpv.B).copy()
        for f in faults:
            B[:, f.index] *= 0.0 if f.stuck else f.scale
        if self.regime.stopped:
            B[:, :8] = 0.0
        self._z_w = float(A[1, 1])  # the heave damping Z_w (1/s): the angle of attack a load factor asks for
        Ad, Bd = (np.ascontiguousarray(e) for e in discretize(A, B, self.cfg.sample_time_s))
        shares = regime_shares(self.regime.regime, math.hypot(u, w))
        if self.compiled:
            self._condense_compiled(Ad, Bd, shares)
        else:
            self.qp.set_regime(self.cfg.output_weight_factors(shares), shares)
            self._m = self.qp.model(Ad, Bd)
            A_con = np.vstack([self.qp.lower_tri, self.qp.attitude_rows(self._m)])
            self.solver.update_matrices(self._m["H"], A_con)
        self._Ad, self._Bd = Ad, Bd
        self._model_p = (u, w, altitude_ft)
        self._model_faults = faults
        self._model_stopped = self.regime.stopped
        self._model_age = 0
        self.statistics.model_updates += 1
        self.statistics.build_time_s.append(time.perf_counter() - t0)

    def _bounds(self, rotor_range: tuple[float, float], faults: list[EffectorFaultModel], u_trim: np.ndarray):
        lo, hi = effector_bounds(rotor_range)
        scaled = [f for f in faults if not f.stuck and f.scale > 0]
        if not scaled:
            return lo, hi, u_trim
        lo, u_trim = lo.copy(), u_trim.copy()
        for f in scaled:  # the controller commands; the effector delivers scale * command
            lo[f.index] = min(lo[f.index] / f.scale, hi[f.index])
            u_trim[f.index] = min(u_trim[f.index] / f.scale, hi[f.index])
        return lo, hi, u_trim

    # -- the compiled execution (guamtune.control.mpc_kernels): the same arithmetic ------------------------------
    def _compiled_setup(self) -> None:
        cfg, hp, hc = self.cfg, self.cfg.hp, self.cfg.hc
        g, r, mon = cfg.outer_loop, self.regime.regime, RotorMonitor
        c = np.empty(kernels.N_CONSTS)
        for index, value in ((kernels.C_TS, self.sample_time_s), (kernels.C_KX, g.kx), (kernels.C_KP, g.kp),
                             (kernels.C_KI, g.ki), (kernels.C_MAX_INTEGRAL, g.max_integral_ft),
                             (kernels.C_MAX_HORIZONTAL, g.max_horizontal_correction_ft_s),
                             (kernels.C_MAX_VERTICAL, g.max_vertical_correction_ft_s),
                             (kernels.C_MAX_RATE, g.max_heading_rate_rad_s), (kernels.C_MAX_BANK, g.max_bank_rad),
                             (kernels.C_G, G_FT_S2), (kernels.C_FADE_START, r.fade_start_fps),
                             (kernels.C_FADE_END, r.fade_end_fps), (kernels.C_RESTART, r.restart_fps),
                             (kernels.C_FLOOR_RPM, r.floor_rpm), (kernels.C_MAX_RPM, r.max_rpm),
                             (kernels.C_RPM_TO_RAD_S, RPM_TO_RAD_S), (kernels.C_ROTOR_MAX, ROTOR_MAX_RAD_S),
                             (kernels.C_TURNING_LIMIT, self.regime.turning_limit_fps), (kernels.C_SPIN_UP, SPIN_UP_S),
                             (kernels.C_MIN_COMMAND, mon.MIN_COMMAND_RAD_S), (kernels.C_MONITOR_FLOOR, mon.FLOOR),
                             (kernels.C_MONITOR_GAIN, mon.GAIN), (kernels.C_MONITOR_TOLERANCE, mon.TOLERANCE),
                             (kernels.C_FILTER, cfg.disturbance_filter),
                             (kernels.C_LIMIT, math.radians(cfg.attitude_limit_deg))):
            c[index] = value
        self._consts = c
        self._bounds_base = effector_bounds((0.0, 0.0))
        grid = self.lpv.grid
        self._axes = tuple(np.asarray(a, dtype=float) for a in (grid.u_fps, grid.w_fps, grid.turn_rate_rps,
                                                                  grid.altitude_ft))
        self._input_weights((0.0, 0.0))
        self._sampled = all(hasattr(self.reference, a) for a in ("ts", "pos", "vel", "psi", "psi_dot"))
        self._offsets = kernels.work_offsets(hp, hc)
        self._w = np.zeros(self._offsets[-1])
        self._regime_state = np.array([-1.0, -math.inf])
        self._a_con = np.zeros((self.n + 2 * hp, self.n))
        self._a_con[: self.n] = self.qp.lower_tri
        self._fault_arrays: tuple = (None, None)
        self._measured = type(self.monitor) is RotorMonitor  # the sensors' monitor runs compiled

    def _input_weights(self, shares: tuple[float, float]) -> None:
        """The input terms at these regime shares as ``CondensedQP._input_terms`` builds them (diagonals)."""
        cfg, hp, hc = self.cfg, self.cfg.hp, self.cfg.hc
        su = np.asarray(cfg.input_scale)
        self._qu, self._qdu = cfg.input_weights(shares) / su**2, cfg.rate_weights(shares) / su**2
        self._tq = np.zeros((hc * N_U, N_U))
        rows = np.arange(hc * N_U)
        self._tq[rows, rows % N_U] = np.repeat(np.array([hp - j for j in range(hc)], dtype=float), N_U) * \
            np.tile(self._qu, hc)

    def _condense_compiled(self, Ad: np.ndarray, Bd: np.ndarray, shares: tuple[float, float]) -> None:
        cfg, hp, hc, n = self.cfg, self.cfg.hp, self.cfg.hc, self.n
        qy0 = self.qp.qy0 * cfg.output_weight_factors(shares)
        if cfg.regime_dependent_inputs:
            self._input_weights(shares)
        m = {"Phi": np.empty((hp * N_X, N_X)), "Psi": np.empty((hp * N_X, N_U)), "Lam": np.empty((hp * N_X, N_X)),
             "M": np.empty((hp * N_X, n)), "H": np.empty((n, n))}
        a_con = self._a_con.copy()
        kernels.condense(Ad, Bd, qy0, self._qu, self._qdu, self.qp.counts, hp, hc, m["Phi"], m["Psi"], m["Lam"],
                         m["M"], m["H"], a_con[n:])
        self._qy = np.tile(qy0, hp)
        self._m = m
        self.solver.update_matrices(m["H"], a_con)

    def _reference_arrays(self, t_s: float):
        """The reference's sample index and arrays (the whole flight's when sampled, else this step's)."""
        ref = self.reference
        if self._sampled:
            return int(round(t_s / ref.ts)), ref.pos, ref.vel, ref.psi, ref.psi_dot
        point = ref.sample(t_s)
        vel, psi, psi_dot = ref.preview(t_s, self.cfg.hp)
        return (0, np.asarray(point.position_ned_ft, dtype=float)[None, :],
                np.vstack((np.asarray(point.velocity_ned_ft_s, dtype=float)[None, :], vel)),
                np.r_[point.psi_rad, psi], np.r_[point.psi_dot_rad_s, psi_dot])

    def _fault_vectors(self, faults: list[EffectorFaultModel]):
        """The faults as arrays (index, scale, stuck), rebuilt when they change."""
        if self._fault_arrays[0] is None or self._fault_arrays[0] != faults:
            self._fault_arrays = (faults, (np.array([f.index for f in faults], dtype=np.int64),
                                           np.array([f.scale for f in faults], dtype=float),
                                           np.array([f.stuck for f in faults], dtype=np.bool_)))
        return self._fault_arrays[1]

    def _reset_compiled(self) -> None:
        """After ``reset``: the previous command, plan and estimate live in the work array."""
        w = self._w
        w[:] = 0.0
        w[kernels.W_UPREV:kernels.W_UPREV + N_U] = self.u_prev
        self.u_prev = w[kernels.W_UPREV:kernels.W_UPREV + N_U]
        self.d = w[kernels.W_D:kernels.W_D + N_X]
        self.plan = w[self._offsets[0]:self._offsets[1]]
        self._regime_state[:] = (-1.0, -math.inf)
        self._x_prev_view = w[kernels.W_XPREV:kernels.W_XPREV + N_X]

    def _update_compiled(self, t_s: float, measurement) -> np.ndarray:
        cfg, w, reg = self.cfg, self._w, self._regime_state
        if self.u_prev is None:
            self.reset(measurement)
        k, pos, vel, psi_ref, psi_dot_ref = self._reference_arrays(t_s)
        low = kernels.begin_step(k, t_s, measurement.state, measurement.euler_rad, measurement.wind_ned_ft_s,
                                 measurement.effectors, pos, vel, psi_ref, psi_dot_ref, self._consts,
                                 self.position_integral, reg, self.monitor.effectiveness if self._measured else w,
                                 self._measured, *self._bounds_base, w)
        tracker = self.regime
        tracker.stopped, tracker.restart_time_s = bool(reg[0]), float(reg[1])
        vx, vz = float(w[kernels.W_CMD]), float(w[kernels.W_CMD + 2])
        alt = measurement.altitude_ft
        moved = math.inf if self._m is None else math.hypot(vx - self._model_p[0], vz - self._model_p[1],
                                                              (alt - self._model_p[2]) / MODEL_UPDATE_FT_PER_FPS)
        refresh = moved > cfg.model_update_fps or (self._model_age >= cfg.model_update_max_steps
                                                   and moved > 0.1 * cfg.model_update_fps)
        if self._measured:
            faults = self._faults_seen(self.monitor.faulted(), refresh) if low or self._model_faults else \
                self._model_faults
        else:
            faults = self._known_faults(t_s, measurement, refresh)
        if refresh or faults != self._model_faults or tracker.stopped != self._model_stopped:
            self._update_model(vx, vz, faults, alt)
        self._model_age += 1
        m = self._m
        kernels.step_vectors(k, float(measurement.euler_rad[2]), alt, self._consts, reg, *self._axes, self._trims,
                             *self._fault_vectors(faults), self.x_prev is not None, vel, psi_ref, psi_dot_ref,
                             self._z_w, m["Phi"], m["Psi"], m["Lam"], m["M"], self._qy, self._tq, cfg.hp, cfg.hc, w)
        o_plan, o_q, o_l, o_u, o_warm, end = self._offsets
        t0 = time.perf_counter()
        res = self.solver.solve(w[o_q:o_l], w[o_l:o_u], w[o_u:o_warm], w[o_warm:end])
        self.statistics.solve_time_s.append(time.perf_counter() - t0)
        self.statistics.iterations.append(res.iterations)
        sol = res.x
        if kernels.finish_step(w if sol is None else sol, res.solved and sol is not None, self._Ad, self._Bd, cfg.hp,
                               cfg.hc, w):
            self.statistics.fallbacks += 1
        self.x_prev = self._x_prev_view
        return w[kernels.W_UPREV:kernels.W_UPREV + N_U].copy()

    def _references(self, t_s: float, ref, cmd, psi: float, x_trim: np.ndarray) -> np.ndarray:
        """(hp, 8) output references over the horizon: the outer loop's commands along the reference's preview.

        The position and heading corrections of the outer loop are held; the reference's own velocity, heading
        and heading rate are previewed (``Reference.preview``).  Velocities are taken in
        the heading frame the reference turns to over the horizon, then to body axes at the trim pitch and the
        coordinated-turn bank (``turn_reference_states``).
        """
        hp = self.cfg.hp
        gains = self.cfg.outer_loop
        vel, psi_ref, psi_dot_ref = self.reference.preview(t_s, hp)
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
        # wing-borne, a turn's load factor 1/cos(phi) is carried by angle of attack: dw = g (n - 1) / -Z_w
        wing = 1.0 - self.regime.regime.lift_fraction(math.hypot(vh[0, 0], vh[0, 2]))
        if wing <= 0.0:  # below the fade band the rotors carry it (and the MPC's pitch weight is the hover one)
            return turn_reference_states(x_trim, vh, psi_dot, phi)
        extra_w = wing * G_FT_S2 * (1.0 / np.cos(phi) - 1.0) / max(-self._z_w, 1e-3)
        return turn_reference_states(x_trim, vh, psi_dot, phi, turn_pitch_rad(float(x_trim[3]), vh, phi, extra_w))

    def update(self, t_s: float, measurement) -> np.ndarray:
        if self.compiled:
            return self._update_compiled(t_s, measurement)
        cfg = self.cfg
        ref = self.reference.sample(t_s)
        x8 = lpv_state(measurement.state, measurement.euler_rad, measurement.air_velocity_body_ft_s)
        psi = float(measurement.euler_rad[2])
        cmd = outer_loop(cfg.outer_loop, measurement.position_ned_ft, psi, ref, self.position_integral,
                         self.sample_time_s)
        cmd = air_relative(cmd, psi, measurement.wind_ned_ft_s)  # the model, trim and references through the air
        vx, vy, vz = cmd.velocity_heading_ft_s
        if self.u_prev is None:
            self.reset(measurement)
        # the model: at the commanded flight condition, refreshed when it has moved enough
        airspeed = measurement.airspeed_ft_s
        rotor_range = self.regime.update(t_s, airspeed)
        alt = measurement.altitude_ft
        moved = math.inf if self._m is None else math.hypot(vx - self._model_p[0], vz - self._model_p[1],
                                                              (alt - self._model_p[2]) / MODEL_UPDATE_FT_PER_FPS)
        refresh = moved > cfg.model_update_fps or (self._model_age >= cfg.model_update_max_steps
                                                   and moved > 0.1 * cfg.model_update_fps)
        faults = self._known_faults(t_s, measurement, refresh)
        if refresh or faults != self._model_faults or self.regime.stopped != self._model_stopped:
            self._update_model(vx, vz, faults, alt)
        self._model_age += 1
        # the trim (the operating point of the deviation model) follows the commanded condition every step
        at_cmd = self.lpv.weights(self.regime.scheduling_speed(vx), vz, altitude_ft=alt)
        trims = at_cmd.interpolate(self._trims)
        x_trim, u_trim = trims[:N_X], trims[N_X:]
        lo, hi, u_trim = self._bounds(rotor_range, faults, u_trim)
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
        res = self.solver.solve(q, l_all, u_all, warm)
        self.statistics.solve_time_s.append(time.perf_counter() - t0)
        self.statistics.iterations.append(res.iterations)
        sol = res.x
        if not res.solved or sol is None or not np.isfinite(sol).all():
            self.statistics.fallbacks += 1
            sol = warm
        self.plan = np.asarray(sol, dtype=float)
        u = (self.u_prev + self.plan[:N_U]).clip(lo, hi)
        self.x_prev = x_trim + self._Ad @ dx0 + self._Bd @ (u - u_trim)  # this step's prediction of the next state
        self.u_prev = u
        return u


def measurement_commands_guess(measurement) -> np.ndarray:
    """The 13 commands that reproduce the measured effector positions (the start of a flight)."""
    e = np.asarray(measurement.effectors)
    surf = e[9:14]
    flap = 0.5 * (surf[0] + surf[1])
    aileron = 0.5 * (surf[1] - surf[0])
    elevator = 0.5 * (surf[2] + surf[3])
    return np.r_[e[:9], flap, aileron, elevator, surf[4]]
