"""Issues 4 and 5: closed-loop all-regime flights with RSLQR and with the adaptive MPC on one core, as multiples
of real time (medians of repeated flights), and where the MPC's time goes."""

from __future__ import annotations

import statistics
import time
from pathlib import Path

from bench.common import guam_data_dir

SCENARIOS = Path(__file__).resolve().parents[1] / "configs" / "scenarios"


def _timed_flight(setup, spec, scenario_name: str) -> dict:
    from guamtune.control.mpc import MPCController
    from guamtune.flight import closed_loop
    from guamtune.simulation.plant import Plant

    timers = {"plant_s": 0.0, "controller_s": 0.0}
    original_integrate = Plant.integrate_into
    original_build = closed_loop.build_controller

    def integrate_into(self, *args, **kwargs):
        t0 = time.perf_counter()
        try:
            return original_integrate(self, *args, **kwargs)
        finally:
            timers["plant_s"] += time.perf_counter() - t0

    def build_controller(*args, **kwargs):
        ctrl = original_build(*args, **kwargs)
        update = ctrl.update

        def timed_update(t_s, measurement):
            t0 = time.perf_counter()
            try:
                return update(t_s, measurement)
            finally:
                timers["controller_s"] += time.perf_counter() - t0

        ctrl.update = timed_update
        timers["controller"] = ctrl
        return ctrl

    Plant.integrate_into = integrate_into
    closed_loop.build_controller = build_controller
    try:
        result = setup.fly(spec, scenario_name)
    finally:
        Plant.integrate_into = original_integrate
        closed_loop.build_controller = original_build
    m = result.metrics
    out = {"realtime_factor": m["realtime_factor"], "flight_wall_s": m["flight_wall_time_s"],
           "simulated_s": m["simulated_time_s"], "plant_s": timers["plant_s"], "controller_s": timers["controller_s"],
           "max_path_deviation_ft": m["max_path_deviation_ft"], "completed": m["completed"]}
    ctrl = timers["controller"]
    if isinstance(ctrl, MPCController):
        st = ctrl.statistics
        out["mpc_model_update_s"] = sum(st.build_time_s)
        out["mpc_solve_s"] = sum(st.solve_time_s)
        out["mpc_other_s"] = timers["controller_s"] - out["mpc_model_update_s"] - out["mpc_solve_s"]
        out["mpc_model_updates"] = st.model_updates
        out["mpc_mean_solve_ms"] = 1e3 * out["mpc_solve_s"] / max(len(st.solve_time_s), 1)
        out["mpc_mean_iterations"] = ctrl.stats()["mean_iterations"]
    return out


def run(repeats: int = 3) -> dict:
    from dataclasses import replace

    from guamtune.control.specs import load_controller
    from guamtune.flight import FlightSetup
    from guamtune.scenario.scenario import load_scenario

    scenario = load_scenario(SCENARIOS / "all_regime.yaml")
    setup = FlightSetup.load([scenario], [("polynomial", guam_data_dir())])
    mpc = load_controller("mpc")
    cases = {"rslqr": load_controller("rslqr"), "mpc_daqp": mpc,
             "mpc_osqp": replace(mpc, name="mpc_osqp", config=replace(mpc.config, solver="osqp"))}
    out = {}
    for name, spec in cases.items():
        runs = [_timed_flight(setup, spec, scenario.name) for _ in range(repeats)]
        best = sorted(runs, key=lambda r: r["realtime_factor"])[len(runs) // 2]
        best["realtime_factor_runs"] = [r["realtime_factor"] for r in runs]
        best["realtime_factor_median"] = statistics.median(best["realtime_factor_runs"])
        out[name] = best
    out["mpc_speedup_daqp_over_osqp"] = out["mpc_daqp"]["realtime_factor_median"] / out["mpc_osqp"]["realtime_factor_median"]
    return out
