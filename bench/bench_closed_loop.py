"""Issues 4, 5 and 17: closed-loop all-regime flights on one core, as multiples of real time (medians of repeated
flights), the controllers' time per 20 Hz step, and where the MPC's time goes: each controller's per-step work
compiled (``guamtune.control.rslqr_kernels``, ``guamtune.control.mpc_kernels``) against its numpy reference
(``rslqr_reference``, ``mpc_tuned_numpy``) in the same run, the MPC's model refreshes and QP solves, and the
controller's share of the flight; the RSLQR's step also replayed.

Times are the thread's CPU time (``time.thread_time``: on a loaded machine the wall clock counts other processes'
work too); ``realtime_factor`` is simulated seconds per CPU second of the simulation loop, ``realtime_factor_wall``
the flight's own wall-clock figure (its metrics'), ``controller_share`` the controller's part of the loop's time and
``realtime_factor_without_controller`` what the loop would fly at without it (the plant and the loop's own work).
``rslqr_step`` replays the measurements of one all-regime flight through a new controller, one timer around all the
steps (no per-call timer: the compiled step is a few microseconds), compiled and reference, and compares their
commands; ``rslqr_step_n7_50`` the same with N7 at 50% (its shortfall redistributed at every other step)."""

from __future__ import annotations

import statistics
import time
from pathlib import Path

from bench.common import guam_data_dir

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "configs" / "scenarios"


def _timed(fn, total: dict, key: str, per_call: list | None = None):
    """``fn`` timing each call's thread CPU time into ``total[key]`` (and ``per_call``)."""

    def timed(*args, **kwargs):
        t0 = time.thread_time()
        try:
            return fn(*args, **kwargs)
        finally:
            dt = time.thread_time() - t0
            total[key] += dt
            if per_call is not None:
                per_call.append(dt)

    return timed


def _timed_flight(setup, spec, scenario_name: str, compiled: bool = True) -> dict:
    from guamtune.control.mpc import MPCController
    from guamtune.control.rslqr import RSLQRController
    from guamtune.flight import closed_loop
    from guamtune.simulation.plant import Plant

    timers = {"plant_s": 0.0, "controller_s": 0.0, "simulate_s": 0.0, "refresh_s": 0.0, "solve_s": 0.0}
    steps: list[float] = []
    original_integrate, original_build, original_simulate = Plant.integrate_into, closed_loop.build_controller, \
        closed_loop.simulate
    built = []

    def build_controller(*args, **kwargs):
        ctrl = original_build(*args, **kwargs)
        if isinstance(ctrl, RSLQRController):
            ctrl.compiled = compiled
        ctrl.update = _timed(ctrl.update, timers, "controller_s", steps)
        if isinstance(ctrl, MPCController):
            ctrl._update_model = _timed(ctrl._update_model, timers, "refresh_s")
            ctrl.solver.solve = _timed(ctrl.solver.solve, timers, "solve_s")
        built.append(ctrl)
        return ctrl

    Plant.integrate_into = _timed(original_integrate, timers, "plant_s")
    closed_loop.build_controller = build_controller
    closed_loop.simulate = _timed(original_simulate, timers, "simulate_s")
    MPCController.COMPILED = compiled
    try:
        result = setup.fly(spec, scenario_name)
    finally:
        Plant.integrate_into, closed_loop.build_controller, closed_loop.simulate = original_integrate, \
            original_build, original_simulate
        MPCController.COMPILED = True
    m = result.metrics
    n = max(len(steps), 1)
    out = {"realtime_factor": m["simulated_time_s"] / timers["simulate_s"],
           "realtime_factor_wall": m["realtime_factor"],
           "simulate_cpu_s": timers["simulate_s"], "flight_wall_s": m["flight_wall_time_s"],
           "simulated_s": m["simulated_time_s"], "plant_s": timers["plant_s"], "controller_s": timers["controller_s"],
           "controller_steps": len(steps), "controller_us_per_step": 1e6 * timers["controller_s"] / n,
           "controller_us_median_step": 1e6 * statistics.median(steps) if steps else 0.0,
           "controller_share": timers["controller_s"] / timers["simulate_s"],
           "max_path_deviation_ft": m["max_path_deviation_ft"], "completed": m["completed"]}
    out["controller_share"] = timers["controller_s"] / timers["simulate_s"]
    out["plant_share"] = timers["plant_s"] / timers["simulate_s"]
    out["realtime_factor_without_controller"] = m["simulated_time_s"] / (timers["simulate_s"] - timers["controller_s"])
    ctrl = built[0]
    if isinstance(ctrl, MPCController):
        st = ctrl.statistics
        out["mpc_model_update_s"] = timers["refresh_s"]
        out["mpc_solve_s"] = timers["solve_s"]
        out["mpc_other_s"] = timers["controller_s"] - timers["refresh_s"] - timers["solve_s"]
        out["mpc_model_updates"] = st.model_updates
        out["mpc_refresh_ms"] = 1e3 * timers["refresh_s"] / max(st.model_updates, 1)
        out["mpc_solve_us_per_step"] = 1e6 * timers["solve_s"] / n
        out["mpc_step_work_us"] = 1e6 * out["mpc_other_s"] / n  # per step, refreshes and QP solves apart
        out["mpc_mean_solve_ms"] = 1e3 * timers["solve_s"] / max(len(st.solve_time_s), 1)
        out["mpc_mean_iterations"] = ctrl.stats()["mean_iterations"]
    return out


def _rslqr_step(setup, spec, scenario_name: str, repeats: int = 5) -> dict:
    """The RSLQR's update over one all-regime flight's measurements, replayed: us per step, compiled and numpy
    reference (medians of ``repeats``), and the largest difference of their commands (relative, over all steps)."""
    import numpy as np

    from guamtune.flight import closed_loop
    from guamtune.flight.closed_loop import SampledReference

    samples = []
    original = closed_loop.build_controller

    def build_controller(*args, **kwargs):
        ctrl = original(*args, **kwargs)
        update = ctrl.update

        def recording(t_s, measurement):
            samples.append((t_s, measurement))
            return update(t_s, measurement)

        ctrl.update = recording
        return ctrl

    closed_loop.build_controller = build_controller
    try:
        setup.fly(spec, scenario_name)
    finally:
        closed_loop.build_controller = original
    scenario, lpv = setup.scenarios[scenario_name], setup.lpv_models[scenario_name]

    def flown(compiled: bool):
        ctrl = original(spec, lpv, SampledReference(scenario.trajectory, spec.config.sample_time_s,
                                                    scenario.duration_s), scenario)
        ctrl.compiled = compiled
        ctrl.reset(samples[0][1])
        t0 = time.thread_time()
        commands = [ctrl.update(t_s, m) for t_s, m in samples]
        return 1e6 * (time.thread_time() - t0) / len(samples), np.array(commands)

    out: dict = {"steps": len(samples)}
    commands = {}
    for name, compiled in (("compiled", True), ("reference", False)):
        flown(compiled)  # warm-up
        runs = [flown(compiled) for _ in range(repeats)]
        out[f"{name}_us_runs"] = [r[0] for r in runs]
        out[f"{name}_us_median"] = statistics.median(out[f"{name}_us_runs"])
        commands[name] = runs[0][1]
    out["speedup"] = out["reference_us_median"] / out["compiled_us_median"]
    diff = np.abs(commands["compiled"] - commands["reference"]) / np.maximum(np.abs(commands["reference"]), 1.0)
    out["max_relative_difference"] = float(diff.max())
    return out


def run(repeats: int = 3) -> dict:
    from dataclasses import replace

    from guamtune.control.specs import load_controller
    from guamtune.flight import FlightSetup
    from guamtune.scenario.scenario import load_scenario

    scenario = load_scenario(SCENARIOS / "all_regime.yaml")
    faulted = load_scenario(SCENARIOS / "all_regime_n7_50.yaml")
    setup = FlightSetup.load([scenario, faulted], [("polynomial", guam_data_dir())] * 2)
    mpc = load_controller("mpc")
    rslqr, tuned = load_controller("rslqr"), load_controller("mpc_tuned")
    cases = {"rslqr": (rslqr, True), "rslqr_reference": (rslqr, False), "mpc_tuned": (tuned, True),
             "mpc_tuned_numpy": (tuned, False), "mpc_daqp": (mpc, True),
             "mpc_osqp": (replace(mpc, name="mpc_osqp", config=replace(mpc.config, solver="osqp")), True)}
    out = {"scenario": scenario.name, "rslqr_step": _rslqr_step(setup, rslqr, scenario.name),
           "rslqr_step_n7_50": _rslqr_step(setup, rslqr, faulted.name)}
    for name, (spec, compiled) in cases.items():
        _timed_flight(setup, spec, scenario.name, compiled)  # warm-up (first-use compilation, caches)
        runs = [_timed_flight(setup, spec, scenario.name, compiled) for _ in range(repeats)]
        best = sorted(runs, key=lambda r: r["realtime_factor"])[len(runs) // 2]
        for key in ("realtime_factor", "controller_us_per_step", "mpc_step_work_us", "mpc_refresh_ms",
                    "mpc_solve_us_per_step", "mpc_mean_solve_ms", "controller_share",
                    "realtime_factor_without_controller"):
            if key in best:
                best[f"{key}_runs"] = [r[key] for r in runs]
                best[f"{key}_median"] = statistics.median(best[f"{key}_runs"])
        out[name] = best
    out["mpc_speedup_daqp_over_osqp"] = out["mpc_daqp"]["realtime_factor_median"] / out["mpc_osqp"]["realtime_factor_median"]
    compiled, numpy = out["mpc_tuned"], out["mpc_tuned_numpy"]
    out["mpc_step_work_speedup"] = numpy["mpc_step_work_us_median"] / compiled["mpc_step_work_us_median"]
    out["mpc_refresh_speedup"] = numpy["mpc_refresh_ms_median"] / compiled["mpc_refresh_ms_median"]
    out["mpc_flight_speedup"] = compiled["realtime_factor_median"] / numpy["realtime_factor_median"]
    return out


def table(result: dict) -> str:
    """The result as a table a user reads."""
    lines = [f"Closed-loop flights, {result['scenario']} (one core, thread CPU time, medians of repeated flights)",
             f"  {'controller':16s} {'real time':>10s} {'(wall)':>7s} {'ctrl us/step':>13s} {'ctrl share':>11s} "
             f"{'w/o ctrl':>9s} {'step work':>10s} {'QP us/step':>11s} {'refresh ms':>11s} {'plant s':>8s}"]
    for name in ("rslqr", "rslqr_reference", "mpc_tuned", "mpc_tuned_numpy", "mpc_daqp", "mpc_osqp"):
        r = result[name]
        mpc = "mpc_step_work_us" in r
        work = f"{r['mpc_step_work_us_median']:10.1f}" if mpc else f"{'-':>10s}"
        qp = f"{r['mpc_solve_us_per_step_median']:11.1f}" if mpc else f"{'-':>11s}"
        refresh = f"{r['mpc_refresh_ms_median']:11.2f}" if mpc else f"{'-':>11s}"
        lines.append(f"  {name:16s} {r['realtime_factor_median']:9.0f}x {r['realtime_factor_wall']:6.0f}x "
                     f"{r['controller_us_per_step_median']:13.1f} {100 * r['controller_share_median']:10.1f}% "
                     f"{r['realtime_factor_without_controller_median']:8.0f}x {work} {qp} {refresh} "
                     f"{r['plant_s']:8.2f}")
    lines += ["  (ctrl us/step: the controller's update per 20 Hz step, mean over the flight, with its timer; ctrl "
              "share: of the loop's time; w/o ctrl: the loop's real time without the controller; step work: the "
              "MPC's without its model refreshes and QP solves; rslqr_reference, mpc_tuned_numpy: the same "
              "controllers' numpy execution, the compiled one's reference)",
              *(f"  RSLQR step, {step['steps']} {name} samples replayed: compiled {step['compiled_us_median']:.1f} us, "
                f"numpy reference {step['reference_us_median']:.1f} us ({step['speedup']:.0f}x); largest command "
                f"difference {step['max_relative_difference']:.1e} (relative)"
                for name, step in (("all_regime", result["rslqr_step"]),
                                   ("all_regime_n7_50", result["rslqr_step_n7_50"]))),
              f"  RSLQR in flight, median step with its timer: compiled {result['rslqr']['controller_us_median_step']:.1f}"
              f" us, numpy reference {result['rslqr_reference']['controller_us_median_step']:.1f} us",
              f"  tuned MPC compiled over numpy: step work {result['mpc_step_work_speedup']:.1f}x, refresh "
              f"{result['mpc_refresh_speedup']:.1f}x, flight {result['mpc_flight_speedup']:.2f}x",
              f"  DAQP over OSQP (paper MPC): {result['mpc_speedup_daqp_over_osqp']:.2f}x"]
    return "\n".join(lines)
