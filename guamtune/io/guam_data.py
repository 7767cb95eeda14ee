"""Locate and load NASA's GUAM Lift+Cruise database (the JSON format of ``shared/guam``).

The directory holds ``polynomial_v2p1.json`` (the response-surface models, schedules, rotor and
pusher models) and ``lift_cruise.json`` (vehicle facts).  It is never part of the repository: it is
found from an explicit path (``--guam-data`` or a scenario), else from ``GUAMTUNE_GUAM_DATA``.
``guamtune guam import`` builds such a directory from a GUAM checkout (:mod:`guamtune.io.guam_import`).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from guamtune.errors import GuamDataError
from guamtune.io.guam_schema import validate_polynomial, validate_vehicle

ENV_VAR = "GUAMTUNE_GUAM_DATA"
POLYNOMIAL_FILE = "polynomial_v2p1.json"
VEHICLE_FILE = "lift_cruise.json"


@dataclass(frozen=True)
class GuamDatabase:
    """The parsed, validated contents of a GUAM database directory."""

    path: Path
    polynomial: Mapping[str, Any]
    vehicle: Mapping[str, Any]


@dataclass(frozen=True)
class GuamDataStatus:
    """Where the database was looked for and whether a valid one is there (for ``guamtune info``).

    ``origin`` says where the path came from: ``"option"`` (an explicit path), ``"env"`` (``$GUAMTUNE_GUAM_DATA``)
    or ``"none"``; ``message`` is empty when ``ok``, else the one-paragraph reason.
    """

    path: Path | None
    origin: str
    ok: bool
    message: str


@dataclass(frozen=True)
class GuamDatabaseSummary:
    """Counts that show at a glance what a database holds (``guamtune guam check``)."""

    path: Path
    n_models: int
    n_terms: int
    schedules: tuple[tuple[str, int], ...]  # (schedule, number of models)
    rotor_model: str
    mass_slug: float
    n_propulsors: int


def find_guam_data(explicit: str | os.PathLike[str] | None = None) -> Path | None:
    """Return the database directory from ``explicit`` or ``$GUAMTUNE_GUAM_DATA``; ``None`` if neither is set."""
    if explicit is not None and str(explicit) != "":
        return Path(explicit).expanduser()
    env = os.environ.get(ENV_VAR, "")
    return Path(env).expanduser() if env else None


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


def _read_json(path: Path) -> Mapping[str, Any]:
    """Parse one database file; every failure is a :class:`GuamDataError` naming the file (and line for bad JSON)."""
    if not path.is_file():
        raise GuamDataError(f"{path}: file not found (a GUAM database directory needs {POLYNOMIAL_FILE} and {VEHICLE_FILE}).")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise GuamDataError(f"{path}: cannot be read ({exc}).") from None
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise GuamDataError(f"{path}: not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg}).") from None
    except ValueError as exc:  # NaN / Infinity
        raise GuamDataError(f"{path}: not valid JSON ({exc}).") from None
    if not isinstance(data, dict):
        raise GuamDataError(f"{path}: the top level must be a JSON object.")
    return data


def load_guam_database(path: str | os.PathLike[str] | None = None) -> GuamDatabase:
    """Read and validate the database in ``path`` (or the one ``find_guam_data`` finds).

    Every failure is a :class:`GuamDataError` naming the directory (and the file and key); one in a directory
    taken from ``$GUAMTUNE_GUAM_DATA`` says so, since that one was not typed on the command line.
    """
    where = find_guam_data(path)
    if where is None:
        raise GuamDataError(
            f"no GUAM database given: pass --guam-data DIR, set vehicle.guam_data in the scenario, "
            f"or set {ENV_VAR}=DIR (a directory with {POLYNOMIAL_FILE} and {VEHICLE_FILE}; "
            f"`guamtune guam import GUAM_CHECKOUT` builds one)."
        )
    try:
        return _load_directory(where)
    except GuamDataError as exc:
        if path is not None and str(path) != "":
            raise
        raise GuamDataError(f"{exc} (The directory comes from ${ENV_VAR}.)") from None


def _load_directory(where: Path) -> GuamDatabase:
    if not where.is_dir():
        what = "is not a directory" if where.exists() else "directory not found"
        raise GuamDataError(f"{where}: GUAM database {what} (expected a directory with {POLYNOMIAL_FILE} and {VEHICLE_FILE}).")
    poly_path = where / POLYNOMIAL_FILE
    veh_path = where / VEHICLE_FILE
    poly = _read_json(poly_path)
    veh = _read_json(veh_path)
    validate_polynomial(poly, poly_path)
    validate_vehicle(veh, veh_path)
    return GuamDatabase(path=where, polynomial=poly, vehicle=veh)


def guam_data_status(explicit: str | os.PathLike[str] | None = None) -> GuamDataStatus:
    """Look for a valid database without raising: where it was looked for, and why it is unusable if it is."""
    where = find_guam_data(explicit)
    if explicit is not None and str(explicit) != "":
        origin = "option"
    elif where is not None:
        origin = "env"
    else:
        origin = "none"
    try:
        load_guam_database(where)
    except GuamDataError as exc:
        return GuamDataStatus(path=where, origin=origin, ok=False, message=str(exc))
    return GuamDataStatus(path=where, origin=origin, ok=True, message="")


def summarize_guam_database(db: GuamDatabase) -> GuamDatabaseSummary:
    """Count models, terms and schedule members of a loaded database."""
    models = db.polynomial["models"]
    n_terms = sum(len(t) for m in models.values() for t in m["terms"].values())
    schedules = tuple((name, len(s["models"])) for name, s in db.polynomial["schedules"].items())
    rotor = db.polynomial["rotor_model"]
    return GuamDatabaseSummary(
        path=db.path,
        n_models=len(models),
        n_terms=n_terms,
        schedules=schedules,
        rotor_model=str(rotor.get("name", "rotor_model")),
        mass_slug=float(db.vehicle["mass"]),
        n_propulsors=len(db.vehicle["propulsors"]["diameter"]),
    )
