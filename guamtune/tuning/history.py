"""The history of a search: one CSV row per finished evaluation, appended, flushed and fsync'd as it finishes.

Columns: ``eval_id, search, generation, index, status, feasible, error, wall_time_s, worker, aero,
finished_at, param_hash``, then ``param.<variable>``, ``obj.<objective>`` (blank when the run failed),
``con.<constraint>`` (G, feasible when <= 0) and ``metrics`` (JSON: scenario -> metric -> value).  A row is
one physical line (error text is made single-line), so a row torn by a killed process is the last line
without its newline: readers ignore it and a resumed search cuts it off before appending.

A failure of the infrastructure is no result and is not recorded; rows that earlier versions recorded for one
(``INFRASTRUCTURE_ERRORS``: a lost Dask task, a dead worker process) are left out by the readers, so that a
resumed search evaluates those candidates again.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

from guamtune.errors import GuamtuneInputError

Key = tuple[int, int, int]
#: How the error text begins of a row that earlier versions recorded for a failure of the infrastructure.
INFRASTRUCTURE_ERRORS = ("the Dask task failed: ", "the worker process died evaluating this candidate")
FIXED_COLUMNS = ("eval_id", "search", "generation", "index", "status", "feasible", "error", "wall_time_s", "worker",
                 "aero", "finished_at", "param_hash")


def eval_id(key: Key) -> str:
    """The unique, deterministic id of an evaluation: its search, generation and index in the batch."""
    search, generation, index = key
    return f"s{search}-g{generation:03d}-i{index:03d}"


def param_hash(params: Mapping[str, Any]) -> str:
    """A short hash of a candidate's decision variables (exact values, in order)."""
    text = json.dumps([[k, repr(v)] for k, v in params.items()])
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class EvaluationRecord:
    """One finished evaluation: where it sits in the search, what was flown, what came out."""

    search: int
    generation: int
    index: int
    param_hash: str
    params: Mapping[str, Any]
    status: str
    error: str
    objectives: tuple[float, ...] | None
    constraints: tuple[float, ...] | None
    feasible: bool
    metrics: Mapping[str, Mapping[str, Any]]
    wall_time_s: float
    worker: str = ""
    aero: str = ""
    finished_at: str = ""

    @property
    def key(self) -> Key:
        return self.search, self.generation, self.index

    @property
    def eval_id(self) -> str:
        return eval_id(self.key)


def history_columns(variables: Sequence[str], objectives: Sequence[str], constraints: Sequence[str]) -> list[str]:
    return (list(FIXED_COLUMNS) + [f"param.{v}" for v in variables] + [f"obj.{o}" for o in objectives]
            + [f"con.{c}" for c in constraints] + ["metrics"])


def _line(values: Sequence[Any]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(values)
    return buf.getvalue()


class HistoryWriter:
    """Appends records to ``history.csv``; each row reaches the disk before ``append`` returns."""

    def __init__(self, path: Path, variables: Sequence[str], objectives: Sequence[str],
                 constraints: Sequence[str]) -> None:
        self.path = path
        self.variables, self.objectives, self.constraints = list(variables), list(objectives), list(constraints)
        columns = history_columns(variables, objectives, constraints)
        header = _line(columns)
        if path.exists() and path.stat().st_size > 0:
            _cut_torn_tail(path)
            with path.open(encoding="utf-8", newline="") as f:
                first = f.readline()
            if first != header:
                raise GuamtuneInputError(f"{path}: its columns are not those of this search: the bounds changed "
                                         "since the run began (start a new run, or --overwrite).")
            self._file = path.open("a", encoding="utf-8", newline="")
        else:
            self._file = path.open("w", encoding="utf-8", newline="")
            self._write(header)

    def _write(self, line: str) -> None:
        self._file.write(line)
        self._file.flush()
        os.fsync(self._file.fileno())

    def append(self, r: EvaluationRecord) -> None:
        blank = [""] * len(self.objectives)
        self._write(_line(
            [r.eval_id, r.search, r.generation, r.index, r.status, r.feasible, r.error, r.wall_time_s, r.worker,
             r.aero, r.finished_at, r.param_hash]
            + [r.params[v] for v in self.variables]
            + (list(r.objectives) if r.objectives is not None else blank)
            + (list(r.constraints) if r.constraints is not None else [""] * len(self.constraints))
            + [json.dumps(r.metrics, sort_keys=True, separators=(",", ":"))]
        ))

    def close(self) -> None:
        self._file.close()


def _cut_torn_tail(path: Path) -> None:
    """Drop a last line that a killed process left without its newline."""
    with path.open("rb+") as f:
        data = f.read()
        if data and not data.endswith(b"\n"):
            f.truncate(data.rfind(b"\n") + 1)


def read_history_rows(path: Path) -> list[dict[str, str]]:
    """The results in a history file as text (a torn last line and infrastructure failures left out); [] if none."""
    if not path.exists():
        return []
    text = path.read_text(encoding="utf-8")
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    return [row for row in csv.DictReader(io.StringIO(text))
            if not (row["status"] == "error" and row["error"].startswith(INFRASTRUCTURE_ERRORS))]


def _floats(row: Mapping[str, str], columns: Sequence[str]) -> tuple[float, ...] | None:
    values = [row[c] for c in columns]
    return None if any(v == "" for v in values) else tuple(float(v) for v in values)


def record_from_row(row: Mapping[str, str], variables: Sequence[Any], objectives: Sequence[str],
                    constraints: Sequence[str]) -> EvaluationRecord:
    """A history row back as a record (``variables``: the bounds' ``Variable`` objects, to type the values)."""
    params = {v.name: (int(row[f"param.{v.name}"]) if v.integer else float(row[f"param.{v.name}"])) for v in variables}
    return EvaluationRecord(
        search=int(row["search"]), generation=int(row["generation"]), index=int(row["index"]),
        param_hash=row["param_hash"], params=params, status=row["status"], error=row["error"],
        objectives=_floats(row, [f"obj.{o}" for o in objectives]),
        constraints=_floats(row, [f"con.{c}" for c in constraints]),
        feasible=row["feasible"] == "True", metrics=json.loads(row["metrics"]),
        wall_time_s=float(row["wall_time_s"]), worker=row["worker"], aero=row["aero"], finished_at=row["finished_at"],
    )
