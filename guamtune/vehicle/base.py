"""The interface every aero-propulsive vehicle model shares (polynomial, buildup)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, Callable, NamedTuple

import numpy as np

from guamtune.units import KNOT_FT_S
from guamtune.vehicle.config import VehicleConfig
from guamtune.vehicle.envelope import HOVER_MIN_U_KT


class VehicleKernel(NamedTuple):
    """A compiled forces-and-moments function for use inside other numba kernels (the plant's RK4 loop).

    ``fm(x6, rotors9, surfaces5, rho, a, params, out6)`` writes ``[X, Y, Z, L, M, N]`` into ``out6`` and returns
    an int, 0 inside the model's domain (nonzero: its validity flag is set); ``params`` is the tuple of arrays the
    model needs.  Rotors in paper order, rad/s; surfaces in rad.
    """

    fm: Callable[..., None]
    params: tuple[Any, ...]


class Vehicle(ABC):
    """An aero-propulsive model of the Lift+Cruise vehicle about its CG, in body axes.

    ``x = [u, v, w, p, q, r]`` (ft/s, rad/s); ``rotors`` the 9 propulsor speeds in rad/s in paper order
    N1..N9; ``surfaces = [left_aileron, right_aileron, left_elevator, right_elevator, rudder]`` in rad;
    ``rho`` in slug/ft^3, ``a`` the speed of sound in ft/s.  Returns ``[X, Y, Z, L, M, N]`` in lbf, ft-lbf.
    """

    #: "polynomial" or "buildup"
    aero: str
    config: VehicleConfig
    #: Identifies the model and its data; cache keys of derived products (LPV models) include it.
    fingerprint: str

    @property
    def model_extensions(self) -> str:
        """The optional model extensions this model flies with, comma-separated ("" for none; in the metrics)."""
        return ""

    @property
    def min_u_fps(self) -> float:
        """The lowest air-relative u (ft/s) a trim may ask for: the hover model's -5.1 kt edge (GUAM's), for every
        model, unless an extension of the model takes it further back."""
        return HOVER_MIN_U_KT * KNOT_FT_S

    @property
    def rotor_rotation_sign(self) -> np.ndarray:
        """(9,) +1/-1, paper order: propulsor k turns at ``rotor_rotation_sign[k] * Omega_k * config.rotor_axis_body[k]``.

        The plant's rotor angular momentum follows it.  By default GUAM's spin labels, the sense GUAM's equations
        of motion give each rotor's angular momentum; a model whose reaction torques imply another says so.
        """
        return np.asarray(self.config.rotor_spin, dtype=float)

    def rotor_momentum_axes(self) -> np.ndarray:
        """(9, 3) body axes, slug ft^2: the rotors' angular momentum is ``H = rotor_momentum_axes().T @ Omega``."""
        cfg = self.config
        return np.asarray(cfg.rotor_axis_body, float) * (
            np.asarray(cfg.rotor_inertia_slugft2, float) * self.rotor_rotation_sign)[:, None]

    @abstractmethod
    def forces_moments(self, x: np.ndarray, rotors: np.ndarray, surfaces: np.ndarray, rho: float, a: float) -> np.ndarray:
        """Forces and moments at one point, shape (6,)."""

    @abstractmethod
    def forces_moments_batch(
        self, X: np.ndarray, R: np.ndarray, S: np.ndarray, rho: np.ndarray, a: np.ndarray
    ) -> np.ndarray:
        """Forces and moments at N points: X (N, 6), R (N, 9), S (N, 5), rho (N,), a (N,) -> (N, 6)."""

    @property
    @abstractmethod
    def kernel(self) -> VehicleKernel:
        """The compiled kernel the plant calls from inside its integration loop."""

    def is_valid(self, x: np.ndarray, rotors: np.ndarray, surfaces: np.ndarray, rho: float, a: float) -> bool:
        """Whether the model is inside its domain of validity at this point (always, unless a model says otherwise)."""
        return True

    def domain_violation(self, x: np.ndarray, rotors: np.ndarray) -> str:
        """Why the kernel flagged the point ``x`` (air-relative ``[u, v, w, p, q, r]``), rotors N1..N9 (rad/s) as
        outside the model's domain: which flag, which rotor or speed.  A model with limits says more."""
        return "the model's validity flag is set"
