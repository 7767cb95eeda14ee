"""Failures of the infrastructure are not the candidates': Dask workers killed mid-search and brought back, a
cluster left without workers past the timeout, a lost scheduler, SIGTERM, and histories of earlier versions
that recorded such failures as infeasible candidates.  And what a long search shows on a terminal."""

from __future__ import annotations

import csv
import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pandas as pd
import psutil
import pytest
from distributed import Client, LocalCluster

from guamtune.tuning import RunOptions, RunSpec, TuningCallback, history_frame, load_bounds, optimize
from tuning_fakes import HOVER, AnalyticEvaluator, write_bounds

TESTS = Path(__file__).parent
FAKES = TESTS / "tuning_fakes.py"
DASK = Path(sys.executable).with_name("dask")
ROOT = TESTS.parent
FRONT_COLUMNS = ["eval_id", "param_hash", "obj.tracking", "obj.effort"]
TOTAL = 8 * 4  # the fake bounds' population x generations


def start_worker(address: str) -> subprocess.Popen:
    """A one-thread Dask worker process on loopback without a nanny (killed, it stays dead); tests/ on its path."""
    return subprocess.Popen([str(DASK), "worker", address, "--no-nanny", "--nthreads", "1", "--no-dashboard",
                             "--host", "127.0.0.1"], env={**os.environ, "PYTHONPATH": str(TESTS)},
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def wait_for_workers(address: str, n: int) -> None:
    with Client(address, timeout=30) as client:
        client.wait_for_workers(n, timeout=60)


def rows(history: Path) -> int:
    return history.read_text().count("\n") - 1 if history.exists() else 0


def wait_for_rows(history: Path, n: int, proc: subprocess.Popen | None = None) -> None:
    deadline = time.monotonic() + 60.0
    while rows(history) < n:
        assert proc is None or proc.poll() is None, proc.stderr.read()
        assert time.monotonic() < deadline, "the search did not get going"
        time.sleep(0.02)


@pytest.fixture
def scheduler():
    """A Dask scheduler on loopback (in this process, no workers) whose tasks fail at their worker's first death."""
    with LocalCluster(n_workers=0, processes=False, protocol="tcp", host="127.0.0.1", dashboard_address=None,
                      scheduler_kwargs={"allowed_failures": 0}) as cluster:
        yield cluster.scheduler_address


def test_dask_workers_all_killed_mid_search_then_one_back(tmp_path, scheduler):
    bounds = load_bounds(write_bounds(tmp_path))
    evaluator = AnalyticEvaluator.for_bounds(bounds, sleep_s=0.15)
    workers = [start_worker(scheduler) for _ in range(2)]
    wait_for_workers(scheduler, 2)
    waits = []

    class Waits(TuningCallback):
        def waiting_for_workers(self, timeout_s):
            waits.append((time.monotonic(), timeout_s))

    out, history = tmp_path / "run", tmp_path / "run" / "history.csv"
    with ThreadPoolExecutor(1) as pool:
        search = pool.submit(optimize, bounds, evaluator, RunOptions(out, scheduler=scheduler, worker_timeout_s=60.0),
                             [Waits()])
        wait_for_rows(history, 10)
        for w in workers:
            w.kill()  # SIGKILL, while they evaluate
        killed = time.monotonic()
        while not waits and time.monotonic() - killed < 10:
            time.sleep(0.02)
        assert waits and waits[0][0] - killed < 5.0 and waits[0][1] == 60.0
        n = rows(history)
        time.sleep(1.0)
        assert not search.done() and rows(history) == n  # waiting, neither finishing nor recording failures
        back = start_worker(scheduler)
        try:
            result = search.result(timeout=60)
        finally:
            back.kill()
    raw = pd.read_csv(history)
    assert len(raw) == TOTAL and raw["eval_id"].is_unique and (raw["status"] == "ok").all() and result.failed == 0
    reference = optimize(bounds, AnalyticEvaluator.for_bounds(bounds), RunOptions(tmp_path / "serial"))
    pd.testing.assert_frame_equal(result.front[FRONT_COLUMNS], reference.front[FRONT_COLUMNS])
    summary = json.loads((out / "summary.json").read_text())
    # the evaluations killed with their workers failed at once on this scheduler, and were run again
    assert summary["state"] == "finished" and summary["evaluations"]["lost_to_infrastructure"] >= 1


def test_cli_no_dask_worker_within_the_timeout_stops_interrupted_then_resumes(tmp_path, scheduler):
    bounds_path, out = write_bounds(tmp_path), tmp_path / "run"
    history = out / "history.csv"
    worker = start_worker(scheduler)
    wait_for_workers(scheduler, 1)
    proc = subprocess.Popen([sys.executable, str(FAKES), "guamtune", "optimize", "--bounds", str(bounds_path), "--out",
                             str(out), "--scheduler", scheduler, "--worker-timeout", "2"],
                            env={**os.environ, "FAKE_SLEEP_S": "0.1"}, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    wait_for_rows(history, 4, proc)
    worker.kill()
    killed = time.monotonic()
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 1, stderr
    assert 2.0 < time.monotonic() - killed < 15.0
    assert "no Dask workers: waiting (timeout 2 s)" in stderr
    assert (f"interrupted: the Dask cluster had no worker for 2 s; the finished evaluations are in {history}; "
            "continue with --resume.") in stderr and "Traceback" not in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["state"] == "interrupted" and "no worker for 2 s" in summary["sessions"][-1]["reason"]
    raw = pd.read_csv(history)
    assert 4 <= len(raw) < TOTAL and (raw["status"] == "ok").all()

    bounds = load_bounds(bounds_path)
    back = start_worker(scheduler)
    try:
        resumed = optimize(bounds, AnalyticEvaluator.for_bounds(bounds),
                           RunOptions(out, scheduler=scheduler, resume=True))
    finally:
        back.kill()
    assert (resumed.replayed, resumed.evaluated) == (len(raw), TOTAL - len(raw))
    raw = pd.read_csv(history)
    assert len(raw) == TOTAL and raw["eval_id"].is_unique and (raw["status"] == "ok").all()
    assert json.loads((out / "summary.json").read_text())["state"] == "finished"


def test_flight_evaluator_on_a_local_cluster_whose_worker_is_killed_mid_flight(tmp_path, guam_data_dir):
    from guamtune.scenario import load_scenario
    from guamtune.tuning.flight_evaluator import make_evaluator

    text = (ROOT / "configs" / "bounds" / "quick.yaml").read_text()
    for old, new in (("../scenarios/hover_to_60.yaml", str(HOVER)), ("population: 16", "population: 4"),
                     ("generations: 10", "generations: 1")):
        assert old in text
        text = text.replace(old, new)
    bounds = load_bounds(write_bounds(tmp_path, text, "quick.yaml"))
    evaluator = make_evaluator(bounds, [load_scenario(s.path) for s in bounds.scenarios], guam_data=guam_data_dir)
    evaluator.prepare()  # the LPV model cached before the worker starts
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, protocol="tcp", host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client, ThreadPoolExecutor(1) as pool:
        search = pool.submit(optimize, bounds, evaluator, RunOptions(tmp_path / "run", scheduler=cluster.scheduler_address))
        deadline = time.monotonic() + 60.0
        while not any(client.processing().values()):
            assert time.monotonic() < deadline and not search.done()
            time.sleep(0.05)
        time.sleep(0.5)
        (pid,) = client.run(os.getpid).values()
        os.kill(pid, signal.SIGKILL)  # mid-flight (the first takes seconds); the nanny starts another worker
        result = search.result(timeout=120)
    h = history_frame(tmp_path / "run", RunSpec.from_bounds(bounds))
    assert len(h) == 4 and (h["status"] == "ok").all() and result.failed == 0
    assert not h["worker"].str.endswith(f":{pid}").any() and result.aero == ("polynomial",)


def test_resume_runs_again_what_earlier_versions_recorded_as_infrastructure_failures(tmp_path):
    bounds = load_bounds(write_bounds(tmp_path))
    evaluator = AnalyticEvaluator.for_bounds(bounds)
    out = tmp_path / "run"
    first = optimize(bounds, evaluator, RunOptions(out))
    history = out / "history.csv"
    with history.open(newline="") as f:
        reader = csv.DictReader(f)
        columns, table = reader.fieldnames, list(reader)
    old_errors = {  # as guamtune recorded them before
        "s0-g001-i002": "the Dask task failed: FutureCancelledError: run_task-5e04-6 cancelled for reason: already "
                        "forgotten",
        "s0-g001-i005": "the Dask task failed: KilledWorker: Attempted to run task 'run_task-5e04-1' on 4 different "
                        "workers",
        "s0-g002-i000": "the worker process died evaluating this candidate (TerminatedWorkerError)",
    }
    for row in table:
        if row["eval_id"] in old_errors:
            row.update({c: "" for c in columns if c.startswith(("obj.", "con."))},
                       status="error", feasible="False", error=old_errors[row["eval_id"]])
    with history.open("w", newline="") as f:
        writer = csv.DictWriter(f, columns, lineterminator="\n")
        writer.writeheader()
        writer.writerows(table)

    resumed = optimize(bounds, evaluator, RunOptions(out, resume=True))
    assert (resumed.evaluated, resumed.replayed, resumed.failed) == (3, TOTAL - 3, 0)
    h = history_frame(out, RunSpec.from_bounds(bounds))
    assert len(h) == TOTAL and (h["status"] == "ok").all()
    pd.testing.assert_frame_equal(resumed.front[FRONT_COLUMNS], first.front[FRONT_COLUMNS])


def test_sigterm_stops_the_search_as_ctrl_c_does_and_its_workers_with_it(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, str(FAKES), "guamtune", "optimize", "--bounds", str(write_bounds(tmp_path)),
                             "--out", str(out), "--jobs", "2"], env={**os.environ, "FAKE_SLEEP_S": "0.3"},
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for_rows(out / "history.csv", 3, proc)
    children = psutil.Process(proc.pid).children(recursive=True)
    assert len(children) >= 2  # the loky workers
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 128 + signal.SIGTERM, stderr
    assert (f"interrupted: the finished evaluations are in {out / 'history.csv'}; continue with --resume."
            in stderr) and "Traceback" not in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["state"] == "interrupted" and summary["sessions"][-1]["state"] == "interrupted"
    _, alive = psutil.wait_procs(children, timeout=5.0)
    assert not alive, [p.cmdline() for p in alive]


@pytest.mark.parametrize("option, expected", [({"retries": -1}, "--retries must be at least 0, got -1"),
                                              ({"worker_timeout_s": 0.0}, "--worker-timeout must be above 0 s, got 0")])
def test_bad_retry_options_are_bad_input(tmp_path, option, expected):
    from guamtune.errors import GuamtuneInputError

    bounds = load_bounds(write_bounds(tmp_path))
    with pytest.raises(GuamtuneInputError, match=expected):
        optimize(bounds, AnalyticEvaluator.for_bounds(bounds), RunOptions(tmp_path / "run", **option))
    assert not (tmp_path / "run").exists()


def test_a_lost_dask_scheduler_stops_the_evaluations_as_infrastructure(tmp_path):
    from guamtune.tuning.backends import DaskBackend, InfrastructureError

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    scheduler = subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = start_worker(address)
    try:
        wait_for_workers(address, 1)
        bounds = load_bounds(write_bounds(tmp_path))
        # timeout_s: also how long the client tries to reconnect to a lost scheduler before it closes
        backend = DaskBackend(AnalyticEvaluator.for_bounds(bounds, sleep_s=0.2), address, timeout_s=2.0)
        tasks = [(bounds.decode([1.0, 0.1 + 0.01 * i, 50]), bounds.scenario_names) for i in range(20)]
        finished = []
        with pytest.raises(InfrastructureError, match=f"lost the Dask scheduler at {address}"):
            for i, outcome in backend.run(tasks):
                finished.append(outcome.status)
                if len(finished) == 2:
                    scheduler.kill()
        assert finished[:2] == ["ok", "ok"] and len(finished) < len(tasks)
        backend.close()
    finally:
        scheduler.kill()
        worker.kill()


def test_cli_optimize_on_a_terminal_shows_the_generation_being_flown(tmp_path):
    import pty

    master, terminal = pty.openpty()
    env = {k: v for k, v in os.environ.items() if k not in ("TTY_COMPATIBLE", "FORCE_COLOR")}
    proc = subprocess.Popen([sys.executable, str(FAKES), "guamtune", "optimize", "--bounds", str(write_bounds(tmp_path)),
                             "--out", str(tmp_path / "run")], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=terminal, env={**env, "FAKE_SLEEP_S": "0.05", "COLUMNS": "200"})
    os.close(terminal)
    chunks = []
    while True:
        try:
            chunk = os.read(master, 65536)
        except OSError:  # EIO: the other end is closed
            break
        if not chunk:
            break
        chunks.append(chunk)
    os.close(master)
    assert proc.wait(timeout=60) == 0
    text = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", b"".join(chunks).decode(errors="replace"))  # colours, cursor
    frames = [f.strip() for f in re.split(r"[\r\n]+", text)]
    flying = [f for f in frames if re.search(r"━ +(9|1[0-5])/32 ", f)]  # the live bar, 9..15 of 32 done
    assert flying and all(f.startswith("generation 2/4 ") for f in flying), text
    assert not [f for f in frames if re.match(r"generation \d/4: ", f)]  # no progress lines besides the bar
