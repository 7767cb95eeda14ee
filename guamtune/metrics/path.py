"""Distance from points to the nearest point of a polyline (a densely sampled reference path).

The polyline's vertices go in a k-d tree; for each query the segments next to its ``K_NEAREST`` nearest
vertices are projected on.  That is exact, not a vertex approximation: the nearest point of the polyline, at
distance ``d <= d_v`` (the nearest vertex's), lies on a segment with an end within ``sqrt(d_v^2 + h^2/4)``
(``h`` the longest segment), and any query with more vertices than ``K_NEAREST`` in that ball is redone with
all of them.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

K_NEAREST = 4


def _segment_distance2(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Squared distance from ``q`` (N, 1, 3) to the segments ``a``-``b`` (N, k, 3)."""
    d = b - a
    qa = q - a
    dd = np.einsum("nki,nki->nk", d, d)
    tau = np.clip(np.einsum("nki,nki->nk", qa, d) / np.where(dd > 0.0, dd, 1.0), 0.0, 1.0)
    gap = qa - tau[..., None] * d
    return np.einsum("nki,nki->nk", gap, gap)


class PathDistance:
    """Nearest-point distance to the polyline through ``points`` (M, 3), in the points' units."""

    def __init__(self, points: np.ndarray) -> None:
        self.points = np.ascontiguousarray(points, dtype=float)
        if self.points.ndim != 2 or self.points.shape[1] != 3 or len(self.points) < 1:
            raise ValueError(f"a path needs (M, 3) points, got shape {self.points.shape}")
        self.tree = cKDTree(self.points)
        seg = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        self.max_segment = float(seg.max()) if len(seg) else 0.0

    def _near(self, q: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """Least distance from ``q`` (N, 3) to the segments on either side of vertices ``idx`` (N, k)."""
        last = len(self.points) - 1
        lo = np.clip(idx - 1, 0, last)
        hi = np.clip(idx + 1, 0, last)
        p, qq = self.points, q[:, None, :]
        d2 = np.minimum(_segment_distance2(qq, p[lo], p[idx]), _segment_distance2(qq, p[idx], p[hi]))
        return np.sqrt(d2.min(axis=1))

    def distance(self, query: np.ndarray) -> np.ndarray:
        """(N,) distances from the points ``query`` (N, 3) to the path."""
        q = np.ascontiguousarray(query, dtype=float).reshape(-1, 3)
        k = min(K_NEAREST, len(self.points))
        dist, idx = self.tree.query(q, k=k)
        dist, idx = dist.reshape(len(q), k), idx.reshape(len(q), k)
        out = self._near(q, idx)
        if k < len(self.points):
            radius = np.sqrt(dist[:, 0] ** 2 + 0.25 * self.max_segment**2)
            for i in np.flatnonzero(dist[:, -1] <= radius):
                ball = np.array(self.tree.query_ball_point(q[i], radius[i] * (1.0 + 1e-12)), dtype=int)
                out[i] = self._near(q[i : i + 1], ball[None, :])[0]
        return out
