"""Shared fixtures: where NASA's GUAM database is (never inside the repository) and the loaded database."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from guamtune.io.guam_data import ENV_VAR, GuamDatabase, load_guam_database

#: ``/work/main/tests/conftest.py`` -> ``/work/shared/guam``: the data lives next to the repository, not in it.
DEFAULT_GUAM_DATA = Path(__file__).resolve().parents[2] / "shared" / "guam"


def _missing(reason: str) -> None:
    """No data: a hard failure on CI (the data must be provisioned there), a skip on a developer machine."""
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(f"NASA GUAM data is required on CI: {reason}", pytrace=False)
    pytest.skip(f"NASA GUAM data not available: {reason}")


@pytest.fixture(scope="session")
def guam_data_dir() -> Path:
    """The GUAM database directory: ``$GUAMTUNE_GUAM_DATA``, else ``../shared/guam`` beside the repository."""
    env = os.environ.get(ENV_VAR, "")
    path = Path(env).expanduser() if env else DEFAULT_GUAM_DATA
    if not path.is_dir():
        _missing(f"{path} is not a directory (set {ENV_VAR})")
    return path


@pytest.fixture(scope="session")
def guam_db(guam_data_dir: Path) -> GuamDatabase:
    """The loaded, validated database (once per session)."""
    return load_guam_database(guam_data_dir)


@pytest.fixture(scope="session")
def polynomial_vehicle(guam_db: GuamDatabase):
    """NASA's polynomial model built on the real database (compiled once per session)."""
    from guamtune.vehicle.polynomial import PolynomialVehicle

    return PolynomialVehicle(guam_db)


@pytest.fixture(scope="session")
def blended_vehicle(guam_db: GuamDatabase):
    """The polynomial model with the slow-rotor blending (``vehicle.slow_rotor_blending``), for rotor faults that take
    a lift rotor below 550 RPM at low speed; where NASA's model has an answer it is the same, and so is its LPV model."""
    from guamtune.vehicle.polynomial import PolynomialVehicle

    return PolynomialVehicle(guam_db, slow_rotor_blending=True)


@pytest.fixture(scope="session")
def held_vehicle(guam_db: GuamDatabase):
    """The polynomial model with the rearward hold down to 20 kt (``vehicle.rearward_hold_kt``), for flying backwards
    through the air; where NASA's model has an answer it is the same, and so is its LPV model."""
    from guamtune.vehicle.polynomial import PolynomialVehicle

    return PolynomialVehicle(guam_db, rearward_hold_kt=20.0)


@pytest.fixture(scope="session")
def lpv(polynomial_vehicle):
    """The LPV model of the polynomial vehicle (built and cached on disk the first time)."""
    from guamtune.trim.lpv import load_or_build_lpv

    return load_or_build_lpv(polynomial_vehicle)[0]
