"""The gain-scheduled robust servomechanism LQR (RSLQR) baseline (the paper's augmented state space).

At every LPV grid point the linear model is augmented with the integrals of the tracking errors of the
tracked outputs ``z = [Vx, Vz, Vy, psi_dot]`` (heading frame): ``d/dt [x_i; x] = [[0, C_z], [0, A]] [x_i; x]
+ [0; B] u - [I; 0] r``; the augmented model is discretised at the sample time and a discrete LQR gain
``K = [K_i, K_x]`` computed with weights normalised by the paper's scale factors (Bryson's rule).  In
flight, gains are interpolated at the measured heading-frame velocity through the air (relative to the steady
wind the measurement gives: the LPV model's velocity); the trim feed-forward and the state reference at the
commanded one, also through the air, plus the coordinated-turn bank and rates; both at the measured altitude;
``u = u_trim - K_x dx - K_i x_i``,
clipped to the effector bounds; the integrators are clamped (anti-windup): trims often sit on a bound (the
rear rotors on their 550 RPM floor near 140 ft/s), so freezing them on saturation would disable them.

The lift rotors follow the rotor regime (``guamtune.vehicle.regime``) at the measured airspeed: within its
floor and fading ceiling while they turn; stopped, they are not allocated: commanded exactly 0, the gains and the
trim are scheduled on wing-borne grid points only (``RotorRegimeTracker.scheduling_speed``), and at the grid
points where the trim has them at rest their columns of ``B`` are zeroed, so their gain rows are 0.  A restarting
rotor comes back from rest through its spin-up (its effectiveness is not measured for ``regime.SPIN_UP_S``).  Wing-borne
the path is held by pitch, bank and heading, not by sideslip: the weight of the lateral-velocity integral fades
with the rotors' share of the lift to ``WING_BORNE_VY_INTEGRAL`` of its value (with the full weight, the
sideslip it asks for excites a growing Dutch roll at 185 ft/s).  With ``wing_borne_turns: coordinated`` (the
default) the wing-borne share of the flight (``1 - lift_fraction`` of the airspeed) also turns the outer loop's
heading rate onto the course (``guamtune.control.outer_loop``) and replaces, by that share, the lateral velocity
command by the one of zero sideslip at the trim pitch and the turn's bank, ``Vy = -tan(phi) (sin(theta) Vx +
cos(theta) Vz)``: in a banked turn at angle of attack the nose points into the turn and the wing flies without
sideslip (``sideslip``: heading held on the reference's, any lateral velocity tracked, by sideslip).

The state reference carries the reference's own attitude rates: the roll rate of its coordinated-turn bank, the
pitch rate of the trim pitch along it (the rotors' hand-over asks up to 6 deg more pitch within 2.5 ft/s) and,
wing-borne, the rate of the nose's lead on the course (the bank's at angle of attack, the crab angle's in wind)
in the heading rate; without them the attitude lags the path by the loop's
response.  Rotor-borne, what the pusher cannot give (its command beyond a bound, e.g. at rest when decelerating to
hover: it cannot brake) is asked of the pitch, ``dtheta = -atan(du/dt lost / g)``, fading with the rotors' share
as the trim pitch does, since only the rotors' thrust tilts with the pitch without climbing.


What it knows of faults is its ``fault_knowledge`` (``guamtune.control.knowledge``).  ``measured`` (the
default): like any allocator with effector monitoring, it divides each rotor's command by that rotor's measured
effectiveness (measured over commanded speed, filtered: ``RotorMonitor``), so that a rotor turning slower than
commanded still delivers the speed the control law asks for, within its command limit; ``estimated``: by the
estimator's (``EffectivenessEstimator``, from the motion); ``declared``: it divides
by the declared factor of a rotor's fault while it lasts (its speed gain: ``EffectorFaultModel.of``; no lower than
the monitor's floor, so a dead rotor is taken as the sensors would show it); ``none`` (the paper's baseline): no
division.
No gain is redesigned in any mode.  Division alone cannot help a rotor that even at its full command turns slower
than the law asks (N7 at 25% reaches 400 RPM of the ~900 of a hover): that shortfall is redistributed
(``redistribute_rotor_shortfall``) over the other lift rotors, so that together they still make the vertical force
and the roll, pitch and yaw moments the law asks for (the LPV model's B at the scheduling point); without it the
lost moments are made up only by the state errors they cause (a nose-down pitch offset that tilts the lift forward
and idles the pusher, then a pitch-down divergence in the transition: N7 at 0% and 25% on all_regime).

A step runs compiled (``guamtune.control.rslqr_kernels``: one numba call on arrays set up with the controller; the
``estimated`` knowledge's estimator stays numpy); ``compiled=False`` runs ``update_reference``, the numpy execution
it is tested against (the same commands, to rounding; bit for bit on this project's machines).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
from scipy.linalg import solve_discrete_are

from guamtune.control import rslqr_kernels as kernels
from guamtune.control.knowledge import DEFAULT_FAULT_KNOWLEDGE, FAULT_KNOWLEDGE, RotorMonitor, rotor_monitor
from guamtune.control.outer_loop import OUTER_GAIN_NAMES, OUTER_LOOP_PARAMETERS, OuterLoopGains, Reference, \
    add_top_gain, air_relative, heading_rotation, outer_loop, outer_loop_values
from guamtune.control.parameters import Parameter, parameter_table, read_parameters
from guamtune.control.tracking import lpv_state, tracked_jacobian, tracked_outputs, turn_reference_states
from guamtune.io.strict_yaml import Section
from guamtune.simulation.kinematics import dcm_body_to_ned
from guamtune.trim.linearize import discretize
from guamtune.trim.lpv import LPVModel
from guamtune.units import G_FT_S2, RPM_TO_RAD_S
from guamtune.vehicle.envelope import INPUT_SCALE, OUTPUT_SCALE, ROTOR_MAX_RAD_S, effector_bounds
from guamtune.vehicle.regime import REGIME, SPIN_UP_S, RotorRegime, RotorRegimeTracker

#: Normalisation of the integrated tracking errors: ft (velocity integrals) and rad (heading).
INTEGRAL_SCALE = np.array([10.0, 5.0, 10.0, math.radians(10.0)])
#: Wing-borne fraction of the lateral-velocity integral's weight (see the module docstring).
WING_BORNE_VY_INTEGRAL = 0.1
#: The rows of the LPV model's B a lift rotor's shortfall is made up in: w, q, p, r (vertical force, pitch, roll
#: and yaw moments; states ``[u, w, q, theta, v, p, r, phi]``).
LIFT_ROWS = [1, 2, 5, 6]


def redistribute_rotor_shortfall(u: np.ndarray, lo: np.ndarray, hi: np.ndarray, effectiveness: np.ndarray,
                                 B: np.ndarray) -> np.ndarray:
    """The lift-rotor speeds ``u[:8]`` the law asks for, with what the faulted ones cannot deliver made up by the others.

    A lift rotor delivers ``effectiveness`` times its command, so at most ``hi * effectiveness``: the part of its
    demand beyond (its shortfall, zero for a rotor at full effectiveness or within reach) is given to the rotors with
    no shortfall and within their bounds, as the least change (minimum norm) of their speeds that makes the same
    ``B[LIFT_ROWS]`` effect; the faulted rotors are asked for what they can deliver.  Rotors stopped (bounds 0, 0)
    take no share.  Speeds are delivered speeds (the caller divides by the effectiveness), rad/s.
    """
    want = np.clip(u[:8], lo[:8], hi[:8])
    can = np.clip(want, lo[:8] * effectiveness[:8], hi[:8] * effectiveness[:8])
    short = want - can
    faulted = np.abs(short) > 1e-9
    if not faulted.any():
        return u
    free = ~faulted & (want > lo[:8]) & (want < hi[:8])
    out = u.copy()
    out[:8][faulted] = can[faulted]
    if free.any():
        b = B[LIFT_ROWS, :8]
        out[:8][free] = want[free] + np.linalg.pinv(b[:, free]) @ (b[:, faulted] @ short[faulted])
    return out


@dataclass(frozen=True)
class RSLQRDesign:
    """Design weights (relative, on normalised variables) and the sample time."""

    sample_time_s: float = 0.05
    integral_weights: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0)
    state_weights: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    input_weights: tuple[float, ...] = (1.0,) * 13
    outer_loop: OuterLoopGains = field(default_factory=OuterLoopGains)
    integral_limit: tuple[float, ...] = (200.0, 100.0, 200.0, 2.0)
    fault_knowledge: str = DEFAULT_FAULT_KNOWLEDGE
    wing_borne_turns: str = "coordinated"

    @classmethod
    def from_section(cls, sec: Section) -> "RSLQRDesign":
        """The design of a controller file's ``rslqr:`` mapping: every key declared (``RSLQR_PARAMETERS``), every
        value finite, of its type and within its range."""
        kw = read_parameters(sec, RSLQR_PARAMETERS)
        outer = outer_loop_values(sec.section("outer_loop"))
        for name in OUTER_GAIN_NAMES:
            if name in kw:
                add_top_gain(sec, name, kw.pop(name), outer)
        for vector, entries in WEIGHT_ENTRIES.items():
            given = [name for name in entries if name in kw]
            if given and vector in kw:
                sec.fail(given[0], f"sets entries of '{vector}', which is given too: give one of them")
            weights = list(kw.get(vector, getattr(_DEFAULT, vector)))
            for name in given:
                value = kw.pop(name)
                for i in entries[name]:
                    weights[i] = value
            if given:
                kw[vector] = tuple(weights)
        if outer:
            kw["outer_loop"] = OuterLoopGains(**outer)
        sec.done([*RSLQR_PARAMETERS, "outer_loop"])
        return cls(**kw)


_DEFAULT = RSLQRDesign()
#: Scalar weights (the variables a search may vary): each sets entries of a weight vector (their indices), which a
#: file then does not give too.  The input weights in three groups: lift rotors, pusher, surfaces.
WEIGHT_ENTRIES: dict[str, dict[str, tuple[int, ...]]] = {
    "integral_weights": {f"wi_{n}": (i,) for i, n in enumerate(("vx", "vz", "vy", "psi_dot"))},
    "state_weights": {f"w_{n}": (i,) for i, n in enumerate(("u", "w", "q", "theta", "v", "p", "r", "phi"))},
    "input_weights": {"r_lift": tuple(range(8)), "r_pusher": (8,), "r_surfaces": (9, 10, 11, 12)},
}
_WEIGHT_DOCS = {"integral_weights": "the {} error integral", "state_weights": "the {} error",
                "input_weights": "the {} commands"}
_GROUP_DOCS = {"r_lift": "lift rotors N1..N8", "r_pusher": "pusher N9", "r_surfaces": "surfaces"}
#: Every key of a controller file's ``rslqr:`` mapping but ``outer_loop`` (and so every parameter a search may
#: vary or fix).
RSLQR_PARAMETERS: dict[str, Parameter] = parameter_table([
    Parameter("sample_time_s", "number", 0.005, 0.2, default=_DEFAULT.sample_time_s, unit="s",
              doc="control period (and of the discretised design)"),
    Parameter("integral_weights", "vector", 0.0, default=_DEFAULT.integral_weights, length=4,
              doc="LQR weights of the Vx, Vz, Vy, psi_dot error integrals (normalised)"),
    Parameter("state_weights", "vector", 0.0, default=_DEFAULT.state_weights, length=8,
              doc="LQR weights of u, w, q, theta, v, p, r, phi (normalised)"),
    Parameter("input_weights", "vector", 0.0, default=_DEFAULT.input_weights, lower_open=True, length=13,
              doc="LQR weights of N1..N9, flap, aileron, elevator, rudder (normalised; R must be invertible)"),
    Parameter("integral_limit", "vector", 0.0, default=_DEFAULT.integral_limit, unit="[ft, ft, ft, rad]",
              length=4, doc="clamp of the error integrals (anti-windup)"),
    *(Parameter(name, "number", 0.0, default=getattr(_DEFAULT, vector)[idx[0]], lower_open=vector == "input_weights",
                doc=f"LQR weight of {_WEIGHT_DOCS[vector].format(_GROUP_DOCS.get(name, name.split('_', 1)[1]))} "
                    f"(entries of {vector})")
      for vector, entries in WEIGHT_ENTRIES.items() for name, idx in entries.items()),
    *(OUTER_LOOP_PARAMETERS[name] for name in OUTER_GAIN_NAMES),
    FAULT_KNOWLEDGE,
    Parameter("wing_borne_turns", "choice", default=_DEFAULT.wing_borne_turns, choices=("coordinated", "sideslip"),
              doc="wing-borne: turn the course, without sideslip (coordinated), or hold the heading by sideslip"),
])


@dataclass(frozen=True)
class RSLQRGains:
    """Gains on the LPV grid: ``K[i_u, i_w, i_turn, i_alt]`` is (13, 12) acting on ``[x_i (4), dx (8)]``."""

    K: np.ndarray
    design: RSLQRDesign


def design_rslqr(lpv: LPVModel, design: RSLQRDesign = RSLQRDesign(), regime: RotorRegime = REGIME) -> RSLQRGains:
    """Discrete LQR of the integral-augmented model at every grid point."""
    ts = design.sample_time_s
    Q0 = np.diag(np.r_[np.asarray(design.integral_weights) / INTEGRAL_SCALE**2,
                       np.asarray(design.state_weights) / OUTPUT_SCALE**2])
    R = np.diag(np.asarray(design.input_weights) / INPUT_SCALE**2)
    K = np.zeros(lpv.grid.shape + (13, 12))
    for idx in np.ndindex(*lpv.grid.shape):
        Q = Q0.copy()
        lift = regime.lift_fraction(float(np.hypot(lpv.grid.u_fps[idx[0]], lpv.grid.w_fps[idx[1]])))
        Q[2, 2] *= WING_BORNE_VY_INTEGRAL + (1.0 - WING_BORNE_VY_INTEGRAL) * lift  # the Vy integral
        A, B, x0 = lpv.A[idx], lpv.B[idx], lpv.x_trim[idx]
        Aa = np.zeros((12, 12))
        Aa[:4, 4:] = tracked_jacobian(x0)
        Aa[4:, 4:] = A
        Ba = np.zeros((12, 13))
        Ba[4:, :] = B
        Ba[4:, :8][:, lpv.u_trim[idx][:8] == 0.0] = 0.0  # rotors at rest are not allocated
        Phi, Gam = discretize(Aa, Ba, ts)
        P = solve_discrete_are(Phi, Gam, Q, R)
        K[idx] = np.linalg.solve(R + Gam.T @ P @ Gam, Gam.T @ P @ Phi)
    return RSLQRGains(K=K, design=design)


class RSLQRController:
    """The scheduled RSLQR with the outer loop, following ``reference`` (a ``Reference``; one sampled on the controller's
    grid, with ``rows(t_s)`` and the arrays ``pos``, ``vel``, ``psi``, ``psi_dot`` as ``SampledReference``, is read by the
    compiled step directly).  ``compiled`` (chosen before the first step): the step in ``rslqr_kernels``, which keeps
    the integrators and the rotor regime in its own memory (``xi`` and ``position_integral`` are views of it), else
    ``update_reference``."""

    def __init__(self, lpv: LPVModel, gains: RSLQRGains, reference: Reference, regime: RotorRegime = REGIME,
                 faults: Sequence[Any] = (), compiled: bool = True):
        self.lpv, self.gains, self.reference = lpv, gains, reference
        self.sample_time_s = gains.design.sample_time_s
        self.regime = RotorRegimeTracker(regime)
        self.regime.turning_limit_fps = lpv.turning_speed_limit_fps()
        self.xi = np.zeros(4)
        self.last_command: np.ndarray | None = None  # for the rotor monitor
        self.knowledge = gains.design.fault_knowledge
        self.faults = tuple(faults) if self.knowledge == "declared" else ()  # EffectorFaultModel
        self.monitor = rotor_monitor(self.knowledge, lpv, self.sample_time_s) or RotorMonitor()
        self.effectiveness = self.monitor.effectiveness  # what the rotor commands are divided by
        self.position_integral = np.zeros(3)
        self._xi_limit = np.asarray(gains.design.integral_limit)
        # the trims and d(du/dt)/dN9 on the grid, stacked: one interpolation for the three; the trim pitch alone
        self._trims = np.concatenate((lpv.x_trim, lpv.u_trim, lpv.B[..., 0, 8, None]), axis=-1)
        self._theta_trim = np.ascontiguousarray(lpv.x_trim[..., 3])
        self._wing_borne = 1.0 if gains.design.wing_borne_turns == "coordinated" else 0.0
        self.compiled = compiled
        if compiled:
            self._set_up_kernel()

    def _set_up_kernel(self) -> None:
        """The compiled step's arrays (``rslqr_kernels``): the gains and trims on the grid as one table, the
        constants, the reference's samples, the state (``xi`` and ``position_integral`` become views of it)."""
        lpv, design = self.lpv, self.gains.design
        K = self.gains.K
        grid = lpv.grid.shape
        b_lift = lpv.B[..., LIFT_ROWS, :8].reshape(grid + (32,))
        self._table = np.ascontiguousarray(np.concatenate(
            (K[..., 4:].reshape(grid + (104,)), K[..., :4].reshape(grid + (52,)), self._trims, b_lift), axis=-1))
        axes = (lpv.grid.u_fps, lpv.grid.w_fps, lpv.grid.turn_rate_rps, lpv.grid.altitude_ft)
        self._axes = np.full((4, max(len(a) for a in axes)), np.inf)
        for i, a in enumerate(axes):
            self._axes[i, :len(a)] = a
        lo, hi = effector_bounds((0.0, 0.0))
        self._p = kernels.parameters(
            self.sample_time_s, G_FT_S2, design.outer_loop, self._wing_borne, self.regime.regime, ROTOR_MAX_RAD_S,
            RPM_TO_RAD_S, self.regime.turning_limit_fps, SPIN_UP_S, RotorMonitor, self.knowledge,
            [len(a) for a in axes], self._xi_limit, lo, hi)
        self._faults = np.array([[f.index, f.scale, float(f.stuck), f.start_time_s, f.stop_time_s]
                                 for f in self.faults], dtype=float).reshape(-1, 5)
        self._mem = np.zeros(kernels.MEM_SIZE)
        self._mem[kernels.MEM_RESTART_S] = -math.inf
        self.xi = self._mem[kernels.MEM_XI:kernels.MEM_XI + 4]
        self.position_integral = self._mem[kernels.MEM_POSITION_INTEGRAL:kernels.MEM_POSITION_INTEGRAL + 3]
        self._work = np.zeros(kernels.WORK_SIZE)
        self._cells = np.zeros((kernels.MAX_CELLS, 4), dtype=np.int64)
        self._cell_w = np.zeros(kernels.MAX_CELLS)
        rows = getattr(self.reference, "rows", None)
        if rows is not None:  # sampled on a grid (SampledReference): the kernel reads its rows
            r = self.reference
            self._ref_rows = rows
            self._ref = np.ascontiguousarray(np.column_stack((r.pos, r.vel, r.psi, r.psi_dot)), dtype=float)
        else:  # any other Reference: its point and next sample copied in every step
            self._ref_rows = None
            self._ref = np.zeros((2, kernels.REF_COLUMNS))

    def reset(self, measurement) -> None:
        self.xi[:] = 0.0
        self.monitor.reset()
        limit = self.regime.turning_limit_fps
        self.regime = RotorRegimeTracker(self.regime.regime)
        self.regime.turning_limit_fps = limit
        if self.compiled:
            self._mem[kernels.MEM_STOPPED], self._mem[kernels.MEM_RESTART_S] = 0.0, -math.inf

    def stats(self) -> dict[str, float]:
        """No solver, no statistics."""
        return {}

    def _know_rotors(self, t_s: float, measurement) -> None:
        """Each rotor's effectiveness as the controller knows it (``fault_knowledge``); lift rotors stopped or
        spinning up (``RotorRegimeTracker.resting``) are not measured (nor estimated)."""
        if self.knowledge in ("measured", "estimated"):
            self.monitor.observe(t_s, measurement, self.last_command, self.regime)
        elif self.knowledge == "declared":
            self.effectiveness[:] = 1.0
            for f in self.faults:  # a dead rotor (scale 0) as the sensors would show it: at the monitor's floor
                if f.start_time_s <= t_s + 1e-9 < f.stop_time_s and not f.stuck:
                    self.effectiveness[f.index] = max(f.scale, self.monitor.FLOOR)

    def _reference_motion(self, t_s: float, ref, psi_rad: float, velocity_heading_ft_s: np.ndarray,
                          theta_trim_rad: float, wind_ned_ft_s: np.ndarray,
                          altitude_ft: float) -> tuple[np.ndarray, np.ndarray, float]:
        """The reference's coordinated-turn bank and crab angle (its air velocity's direction less its ground
        velocity's; rad) now and at the next sample, and the rate of the trim pitch along it (rad/s, the commanded
        velocity moved by the reference's change): fed forward as the roll, pitch and heading rates of turn entries,
        turns in wind, climbs and the rotors' hand-over, lest the attitude lag the path."""
        vel, _, psi_dot = self.reference.preview(t_s, 1)
        v = np.array([ref.velocity_ned_ft_s, vel[0]])
        air = v - wind_ned_ft_s
        banks = np.arctan(np.hypot(v[:, 0], v[:, 1]) * np.array([ref.psi_dot_rad_s, psi_dot[0]]) / G_FT_S2)
        crabs = np.arctan2(air[:, 1] * v[:, 0] - air[:, 0] * v[:, 1], air[:, 0] * v[:, 0] + air[:, 1] * v[:, 1])
        vx, _, vz = velocity_heading_ft_s + heading_rotation(psi_rad) @ (vel[0] - ref.velocity_ned_ft_s)
        theta_next = self.lpv.weights(self.regime.scheduling_speed(vx), vz,
                                      altitude_ft=altitude_ft).interpolate(self._theta_trim)
        return banks, crabs, (theta_next - theta_trim_rad) / self.sample_time_s

    def update(self, t_s: float, measurement) -> np.ndarray:
        """The 13 commands at this sample: compiled (``rslqr_kernels``) or, with ``compiled=False``, by the numpy
        reference (``update_reference``)."""
        if not self.compiled:
            return self.update_reference(t_s, measurement)
        if self._ref_rows is not None:
            k, k_next = self._ref_rows(t_s)
        else:
            k, k_next = 0, 1
            self._copy_reference(t_s)
        status = kernels.step(t_s, k, k_next, measurement.state, measurement.euler_rad, measurement.effectors,
                              measurement.wind_ned_ft_s, self._ref, self._axes, self._table, self._faults, self._p,
                              self._mem, self.effectiveness, self._work, self._cells, self._cell_w)
        if status == kernels.NEEDS_ESTIMATE:
            status = self._sample_estimator(t_s, measurement)
        if status == kernels.NEEDS_REDISTRIBUTION:
            kernels.redistribute_and_finish(self._p, self._mem, self.effectiveness, self._work, self._table,
                                            self._cells, self._cell_w)
        u = self._work[kernels.WORK_U:kernels.WORK_U + 13].copy()
        self.last_command = u
        return u

    def _copy_reference(self, t_s: float) -> None:
        """The reference's point now and its next sample as the kernel's two rows."""
        ref = self.reference.sample(t_s)
        vel, _, psi_dot = self.reference.preview(t_s, 1)
        self._ref[0, :3], self._ref[0, 3:6] = ref.position_ned_ft, ref.velocity_ned_ft_s
        self._ref[0, 6], self._ref[0, 7] = ref.psi_rad, ref.psi_dot_rad_s
        self._ref[1, 3:6], self._ref[1, 7] = vel[0], psi_dot[0]

    def _sample_estimator(self, t_s: float, measurement) -> int:
        """What the kernel leaves to numpy: the estimator's sample (with the regime the kernel keeps); then the rest
        of the step, as far as the kernel's ``after_knowledge`` takes it."""
        self.regime.stopped = bool(self._mem[kernels.MEM_STOPPED])
        self.regime.restart_time_s = float(self._mem[kernels.MEM_RESTART_S])
        self.monitor.observe(t_s, measurement, self.last_command, self.regime)
        return kernels.after_knowledge(self._p, self._mem, self.effectiveness, self._work)

    def update_reference(self, t_s: float, measurement) -> np.ndarray:
        """``update`` in numpy: the reference the compiled step is tested against."""
        ref = self.reference.sample(t_s)
        x8 = lpv_state(measurement.state, measurement.euler_rad, measurement.air_velocity_body_ft_s)
        psi = float(measurement.euler_rad[2])
        airspeed = measurement.airspeed_ft_s
        wing_borne = self._wing_borne * (1.0 - self.regime.regime.lift_fraction(airspeed))
        velocity_ned = dcm_body_to_ned(measurement.quaternion) @ measurement.velocity_body_ft_s
        cmd = outer_loop(self.gains.design.outer_loop, measurement.position_ned_ft, psi, ref, self.position_integral,
                         self.sample_time_s, velocity_ned, wing_borne)
        cmd = air_relative(cmd, psi, measurement.wind_ned_ft_s)  # tracked, scheduled and trimmed through the air
        z = tracked_outputs(x8)
        rotor_range = self.regime.update(t_s, airspeed)
        vx, vy, vz = cmd.velocity_heading_ft_s
        alt = measurement.altitude_ft
        at_z = self.lpv.weights(self.regime.scheduling_speed(z[0]), z[1], altitude_ft=alt)
        K = at_z.interpolate(self.gains.K)
        at_cmd = self.lpv.weights(self.regime.scheduling_speed(vx), vz, altitude_ft=alt)
        trims = at_cmd.interpolate(self._trims)
        x_trim, u_trim, pusher_b = trims[:8], trims[8:21], trims[21]
        banks, crabs, theta_dot = self._reference_motion(t_s, ref, psi, cmd.velocity_heading_ft_s, float(x_trim[3]),
                                                        measurement.wind_ned_ft_s, alt)
        psi_dot = cmd.psi_dot_rad_s
        if wing_borne > 0.0:  # no sideslip: the nose into the turn (see the module docstring)
            theta = float(x_trim[3])
            lift_axis = math.sin(theta) * vx + math.cos(theta) * vz  # the body z velocity before the bank
            vy += wing_borne * (-math.tan(cmd.phi_rad) * lift_axis - vy)
            # the nose leads the course by the crab angle and atan(tan(phi) lift_axis / Vx): their rates turn the
            # heading with the course
            lead = crabs + np.arctan(np.tan(banks) * lift_axis / max(vx, 1.0))
            psi_dot += wing_borne * (lead[1] - lead[0]) / self.sample_time_s
        z_ref = np.array([vx, vz, vy, psi_dot])
        x_ref = turn_reference_states(x_trim, np.array([vx, vy, vz]), psi_dot, cmd.phi_rad)[0]
        x_ref[5] += (banks[1] - banks[0]) / self.sample_time_s
        x_ref[2] += math.cos(cmd.phi_rad) * theta_dot
        x_ref[6] -= math.sin(cmd.phi_rad) * theta_dot
        dx = x8 - x_ref
        err = z - z_ref
        u = u_trim - K[:, 4:] @ dx - K[:, :4] @ self.xi
        lo, hi = effector_bounds(rotor_range)
        # rotor-borne, the acceleration the pusher cannot give (beyond a bound) is asked of the pitch
        deficit = pusher_b * (u[8] - min(max(u[8], lo[8]), hi[8]))
        u += K[:, 7] * (self.regime.regime.lift_fraction(airspeed) * math.atan(-deficit / G_FT_S2))
        self._know_rotors(t_s, measurement)
        if (self.effectiveness[:8] < 1.0).any():
            u = redistribute_rotor_shortfall(u, lo, hi, self.effectiveness, at_z.interpolate(self.lpv.B))
        u[:9] = u[:9].clip(lo[:9], hi[:9]) / self.effectiveness
        u = u.clip(lo, hi)  # stopped rotors: bounds (0, 0), so exactly 0
        self.xi = (self.xi + self.sample_time_s * err).clip(-self._xi_limit, self._xi_limit)
        self.last_command = u
        return u


_GAINS: dict[Any, RSLQRGains] = {}


def rslqr_controller(design: RSLQRDesign, lpv: LPVModel, reference: Reference,
                     faults: Sequence[Any] = ()) -> RSLQRController:
    """The RSLQR of ``design`` on ``lpv`` (gains designed once per LPV model and design in a process), told of the
    declared rotor ``faults`` (``EffectorFaultModel``) when its knowledge is ``declared``."""
    key = (lpv.key, design)
    if key not in _GAINS:
        _GAINS[key] = design_rslqr(lpv, design)
    return RSLQRController(lpv, _GAINS[key], reference, faults=faults)
