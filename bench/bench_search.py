"""Issue 17: the time of a 40 x 25 search of the all-regime pair on two cores, extrapolated from a short run.

The search of ``BOUNDS`` (the all-regime pair, nominal and with N7 at 50%) runs ``GENERATIONS`` generations at the
bounds file's population (40) with ``JOBS`` joblib processes, exactly as ``guamtune optimize --jobs 2`` (a
temporary run directory, no figures).  Each generation's wall time is measured (the engine's
``GenerationStats``: from asking NSGA-II for the candidates to writing pareto.csv and summary.json); the full
search's time is estimated as ``generations x`` the median of the measured generations (the bounds file's
generations, 25).  The first generation is the bounds file's initial candidates and random ones, many of which
abort early (a shorter flight); later generations fly more flights to the end, so this estimate is low by the
difference (``simulated_per_generation_s`` says how much each generation flew).  The per-process start-up (the
first generation's) is in it.

Also reported: flights, simulated seconds per wall second, the generation's parallel efficiency
(the flights' wall time over ``JOBS x`` the generation's), and the real-time factor per core a 20-minute
search would need.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
BOUNDS = ROOT / "configs" / "bounds" / "mpc_extended.yaml"
GENERATIONS = 2  # measured; the estimate is for the bounds file's own generations
POPULATION: int | None = None  # None: the bounds file's (40); smaller only to try the suite out
JOBS = 2
TARGET_S = 20 * 60.0


def run() -> dict:
    from guamtune.scenario.scenario import load_scenario
    from guamtune.tuning import RunOptions, TuningCallback, load_bounds, optimize
    from guamtune.tuning.flight_evaluator import make_evaluator
    from guamtune.tuning.flights import read_flights

    bounds = load_bounds(BOUNDS)
    full_generations, population = bounds.generations, POPULATION or bounds.population
    short = bounds.with_search(population=population, generations=GENERATIONS)
    evaluator = make_evaluator(short, tuple(load_scenario(s.path) for s in short.scenarios))
    evaluator.prepare()
    stats = []

    class Collect(TuningCallback):
        def generation_finished(self, s) -> None:
            stats.append(s)

    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "search"
        t0 = time.perf_counter()
        optimize(short, evaluator, RunOptions(out, jobs=JOBS), callbacks=[Collect()])
        wall = time.perf_counter() - t0
        flights = read_flights(out / "flights.csv")
    per_gen = [s.wall_time_s for s in stats]
    flown = [f for f in flights if f.status != "skipped"]
    simulated = sum(float(f.metrics.get("simulated_time_s", 0.0)) for f in flown)
    flight_wall = sum(f.wall_time_s for f in flown)
    median = statistics.median(per_gen)
    estimate = full_generations * median
    n_flights_full = population * full_generations * len(bounds.flight_names)
    simulated_full = population * full_generations * len(bounds.flight_names) * max(
        load_scenario(s.path).duration_s for s in bounds.scenarios)
    return {
        "bounds": str(BOUNDS.relative_to(ROOT)), "population": population, "generations_measured": GENERATIONS,
        "generations_full": full_generations, "jobs": JOBS, "wall_s": wall, "generation_wall_s": per_gen,
        "generation_evaluation_s": [s.evaluation_time_s for s in stats],
        "generation_failed": [s.failed for s in stats],
        "generation_efficiency": [s.evaluation_time_s / (JOBS * s.wall_time_s) for s in stats],
        "worker_processes": len({f.worker for f in flown}),  # JOBS when the pool's processes live across generations
        "flights_flown": len(flown), "flights_skipped": len(flights) - len(flown), "simulated_s": simulated,
        "simulated_per_generation_s": simulated / len(stats), "simulated_per_wall_s": simulated / wall,
        "mean_flight_wall_s": flight_wall / max(len(flown), 1),
        "estimate_full_search_s": estimate, "target_s": TARGET_S,
        "needed_realtime_factor_per_core": simulated_full / (TARGET_S * JOBS),
        "flights_full_search_at_most": n_flights_full,
        "load_average": {"before": load_before, "after": os.getloadavg()}, "cpu_count": os.cpu_count(),
    }


def table(result: dict) -> str:
    """The result as a table a user reads."""
    r = result
    gens = "  ".join(f"{w:.0f} s ({100 * e:.0f}%, {f} failed)" for w, e, f in
                     zip(r["generation_wall_s"], r["generation_efficiency"], r["generation_failed"]))
    la = r["load_average"]
    return "\n".join([
        f"Search time: {r['bounds']}, {r['population']} x {r['generations_measured']} generations measured, "
        f"--jobs {r['jobs']} ({r['cpu_count']} cores, load average {la['before'][0]:.2f} before, "
        f"{la['after'][0]:.2f} after)",
        f"  per generation (wall, efficiency, failed evaluations): {gens}",
        f"  {r['flights_flown']} flights flown ({r['flights_skipped']} skipped), mean {r['mean_flight_wall_s']:.2f} s "
        f"wall, on {r['worker_processes']} worker processes; {r['simulated_per_wall_s']:.0f} simulated s per wall s",
        f"  estimate of the {r['population']} x {r['generations_full']} search: {r['generations_full']} x median "
        f"generation = {r['estimate_full_search_s'] / 60:.1f} min (target {r['target_s'] / 60:.0f} min; needs "
        f"{r['needed_realtime_factor_per_core']:.0f}x real time per core if every flight ran to its end)",
    ])
