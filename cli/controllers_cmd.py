"""``guamtune controllers``: the controller kinds and their parameters."""

from __future__ import annotations

from typing import Annotated, Optional

import typer
from rich.table import Table

from guamtune.cli.common import console


def controllers_command(
    kind: Annotated[Optional[str], typer.Argument(help="Show this kind only (rslqr, mpc).", show_default=False)] = None,
) -> None:
    """List the controller kinds and the parameters of each (the keys of its mapping in a controller file, and
    the names a bounds file tunes or fixes): type, valid range, default, unit and meaning."""
    from guamtune.control.registry import CONTROLLER_KINDS
    from guamtune.errors import GuamtuneInputError

    if kind is not None and kind not in CONTROLLER_KINDS:
        raise GuamtuneInputError(f"controllers: no controller kind '{kind}' (kinds: {', '.join(CONTROLLER_KINDS)}).")
    con = console()
    for entry in CONTROLLER_KINDS.values():
        if kind is not None and entry.name != kind:
            continue
        table = Table(title=f"{entry.name}: {entry.doc}")  # printed as is: console() has no markup
        for column in ("name", "type", "range", "default", "unit", "doc"):
            table.add_column(column, no_wrap=column not in ("default", "doc"))
        for name, p in entry.all_parameters():
            table.add_row(name, p.type_text, p.range_text, p.default_text, p.unit, p.doc)
        con.print(table)
