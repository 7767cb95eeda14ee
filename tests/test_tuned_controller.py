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
def test_tuned_mpc_tracks_within_three_quarters_of_the_rslqr(guam_db, polynomial_vehicle, lpv, name):
    from guamtune.vehicle.polynomial import PolynomialVehicle

    scenario = load_scenario(REPO / "configs" / "scenarios" / f"{name}.yaml")
    # N7 at 50% needs the slow-rotor blending for the RSLQR (the scenario says so); the LPV model is the same
    vehicle = (PolynomialVehicle(guam_db, slow_rotor_blending=True) if scenario.vehicle.slow_rotor_blending
               else polynomial_vehicle)
    assert scenario.vehicle.slow_rotor_blending == (name == "all_regime_n7_50")
    rslqr = fly(scenario, load_controller("rslqr"), vehicle, lpv).metrics
    tuned = fly(scenario, load_controller(TUNED), vehicle, lpv).metrics
    assert rslqr["completed"] and tuned["completed"], (rslqr["stop_reason"], tuned["stop_reason"])
    assert tuned["constraints_satisfied"]
    assert tuned["max_path_deviation_ft"] <= 0.75 * rslqr["max_path_deviation_ft"], (
        tuned["max_path_deviation_ft"], rslqr["max_path_deviation_ft"])
