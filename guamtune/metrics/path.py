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

from guamtune._jit import njit, njit_inline

K_NEAREST = 4


@njit_inline
def _segment_distance2(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Squared distance from the point ``q`` (3,) to the segment ``a``-``b``.  Each dot product is summed as
    ``(x0 y0 + x2 y2) + x1 y1``, numpy's ``einsum`` order (the vectorised form this replaces)."""
    d0, d1, d2 = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    e0, e1, e2 = q[0] - a[0], q[1] - a[1], q[2] - a[2]
    dd = (d0 * d0 + d2 * d2) + d1 * d1
    tau = min(max(((e0 * d0 + e2 * d2) + e1 * d1) / (dd if dd > 0.0 else 1.0), 0.0), 1.0)
    g0, g1, g2 = e0 - tau * d0, e1 - tau * d1, e2 - tau * d2
    return (g0 * g0 + g2 * g2) + g1 * g1


@njit
def near_distance(points: np.ndarray, q: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Least distance from each ``q[i]`` (N, 3) to the segments on either side of the vertices ``idx[i]`` (N, k)
    of the polyline ``points`` (M, 3)."""
    last = points.shape[0] - 1
    out = np.empty(idx.shape[0])
    for i in range(idx.shape[0]):
        best = np.inf
        for j in range(idx.shape[1]):
            v = idx[i, j]
            best = min(best, _segment_distance2(q[i], points[max(v - 1, 0)], points[v]),
                       _segment_distance2(q[i], points[v], points[min(v + 1, last)]))
        out[i] = np.sqrt(best)
    return out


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
        return near_distance(self.points, q, np.ascontiguousarray(idx, dtype=np.int64))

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
