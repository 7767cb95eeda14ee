"""Timing helpers: medians of repeated runs (these machines are shared and noisy), one core."""

from __future__ import annotations

import os
import statistics
import time
from typing import Callable

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


def time_per_call(fn: Callable[[], object], number: int, repeat: int = 7) -> dict[str, float]:
    """Median and spread of the time of one call, from ``repeat`` runs of ``number`` calls (after a warm-up)."""
    fn()
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        runs.append((time.perf_counter() - t0) / number)
    return {"median_s": statistics.median(runs), "min_s": min(runs), "max_s": max(runs), "calls": number, "repeats": repeat}


def guam_data_dir() -> str:
    from pathlib import Path

    env = os.environ.get("GUAMTUNE_GUAM_DATA")
    return env if env else str(Path(__file__).resolve().parents[2] / "shared" / "guam")
