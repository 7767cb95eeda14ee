"""NASA's GUAM polynomial aero-propulsive model (MODEL.md), behind the shared vehicle interface."""

from __future__ import annotations

import numpy as np

from guamtune.io.guam_data import GuamDatabase
from guamtune.vehicle.base import Vehicle, VehicleKernel
from guamtune.vehicle.config import VehicleConfig, check_rotor_spin
from guamtune.vehicle.polynomial.codegen import database_key, load_specialised
from guamtune.vehicle.polynomial.tables import PolynomialTables, compile_tables


class PolynomialVehicle(Vehicle):
    """The polynomial model; rotors in paper order N1..N9 (rad/s), surfaces ``[LA, RA, LE, RE, RUD]`` (rad).

    It runs the kernels specialised to its database (``codegen``); ``reference_kernels()`` gives the
    table-driven kernels of ``kernels.py`` run as plain Python, the reference they are tested against.
    """

    aero = "polynomial"

    def __init__(self, database: GuamDatabase, rotor_spin: str = "guam"):
        """``rotor_spin``: the sense of the rotors' angular momentum, one of ``config.ROTOR_SPIN_MODES`` (see there)."""
        check_rotor_spin(rotor_spin)
        self.database = database
        self.config = VehicleConfig.from_guam(database.vehicle)
        self.tables: PolynomialTables = compile_tables(database.polynomial, database.vehicle)
        self._params = self.tables.as_tuple()
        key = database_key(database.polynomial, database.vehicle)
        self.fingerprint = "polynomial:" + key + ("" if rotor_spin == "guam" else f":{rotor_spin}")
        self.kernels = load_specialised(self.tables, key)
        sign = np.asarray(self.config.rotor_spin, dtype=float).copy()
        if rotor_spin == "torque_consistent":
            sign[:8] = -sign[:8]  # the lift rotors N1..N8; the pusher N9 keeps GUAM's
        self._rotation_sign = sign

    @property
    def rotor_rotation_sign(self) -> np.ndarray:
        return self._rotation_sign.copy()

    @property
    def kernel(self) -> VehicleKernel:
        return VehicleKernel(self.kernels.forces_moments, self._params)

    def forces_moments(self, x, rotors, surfaces, rho, a) -> np.ndarray:
        out = np.empty(6)
        self.kernels.forces_moments_bound(
            np.asarray(x, dtype=float), np.asarray(rotors, dtype=float), np.asarray(surfaces, dtype=float),
            float(rho), float(a), out,
        )
        return out

    def evaluate_batch(self, X, R, S, rho, a) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(forces_moments (N, 6), static (N, 6), invalid (N,) bool)``; the static part is ``[Faxial, Fside, Fnormal, L, M, N]``.

        ``invalid`` is GUAM's ``invalid_speed`` and ``invalid_prop_speed`` flags, which are always equal.
        """
        X = np.ascontiguousarray(X, dtype=float)
        n = X.shape[0]
        out = np.empty((n, 6))
        st = np.empty((n, 6))
        invalid = np.empty(n, dtype=np.int64)
        self.kernels.forces_moments_batch(
            X, np.ascontiguousarray(R, dtype=float), np.ascontiguousarray(S, dtype=float),
            np.broadcast_to(np.asarray(rho, dtype=float), (n,)).copy(),
            np.broadcast_to(np.asarray(a, dtype=float), (n,)).copy(),
            self._params, out, st, invalid,
        )
        return out, st, invalid.astype(bool)

    def forces_moments_batch(self, X, R, S, rho, a) -> np.ndarray:
        return self.evaluate_batch(X, R, S, rho, a)[0]

    def is_valid(self, x, rotors, surfaces, rho, a) -> bool:
        """False where no branch of the polynomial model applies (GUAM's invalid-speed flags)."""
        inv = self.evaluate_batch(np.atleast_2d(x), np.atleast_2d(rotors), np.atleast_2d(surfaces), rho, a)[2]
        return not bool(inv[0])

    @property
    def params(self) -> tuple:
        """The tables as the kernels' ``params`` tuple."""
        return self._params

    @staticmethod
    def reference_kernels():
        """The table-driven kernels of ``kernels.py`` as pure Python/numpy functions (slow; for tests and benchmarks)."""
        from guamtune._jit import python_reference
        from guamtune.vehicle.polynomial import kernels

        return python_reference(kernels)
