"""The tracked outputs of both controllers and the state reference of a coordinated turn.

Tracked: heading-frame velocity ``[Vx, Vz, Vy]`` and the heading rate ``psi_dot``, functions of the LPV
state ``[u, w, q, theta, v, p, r, phi]`` (body velocity, rates, attitude).
"""

from __future__ import annotations

import math

import numpy as np

TRACKED_NAMES = ("Vx_heading", "Vz_heading", "Vy_heading", "psi_dot")


def heading_velocity(x8: np.ndarray) -> np.ndarray:
    """``[Vx, Vy, Vz]`` in the heading frame from the body velocity: ``Ry(theta)^T Rx(phi)^T (u, v, w)``."""
    u, w, _, theta, v, _, _, phi = x8
    cph, sph, cth, sth = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    y = cph * v - sph * w
    z = sph * v + cph * w
    return np.array([cth * u + sth * z, y, -sth * u + cth * z])


def tracked_outputs(x8: np.ndarray) -> np.ndarray:
    """``[Vx, Vz, Vy, psi_dot]`` (ft/s, rad/s)."""
    vh = heading_velocity(x8)
    _, _, q, theta, _, _, r, phi = x8
    psi_dot = (q * math.sin(phi) + r * math.cos(phi)) / math.cos(theta)
    return np.array([vh[0], vh[2], vh[1], psi_dot])


def tracked_jacobian(x8: np.ndarray) -> np.ndarray:
    """``d tracked_outputs / d x8`` (4, 8) by central differences."""
    jac = np.empty((4, 8))
    for j in range(8):
        h = 1e-6 * max(1.0, abs(x8[j]))
        xp, xm = np.array(x8, dtype=float), np.array(x8, dtype=float)
        xp[j] += h
        xm[j] -= h
        jac[:, j] = (tracked_outputs(xp) - tracked_outputs(xm)) / (2 * h)
    return jac


def turn_pitch_rad(theta_trim_rad: float, velocity_heading_ft_s: np.ndarray, phi_rad: np.ndarray,
                   extra_w_ft_s: np.ndarray) -> np.ndarray:
    """(n,) pitch that flies the heading-frame velocities ``(n, 3)`` banked at ``phi`` with the body ``w`` of the
    level trim (``theta_trim``) plus ``extra_w`` (a turn's load factor asks the wing for more angle of attack).

    Banked, the body ``w`` is ``cos(phi) (sin(theta) vx + cos(theta) vz)`` (``vy`` apart), so the trim's pitch
    alone loses angle of attack in a bank; this solves ``sin(theta) vx + cos(theta) vz = (w_trim + extra) /
    cos(phi)``; at ``phi = 0`` and no extra it is the trim's pitch."""
    vh = np.asarray(velocity_heading_ft_s, dtype=float).reshape(-1, 3)
    vx, vz = vh[:, 0], vh[:, 2]
    w_trim = math.sin(theta_trim_rad) * vx + math.cos(theta_trim_rad) * vz
    speed = np.maximum(np.hypot(vx, vz), 1e-6)
    z = (w_trim + extra_w_ft_s) / np.cos(phi_rad)
    return np.arcsin(np.clip(z / speed, -1.0, 1.0)) - np.arctan2(vz, vx)


def turn_reference_states(x_trim: np.ndarray, velocity_heading_ft_s: np.ndarray, psi_dot_rad_s: np.ndarray | float,
                          phi_rad: np.ndarray | float, theta_rad: np.ndarray | None = None) -> np.ndarray:
    """(n, 8) LPV states that fly the heading-frame velocities ``(n, 3)`` banked at ``phi`` turning at ``psi_dot``.

    The pitch is ``theta_rad`` ((n,), e.g. ``turn_pitch_rad``) or the trim's (``x_trim``, (8,)); the body velocity is the exact inverse of ``heading_velocity``,
    so a banked state keeps the commanded heading-frame velocity (at angle of attack, a bank without body ``v``
    would slip the track off the heading by ``-w sin(phi)``); the body rates are those of the heading rate at
    that attitude.  ``psi_dot`` and ``phi`` are (n,) or scalars.
    """
    vh = np.asarray(velocity_heading_ft_s, dtype=float).reshape(-1, 3)
    out = np.empty((vh.shape[0], 8))
    out[:] = x_trim
    th = np.full(vh.shape[0], float(x_trim[3])) if theta_rad is None else np.asarray(theta_rad, dtype=float)
    cth, sth = np.cos(th), np.sin(th)
    psi_dot = np.asarray(psi_dot_rad_s, dtype=float)
    phi = np.asarray(phi_rad, dtype=float)
    cph, sph = np.cos(phi), np.sin(phi)
    vx, vy, vz = vh[:, 0], vh[:, 1], vh[:, 2]
    z_rolled = sth * vx + cth * vz  # the body z velocity before the roll
    out[:, 0] = cth * vx - sth * vz  # u
    out[:, 4] = cph * vy + sph * z_rolled  # v
    out[:, 1] = cph * z_rolled - sph * vy  # w
    out[:, 2] = (cth * psi_dot) * sph  # q
    out[:, 5] = -sth * psi_dot  # p
    out[:, 6] = (cth * psi_dot) * cph  # r
    out[:, 3] = th
    out[:, 7] = phi
    return out


def lpv_state(state: np.ndarray, euler_rad: np.ndarray, velocity_body_ft_s: np.ndarray | None = None) -> np.ndarray:
    """The plant state as the LPV state ``[u, w, q, theta, v, p, r, phi]``, with ``velocity_body_ft_s`` (e.g. the
    air-relative velocity, the LPV model's) in place of the state's when given."""
    u, v, w = state[3:6] if velocity_body_ft_s is None else velocity_body_ft_s
    p, q, r = state[6:9]
    return np.array([u, w, q, euler_rad[1], v, p, r, euler_rad[0]])
