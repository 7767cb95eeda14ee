"""The figure of ``guamtune validate``: each chosen controller's train against validate flights, set by set."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from guamtune.plotting.style import plt, save_figure
from guamtune.tuning.validate import DEVIATION


def plot_validation(table: pd.DataFrame, path: Path) -> Path:
    """Bars of the worst and the 90 % quantile of the maximum path deviation, train and validate, per controller
    (one panel per set), the failed validate flights written over them."""
    sets = list(dict.fromkeys(table["set"]))
    fig, axes = plt.subplots(1, len(sets), figsize=(6.0 * len(sets), 4.0), squeeze=False)
    for ax, name in zip(axes[0], sets):
        t = table[table["set"] == name]
        labels = list(dict.fromkeys(t["controller"]))
        x = np.arange(len(labels))
        for k, (split, stat) in enumerate([(s, a) for s in ("train", "validate") for a in ("max", "quantile(0.9)")]):
            rows = t[t["split"] == split].set_index("controller").reindex(labels)  # a --controller has no train row
            ax.bar(x + (k - 1.5) * 0.2, rows[f"{stat} {DEVIATION}"], 0.2, label=f"{split}, {stat}",
                   color=("C0" if split == "train" else "C1"), alpha=1.0 if stat == "max" else 0.55)
            if split == "validate" and stat == "max":
                for xi, (failed, n) in zip(x, zip(rows["failed"], rows["flights"])):
                    ax.annotate(f"{failed}/{n} failed", (xi, 0), textcoords="offset points", xytext=(0, 3),
                                ha="center", fontsize=8)
        ax.set_xticks(x, labels, rotation=15)
        ax.set_ylabel("max path deviation (ft)")
        ax.set_title(f"set {name}: train vs validate")
        ax.legend(fontsize=8)
    return save_figure(fig, path)
