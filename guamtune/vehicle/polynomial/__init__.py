"""NASA's GUAM polynomial aero-propulsive model (MODEL.md), behind the shared vehicle interface."""

from __future__ import annotations

import dataclasses

import numpy as np

from guamtune.errors import GuamtuneInputError
from guamtune.io.guam_data import GuamDatabase
from guamtune.units import KNOT_FT_S, RAD_S_TO_RPM
from guamtune.vehicle.base import Vehicle, VehicleKernel
from guamtune.vehicle.config import VehicleConfig, check_rotor_spin
from guamtune.vehicle.envelope import HOVER_MIN_U_KT, MAX_REARWARD_HOLD_KT, ROTOR_FLOOR_RPM
from guamtune.vehicle.numbering import PAPER_ROTOR_NAMES
from guamtune.vehicle.polynomial import kernels
from guamtune.vehicle.polynomial.codegen import database_key, load_specialised
from guamtune.vehicle.polynomial.tables import PolynomialTables, compile_tables


class PolynomialVehicle(Vehicle):
    """The polynomial model; rotors in paper order N1..N9 (rad/s), surfaces ``[LA, RA, LE, RE, RUD]`` (rad).

    It runs the kernels specialised to its database (``codegen``); ``reference_kernels()`` gives the
    table-driven kernels of ``kernels.py`` run as plain Python, the reference they are tested against.
    """

    aero = "polynomial"

    def __init__(self, database: GuamDatabase, rotor_spin: str = "guam", slow_rotor_blending: bool = False,
                 rearward_hold_kt: float = 0.0):
        """``rotor_spin``: the sense of the rotors' angular momentum, one of ``config.ROTOR_SPIN_MODES`` (see there).

        ``slow_rotor_blending``: the optional model extension for lift rotors below 550 RPM under 49 kt
        (``kernels.static``); off, such points are outside the model's domain, as in NASA's model.

        ``rearward_hold_kt``: the optional model extension for flying backwards through the air (a hover in a
        tailwind or in turbulence): for air-relative u from the hover and transition models' -5.1 kt edge down to
        ``-rearward_hold_kt``, those models (and the hover-transition blend) are evaluated at their clip bound
        u = -5 kt, as NASA's model already does from -5 to -5.1 kt; so the static forces are continuous there and
        constant beyond, while the airframe and propulsor damping see the true velocity.  0 (the default) is
        NASA's model; otherwise above 5.1 and at most ``MAX_REARWARD_HOLD_KT`` (20 kt: the buildup model's forces
        at the hover trim change by under 10% of the weight from -5.1 to -20 kt; held, they do not).
        """
        check_rotor_spin(rotor_spin)
        hold = float(rearward_hold_kt)
        if hold != 0.0 and not -HOVER_MIN_U_KT < hold <= MAX_REARWARD_HOLD_KT:
            raise GuamtuneInputError(f"rearward_hold_kt must be 0 (off) or above {-HOVER_MIN_U_KT:g} and at most "
                                     f"{MAX_REARWARD_HOLD_KT:g} kt, got {rearward_hold_kt!r}.")
        self.database = database
        self.config = VehicleConfig.from_guam(database.vehicle)
        tables = compile_tables(database.polynomial, database.vehicle)
        key = database_key(database.polynomial, database.vehicle)
        self.kernels = load_specialised(tables, key)
        self.slow_rotor_blending = bool(slow_rotor_blending)
        self.rearward_hold_kt = hold
        self.tables: PolynomialTables = dataclasses.replace(tables, slow_rotor_blending=self.slow_rotor_blending,
                                                            rearward_hold_kt=hold)
        self._params = self.tables.as_tuple()
        extensions = self.model_extensions
        self.fingerprint = ("polynomial:" + key + ("" if rotor_spin == "guam" else f":{rotor_spin}")
                            + "".join(f":{e}" for e in extensions.split(",") if e))
        sign = np.asarray(self.config.rotor_spin, dtype=float).copy()
        if rotor_spin == "torque_consistent":
            sign[:8] = -sign[:8]  # the lift rotors N1..N8; the pusher N9 keeps GUAM's
        self._rotation_sign = sign

    @property
    def rotor_rotation_sign(self) -> np.ndarray:
        return self._rotation_sign.copy()

    @property
    def model_extensions(self) -> str:
        return ",".join((["slow_rotor_blending"] if self.slow_rotor_blending else [])
                        + ([f"rearward_hold_{self.rearward_hold_kt:g}kt"] if self.rearward_hold_kt else []))

    @property
    def min_u_fps(self) -> float:
        return -self.rearward_hold_kt * KNOT_FT_S if self.rearward_hold_kt else super().min_u_fps

    @property
    def kernel(self) -> VehicleKernel:
        """The specialised kernel with the tables built in, its ``params`` the switches alone (``P[9]``); with the
        rearward hold (a run-time limit) the kernel of the run-time tables."""
        if self.rearward_hold_kt != 0.0:
            return VehicleKernel(self.kernels.forces_moments, self._params)
        return VehicleKernel(self.kernels.forces_moments_constant, (self._params[9],))

    def forces_moments(self, x, rotors, surfaces, rho, a) -> np.ndarray:
        out = np.empty(6)
        args = (np.asarray(x, dtype=float), np.asarray(rotors, dtype=float), np.asarray(surfaces, dtype=float),
                float(rho), float(a))
        if self.model_extensions:
            self.kernels.forces_moments(*args, self._params, out)
        else:
            self.kernels.forces_moments_bound(*args, out)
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

    def domain_violation(self, x, rotors) -> str:
        """Which of NASA's limits the point breaks (GUAM sets ``invalid_speed`` and ``invalid_prop_speed`` together;
        the one named is the kind of cause): the air-relative u outside -5.1..132.6 kt (the rearward hold's edge
        instead of -5.1 when it is on), lift rotors turning above 102 kt, a lift rotor below 550 RPM under 49 kt
        (unless the slow-rotor blending is on), else the inputs."""
        u_kt = float(x[0]) / KNOT_FT_S
        rpm = np.asarray(rotors, dtype=float) * RAD_S_TO_RPM
        at_u = f"at u = {u_kt:.1f} kt"
        if self.rearward_hold_kt and u_kt < -self.rearward_hold_kt:
            return (f"invalid_speed: u = {u_kt:.2f} kt below the rearward hold's {-self.rearward_hold_kt:g} kt edge "
                    "(air-relative, flying backwards through the air)")
        if not self.rearward_hold_kt and u_kt < kernels.HOVER_U_LO:
            return (f"invalid_speed: u = {u_kt:.2f} kt below the model's {kernels.HOVER_U_LO:g} kt edge (air-relative, "
                    "flying backwards through the air; vehicle.rearward_hold_kt extends it)")
        if u_kt > kernels.CRUISE_U_HI:
            return f"invalid_speed: u = {u_kt:.1f} kt above the model's {kernels.CRUISE_U_HI:g} kt edge (air-relative)"
        lift = rpm[:8]
        if u_kt > kernels.TC_BLEND_U_HI and np.any(np.abs(lift) > 1.0):
            k = int(np.argmax(np.abs(lift)))
            return (f"invalid_speed: u = {u_kt:.1f} kt with lift rotors turning ({PAPER_ROTOR_NAMES[k]} at "
                    f"{lift[k]:.0f} RPM; above {kernels.TC_BLEND_U_HI:g} kt the model knows them only stopped)")
        floor = 0.0 if self.slow_rotor_blending else ROTOR_FLOOR_RPM
        slow = [k for k in range(8) if lift[k] < floor] if u_kt < kernels.CRUISE_U_LO else []
        if slow:
            names = ", ".join(f"{PAPER_ROTOR_NAMES[k]} at {lift[k]:.0f} RPM" for k in slow)
            return f"invalid_prop_speed: {names} below the {floor:g} RPM floor {at_u}"
        return (f"invalid_speed: no branch of the model {at_u} with the lift rotors at {lift.min():.0f}.."
                f"{lift.max():.0f} RPM and N9 at {rpm[8]:.0f} RPM")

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
