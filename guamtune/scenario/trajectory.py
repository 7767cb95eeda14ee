"""Reference trajectories: NED position, velocity, acceleration, heading and heading rate at any time.

Every trajectory is one piecewise polynomial in time (scipy ``PPoly``) whose columns are the position, its
first and second derivatives (and, for the designed trajectories, the heading and its derivative), so the
velocity is the exact derivative of the position and one vectorised call gives everything at a time grid.
Outside ``[0, duration_s]`` the reference continues at its end velocity in a straight line (a controller's
preview may look past the end); the heading holds there.

Heading: the designed trajectories carry their path's track angle, which is the direction of the velocity
while moving and holds while stationary.  The others (Bezier, CSV without a heading column, waypoint
plans without a heading axis) take the
direction of the horizontal velocity while it is at least ``HEADING_MIN_SPEED_FT_S`` and hold the last such
heading (or the initial one) below it; at such a threshold crossing the heading may step.  Headings are
continuous (unwrapped): they may leave ``(-pi, pi]`` after full turns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.interpolate import Akima1DInterpolator, BPoly, CubicSpline, PchipInterpolator, PPoly
from scipy.optimize import brentq

#: Below this horizontal speed a trajectory without its own heading holds its heading.
HEADING_MIN_SPEED_FT_S = 3.0
#: Grid on which the held headings and the unwrapping branch are found.
_HEADING_GRID_S = 0.01
#: How a time series may be interpolated (``series_trajectory``; a CSV reference's ``interpolation`` key).
INTERPOLATIONS = ("pchip", "akima", "linear", "cubic")


@dataclass(frozen=True, eq=False)
class ReferenceState:
    """The reference at times ``t_s``; arrays have the shape of ``t_s`` (plus a last axis of 3 for vectors)."""

    t_s: np.ndarray
    position_ned_ft: np.ndarray
    velocity_ned_ft_s: np.ndarray
    acceleration_ned_ft_s2: np.ndarray
    heading_rad: np.ndarray
    heading_rate_rad_s: np.ndarray


def with_derivatives(curve: PPoly, n: int) -> PPoly:
    """One ``PPoly`` whose columns are ``curve``'s columns and those of its first ``n`` derivatives."""
    parts = [curve.c]
    d = curve
    for _ in range(n):
        d = d.derivative()
        pad = np.zeros((curve.c.shape[0] - d.c.shape[0],) + d.c.shape[1:])
        parts.append(np.concatenate([pad, d.c], axis=0))
    return PPoly(np.concatenate(parts, axis=-1), curve.x, extrapolate=False)


@dataclass(frozen=True, eq=False)
class _TrackHeading:
    """Heading of the horizontal velocity when fast enough, else held (see the module docstring).

    ``starts[i]`` opens interval ``i``, in which the vehicle moves (``moving[i]``) or holds ``held[i]``;
    ``grid_t, grid_psi`` sample the continuous heading, to choose the branch of ``atan2``.
    """

    starts: np.ndarray
    moving: np.ndarray
    held: np.ndarray
    grid_t: np.ndarray
    grid_psi: np.ndarray

    def evaluate(self, t: np.ndarray, v: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k = np.clip(np.searchsorted(self.starts, t, side="right") - 1, 0, len(self.starts) - 1)
        raw = np.arctan2(v[:, 1], v[:, 0])
        ref = np.interp(t, self.grid_t, self.grid_psi)
        track = raw + 2.0 * np.pi * np.round((ref - raw) / (2.0 * np.pi))
        speed2 = v[:, 0] ** 2 + v[:, 1] ** 2
        moving = self.moving[k]
        rate = np.where(moving, (v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]) / np.where(moving, speed2, 1.0), 0.0)
        return np.where(moving, track, self.held[k]), rate


def _track_heading(table: PPoly, duration_s: float, heading0_rad: float) -> _TrackHeading:
    """Find the stationary and moving intervals of ``table``'s horizontal velocity and the held headings."""
    n = max(2, int(math.ceil(duration_s / _HEADING_GRID_S)) + 1)
    tg = np.linspace(0.0, duration_s, n)
    vg = table(tg)[:, 3:5]
    vmin2 = HEADING_MIN_SPEED_FT_S**2

    def excess(t: float) -> float:
        v = table(t)[3:5]
        return float(v[0] ** 2 + v[1] ** 2 - vmin2)

    fast = vg[:, 0] ** 2 + vg[:, 1] ** 2 >= vmin2
    flips = np.flatnonzero(fast[1:] != fast[:-1])
    cuts = [brentq(excess, tg[i], tg[i + 1], xtol=1e-12) for i in flips]
    starts = np.array([0.0] + cuts)
    moving = np.array([bool(fast[0])] + [bool(fast[i + 1]) for i in flips])
    ends = np.append(starts[1:], duration_s)
    held = np.full(len(starts), np.nan)
    grid_psi = np.empty(n)
    current = heading0_rad
    for i, (t0, t1) in enumerate(zip(starts, ends)):
        inside = (tg >= t0) & (tg < t1) if i < len(starts) - 1 else (tg >= t0)
        if not moving[i]:
            held[i] = current
            grid_psi[inside] = current
            continue
        ts = np.concatenate([[t0], tg[inside], [t1]])
        vs = table(ts)[:, 3:5]
        raw = np.unwrap(np.arctan2(vs[:, 1], vs[:, 0]))
        raw += 2.0 * np.pi * np.round((current - raw[0]) / (2.0 * np.pi))
        grid_psi[inside] = raw[1:-1]
        current = float(raw[-1])
    return _TrackHeading(starts, moving, held, tg, grid_psi)


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A reference trajectory over ``[0, duration_s]``; build it with the functions of this module.

    ``kind`` and ``parameters`` record what it was built from (the scenario's trajectory type and its keys).
    Evaluate it on a whole time grid at once where you can: one call costs about as much as a few points.
    """

    kind: str
    duration_s: float
    parameters: Mapping[str, Any]
    table: PPoly = field(repr=False)  # columns: position (3), velocity (3), acceleration (3)[, heading, rate]
    track: _TrackHeading | None = field(repr=False, default=None)

    def evaluate(self, t_s: Any) -> ReferenceState:
        """The reference at ``t_s`` (a number or an array of any shape)."""
        t = np.asarray(t_s, dtype=float)
        flat = t.reshape(-1)
        tc = np.clip(flat, 0.0, self.duration_s)
        vals = self.table(tc)
        p, v, a = vals[:, 0:3].copy(), vals[:, 3:6], vals[:, 6:9].copy()
        outside = flat != tc
        p += v * (flat - tc)[:, None]
        a[outside] = 0.0
        if self.track is None:
            psi, rate = vals[:, 9], vals[:, 10].copy()
        else:
            psi, rate = self.track.evaluate(tc, v, a)
        rate[outside] = 0.0
        shape = t.shape
        return ReferenceState(
            t_s=t,
            position_ned_ft=p.reshape(shape + (3,)),
            velocity_ned_ft_s=v.reshape(shape + (3,)),
            acceleration_ned_ft_s2=a.reshape(shape + (3,)),
            heading_rad=psi.reshape(shape),
            heading_rate_rad_s=rate.reshape(shape),
        )

    def position_ned_ft(self, t_s: Any) -> np.ndarray:
        return self.evaluate(t_s).position_ned_ft

    def velocity_ned_ft_s(self, t_s: Any) -> np.ndarray:
        return self.evaluate(t_s).velocity_ned_ft_s

    def heading_rad(self, t_s: Any) -> np.ndarray:
        return self.evaluate(t_s).heading_rad

    def heading_rate_rad_s(self, t_s: Any) -> np.ndarray:
        return self.evaluate(t_s).heading_rate_rad_s

    def sample_path(self, spacing_ft: float = 1.0) -> np.ndarray:
        """(M, 3) points along the path, ``spacing_ft`` to 1.1 x ``spacing_ft`` apart, both ends included.

        A stationary stretch (hover) gives one point; the polyline through the points is within
        ``spacing^2 / (8 R)`` of a path of curvature radius ``R``.
        """
        if not spacing_ft > 0.0:
            raise ValueError(f"spacing_ft must be > 0, got {spacing_ft}")
        coarse = self.table(np.linspace(0.0, self.duration_s, max(2, int(self.duration_s / 0.05) + 1)))
        vmax = float(np.max(np.linalg.norm(coarse[:, 3:6], axis=1))) * 1.2 + 1e-9
        n = min(int(math.ceil(self.duration_s * vmax / (0.1 * spacing_ft))) + 1, 10_000_000)
        p = self.table(np.linspace(0.0, self.duration_s, max(n, 2)))[:, 0:3]
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
        bins = np.floor(s / spacing_ft)
        keep = np.concatenate([[True], bins[1:] != bins[:-1]])
        keep[-1] = True
        return p[keep]


def _frozen(parameters: Mapping[str, Any]) -> Mapping[str, Any]:
    return MappingProxyType(dict(parameters))


def curve_trajectory(
    kind: str, parameters: Mapping[str, Any], position: PPoly, heading: PPoly | None, heading0_rad: float = 0.0
) -> Trajectory:
    """A trajectory from a position curve (3 columns, NED ft) over ``[0, T]`` and, optionally, a heading curve.

    Without ``heading`` the heading follows the horizontal velocity (held from ``heading0_rad`` at the start).
    ``heading`` must share ``position``'s breakpoints.
    """
    if position.x[0] != 0.0:
        raise ValueError(f"a trajectory starts at t = 0, this one at {position.x[0]}")
    table = with_derivatives(position, 2)
    if heading is not None:
        if not np.array_equal(heading.x, position.x):
            raise ValueError("the heading curve must have the position curve's breakpoints")
        psi = with_derivatives(heading, 1)
        order = max(table.c.shape[0], psi.c.shape[0])

        def padded(c: np.ndarray) -> np.ndarray:
            return np.concatenate([np.zeros((order - c.shape[0],) + c.shape[1:]), c], axis=0)

        table = PPoly(np.concatenate([padded(table.c), padded(psi.c)], axis=-1), position.x, extrapolate=False)
    duration = float(position.x[-1])
    track = None if heading is not None else _track_heading(table, duration, heading0_rad)
    return Trajectory(kind, duration, _frozen(parameters), table, track)


def bezier_trajectory(
    t_s: np.ndarray,
    position_ned_ft: np.ndarray,
    velocity_ned_ft_s: np.ndarray,
    heading0_rad: float = 0.0,
    parameters: Mapping[str, Any] | None = None,
) -> Trajectory:
    """Piecewise cubic Bezier through waypoints at times ``t_s`` (from 0, increasing), with these velocities.

    Rows of ``velocity_ned_ft_s`` that are NaN are chosen: at an inner waypoint the derivative of the
    parabola through it and its neighbours (Bessel's tangent), zero at the first and last (start and end at
    rest).  Segment ``i`` has control points ``P_i, P_i + v_i h/3, P_{i+1} - v_{i+1} h/3, P_{i+1}``: position
    and velocity are continuous, acceleration within segments.
    """
    t = np.asarray(t_s, dtype=float)
    p = np.asarray(position_ned_ft, dtype=float)
    v = np.array(velocity_ned_ft_s, dtype=float)
    h = np.diff(t)
    if len(t) < 2 or t[0] != 0.0 or np.any(h <= 0.0):
        raise ValueError("Bezier waypoints need at least two times, from 0 and increasing")
    chosen = np.zeros_like(v)
    slopes = np.diff(p, axis=0) / h[:, None]
    chosen[1:-1] = (slopes[:-1] * h[1:, None] + slopes[1:] * h[:-1, None]) / (h[:-1] + h[1:])[:, None]
    v = np.where(np.isnan(v), chosen, v)
    c = np.stack([p[:-1], p[:-1] + v[:-1] * h[:, None] / 3.0, p[1:] - v[1:] * h[:, None] / 3.0, p[1:]])
    position = PPoly.from_bernstein_basis(BPoly(c, t))
    return curve_trajectory("bezier", parameters or {}, position, None, heading0_rad)


def _hermite_quintic(t: np.ndarray, rows: np.ndarray) -> BPoly:
    """The piecewise quintic through ``rows`` (``[value, rate, second derivative]``) at times ``t``, Bernstein form."""
    return BPoly.from_derivatives(t, rows[:, :, None])


def waypoint_trajectory(
    times_s: Sequence[np.ndarray],
    rows: Sequence[np.ndarray],
    heading0_rad: float = 0.0,
    parameters: Mapping[str, Any] | None = None,
) -> Trajectory:
    """GUAM's piecewise-Bernstein flight plan (``RefInput.Bezier``): per axis, waypoint times and rows.

    ``times_s[k]`` (from 0, increasing; each axis its own, all ending together) and ``rows[k]`` (one
    ``[position, velocity, acceleration]`` row per time) for the axes north, east, down (ft) and, optionally, a
    fourth, the heading (rad).  Each segment is the quintic matching position, velocity and acceleration at both
    ends (the Hermite quintic, in Bernstein form as GUAM builds it; scipy's ``BPoly.from_derivatives``), so the
    reference is C2.  Without a heading axis the heading follows the velocity (held from ``heading0_rad``).
    """
    if len(times_s) not in (3, 4) or len(rows) != len(times_s):
        raise ValueError("a waypoint plan has 3 axes (north, east, down) or 4 (and heading), times and rows for each")
    curves = []
    for t, r in zip(times_s, rows):
        t, r = np.asarray(t, dtype=float), np.asarray(r, dtype=float)
        if len(t) < 2 or t[0] != 0.0 or np.any(np.diff(t) <= 0.0) or r.shape != (len(t), 3):
            raise ValueError("each axis needs at least two times, from 0 and increasing, and one row of 3 per time")
        curves.append(_hermite_quintic(t, r))
    if len({c.x[-1] for c in curves}) != 1:
        raise ValueError("every axis of a waypoint plan must end at the same time")
    x = np.unique(np.concatenate([c.x for c in curves]))

    def on_breakpoints(curve: BPoly) -> np.ndarray:
        """The axis's coefficients on every axis's breakpoints (the same quintics, split where others change)."""
        if len(curve.x) != len(x):
            curve = _hermite_quintic(x, np.stack([curve(x, nu) for nu in range(3)], axis=-1)[:, 0, :])
        return PPoly.from_bernstein_basis(curve).c[:, :, 0]

    c = np.stack([on_breakpoints(curve) for curve in curves], axis=-1)
    position = PPoly(c[:, :, :3], x, extrapolate=False)
    heading = PPoly(c[:, :, 3:], x, extrapolate=False) if len(curves) == 4 else None
    return curve_trajectory("waypoints", parameters or {}, position, heading, heading0_rad)


def _interpolant(t: np.ndarray, y: np.ndarray, interpolation: str) -> PPoly:
    """The piecewise polynomial through samples ``y`` (rows) at times ``t`` (see ``series_trajectory``)."""
    if interpolation == "linear":
        slopes = np.diff(y, axis=0) / np.diff(t)[:, None]
        c = np.stack([slopes, y[:-1]])
    elif interpolation == "akima":
        c = Akima1DInterpolator(t, y, axis=0).c
    elif interpolation == "pchip":
        c = PchipInterpolator(t, y, axis=0).c
    elif interpolation == "cubic":
        c = CubicSpline(t, y, axis=0).c
    else:
        raise ValueError(f"interpolation must be one of {', '.join(INTERPOLATIONS)}, got {interpolation!r}")
    return PPoly(c, t, extrapolate=False)


def series_trajectory(
    t_s: np.ndarray,
    position_ned_ft: np.ndarray,
    heading_rad: np.ndarray | None = None,
    heading0_rad: float = 0.0,
    parameters: Mapping[str, Any] | None = None,
    interpolation: str = "pchip",
) -> Trajectory:
    """A time series (from t = 0, increasing) through its samples, each axis interpolated by ``interpolation``:

    - ``pchip`` (the default): scipy's shape-preserving (monotone) piecewise cubic Hermite interpolant.
      Between two samples a coordinate stays between their values, so sparse samples keep a straight leg
      straight even after a corner; velocity and acceleration are its derivatives (C1: the acceleration steps
      at the samples).  The price: at a coordinate's extreme (the northernmost point of a turn) the slope is
      flattened to zero, so on a sampled circle the acceleration, and the bank, peak at up to three times the
      true value at any sample rate.
    - ``akima``: Akima's local cubic (scipy's ``Akima1DInterpolator``), for sampled smooth turns (flight logs):
      a 600 ft circle at 80 ft/s sampled every second peaks at 18.8 deg of bank for the true 18.3; straight
      legs between collinear samples stay straight, but past a sharp corner followed by a sparse gap it
      overshoots (15 ft on the 10 s gap of the tests' L).
    - ``cubic``: the interpolating cubic spline, not-a-knot ends (C2), which rings between sparse samples: a
      10 s gap after a turn swerves off a straight leg by tens of feet.
    - ``linear``: straight segments. The velocity is each segment's slope (at a sample, that of the segment
      starting there; at the end, the last one's) and the acceleration is zero: the steps of the velocity at the
      samples are not represented, so a corner is a turn in no time, with no turn rate and no bank.

    ``heading_rad``, when given, is unwrapped and interpolated the same way; otherwise the heading follows the
    velocity.
    """
    t = np.asarray(t_s, dtype=float)
    if len(t) < 2 or t[0] != 0.0 or np.any(np.diff(t) <= 0.0):
        raise ValueError("a time series needs at least two times, from 0 and increasing")
    position = _interpolant(t, np.asarray(position_ned_ft, dtype=float), interpolation)
    heading = None
    if heading_rad is not None:
        heading = _interpolant(t, np.unwrap(np.asarray(heading_rad, dtype=float))[:, None], interpolation)
    return curve_trajectory("csv", parameters or {}, position, heading, heading0_rad)
