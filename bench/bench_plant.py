"""Issue 17: the polynomial model's forces and moments per regime as the plant calls them (its vehicle kernel in a
compiled loop), and the plant alone replaying the integration calls of an all-regime flight, each against the
pure-Python/numpy execution of the same code.  Times are CPU time of this thread (robust on a shared machine),
medians of repeats, one core."""

from __future__ import annotations

import inspect
import math
import statistics
import time
from pathlib import Path

import numpy as np

from bench.common import guam_data_dir

SCENARIO = Path(__file__).resolve().parents[1] / "configs" / "scenarios" / "all_regime.yaml"
#: Issue 17's targets: forces and moments per call in every regime, and the plant alone on all_regime.
AERO_TARGET_US = 3.0
PLANT_TARGET_REALTIME = 600.0
RHO, A = 0.0023769, 1116.45
SURFACES = np.radians([1.0, -1.0, 0.5, 0.5, 0.2])
LIFT = np.full(8, 100.0)  # rad/s, 955 RPM
#: One point per branch of the model (MODEL.md): body velocity and rates, rotors N1..N9 (rad/s).
REGIMES = {
    "hover, one model (u 0)": (np.zeros(6), np.r_[LIFT, 0.0]),
    "hover, two models blended (u 20 ft/s)": (np.array([20.0, 0.5, 2.0, 0.01, 0.02, 0.01]), np.r_[LIFT, 0.0]),
    "hover-transition blend (u 60, N9 716 RPM)": (np.array([60.0, 0.5, 6.0, 0.01, 0.02, 0.01]), np.r_[LIFT, 75.0]),
    "transition (u 100, N9 907 RPM)": (np.array([100.0, 0.5, 6.0, 0.01, 0.02, 0.01]), np.r_[LIFT, 95.0]),
    "transition, slow pusher (u 100, N9 573 RPM)": (np.array([100.0, 0.5, 6.0, 0.01, 0.02, 0.01]), np.r_[LIFT, 60.0]),
    "transition-cruise blend (u 120, lift 286 RPM)": (np.array([120.0, 0.0, 8.0, 0.0, 0.01, 0.0]), np.r_[np.full(8, 30.0), 110.0]),
    "cruise (u 180)": (np.array([180.0, 0.0, 12.0, 0.01, 0.02, 0.0]), np.r_[np.zeros(8), 115.0]),
    "cruise-glider blend (u 180, N9 382 RPM)": (np.array([180.0, 0.0, 12.0, 0.01, 0.02, 0.0]), np.r_[np.zeros(8), 40.0]),
    "glider (u 180)": (np.array([180.0, 0.0, 12.0, 0.01, 0.02, 0.0]), np.zeros(9)),
}


def _median_cpu(fn, number: int, repeat: int) -> float:
    """Median CPU seconds of one of ``number`` calls over ``repeat`` runs (after a warm-up)."""
    fn(min(number, 10))
    runs = []
    for _ in range(repeat):
        t0 = time.thread_time()
        fn(number)
        runs.append((time.thread_time() - t0) / number)
    return statistics.median(runs)


def _static_inputs(x: np.ndarray, rotors: np.ndarray) -> tuple[float, np.ndarray]:
    """``(V, g0)``: the airspeed and the static part's unclipped inputs, as ``kernels.full_model`` builds them."""
    from guamtune.units import KNOT_FT_S

    u, v, w = x[:3]
    vel = math.sqrt(u * u + v * v + w * w)
    g0 = np.zeros(20)
    g0[:3] = x[:3] / KNOT_FT_S
    if u > 0.01:
        g0[3], g0[4] = math.degrees(math.asin(v / vel)), math.degrees(math.atan(w / u))
    g0[5:10] = SURFACES * 180.0 / math.pi
    g0[10:19] = rotors * 60.0 / (2.0 * math.pi)
    return vel, g0


def _aero_per_regime(veh) -> dict:
    """Per regime: the call, and its parts (the static part; the propulsor damping's two sums of the isolated
    propulsors, with the body rates and without; the rest, the call minus these, is inputs, airframe damping and
    scratch)."""
    from numba import njit

    kernel = veh.kernel
    fm = kernel.fm
    k = veh.kernels
    static, iso, buffers = k.static, k.isolated_propulsors, k.flow_buffers

    @njit
    def calls(x, rotors, surfaces, rho, a, params, out, n):
        for _ in range(n):
            x[0] += 1e-13  # a new input each call
            fm(x, rotors, surfaces, rho, a, params, out)

    @njit
    def static_calls(T, vel, rho, a, g0, n):
        g, out, tmp, m2 = np.empty(20), np.empty(6), np.empty(6), np.empty(6)
        for _ in range(n):
            g0[0] += 1e-13
            static(T, vel, rho, a, g0, g, out, tmp, m2, buffers(1)[0])

    @njit
    def iso_calls(T, x, rates, rpm, rho, a, n):
        s = 0.0
        for _ in range(n):
            x[0] += 1e-13
            s += iso(T, x[0], x[1], x[2], rates * x[3], rates * x[4], rates * x[5], rpm, rho, a, buffers(1)[0])[0]
        return s

    ref = veh.reference_kernels()
    T = k.tables_of(veh.params)
    out, st = np.empty(6), np.empty(6)
    rows = {}
    for name, (x, rotors) in REGIMES.items():
        assert veh.is_valid(x, rotors, SURFACES, RHO, A), name
        xs = x.copy()
        fast = _median_cpu(lambda n: calls(xs, rotors, SURFACES, RHO, A, kernel.params, out, n), 20000, 9)
        slow = _median_cpu(lambda n: [ref.forces_moments_full(x, rotors, SURFACES, RHO, A, veh.params, out, st)
                                      for _ in range(n)], 10, 5)
        vel, g0 = _static_inputs(x, rotors)
        rpm = rotors * 60.0 / (2.0 * math.pi)
        part = {"static_us": _median_cpu(lambda n: static_calls(T, vel, RHO, A, g0.copy(), n), 20000, 5),
                "damping_rates_us": _median_cpu(lambda n: iso_calls(T, x.copy(), 1.0, rpm, RHO, A, n), 20000, 5),
                "damping_still_us": _median_cpu(lambda n: iso_calls(T, x.copy(), 0.0, rpm, RHO, A, n), 20000, 5)}
        rows[name] = {"compiled_us": fast * 1e6, "reference_us": slow * 1e6, "speedup": slow / fast,
                      **{key: value * 1e6 for key, value in part.items()}}
    return rows


def _record_flight():
    """Fly all_regime with the RSLQR, recording every call of the plant's integration; return the plant, the calls and
    the flight's state log."""
    from guamtune.control.specs import load_controller
    from guamtune.flight import FlightSetup
    from guamtune.scenario.scenario import load_scenario
    from guamtune.simulation.plant import Plant

    scenario = load_scenario(SCENARIO)
    setup = FlightSetup.load([scenario], [("polynomial", guam_data_dir())])
    signature = inspect.signature(Plant.integrate_into)
    original = Plant.integrate_into
    record: dict = {"calls": []}

    def integrate_into(self, *args, **kwargs):
        bound = signature.bind(self, *args, **kwargs)
        a = dict(bound.arguments)
        if not record["calls"]:
            record.update(plant=self, logs=a["state_log"], first=a["state_log"][a["i0"]].copy(),
                          effector_shape=a["effector_log"].shape, memory=a["fault_memory"].copy(),
                          domain=None if a.get("domain_record") is None else a["domain_record"].copy())
        record["calls"].append({k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in a.items()
                                if k not in ("self", "state_log", "effector_log", "fault_memory", "domain_record")})
        return original(self, *args, **kwargs)

    Plant.integrate_into = integrate_into
    try:
        result = setup.fly(load_controller("rslqr"), scenario.name)
    finally:
        Plant.integrate_into = original
    assert result.metrics["completed"], "the recorded flight did not complete"
    return record


def _replay(record) -> tuple[float, np.ndarray, int]:
    """Integrate the recorded calls again; (CPU seconds, final state log, steps)."""
    plant = record["plant"]
    x_log = np.zeros_like(record["logs"])
    eff_log = np.zeros(record["effector_shape"])
    first = record["calls"][0]["i0"]
    x_log[first] = record["first"]
    memory = record["memory"].copy()
    domain = None if record["domain"] is None else record["domain"].copy()
    steps = 0
    t0 = time.thread_time()
    for call in record["calls"]:
        done, _ = plant.integrate_into(x_log, eff_log, fault_memory=memory, domain_record=domain, **call)
        steps += done
    return time.thread_time() - t0, x_log, steps


def _plant_alone() -> dict:
    from guamtune.simulation.plant_numpy import numpy_derivative

    record = _record_flight()
    flown = record["logs"]
    _replay(record)  # warm-up
    runs, last = [], None
    for _ in range(5):
        seconds, x_log, steps = _replay(record)
        runs.append(seconds)
        last = x_log
    assert np.array_equal(last[: steps + 1], flown[: steps + 1]), "the replay does not reproduce the flight"
    calls = record["calls"]
    simulated = sum(c["n_steps"] * c["dt_s"] for c in calls)
    # the reference: four numpy derivatives per RK4 step, timed at states spread over the flight
    plant = record["plant"]
    picks = np.linspace(0, len(calls) - 1, 25).astype(int)
    per_derivative = []
    for i in picks:
        state = flown[calls[i]["i0"]]
        cmd = calls[i]["commands13"]
        t_s = calls[i]["t0_s"]
        per_derivative.append(_median_cpu(lambda n: [numpy_derivative(plant, state, cmd, t_s) for _ in range(n)], 3, 3))
    ref_step = 4.0 * statistics.fmean(per_derivative)
    wall = statistics.median(runs)
    return {"scenario": "all_regime (the RSLQR's recorded commands)", "simulated_s": simulated, "steps": steps,
            "integrate_calls": len(calls), "cpu_s": wall, "cpu_s_runs": runs, "realtime_factor": simulated / wall,
            "us_per_step": wall / steps * 1e6, "reference_us_per_step": ref_step * 1e6,
            "reference_realtime_factor": simulated / (ref_step * steps), "speedup": ref_step * steps / wall,
            "note": "reference: four numpy derivatives per RK4 step (plant_numpy calling the vehicle's Python entry), "
                    "timed at 25 states of the flight"}


def run() -> dict:
    from guamtune.vehicle import load_vehicle

    veh = load_vehicle("polynomial", guam_data=guam_data_dir())
    aero, plant = _aero_per_regime(veh), _plant_alone()
    worst = max(aero, key=lambda name: aero[name]["compiled_us"])
    targets = {"aero_us_per_call": {"target": AERO_TARGET_US, "worst": aero[worst]["compiled_us"], "worst_regime": worst,
                                    "met": aero[worst]["compiled_us"] <= AERO_TARGET_US},
               "plant_realtime_factor": {"target": PLANT_TARGET_REALTIME, "measured": plant["realtime_factor"],
                                         "met": plant["realtime_factor"] >= PLANT_TARGET_REALTIME}}
    return {"aero_per_regime": aero, "plant_alone": plant, "targets": targets}


def table(result: dict) -> str:
    """The result as a table a user reads."""
    lines = ["Polynomial forces and moments per call, as the plant calls them (CPU us, median), and its parts: the static",
             "part, the propulsor damping's isolated propulsors with the body rates and without",
             f"  {'regime':48s} {'compiled':>9s} {'reference':>10s} {'speedup':>8s} {'static':>7s} {'rates':>6s} "
             f"{'still':>6s}"]
    for name, row in result["aero_per_regime"].items():
        lines.append(f"  {name:48s} {row['compiled_us']:9.2f} {row['reference_us']:10.0f} {row['speedup']:7.0f}x "
                     f"{row['static_us']:7.2f} {row['damping_rates_us']:6.2f} {row['damping_still_us']:6.2f}")
    p = result["plant_alone"]
    lines += ["", f"Plant alone, {p['scenario']}: {p['simulated_s']:.0f} s simulated, {p['steps']} RK4 steps, "
              f"{p['integrate_calls']} calls",
              f"  compiled : {p['cpu_s']:.3f} s CPU, {p['us_per_step']:.2f} us per step, {p['realtime_factor']:.0f}x real time",
              f"  reference: {p['reference_us_per_step']:.0f} us per step, {p['reference_realtime_factor']:.2f}x real time "
              f"(compiled {p['speedup']:.0f}x faster)"]
    t = result["targets"]
    a, r = t["aero_us_per_call"], t["plant_realtime_factor"]
    lines += ["", "Targets (issue 17; CPU time of this run, so a loaded machine reads slower):",
              f"  forces and moments <= {a['target']:g} us per call in every regime: {'met' if a['met'] else 'NOT met'} "
              f"(worst {a['worst']:.2f} us, {a['worst_regime']})",
              f"  plant alone >= {r['target']:g}x real time on all_regime: {'met' if r['met'] else 'NOT met'} "
              f"({r['measured']:.0f}x)"]
    return "\n".join(lines)
