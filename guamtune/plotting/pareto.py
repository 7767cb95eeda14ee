"""Figures of a search: Pareto fronts in 2D and 3D, a parallel-coordinates view of the front's variables, and
the hypervolume per generation.

Every figure is in the objectives' metric units (labels: ``METRIC_LABELS``).  All finished evaluations are
drawn faint (feasible grey, constraint-violating red crosses), the front (non-dominated in *all*
objectives) bold, and the chosen controllers (knee, best of each objective) marked and labelled.  The
figures read ``history.csv`` as it is, so they work on a running search.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from guamtune.errors import GuamtuneInputError
from guamtune.metrics import metric_label
from guamtune.plotting.style import plt, save_figure
from guamtune.tuning.bounds import Objective
from guamtune.tuning.problem import RACED
from guamtune.tuning.results import KNEE, choose, history_frame, nondominated, pareto_front
from guamtune.tuning.rundir import SUMMARY_FILE, RunSpec

MARKERS = "^vsDPXo<>ph"
#: The axes show the front and this share of the finished runs (the first generations' wild ones fall outside).
SHOWN_QUANTILE = 0.8


def _style(label: str, spec: RunSpec) -> dict:
    if label == KNEE:
        return {"marker": "*", "s": 220, "color": "crimson", "zorder": 6}
    j = [f"best_{o.name}" for o in spec.objectives].index(label)
    return {"marker": MARKERS[j % len(MARKERS)], "s": 90, "color": f"C{(j + 1) % 10}", "zorder": 5}


def _values(df: pd.DataFrame, o: Objective) -> np.ndarray:
    return np.array([o.metric_value(v) for v in df[f"obj.{o.name}"]], dtype=float)


def _axis_label(o: Objective) -> str:
    """What the axis shows, with units, and which objective and scenario it is."""
    return f"{metric_label(o.metric)}\nobjective {o.name}, on {o.scenario}"


def _split(history: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The finished runs: feasible ones and those that violated a constraint."""
    finished = history[history["status"] == "ok"]
    return finished[finished["feasible"]], finished[~finished["feasible"]]


def _title(spec: RunSpec, history: pd.DataFrame, front: pd.DataFrame) -> str:
    raced = int((history["status"] == RACED).sum())
    failed = int((history["status"] != "ok").sum()) - raced
    stopped = f", {raced} stopped by racing as dominated" if raced else ""
    return (f"{spec.name}: {len(history)} evaluations ({failed} failed{stopped}); front: {len(front)} points\n"
            f"(non-dominated in {'both' if len(spec.objectives) == 2 else f'all {len(spec.objectives)}'} objectives; "
            "axes span the front and "
            f"{SHOWN_QUANTILE:.0%} of the runs)")


def _limits(o: Objective, finished: pd.DataFrame, front: pd.DataFrame) -> tuple[float, float] | None:
    """Axis limits (metric units) spanning the best run, the front and the better ``SHOWN_QUANTILE`` of the runs."""
    if finished.empty:
        return None
    w = o.sign * _values(finished, o)  # smaller is better
    lo = w.min()
    hi = max(np.quantile(w, SHOWN_QUANTILE), (o.sign * _values(front, o)).max() if len(front) else lo)
    pad = 0.05 * (hi - lo) if hi > lo else 0.05 * abs(hi) + 1e-12
    a, b = o.sign * (lo - pad), o.sign * (hi + pad)
    return min(a, b), max(a, b)


def _panel(ax, objs: Sequence[Objective], history, front, chosen, spec, annotate: bool) -> None:
    feasible, violating = _split(history)
    ax.scatter(*[_values(feasible, o) for o in objs], s=10 if len(objs) == 2 else 16, color="0.55", alpha=0.35, lw=0,
               label="evaluations")
    if len(violating):
        ax.scatter(*[_values(violating, o) for o in objs], s=12, color="tab:red", alpha=0.25, marker="x", lw=0.8,
                   label="constraint violated")
    pts = [_values(front, o) for o in objs]
    ax.scatter(*pts, s=28, color="C0", edgecolor="k", lw=0.6, zorder=4, label="Pareto front")
    if len(objs) == 2 and len(front):
        F = np.stack(pts, axis=1) * np.array([o.sign for o in objs])
        sub = F[nondominated(F)] * np.array([o.sign for o in objs])
        sub = sub[np.argsort(sub[:, 0])]
        ax.step(sub[:, 0], sub[:, 1], where="post", color="C0", lw=1.2, alpha=0.8, zorder=3)
    for label, i in chosen.items():
        ax.scatter(*[p[i] for p in pts], label=label, edgecolor="k", lw=0.6, **_style(label, spec))
    finished = history[history["status"] == "ok"]
    for setter, o in zip((ax.set_xlim, ax.set_ylim, getattr(ax, "set_zlim", None)), objs):
        limits = _limits(o, finished, front)
        if limits is not None:
            setter(*limits)
    if annotate and len(objs) == 2:  # in 3D the legend's markers name them: text would pile up
        sx, sy = objs[0].sign, objs[1].sign  # labels go to the side better than the front, where no run is
        for i in sorted(set(chosen.values())):
            text = ", ".join(label for label, j in chosen.items() if j == i)
            ax.annotate(text, [p[i] for p in pts], xytext=(-10 * sx, -12 * sy), textcoords="offset points",
                        ha="right" if sx > 0 else "left", va="top" if sy > 0 else "bottom", fontsize=7,
                        arrowprops={"arrowstyle": "-", "lw": 0.5}, zorder=7,
                        bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.8})


def plot_front(history: pd.DataFrame, front: pd.DataFrame, chosen: Mapping[str, int], spec: RunSpec,
               objectives: Sequence[str], path: Path) -> Path:
    """The front in two or three of the objectives (one 2D or 3D figure)."""
    objs = [_objective(spec, n) for n in objectives]
    fig = plt.figure(figsize=(7.5, 6.0))
    ax = fig.add_subplot(projection="3d" if len(objs) == 3 else None)
    _panel(ax, objs, history, front, chosen, spec, annotate=True)
    pad = 14 if len(objs) == 3 else 4  # 3D axes put their labels on their tick labels without it
    ax.set_xlabel(_axis_label(objs[0]), labelpad=pad)
    ax.set_ylabel(_axis_label(objs[1]), labelpad=pad)
    if len(objs) == 3:
        ax.set_zlabel(_axis_label(objs[2]), labelpad=pad)
        ax.view_init(elev=22, azim=-50)
    ax.legend(fontsize=7, loc="best")
    fig.suptitle(_title(spec, history, front), fontsize=9)
    return save_figure(fig, path)


def plot_front_pairs(history: pd.DataFrame, front: pd.DataFrame, chosen: Mapping[str, int], spec: RunSpec,
                     path: Path) -> Path:
    """Every pair of objectives, lower triangle (one panel for two objectives)."""
    objs = list(spec.objectives)
    n = len(objs) - 1
    if n == 0:
        raise GuamtuneInputError("a front figure needs at least two objectives.")
    size = (7.5, 6.0) if n == 1 else (3.0 * n + 1.5, 2.8 * n + 1.0)
    fig, axes = plt.subplots(n, n, figsize=size, squeeze=False)
    for r in range(n):
        for c in range(n):
            ax = axes[r][c]
            if c > r:
                ax.set_visible(False)
                continue
            _panel(ax, [objs[c], objs[r + 1]], history, front, chosen, spec, annotate=n == 1)
            if r == n - 1:
                ax.set_xlabel(_axis_label(objs[c]), fontsize=7)
            if c == 0:
                ax.set_ylabel(_axis_label(objs[r + 1]), fontsize=7)
            ax.tick_params(labelsize=7)
    if n == 1:
        axes[0][0].legend(fontsize=7, loc="best")
    else:
        handles, labels = axes[0][0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="upper right", fontsize=8)
    fig.suptitle(_title(spec, history, front), fontsize=9)
    return save_figure(fig, path)


def plot_parallel(front: pd.DataFrame, chosen: Mapping[str, int], spec: RunSpec, path: Path,
                  colour_by: str | None = None) -> Path:
    """The decision variables of the front, each axis its bounds (log axes in decades), coloured by an objective."""
    vs = spec.variables
    o = _objective(spec, colour_by or spec.objectives[0].name)
    fig, ax = plt.subplots(figsize=(max(6.0, 0.75 * len(vs) + 2.5), 4.6))
    x = np.arange(len(vs))
    if len(front):
        Y = np.stack([[(v.encode(r) - v.search_bounds[0]) / (v.search_bounds[1] - v.search_bounds[0])
                       for r in front[f"param.{v.name}"]] for v in vs], axis=1)
        c = _values(front, o)
        cmap = plt.get_cmap("viridis")
        span = np.ptp(c) if np.ptp(c) > 0 else 1.0
        for y, ci in zip(Y, c):
            ax.plot(x, y, color=cmap((ci - c.min()) / span), lw=0.9, alpha=0.7)
        for label, i in chosen.items():
            st = _style(label, spec)
            ax.plot(x, Y[i], color=st["color"], lw=2.4, zorder=st["zorder"], label=label)
        sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(c.min(), c.min() + span))
        fig.colorbar(sm, ax=ax, pad=0.02).set_label(f"{metric_label(o.metric)} on {o.scenario}", fontsize=8)
        fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=min(len(chosen), 4), fontsize=7)
    for xi, v in zip(x, vs):
        ax.axvline(xi, color="0.3", lw=0.6)
        bounds_box = {"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none"}  # over the axis line, not under
        ax.text(xi, -0.06, f"{v.lower:.3g}", ha="center", va="top", fontsize=7, bbox=bounds_box)
        ax.text(xi, 1.06, f"{v.upper:.3g}", ha="center", va="bottom", fontsize=7, bbox=bounds_box)
    ax.set_xticks(x, [f"{v.name}{' (log)' if v.scale == 'log' else ''}" for v in vs], rotation=30, fontsize=8)
    ax.set_ylim(-0.12, 1.12)
    ax.set_yticks([])
    ax.spines["left"].set_visible(False)
    ax.grid(False)
    ax.set_title(f"{spec.name}: decision variables of the front ({len(front)} points)", fontsize=9)
    return save_figure(fig, path)


def plot_hypervolume(hv: Sequence[float], spec: RunSpec, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(5.5, 3.5))
    ax.plot(np.arange(len(hv)), hv, marker="o", ms=3)
    ax.set_xlabel("generation")
    ax.set_ylabel("hypervolume (normalised objectives)")
    ax.set_title(f"{spec.name}: hypervolume of the merged front\n(reference point {spec.hypervolume_reference:g} x "
                 "each objective's reference)", fontsize=9)
    return save_figure(fig, path)


def _objective(spec: RunSpec, name: str) -> Objective:
    for o in spec.objectives:
        if o.name == name:
            return o
    raise GuamtuneInputError(f"no objective named '{name}' (objectives: {', '.join(o.name for o in spec.objectives)}).")


def plot_run(out_dir: Path, spec: RunSpec, history: pd.DataFrame, front: pd.DataFrame, chosen: Mapping[str, int],
             hv: Sequence[float]) -> list[Path]:
    """The figures of a search in ``out_dir/figures``: all pairs, the first three objectives in 3D, variables, HV."""
    fig_dir = out_dir / "figures"
    paths = [plot_front_pairs(history, front, chosen, spec, fig_dir / "front.png")]
    if len(spec.objectives) >= 3:
        paths.append(plot_front(history, front, chosen, spec, [o.name for o in spec.objectives[:3]],
                                fig_dir / "front_3d.png"))
    paths.append(plot_parallel(front, chosen, spec, fig_dir / "variables.png"))
    if hv:
        paths.append(plot_hypervolume(hv, spec, fig_dir / "hypervolume.png"))
    return paths


def plot_pareto(out_dir: Path, objectives: Sequence[str] | None = None, out: Path | None = None) -> list[Path]:
    """Figures of a finished or running search (``guamtune plot-pareto``).

    With two or three ``objectives``: that 2D or 3D front at ``out`` (default ``figures/front_<names>.png``)
    and the front's variables beside it (``<stem>_variables.png``); without: every figure of ``plot_run``.
    """
    spec = RunSpec.load(out_dir)
    history = history_frame(out_dir, spec)
    front = pareto_front(history, spec)
    chosen = choose(front, spec)
    if not objectives:
        hv = []
        if (out_dir / SUMMARY_FILE).is_file():
            hv = [g["hypervolume"] for g in json.loads((out_dir / SUMMARY_FILE).read_text())["per_generation"]]
        return plot_run(out_dir, spec, history, front, chosen, hv)
    if len(objectives) not in (2, 3) or len(set(objectives)) != len(objectives):
        raise GuamtuneInputError(f"--objectives takes two or three different objectives, got {', '.join(objectives)}.")
    path = out or out_dir / "figures" / f"front_{'_'.join(objectives)}.png"
    return [plot_front(history, front, chosen, spec, objectives, path),
            plot_parallel(front, chosen, spec, path.with_name(f"{path.stem}_variables{path.suffix}"),
                          colour_by=objectives[0])]
