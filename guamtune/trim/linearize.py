"""Linearisation of the 6-DOF about a trim, and zero-order-hold discretisation.

States and outputs ``[u, w, q, theta, v, p, r, phi]`` (ft/s, rad/s, rad); inputs the 13 effector
commands ``[N1..N8, N9, flap, aileron, elevator, rudder]`` (rad/s, rad), taken as effector *positions*:
the actuators (20 rad/s surfaces, ideal or 4*pi rad/s rotors) are not states of the linear model.
The Jacobians are central differences with steps of 1e-4 of each variable's normalisation range
(the paper's scale factors), one-sided where the trim sits on a bound of its variable (a stopped rotor,
the pusher off, a rotor on the 550 RPM validity floor), so that no difference leaves the model's domain.
``method="richardson"`` extrapolates two step sizes to fourth order: the second method the tests use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from guamtune.simulation.kinematics import quaternion_from_euler
from guamtune.simulation.plant import Plant
from guamtune.trim.equilibrium import TrimResult, VAR_NAMES
from guamtune.vehicle.envelope import INPUT_SCALE, OUTPUT_NAMES, OUTPUT_SCALE
from guamtune.vehicle.numbering import EFFECTOR_NAMES

STATE_NAMES = OUTPUT_NAMES
#: Difference steps are this fraction of the paper's normalisation ranges.
STATE_SCALE = OUTPUT_SCALE
RELATIVE_STEP = 1e-4


@dataclass(frozen=True)
class LinearModel:
    """``dx/dt = A dx + B du``, ``y = C dx + D du`` about ``(x_trim, u_trim)`` (deviation variables)."""

    A: np.ndarray  # (8, 8)
    B: np.ndarray  # (8, 13)
    C: np.ndarray  # (8, 8)
    D: np.ndarray  # (8, 13)
    x_trim: np.ndarray  # (8,)
    u_trim: np.ndarray  # (13,)


def discretize(A: np.ndarray, B: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation through the matrix exponential of ``[[A, B], [0, 0]] dt``."""
    n, m = B.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n] = A
    block[:n, n:] = B
    e = expm(block * dt_s)
    return e[:n, :n], e[:n, n:]


def state_derivative8(plant: Plant, x8: np.ndarray, u13: np.ndarray, rho: float, a: float, turn_rate_rps: float = 0.0) -> np.ndarray:
    """The nonlinear ``dx/dt`` in the order of ``STATE_NAMES`` (heading free, so psi is not a state)."""
    u, w, q, theta, v, p, r, phi = x8
    x = np.zeros(13)
    x[3:6] = (u, v, w)
    x[6:9] = (p, q, r)
    x[9:13] = quaternion_from_euler(phi, theta, 0.0)
    d = plant.rigid_body_derivative(x, u13, rho, a)
    phi_dot = p + (q * math.sin(phi) + r * math.cos(phi)) * math.tan(theta)
    theta_dot = q * math.cos(phi) - r * math.sin(phi)
    return np.array([d[3], d[5], d[7], theta_dot, d[4], d[6], d[8], phi_dot])


def _difference(f, x0: np.ndarray, steps: np.ndarray, sides: np.ndarray) -> np.ndarray:
    f0 = f(x0)
    jac = np.empty((f0.size, x0.size))
    for j in range(x0.size):
        h = steps[j]
        xp, xm = x0.copy(), x0.copy()
        if sides[j] == 0:
            xp[j] += h
            xm[j] -= h
            jac[:, j] = (f(xp) - f(xm)) / (2 * h)
        else:  # one-sided, second order: (-3 f0 + 4 f(x+s h) - f(x+2 s h)) / (2 s h)
            s = sides[j]
            xp[j] += s * h
            xm[j] += 2 * s * h
            jac[:, j] = (-3 * f0 + 4 * f(xp) - f(xm)) / (2 * s * h)
    return jac


def _input_sides(trim: TrimResult) -> np.ndarray:
    """+1 where only an increase keeps the model valid, -1 for a decrease, 0 for central differences."""
    sides = np.zeros(13, dtype=int)
    names = dict(zip(EFFECTOR_NAMES, range(13)))
    for name in trim.at_limit:
        if name in names:
            k = names[name]
            sides[k] = 1 if trim.effectors[k] <= INPUT_SCALE[k] * 0.5 else -1
    e = trim.effectors
    sides[:9][e[:9] <= 1e-9] = 1  # stopped rotors, pusher off
    if not trim.rotors_on:
        sides[:8] = 1
    sides[9] = -1 if e[9] >= -1e-9 else sides[9]  # flap retracted can only deploy (negative)
    return sides


def linearize(plant: Plant, trim: TrimResult, method: str = "central") -> LinearModel:
    """The linear model about ``trim``; ``method`` is "central" or "richardson" (see the module docstring)."""
    x0 = trim.state8
    u0 = trim.effectors.copy()
    rho, a = trim.rho_slug_ft3, trim.a_fps

    def jac(step_factor: float) -> tuple[np.ndarray, np.ndarray]:
        A = _difference(lambda x: state_derivative8(plant, x, u0, rho, a), x0, STATE_SCALE * RELATIVE_STEP * step_factor,
                        np.zeros(8, dtype=int))
        B = _difference(lambda u: state_derivative8(plant, x0, u, rho, a), u0, INPUT_SCALE * RELATIVE_STEP * step_factor,
                        _input_sides(trim))
        return A, B

    if method == "central":
        A, B = jac(1.0)
    elif method == "richardson":
        A1, B1 = jac(1.0)
        A2, B2 = jac(0.5)
        A, B = (4 * A2 - A1) / 3, (4 * B2 - B1) / 3
    else:
        raise ValueError(f"unknown linearisation method '{method}' (central, richardson)")
    return LinearModel(A=A, B=B, C=np.eye(8), D=np.zeros((8, 13)), x_trim=x0, u_trim=u0)


__all__ = ["LinearModel", "STATE_NAMES", "discretize", "linearize", "state_derivative8", "VAR_NAMES"]
