"""``guamtune guam ...``: build a GUAM database directory from a NASA checkout, or check one."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from guamtune.cli.common import check_writable

guam_app = typer.Typer(
    name="guam",
    help="NASA GUAM data: import a GUAM checkout into guamtune's database format, or check a database directory.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _console() -> Console:
    return Console(highlight=False, soft_wrap=True, markup=False)


def _by_source(provenance: tuple[tuple[str, str], ...]) -> dict[str, list[str]]:
    """Group ``(key, "file:line, ...")`` pairs by file: ``{file: ["key (line 5)", "key2 (lines 7, 9)", ...]}``."""
    groups: dict[str, dict[str, list[str]]] = {}
    for key, source in provenance:
        for part in source.split(", "):
            file, _sep, line = part.rpartition(":")
            if not line.isdigit():
                file, line = part, ""
            lines = groups.setdefault(file, {}).setdefault(key, [])
            if line:
                lines.append(line)
    out: dict[str, list[str]] = {}
    for file, keys in groups.items():
        out[file] = [
            f"{k} (line{'s' if len(ls) > 1 else ''} {', '.join(sorted(ls, key=int))})" if ls else k for k, ls in keys.items()
        ]
    return out


@guam_app.command("import")
def import_command(
    path: Annotated[Path, typer.Argument(help="Root of a NASA GUAM checkout (the directory that holds vehicles/).", show_default=False)],
    out: Annotated[Path, typer.Option("--out", help="Database directory to write.")] = Path("guam_data"),
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace the database files of a non-empty --out directory.")] = False,
    vehicle_facts: Annotated[
        Optional[Path],
        typer.Option("--vehicle-facts", help="YAML/JSON shaped like lift_cruise.json; its values win over the checkout's.", show_default=False),
    ] = None,
) -> None:
    """Parse NASA's generated polynomial .m files and model parameters of a GUAM checkout into PATH --out DIR."""
    from guamtune.io.guam_import import MODELS_DIR, import_guam_checkout

    check_writable(out, "--out", directory=True)
    report = import_guam_checkout(path, out, overwrite=overwrite, vehicle_facts=vehicle_facts)
    con = _console()
    con.print(Text(f"Imported NASA GUAM data from {report.checkout}"))
    con.print(Text(f"  wrote {report.files_written[0]}  ({len(report.models)} models, {report.n_terms} terms, rotor and pusher models)"))
    con.print(Text(f"  wrote {report.files_written[1]}  (vehicle facts)"))
    con.print(Text(f"  models and schedules from {report.checkout / MODELS_DIR}"))
    for source, keys in _by_source(report.provenance).items():
        con.print(Text(f"  from {source}: {', '.join(keys)}"))
    for note in report.notes:
        con.print(Text(f"note: {note}"))
    con.print(Text(f"Use it with --guam-data {report.out_dir} or: export GUAMTUNE_GUAM_DATA={report.out_dir.resolve()}"))


@guam_app.command("check")
def check_command(
    directory: Annotated[
        Optional[Path],
        typer.Argument(help="Database directory (default: $GUAMTUNE_GUAM_DATA).", show_default=False),
    ] = None,
) -> None:
    """Validate a GUAM database directory and print what it holds."""
    from guamtune.io.guam_data import load_guam_database, summarize_guam_database

    summary = summarize_guam_database(load_guam_database(directory))
    con = _console()
    con.print(Text(f"{summary.path}: valid GUAM database"))
    table = Table(show_header=False)
    table.add_column("what")
    table.add_column("value")
    table.add_row("response-surface models", f"{summary.n_models} ({summary.n_terms} terms)")
    for name, n in summary.schedules:
        table.add_row(Text(f"schedule {name}"), f"{n} model{'s' if n != 1 else ''}")
    table.add_row("rotor model", Text(summary.rotor_model))
    table.add_row("mass", f"{summary.mass_slug:g} slug")
    table.add_row("propulsors", str(summary.n_propulsors))
    con.print(table)
