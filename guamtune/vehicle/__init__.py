"""Vehicle models behind one interface: ``load_vehicle(aero=..., guam_data=...)``."""

from __future__ import annotations

import os

from guamtune.vehicle.base import Vehicle, VehicleKernel
from guamtune.vehicle.config import VehicleConfig

AERO_MODELS = ("polynomial",)


def load_vehicle(aero: str = "polynomial", guam_data: str | os.PathLike[str] | None = None) -> Vehicle:
    """Return the vehicle model ``aero`` ("polynomial"); NASA data is read from ``guam_data`` or ``$GUAMTUNE_GUAM_DATA``."""
    from guamtune.errors import GuamtuneInputError

    if aero == "polynomial":
        from guamtune.io.guam_data import load_guam_database
        from guamtune.vehicle.polynomial import PolynomialVehicle

        return PolynomialVehicle(load_guam_database(guam_data))
    raise GuamtuneInputError(f"unknown aero model '{aero}' (available: {', '.join(AERO_MODELS)}).")


__all__ = ["Vehicle", "VehicleKernel", "VehicleConfig", "load_vehicle", "AERO_MODELS"]
