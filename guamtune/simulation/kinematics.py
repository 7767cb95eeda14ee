"""Attitude helpers for the plant's quaternion: scalar first ``[q0, q1, q2, q3]``, rotating body axes to NED.

Euler angles are the aerospace 3-2-1 sequence (yaw psi, pitch theta, roll phi), in rad.
"""

from __future__ import annotations

import math

import numpy as np


def quaternion_from_euler(phi_rad: float, theta_rad: float, psi_rad: float) -> np.ndarray:
    """Unit quaternion of the 3-2-1 Euler angles."""
    cph, sph = math.cos(0.5 * phi_rad), math.sin(0.5 * phi_rad)
    cth, sth = math.cos(0.5 * theta_rad), math.sin(0.5 * theta_rad)
    cps, sps = math.cos(0.5 * psi_rad), math.sin(0.5 * psi_rad)
    return np.array(
        [
            cph * cth * cps + sph * sth * sps,
            sph * cth * cps - cph * sth * sps,
            cph * sth * cps + sph * cth * sps,
            cph * cth * sps - sph * sth * cps,
        ]
    )


def euler_from_quaternion(quat: np.ndarray) -> np.ndarray:
    """``[phi, theta, psi]`` (rad) of quaternion(s) on the last axis; works on (4,) and (N, 4)."""
    q = np.asarray(quat, dtype=float)
    q0, q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    phi = np.arctan2(2.0 * (q0 * q1 + q2 * q3), 1.0 - 2.0 * (q1 * q1 + q2 * q2))
    theta = np.arcsin(np.clip(2.0 * (q0 * q2 - q3 * q1), -1.0, 1.0))
    psi = np.arctan2(2.0 * (q0 * q3 + q1 * q2), 1.0 - 2.0 * (q2 * q2 + q3 * q3))
    return np.stack([phi, theta, psi], axis=-1)


def euler_from_quaternion_scalar(q0: float, q1: float, q2: float, q3: float) -> tuple[float, float, float]:
    """``euler_from_quaternion`` for one quaternion in plain floats (cheap enough for every controller sample)."""
    phi = math.atan2(2.0 * (q0 * q1 + q2 * q3), 1.0 - 2.0 * (q1 * q1 + q2 * q2))
    theta = math.asin(min(1.0, max(-1.0, 2.0 * (q0 * q2 - q3 * q1))))
    psi = math.atan2(2.0 * (q0 * q3 + q1 * q2), 1.0 - 2.0 * (q2 * q2 + q3 * q3))
    return phi, theta, psi


def dcm_body_to_ned(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix ``R`` with ``v_ned = R @ v_body``; the kernel's formula, a rotation for a unit quaternion."""
    q0, q1, q2, q3 = np.asarray(quat, dtype=float)
    return np.array(
        [
            [1.0 - 2.0 * (q2 * q2 + q3 * q3), 2.0 * (q1 * q2 - q0 * q3), 2.0 * (q1 * q3 + q0 * q2)],
            [2.0 * (q1 * q2 + q0 * q3), 1.0 - 2.0 * (q1 * q1 + q3 * q3), 2.0 * (q2 * q3 - q0 * q1)],
            [2.0 * (q1 * q3 - q0 * q2), 2.0 * (q2 * q3 + q0 * q1), 1.0 - 2.0 * (q1 * q1 + q2 * q2)],
        ]
    )
