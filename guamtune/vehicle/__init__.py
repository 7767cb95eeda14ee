"""Vehicle models behind one interface: ``load_vehicle(aero=..., guam_data=...)``."""

from __future__ import annotations

import os

from guamtune.vehicle.base import Vehicle, VehicleKernel
from guamtune.vehicle.config import ROTOR_SPIN_MODES, VehicleConfig, check_rotor_spin

#: The aero models; a scenario may also ask for "auto" (see :func:`resolve_aero`).
AERO_MODELS = ("polynomial", "buildup")


def resolve_aero(aero: str, guam_data: str | os.PathLike[str] | None = None) -> str:
    """The model ``aero`` names: "auto" is "polynomial" when a valid NASA database is found, else "buildup"."""
    from guamtune.errors import GuamtuneInputError

    if aero == "auto":
        from guamtune.io.guam_data import guam_data_status

        return "polynomial" if guam_data_status(guam_data).ok else "buildup"
    if aero not in AERO_MODELS:
        raise GuamtuneInputError(f"unknown aero model '{aero}' (available: auto, {', '.join(AERO_MODELS)}).")
    return aero


def load_vehicle(
    aero: str = "polynomial", guam_data: str | os.PathLike[str] | None = None, rotor_spin: str = "guam"
) -> Vehicle:
    """Return the vehicle model ``aero`` ("polynomial", "buildup" or "auto"); ``vehicle.aero`` says which it is.

    NASA's data for the polynomial model is read from ``guam_data`` or ``$GUAMTUNE_GUAM_DATA``; the buildup
    model ships with guamtune.  ``rotor_spin`` (``ROTOR_SPIN_MODES``) is the polynomial model's sense of rotor
    angular momentum; the buildup model's rotors always turn the way of their reaction torques.
    """
    check_rotor_spin(rotor_spin)
    name = resolve_aero(aero, guam_data)
    if name == "polynomial":
        from guamtune.io.guam_data import load_guam_database
        from guamtune.vehicle.polynomial import PolynomialVehicle

        return PolynomialVehicle(load_guam_database(guam_data), rotor_spin)
    from guamtune.vehicle.buildup import BuildupVehicle

    return BuildupVehicle()


__all__ = ["Vehicle", "VehicleKernel", "VehicleConfig", "load_vehicle", "resolve_aero", "AERO_MODELS", "ROTOR_SPIN_MODES"]
