"""The ``guamtune`` typer application."""

from __future__ import annotations

import platform
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from guamtune.cli.controllers_cmd import controllers_command
from guamtune.cli.guam import guam_app
from guamtune.cli.evaluate_cmd import evaluate_command
from guamtune.cli.optimize_cmd import optimize_command, plot_pareto_command, rescore_command, \
    validate_command
from guamtune.cli.trim_cmd import lpv_app, trim_command
from guamtune.errors import GuamtuneInputError

app = typer.Typer(
    name="guamtune",
    help="Tune adaptive MPC for NASA's GUAM Lift+Cruise eVTOL by multi-objective evolutionary search.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
app.add_typer(guam_app, name="guam")
app.add_typer(lpv_app, name="lpv")
app.command("trim")(trim_command)
app.command("evaluate")(evaluate_command)
app.command("controllers")(controllers_command)
app.command("optimize")(optimize_command)
app.command("plot-pareto")(plot_pareto_command)
app.command("validate")(validate_command)
app.command("rescore")(rescore_command)

#: Packages whose versions ``guamtune info`` reports.
REPORTED_PACKAGES = ("numpy", "numba", "scipy", "osqp", "pymoo")


@app.command()
def info(
    guam_data: Annotated[
        Optional[Path],
        typer.Option("--guam-data", help="GUAM database directory (default: $GUAMTUNE_GUAM_DATA).", show_default=False),
    ] = None,
) -> None:
    """Show the guamtune version, the aero models and whether NASA's GUAM data was found, and library versions."""
    from guamtune import __version__
    from guamtune.io.guam_data import ENV_VAR, guam_data_status
    from guamtune.vehicle import AERO_MODELS

    con = Console(highlight=False, soft_wrap=True, markup=False)
    con.print(Text(f"guamtune {__version__} (Python {platform.python_version()})"))

    status = guam_data_status(guam_data)
    where = {"option": "--guam-data", "env": f"${ENV_VAR}", "none": ""}[status.origin]
    if status.ok:
        con.print(Text(f"NASA GUAM data: found at {status.path} (from {where})"))
    elif status.path is None:
        con.print(Text(f"NASA GUAM data: not found (pass --guam-data DIR or set {ENV_VAR}; "
                       "`guamtune guam import GUAM_CHECKOUT` builds the directory)"))
    else:
        con.print(Text(f"NASA GUAM data: the directory given is invalid: {status.path} (from {where}):"))
        con.print(Text(f"  {status.message}"))

    models = Table(title="aero models")
    models.add_column("model")
    models.add_column("status")
    for name in AERO_MODELS:
        if name == "polynomial":
            state = ("usable (NASA data found)" if status.ok else "unavailable: needs NASA GUAM data"
                     if status.path is None else "unavailable: the GUAM data directory given is invalid")
        else:
            state = "usable (ships with guamtune)"
        models.add_row(name, state)
    models.add_row("auto", "-> polynomial" if status.ok else "-> buildup (no GUAM data given)" if status.path is None
                   else "-> error (the GUAM data directory given is invalid)")
    con.print(models)

    libs = Table(title="libraries")
    libs.add_column("package")
    libs.add_column("version")
    for pkg in REPORTED_PACKAGES:
        try:
            libs.add_row(pkg, version(pkg))
        except PackageNotFoundError:
            libs.add_row(pkg, "not installed")
    con.print(libs)


def main() -> None:
    """Console-script entry point: bad input becomes a clear message and exit code 2, never a traceback."""
    try:
        app()
    except GuamtuneInputError as exc:
        typer.echo(f"error: {exc}", err=True)
        sys.exit(2)


if __name__ == "__main__":
    main()
