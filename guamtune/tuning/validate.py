"""Validation of a finished search: its chosen controllers fly every set's validate split, never seen in the search.

``validate_run`` takes the front's chosen controllers (the knee, the best of each objective; one flight per
controller and flight even when a point is chosen twice), flies them on each set's validate flights (one task per
flight, on any backend; recorded as they finish in ``validate/flights.csv``, so that validating again flies only
what is missing), and writes ``validate/validation.csv`` and ``validate/validation.md``: per controller, set and
split (train from the search's history, validate flown here) the flights, those failed (not completed), those
violating a constraint of the set, and each set objective's aggregate, with the worst and the 90 % quantile of
the maximum path deviation; and ``validate/validate_flights.csv``: per controller and validate flight, its status,
maximum path deviation and what it flies (``guamtune.tuning.sets.describe_flight``: base file, designed trajectory
and its drawn keys, vehicle, fault, wind, turbulence, altitude).  Other controllers (``controllers``: shipped or
any controller files, of any kind, e.g. the baselines a tuned controller is to beat) fly the same validate flights
beside them, and join the table with their validate rows (they flew no train flight of the search).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import pandas as pd

from guamtune.control.specs import ControllerSpec
from guamtune.errors import GuamtuneInputError
from guamtune.tuning.backends import Evaluator, make_backend
from guamtune.tuning.bounds import TuningBounds
from guamtune.tuning.engine import _now
from guamtune.tuning.flights import FlightLog, FlightRecord
from guamtune.tuning.history import param_hash
from guamtune.tuning.problem import _number
from guamtune.tuning.results import check_same_sets, choose, controller_parameters, history_frame, pareto_front
from guamtune.tuning.rundir import RunSpec
from guamtune.tuning.sets import aggregate, describe_flight

VALIDATE_DIR = "validate"
FLIGHTS_TABLE = "validate_flights.csv"
DEVIATION = "max_path_deviation_ft"


@dataclass(frozen=True)
class Validation:
    """The table (one row per controller, set and split) and where it was written."""

    table: pd.DataFrame
    csv: Path
    markdown: Path
    flights_flown: int


def _rows(label: str, eval_id: str, set_name: str, split: str, metrics: Mapping[str, Mapping[str, Any]],
          statuses: Mapping[str, str], bounds: TuningBounds) -> dict[str, Any]:
    s = bounds.set_named(set_name)
    names = [f.name for f in s.split(split)]
    terms = [t for t in bounds.constraint_terms if t.aggregate and t.scenario == set_name]
    violating = 0
    for n in names:
        values = [(_number(metrics.get(n, {}).get(t.metric)), t) for t in terms]
        violating += any(v is None or t.g(v) > 0 for v, t in values)
    row: dict[str, Any] = {"controller": label, "eval_id": eval_id, "set": set_name, "split": split,
                           "flights": len(names), "failed": sum(statuses.get(n, "missing") != "ok" for n in names),
                           "violating": violating}

    def agg(text: str, metric: str) -> float:
        finite = [v for v in (_number(metrics.get(n, {}).get(metric)) for n in names) if v is not None]
        return aggregate(text, finite) if finite else math.nan

    row[f"max {DEVIATION}"] = agg("max", DEVIATION)
    row[f"quantile(0.9) {DEVIATION}"] = agg("quantile(0.9)", DEVIATION)
    for o in bounds.objectives:
        if o.scenario == set_name and o.aggregate:
            row[f"{o.aggregate} {o.metric}"] = agg(o.aggregate, o.metric)
    return row


def _spec_hash(spec: ControllerSpec) -> str:
    """The flight-log key of a whole controller (its kind and every parameter), unlike any candidate's."""
    return "controller-" + hashlib.sha256(f"{spec.kind}|{spec.config!r}".encode()).hexdigest()[:16]


def validate_run(out_dir: Path, bounds: TuningBounds, evaluator: Evaluator, jobs: int = 1,
                 scheduler: str | None = None, controllers: Sequence[ControllerSpec] = ()) -> Validation:
    """Fly the chosen controllers of the search in ``out_dir`` (and ``controllers``) on the validate splits;
    write the table."""
    out_dir = Path(out_dir)
    check_same_sets(out_dir, bounds)
    sets = [s for s in bounds.sets if s.validate]
    if not sets:
        raise GuamtuneInputError(f"{bounds.path}: no set has a validate split: nothing to validate.")
    spec = RunSpec.load(out_dir)
    front = pareto_front(history_frame(out_dir, spec), spec)
    chosen = choose(front, spec)
    if not chosen:
        raise GuamtuneInputError(f"{out_dir}: the search has no feasible controller to validate.")
    folder = out_dir / VALIDATE_DIR
    folder.mkdir(exist_ok=True)
    log = FlightLog(folder / "flights.csv", resume=True)
    candidates = {}
    for label, i in chosen.items():
        row = front.iloc[i]
        params = controller_parameters(row, spec)
        h = param_hash({v.name: params[v.name] for v in spec.variables})
        candidates[label] = (row, params, h)
    labels = set(candidates)
    for spec in controllers:
        if spec.name in labels:
            raise GuamtuneInputError(f"--controller {spec.source}: its name '{spec.name}' is taken (by a chosen "
                                     "controller or another --controller); name it otherwise in its file.")
        labels.add(spec.name)
    others = {spec.name: (spec, _spec_hash(spec)) for spec in controllers}
    tasks, owners = [], []
    for label, (row, params, h) in candidates.items():
        for f in (f for s in sets for f in s.validate):
            if (h, f.name) not in log.flown and (h, f.name) not in owners:
                tasks.append((params, (f.name,)))
                owners.append((h, f.name))
    for label, (spec, h) in others.items():
        for f in (f for s in sets for f in s.validate):
            if (h, f.name) not in log.flown and (h, f.name) not in owners:
                tasks.append((spec, (f.name,)))
                owners.append((h, f.name))
    backend = make_backend(evaluator, jobs, scheduler)
    try:
        for i, outcome in backend.run(tasks):
            h, name = owners[i]
            log.append(FlightRecord.of(h, name, outcome, _now()))  # never skipped: no skip given
    finally:
        backend.close()
        log.close()
    rows = []
    for label, (row, params, h) in candidates.items():
        train = json.loads(row["metrics"])
        flown = {name: r for (hh, name), r in log.flown.items() if hh == h}
        for s in sets:
            rows.append(_rows(label, row["eval_id"], s.name, "train", train,
                              {f.name: ("ok" if f.name in train else "missing") for f in s.train}, bounds))
            rows.append(_rows(label, row["eval_id"], s.name, "validate", {n: r.metrics for n, r in flown.items()},
                              {n: r.status for n, r in flown.items()}, bounds))
    for label, (spec, h) in others.items():
        flown = {name: r for (hh, name), r in log.flown.items() if hh == h}
        for s in sets:
            rows.append(_rows(label, str(spec.source), s.name, "validate", {n: r.metrics for n, r in flown.items()},
                              {n: r.status for n, r in flown.items()}, bounds))
    table = pd.DataFrame(rows)
    csv_path, md_path = folder / "validation.csv", folder / "validation.md"
    table.to_csv(csv_path, index=False)
    per_flight = [{"controller": label, "eval_id": row["eval_id"], "set": s.name, "flight": f.name,
                   "status": log.flown[h, f.name].status if (h, f.name) in log.flown else "missing",
                   DEVIATION: log.flown[h, f.name].metrics.get(DEVIATION) if (h, f.name) in log.flown else None,
                   "flies": describe_flight(f)}
                  for label, row, h in [*((lb, r, h) for lb, (r, _, h) in candidates.items()),
                                        *((lb, {"eval_id": str(spec.source)}, h) for lb, (spec, h) in others.items())]
                  for s in sets for f in s.validate]
    pd.DataFrame(per_flight).to_csv(folder / FLIGHTS_TABLE, index=False)
    md_path.write_text(_markdown(table, out_dir), encoding="utf-8")
    return Validation(table, csv_path, md_path, len(tasks))


def _markdown(table: pd.DataFrame, out_dir: Path) -> str:
    cols = list(table.columns)
    lines = [f"# Validation of {out_dir.name}: train (the search's flights) against validate (never flown in it)", "",
             "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in table.iterrows():
        lines.append("| " + " | ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in r) + " |")
    return "\n".join(lines) + "\n"
