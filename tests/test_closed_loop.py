"""Closed-loop flights on the short scenario: both controllers fly it, within the constraints, and the runner's
logs, metrics and abort handling are consistent with the physics and the scenario."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from guamtune.control.specs import load_controller
from guamtune.scenario.scenario import load_scenario
from guamtune.flight.closed_loop import fly

REPO = Path(__file__).resolve().parents[1]
SHORT = REPO / "configs" / "scenarios" / "hover_to_60.yaml"


@pytest.fixture(scope="module")
def short():
    return load_scenario(SHORT)


@pytest.mark.parametrize("controller", ["rslqr", "mpc"])
def test_controllers_fly_the_short_scenario(polynomial_vehicle, lpv, short, controller):
    flight = fly(short, load_controller(controller), polynomial_vehicle, lpv)
    m = flight.metrics
    assert m["completed"] and not m["diverged"], m["stop_reason"]
    assert m["constraints_satisfied"]
    assert m["max_abs_roll_deg"] <= 30.0 and m["max_abs_pitch_deg"] <= 30.0
    assert m["max_path_deviation_ft"] < 50.0
    # the controller's stats(): the MPC's solver statistics, none for the RSLQR
    assert (m.get("solver_solves") == round(short.duration_s / 0.05)) == (controller == "mpc")
    assert any(k.startswith("solver_") for k in m) == (controller == "mpc")
    # the log ends where the scenario does and the reference was followed to its end point
    assert flight.log.time_s[-1] == pytest.approx(short.duration_s)
    end_ref = short.trajectory.evaluate(short.duration_s).position_ned_ft
    assert np.linalg.norm(flight.log.position_ned_ft[-1] - end_ref) < 50.0
    # effectors stayed inside their limits
    eff = flight.log.effectors
    assert np.all(eff[:, :8] <= 1600 * 2 * math.pi / 60 + 1e-9) and np.all(eff[:, 8] <= 2000 * 2 * math.pi / 60 + 1e-9)
    assert np.all(np.abs(eff[:, 9:]) <= math.radians(30) + 1e-9)


def test_rotor_fault_is_applied_and_flown(blended_vehicle, lpv, tmp_path):
    """N7 at 50% from the start: the logged N7 turns at half its command, and the MPC still tracks (at hover N7
    then turns below NASA's 550 RPM floor: the slow-rotor blending flies it)."""
    text = SHORT.read_text().replace("faults: []", "faults:\n  - {effector: N7, kind: scale, factor: 0.5, start_time_s: 0.0}")
    assert "N7" in text
    path = tmp_path / "short_n7.yaml"
    path.write_text(text)
    sc = load_scenario(path)
    flight = fly(sc, load_controller("mpc"), blended_vehicle, lpv)
    log = flight.log
    # row i holds the output after the step that applied command row i-1 (ideal propulsors)
    np.testing.assert_allclose(log.effectors[1:, 6], 0.5 * log.commands[:-1, 6], rtol=1e-12)
    m = flight.metrics
    assert m["completed"] and m["max_path_deviation_ft"] < 60.0
    # the MPC holds N7's command at its limit (its output, at half of it, never is): the commands saturate
    assert m["command_saturation_time_fraction"] > 0.0 and m["most_saturated_command"] == "N7"
    assert m["most_saturated_command_fraction"] > 0.0 and m["output_saturation_time_fraction"] == 0.0
    # every metric of a real flight (the runner's additions and the MPC's statistics too) has a label
    from guamtune.metrics import METRIC_LABELS

    assert not set(m) - set(METRIC_LABELS)


def test_abort_limit_stops_the_flight_with_its_reason(polynomial_vehicle, lpv, tmp_path):
    text = SHORT.read_text()
    import re

    text = re.sub(r"max_path_deviation_ft: *[0-9.]+", "max_path_deviation_ft: 0.01", text)
    path = tmp_path / "tight.yaml"
    path.write_text(text)
    flight = fly(load_scenario(path), load_controller("rslqr"), polynomial_vehicle, lpv)
    assert not flight.metrics["completed"] and flight.metrics["diverged"]
    assert "path deviation" in flight.metrics["stop_reason"]
    assert flight.log.time_s[-1] < load_scenario(path).duration_s


def test_evaluate_cli_writes_metrics_histories_and_figures(tmp_path, guam_data_dir):
    out = tmp_path / "ev"
    cmd = [sys.executable, "-m", "guamtune.cli.main", "evaluate", "mpc", "--scenario", str(SHORT), "--baseline", "rslqr",
           "--out", str(out), "--aero", "polynomial", "--guam-data", str(guam_data_dir)]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    data = json.loads((out / "metrics.json").read_text())
    per = data["scenarios"]["hover_to_60"]
    assert set(per) == {"mpc", "rslqr"} and data["aero"] == "polynomial"
    assert per["rslqr"]["completed"] and per["mpc"]["completed"]
    for name in ("trajectory_3d", "path_deviation", "velocities", "attitude", "surfaces_pusher", "rotors_front",
                 "rotors_rear"):
        assert (out / "hover_to_60" / f"{name}.png").stat().st_size > 10_000
    hist = (out / "hover_to_60" / "history_mpc.csv").read_text().splitlines()
    assert len(hist) > 100 and "ref_north_ft" in hist[0]
    for label in ("max path deviation (ft)", "RMS velocity error (ft/s)", "max |roll| (deg)", "RMS jerk (g/s)",
                  "time with a command at its limit (fraction)"):  # units survive rich's markup
        assert label in proc.stdout, label
    # an existing results directory is not overwritten
    again = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO, timeout=600)
    assert again.returncode == 2 and "overwrite" in again.stderr and "Traceback" not in again.stderr


def test_flight_setup_loads_each_vehicle_and_lpv_model_once(guam_data_dir, polynomial_vehicle, lpv, short, tmp_path):
    """One vehicle per (aero, data, rotor spin), one LPV model per vehicle; its flights are ``fly``'s."""
    from guamtune.flight import FlightSetup

    text = SHORT.read_text().replace("name: hover_to_60", "name: twin")
    assert "name: twin" in text
    (tmp_path / "twin.yaml").write_text(text)
    spun = text.replace("name: twin", "name: spun").replace("propulsor_model: ideal",
                                                             "propulsor_model: ideal\n  rotor_spin: torque_consistent")
    (tmp_path / "spun.yaml").write_text(spun)
    scenarios = [short, load_scenario(tmp_path / "twin.yaml"), load_scenario(tmp_path / "spun.yaml")]
    assert scenarios[2].vehicle.rotor_spin == "torque_consistent"
    loaded, lpv_for = [], []
    setup = FlightSetup.load(scenarios, [("polynomial", guam_data_dir)] * 3,
                             load_lpv=lambda vehicle: lpv_for.append(vehicle.fingerprint) or lpv,
                             on_vehicle=lambda requested, vehicle: loaded.append((requested, vehicle.fingerprint)))
    guam, torque = polynomial_vehicle.fingerprint, polynomial_vehicle.fingerprint + ":torque_consistent"
    assert loaded == [("polynomial", guam), ("polynomial", torque)] and lpv_for == [guam, torque]
    assert setup.vehicles["hover_to_60"] is setup.vehicles["twin"] is not setup.vehicles["spun"]
    assert set(setup.scenarios) == set(setup.lpv_models) == {"hover_to_60", "twin", "spun"}
    spec = load_controller("rslqr")
    timing = {"wall_time_s", "flight_wall_time_s", "realtime_factor"}
    flown = {k: v for k, v in setup.fly(spec, "twin").metrics.items() if k not in timing}
    direct = {k: v for k, v in fly(short, spec, polynomial_vehicle, lpv).metrics.items() if k not in timing}
    assert flown == direct and flown["completed"]
    with pytest.raises(ValueError, match="scenario names must differ"):
        FlightSetup.load([short, short], load_lpv=lambda vehicle: lpv)


def test_flight_setup_trims_each_scenario_once_and_flies_as_fly_does(polynomial_vehicle, lpv, short, monkeypatch):
    """The kept trim (``FlightSetup.trims``) is the one ``fly`` computes: a second controller flying from it gives
    exactly ``fly``'s metrics, the trim ran once, and flights leave the kept trim as it was."""
    import dataclasses

    from guamtune.flight import FlightSetup, closed_loop

    windy = dataclasses.replace(short, wind=dataclasses.replace(short.wind, steady_ned_ft_s=(3.0, -4.0, 0.0)))
    assert windy.wind.field.ned_at(0.0)[0][1] == -4.0  # the trim is through the air: the wind at t = 0 matters
    setup = FlightSetup.load([windy], load_lpv=lambda vehicle: lpv)
    calls = []
    original = closed_loop.trim
    monkeypatch.setattr(closed_loop, "trim", lambda *a, **k: calls.append(a[1:4]) or original(*a, **k))
    def timing(k):  # wall and solver times
        return k in ("wall_time_s", "flight_wall_time_s", "realtime_factor") or (k.startswith("solver_")
                                                                                   and k.endswith("_ms"))

    first = setup.fly(load_controller("rslqr"), windy.name).metrics
    kept = setup.trims[windy.name]
    effectors = kept.effectors.copy()
    second = {k: v for k, v in setup.fly(load_controller("mpc"), windy.name).metrics.items() if not timing(k)}
    assert len(calls) == 1 and first["completed"]
    assert np.array_equal(kept.effectors, effectors)
    direct = {k: v for k, v in fly(windy, load_controller("mpc"), setup.vehicles[windy.name], lpv).metrics.items()
              if not timing(k)}
    assert len(calls) == 2  # fly without a trim given trims
    assert second == direct and second["completed"]
