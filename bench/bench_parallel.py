"""Issue 17: the search's parallel side, with the real flight evaluator on a robust set's flights.

(a) Fixed costs per flight, in a fresh worker process: the process's set-up (unpickling the evaluator, loading the
    scenarios, the vehicles and their LPV models from the disk cache; the first flight's extra time, numba's caches
    loading), then per flight (medians): trim, controller construction, simulation, scoring (log and metrics), the
    rest of the evaluator; and the task overhead: a task's wall time seen by the search's process less the time
    the worker spent in it (serialisation, scheduling, the result's way back), and the search's own bookkeeping
    per flight (``flights.csv``'s append, fsync'd).
(b) Throughput: ``N_FLIGHTS`` flights of ``mpc_robust.yaml``'s train split, each one task, on 1 and 2 local Dask
    workers (``distributed.LocalCluster``: processes, one thread each, TCP on loopback) and on joblib's loky pool
    with 1 and 2 processes, through the search's own backends (``guamtune.tuning.backends``), workers warmed up
    first (a search's workers live for the whole search).  Parallel efficiency ``T1 / (2 T2)``; it splits into
    ``busy`` (the workers' time in flights over 2 T2: what scheduling and the batch's tail lose) and ``slowdown``
    (a flight's wall time on 2 workers over 1: what the machine's shared cores, caches and memory lose; its thread
    CPU time's ratio beside it).
(c) A projection to P workers (64) of a generation, from the measured figures.  The model: a generation is one
    batch of ``C x F`` tasks (candidates x flights, the engine's order: every candidate's first flight, then the
    second ...), then a barrier (NSGA-II is told the whole generation).  Workers take the next task as they come
    free; task ``j`` occupies a worker ``d_j + o`` (``d_j`` the measured flight times, cycled; ``o`` the measured
    per-task overhead); the search's process dispatches and books tasks one at a time, ``s`` each (its CPU time
    per null task on Dask: the client's and, in a LocalCluster, the scheduler's work; plus the flight log's
    fsync'd append), so at most ``1 / s`` tasks a second.  The generation's time ``T(P)`` is this list schedule's
    makespan, simulated; efficiency ``E(P) = T(1) / (P T(P))``.  Graham's bound ``T(P) <= W / P + (1 - 1 / P)
    d_max`` (``W`` the total work) is printed beside it: with a few tasks per worker the barrier's tail (the
    longest flight) dominates; the same tasks ordered longest first (LPT) beside it, for what ordering could
    recover.  Projected: the robust search (32 candidates x 16 train flights) and the
    all-regime pair (40 x 2 flights).  Racing (flights skipped) and per-process set-up (once per worker per
    search) are left out.

The machine's load (``os.getloadavg``) is recorded before and after: on a shared machine the efficiency figures are
depressed by whatever else runs.
"""

from __future__ import annotations

import os
import pickle
import socket
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

ROOT = Path(__file__).resolve().parents[1]
ROBUST = ROOT / "configs" / "bounds" / "mpc_robust.yaml"
#: Train flights of the robust set flown in each throughput run (the set's first; its two all-regime files first).
N_FLIGHTS = 12
#: Flights of the per-flight cost breakdown (the shortest of those ``N_FLIGHTS``), each flown ``COST_REPEATS`` times.
COST_FLIGHTS = 2
COST_REPEATS = 2
#: Trivial tasks timed for the per-task overhead.
NULL_TASKS = 40
PROJECTED_WORKERS = (1, 2, 4, 8, 16, 32, 64)
ROBUST_GENERATION = (32, 16)  # mpc_robust.yaml: population x train flights
PAIR_GENERATION = (40, 2)  # mpc_paper.yaml: population x flights


class NullEvaluator:
    """The real evaluator's payload (pickled size), returning at once: what a task costs beyond its flight."""

    def __init__(self, evaluator: Any) -> None:
        self.evaluator = evaluator

    def __call__(self, params: Mapping[str, Any], scenario_names: Sequence[str]) -> dict[str, Any]:
        return {"metrics": {n: {"completed": True} for n in scenario_names}, "status": "ok"}


class CpuTimed:
    """The real evaluator, each flight's thread CPU time added to its metrics (``bench_cpu_s``): on a loaded
    machine a flight's wall time counts the other processes' work, its CPU time does not."""

    def __init__(self, evaluator: Any) -> None:
        self.evaluator = evaluator

    def _setup(self):
        return self.evaluator._setup()

    def __call__(self, params: Mapping[str, Any], scenario_names: Sequence[str]) -> Mapping[str, Any]:
        t0 = time.thread_time()
        result = self.evaluator(params, scenario_names)
        cpu = time.thread_time() - t0
        for name in scenario_names:
            result.setdefault("metrics", {}).setdefault(name, {})["bench_cpu_s"] = cpu
        return result


def _warm(shipped, params: Mapping[str, Any], flight: str) -> dict[str, float]:
    """In a worker: load the evaluator's set-up and fly one flight (numba's caches, first-call costs); timed."""
    t0 = time.perf_counter()
    evaluator = shipped.get()
    t1 = time.perf_counter()
    setup = getattr(evaluator, "_setup", None)
    if callable(setup):
        setup()
    t2 = time.perf_counter()
    evaluator(dict(params), (flight,))
    t3 = time.perf_counter()
    evaluator(dict(params), (flight,))
    t4 = time.perf_counter()
    return {"unpickle_s": t1 - t0, "setup_s": t2 - t1, "first_flight_s": t3 - t2, "second_flight_s": t4 - t3,
            "pid": os.getpid()}


def _flight_costs(shipped, params: Mapping[str, Any], flights: Sequence[str], repeats: int) -> dict[str, Any]:
    """In a worker: each flight ``repeats`` times, its evaluator call split into trim, controller construction,
    simulation, scoring (log and metrics) and the rest (the parts' wall times, from wrappers of closed_loop's)."""
    from guamtune.flight import closed_loop

    parts = ("trim", "build_controller", "simulate", "compute_metrics")
    timers: dict[str, float] = {}
    originals = {name: getattr(closed_loop, name) for name in parts}
    original_log = closed_loop.FlightLog.from_simulation

    def timed(name, fn):
        def wrapper(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                timers[name] = timers.get(name, 0.0) + time.perf_counter() - t0
        return wrapper

    for name in parts:
        setattr(closed_loop, name, timed(name, originals[name]))
    closed_loop.FlightLog.from_simulation = timed("flight_log", original_log)
    evaluator = shipped.get()
    rows = []
    try:
        for flight in flights:
            for _ in range(repeats):
                timers.clear()
                t0 = time.perf_counter()
                result = evaluator(dict(params), (flight,))
                total = time.perf_counter() - t0
                m = result["metrics"].get(flight, {})
                row = {"flight": flight, "evaluator_s": total, "simulated_s": m.get("simulated_time_s", 0.0),
                       "trim_s": timers.get("trim", 0.0), "controller_s": timers.get("build_controller", 0.0),
                       "simulate_s": timers.get("simulate", 0.0),
                       "scoring_s": timers.get("compute_metrics", 0.0) + timers.get("flight_log", 0.0)}
                row["other_s"] = total - row["trim_s"] - row["controller_s"] - row["simulate_s"] - row["scoring_s"]
                row["first_in_process"] = not any(r["flight"] == flight for r in rows)
                rows.append(row)
    finally:
        for name in parts:
            setattr(closed_loop, name, originals[name])
        closed_loop.FlightLog.from_simulation = original_log
    return {"rows": rows, "pid": os.getpid(), "host": socket.gethostname()}


def _run_backend(backend, tasks) -> dict[str, Any]:
    """The wall time of all ``tasks`` on ``backend`` and the workers' time in each."""
    t0, c0 = time.perf_counter(), time.process_time()
    outcomes = dict(backend.run(tasks))
    wall, main_cpu = time.perf_counter() - t0, time.process_time() - c0
    bad = [o.error for o in outcomes.values() if o.status == "error"]
    if bad:
        raise RuntimeError(f"a benchmark flight failed: {bad[0]}")
    task_s = [outcomes[i].wall_time_s for i in range(len(tasks))]
    cpu_s = [outcomes[i].metrics.get(tasks[i][1][0], {}).get("bench_cpu_s", 0.0) for i in range(len(tasks))]
    return {"wall_s": wall, "main_cpu_s": main_cpu, "task_s": task_s, "work_s": sum(task_s), "cpu_s": cpu_s, "cpu_work_s": sum(cpu_s),
            "workers": sorted({outcomes[i].worker for i in range(len(tasks))})}


def _local_cluster(n_workers: int):
    from distributed import LocalCluster

    return LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, protocol="tcp", host="127.0.0.1",
                        dashboard_address=None, silence_logs=40)


def _dask(evaluator, params, tasks, warm_flight: str, n_workers: int, null_tasks, costs: bool) -> dict[str, Any]:
    from guamtune.tuning.backends import DaskBackend

    out: dict[str, Any] = {}
    with _local_cluster(n_workers) as cluster:
        backend = DaskBackend(evaluator, cluster.scheduler_address)
        try:
            client = backend.client
            client.wait_for_workers(n_workers)
            out["warm"] = list(client.run(_warm, backend.shipped, params, warm_flight).values())  # fresh processes
            if costs:
                out["costs"] = client.submit(_flight_costs, backend.shipped, params, costs, COST_REPEATS,
                                             pure=False).result()
            out["run"] = _run_backend(backend, tasks)
        finally:
            backend.close()
        null = DaskBackend(NullEvaluator(evaluator), cluster.scheduler_address)
        try:
            out["null"] = _run_backend(null, null_tasks)
        finally:
            null.close()
    return out


def _joblib(evaluator, params, tasks, warm_flight: str, jobs: int, null_tasks) -> dict[str, Any]:
    from joblib import Parallel, delayed

    from guamtune.tuning.backends import JoblibBackend

    backend = JoblibBackend(evaluator, jobs)
    warm = Parallel(n_jobs=jobs, backend="loky")(delayed(_warm)(backend.shipped, params, warm_flight)
                                                 for _ in range(jobs))
    out = {"warm": warm, "run": _run_backend(backend, tasks)}
    out["null"] = _run_backend(JoblibBackend(NullEvaluator(evaluator), jobs), null_tasks)
    from joblib.externals.loky import get_reusable_executor

    get_reusable_executor().shutdown(wait=True)  # the next run starts its own processes
    return out


def _flight_log_append_s(n: int = 50) -> float:
    """The search's bookkeeping of one flight: a ``flights.csv`` line appended and fsync'd (median)."""
    from guamtune.tuning.backends import Outcome
    from guamtune.tuning.flights import FlightLog, FlightRecord

    times = []
    with tempfile.TemporaryDirectory() as folder:
        log = FlightLog(Path(folder) / "flights.csv", resume=False)
        metrics = {"max_path_deviation_ft": 1.0, **{f"metric_{i}": float(i) for i in range(60)}}
        try:
            for i in range(n):
                record = FlightRecord.of("0" * 16, f"robust/train/{i:03d}",
                                         Outcome("ok", "", {f"robust/train/{i:03d}": metrics}, 1.0, "polynomial"),
                                         "2026-01-01T00:00:00+00:00")
                t0 = time.perf_counter()
                log.append(record)
                times.append(time.perf_counter() - t0)
        finally:
            log.close()
    return statistics.median(times)


def makespan(durations: Sequence[float], workers: int, overhead_s: float, dispatch_s: float) -> float:
    """The model's generation time: tasks in order, each to the first worker free, ``durations[j] + overhead_s``
    on it, the dispatcher starting at most one task per ``dispatch_s`` (see the module docstring)."""
    free = [0.0] * workers
    clock = 0.0
    end = 0.0
    for d in durations:
        k = min(range(workers), key=free.__getitem__)
        clock = max(clock + dispatch_s, free[k])
        free[k] = clock + d + overhead_s
        end = max(end, free[k])
    return end


def project(flight_s: Sequence[float], candidates: int, flights: int, overhead_s: float, dispatch_s: float,
            workers: Sequence[int] = PROJECTED_WORKERS) -> dict[str, Any]:
    """A generation of ``candidates x flights`` tasks, the flights' times cycled from ``flight_s``, on each number of
    workers: the model's time and efficiency, and Graham's bound."""
    per_flight = [flight_s[f % len(flight_s)] for f in range(flights)]
    durations = [per_flight[f] for f in range(flights) for _ in range(candidates)]  # the engine's flight-major order
    work = sum(d + overhead_s for d in durations)
    t1 = makespan(durations, 1, overhead_s, dispatch_s)
    longest_first = sorted(durations, reverse=True)
    rows = []
    for p in workers:
        t = makespan(durations, p, overhead_s, dispatch_s)
        t_lpt = makespan(longest_first, p, overhead_s, dispatch_s)
        rows.append({"workers": p, "generation_s": t, "efficiency": t1 / (p * t),
                     "efficiency_longest_first": t1 / (p * t_lpt),
                     "graham_bound_s": work / p + (1 - 1 / p) * max(durations), "tasks_per_worker": len(durations) / p})
    return {"candidates": candidates, "flights": flights, "tasks": len(durations), "work_s": work,
            "longest_flight_s": max(durations), "rows": rows}


def _median(values: Sequence[float]) -> float:
    return statistics.median(values) if values else float("nan")


def run() -> dict:
    from guamtune.scenario.scenario import load_scenario
    from guamtune.tuning import load_bounds
    from guamtune.tuning.backends import run_task  # noqa: F401  (the task workers run)
    from guamtune.tuning.flight_evaluator import make_evaluator

    load_before = os.getloadavg()
    bounds = load_bounds(ROBUST)
    flight_evaluator = make_evaluator(bounds, tuple(load_scenario(s.path) for s in bounds.scenarios))
    t0 = time.perf_counter()
    flight_evaluator.prepare()  # LPV models into the disk cache (built the first time), as the command line does
    prepare_s = time.perf_counter() - t0
    evaluator = CpuTimed(flight_evaluator)
    params = dict(bounds.fixed)  # the paper's MPC (its defaults) at the set's horizons: a first-generation candidate
    names = list(bounds.flight_names[:N_FLIGHTS])
    tasks = [(params, (n,)) for n in names]
    null_tasks = [(params, (n,)) for n in (names * NULL_TASKS)[:NULL_TASKS]]
    durations = {n: load_scenario_duration(flight_evaluator, n) for n in names}
    shortest = sorted(names, key=durations.get)
    warm_flight, cost_flights = shortest[0], shortest[1:1 + COST_FLIGHTS]

    out: dict[str, Any] = {"flights": names, "simulated_s": durations, "prepare_main_process_s": prepare_s,
                           "payload_bytes": len(pickle.dumps(flight_evaluator, protocol=pickle.HIGHEST_PROTOCOL)),
                           "cpu_count": os.cpu_count()}
    out["dask_1"] = _dask(evaluator, params, tasks, warm_flight, 1, null_tasks, costs=cost_flights)
    out["dask_2"] = _dask(evaluator, params, tasks, warm_flight, 2, null_tasks, costs=[])
    out["joblib_1"] = _joblib(evaluator, params, tasks, warm_flight, 1, null_tasks)
    out["joblib_2"] = _joblib(evaluator, params, tasks, warm_flight, 2, null_tasks)
    out["flight_log_append_s"] = _flight_log_append_s()
    out["load_average"] = {"before": load_before, "after": os.getloadavg()}
    _summarise(out)
    return out


def load_scenario_duration(evaluator, name: str) -> float:
    """A flight's simulated duration (s), from its scenario (as its worker materialises it)."""
    from guamtune.scenario.scenario import load_scenario
    from guamtune.tuning.sets import flight_scenario

    entry = next(e for e in evaluator.scenarios if e[0] == name)
    return float((load_scenario(entry[1]) if len(entry) == 4 else flight_scenario(entry[4])).duration_s)


def _summarise(out: dict[str, Any]) -> None:
    """Per-flight medians, efficiencies and the projection, from the raw measurements in ``out``."""
    rows = out["dask_1"]["costs"]["rows"]
    again = [r for r in rows if not r["first_in_process"]] or rows
    costs = {k: _median([r[k] for r in again]) for k in ("evaluator_s", "trim_s", "controller_s", "simulate_s",
                                                           "scoring_s", "other_s", "simulated_s")}
    costs["first_trim_s"] = _median([r["trim_s"] for r in rows if r["first_in_process"]])
    costs["fixed_s"] = costs["trim_s"] + costs["controller_s"] + costs["scoring_s"] + costs["other_s"]
    costs["fixed_share"] = costs["fixed_s"] / costs["evaluator_s"]
    warm = out["dask_1"]["warm"][0]
    costs["process_setup_s"] = warm["unpickle_s"] + warm["setup_s"]
    costs["first_flight_extra_s"] = warm["first_flight_s"] - warm["second_flight_s"]
    summary: dict[str, Any] = {"per_flight": costs}
    for kind in ("dask", "joblib"):
        one, two = out[f"{kind}_1"], out[f"{kind}_2"]
        n = len(one["run"]["task_s"])
        t1, t2 = one["run"]["wall_s"], two["run"]["wall_s"]
        summary[kind] = {
            "t1_s": t1, "t2_s": t2, "efficiency": t1 / (2 * t2),
            "busy": two["run"]["work_s"] / (2 * t2), "slowdown": two["run"]["work_s"] / one["run"]["work_s"],
            "cpu_slowdown": two["run"]["cpu_work_s"] / one["run"]["cpu_work_s"],
            "task_overhead_s": (t1 - one["run"]["work_s"]) / n,
            "null_task_s_1": one["null"]["wall_s"] / len(one["null"]["task_s"]),
            "null_task_s_2": two["null"]["wall_s"] / len(two["null"]["task_s"]),
            "null_task_main_cpu_s": one["null"]["main_cpu_s"] / len(one["null"]["task_s"]),
            "workers_2": len(two["run"]["workers"])}
    flight_s = out["dask_1"]["run"]["task_s"]
    overhead = max(summary["dask"]["task_overhead_s"], 0.0)
    dispatch = summary["dask"]["null_task_main_cpu_s"] + out["flight_log_append_s"]
    all_regime = [s for s, n in zip(flight_s, out["flights"]) if n.startswith("all_regime")] or flight_s
    summary["model"] = {"overhead_s": overhead, "dispatch_s": dispatch, "flight_s": flight_s}
    summary["projection_robust"] = project(flight_s, *ROBUST_GENERATION, overhead, dispatch)
    summary["projection_pair"] = project([max(all_regime)], *PAIR_GENERATION, overhead, dispatch)
    out["summary"] = summary


def table(result: dict) -> str:
    """The result as a table a user reads."""
    s = result["summary"]
    c = s["per_flight"]
    la = result["load_average"]
    lines = [f"Parallel search: {len(result['flights'])} robust-set flights as single tasks "
             f"({', '.join(result['flights'])}); {result['cpu_count']} cores, load average "
             f"{la['before'][0]:.2f} before, {la['after'][0]:.2f} after",
             "  per flight, fresh Dask worker (medians, wall s, flights flown again in the process):",
             f"    evaluator call {c['evaluator_s']:.3f} for {c['simulated_s']:.0f} s simulated: simulation "
             f"{c['simulate_s']:.3f}, trim {c['trim_s']:.3f}, controller {c['controller_s']:.3f}, scoring "
             f"{c['scoring_s']:.3f}, other {c['other_s']:.3f}",
             f"    fixed (all but the simulation) {c['fixed_s']:.3f} s = {100 * c['fixed_share']:.1f}% of the flight",
             f"    per process, once: set-up {c['process_setup_s']:.2f} s (scenarios, vehicles, LPV from the cache), "
             f"first flight +{c['first_flight_extra_s']:.2f} s; each flight's trim, at its first flight in a process "
             f"{c['first_trim_s']:.3f} s",
             f"    per task: Dask overhead {s['dask']['task_overhead_s'] * 1e3:.1f} ms (a null task "
             f"{s['dask']['null_task_s_1'] * 1e3:.1f} ms on 1 worker, {s['dask']['null_task_s_2'] * 1e3:.1f} ms on 2; "
             f"the search's process's CPU {s['dask']['null_task_main_cpu_s'] * 1e3:.1f} ms), joblib "
             f"{s['joblib']['task_overhead_s'] * 1e3:.1f} ms (null {s['joblib']['null_task_s_1'] * 1e3:.1f} ms); "
             f"payload {result['payload_bytes'] / 1024:.1f} KiB; flights.csv append "
             f"{result['flight_log_append_s'] * 1e3:.2f} ms",
             f"  {'backend':8s} {'T1 s':>8s} {'T2 s':>8s} {'efficiency':>11s} {'busy':>6s} {'slowdown':>9s}"]
    for kind in ("dask", "joblib"):
        k = s[kind]
        lines.append(f"  {kind:8s} {k['t1_s']:8.2f} {k['t2_s']:8.2f} {100 * k['efficiency']:10.1f}% "
                     f"{100 * k['busy']:5.1f}% {k['slowdown']:9.3f} {k['cpu_slowdown']:6.3f}")
    lines.append("  (efficiency T1 / (2 T2); busy: workers' flight time / (2 T2); slowdown: a flight's wall time on 2 "
                 "workers / on 1, (CPU) its thread CPU time's)")
    m = s["model"]
    lines.append(f"  projection (list schedule of a generation, per-task overhead {m['overhead_s'] * 1e3:.1f} ms, "
                 f"dispatch {m['dispatch_s'] * 1e3:.1f} ms per task, barrier at the generation's end):")
    for key, what in (("projection_robust", "robust search"), ("projection_pair", "all-regime pair")):
        p = s[key]
        row = "  ".join(f"P={r['workers']}: {r['generation_s']:.0f} s {100 * r['efficiency']:.0f}%"
                        for r in p["rows"])
        lpt = "  ".join(f"P={r['workers']}: {100 * r['efficiency_longest_first']:.0f}%" for r in p["rows"])
        lines.append(f"    {what} ({p['candidates']} x {p['flights']} = {p['tasks']} tasks, longest "
                     f"{p['longest_flight_s']:.1f} s): {row}")
        lines.append(f"      the same tasks longest first: {lpt}")
    return "\n".join(lines)
