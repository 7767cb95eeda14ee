"""The run directory of a search: created, refused, replaced or resumed; locked while a search writes to it.

``run.json`` is written first: it records the search's fingerprint (variables, fixed parameters, objectives,
constraints, scenario hashes, population, seed, the vehicles), the input paths and what the results and
figures need (``RunSpec``).  A resumed search must have the same fingerprint; its length (generations) and
the number of searches may change.  Copies of the bounds, scenario and initial controller files go to ``inputs/``,
with ``set_flights.csv``: what each flight of the sets flies (``guamtune.tuning.sets.write_set_flights``).
"""

from __future__ import annotations

import datetime as dt
import fcntl
import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, TextIO

from guamtune.errors import GuamtuneInputError
from guamtune.tuning.bounds import Objective, TuningBounds, Variable
from guamtune.tuning.sets import SET_FLIGHTS_FILE, write_set_flights

RUN_FILE = "run.json"
HISTORY_FILE = "history.csv"
PARETO_FILE = "pareto.csv"
SUMMARY_FILE = "summary.json"
LOCK_FILE = ".lock"
FORMAT = 1


@dataclass(frozen=True)
class RunSpec:
    """What a run directory's results are read with: variables, objectives, constraint columns, fixed values."""

    name: str
    variables: tuple[Variable, ...]
    objectives: tuple[Objective, ...]
    constraint_labels: tuple[str, ...]
    fixed: Mapping[str, Any]
    scenario_names: tuple[str, ...]
    bounds_path: str
    hypervolume_reference: float
    controller: str = "mpc"  # the kind tuned

    @classmethod
    def from_bounds(cls, bounds: TuningBounds) -> "RunSpec":
        return cls(bounds.name, bounds.variables, bounds.objectives, bounds.constraint_labels, dict(bounds.fixed),
                   bounds.scenario_names, _portable(bounds.path), bounds.hypervolume_reference, bounds.controller)

    @classmethod
    def load(cls, out_dir: Path) -> "RunSpec":
        """The spec of an existing run directory (``GuamtuneInputError`` when it is none)."""
        data = read_run_file(out_dir)
        fp = data["fingerprint"]
        return cls(data["name"], tuple(Variable(**v) for v in fp["variables"]),
                   tuple(Objective(**o) for o in fp["objectives"]), tuple(data["constraint_labels"]), fp["fixed"],
                   tuple(fp["scenarios"]), data["bounds"], data["hypervolume_reference"], fp.get("controller", "mpc"))


def _portable(path: Path) -> str:
    """The bounds file as a committed run should name it: relative to the working directory (a checkout's root)
    when it lies below it, else absolute."""
    full = path.resolve()
    try:
        return full.relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return str(full)


def read_run_file(out_dir: Path) -> dict[str, Any]:
    path = out_dir / RUN_FILE
    if not path.is_file():
        raise GuamtuneInputError(f"{out_dir}: not a guamtune search directory (no {RUN_FILE}).")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise GuamtuneInputError(f"{path}: unreadable ({exc}).") from None
    if data.get("format") != FORMAT:
        raise GuamtuneInputError(f"{path}: format {data.get('format')!r} is not this guamtune's ({FORMAT}).")
    return data


def write_json_atomic(path: Path, data: Any) -> None:
    """Write JSON so that a reader sees the old file or the new one, never half of one."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n", encoding="utf-8")
    os.replace(tmp, path)


def _jsonable(x: Any) -> Any:
    return json.loads(json.dumps(x))


def _acquire(out_dir: Path) -> TextIO:
    lock = (out_dir / LOCK_FILE).open("a")
    try:
        fcntl.flock(lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        lock.close()
        raise GuamtuneInputError(f"{out_dir}: another guamtune search is writing to this directory.") from None
    return lock


def _differences(stored: Mapping[str, Any], current: Mapping[str, Any]) -> list[str]:
    out = []
    for key in sorted(set(stored) | set(current)):
        a, b = stored.get(key), current.get(key)
        if a == b:
            continue
        if key == "scenarios" and isinstance(a, dict) and isinstance(b, dict):
            changed = sorted(n for n in set(a) | set(b) if a.get(n) != b.get(n))
            out.append(f"scenarios ({', '.join(changed)}: added, removed or edited)")
        else:
            out.append(key)
    return out


def open_run_dir(out_dir: Path, bounds: TuningBounds, *, resume: bool, overwrite: bool,
                 evaluator_fingerprint: Mapping[str, Any] | None = None) -> TextIO:
    """Create (or replace, or check for resuming) the run directory; returns its lock, held until closed.

    ``evaluator_fingerprint`` (see ``guamtune.tuning.backends``) joins the bounds' fingerprint."""
    if resume and overwrite:
        raise GuamtuneInputError("--resume and --overwrite exclude each other: continue the search or replace it.")
    fingerprint = _jsonable({**bounds.fingerprint(), **(evaluator_fingerprint or {})})
    if resume:
        stored = read_run_file(out_dir)
        diff = _differences(stored["fingerprint"], fingerprint)
        if diff:
            raise GuamtuneInputError(
                f"{out_dir}: cannot resume: the search's {'; '.join(diff)} differ from those it began with "
                f"(see {out_dir / 'inputs'}); resume with the same inputs, or start a new run.")
        return _acquire(out_dir)
    if out_dir.exists() and (not out_dir.is_dir() or any(out_dir.iterdir())):
        if not overwrite:
            raise GuamtuneInputError(f"{out_dir}: exists: pass --resume to continue its search or --overwrite to "
                                     "replace it.")
        if not (out_dir / RUN_FILE).is_file():
            raise GuamtuneInputError(f"{out_dir}: is not a guamtune search directory (no {RUN_FILE}): refusing to "
                                     "delete it with --overwrite; choose another --out.")
        _acquire(out_dir).close()
        shutil.rmtree(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    lock = _acquire(out_dir)
    write_json_atomic(out_dir / RUN_FILE, {
        "format": FORMAT,
        "name": bounds.name,
        "created": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
        "bounds": _portable(bounds.path),
        "scenario_files": {s.name: str(s.path) for s in bounds.scenarios},
        "constraint_labels": list(bounds.constraint_labels),
        "hypervolume_reference": bounds.hypervolume_reference,
        "fingerprint": fingerprint,
    })
    inputs = out_dir / "inputs"
    (inputs / "scenarios").mkdir(parents=True)
    shutil.copyfile(bounds.path, inputs / bounds.path.name)
    for s in bounds.scenarios:
        shutil.copyfile(s.path, inputs / "scenarios" / f"{s.name}{s.path.suffix}")
    for i, path in enumerate(bounds.initial_files):
        (inputs / "initial").mkdir(exist_ok=True)
        shutil.copyfile(path, inputs / "initial" / f"{i:02d}_{path.name}")
    if bounds.sets:
        write_set_flights(inputs / SET_FLIGHTS_FILE, bounds.sets)
    return lock
