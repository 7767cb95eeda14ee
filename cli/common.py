"""Options and helpers shared by the commands: the vehicle choice, consoles, progress bars."""

from __future__ import annotations

import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Iterator, Optional

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

AeroOption = Annotated[
    str, typer.Option("--aero", help="Aero model: auto (polynomial when a GUAM data directory is given, which must be "
                                     "valid; else buildup), polynomial, buildup.")
]
GuamDataOption = Annotated[
    Optional[Path],
    typer.Option("--guam-data", help="GUAM database directory (default: $GUAMTUNE_GUAM_DATA).", show_default=False),
]
ScenarioAeroOption = Annotated[
    Optional[str], typer.Option("--aero", help="Override the scenarios' vehicle.aero (auto, polynomial, buildup).",
                                show_default=False)
]
ScenarioGuamDataOption = Annotated[
    Optional[Path],
    typer.Option("--guam-data", help="GUAM database directory (default: the scenario's vehicle.guam_data, then "
                                     "$GUAMTUNE_GUAM_DATA).", show_default=False),
]


def console(stderr: bool = False) -> Console:
    """A rich console; when the output is not a terminal (a file, a pipe, CI), wide enough for the tables.

    Without markup: what guamtune prints is plain text, so units such as ``[ft]`` and names or paths with
    brackets in table cells, titles and messages are printed as they are.
    """
    stream = sys.stderr if stderr else sys.stdout
    width = None if stream.isatty() else 200
    return Console(highlight=False, soft_wrap=True, stderr=stderr, width=width, markup=False)


def load_vehicle_announced(aero: str, guam_data: Optional[Path]):
    """Load the vehicle and say on stderr which aero model is flying."""
    from guamtune.vehicle import load_vehicle

    vehicle = load_vehicle(aero=aero, guam_data=guam_data)
    where = f" ({vehicle.database.path})" if hasattr(vehicle, "database") else ""
    console(stderr=True).print(f"vehicle: aero model '{vehicle.aero}'{where}")
    return vehicle


def check_writable(path: Path, option: str, directory: bool) -> None:
    """Bad input (exit 2) unless ``path`` can be written as a ``directory`` (or a file), created if need be.

    A real write probe: a temporary file is created and removed where the output will go (in the nearest
    existing folder), so that a path under a regular file, a read-only folder or mount, and permissions are all
    found before any long work starts.  Nothing is created.
    """
    import os
    import tempfile

    from guamtune.errors import GuamtuneInputError

    where = f"{option} {path}"
    if directory and path.exists() and not path.is_dir():
        raise GuamtuneInputError(f"{where}: exists and is not a directory.")
    if not directory and path.is_dir():
        raise GuamtuneInputError(f"{where}: is a directory; give a file name.")
    folder = path if directory else path.parent
    existing = next(p for p in (folder, *folder.parents) if p.exists())
    if not existing.is_dir():
        raise GuamtuneInputError(f"{where}: cannot be written: {existing} is not a directory.")
    try:
        fd, probe = tempfile.mkstemp(prefix=".guamtune-write-probe-", dir=existing)
        os.close(fd)
        os.remove(probe)
        if not directory and path.exists():
            open(path, "ab").close()
    except OSError as exc:
        raise GuamtuneInputError(f"{where}: cannot be written ({exc.strerror or exc}).") from None


@contextmanager
def progress_bar(description: str) -> Iterator[Progress]:
    """A rich progress bar on stderr (so that stdout stays clean for tables and paths)."""
    bar = Progress(TextColumn("{task.description}", markup=False), BarColumn(), MofNCompleteColumn(),
                   TimeElapsedColumn(), TimeRemainingColumn(), TextColumn("{task.fields[note]}", markup=False),
                   console=console(stderr=True), transient=False)
    with bar:
        yield bar
