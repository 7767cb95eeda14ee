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

An evaluator that raises, returns something else, or whose worker dies gives an ``error`` outcome: the
candidate is infeasible and the search goes on.  Backends yield outcomes as they finish, tagged with their
task's index, so that the caller records each at once and orders them by index, not by completion.
"""

from __future__ import annotations

import os
import pickle
import socket
import time
import uuid
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator, Mapping, Protocol, Sequence

from guamtune.errors import GuamtuneInputError

STATUSES = ("ok", "diverged", "error")
Evaluator = Callable[[Mapping[str, Any], Sequence[str]], Mapping[str, Any]]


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
        outcome = _outcome(evaluator(dict(params), tuple(scenario_names)), scenario_names)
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


class Backend(Protocol):
    """Where evaluations run: ``run`` yields ``(task index, outcome)`` as each finishes."""

    description: str

    def run(self, tasks: Sequence[Task]) -> Iterator[tuple[int, Outcome]]: ...

    def close(self) -> None: ...


class SerialBackend:
    """In this process, one after the other (``--jobs 1``)."""

    description = "serial"

    def __init__(self, evaluator: Evaluator) -> None:
        self.evaluator = evaluator

    def run(self, tasks: Sequence[Task]) -> Iterator[tuple[int, Outcome]]:
        for i, (params, names) in enumerate(tasks):
            yield i, evaluate_candidate(self.evaluator, params, names)

    def close(self) -> None:
        pass


class JoblibBackend:
    """joblib's loky process pool on this machine (``--jobs N``).

    A worker process that dies breaks the whole batch: the candidates not yet finished then run one per call,
    so that the one that kills its worker is recorded as an error and the others are evaluated.
    """

    def __init__(self, evaluator: Evaluator, jobs: int) -> None:
        self.shipped = ShippedEvaluator(evaluator)
        self.jobs = jobs
        self.description = f"joblib (loky), {jobs} processes"

    def _parallel(self, indexed: Sequence[tuple[int, Task]]) -> Iterator[tuple[int, Outcome]]:
        from joblib import Parallel, delayed

        parallel = Parallel(n_jobs=self.jobs, backend="loky", return_as="generator_unordered")
        return parallel(delayed(run_task)(self.shipped, i, p, n) for i, (p, n) in indexed)

    def run(self, tasks: Sequence[Task]) -> Iterator[tuple[int, Outcome]]:
        from joblib.externals.loky.process_executor import TerminatedWorkerError

        pending = dict(enumerate(tasks))
        try:
            for i, outcome in self._parallel(list(pending.items())):
                del pending[i]
                yield i, outcome
        except TerminatedWorkerError:
            for i, task in list(pending.items()):
                try:
                    for j, outcome in self._parallel([(i, task)]):
                        yield j, outcome
                except TerminatedWorkerError as exc:
                    yield i, Outcome("error", f"the worker process died evaluating this candidate ({type(exc).__name__})")

    def close(self) -> None:
        pass


class DaskBackend:
    """A Dask cluster (``--scheduler tcp://HOST:PORT``): the evaluator is scattered once to every worker."""

    def __init__(self, evaluator: Evaluator, address: str, timeout_s: float = 30.0) -> None:
        from distributed import Client

        try:
            self.client = Client(address, timeout=timeout_s)
        except (OSError, TimeoutError, ValueError) as exc:
            raise GuamtuneInputError(f"--scheduler {address}: cannot connect to a Dask scheduler there ({exc}).") from None
        self.shipped = self.client.scatter(ShippedEvaluator(evaluator), broadcast=True)
        n = len(self.client.scheduler_info().get("workers", {}))
        self.description = f"dask at {address}, {n} workers"

    def run(self, tasks: Sequence[Task]) -> Iterator[tuple[int, Outcome]]:
        from distributed import as_completed

        futures = self.client.map(run_task, [self.shipped] * len(tasks), range(len(tasks)),
                                  [p for p, _ in tasks], [n for _, n in tasks], pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for future in as_completed(futures):
                try:
                    done = future.result()
                except Exception as exc:  # a worker died (KilledWorker) or the task was lost
                    done = index[future.key], Outcome("error", _one_line(f"the Dask task failed: "
                                                                         f"{type(exc).__name__}: {exc}")[:500])
                yield done
        finally:
            self.client.cancel([f for f in futures if not f.done()])

    def close(self) -> None:
        self.client.close()


def make_backend(evaluator: Evaluator, jobs: int = 1, scheduler: str | None = None) -> Backend:
    """The backend of ``--jobs`` / ``--scheduler`` (a scheduler wins; one job runs in this process)."""
    if jobs < 1:
        raise GuamtuneInputError(f"--jobs must be at least 1, got {jobs}.")
    if scheduler:
        return DaskBackend(evaluator, scheduler)
    if jobs == 1:
        return SerialBackend(evaluator)
    return JoblibBackend(evaluator, jobs)
