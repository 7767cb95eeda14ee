"""The import layers of pyproject.toml: every part of the library is in one, and ``lint-imports`` holds them
(it passes on the library, and fails on a copy of it with one upward import, lazy as it may be)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LINT_IMPORTS = Path(sys.executable).parent / "lint-imports"


def _layers() -> list[str]:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    (contract,) = config["contracts"]
    assert config["root_package"] == "guamtune" and contract["type"] == "layers"
    return contract["layers"]


def _lint(cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(cwd)}
    return subprocess.run([str(LINT_IMPORTS), "--no-cache"], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=120)


def test_every_package_and_module_of_the_library_is_in_a_layer():
    named = {m.strip().strip("()") for layer in _layers() for m in layer.split("|")}
    parts = {f"guamtune.{p.stem}" for p in (ROOT / "guamtune").iterdir()
             if (p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").is_file()}
    assert parts <= named, f"not in any layer of [tool.importlinter]: {sorted(parts - named)}"


def test_lint_imports_passes_and_fails_on_an_upward_import(tmp_path):
    res = _lint(ROOT)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "Layers only look down KEPT" in res.stdout
    shutil.copytree(ROOT / "guamtune", tmp_path / "guamtune", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path)
    base = tmp_path / "guamtune" / "vehicle" / "base.py"
    base.write_text(base.read_text() + "\n\ndef _upward():\n    from guamtune.flight import fly\n\n    return fly\n")
    res = _lint(tmp_path)
    assert res.returncode == 1, res.stdout + res.stderr
    assert "guamtune.vehicle is not allowed to import guamtune.flight" in res.stdout
    assert "guamtune.vehicle.base -> guamtune.flight" in res.stdout
