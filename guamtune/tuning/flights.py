"""Flights, the unit of work of a search: their log, their order, racing, and a candidate's outcome from them.

A candidate flies every scenario and every set's train flights (``TuningBounds.flight_names``), each flight one
task of the backend.  ``flights.csv`` records each flight as it finishes (appended, flushed and fsync'd, like
``history.csv``), keyed by (candidate parameter hash, flight name): a resumed search, or a candidate met again,
takes a flight from there instead of flying it again.  Its columns: ``param_hash, flight, status, error,
wall_time_s, worker, aero, finished_at, metrics`` (JSON: metric -> value).  A flight racing skipped is
recorded with status ``skipped`` and the reason; it is no result (a resumed search without racing flies it).

Failure limits: a failed flight (status not ``ok``) of a scenario fails the candidate; a set's train flights
may fail up to the set's ``max_failures``.  Beyond a limit the candidate fails whatever its other flights
give (scored like a failed run), which is what makes racing safe: once its flights so far exceed a limit
(``over_limits``), flying the rest of them cannot change its score, so racing (``bounds.racing``) does not.
Flights are flown hardest first (``hardest_first``): most often failed, then the largest value of the first
objective's metric, over the flights of this search so far, so that racing stops early.

Dominance racing (rank-safe): racing also stops a candidate whose objectives' lower bounds (``lower_bounds``
of ``guamtune.tuning.problem``: its unflown flights counted 0, for minimised non-negative metrics) are
dominated by at least ``population`` fully evaluated feasible members of its survival pool, other than itself
(``dominators``): its search's parents and the offspring of this generation finished so far.  Its true
objectives are dominated by them too, so NSGA-II's survival ranks it behind fronts that already hold
``population`` members: it does not survive, whatever its other flights give.  It dominates no survivor (what it
dominates those members dominate), so the survivors' fronts, their order (pymoo's Pareto ranks, fronts in
index order), crowding and the split front's random tie-breaks are the same whether it is flown or not.  The
search sees it as failed (infeasible, like a failed run: with ``population`` feasible members no infeasible
one survives); its history row has status ``raced``, its objectives the lower bounds, never on a front.  In
generation 0 every candidate survives, and a pool of ``population`` candidates holds ``population - 1`` others:
none is stopped.  A skipped flight's reason says which rule skipped it (``racing: dominated by N evaluated
members`` or the failure limits exceeded); ``summary.json``'s ``flights.racing_saved`` counts both.
"""

from __future__ import annotations

import csv
import io
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from guamtune.errors import GuamtuneInputError
from guamtune.tuning.backends import Outcome
from guamtune.tuning.bounds import TuningBounds
from guamtune.tuning.history import _cut_torn_tail, _line

FLIGHTS_FILE = "flights.csv"
COLUMNS = ("param_hash", "flight", "status", "error", "wall_time_s", "worker", "aero", "finished_at", "metrics")
SKIPPED = "skipped"
#: How the reason of a flight skipped by dominance racing begins (the other reasons name the failure limits).
DOMINATED = "racing: dominated by "


@dataclass(frozen=True)
class FlightRecord:
    """One flight of one candidate: flown (an ``Outcome``'s fields) or skipped (status ``skipped``)."""

    param_hash: str
    flight: str
    status: str
    error: str
    metrics: Mapping[str, object]
    wall_time_s: float = 0.0
    worker: str = ""
    aero: str = ""
    finished_at: str = ""

    @classmethod
    def of(cls, param_hash: str, flight: str, outcome: Outcome, finished_at: str) -> "FlightRecord":
        return cls(param_hash, flight, outcome.status, outcome.error, dict(outcome.metrics.get(flight, {})),
                   outcome.wall_time_s, outcome.worker, outcome.aero, finished_at)

    @property
    def outcome(self) -> Outcome:
        return Outcome(self.status, self.error, {self.flight: dict(self.metrics)}, self.wall_time_s, self.aero,
                       self.worker)


class FlightLog:
    """``flights.csv`` of a run directory: what was flown (``flown``, by (hash, flight)), appended as it finishes."""

    def __init__(self, path: Path, resume: bool) -> None:
        self.path = path
        self.flown: dict[tuple[str, str], FlightRecord] = {}
        self.records: list[FlightRecord] = []
        header = _line(COLUMNS)
        if resume and path.exists() and path.stat().st_size > 0:
            _cut_torn_tail(path)
            with path.open(encoding="utf-8", newline="") as f:
                if f.readline() != header:
                    raise GuamtuneInputError(f"{path}: not a guamtune flight log (its columns differ).")
            for r in read_flights(path):
                self._remember(r)
            self._file = path.open("a", encoding="utf-8", newline="")
        else:
            self._file = path.open("w", encoding="utf-8", newline="")
            self._write(header)

    def _remember(self, r: FlightRecord) -> None:
        self.records.append(r)
        if r.status != SKIPPED:
            self.flown.setdefault((r.param_hash, r.flight), r)

    def _write(self, line: str) -> None:
        self._file.write(line)
        self._file.flush()
        os.fsync(self._file.fileno())

    def append(self, r: FlightRecord) -> None:
        self._write(_line([r.param_hash, r.flight, r.status, " | ".join(r.error.splitlines()), r.wall_time_s,
                           r.worker, r.aero, r.finished_at, json.dumps(r.metrics, sort_keys=True,
                                                                       separators=(",", ":"))]))
        self._remember(r)

    def close(self) -> None:
        self._file.close()


def read_flights(path: Path) -> list[FlightRecord]:
    """The records of a flight log (a torn last line left out); [] when there is none."""
    if not path.exists():
        return []
    text = path.read_text(encoding="utf-8")
    text = text[: text.rfind("\n") + 1]
    return [FlightRecord(row["param_hash"], row["flight"], row["status"], row["error"], json.loads(row["metrics"]),
                         float(row["wall_time_s"]), row["worker"], row["aero"], row["finished_at"])
            for row in csv.DictReader(io.StringIO(text))]


def _groups(bounds: TuningBounds) -> list[tuple[str, tuple[str, ...], int]]:
    """(what, flights, failures allowed): each scenario alone (none), each set's train flights (its limit)."""
    return [(f"scenario {n}", (n,), 0) for n in bounds.scenario_names] + [
        (f"set {s.name}", tuple(f.name for f in s.train), s.max_failures) for s in bounds.sets]


def over_limits(bounds: TuningBounds, outcomes: Mapping[str, Outcome]) -> list[tuple[str, list[str], int]]:
    """The groups whose failed flights so far exceed their limit: (what, failed flights, limit)."""
    out = []
    for what, names, limit in _groups(bounds):
        failed = [n for n in names if n in outcomes and outcomes[n].status != "ok"]
        if len(failed) > limit:
            out.append((what, failed, limit))
    return out


def dominators(lower: Sequence[float], pool: Sequence[tuple[str, np.ndarray]], param_hash: str) -> int:
    """How many members of ``pool`` ((param hash, objectives) of fully evaluated feasible candidates), other than
    candidate ``param_hash`` itself, dominate the objective vector ``lower`` (none when it has no bound, -inf)."""
    lb = np.asarray(lower, dtype=float)
    if not np.all(np.isfinite(lb)):
        return 0
    return sum(1 for h, F in pool if h != param_hash and bool(np.all(F <= lb)) and bool(np.any(F < lb)))


def saved_by_racing(records: Sequence[FlightRecord]) -> dict[str, int]:
    """The flights racing skipped in a flight log and nothing flew later, by rule: ``infeasible`` (failure
    limits) and ``dominated``."""
    flown = {(r.param_hash, r.flight) for r in records if r.status != SKIPPED}
    skipped = {(r.param_hash, r.flight): r for r in records
               if r.status == SKIPPED and (r.param_hash, r.flight) not in flown}.values()
    dominated = sum(r.error.startswith(DOMINATED) for r in skipped)
    return {"infeasible": len(skipped) - dominated, "dominated": dominated}


def combine(bounds: TuningBounds, outcomes: Mapping[str, Outcome], skipped: Sequence[str] = ()) -> Outcome:
    """A candidate's outcome from its flights' (``skipped``: the flights racing did not fly)."""
    metrics = {n: dict(o.metrics.get(n, {})) for n, o in outcomes.items() if o.metrics.get(n)}
    flown = list(outcomes.values())
    wall = float(sum(o.wall_time_s for o in flown))
    workers = sorted({o.worker for o in flown if o.worker})
    aero = ",".join(sorted({a for o in flown for a in o.aero.split(",") if a}))
    over = over_limits(bounds, outcomes)
    if not over:
        return Outcome("ok", "", metrics, wall, aero, ";".join(workers))
    parts, status = [], "diverged"
    for what, failed, limit in over:
        if what.startswith("set"):
            parts.append(f"{what}: {len(failed)} train flights failed (max_failures {limit})")
        for n in failed:
            parts.append(f"{n}: {outcomes[n].error or outcomes[n].status}")
            if outcomes[n].status == "error":
                status = "error"
    if skipped:
        parts.append(f"racing skipped {len(skipped)} flights")
    return Outcome(status, "; ".join(parts), metrics, wall, aero, ";".join(workers))


def hardest_first(bounds: TuningBounds, records: Sequence[FlightRecord]) -> list[str]:
    """The flights of a candidate, most often failed first, then largest first objective's metric (then as listed)."""
    metric = bounds.objectives[0].metric
    failures: dict[str, list[float]] = {}
    values: dict[str, list[float]] = {}
    for r in records:
        if r.status == SKIPPED:
            continue
        failures.setdefault(r.flight, []).append(float(r.status != "ok"))
        v = r.metrics.get(metric)
        if isinstance(v, (int, float)) and not isinstance(v, bool) and v == v and abs(v) != float("inf"):
            values.setdefault(r.flight, []).append(float(v))

    def key(item: tuple[int, str]) -> tuple[float, float, int]:
        i, name = item
        f, v = failures.get(name, []), values.get(name, [])
        return (-(sum(f) / len(f)) if f else 0.0, -(sum(v) / len(v)) if v else 0.0, i)

    return [name for _, name in sorted(enumerate(bounds.flight_names), key=key)]
