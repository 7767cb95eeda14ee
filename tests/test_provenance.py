"""Every shipped tuned controller says where it came from, and its search's record is committed: the member it names
is in the search's history with exactly the file's parameters."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
TUNED = sorted(p for p in (REPO / "configs" / "controllers").glob("*.yaml")
               if "origin" in yaml.safe_load(p.read_text(encoding="utf-8")))


def test_the_tuned_controllers_are_found():
    assert {p.stem for p in TUNED} >= {"mpc_tuned", "mpc_robust"}


@pytest.mark.parametrize("path", TUNED, ids=[p.stem for p in TUNED])
def test_a_tuned_controller_is_the_member_of_its_committed_search(path):
    doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    origin = doc["origin"]
    assert {"search_dir", "bounds", "seed", "size", "eval_id", "commit"} <= set(origin)
    assert (REPO / origin["bounds"]).is_file()
    run = REPO / origin["search_dir"]
    assert (run / "summary.json").is_file() and json.loads((run / "summary.json").read_text())["name"]
    history = pd.read_csv(run / "history.csv")
    (row,) = history[history["eval_id"] == origin["eval_id"]].to_dict("records")
    assert row["feasible"] in (True, "True")
    kind = "mpc" if "mpc" in doc else "rslqr"
    searched = {c[len("param."):]: v for c, v in row.items() if c.startswith("param.")}
    assert searched and all(doc[kind][name] == pytest.approx(value, rel=1e-12) for name, value in searched.items())
    for name, value in origin.get("objectives", {}).items():
        assert row[f"obj.{name}"] == pytest.approx(value, rel=1e-12)
