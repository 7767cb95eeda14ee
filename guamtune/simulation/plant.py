"""The GUAM plant: flat-Earth 6-DOF rigid body with rotor gyroscopics, actuators, faults, RK4 in numba.

``Plant`` is the facade over the kernels of :mod:`guamtune.simulation.plant_kernels`, whose docstring gives
the state layout and the equations; the layout and the status codes are imported here for callers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from guamtune.errors import GuamtuneInputError
from guamtune.simulation.effectors import N_EFFECTORS, N_ROTORS, Fault, fault_table, nominal_limit_table
from guamtune.simulation.kinematics import quaternion_from_euler
from guamtune.simulation.plant_kernels import (
    ACTUATORS,
    AIR_GUST,
    AIR_GUST_RATES,
    AIR_WIND,
    D_EXIT_FLAG,
    D_EXIT_T,
    D_MODE,
    D_OUTSIDE_S,
    D_ROTORS,
    D_X6,
    DOMAIN_RECORD,
    DOMAIN_STOP,
    FAULT_TIME_TOLERANCE_S,
    N_AIR,
    N_DOMAIN,
    N_COMMANDS,
    N_RIGID_BODY,
    N_STATES,
    POSITION,
    PROPULSOR_MODELS,
    QUATERNION,
    RATES,
    ROTOR_RATES,
    STATUS_BAD_COMMAND,
    STATUS_DOMAIN,
    STATUS_GROUND,
    STATUS_NONFINITE,
    STATUS_OK,
    STATUS_PITCH,
    STATUS_RATE,
    STATUS_ROLL,
    STATUS_SPEED,
    STOP_REASONS,
    VELOCITY,
    bind_kernels,
    effector_positions_at,
    plant_constants,
)
from guamtune.vehicle.base import Vehicle
from guamtune.vehicle.numbering import gang_surfaces

DEFAULT_DT_S = 0.005

__all__ = ["Plant", "PlantOptions", "StopLimits", "DEFAULT_DT_S", "PROPULSOR_MODELS", "N_COMMANDS", "N_STATES",
           "N_RIGID_BODY", "POSITION", "VELOCITY", "RATES", "QUATERNION", "ACTUATORS", "ROTOR_RATES",
           "FAULT_TIME_TOLERANCE_S", "STATUS_OK", "STATUS_NONFINITE", "STATUS_GROUND", "STATUS_ROLL", "STATUS_PITCH",
           "STATUS_RATE", "STATUS_SPEED", "STATUS_BAD_COMMAND", "STATUS_DOMAIN", "STOP_REASONS",
           "OUTSIDE_MODEL_DOMAIN_ACTIONS", "DomainReport"]

#: What a run does when the vehicle model leaves its domain of validity: stop (GUAM's assertion), or record and fly on.
OUTSIDE_MODEL_DOMAIN_ACTIONS = ("stop", "record")


@dataclass(frozen=True)
class PlantOptions:
    """How the plant is built: propulsor dynamics, steady wind (NED, ft/s, the air's velocity), faults, and what a
    run does outside the vehicle model's domain (``OUTSIDE_MODEL_DOMAIN_ACTIONS``)."""

    propulsor_model: str = "ideal"
    wind_ned_ft_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    faults: tuple[Fault, ...] = ()
    outside_model_domain: str = "stop"

    def __post_init__(self) -> None:
        if self.propulsor_model not in PROPULSOR_MODELS:
            raise GuamtuneInputError(
                f"plant: unknown propulsor_model '{self.propulsor_model}' (choose {', '.join(PROPULSOR_MODELS)})."
            )
        wind = tuple(float(w) for w in self.wind_ned_ft_s)
        if len(wind) != 3 or not all(math.isfinite(w) for w in wind):
            raise GuamtuneInputError(f"plant: wind_ned_ft_s must be 3 finite numbers, got {self.wind_ned_ft_s}.")
        object.__setattr__(self, "wind_ned_ft_s", wind)
        faults = tuple(self.faults)
        if not all(isinstance(f, Fault) for f in faults):
            raise GuamtuneInputError("plant: faults must be Fault objects.")
        object.__setattr__(self, "faults", faults)
        if self.outside_model_domain not in OUTSIDE_MODEL_DOMAIN_ACTIONS:
            raise GuamtuneInputError(f"plant: outside_model_domain must be one of "
                                     f"{', '.join(OUTSIDE_MODEL_DOMAIN_ACTIONS)}, got '{self.outside_model_domain}'.")


@dataclass(frozen=True)
class DomainReport:
    """What a run's domain record says: the first exit from the vehicle model's domain (NaN: none), the time spent
    outside it, and why the model was outside at the first exit (``Vehicle.domain_violation``; "" when never)."""

    exit_time_s: float
    time_outside_s: float
    violation: str

    @property
    def left(self) -> bool:
        return math.isfinite(self.exit_time_s)


@dataclass(frozen=True)
class StopLimits:
    """Abort conditions checked after every plant step (a non-finite state always stops)."""

    ground_contact: bool = False
    max_abs_roll_rad: float = math.inf
    max_abs_pitch_rad: float = math.inf
    max_body_rate_rad_s: float = math.inf
    max_speed_ft_s: float = math.inf

    def to_array(self) -> np.ndarray:
        """The kernel's form: ``[ground flag, roll, pitch, |omega|, |v|]``."""
        return np.array(
            [float(self.ground_contact), self.max_abs_roll_rad, self.max_abs_pitch_rad,
             self.max_body_rate_rad_s, self.max_speed_ft_s]
        )


def _vector(values: np.ndarray, n: int, what: str) -> np.ndarray:
    arr = np.ascontiguousarray(values, dtype=float)
    if arr.shape != (n,):
        raise ValueError(f"{what} must have shape ({n},), got {arr.shape}")
    return arr


class Plant:
    """The closed-loop plant of one vehicle model; all methods are pure except for ``fault_memory``.

    ``fault_memory`` (from ``new_fault_memory``) holds the values captured by stuck faults; a simulation passes
    the same one to every call and it is updated in place.  When omitted, a fresh one is used.
    """

    def __init__(self, vehicle: Vehicle, options: PlantOptions = PlantOptions()) -> None:
        self.vehicle = vehicle
        self.options = options
        self.config = vehicle.config
        self._consts = plant_constants(vehicle, options.propulsor_model)
        self._nominal = nominal_limit_table(vehicle.config.actuators)
        self._faults = fault_table(options.faults, self._nominal)
        if options.propulsor_model == "ideal":
            for f in options.faults:
                if f.kind == "limits" and f.rate_limit is not None and f.index < N_ROTORS:
                    raise GuamtuneInputError(
                        f"fault on '{f.effector}': a rate limit needs propulsor dynamics; ideal propulsors have none "
                        "(use propulsor_model 'first_order' or 'second_order')."
                    )
        self._wind = np.zeros((1, N_AIR))
        self._wind[0, AIR_WIND] = options.wind_ned_ft_s
        kernel = vehicle.kernel
        self._kernels = bind_kernels(kernel.fm)
        self._params = kernel.params

    n_states = N_STATES

    def initial_state(
        self,
        position_ned_ft: np.ndarray = (0.0, 0.0, 0.0),
        velocity_body_ft_s: np.ndarray = (0.0, 0.0, 0.0),
        rates_rad_s: np.ndarray = (0.0, 0.0, 0.0),
        euler_rad: np.ndarray = (0.0, 0.0, 0.0),
        effectors13: np.ndarray | None = None,
    ) -> np.ndarray:
        """A full state with the actuators at rest at ``effectors13`` (the 13 commands, e.g. a trim), else zero."""
        x = np.zeros(N_STATES)
        x[POSITION] = _vector(position_ned_ft, 3, "position_ned_ft")
        x[VELOCITY] = _vector(velocity_body_ft_s, 3, "velocity_body_ft_s")
        x[RATES] = _vector(rates_rad_s, 3, "rates_rad_s")
        x[QUATERNION] = quaternion_from_euler(*_vector(euler_rad, 3, "euler_rad"))
        if effectors13 is not None:
            e = _vector(effectors13, N_COMMANDS, "effectors13")
            actuators = x[ACTUATORS]  # a view
            actuators[:N_ROTORS] = e[:N_ROTORS]
            actuators[N_ROTORS:] = gang_surfaces(e[N_ROTORS:])
        return x

    @staticmethod
    def new_fault_memory() -> np.ndarray:
        """Storage for the actuator positions stuck faults hold, one per physical effector (NaN: none yet)."""
        return np.full(N_EFFECTORS, np.nan)

    def new_domain_record(self, outside_model_domain: str | None = None) -> np.ndarray:
        """A run's domain record for ``integrate_into``, acting as ``outside_model_domain`` (default: the options')."""
        action = self.options.outside_model_domain if outside_model_domain is None else outside_model_domain
        if action not in OUTSIDE_MODEL_DOMAIN_ACTIONS:
            raise ValueError(f"outside_model_domain must be one of {OUTSIDE_MODEL_DOMAIN_ACTIONS}, got {action!r}")
        dom = np.zeros(N_DOMAIN)
        dom[D_MODE] = DOMAIN_STOP if action == "stop" else DOMAIN_RECORD
        dom[D_EXIT_T] = np.nan
        return dom

    def domain_report(self, domain_record: np.ndarray) -> DomainReport:
        """The record read back, the vehicle saying why it was outside at the first exit."""
        dom = np.asarray(domain_record, dtype=float)
        left = math.isfinite(dom[D_EXIT_T]) and dom[D_EXIT_FLAG] != 0.0
        why = self.vehicle.domain_violation(dom[D_X6], dom[D_ROTORS]) if left else ""
        return DomainReport(float(dom[D_EXIT_T]), float(dom[D_OUTSIDE_S]), why)

    def _memory(self, fault_memory: np.ndarray | None) -> np.ndarray:
        return self.new_fault_memory() if fault_memory is None else fault_memory

    def effector_positions(
        self, state: np.ndarray, t_s: float = 0.0, fault_memory: np.ndarray | None = None
    ) -> np.ndarray:
        """(14,) effector outputs at ``state``: actual rotor speeds (rad/s) and surface deflections (rad)."""
        x = _vector(state, N_STATES, "state")
        memory = self._memory(fault_memory)
        return effector_positions_at(x, float(t_s), self._consts, self._nominal, self._faults, memory)

    def derivative(
        self, state: np.ndarray, commands13: np.ndarray, t_s: float = 0.0, fault_memory: np.ndarray | None = None
    ) -> np.ndarray:
        """(36,) time derivative of the state with ``commands13`` applied at time ``t_s``.

        With ideal propulsors the rotors are taken at their (clipped) commands, as during a step.
        """
        x = _vector(state, N_STATES, "state")
        u = _vector(commands13, N_COMMANDS, "commands13")
        memory = self._memory(fault_memory)
        return self._kernels.derivative(x, u, float(t_s), self._consts, self._nominal, self._faults, memory,
                                        self._wind[0], self._params)

    def integrate(
        self,
        state: np.ndarray,
        commands13: np.ndarray,
        n_steps: int,
        t0_s: float = 0.0,
        dt_s: float = DEFAULT_DT_S,
        fault_memory: np.ndarray | None = None,
        wind_ned_ft_s: np.ndarray | None = None,
        gust_body_ft_s: np.ndarray | None = None,
        gust_rates_rad_s: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``n_steps`` RK4 steps with ``commands13`` held; returns states (n+1, 36) and effector outputs (n+1, 14).

        The air, one row per step, as ``integrate_into`` takes it.  Stops early, with fewer rows, if the state
        becomes non-finite; outside the vehicle model's domain it flies on (``simulate`` is where the scenario's
        choice applies).
        """
        memory = self._memory(fault_memory)
        x_log = np.empty((n_steps + 1, N_STATES))
        x_log[0] = _vector(state, N_STATES, "state")
        eff_log = np.empty((n_steps + 1, N_EFFECTORS))
        eff_log[0] = self.effector_positions(x_log[0], t0_s, memory)
        n_done, _ = self.integrate_into(
            x_log, eff_log, 0, _vector(commands13, N_COMMANDS, "commands13"), t0_s, n_steps, dt_s, memory,
            StopLimits().to_array(), wind_ned_ft_s, gust_body_ft_s, gust_rates_rad_s, self.new_domain_record("record"),
        )
        return x_log[: n_done + 1], eff_log[: n_done + 1]

    def step(
        self,
        state: np.ndarray,
        commands13: np.ndarray,
        t_s: float = 0.0,
        dt_s: float = DEFAULT_DT_S,
        n_steps: int = 1,
        fault_memory: np.ndarray | None = None,
    ) -> np.ndarray:
        """The state after ``n_steps`` RK4 steps from ``t_s`` with ``commands13`` held."""
        return self.integrate(state, commands13, n_steps, t_s, dt_s, fault_memory)[0][-1].copy()

    def integrate_into(
        self,
        state_log: np.ndarray,
        effector_log: np.ndarray,
        i0: int,
        commands13: np.ndarray,
        t0_s: float,
        n_steps: int,
        dt_s: float,
        fault_memory: np.ndarray,
        stop: np.ndarray,
        wind_ned_ft_s: np.ndarray | None = None,
        gust_body_ft_s: np.ndarray | None = None,
        gust_rates_rad_s: np.ndarray | None = None,
        domain_record: np.ndarray | None = None,
    ) -> tuple[int, int]:
        """The fast path for loops that own their logs: integrate from row ``i0`` (time ``t0_s``) and log rows after it.

        Arrays must be float64 and C-contiguous: ``state_log`` (M, 36), ``effector_log`` (M, 14), ``commands13``
        (13,), ``stop`` from ``StopLimits.to_array``.  Returns (steps done, status code; see ``STOP_REASONS``).
        The air, each (n_steps, 3), one row per step, held over it: ``wind_ned_ft_s`` replaces the steady wind;
        the body-axis gusts ``gust_body_ft_s`` (the air's velocity) and ``gust_rates_rad_s`` (air-relative rate
        perturbations) make the aerodynamics see ``v - R^T wind - gust`` and ``omega + gust_rates``
        (``guamtune.simulation.weather``).  None: the steady wind, no gusts (the fast path).  ``domain_record`` from
        ``new_domain_record`` (updated in place; the run's own across calls; when omitted, a fresh one of the
        options' action).
        """
        if wind_ned_ft_s is None and gust_body_ft_s is None and gust_rates_rad_s is None:
            wind = self._wind
        else:
            wind = np.zeros((n_steps, N_AIR))
            wind[:, AIR_WIND] = self._wind[0, AIR_WIND]
            for cols, given, name in ((AIR_WIND, wind_ned_ft_s, "wind_ned_ft_s"), (AIR_GUST, gust_body_ft_s,
                                      "gust_body_ft_s"), (AIR_GUST_RATES, gust_rates_rad_s, "gust_rates_rad_s")):
                if given is not None:
                    if np.shape(given) != (n_steps, 3):
                        raise ValueError(f"{name} must have shape ({n_steps}, 3), got {np.shape(given)}")
                    wind[:, cols] = given
        # plain int/float scalars: another numeric type would make numba compile a new specialisation
        return self._kernels.integrate(state_log, effector_log, int(i0), int(n_steps), commands13, float(t0_s),
                                       float(dt_s), self._consts, self._nominal, self._faults, fault_memory, wind,
                                       stop, self.new_domain_record() if domain_record is None else domain_record,
                                       self._params)

    def rigid_body_derivative(
        self,
        x_rb: np.ndarray,
        effector_positions: np.ndarray,
        rho_slug_ft3: float,
        a_ft_s: float,
        rotor_accel_rad_s2: np.ndarray | None = None,
    ) -> np.ndarray:
        """(13,) rigid-body derivative in still air at given effector positions, for trim and linearisation.

        ``x_rb`` is the first 13 state entries; ``effector_positions`` either the 13 commands (surfaces ganged) or
        the 14 physical outputs.  Entries 3:9 are the accelerations ``u' v' w' p' q' r'``.
        """
        x = _vector(x_rb, N_RIGID_BODY, "x_rb")
        e = np.asarray(effector_positions, dtype=float)
        if e.shape == (N_COMMANDS,):
            surfaces = gang_surfaces(e[N_ROTORS:])
        elif e.shape == (N_EFFECTORS,):
            surfaces = e[N_ROTORS:]
        else:
            raise ValueError(f"effector_positions must have shape (13,) or (14,), got {e.shape}")
        rotors = np.ascontiguousarray(e[:N_ROTORS])
        if rotor_accel_rad_s2 is None:
            acc = np.zeros(N_ROTORS)
        else:
            acc = _vector(rotor_accel_rad_s2, N_ROTORS, "rotor_accel_rad_s2")
        return self._kernels.rigid_body(x, rotors, acc, np.ascontiguousarray(surfaces), float(rho_slug_ft3),
                                        float(a_ft_s), self._consts, self._params)
