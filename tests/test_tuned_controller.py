"""The shipped tuned MPC (configs/controllers/mpc_tuned.yaml, chosen from a search of
configs/bounds/mpc_extended.yaml) flown against the RSLQR on the all-regime flight, nominal and with N7 at 50%."""

from __future__ import annotations

from pathlib import Path

import pytest

from guamtune.control.specs import load_controller
from guamtune.scenario.scenario import load_scenario
from guamtune.flight.closed_loop import fly

REPO = Path(__file__).resolve().parents[1]
TUNED = REPO / "configs" / "controllers" / "mpc_tuned.yaml"


@pytest.mark.parametrize("name", ["all_regime", "all_regime_n7_50"])
def test_tuned_mpc_tracks_within_three_quarters_of_the_rslqr(polynomial_vehicle, lpv, name):
    scenario = load_scenario(REPO / "configs" / "scenarios" / f"{name}.yaml")
    rslqr = fly(scenario, load_controller("rslqr"), polynomial_vehicle, lpv).metrics
    tuned = fly(scenario, load_controller(TUNED), polynomial_vehicle, lpv).metrics
    assert rslqr["completed"] and tuned["completed"], (rslqr["stop_reason"], tuned["stop_reason"])
    assert tuned["constraints_satisfied"]
    assert tuned["max_path_deviation_ft"] <= 0.75 * rslqr["max_path_deviation_ft"], (
        tuned["max_path_deviation_ft"], rslqr["max_path_deviation_ft"])
