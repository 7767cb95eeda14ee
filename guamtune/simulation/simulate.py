"""Closed-loop simulation: a sampled controller around the plant's compiled integration loop.

The controller is called at its own sample time (a whole number of plant steps); its 13 commands are held
over the plant steps in between, which run in one numba call that writes straight into the result's logs.

The weather: a ``WindField`` (steady wind and gusts, at every plant step's time) and a Dryden
``TurbulenceGenerator`` (one row per plant step, its filters refreshed per chunk at the airspeed and altitude at
the chunk's start), both logged.  The controller is told the steady wind (``Measurement.wind_ned_ft_s``: air data
gives the airspeed, a wind estimate its mean), not the gusts or the turbulence.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field
from typing import Callable, Protocol

import numpy as np

from guamtune.errors import GuamtuneInputError
from guamtune.simulation.effectors import N_EFFECTORS, N_ROTORS
from guamtune.simulation.kinematics import dcm_body_to_ned, euler_from_quaternion, euler_from_quaternion_scalar
from guamtune.simulation.plant import (
    DEFAULT_DT_S,
    N_COMMANDS,
    N_STATES,
    STATUS_DOMAIN,
    STATUS_GROUND,
    STATUS_OK,
    STOP_REASONS,
    Plant,
    StopLimits,
)
from guamtune.simulation.weather import TurbulenceGenerator, WindField


@dataclass(frozen=True)
class Measurement:
    """What the controller sees at a sample: the plant state, its Euler angles, the effector outputs, the wind.

    ``state`` and ``effectors`` are read-only views of the simulation's logs; effectors are the actual outputs
    (a rotor with a loss-of-authority fault shows the speed it really turns at).  ``wind_ned_ft_s`` is the steady
    wind (the air's velocity, NED), what air data and a wind estimate give; gusts and turbulence are not in it.
    """

    t_s: float
    state: np.ndarray  # (36,), layout in guamtune.simulation.plant
    euler_rad: np.ndarray  # (3,) phi, theta, psi
    effectors: np.ndarray  # (14,) rotors N1..N9 rad/s, then the 5 physical surfaces rad
    wind_ned_ft_s: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def position_ned_ft(self) -> np.ndarray:
        return self.state[0:3]

    @property
    def altitude_ft(self) -> float:
        return -float(self.state[2])

    @property
    def velocity_body_ft_s(self) -> np.ndarray:
        return self.state[3:6]

    @property
    def rates_rad_s(self) -> np.ndarray:
        return self.state[6:9]

    @property
    def quaternion(self) -> np.ndarray:
        return self.state[9:13]

    @property
    def rotor_speeds_rad_s(self) -> np.ndarray:
        return self.effectors[:N_ROTORS]

    @functools.cached_property
    def air_velocity_body_ft_s(self) -> np.ndarray:
        """The body velocity relative to the steady wind: ``v - R^T wind`` (read-only; computed at the first use)."""
        return _readonly(self.state[3:6] - dcm_body_to_ned(self.state[9:13]).T @ self.wind_ned_ft_s)

    @functools.cached_property
    def airspeed_ft_s(self) -> float:
        """The norm of ``air_velocity_body_ft_s`` (``np.linalg.norm``'s arithmetic: the root of the dot product)."""
        v = self.air_velocity_body_ft_s
        return math.sqrt(float(v.dot(v)))


class Controller(Protocol):
    """A sample time, ``reset(measurement)`` at the start of a run and ``update(t_s, measurement) -> 13
    commands`` every sample."""

    sample_time_s: float

    def reset(self, measurement: Measurement) -> None: ...

    def update(self, t_s: float, measurement: Measurement) -> np.ndarray: ...


@dataclass(frozen=True)
class SimulationResult:
    """Time histories of one closed-loop run, one row per plant step (row 0 is the initial state).

    ``commands[i]`` is what was applied from ``time_s[i]`` to the next row (the last row repeats the last one).
    ``diverged`` is True when the state or a command became non-finite or an abort limit was exceeded; ground
    contact stops a run without counting as divergence.  The air over each step, like the commands:
    ``wind_ned_ft_s`` (steady wind and gusts), the turbulence ``gust_body_ft_s`` and ``gust_rates_rad_s``
    (body axes; the aerodynamics see ``v - R^T wind - gust`` and ``omega + gust_rates``).
    The run stops, as diverged, when the vehicle model leaves its domain (with the plant's
    ``outside_model_domain: stop``); ``model_domain_exit_time_s`` is the first time it was outside (NaN: never),
    ``time_outside_model_domain_s`` the time spent there, ``model_domain_violation`` why, at the first exit.
    """

    time_s: np.ndarray  # (n+1,)
    state: np.ndarray  # (n+1, 36)
    commands: np.ndarray  # (n+1, 13)
    effectors: np.ndarray  # (n+1, 14)
    stop_reason: str
    diverged: bool
    wall_time_s: float
    wind_ned_ft_s: np.ndarray | None = None  # (n+1, 3); None: still air
    gust_body_ft_s: np.ndarray | None = None  # (n+1, 3); None: none
    gust_rates_rad_s: np.ndarray | None = None  # (n+1, 3)
    model_domain_exit_time_s: float = math.nan
    time_outside_model_domain_s: float = 0.0
    model_domain_violation: str = ""

    @property
    def completed(self) -> bool:
        return self.stop_reason == STOP_REASONS[STATUS_OK]

    @property
    def euler_rad(self) -> np.ndarray:
        """(n+1, 3) phi, theta, psi."""
        return euler_from_quaternion(self.state[:, 9:13])

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return float(self.time_s[-1] - self.time_s[0]) / self.wall_time_s if self.wall_time_s > 0 else math.inf


def _readonly(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def _measurement(t_s: float, state: np.ndarray, effectors: np.ndarray, wind_ned_ft_s: np.ndarray) -> Measurement:
    q0, q1, q2, q3 = state[9:13].tolist()
    euler = np.array(euler_from_quaternion_scalar(q0, q1, q2, q3))
    return Measurement(t_s, _readonly(state), euler, _readonly(effectors), wind_ned_ft_s)


def simulate(
    plant: Plant,
    controller: Controller,
    initial_state: np.ndarray,
    duration_s: float,
    dt_s: float = DEFAULT_DT_S,
    limits: StopLimits = StopLimits(),
    progress: Callable[[float, float], None] | None = None,
    monitor: Callable[[Measurement], str | None] | None = None,
    wind: WindField | None = None,
    turbulence: TurbulenceGenerator | None = None,
) -> SimulationResult:
    """Fly ``controller`` on ``plant`` from ``initial_state`` for ``duration_s`` (rounded to whole steps of ``dt_s``).

    ``progress(t_s, duration_s)`` is called after every controller period; ``monitor(measurement)`` too, and a
    reason it returns (e.g. an abort limit of the scenario) stops the run as diverged.  ``wind`` (its steady part
    the plant's) adds its gusts; ``turbulence`` (reset first: the same seed gives the same flight) its stream.
    """
    steady = _readonly(np.array(plant.options.wind_ned_ft_s, dtype=float))
    if wind is not None and tuple(wind.steady_ned_ft_s) != tuple(plant.options.wind_ned_ft_s):
        raise ValueError(f"the wind field's steady wind {wind.steady_ned_ft_s} is not the plant's "
                         f"{plant.options.wind_ned_ft_s}")
    gusty = wind is not None and len(wind.gusts) > 0
    if not (math.isfinite(dt_s) and dt_s > 0.0):
        raise GuamtuneInputError(f"simulation: dt_s must be > 0, got {dt_s}.")
    sample_s = float(controller.sample_time_s)
    n_sub = int(round(sample_s / dt_s))
    if n_sub < 1 or abs(n_sub * dt_s - sample_s) > 1e-9 * max(1.0, sample_s):
        raise GuamtuneInputError(
            f"simulation: the controller's sample time {sample_s} s must be a whole multiple of the step {dt_s} s."
        )
    n_total = int(round(duration_s / dt_s))
    if n_total < 1:
        raise GuamtuneInputError(f"simulation: duration_s must be at least one step ({dt_s} s), got {duration_s}.")
    x0 = np.ascontiguousarray(initial_state, dtype=float)
    if x0.shape != (N_STATES,) or not np.all(np.isfinite(x0)):
        raise ValueError(f"initial_state must be {N_STATES} finite numbers, got shape {x0.shape}")

    wall0 = time.perf_counter()
    x_log = np.empty((n_total + 1, N_STATES))
    eff_log = np.empty((n_total + 1, N_EFFECTORS))
    cmd_log = np.empty((n_total + 1, N_COMMANDS))
    wind_log = np.empty((n_total + 1, 3))
    wind_log[:] = steady
    gust_log = np.zeros((n_total + 1, 6))
    memory = plant.new_fault_memory()
    domain = plant.new_domain_record()
    stop = limits.to_array()
    x_log[0] = x0
    eff_log[0] = plant.effector_positions(x0, 0.0, memory)
    if turbulence is not None:
        turbulence.reset()

    controller.reset(_measurement(0.0, x_log[0], eff_log[0], steady))

    i, status, abort = 0, STATUS_OK, None
    while i < n_total:
        t_s = i * dt_s
        u = np.ascontiguousarray(controller.update(t_s, _measurement(t_s, x_log[i], eff_log[i], steady)),
                                 dtype=float)
        if u.shape != (N_COMMANDS,):
            raise ValueError(f"the controller returned commands of shape {u.shape}, expected ({N_COMMANDS},)")
        n = min(n_sub, n_total - i)
        rows = slice(i, i + n)
        if gusty:
            wind_log[rows] = wind.ned_at(t_s + np.arange(n) * dt_s)
        if turbulence is not None:
            x = x_log[i]
            airspeed = float(np.linalg.norm(x[3:6] - dcm_body_to_ned(x[9:13]).T @ wind_log[i]))
            gust_log[rows, :3], gust_log[rows, 3:] = turbulence.advance(n, airspeed, -float(x[2]))
        if gusty or turbulence is not None:
            n_done, status = plant.integrate_into(x_log, eff_log, i, u, t_s, n, dt_s, memory, stop, wind_log[rows],
                                                  gust_log[rows, :3], gust_log[rows, 3:],
                                                  domain_record=domain)
        else:
            n_done, status = plant.integrate_into(x_log, eff_log, i, u, t_s, n, dt_s, memory, stop, domain_record=domain)
        cmd_log[i : i + n_done] = u
        i += n_done
        if progress is not None:
            progress(i * dt_s, n_total * dt_s)
        if status != STATUS_OK:
            break
        if monitor is not None:
            abort = monitor(_measurement(i * dt_s, x_log[i], eff_log[i], steady))
            if abort:
                break
    cmd_log[i] = u  # held at the end, or being applied when the run stopped
    if i > 0:  # the air too, held
        wind_log[i], gust_log[i] = wind_log[i - 1], gust_log[i - 1]

    rows = i + 1
    report = plant.domain_report(domain)
    reason = abort if abort else STOP_REASONS[status]
    if status == STATUS_DOMAIN:
        reason = f"{reason} at t = {report.exit_time_s:.3f} s: {report.violation}"
    return SimulationResult(
        time_s=np.arange(rows) * dt_s,
        state=x_log[:rows],
        commands=cmd_log[:rows],
        effectors=eff_log[:rows],
        stop_reason=reason,
        diverged=bool(abort) or status not in (STATUS_OK, STATUS_GROUND),
        wall_time_s=time.perf_counter() - wall0,
        wind_ned_ft_s=wind_log[:rows],
        gust_body_ft_s=gust_log[:rows, :3],
        gust_rates_rad_s=gust_log[:rows, 3:],
        model_domain_exit_time_s=report.exit_time_s,
        time_outside_model_domain_s=report.time_outside_s,
        model_domain_violation=report.violation,
    )
