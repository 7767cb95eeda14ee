"""Vehicle models behind one interface: ``load_vehicle(aero=..., guam_data=...)``."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from guamtune.vehicle.base import Vehicle, VehicleKernel
from guamtune.vehicle.config import ROTOR_SPIN_MODES, VehicleConfig, check_rotor_spin

if TYPE_CHECKING:
    from guamtune.io.guam_data import GuamDatabase

#: The aero models; a scenario may also ask for "auto" (see :func:`resolve_aero`).
AERO_MODELS = ("polynomial", "buildup")


def resolve_aero(aero: str, guam_data: str | os.PathLike[str] | None = None) -> str:
    """The model ``aero`` names: "auto" is "polynomial" when a GUAM data directory is given (``guam_data`` or
    ``$GUAMTUNE_GUAM_DATA``), else "buildup" (whether the directory is valid, :func:`choose_model` finds out)."""
    from guamtune.errors import GuamtuneInputError

    if aero == "auto":
        from guamtune.io.guam_data import find_guam_data

        return "polynomial" if find_guam_data(guam_data) is not None else "buildup"
    if aero not in AERO_MODELS:
        raise GuamtuneInputError(f"unknown aero model '{aero}' (available: auto, {', '.join(AERO_MODELS)}).")
    return aero


def choose_model(aero: str, guam_data: str | os.PathLike[str] | None = None) -> tuple[str, GuamDatabase | None]:
    """The model ``aero`` flies ("polynomial" or "buildup") and, for the polynomial one, its database, validated.

    A missing or invalid database is a ``GuamDataError``, for "auto" too: a directory given is never replaced
    by the buildup model.
    """
    from guamtune.errors import GuamDataError
    from guamtune.io.guam_data import load_guam_database

    name = resolve_aero(aero, guam_data)
    if name != "polynomial":
        return name, None
    try:
        return name, load_guam_database(guam_data)
    except GuamDataError as exc:
        if aero != "auto":
            raise
        raise GuamDataError(f"{exc} Aero model 'auto' flies the buildup model only when no GUAM data directory "
                            "is given: fix the directory, or give none.") from None


def load_vehicle(
    aero: str = "polynomial", guam_data: str | os.PathLike[str] | None = None, rotor_spin: str = "guam",
    slow_rotor_blending: bool = False, rearward_hold_kt: float = 0.0,
) -> Vehicle:
    """Return the vehicle model ``aero`` ("polynomial", "buildup" or "auto"); ``vehicle.aero`` says which it is.

    NASA's data for the polynomial model is read from ``guam_data`` or ``$GUAMTUNE_GUAM_DATA`` (see
    :func:`choose_model`); the buildup model ships with guamtune.  ``rotor_spin`` (``ROTOR_SPIN_MODES``) is the
    polynomial model's sense of rotor angular momentum; the buildup model's rotors always turn the way of their
    reaction torques.  ``slow_rotor_blending`` is the polynomial model's optional extension for lift rotors below
    550 RPM under 49 kt and ``rearward_hold_kt`` (kt, 0 off) its optional extension for flying backwards through
    the air beyond -5.1 kt (``PolynomialVehicle``); the buildup model has no such limits and ignores them.
    """
    check_rotor_spin(rotor_spin)
    name, database = choose_model(aero, guam_data)
    if database is not None:
        from guamtune.vehicle.polynomial import PolynomialVehicle

        return PolynomialVehicle(database, rotor_spin, slow_rotor_blending, rearward_hold_kt)
    from guamtune.vehicle.buildup import BuildupVehicle

    return BuildupVehicle()


__all__ = ["Vehicle", "VehicleKernel", "VehicleConfig", "load_vehicle", "choose_model", "resolve_aero", "AERO_MODELS",
           "ROTOR_SPIN_MODES"]
