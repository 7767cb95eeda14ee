"""Designed trajectories from time profiles of speed, path curvature and climb rate.

Each profile holds its value and changes it only by smoothstep ramps ``3 tau^2 - 2 tau^3``, whose slope is
zero at both ends: speed, turn and climb rate change with continuous acceleration.  The path is

    psi' = V kappa,    north' = V cos psi,    east' = V sin psi,    altitude' = climb rate,

integrated exactly for the heading (a polynomial between breakpoints) and the altitude (closed form), by
10-point Gauss-Legendre for north and east, on knots every ``KNOT_SPACING_S`` and at every breakpoint; a
quintic Hermite through the knots' position, velocity and acceleration makes the trajectory C2, with the
velocity the exact derivative of the position.  Between knots it is within ~1e-9 ft of the integral.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
from scipy.interpolate import BPoly, PPoly

from guamtune.scenario.trajectory import Trajectory, curve_trajectory

KNOT_SPACING_S = 0.5
_GL10 = np.polynomial.legendre.leggauss(10)
_GL4 = np.polynomial.legendre.leggauss(4)


@dataclass(frozen=True)
class Ramps:
    """A value that starts at ``initial`` and changes only by smoothstep ramps ``(t_start_s, t_end_s, change)``."""

    initial: float
    steps: tuple[tuple[float, float, float], ...] = ()

    def to(self, target: float, t_start_s: float, t_end_s: float) -> "Ramps":
        """These ramps followed by one from the final value to ``target`` over ``[t_start_s, t_end_s]``."""
        if not t_end_s > t_start_s:
            raise ValueError(f"a ramp needs t_end_s > t_start_s, got [{t_start_s}, {t_end_s}]")
        if target == self.final:
            return self
        return Ramps(self.initial, self.steps + ((t_start_s, t_end_s, target - self.final),))

    @property
    def final(self) -> float:
        return self.initial + sum(d for _, _, d in self.steps)

    @property
    def breakpoints(self) -> list[float]:
        return [t for a, b, _ in self.steps for t in (a, b)]

    def _parts(self, t: np.ndarray):
        """Per ramp: its duration, change, end time and the normalised time ``tau`` in [0, 1]."""
        for a, b, d in self.steps:
            T = b - a
            yield T, d, b, np.clip((np.asarray(t, dtype=float) - a) / T, 0.0, 1.0)

    def value(self, t: np.ndarray) -> np.ndarray:
        out = np.full(np.shape(t), float(self.initial))
        for _, d, _, tau in self._parts(t):
            out += d * tau * tau * (3.0 - 2.0 * tau)
        return out

    def rate(self, t: np.ndarray) -> np.ndarray:
        out = np.zeros(np.shape(t))
        for T, d, _, tau in self._parts(t):
            out += d * 6.0 * tau * (1.0 - tau) / T
        return out

    def accel(self, t: np.ndarray) -> np.ndarray:
        """Second derivative (the one-sided value at a ramp's ends is taken as zero outside it)."""
        out = np.zeros(np.shape(t))
        for T, d, _, tau in self._parts(t):
            out += np.where((tau > 0.0) & (tau < 1.0), d * (6.0 - 12.0 * tau) / T**2, 0.0)
        return out

    def integral(self, t: np.ndarray) -> np.ndarray:
        """``int_0^t value``."""
        t = np.asarray(t, dtype=float)
        out = self.initial * t
        for T, d, b, tau in self._parts(t):
            out = out + d * (T * (tau**3 - 0.5 * tau**4) + np.maximum(t - b, 0.0))
        return out


@dataclass(frozen=True)
class Profile:
    """Horizontal speed (ft/s), path curvature (1/ft, positive turns right) and climb rate (ft/s, up) in time."""

    duration_s: float
    speed_ft_s: Ramps
    curvature_per_ft: Ramps
    climb_rate_ft_s: Ramps

    @property
    def breakpoints(self) -> np.ndarray:
        pts = self.speed_ft_s.breakpoints + self.curvature_per_ft.breakpoints + self.climb_rate_ft_s.breakpoints
        return np.array(sorted(p for p in pts if 0.0 < p < self.duration_s))

    def turn_rate(self, t: np.ndarray) -> np.ndarray:
        return self.speed_ft_s.value(t) * self.curvature_per_ft.value(t)


def _knots(profile: Profile) -> np.ndarray:
    t = np.concatenate([np.arange(0.0, profile.duration_s, KNOT_SPACING_S), profile.breakpoints, [profile.duration_s]])
    t = np.unique(t)
    return t[np.concatenate([[True], np.diff(t) > 1e-9])]


def _turned(profile: Profile, t0: np.ndarray, t1: np.ndarray) -> np.ndarray:
    """``int_{t0}^{t1} V kappa`` by 4-point Gauss-Legendre: exact, the integrand is of degree 6 between breakpoints."""
    x, w = _GL4
    half = 0.5 * (t1 - t0)
    nodes = 0.5 * (t0 + t1)[..., None] + half[..., None] * x
    return half * np.sum(w * profile.turn_rate(nodes), axis=-1)


def profile_trajectory(
    profile: Profile,
    origin_ned_ft: np.ndarray,
    heading0_rad: float,
    kind: str,
    parameters: Mapping[str, Any],
) -> Trajectory:
    """The trajectory flown by ``profile`` from ``origin_ned_ft`` on initial track ``heading0_rad``."""
    tk = _knots(profile)
    a, b = tk[:-1], tk[1:]
    psi = heading0_rad + np.concatenate([[0.0], np.cumsum(_turned(profile, a, b))])

    x, w = _GL10
    half = 0.5 * (b - a)
    nodes = 0.5 * (a + b)[:, None] + half[:, None] * x
    psi_nodes = psi[:-1, None] + _turned(profile, np.broadcast_to(a[:, None], nodes.shape), nodes)
    speed_nodes = profile.speed_ft_s.value(nodes)
    dn = half * np.sum(w * speed_nodes * np.cos(psi_nodes), axis=1)
    de = half * np.sum(w * speed_nodes * np.sin(psi_nodes), axis=1)

    origin = np.asarray(origin_ned_ft, dtype=float)
    north = origin[0] + np.concatenate([[0.0], np.cumsum(dn)])
    east = origin[1] + np.concatenate([[0.0], np.cumsum(de)])
    down = origin[2] - profile.climb_rate_ft_s.integral(tk)

    V, Vd = profile.speed_ft_s.value(tk), profile.speed_ft_s.rate(tk)
    k, kd = profile.curvature_per_ft.value(tk), profile.curvature_per_ft.rate(tk)
    h_dot, h_ddot = profile.climb_rate_ft_s.value(tk), profile.climb_rate_ft_s.rate(tk)
    c, s = np.cos(psi), np.sin(psi)
    lat = V * V * k
    pos = np.stack([north, east, down, psi], axis=1)
    vel = np.stack([V * c, V * s, -h_dot, V * k], axis=1)
    acc = np.stack([Vd * c - lat * s, Vd * s + lat * c, -h_ddot, Vd * k + V * kd], axis=1)
    curve = PPoly.from_bernstein_basis(BPoly.from_derivatives(tk, np.stack([pos, vel, acc], axis=1)))
    position = PPoly(curve.c[..., 0:3], curve.x, extrapolate=False)
    heading = PPoly(curve.c[..., 3:4], curve.x, extrapolate=False)
    return curve_trajectory(kind, parameters, position, heading, heading0_rad)
