"""The parallel benchmark's projection model (bench/bench_parallel.py) on hand-worked schedules."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def model():
    spec = importlib.util.spec_from_file_location("bench_parallel_model", REPO / "bench" / "bench_parallel.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_makespan_of_hand_worked_schedules(model):
    # four 1 s tasks on two workers: two waves
    assert model.makespan([1.0] * 4, 2, 0.0, 0.0) == pytest.approx(2.0)
    # the long task first: the three short ones share the other worker; long task last: it is the tail
    assert model.makespan([3.0, 1.0, 1.0, 1.0], 2, 0.0, 0.0) == pytest.approx(3.0)
    assert model.makespan([1.0, 1.0, 1.0, 3.0], 2, 0.0, 0.0) == pytest.approx(4.0)
    # overhead per task: 4 x (1 + 0.5) on one worker
    assert model.makespan([1.0] * 4, 1, 0.5, 0.0) == pytest.approx(6.0)
    # dispatch-bound: 10 instant tasks on 64 workers, one started every 0.1 s, the first at 0.1 s
    assert model.makespan([0.0] * 10, 64, 0.0, 0.1) == pytest.approx(1.0)


def test_projection_of_a_generation_with_a_tail(model):
    # 40 candidates x 2 equal flights = 80 tasks of 2 s: on 64 workers two waves, the second a quarter full
    p = model.project([2.0], 40, 2, 0.0, 0.0, workers=(1, 64))
    one, many = p["rows"]
    assert p["tasks"] == 80 and one["generation_s"] == pytest.approx(160.0)
    assert many["generation_s"] == pytest.approx(4.0) and many["efficiency"] == pytest.approx(80 / 128)
    assert many["generation_s"] <= many["graham_bound_s"] + 1e-12
