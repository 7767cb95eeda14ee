"""Which controller flies: ``rslqr`` (the shipped design), ``mpc`` (the paper's defaults) or an MPC parameter file."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from guamtune.control.knowledge import check_fault_knowledge
from guamtune.control.mpc import MPCConfig
from guamtune.control.registry import CONTROLLER_KINDS
from guamtune.control.rslqr import RSLQRDesign
from guamtune.errors import GuamtuneInputError
from guamtune.io.strict_yaml import Document

CONTROLLER_ALIASES = {"mpc": "mpc_paper"}  # ``mpc``: the paper's default weights


def shipped_controllers() -> dict[str, Path]:
    """The controllers installed with the package (``guamtune.configs/controllers/*.yaml``) by name."""
    from importlib.resources import files

    folder = Path(str(files("guamtune.configs") / "controllers"))
    return {p.stem: p for p in sorted(folder.glob("*.yaml"))}


@dataclass(frozen=True)
class ControllerSpec:
    """A controller by kind and parameters; ``name`` labels it in tables and figures."""

    kind: str  # a key of CONTROLLER_KINDS: "rslqr" | "mpc"
    name: str
    config: RSLQRDesign | MPCConfig
    source: str


def with_fault_knowledge(spec: ControllerSpec, mode: str) -> ControllerSpec:
    """``spec`` flown with fault knowledge ``mode`` (a study's override), named ``<name>_<mode>``."""
    config = replace(spec.config, fault_knowledge=check_fault_knowledge(mode, "--fault-knowledge"))
    return replace(spec, name=f"{spec.name}_{mode}", config=config)


CONTROLLER_KEYS = ("name", "description", "origin", *CONTROLLER_KINDS)


def controller_from_document(doc: Document, name: str) -> ControllerSpec:
    """A controller file: exactly one key naming a kind (``rslqr:`` or ``mpc:``), optionally ``name``,
    ``description`` and ``origin`` (where a search's controller came from), every value checked.  ``guamtune
    evaluate`` and ``guamtune optimize --initial`` both read controller files here."""
    root = doc.root()
    kinds = [k for k in CONTROLLER_KINDS if k in root.mapping]
    if len(kinds) != 1:
        names = " or ".join(f"'{k}'" for k in CONTROLLER_KINDS)
        raise GuamtuneInputError(f"{doc.file}: a controller file has exactly one of the keys {names} "
                                 f"(and optionally 'name', 'description', 'origin'); found "
                                 f"{', '.join(map(str, root.mapping)) or 'no key'}.")
    label = root.text("name", name)
    root.text("description", "")
    root.section("origin")
    body = root.section(kinds[0])
    root.done(CONTROLLER_KEYS)
    return ControllerSpec(kinds[0], label, CONTROLLER_KINDS[kinds[0]].read(body), doc.file)


def load_controller(name_or_path: str | Path) -> ControllerSpec:
    """A controller file, or a shipped controller by name (``rslqr``, ``mpc_tuned``; ``mpc`` is ``mpc_paper``)."""
    text = str(name_or_path)
    shipped = shipped_controllers()
    name = CONTROLLER_ALIASES.get(text, text)
    if name in shipped and not Path(text).exists():
        return controller_from_document(Document(shipped[name], "controller"), text)
    path = Path(text)
    if not path.exists() and path.suffix == "" and "/" not in text:
        raise GuamtuneInputError(f"{text}: neither a controller file nor a shipped controller "
                                 f"(shipped: {', '.join(sorted([*shipped, *CONTROLLER_ALIASES]))}).")
    return controller_from_document(Document(path, "controller"), path.stem)
