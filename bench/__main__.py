"""``python -m bench [vehicle] [lpv] [closed_loop] [plant] [parallel] [search] [--out FILE]``: run benchmarks, print
them (as a table where the suite has one, else JSON) and write their JSON."""

from __future__ import annotations

import argparse
import importlib
import json
import platform
import time
from pathlib import Path

import bench.common  # noqa: F401  (one core: sets the thread counts before numpy is imported)

SUITES = {"vehicle": "bench.bench_vehicle", "lpv": "bench.bench_lpv", "closed_loop": "bench.bench_closed_loop",
          "plant": "bench.bench_plant", "parallel": "bench.bench_parallel",
          "search": "bench.bench_search"}


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m bench", description=__doc__)
    parser.add_argument("suites", nargs="*", choices=[*SUITES, []], help="which benchmarks (default: all)")
    parser.add_argument("--out", type=Path, default=Path("bench/out/results.json"))
    args = parser.parse_args()
    names = args.suites or list(SUITES)
    import guamtune

    results = {"guamtune": guamtune.__version__, "python": platform.python_version(), "machine": platform.machine(),
               "date": time.strftime("%Y-%m-%d %H:%M:%S")}
    for name in names:
        t0 = time.perf_counter()
        suite = importlib.import_module(SUITES[name])
        results[name] = suite.run()
        results[name]["suite_wall_s"] = time.perf_counter() - t0
        print(suite.table(results[name]) if hasattr(suite, "table") else json.dumps({name: results[name]}, indent=2))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=2))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
