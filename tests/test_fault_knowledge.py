"""What a controller knows of faults (``fault_knowledge``): the RSLQR told nothing against the measured one, what the
flight layer tells each kind, ``estimated`` read (its estimator: tests/test_estimator.py), and ``guamtune
evaluate``'s comparison of several controllers recording each one's knowledge."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from guamtune.control.knowledge import EffectivenessEstimator
from guamtune.control.mpc import EffectorFaultModel
from guamtune.control.specs import load_controller, with_fault_knowledge
from guamtune.errors import GuamtuneInputError
from guamtune.flight.closed_loop import SampledReference, build_controller, fly
from guamtune.plotting.flight_plots import flight_colors
from guamtune.scenario.scenario import load_scenario
from guamtune.simulation.effectors import Fault

GUAMTUNE = Path(sys.executable).with_name("guamtune")
HOVER = Path(__file__).resolve().parents[1] / "configs" / "scenarios" / "hover_to_60.yaml"
N7 = 6  # in the 13-command order
N7_HALF = Fault("N7", "scale", start_time_s=2.0, factor=0.5)


@pytest.fixture(scope="module")
def hover():
    """hover_to_60's first 20 s: hover, then the start of the acceleration."""
    return dataclasses.replace(load_scenario(HOVER), duration_s=20.0)


def test_the_shipped_rslqrs_say_their_knowledge():
    assert load_controller("rslqr").config.fault_knowledge == "measured"
    assert load_controller("rslqr_paper").config.fault_knowledge == "none"
    assert load_controller("rslqr_paper").config == dataclasses.replace(load_controller("rslqr").config,
                                                                        fault_knowledge="none")


def test_rslqr_told_nothing_flies_a_nominal_flight_as_the_measured_one_and_a_faulted_one_worse(
        blended_vehicle, lpv, hover):
    measured, none = load_controller("rslqr"), load_controller("rslqr_paper")
    a, b = (fly(hover, spec, blended_vehicle, lpv) for spec in (measured, none))
    np.testing.assert_array_equal(a.log.commands, b.log.commands)  # nominal: no rotor is seen below its command
    faulted = dataclasses.replace(hover, faults=(N7_HALF,))
    a, b = (fly(faulted, spec, blended_vehicle, lpv) for spec in (measured, none))
    assert (a.metrics["fault_knowledge"], b.metrics["fault_knowledge"]) == ("measured", "none")
    after = a.log.time_s > 5.0
    # measured: N7 is commanded about twice what the one told nothing asks of it, and so turns as fast as N8 does
    # (its mirror image on the other side); told nothing, it turns at about half the speed of N8
    speed_ratio = lambda f: np.median(f.log.effectors[after, 6] / f.log.effectors[after, 7])  # N7 / N8
    assert speed_ratio(a) > 0.8
    assert speed_ratio(b) < 0.65
    assert a.metrics["max_path_deviation_ft"] < b.metrics["max_path_deviation_ft"]


def test_a_faulted_rotors_shortfall_is_made_up_by_the_others():
    """N7 (index 6) delivers a quarter of its command: asked for 900 RPM-like speed it can give at most a quarter of
    the ceiling; the others take the rest so that B's w, q, p, r effect is the law's; a stopped rotor (bounds 0, 0)
    takes no share; at full effectiveness nothing changes."""
    from guamtune.control.rslqr import LIFT_ROWS, redistribute_rotor_shortfall

    rng = np.random.default_rng(3)
    B = rng.normal(size=(8, 13))
    lo, hi = np.r_[np.full(8, 57.6), 0.0, -0.5, -0.5, -0.5, -0.5], np.r_[np.full(8, 167.6), 209.4, 0.0, 0.5, 0.5, 0.5]
    u = np.r_[np.full(8, 95.0), 10.0, -0.1, 0.0, 0.01, 0.0]
    e = np.ones(9)
    np.testing.assert_array_equal(redistribute_rotor_shortfall(u, lo, hi, e, B), u)
    e[N7] = 0.25
    out = redistribute_rotor_shortfall(u, lo, hi, e, B)
    assert out[N7] == pytest.approx(0.25 * 167.6)
    np.testing.assert_allclose(B[LIFT_ROWS, :8] @ out[:8], B[LIFT_ROWS, :8] @ u[:8], rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(out[8:], u[8:])  # pusher and surfaces untouched
    lo[0] = hi[0] = 0.0  # N1 stopped
    u[0] = 0.0
    out = redistribute_rotor_shortfall(u, lo, hi, e, B)
    assert out[0] == 0.0
    np.testing.assert_allclose(B[LIFT_ROWS, :8] @ out[:8], B[LIFT_ROWS, :8] @ u[:8], rtol=1e-12, atol=1e-9)


def test_rslqr_flies_n7_out_with_its_shortfall_redistributed(blended_vehicle, lpv):
    """N7 at 0% from the start of hover_to_60 (hover, then 60 ft/s on a climbing turn): asking N7 for more cannot
    help; made up by the other rotors, the path stays within 2 ft (4 ft when the lost moments were made up only by
    the pitch and roll errors they cause, a nose-down offset that idles the pusher)."""
    out = dataclasses.replace(load_scenario(HOVER), faults=(Fault("N7", "scale", start_time_s=0.0, factor=0.0),))
    m = fly(out, load_controller("rslqr"), blended_vehicle, lpv).metrics
    assert m["completed"] and m["constraints_satisfied"], m["stop_reason"]
    assert m["max_path_deviation_ft"] < 2.0


@pytest.mark.parametrize("kind", ["rslqr", "mpc_tuned"])
def test_only_declared_knowledge_is_given_the_scenarios_faults(lpv, hover, kind):
    scenario = dataclasses.replace(hover, faults=(N7_HALF, Fault("rudder", "limits", rate_limit=0.003)))
    reference = SampledReference(scenario.trajectory, 0.05, scenario.duration_s)
    told = {mode: build_controller(with_fault_knowledge(load_controller(kind), mode), lpv, reference, scenario).faults
            for mode in ("none", "measured", "declared")}
    assert told == {"none": (), "measured": (), "declared": (EffectorFaultModel(index=N7, scale=0.5, start_time_s=2.0),)}


def test_the_override_renames_and_refuses_what_is_not_a_mode():
    spec = with_fault_knowledge(load_controller("mpc_tuned"), "declared")
    assert (spec.name, spec.config.fault_knowledge) == ("mpc_tuned_declared", "declared")
    assert with_fault_knowledge(spec, "estimated").config.fault_knowledge == "estimated"
    with pytest.raises(GuamtuneInputError,
                       match="--fault-knowledge: must be one of none, measured, estimated, declared, got 'oracle'"):
        with_fault_knowledge(spec, "oracle")


def test_estimated_is_read_from_a_file_and_each_kind_builds_its_estimator(tmp_path, lpv, hover):
    reference = SampledReference(hover.trajectory, 0.05, hover.duration_s)
    for kind in ("rslqr", "mpc"):
        path = tmp_path / f"{kind}_estimated.yaml"
        path.write_text(f"{kind}:\n  sample_time_s: 0.05\n  fault_knowledge: estimated\n")
        spec = load_controller(path)
        assert spec.config.fault_knowledge == "estimated"
        controller = build_controller(spec, lpv, reference, hover)
        assert isinstance(controller.monitor, EffectivenessEstimator) and controller.faults == ()
        path.write_text(f"{kind}:\n  sample_time_s: 0.05\n  fault_knowledge: oracle\n")
        with pytest.raises(GuamtuneInputError) as err:
            load_controller(path)
        assert str(path) in str(err.value) and "fault_knowledge" in str(err.value) and "estimated" in str(err.value)


def test_every_kind_lists_the_parameter():
    res = subprocess.run([str(GUAMTUNE), "controllers"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    rows = [line for line in res.stdout.splitlines() if "fault_knowledge" in line]
    assert len(rows) == 2 and all("none | measured | estimated | declared" in row and "measured" in row for row in rows)


def _short_faulted(tmp_path: Path, name: str) -> Path:
    """hover_to_60's first 3 s, N7 at half its speed from 1 s."""
    path = tmp_path / f"{name}.yaml"
    path.write_text(HOVER.read_text().replace("name: hover_to_60", f"name: {name}").replace(
        "faults: []", "faults: [{effector: N7, kind: scale, factor: 0.5, start_time_s: 1.0}]\nduration_s: 3.0").replace(
        "propulsor_model: ideal", "propulsor_model: ideal\n  slow_rotor_blending: true"))
    return path


def _evaluate(*args: str) -> subprocess.CompletedProcess:
    # 600 s: on a fresh cache the first call builds the blended vehicle's LPV model (700 trims, 3 min on a busy machine)
    return subprocess.run([str(GUAMTUNE), "evaluate", *args], capture_output=True, text=True, timeout=600)


def test_evaluate_compares_several_controllers_in_one_table(tmp_path):
    scenarios = [_short_faulted(tmp_path, "short_a"), _short_faulted(tmp_path, "short_b")]
    out = tmp_path / "out"
    res = _evaluate("rslqr", "--baseline", "rslqr_paper", "--baseline", "mpc_tuned", "--scenario", str(scenarios[0]),
                    "--scenario", str(scenarios[1]), "--out", str(out), "--no-figures")
    assert res.returncode == 0, res.stderr
    table = pd.read_csv(out / "comparison.csv")
    assert list(zip(table["controller"], table["scenario"], table["fault knowledge"])) == [
        ("rslqr", "short_a", "measured"), ("rslqr", "short_b", "measured"),
        ("rslqr_paper", "short_a", "none"), ("rslqr_paper", "short_b", "none"),
        ("mpc_tuned", "short_a", "measured"), ("mpc_tuned", "short_b", "measured")]
    assert list(table.columns[2:]) == ["max path deviation [ft]", "RMS jerk [g/s]", "completed", "attitude violations",
                                       "command limit violation [s]", "fault knowledge", "stop reason"]
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["controllers"] == ["rslqr", "rslqr_paper", "mpc_tuned"]
    for _, row in table.iterrows():
        m = metrics["scenarios"][row["scenario"]][row["controller"]]
        assert m["fault_knowledge"] == row["fault knowledge"]
        assert m["max_path_deviation_ft"] == pytest.approx(row["max path deviation [ft]"], rel=1e-12)
    md = (out / "comparison.md").read_text().splitlines()
    assert md[0].startswith("| controller | scenario | max path deviation [ft] |") and len(md) == 2 + len(table)
    assert md[4].startswith("| rslqr_paper | short_a | ") and "| none | completed |" in md[4]


def test_evaluate_flies_each_controller_with_each_knowledge_asked_and_overlays_them(tmp_path):
    out = tmp_path / "out"
    res = _evaluate("rslqr", "--fault-knowledge", "none", "--fault-knowledge", "declared", "--scenario",
                    str(_short_faulted(tmp_path, "short")), "--out", str(out))
    assert res.returncode == 0, res.stderr
    table = pd.read_csv(out / "comparison.csv")
    assert list(zip(table["controller"], table["fault knowledge"])) == [("rslqr_none", "none"),
                                                                         ("rslqr_declared", "declared")]
    # declared: N7's command divided by the declared 0.5 from the fault's start (within its limit), so it turns
    # nearly as fast as N8 (its mirror image); told nothing, at about 60 % of N8's speed
    speed_ratio = {}
    for name in ("rslqr_none", "rslqr_declared"):
        h = pd.read_csv(out / "short" / f"history_{name}.csv")
        speed_ratio[name] = (h["actual_N7_rad_s"] / h["actual_N8_rad_s"])[h["time_s"] > 1.5]
    assert speed_ratio["rslqr_declared"].min() > 0.75
    assert speed_ratio["rslqr_none"].max() < 0.65
    assert (out / "short" / "trajectory_3d.png").is_file() and (out / "short" / "rotors_front.png").is_file()


def test_the_comparison_has_the_estimators_columns_when_a_controller_estimated(tmp_path):
    out = tmp_path / "out"
    res = _evaluate("rslqr", "--fault-knowledge", "measured", "--fault-knowledge", "estimated", "--scenario",
                    str(_short_faulted(tmp_path, "short")), "--out", str(out), "--no-figures")
    assert res.returncode == 0, res.stderr
    table = pd.read_csv(out / "comparison.csv")
    assert list(table.columns[-3:]) == ["estimator isolated rotor", "estimator detection delay [s]",
                                        "estimator final error"]
    measured, estimated = (table[table["controller"] == f"rslqr_{m}"].iloc[0] for m in ("measured", "estimated"))
    assert measured[table.columns[-3:]].isna().all()  # no estimator flew there
    m = json.loads((out / "metrics.json").read_text())["scenarios"]["short"]["rslqr_estimated"]
    assert estimated["estimator detection delay [s]"] == pytest.approx(m["estimator_detection_delay_s"], rel=1e-12)
    assert estimated["estimator final error"] == pytest.approx(m["estimator_final_error"], rel=1e-12)
    assert 0.0 < m["estimator_final_error"] < 1.0


def test_evaluate_refuses_a_controller_twice(tmp_path):
    res = _evaluate("rslqr", "--baseline", "rslqr", "--scenario", str(HOVER), "--out", str(tmp_path / "out"))
    assert res.returncode == 2 and "the controller name(s) rslqr are given more than once" in res.stderr


def test_figures_tell_any_number_of_controllers_apart():
    assert flight_colors(4) == ["tab:blue", "tab:red", "tab:green", "tab:purple"]  # as before, for two to four
    colors = flight_colors(16)
    assert len({str(c) for c in colors}) == 16


def test_figure_titles_say_what_each_controller_knew():
    from types import SimpleNamespace

    from guamtune.plotting.flight_plots import knowledge_text

    flight = lambda name, mode: SimpleNamespace(controller=name, metrics={"fault_knowledge": mode})
    assert knowledge_text([flight("rslqr", "measured"), flight("mpc_tuned", "measured")]) == \
        "fault knowledge: measured"
    assert knowledge_text([flight("rslqr_paper", "none"), flight("mpc_tuned_none", "none"),
                           flight("mpc_tuned_declared", "declared")]) == \
        "fault knowledge: none: rslqr_paper, mpc_tuned; declared: mpc_tuned"


@pytest.mark.parametrize("kind, factor", [("effectiveness", 0.25), ("effectiveness", 0.5), ("scale", 0.5)])
def test_a_declared_rotor_fault_is_modelled_as_the_speed_gain_of_its_force_fraction(kind, factor):
    """Declared knowledge models a rotor fault as the speed gain that gives its force fraction (force goes as speed
    squared), as the estimator's estimate is consumed: an effectiveness of 0.25 is half the speed, not a quarter."""
    from guamtune.control.knowledge import true_force_fraction

    fault = Fault("N7", kind, start_time_s=1.0, factor=factor)
    model = EffectorFaultModel.of(fault)
    assert model.index == N7 and not model.stuck
    assert model.scale**2 == pytest.approx(true_force_fraction([fault])[N7], rel=1e-12)


def test_declared_dead_rotor_is_compensated_as_the_sensors_would_show_it():
    """N3 at 0% from t = 0 (slow-rotor blending): declared knowledge takes the dead rotor at the monitor's floor, as
    measured does from the sensors, instead of ignoring a factor of 0 (which flew as told nothing)."""
    scenario = load_scenario(Path(__file__).resolve().parents[1] / "configs" / "scenarios" / "all_regime_n3_0.yaml")
    from guamtune.flight.setup import FlightSetup

    setup = FlightSetup.load([scenario])
    rslqr = load_controller("rslqr")
    dev = {mode: setup.fly(with_fault_knowledge(rslqr, mode), scenario.name).metrics for mode in
           ("none", "declared")}
    assert dev["declared"]["completed"]
    assert dev["declared"]["max_path_deviation_ft"] < 0.8 * dev["none"]["max_path_deviation_ft"]
