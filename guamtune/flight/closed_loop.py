"""One closed-loop flight of a scenario by a controller: trim, fly, log, score.

The plant steps at the scenario's ``dt_s``; the controller runs at its own sample time against the
reference sampled once on its time grid; the scenario's abort limits stop the run early (as failed) with
the reason recorded; the metrics are computed from the log.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np

from guamtune.control.knowledge import EffectivenessEstimator
from guamtune.control.mpc import EffectorFaultModel
from guamtune.control.outer_loop import ReferencePoint
from guamtune.control.registry import CONTROLLER_KINDS, Controller
from guamtune.control.specs import ControllerSpec
from guamtune.metrics import FlightLog, compute_metrics, path_distance
from guamtune.scenario.scenario import Scenario
from guamtune.scenario.trajectory import Trajectory
from guamtune.simulation.plant import Plant
from guamtune.simulation.simulate import SimulationResult, simulate
from guamtune.trim import TrimResult, trim
from guamtune.trim.lpv import LPVModel
from guamtune.vehicle.base import Vehicle


class SampledReference:
    """The trajectory evaluated once on the controller's time grid (one call per flight, not per sample)."""

    def __init__(self, trajectory: Trajectory, sample_time_s: float, duration_s: float):
        self.ts = sample_time_s
        n = int(math.ceil(duration_s / sample_time_s)) + 2
        ref = trajectory.evaluate(np.arange(n) * sample_time_s)
        self.pos, self.vel = ref.position_ned_ft, ref.velocity_ned_ft_s
        self.psi, self.psi_dot = ref.heading_rad, ref.heading_rate_rad_s

    def rows(self, t_s: float) -> tuple[int, int]:
        """The rows of ``pos``, ``vel``, ``psi`` and ``psi_dot`` that ``sample(t_s)`` and ``preview(t_s, 1)`` give
        (for a controller that reads the arrays itself: the RSLQR's compiled step)."""
        k, last = int(round(t_s / self.ts)), len(self.psi) - 1
        return min(k, last), min(k + 1, last)

    def sample(self, t_s: float) -> ReferencePoint:
        k = self.rows(t_s)[0]
        return ReferencePoint(self.pos[k], self.vel[k], float(self.psi[k]), float(self.psi_dot[k]))

    def preview(self, t_s: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Velocity NED (n, 3), heading (n,) and heading rate (n,) at the next ``n`` samples after ``t_s``."""
        k = int(round(t_s / self.ts))
        idx = np.minimum(np.arange(k + 1, k + 1 + n), len(self.psi) - 1)
        return self.vel[idx], self.psi[idx], self.psi_dot[idx]


class PathMonitor:
    """The scenario's abort limits the plant does not check: distance to the reference path, minimum altitude."""

    def __init__(self, trajectory: Trajectory, max_path_deviation_ft: float, min_altitude_ft: float,
                 path_check_period_s: float = 0.25):
        self.path = path_distance(trajectory)
        self.max_dev, self.min_alt = max_path_deviation_ft, min_altitude_ft
        self.period = path_check_period_s
        self.next_check_s = 0.0

    def __call__(self, measurement) -> str | None:
        pos = measurement.position_ned_ft
        if -pos[2] < self.min_alt:
            return f"altitude below the abort limit of {self.min_alt:g} ft"
        if measurement.t_s < self.next_check_s:  # the path check is the costly one: a few times a second
            return None
        self.next_check_s = measurement.t_s + self.period
        # the nearest vertex is a point of the path: within the limit, so is the path (the exact check is rare)
        if self.path.tree.query(pos)[0] <= self.max_dev:
            return None
        if float(self.path.distance(np.asarray(pos)[None, :])[0]) > self.max_dev:
            return f"path deviation above the abort limit of {self.max_dev:g} ft"
        return None


def controller_faults(scenario: Scenario) -> tuple[EffectorFaultModel, ...]:
    """The scenario's rotor faults as declared to a controller (``EffectorFaultModel.of``; surface faults stay
    unknown); a controller uses them when its ``fault_knowledge`` is ``declared``."""
    return tuple(m for f in scenario.faults if (m := EffectorFaultModel.of(f)) is not None)


def build_controller(spec: ControllerSpec, lpv: LPVModel, reference: SampledReference, scenario: Scenario
                     ) -> Controller:
    """The controller of ``spec`` on ``lpv``, given the scenario's rotor faults (``controller_faults``; it uses
    them as its ``fault_knowledge`` says)."""
    return CONTROLLER_KINDS[spec.kind].build(spec.config, lpv, reference, controller_faults(scenario))


@dataclass(frozen=True, eq=False)
class FlightResult:
    """A flight: its log, its metrics and what flew it."""

    scenario: str
    controller: str
    aero: str
    log: FlightLog
    metrics: dict[str, Any]
    simulation: SimulationResult = field(repr=False)


def initial_trim(scenario: Scenario, vehicle: Vehicle, plant: Plant | None = None) -> TrimResult:
    """The trim a flight of ``scenario`` starts from: at its initial condition, through the air at t = 0 (the
    same for every controller: ``FlightSetup`` keeps it per scenario)."""
    plant = plant if plant is not None else Plant(vehicle, scenario.plant_options())
    ic = scenario.initial
    u_air, v_air, w_air = ic.air_velocity_heading_ft_s(scenario.wind.field.ned_at(0.0)[0])
    return trim(vehicle, u_air, w_air, ic.turn_rate_rps, altitude_ft=ic.altitude_ft, plant=plant, v_fps=v_air)


def fly(
    scenario: Scenario,
    spec: ControllerSpec,
    vehicle: Vehicle,
    lpv: LPVModel,
    progress: Callable[[float, float], None] | None = None,
    start: TrimResult | None = None,
) -> FlightResult:
    """Trim at the scenario's initial condition (``initial_trim``, unless ``start`` gives it; it is not
    modified), fly it with the controller of ``spec`` in the scenario's wind, gusts and turbulence, score it."""
    t0 = time.perf_counter()
    plant = Plant(vehicle, scenario.plant_options())
    ic = scenario.initial
    wind0 = scenario.wind.field.ned_at(0.0)[0]  # trimmed through the air, placed on the ground track
    if start is None:
        start = initial_trim(scenario, vehicle, plant)
    x_rb = ic.rigid_body_state(start, wind0)
    from guamtune.simulation.kinematics import euler_from_quaternion

    x0 = plant.initial_state(position_ned_ft=x_rb[0:3], velocity_body_ft_s=x_rb[3:6], rates_rad_s=x_rb[6:9],
                             euler_rad=euler_from_quaternion(x_rb[9:13]), effectors13=start.effectors)
    sample_s = spec.config.sample_time_s
    reference = SampledReference(scenario.trajectory, sample_s, scenario.duration_s)
    controller = build_controller(spec, lpv, reference, scenario)
    monitor = PathMonitor(scenario.trajectory, scenario.abort.max_path_deviation_ft, scenario.abort.min_altitude_ft)
    result = simulate(plant, controller, x0, scenario.duration_s, scenario.dt_s, scenario.abort.stop_limits(),
                      progress=progress, monitor=monitor, wind=scenario.wind.field,
                      turbulence=scenario.turbulence_generator(vehicle.config.span_ft))
    stats = controller.stats()
    log = FlightLog.from_simulation(result, command_sample_time_s=sample_s, solver_stats=stats)
    metrics = compute_metrics(log, scenario.trajectory)
    metrics["wall_time_s"] = time.perf_counter() - t0
    metrics["flight_wall_time_s"] = result.wall_time_s
    metrics["realtime_factor"] = result.time_s[-1] / result.wall_time_s if result.wall_time_s > 0 else 0.0
    metrics["aero"] = vehicle.aero
    metrics["model_extensions"] = vehicle.model_extensions
    metrics["fault_knowledge"] = spec.config.fault_knowledge
    metrics["trim_residual"] = start.residual
    for k, v in stats.items():
        metrics[f"solver_{k}"] = v
    if isinstance(estimator := getattr(controller, "monitor", None), EffectivenessEstimator):
        metrics |= estimator.metrics(scenario.faults)
        log = replace(log, effectiveness_estimate=estimator.on_grid(log.time_s))
    return FlightResult(scenario=scenario.name, controller=spec.name, aero=vehicle.aero, log=log, metrics=metrics,
                        simulation=result)
