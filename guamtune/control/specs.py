"""Which controller flies: ``rslqr`` (the shipped design), ``mpc`` (the paper's defaults) or an MPC parameter file."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from guamtune.control.mpc import MPCConfig, mpc_config_from_mapping
from guamtune.control.rslqr import RSLQRDesign
from guamtune.errors import GuamtuneInputError

CONTROLLER_ALIASES = {"mpc": "mpc_paper"}  # ``mpc``: the paper's default weights


def shipped_controllers() -> dict[str, Path]:
    """The controllers installed with the package (``guamtune.configs/controllers/*.yaml``) by name."""
    from importlib.resources import files

    folder = Path(str(files("guamtune.configs") / "controllers"))
    return {p.stem: p for p in sorted(folder.glob("*.yaml"))}


@dataclass(frozen=True)
class ControllerSpec:
    """A controller by kind and parameters; ``name`` labels it in tables and figures."""

    kind: str  # "rslqr" | "mpc"
    name: str
    config: RSLQRDesign | MPCConfig
    source: str


def _read_yaml(path: Path) -> Mapping[str, Any]:
    import yaml

    if not path.is_file():
        raise GuamtuneInputError(f"{path}: controller file not found.")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as exc:
        raise GuamtuneInputError(f"{path}: not valid YAML ({exc}).") from None
    if not isinstance(data, Mapping):
        raise GuamtuneInputError(f"{path}: the top level must be a mapping.")
    return data


def controller_from_mapping(data: Mapping[str, Any], source: str, name: str) -> ControllerSpec:
    """A controller file: a mapping with exactly one of the keys ``rslqr:`` or ``mpc:``."""
    kinds = [k for k in ("rslqr", "mpc") if k in data]
    extra = [k for k in data if k not in ("rslqr", "mpc", "description", "name", "origin")]
    if len(kinds) != 1 or extra:
        raise GuamtuneInputError(f"{source}: a controller file has exactly one of the keys 'rslqr' or 'mpc' "
                                 f"(and optionally 'name', 'description', 'origin'); found {sorted(data)}.")
    body = data[kinds[0]] or {}
    if not isinstance(body, Mapping):
        raise GuamtuneInputError(f"{source}: key '{kinds[0]}' must be a mapping.")
    label = str(data.get("name", name))
    if kinds[0] == "rslqr":
        return ControllerSpec("rslqr", label, RSLQRDesign.from_mapping(body, f"{source}: key 'rslqr'"), source)
    return ControllerSpec("mpc", label, mpc_config_from_mapping(body, f"{source}: key 'mpc'"), source)


def load_controller(name_or_path: str | Path) -> ControllerSpec:
    """A controller file, or a shipped controller by name (``rslqr``, ``mpc_tuned``; ``mpc`` is ``mpc_paper``)."""
    text = str(name_or_path)
    shipped = shipped_controllers()
    name = CONTROLLER_ALIASES.get(text, text)
    if name in shipped and not Path(text).exists():
        return controller_from_mapping(_read_yaml(shipped[name]), str(shipped[name]), text)
    path = Path(text)
    if not path.exists() and path.suffix == "" and "/" not in text:
        raise GuamtuneInputError(f"{text}: neither a controller file nor a shipped controller "
                                 f"(shipped: {', '.join(sorted([*shipped, *CONTROLLER_ALIASES]))}).")
    return controller_from_mapping(_read_yaml(path), str(path), path.stem)
