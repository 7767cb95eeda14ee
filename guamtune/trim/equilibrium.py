"""Trim of the Lift+Cruise for level, climbing/descending and turning flight over the whole envelope.

The vehicle has 13 effectors and 2 free attitude angles for 6 equilibrium equations, so a trim is the
minimum of a stated effector cost under the equilibrium constraints (as GUAM trims against preferred
values).  The cost, in effector units normalised by their ranges::

    J = sum_i w_i * ((e_i - pref_i) / range_i)^2

plus ``w_spread * sum_k ((N_k - mean(N)) / range)^2`` over the 8 lift rotors, so that they share the
load evenly (the sum of squares alone is nearly flat: thrust goes with the square of speed), over the
8 lift rotors (preferred 0: least rotor speed), the pusher (preferred 0), the
flap (preferred GUAM's schedule, -25 deg at hover to 0 at 50 kt), aileron, elevator, rudder (preferred
0), pitch (while the lift rotors turn: GUAM's 0.12 deg per knot up to 50 kt, 0.07 deg per knot beyond;
its weight fades with the rotors' ceiling, free when wing-borne) and roll (preferred 0).
The lift rotors follow the regime (``guamtune.vehicle.regime``): within ``[floor(V), ceiling(V)]`` while they
turn (550 RPM up to 90 ft/s, the ceiling fading from 1600 RPM to 0 across 135-155 ft/s) and stopped (exactly 0)
from the fade's end on, so that trims are continuous across the hand-over and every trim lies in a valid branch
of the polynomial model.  The pusher is off at hover.

SLSQP finds the minimum; a minimum-norm Gauss-Newton polish on the free effectors then drives the
equilibrium residual to round-off.  ``residual`` is the largest absolute acceleration of the 6-DOF at the
trim (ft/s^2 and rad/s^2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from guamtune.errors import GuamtuneInputError
from guamtune.simulation.atmosphere import standard_atmosphere
from guamtune.simulation.kinematics import quaternion_from_euler
from guamtune.simulation.plant import Plant
from guamtune.units import DEG, KNOT_FT_S, RPM_TO_RAD_S
from guamtune.vehicle.base import Vehicle
from guamtune.vehicle.envelope import HOVER_MIN_U_KT
from guamtune.vehicle.regime import REGIME, RotorRegime
from guamtune.vehicle.numbering import EFFECTOR_NAMES

#: Trim requests beyond this airspeed leave the polynomial models' identified envelope (132.6 kt).
MAX_AIRSPEED_FPS = 132.6 * KNOT_FT_S
#: The hover model's domain ends at -5.1 kt of air-relative u (GUAM's): a trim may fly backwards that far (a hover
#: in a light tailwind; ``Vehicle.min_u_fps``, further with the polynomial model's ``rearward_hold_kt``).
MIN_U_FPS = HOVER_MIN_U_KT * KNOT_FT_S
#: The rest of the trim envelope: |w| (ft/s) and |heading rate| (rad/s).
MAX_VERTICAL_SPEED_FPS = 30.0
MAX_TURN_RATE_RPS = 0.5

# indices into the 15 trim variables [phi, theta, N1..N9, flap, aileron, elevator, rudder]
_PHI, _THETA, _ROT, _N9, _FLAP = 0, 1, slice(2, 10), 10, 11
N_VARS = 15
VAR_NAMES = ("phi", "theta") + EFFECTOR_NAMES


@dataclass(frozen=True)
class TrimSchedule:
    """The stated trim cost and GUAM-like schedule (see the module docstring)."""

    regime: RotorRegime = REGIME
    theta_deg_per_kt: float = 0.12
    theta_schedule_end_fps: float = 50.0 * KNOT_FT_S
    theta_deg_per_kt_beyond: float = 0.07
    w_rotor: float = 1.0
    w_spread: float = 10.0
    w_pusher: float = 0.1
    w_flap: float = 10.0
    w_surface: float = 3.0
    w_theta: float = 1000.0
    w_phi: float = 10.0

    def rotors_on(self, airspeed_fps: float) -> bool:
        return not self.regime.stopped(airspeed_fps)

    def flap_pref_rad(self, airspeed_fps: float) -> float:
        return self.regime.flap_rad(airspeed_fps)

    def theta_pref_rad(self, airspeed_fps: float) -> float:
        """GUAM's 0.12 deg/kt up to 50 kt, then 0.07 deg/kt (the rotors' share of the lift fades before 155 ft/s)."""
        v_kt = airspeed_fps / KNOT_FT_S
        end_kt = self.theta_schedule_end_fps / KNOT_FT_S
        return (self.theta_deg_per_kt * min(v_kt, end_kt) + self.theta_deg_per_kt_beyond * max(0.0, v_kt - end_kt)) * DEG

    def theta_weight(self, airspeed_fps: float) -> float:
        """The pitch schedule binds while the lift rotors carry the vehicle and fades with their ceiling; wing-borne,
        pitch is what the wing needs."""
        return self.w_theta * self.regime.lift_fraction(airspeed_fps)


@dataclass(frozen=True)
class TrimResult:
    """A trim point: the state and the 13 effector commands ``[N1..N8, N9, flap, aileron, elevator, rudder]``."""

    success: bool
    residual: float
    message: str
    u_fps: float
    w_fps: float
    turn_rate_rps: float
    velocity_body_ft_s: np.ndarray
    rates_rad_s: np.ndarray
    phi_rad: float
    theta_rad: float
    effectors: np.ndarray
    rotors_on: bool
    rho_slug_ft3: float
    a_fps: float
    cost: float
    at_limit: tuple[str, ...] = field(default_factory=tuple)

    @property
    def airspeed_fps(self) -> float:
        return float(np.linalg.norm(self.velocity_body_ft_s))

    @property
    def state8(self) -> np.ndarray:
        """``[u, w, q, theta, v, p, r, phi]``, the LPV model's state order."""
        (u, v, w), (p, q, r) = self.velocity_body_ft_s, self.rates_rad_s
        return np.array([u, w, q, self.theta_rad, v, p, r, self.phi_rad])

    def rigid_body_state(self, psi_rad: float = 0.0) -> np.ndarray:
        """The 13 rigid-body states of the plant at this trim, at the origin."""
        x = np.zeros(13)
        x[3:6] = self.velocity_body_ft_s
        x[6:9] = self.rates_rad_s
        x[9:13] = quaternion_from_euler(self.phi_rad, self.theta_rad, psi_rad)
        return x


def body_velocity(u_h: float, w_h: float, phi: float, theta: float, v_h: float = 0.0) -> np.ndarray:
    """Heading-frame velocity ``(u_h, v_h, w_h)`` in body axes: ``Rx(phi)^T Ry(theta)^T (u_h, v_h, w_h)``."""
    cth, sth, cph, sph = math.cos(theta), math.sin(theta), math.cos(phi), math.sin(phi)
    x = cth * u_h - sth * w_h
    z = sth * u_h + cth * w_h
    return np.array([x, cph * v_h + sph * z, cph * z - sph * v_h])


def body_rates(turn_rate: float, phi: float, theta: float) -> np.ndarray:
    """Body rates of a steady turn at heading rate ``turn_rate`` (Euler rates ``(0, 0, turn_rate)``)."""
    return turn_rate * np.array([-math.sin(theta), math.sin(phi) * math.cos(theta), math.cos(phi) * math.cos(theta)])


class _TrimProblem:
    """The equilibrium equations and cost of one trim request, over the free trim variables."""

    def __init__(self, plant: Plant, u_h: float, w_h: float, turn: float, rho: float, a: float, sched: TrimSchedule,
                 v_h: float = 0.0):
        self.plant, self.u_h, self.w_h, self.turn, self.rho, self.a = plant, u_h, w_h, turn, rho, a
        self.v_h = v_h
        speed = math.sqrt(u_h * u_h + v_h * v_h + w_h * w_h)
        self.speed = speed
        self.rotors_on = sched.rotors_on(speed)
        act = plant.config.actuators
        rot_max = act.rotor_speed_limit_rad_s[1]
        pus_max = act.pusher_speed_limit_rad_s[1]
        s_lo, s_hi = act.surface_limit_rad
        self.scale = np.r_[30 * DEG, 30 * DEG, np.full(8, rot_max), pus_max, np.full(4, s_hi - s_lo)]
        rot_lo, rot_hi = sched.regime.rotor_bounds_rad_s(speed, not self.rotors_on)
        self.lift_fraction = sched.regime.lift_fraction(speed)
        lo = np.r_[-30 * DEG, -30 * DEG, np.full(8, rot_lo), 0.0, s_lo, s_lo, s_lo, s_lo]
        hi = np.r_[30 * DEG, 30 * DEG, np.full(8, min(rot_hi, rot_max)), pus_max, 0.0, s_hi, s_hi, s_hi]
        self.pref = np.zeros(N_VARS)
        self.pref[_THETA] = sched.theta_pref_rad(speed)
        self.pref[_FLAP] = sched.flap_pref_rad(speed)
        self.weight = np.r_[sched.w_phi, sched.theta_weight(speed), np.full(8, sched.w_rotor), sched.w_pusher,
                            sched.w_flap, np.full(3, sched.w_surface)]
        fixed = np.zeros(N_VARS, dtype=bool)
        self.fixed_value = np.zeros(N_VARS)
        if not self.rotors_on:
            fixed[_ROT] = True
        if speed == 0.0:
            fixed[_N9] = True
        self.free = ~fixed
        self.lo, self.hi = lo[self.free], hi[self.free]
        self.accel_scale = np.r_[np.full(3, plant.config.g_ft_s2), np.full(3, 0.1)]
        self.w_spread = sched.w_spread if self.rotors_on else 0.0

    def full(self, z: np.ndarray) -> np.ndarray:
        v = self.fixed_value.copy()
        v[self.free] = z
        return v

    def accelerations(self, z: np.ndarray) -> np.ndarray:
        v = self.full(z)
        phi, theta = v[_PHI], v[_THETA]
        x = np.zeros(13)
        x[3:6] = body_velocity(self.u_h, self.w_h, phi, theta, self.v_h)
        x[6:9] = body_rates(self.turn, phi, theta)
        x[9:13] = quaternion_from_euler(phi, theta, 0.0)
        return self.plant.rigid_body_derivative(x, v[2:], self.rho, self.a)[3:9]

    def constraint(self, z: np.ndarray) -> np.ndarray:
        return self.accelerations(z) / self.accel_scale

    def cost(self, z: np.ndarray) -> float:
        v = self.full(z)
        d = (v - self.pref) / self.scale
        spread = (v[_ROT] - v[_ROT].mean()) / self.scale[_ROT]
        return float(np.sum(self.weight * d * d) + self.w_spread * np.sum(spread * spread))

    def cost_grad(self, z: np.ndarray) -> np.ndarray:
        v = self.full(z)
        d = (v - self.pref) / self.scale
        grad = 2.0 * self.weight * d / self.scale
        grad[_ROT] += 2.0 * self.w_spread * (v[_ROT] - v[_ROT].mean()) / self.scale[_ROT] ** 2
        return grad[self.free]

    def jacobian(self, z: np.ndarray) -> np.ndarray:
        """Central differences of the scaled constraints, one-sided at a bound."""
        h = 1e-6 * self.scale[self.free]
        jac = np.empty((6, z.size))
        for j in range(z.size):
            up = min(z[j] + h[j], self.hi[j])
            dn = max(z[j] - h[j], self.lo[j])
            zu, zd = z.copy(), z.copy()
            zu[j], zd[j] = up, dn
            jac[:, j] = (self.constraint(zu) - self.constraint(zd)) / (up - dn)
        return jac

    def initial_guess(self) -> np.ndarray:
        return np.clip(self.initial_guess_full()[self.free], self.lo, self.hi)

    def initial_guess_full(self) -> np.ndarray:
        """A regime-based guess of all 15 trim variables."""
        v = self.pref.copy()
        if self.rotors_on and self.lift_fraction >= 0.5:
            v[_ROT] = 900.0 * RPM_TO_RAD_S
            v[_N9] = 0.0 if self.speed == 0.0 else min(900.0, 200.0 + 8.0 * self.speed) * RPM_TO_RAD_S
        else:  # wing-borne, or nearly: about 6 deg angle of attack on the flight path
            v[_THETA] = 6.0 * DEG - math.atan2(self.w_h, self.u_h)
            v[_N9] = 1100.0 * RPM_TO_RAD_S
        return v

    def polish(self, z: np.ndarray, tol: float) -> np.ndarray:
        """Minimum-norm Gauss-Newton steps (in range-normalised variables) on the variables off their bounds."""
        s = self.scale[self.free]
        for _ in range(30):
            r = self.accelerations(z)
            if np.max(np.abs(r)) < tol:
                break
            inner = (z > self.lo + 1e-9 * s) & (z < self.hi - 1e-9 * s)
            jac = self.jacobian(z) * self.accel_scale[:, None]
            step = np.zeros_like(z)
            js = jac[:, inner] * s[inner]
            step[inner] = -s[inner] * np.linalg.lstsq(js, r, rcond=None)[0]
            z = np.clip(z + step, self.lo, self.hi)
        return z


def trim(
    vehicle: Vehicle,
    u_fps: float,
    w_fps: float = 0.0,
    turn_rate_rps: float = 0.0,
    *,
    altitude_ft: float = 0.0,
    schedule: TrimSchedule = TrimSchedule(),
    initial: TrimResult | None = None,
    plant: Plant | None = None,
    tol: float = 1e-9,
    v_fps: float = 0.0,
) -> TrimResult:
    """Trim at heading-frame velocity ``(u_fps, v_fps, w_fps)`` (w positive down) and heading rate ``turn_rate_rps``.

    ``v_fps`` is a sideslip (the air from the side: a crosswind on a ground track along the heading).

    ``initial`` (a nearby trim) seeds the search; otherwise a regime-based guess is used, and, if that
    fails, a continuation from hover.  Requests outside the envelope raise ``GuamtuneInputError``; a trim
    that does not converge is returned with ``success=False``, the reason and the residual reached.
    """
    speed = math.hypot(u_fps, w_fps)
    min_u_fps = vehicle.min_u_fps
    if (not (min_u_fps <= u_fps <= MAX_AIRSPEED_FPS) or abs(w_fps) > MAX_VERTICAL_SPEED_FPS
            or abs(turn_rate_rps) > MAX_TURN_RATE_RPS):
        raise GuamtuneInputError(
            f"trim request u={u_fps} ft/s, w={w_fps} ft/s, turn rate={turn_rate_rps} rad/s is outside the envelope "
            f"({min_u_fps:.2f} <= u <= {MAX_AIRSPEED_FPS:.1f} ft/s, |w| <= {MAX_VERTICAL_SPEED_FPS:g} ft/s, "
            f"|turn rate| <= {MAX_TURN_RATE_RPS:g} rad/s)."
        )
    plant = plant if plant is not None else Plant(vehicle)
    _, _, rho, a = standard_atmosphere(altitude_ft)
    prob = _TrimProblem(plant, u_fps, w_fps, turn_rate_rps, rho, a, schedule, v_fps)
    starts = []
    if initial is not None and initial.rotors_on == prob.rotors_on:
        guess = np.r_[initial.phi_rad, initial.theta_rad, initial.effectors]
        # thrust goes with the square of speed: a pusher at rest has no gradient, so start it turning
        guess[_N9] = max(guess[_N9], prob.initial_guess_full()[_N9])
        starts.append(np.clip(guess[prob.free], prob.lo, prob.hi))
    starts.append(prob.initial_guess())
    if not prob.rotors_on:  # wing-borne trims have local minima with the wing near stall: try other incidences
        for alpha_deg in (3.0, 9.0):
            guess = prob.initial_guess_full()
            guess[_THETA] += (alpha_deg - 6.0) * DEG
            starts.append(np.clip(guess[prob.free], prob.lo, prob.hi))
    best = None  # the converged start of least cost, else the start of least residual
    for z0 in starts:
        z, message = _solve(prob, z0, tol)
        res = float(np.max(np.abs(prob.accelerations(z))))
        key = (res >= tol * 10, prob.cost(z) if res < tol * 10 else res)
        if best is None or key < best[3]:
            best = (z, res, message, key)
    if best[1] >= tol * 10 and initial is None and speed > 20.0:
        # continuation from a trim that converges more easily
        step = 20.0 if prob.rotors_on else -20.0
        anchor = 0.0 if prob.rotors_on else schedule.regime.fade_end_fps + 20.0
        path = np.arange(anchor, u_fps, step) if step > 0 else np.arange(anchor, u_fps, step)
        seed = None
        for u in path[: 15]:
            seed = trim(vehicle, float(u), w_fps, turn_rate_rps, altitude_ft=altitude_ft, schedule=schedule,
                        initial=seed, plant=plant, tol=tol, v_fps=v_fps)
        if seed is not None and seed.success:
            return trim(vehicle, u_fps, w_fps, turn_rate_rps, altitude_ft=altitude_ft, schedule=schedule,
                        initial=seed, plant=plant, tol=tol, v_fps=v_fps)
    return _result(prob, best[0], best[1], best[2], tol, vehicle)


def _solve(prob: _TrimProblem, z0: np.ndarray, tol: float) -> tuple[np.ndarray, str]:
    sol = minimize(
        prob.cost, z0, jac=prob.cost_grad, method="SLSQP",
        bounds=list(zip(prob.lo, prob.hi)),
        constraints=[{"type": "eq", "fun": prob.constraint, "jac": prob.jacobian}],
        options={"maxiter": 300, "ftol": 1e-12},
    )
    z = prob.polish(np.clip(sol.x, prob.lo, prob.hi), tol)
    return z, str(sol.message)


def _result(prob: _TrimProblem, z: np.ndarray, res: float, message: str, tol: float, vehicle: Vehicle) -> TrimResult:
    v = prob.full(z)
    phi, theta = float(v[_PHI]), float(v[_THETA])
    vel = body_velocity(prob.u_h, prob.w_h, phi, theta, prob.v_h)
    rates = body_rates(prob.turn, phi, theta)
    eff = v[2:].copy()
    s = prob.scale[prob.free]
    names = np.array(VAR_NAMES)[prob.free]
    pref = prob.pref[prob.free]
    at_limit = tuple(str(n) for n, zi, lo, hi, si, pi in zip(names, z, prob.lo, prob.hi, s, pref)
                     if (zi <= lo + 1e-7 * si or zi >= hi - 1e-7 * si) and abs(zi - pi) > 1e-7 * si)
    valid = vehicle.is_valid(np.r_[vel, rates], eff[:9], eff[9:], prob.rho, prob.a)
    success = res < tol * 10 and valid
    if not valid:
        message = "the trim lies where the aero model has no valid branch"
    elif not success:
        message = f"no equilibrium found within the effector, attitude and model limits ({message})"
    else:
        message = "converged"
    return TrimResult(
        success=success, residual=res, message=message, u_fps=prob.u_h, w_fps=prob.w_h, turn_rate_rps=prob.turn,
        velocity_body_ft_s=vel, rates_rad_s=rates, phi_rad=phi, theta_rad=theta, effectors=eff,
        rotors_on=prob.rotors_on, rho_slug_ft3=prob.rho, a_fps=prob.a, cost=prob.cost(z), at_limit=at_limit,
    )
