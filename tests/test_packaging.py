"""The distribution installs one top-level package, guamtune, with its shipped files as package data."""

from __future__ import annotations

import tomllib
from pathlib import Path

from guamtune.control.specs import load_controller, shipped_controllers

ROOT = Path(__file__).resolve().parents[1]


def _setuptools_table() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def test_every_package_folder_is_listed_and_under_guamtune():
    table = _setuptools_table()
    found = set()
    for name, folder in table["package-dir"].items():  # the mapped folders are siblings, none inside another
        for init in (ROOT / folder).rglob("__init__.py"):
            found.add(".".join((name, *init.parent.relative_to(ROOT / folder).parts)))
    assert all(name == "guamtune" or name.startswith("guamtune.") for name in found)
    assert found == set(table["packages"])


def test_shipped_controllers_come_from_the_package():
    shipped = shipped_controllers()
    assert {"rslqr", "mpc_paper", "mpc_tuned"} <= set(shipped)
    assert load_controller("mpc").source == str(shipped["mpc_paper"])
    assert load_controller("mpc_tuned").kind == "mpc"
