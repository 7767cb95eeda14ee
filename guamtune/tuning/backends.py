"""Running candidates: the evaluator interface, the worker-side call, and where it runs (here, joblib, Dask).

An evaluator is a picklable callable ``evaluator(params, scenario_names) -> result`` with ``params`` the
parameters of one candidate (``{name: value}``, the fixed ones included) and ``scenario_names`` the scenarios
to fly; ``result`` is a mapping::

    {"metrics": {scenario_name: {metric_name: number, ...}, ...},
     "status": "ok" | "diverged" | "error",
     "error": "text, when not ok",
     "aero": "the aero model flown (optional)"}

An evaluator may have a ``fingerprint()`` method: a JSON-able mapping of what else decides its results (the
closed-loop evaluator's: the vehicle each scenario flies), recorded in ``run.json`` and ``summary.json``; a
resumed search must give the same.

An evaluator that raises or returns something else gives an ``error`` outcome: the candidate is infeasible
and the search goes on.  A failure of the infrastructure instead (a worker process killed, a Dask task lost
with its worker, cancelled, or cut off from the scheduler) says nothing of the candidate: the backend runs it
again, up to ``retries`` times, and then raises ``InfrastructureError`` (the search stops, resumable).  A Dask
cluster left without workers is waited for, up to ``worker_timeout_s``.  Backends yield outcomes as they
finish, tagged with their task's index, so that the caller records each at once and orders them by index,
not by completion.  A task is one flight of one candidate (the search's ``guamtune.tuning.flights``), so a
candidate's flights spread over every worker.  ``run(tasks, skip)`` asks ``skip(index)`` just before it would
start a task (tasks start in order, as workers come free): a task skipped is yielded as ``(index, None)``, never
run (racing: a candidate already failed flies no more).  joblib starts the next task as a worker finishes
one, before the caller has the result: a decision may be a task or two late (nothing, for flights of seconds).
"""

from __future__ import annotations

import os
import pickle
import queue
import socket
import threading
import time
import uuid
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator, Mapping, Protocol, Sequence

from guamtune.errors import GuamtuneInputError

STATUSES = ("ok", "diverged", "error")
Evaluator = Callable[[Mapping[str, Any], Sequence[str]], Mapping[str, Any]]
RETRIES = 3
WORKER_TIMEOUT_S = 300.0


class InfrastructureError(RuntimeError):
    """Evaluations cannot run (workers keep dying, no Dask worker came back in time): the search stops, resumable.

    ``index`` is the task that ran out of retries (None when the cluster is gone).
    """

    def __init__(self, message: str, index: int | None = None) -> None:
        super().__init__(message)
        self.index = index


@dataclass(frozen=True)
class Outcome:
    """What one evaluation gave: status, error text, metrics per scenario, wall time, where it ran."""

    status: str
    error: str = ""
    metrics: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    wall_time_s: float = 0.0
    aero: str = ""
    worker: str = ""


def evaluator_fingerprint(evaluator: Evaluator) -> dict[str, Any]:
    """The evaluator's ``fingerprint()``, or ``{}`` when it has none."""
    fingerprint = getattr(evaluator, "fingerprint", None)
    return dict(fingerprint()) if callable(fingerprint) else {}


def _plain(value: Any) -> Any:
    """A metric as a JSON-ready Python value: numbers, text, booleans, and lists or mappings of them."""
    if type(value) in (bool, int, float, str) or value is None:  # exactly: numpy's float64 is a float too
        return value
    if isinstance(value, str):
        return str(value)
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    tolist = getattr(value, "tolist", None)  # numpy scalars and arrays
    if callable(tolist):
        return _plain(tolist())
    raise TypeError(f"a metric must be a number, true/false, text or a list of them, got {type(value).__name__}")


def _one_line(text: str) -> str:
    return " | ".join(line.strip() for line in str(text).splitlines() if line.strip())


def _outcome(result: Any, scenario_names: Sequence[str]) -> Outcome:
    """Check an evaluator's result and turn it into an ``Outcome`` (an error outcome when malformed)."""
    if not isinstance(result, Mapping):
        return Outcome("error", f"the evaluator returned {type(result).__name__}, not a mapping")
    status = result.get("status")
    if status not in STATUSES:
        return Outcome("error", f"the evaluator returned status {status!r} (expected one of {', '.join(STATUSES)})")
    raw = result.get("metrics", {})
    if not isinstance(raw, Mapping):
        return Outcome("error", "the evaluator's 'metrics' is not a mapping of scenario -> metrics")
    try:
        metrics = {str(s): {str(k): _plain(v) for k, v in m.items()} for s, m in raw.items()}
    except (AttributeError, TypeError) as exc:
        return Outcome("error", f"the evaluator's metrics are malformed: {exc}")
    missing = [s for s in scenario_names if s not in metrics]
    if status == "ok" and missing:
        return Outcome("error", f"the evaluator returned no metrics for scenario(s) {', '.join(missing)}", metrics)
    return Outcome(status, _one_line(result.get("error", "") or ""), metrics, aero=str(result.get("aero", "") or ""))


def evaluate_candidate(evaluator: Evaluator, params: Mapping[str, Any], scenario_names: Sequence[str]) -> Outcome:
    """Call the evaluator once, never raising: an exception becomes an error outcome; timed, tagged with the host."""
    start = time.perf_counter()
    try:
        given = dict(params) if isinstance(params, Mapping) else params  # a mapping, or a whole controller
        outcome = _outcome(evaluator(given, tuple(scenario_names)), scenario_names)
    except Exception as exc:  # the candidate fails, not the search
        outcome = Outcome("error", _one_line(f"{type(exc).__name__}: {exc}") or type(exc).__name__)
    return Outcome(outcome.status, outcome.error, outcome.metrics, time.perf_counter() - start, outcome.aero,
                   f"{socket.gethostname()}:{os.getpid()}")


class ShippedEvaluator:
    """An evaluator pickled once, unpickled once per worker process and kept there (its caches survive tasks)."""

    _cache: dict[str, Evaluator] = {}

    def __init__(self, evaluator: Evaluator) -> None:
        self.token = uuid.uuid4().hex
        try:
            self.payload = pickle.dumps(evaluator, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as exc:
            raise TypeError(f"the evaluator must be picklable to run in worker processes: {exc}") from exc

    def get(self) -> Evaluator:
        evaluator = self._cache.get(self.token)
        if evaluator is None:
            evaluator = self._cache[self.token] = pickle.loads(self.payload)
        return evaluator


def run_task(shipped: ShippedEvaluator, index: int, params: Mapping[str, Any],
             scenario_names: Sequence[str]) -> tuple[int, Outcome]:
    """A worker's task: the outcome of candidate ``index``."""
    try:
        evaluator = shipped.get()
    except Exception as exc:
        return index, Outcome("error", _one_line(f"cannot unpickle the evaluator in the worker: {exc}"),
                              worker=f"{socket.gethostname()}:{os.getpid()}")
    return index, evaluate_candidate(evaluator, params, scenario_names)


Task = tuple[Mapping[str, Any], Sequence[str]]
Skip = Callable[[int], bool]


def _never(index: int) -> bool:
    return False


class Backend(Protocol):
    """Where evaluations run: ``run`` yields ``(task index, outcome)`` as each finishes.

    ``lost`` counts the evaluations lost to the infrastructure (and run again) so far.
    """

    description: str
    lost: int

    def run(self, tasks: Sequence[Task], skip: Skip = _never) -> Iterator[tuple[int, Outcome | None]]: ...

    def close(self) -> None: ...


class SerialBackend:
    """In this process, one after the other (``--jobs 1``)."""

    description = "serial"
    lost = 0

    def __init__(self, evaluator: Evaluator) -> None:
        self.evaluator = evaluator

    def run(self, tasks: Sequence[Task], skip: Skip = _never) -> Iterator[tuple[int, Outcome | None]]:
        for i, (params, names) in enumerate(tasks):
            yield i, None if skip(i) else evaluate_candidate(self.evaluator, params, names)

    def close(self) -> None:
        pass


def _exit_with_parent(interval_s: float = 0.5) -> None:
    """Make this (local worker) process exit soon after the process that started it dies, even by SIGKILL."""
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(interval_s)
        os._exit(1)

    threading.Thread(target=watch, name="guamtune-exit-with-parent", daemon=True).start()


_WATCHING_PID: int | None = None


def run_local_task(shipped: ShippedEvaluator, index: int, params: Mapping[str, Any],
                   scenario_names: Sequence[str]) -> tuple[int, Outcome]:
    """``run_task`` in a process of this machine's pool, which it makes exit with the search's process."""
    global _WATCHING_PID
    if _WATCHING_PID != os.getpid():
        _WATCHING_PID = os.getpid()
        _exit_with_parent()
    return run_task(shipped, index, params, scenario_names)


def _retry_or_raise(attempts: dict[int, int], index: int, retries: int, what: str) -> None:
    """Count a failure of the infrastructure on task ``index``; ``InfrastructureError`` past ``retries``."""
    attempts[index] = attempts.get(index, 0) + 1
    if attempts[index] > retries:
        raise InfrastructureError(f"{what}, {attempts[index]} times (--retries {retries})", index)


class JoblibBackend:
    """joblib's loky process pool on this machine (``--jobs N``).

    A worker process that dies breaks the whole batch, and who killed it is unknown: the candidates not yet
    finished then run one per call, and one whose worker dies under it alone is run again, ``retries`` times.
    """

    def __init__(self, evaluator: Evaluator, jobs: int, retries: int = RETRIES) -> None:
        self.shipped = ShippedEvaluator(evaluator)
        self.jobs, self.retries, self.lost = jobs, retries, 0
        self.description = f"joblib (loky), {jobs} processes"

    def _parallel(self, indexed: Sequence[tuple[int, Task]], skip: Skip,
                  skipped: "queue.Queue[int]") -> Iterator[tuple[int, Outcome]]:
        """The outcomes of the tasks not skipped; joblib takes the tasks from a generator as workers come free,
        and the skipped ones go to ``skipped`` (asked in joblib's dispatching thread)."""
        from joblib import Parallel, delayed

        def started() -> Iterator[Any]:
            for i, (p, n) in indexed:
                if skip(i):
                    skipped.put(i)
                else:
                    yield delayed(run_local_task)(self.shipped, i, p, n)

        # one flight per dispatch, one waiting: a flight takes seconds, and racing wants to decide late
        parallel = Parallel(n_jobs=self.jobs, backend="loky", return_as="generator_unordered", batch_size=1,
                            pre_dispatch="n_jobs + 1")
        return parallel(started())

    def run(self, tasks: Sequence[Task], skip: Skip = _never) -> Iterator[tuple[int, Outcome | None]]:
        pending = dict(enumerate(tasks))
        skipped: queue.Queue[int] = queue.Queue()

        def drain() -> Iterator[tuple[int, None]]:
            while not skipped.empty():
                j = skipped.get()
                if pending.pop(j, None) is not None:
                    yield j, None

        try:
            for i, outcome in self._parallel(list(pending.items()), skip, skipped):
                yield from drain()
                del pending[i]
                yield i, outcome
            yield from drain()
        except BrokenProcessPool:
            self.lost += 1
            attempts: dict[int, int] = {}
            yield from drain()
            for i in list(pending):
                if i not in pending:  # skipped meanwhile
                    continue
                task = pending[i]
                while True:
                    try:
                        for item in self._parallel([(i, task)], skip, skipped):
                            pending.pop(i, None)
                            yield item
                        yield from drain()
                        break
                    except BrokenProcessPool as exc:
                        self.lost += 1
                        _retry_or_raise(attempts, i, self.retries,
                                        f"the worker process died evaluating it alone ({type(exc).__name__})")

    def close(self) -> None:
        pass


class DaskBackend:
    """A Dask cluster (``--scheduler tcp://HOST:PORT``).

    The evaluator goes with every task (it is small, and a scattered copy would be lost with the last worker
    that holds it, cancelling every task).  A task that fails is one the infrastructure lost (``run_task``
    never raises): it is submitted again, ``retries`` times.  While the cluster has no worker (or the
    scheduler is being reconnected to) the search waits, ``on_wait(timeout_s)`` told once per wait, and stops
    after ``worker_timeout_s`` without one, or when the client gives the scheduler up.
    """

    POLL_S = 0.5

    def __init__(self, evaluator: Evaluator, address: str, timeout_s: float = 30.0, retries: int = RETRIES,
                 worker_timeout_s: float = WORKER_TIMEOUT_S, on_wait: Callable[[float], None] | None = None) -> None:
        from distributed import Client

        try:
            self.client = Client(address, timeout=timeout_s)
        except (OSError, TimeoutError, ValueError) as exc:
            raise GuamtuneInputError(f"--scheduler {address}: cannot connect to a Dask scheduler there ({exc}).") from None
        self.shipped, self.address = ShippedEvaluator(evaluator), address
        self.retries, self.worker_timeout_s, self.on_wait, self.lost = retries, worker_timeout_s, on_wait, 0
        self.description = f"dask at {address}, {self._workers()} workers"

    def _workers(self) -> int:
        """The number of workers the scheduler has (0 while it cannot be asked)."""
        if self.client.status != "running":
            return 0
        try:
            return len(self.client.nthreads())
        except (OSError, TimeoutError):
            return 0

    def _scheduler_lost(self) -> bool:
        return self.client.status in ("closing", "closed")

    def _submit(self, i: int, task: Task, finished: "queue.Queue[Any]", pending: dict[Any, tuple[Any, int]]) -> None:
        """Submit task ``i``: into ``pending`` by key, and into ``finished`` when it finishes, fails or is cancelled."""
        params, names = task
        future = self.client.submit(run_task, self.shipped, i, params, names, pure=False)
        pending[future.key] = future, i
        future.add_done_callback(finished.put)

    def run(self, tasks: Sequence[Task], skip: Skip = _never) -> Iterator[tuple[int, Outcome | None]]:
        """Tasks are submitted as workers come free (two per worker in flight), so that ``skip`` is asked late."""
        finished: queue.Queue[Any] = queue.Queue()
        pending: dict[Any, tuple[Any, int]] = {}
        waiting = list(range(len(tasks)))[::-1]  # the next task last
        attempts: dict[int, int] = {}
        waiting_since: float | None = None
        try:
            while True:
                in_flight = 2 * max(self._workers(), 1) if waiting else 0
                while waiting and len(pending) < in_flight:
                    i = waiting.pop()
                    if skip(i):
                        yield i, None
                    else:
                        self._submit(i, tasks[i], finished, pending)
                if not pending:
                    break
                if self._scheduler_lost():
                    raise InfrastructureError(f"lost the Dask scheduler at {self.address}")
                try:
                    future = finished.get(timeout=self.POLL_S)
                except queue.Empty:
                    future = None
                if future is not None:
                    waiting_since = None
                    i = pending.pop(future.key)[1]
                    try:
                        done = future.result()
                    except Exception as exc:  # lost with its worker, cancelled, or cut off: run it again
                        self.lost += 1
                        _retry_or_raise(attempts, i, self.retries, _one_line(
                            f"the Dask task was lost: {type(exc).__name__}: {exc}")[:300])
                        self._submit(i, tasks[i], finished, pending)
                        continue
                    yield done
                elif self._workers():
                    waiting_since = None
                elif waiting_since is None:
                    waiting_since = time.monotonic()
                    if self.on_wait is not None:
                        self.on_wait(self.worker_timeout_s)
                elif time.monotonic() - waiting_since > self.worker_timeout_s:
                    raise InfrastructureError(f"the Dask cluster had no worker for {self.worker_timeout_s:g} s")
        except Exception as exc:
            if not isinstance(exc, InfrastructureError) and self._scheduler_lost():  # e.g. submitting as it closed
                raise InfrastructureError(f"lost the Dask scheduler at {self.address} ({type(exc).__name__})") from None
            raise
        finally:
            if self.client.status == "running":
                self.client.cancel([f for f, _ in pending.values()])

    def close(self) -> None:
        self.client.close()


def make_backend(evaluator: Evaluator, jobs: int = 1, scheduler: str | None = None, retries: int = RETRIES,
                 worker_timeout_s: float = WORKER_TIMEOUT_S, on_wait: Callable[[float], None] | None = None) -> Backend:
    """The backend of ``--jobs`` / ``--scheduler`` (a scheduler wins; one job runs in this process)."""
    if jobs < 1:
        raise GuamtuneInputError(f"--jobs must be at least 1, got {jobs}.")
    if retries < 0:
        raise GuamtuneInputError(f"--retries must be at least 0, got {retries}.")
    if not worker_timeout_s > 0:
        raise GuamtuneInputError(f"--worker-timeout must be above 0 s, got {worker_timeout_s:g}.")
    if scheduler:
        return DaskBackend(evaluator, scheduler, retries=retries, worker_timeout_s=worker_timeout_s, on_wait=on_wait)
    if jobs == 1:
        return SerialBackend(evaluator)
    return JoblibBackend(evaluator, jobs, retries)
