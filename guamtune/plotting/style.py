"""A headless matplotlib with one look for every figure of the project, and the one way they are saved."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

plt.rcParams.update({
    "figure.dpi": 110,
    "savefig.dpi": 130,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.frameon": False,
    "font.size": 9,
    # Labels, titles and legends get room beside the ticks (constrained layout) and nothing outside the
    # figure is cut when it is saved (a tight bounding box: 3D axes' labels reach past their axes).
    "figure.constrained_layout.use": True,
    "savefig.bbox": "tight",
    "savefig.pad_inches": 0.1,
})


def save_figure(fig, path: str | os.PathLike[str]) -> Path:
    """Write ``fig`` to ``path`` (folders made) and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


__all__ = ["plt", "save_figure"]
