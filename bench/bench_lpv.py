"""Issue 3: building the default LPV grid on one core, and loading it from the cache."""

from __future__ import annotations

import tempfile
import time

from bench.common import guam_data_dir


def run() -> dict:
    from guamtune.trim.lpv import LPVGrid, load_or_build_lpv
    from guamtune.vehicle import load_vehicle

    veh = load_vehicle("polynomial", guam_data=guam_data_dir())
    grid = LPVGrid()
    with tempfile.TemporaryDirectory() as folder:
        t0 = time.perf_counter()
        model, _, cached = load_or_build_lpv(veh, grid, cache_dir=folder)
        build = time.perf_counter() - t0
        assert not cached
        loads = []
        for _ in range(5):
            t0 = time.perf_counter()
            _, _, cached = load_or_build_lpv(veh, grid, cache_dir=folder)
            loads.append(time.perf_counter() - t0)
            assert cached
    n = grid.size
    return {"grid_points": n, "build_s": build, "build_per_point_ms": build / n * 1e3,
            "load_from_cache_median_s": sorted(loads)[2], "trimmed": int(model.success.sum()),
            "worst_residual": float(model.residual[model.success].max()),
            "note": "build includes compiling the plant's kernels in this process (about 4 s)"}
