"""What a search's history gives: the Pareto front, the chosen controllers, hypervolume, the output files.

The front is the set of non-dominated feasible evaluations of the whole history (every search, every
generation; identical candidates counted once), so it never loses a controller that NSGA-II's crowding
dropped from a population.  The knee is the front's point nearest the ideal point once every objective is
scaled to the front's range; ``best_<objective>`` the least of that objective (ties: the least sum of the
others, scaled).  All of it works on a running search: it reads ``history.csv`` as it is.
"""

from __future__ import annotations

import datetime as dt
import json
from dataclasses import replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd
import yaml
from pymoo.indicators.hv import HV
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

from guamtune.control.registry import CONTROLLER_KINDS
from guamtune.errors import GuamtuneInputError
from guamtune.tuning.bounds import TuningBounds
from guamtune.tuning.history import read_history_rows
from guamtune.tuning.problem import RACED, score
from guamtune.tuning.rundir import HISTORY_FILE, RunSpec, read_run_file

KNEE = "knee"


def obj_columns(spec: RunSpec) -> list[str]:
    return [f"obj.{o.name}" for o in spec.objectives]


def param_columns(spec: RunSpec) -> list[str]:
    return [f"param.{v.name}" for v in spec.variables]


def history_frame(out_dir: Path, spec: RunSpec) -> pd.DataFrame:
    """The finished evaluations of a run directory, in (search, generation, index) order, numbers typed."""
    rows = read_history_rows(out_dir / HISTORY_FILE)
    numeric = param_columns(spec) + obj_columns(spec) + [f"con.{c}" for c in spec.constraint_labels] + ["wall_time_s"]
    if not rows:
        return pd.DataFrame(columns=["eval_id", "search", "generation", "index", "status", "feasible", *numeric])
    df = pd.DataFrame(rows)
    for col in ("search", "generation", "index"):
        df[col] = df[col].astype(int)
    for col in numeric:
        df[col] = pd.to_numeric(df[col], errors="coerce")
    df["feasible"] = df["feasible"] == "True"
    df = df.sort_values(["search", "generation", "index"], kind="stable")
    return df.drop_duplicates(["search", "generation", "index"]).reset_index(drop=True)


def check_same_sets(out_dir: Path, bounds: TuningBounds) -> None:
    """``bounds`` must have the run's set flights (the same seed and ranges): the train split it was scored on."""
    stored = read_run_file(out_dir)["fingerprint"]["scenarios"]
    ours = bounds.fingerprint()["scenarios"]
    changed = sorted(n for n in set(stored) | set(ours) if "/" in n and stored.get(n) != ours.get(n))
    if changed:
        raise GuamtuneInputError(f"{out_dir}: the bounds' set flights differ from the search's "
                                 f"({', '.join(changed[:3])}{', ...' if len(changed) > 3 else ''}): use the bounds "
                                 "it ran with.")


def rescore(out_dir: Path, bounds: TuningBounds) -> pd.DataFrame:
    """A search's history scored by other objectives and constraints, from the per-flight metrics it recorded:
    nothing flies (e.g. the same set with ``aggregate: cvar(0.9)`` instead of ``max``).  ``bounds`` must have
    the run's variables; a candidate lacking a metric the new scores need is an error row.  Failures and
    racing are the run's: a candidate the run failed stays failed, and one racing stopped as dominated (status
    ``raced``: its flights incomplete, dominated under the run's scores, maybe not under these) is not
    re-scorable: it keeps its status, with no objectives, and is on no front.  Columns as ``history_frame``'s."""
    check_same_sets(out_dir, bounds)
    spec = RunSpec.from_bounds(bounds)
    if RunSpec.load(out_dir).variables != spec.variables:
        raise GuamtuneInputError(f"{bounds.path}: its variables are not those of the search in {out_dir}: re-score "
                                 "with bounds of the same variables.")
    rows = []
    for row in read_history_rows(out_dir / HISTORY_FILE):
        s = score(bounds, row["status"], row["error"], json.loads(row["metrics"]))
        if s.status == RACED:
            s = replace(s, error=f"not re-scorable (racing stopped its flights): {s.error}")
        F = s.objectives or (np.nan,) * len(spec.objectives)
        G = s.constraints or (np.nan,) * len(spec.constraint_labels)
        rows.append({**{k: row[k] for k in ("eval_id", "param_hash", "metrics")},
                     **{k: int(row[k]) for k in ("search", "generation", "index")},
                     "status": s.status, "error": s.error, "feasible": s.feasible,
                     **{c: float(row[c]) for c in param_columns(spec)},
                     **dict(zip(obj_columns(spec), F)), **{f"con.{c}": g for c, g in zip(spec.constraint_labels, G)}})
    return pd.DataFrame(rows).sort_values(["search", "generation", "index"], kind="stable").reset_index(drop=True)


def nondominated(F: np.ndarray) -> np.ndarray:
    """Indices (ascending) of the non-dominated rows of F."""
    if len(F) == 0:
        return np.zeros(0, dtype=int)
    return np.sort(NonDominatedSorting().do(np.asarray(F, dtype=float), only_non_dominated_front=True))


def hypervolume(F: np.ndarray, reference: float) -> float:
    """Hypervolume of objective vectors F against the point ``reference`` in every (normalised) objective."""
    F = np.asarray(F, dtype=float)
    if len(F) == 0:
        return 0.0
    return float(HV(ref_point=np.full(F.shape[1], reference))(F))


def pareto_front(history: pd.DataFrame, spec: RunSpec) -> pd.DataFrame:
    """The non-dominated feasible evaluations of ``history`` (first of identical candidates), by first objective."""
    ok = history[(history["status"] == "ok") & history["feasible"]].drop_duplicates("param_hash")
    front = ok.iloc[nondominated(ok[obj_columns(spec)].to_numpy())]
    return front.sort_values([obj_columns(spec)[0], "eval_id"], kind="stable").reset_index(drop=True)


def choose(front: pd.DataFrame, spec: RunSpec) -> dict[str, int]:
    """Row positions in ``front`` of the knee and of each objective's best (empty for an empty front).

    The knee is the point nearest the front's ideal point in the objectives' own units (metric / reference):
    the references say what is comparable.  (Scaling each objective by its spread on the front instead lets a
    controller that gives up tens of feet of tracking for a thousandth of effort be the knee, when an
    objective hardly varies along the front.)  Ties of an objective's best go to the least sum of the others.
    """
    if front.empty:
        return {}
    F = front[obj_columns(spec)].to_numpy(dtype=float)
    S = F - F.min(axis=0)
    chosen = {KNEE: int(np.argmin(np.linalg.norm(S, axis=1)))}
    for j, o in enumerate(spec.objectives):
        others = S.sum(axis=1) - S[:, j]
        chosen[f"best_{o.name}"] = int(np.lexsort((others, F[:, j]))[0])
    return chosen


def chosen_labels(front: pd.DataFrame, chosen: Mapping[str, int]) -> list[str]:
    """For every row of the front, the names it was chosen under (';'-separated)."""
    labels = [[] for _ in range(len(front))]
    for name, i in chosen.items():
        labels[i].append(name)
    return [";".join(x) for x in labels]


def write_pareto(front: pd.DataFrame, spec: RunSpec, chosen: Mapping[str, int], path: Path) -> None:
    """``pareto.csv``: one row per front point, objectives also in their metric's units, the choices named."""
    out = front[["eval_id", "search", "generation", "index", "param_hash"] + param_columns(spec)
                + obj_columns(spec) + [f"con.{c}" for c in spec.constraint_labels]].copy()
    for o in spec.objectives:
        out[f"{o.metric}@{o.scenario}"] = [o.metric_value(v) for v in front[f"obj.{o.name}"]]
    out.insert(1, "chosen", chosen_labels(front, chosen))
    tmp = path.with_name(path.name + ".tmp")
    out.to_csv(tmp, index=False)
    tmp.replace(path)


def controller_parameters(row: pd.Series, spec: RunSpec) -> dict[str, Any]:
    """The full parameter set of a front point (fixed values and variables; integers as int), in the order the
    controller kind declares them (the paper's, for the MPC)."""
    params = dict(spec.fixed)
    for v in spec.variables:
        value = row[f"param.{v.name}"]
        params[v.name] = int(round(value)) if v.integer else float(value)
    rank = {k: i for i, k in enumerate(CONTROLLER_KINDS[spec.controller].parameters)}
    return dict(sorted(params.items(), key=lambda kv: rank.get(kv[0], len(rank))))


def write_controller(path: Path, label: str, row: pd.Series, spec: RunSpec, out_dir: Path) -> None:
    """A controller file (``guamtune evaluate`` takes it): ``name``, ``description``, ``origin`` and the
    parameters under the kind's key (``mpc:``), under a comment header saying where it came from."""
    what = "the knee of the Pareto front" if label == KNEE else f"the front's best {label[len('best_'):]}"
    objectives = {o.name: float(row[f"obj.{o.name}"]) for o in spec.objectives}
    lines = [
        f"# {spec.controller.upper()} parameters chosen by guamtune optimize: {what}.",
        f"# Search directory: {out_dir.resolve()}",
        f"# Bounds: {spec.bounds_path}; scenarios: {', '.join(spec.scenario_names)}",
        f"# Search {row['search']}, eval_id {row['eval_id']} (generation {row['generation']}, index {row['index']}),"
        f" written {dt.datetime.now(dt.timezone.utc).isoformat(timespec='seconds')}",
        "# Objectives (normalised = metric / reference):",
    ]
    for o in spec.objectives:
        v = objectives[o.name]
        lines.append(f"#   {o.name} = {v:.4g}  ({o.metric} on {o.scenario} = {o.metric_value(v):.6g})")
    data = {
        "name": f"{spec.name}_{label}",
        "description": f"{spec.name}: {what} (eval_id {row['eval_id']}).",
        "origin": {"search_dir": str(out_dir.resolve()), "bounds": spec.bounds_path, "eval_id": str(row["eval_id"]),
                   "search": int(row["search"]), "generation": int(row["generation"]), "objectives": objectives},
        spec.controller: controller_parameters(row, spec),
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n" + yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
