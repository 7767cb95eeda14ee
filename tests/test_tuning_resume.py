"""A search killed with SIGKILL mid-generation resumes without repeating or losing an evaluation, and its
worker processes do not outlive it; a Dask cluster on loopback runs a search end to end."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import psutil
import pytest

from guamtune.tuning import RunOptions, RunSpec, history_frame, load_bounds, optimize
from tuning_fakes import AnalyticEvaluator, write_bounds

FAKES = Path(__file__).with_name("tuning_fakes.py")
FRONT_COLUMNS = ["eval_id", "param_hash", "obj.tracking", "obj.effort"]
SEARCHES, POPULATION, GENERATIONS = 2, 8, 4
TOTAL = SEARCHES * POPULATION * GENERATIONS


def _rows(path: Path) -> int:
    return path.read_text().count("\n") - 1 if path.exists() else 0


def test_kill_9_mid_generation_then_resume(tmp_path):
    bounds_path = write_bounds(tmp_path)
    out = tmp_path / "killed"
    history = out / "history.csv"
    # Two searches of 8 on two loky workers, 0.15 s per evaluation: a generation (16) takes ~1.2 s.
    proc = subprocess.Popen([sys.executable, str(FAKES), str(bounds_path), str(out), "--sleep", "0.15", "--jobs", "2",
                             "--searches", str(SEARCHES)], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60.0
    while _rows(history) < 2 * POPULATION + 3:  # into generation 1
        assert proc.poll() is None, proc.stderr.read().decode()
        assert time.monotonic() < deadline, "the search did not get going"
        time.sleep(0.01)
    workers = psutil.Process(proc.pid).children(recursive=True)
    assert len(workers) >= 2
    os.kill(proc.pid, signal.SIGKILL)  # the search's process only: its workers must not outlive it
    proc.wait(timeout=10)
    _, alive = psutil.wait_procs(workers, timeout=5.0)
    assert not alive, [w.cmdline() for w in alive]
    proc.stderr.close()
    before = history.read_text()
    n_before = _rows(history)
    assert 2 * POPULATION < n_before < 4 * POPULATION  # killed inside generation 1
    with history.open("a") as f:
        f.write("s1-g001-i007,1,1,7,ok,True,,0.15,host")  # and a row torn by the kill

    bounds = load_bounds(bounds_path)
    evaluator = AnalyticEvaluator.for_bounds(bounds)
    resumed = optimize(bounds, evaluator, RunOptions(out, searches=SEARCHES, resume=True))
    straight = optimize(bounds, evaluator, RunOptions(tmp_path / "straight", searches=SEARCHES))

    assert (resumed.replayed, resumed.evaluated) == (n_before, TOTAL - n_before)
    after = history.read_text()
    assert after.startswith(before) and "s1-g001-i007,1,1,7,ok,True,,0.15,host\n" not in after
    raw = pd.read_csv(history)
    assert len(raw) == TOTAL and raw["eval_id"].is_unique  # every evaluation exactly once
    assert set(raw["eval_id"]) == {f"s{s}-g{g:03d}-i{i:03d}" for s in range(SEARCHES) for g in range(GENERATIONS)
                                   for i in range(POPULATION)}
    spec = RunSpec.from_bounds(bounds)
    cols = FRONT_COLUMNS + ["con.attitude@hover_to_60"]
    pd.testing.assert_frame_equal(history_frame(out, spec)[cols], history_frame(tmp_path / "straight", spec)[cols])
    pd.testing.assert_frame_equal(resumed.front[FRONT_COLUMNS], straight.front[FRONT_COLUMNS])
    assert resumed.chosen == straight.chosen


@pytest.mark.parametrize("processes", [True, False], ids=["processes", "threads"])
def test_dask_local_cluster_on_loopback(tmp_path, processes):
    distributed = pytest.importorskip("distributed")
    bounds = load_bounds(write_bounds(tmp_path))
    evaluator = AnalyticEvaluator.for_bounds(bounds, sleep_s=0.005, raise_above=("kx", 0.45))
    reference = optimize(bounds, evaluator, RunOptions(tmp_path / "serial"))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=processes, protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        result = optimize(bounds, evaluator, RunOptions(tmp_path / "dask", scheduler=cluster.scheduler_address))
    assert result.backend.startswith(f"dask at {cluster.scheduler_address}, 2 workers")
    assert result.evaluated == POPULATION * GENERATIONS and result.failed > 0
    pd.testing.assert_frame_equal(result.front[FRONT_COLUMNS], reference.front[FRONT_COLUMNS])
    h = history_frame(tmp_path / "dask", RunSpec.from_bounds(bounds))
    if processes:
        assert h["worker"].nunique() == 2  # both worker processes evaluated
    assert (tmp_path / "dask" / "controllers" / "knee.yaml").is_file()


def test_unreachable_scheduler_is_bad_input(tmp_path):
    from guamtune.errors import GuamtuneInputError

    bounds = load_bounds(write_bounds(tmp_path))
    with pytest.raises(GuamtuneInputError, match="--scheduler tcp://127.0.0.1:9: cannot connect"):
        from guamtune.tuning.backends import DaskBackend

        DaskBackend(AnalyticEvaluator.for_bounds(bounds), "tcp://127.0.0.1:9", timeout_s=1.0)


def test_a_run_names_its_bounds_file_relative_to_the_checkout(tmp_path, monkeypatch):
    """Committed run directories name the bounds file as the checkout does (configs/bounds/x.yaml), not by the
    absolute path of the machine that ran them; outside the working directory the path stays absolute."""
    from guamtune.tuning.rundir import _portable

    (tmp_path / "configs" / "bounds").mkdir(parents=True)
    inside = tmp_path / "configs" / "bounds" / "x.yaml"
    inside.write_text("name: x\n")
    monkeypatch.chdir(tmp_path)
    assert _portable(inside) == "configs/bounds/x.yaml"
    monkeypatch.chdir(inside.parent)
    assert _portable(tmp_path / "elsewhere.yaml") == str((tmp_path / "elsewhere.yaml").resolve())
