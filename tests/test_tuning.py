"""The tuning engine with the analytic evaluator: bounds files, decoding, determinism, failures, outputs, CLI."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from guamtune.errors import GuamtuneInputError
from guamtune.plotting.pareto import plot_pareto, plot_run
from guamtune.tuning import (
    FAIL_F,
    METRIC_NAMES,
    IntegerRepair,
    RunOptions,
    RunSpec,
    TuningCallback,
    TuningError,
    history_frame,
    load_bounds,
    optimize,
)
from tuning_fakes import BOUNDS, HOVER, AnalyticEvaluator, write_bounds

ROOT = Path(__file__).resolve().parents[1]
GUAMTUNE = Path(sys.executable).with_name("guamtune")
FRONT_COLUMNS = ["eval_id", "param_hash", "obj.tracking", "obj.effort"]


def run(tmp_path: Path, name: str = "run", bounds_text: str = BOUNDS, **kw):
    bounds = load_bounds(write_bounds(tmp_path, bounds_text))
    evaluator_kw = {k: kw.pop(k) for k in ("raise_above", "diverge_above", "crash_above", "crash_once", "sleep_s")
                    if k in kw}
    options = RunOptions(tmp_path / name, **kw)
    return bounds, optimize(bounds, AnalyticEvaluator.for_bounds(bounds, **evaluator_kw), options)


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "COLUMNS": "250"}
    return subprocess.run([str(GUAMTUNE), *args], capture_output=True, text=True, env=env, timeout=120)


# ------------------------------------------------------------------------------------------------ bounds files


def test_shipped_bounds_files_load():
    paper = load_bounds(ROOT / "configs" / "bounds" / "mpc_paper.yaml")
    assert [v.name for v in paper.variables] == ["w_u", "w_w", "w_q", "w_theta", "w_v", "w_p", "w_r", "w_phi",
                                                 "k_a", "k_ra", "k_r", "k_rr", "kx", "kp"]
    defaults = {"w_u": 10, "w_w": 5, "w_q": 0.1, "w_theta": 5, "w_v": 1, "w_p": 10, "w_r": 50, "w_phi": 0.001,
                "k_a": 0.5, "k_ra": 10, "k_r": 0.5, "k_rr": 1, "kx": 0.1, "kp": 0.1}
    for v in paper.variables:
        assert v.lower < defaults[v.name] < v.upper
        assert v.scale == ("linear" if v.name in ("kx", "kp") else "log")
    assert paper.scenario_names == ("all_regime", "all_regime_n7_50")
    assert (paper.population, paper.generations) == (40, 25)
    assert {o.scenario for o in paper.objectives} == {"all_regime", "all_regime_n7_50"}
    assert len(paper.objectives) == 5 and paper.constraint_labels[-1] == "no_divergence"
    quick = load_bounds(ROOT / "configs" / "bounds" / "quick.yaml")
    assert quick.scenario_names == ("hover_to_60",) and len(quick.objectives) == 2
    assert 2 <= len(quick.variables) <= 3 and quick.population * quick.generations <= 200


def test_shipped_rslqr_bounds_are_the_mpc_search_over_the_rslqr_from_the_shipped_rslqr():
    from guamtune.control.specs import load_controller
    from guamtune.control.registry import CONTROLLER_KINDS

    rslqr, mpc = (load_bounds(ROOT / "configs" / "bounds" / f"{n}.yaml") for n in ("rslqr", "mpc_extended"))
    assert (rslqr.controller, mpc.controller) == ("rslqr", "mpc")
    same = ("scenario_names", "objectives", "constraint_labels", "population", "generations", "seed",
            "hypervolume_reference")
    assert [getattr(rslqr, k) for k in same] == [getattr(mpc, k) for k in same]
    assert [c.metric for c in rslqr.constraints] == [c.metric for c in mpc.constraints]
    names = [v.name for v in rslqr.variables]
    assert {"kx", "kp", "ki", "w_theta", "wi_vx", "r_pusher"} <= set(names) and "r_lift" in rslqr.fixed
    # the first generation's seed is the shipped controller, exactly
    (seed,) = rslqr.initial
    candidate = CONTROLLER_KINDS["rslqr"].config_from_mapping({**rslqr.fixed, **dict(zip(names, seed))}, "seed")
    assert candidate == load_controller(ROOT / "configs" / "controllers" / "rslqr.yaml").config


#: A shipped bounds file of each controller kind: its variables and initial candidates are flown by
#: test_every_controller_kind_is_optimised_with_real_flights.
SHIPPED_BOUNDS_OF_KIND = {"rslqr": "rslqr.yaml", "mpc": "mpc_extended.yaml"}


@pytest.mark.parametrize("kind", sorted(SHIPPED_BOUNDS_OF_KIND))
def test_every_controller_kind_is_optimised_with_real_flights(tmp_path, kind, guam_data_dir):
    from guamtune.control.registry import CONTROLLER_KINDS
    from guamtune.control.specs import load_controller

    assert set(SHIPPED_BOUNDS_OF_KIND) == set(CONTROLLER_KINDS)  # a new kind needs a shipped search
    short = tmp_path / "short.yaml"  # hover_to_60's first 2 s
    short.write_text(HOVER.read_text().replace("name: hover_to_60", "name: short") + "duration_s: 2.0\n")
    doc = yaml.safe_load((ROOT / "configs" / "bounds" / SHIPPED_BOUNDS_OF_KIND[kind]).read_text())
    doc["scenarios"] = [str(short)]
    for o in doc["objectives"]:
        o["scenario"] = "short"
    doc.update(population=3, generations=1)
    bounds = tmp_path / "tiny.yaml"
    bounds.write_text(yaml.safe_dump(doc))
    out = tmp_path / "run"
    res = subprocess.run([str(Path(sys.executable).with_name("guamtune")), "optimize", "--bounds", str(bounds),
                          "--out", str(out)], capture_output=True, text=True, timeout=600,
                         env={**os.environ, "GUAMTUNE_GUAM_DATA": str(guam_data_dir)})
    assert res.returncode == 0, res.stderr
    spec = RunSpec.load(out)
    h = history_frame(out, spec)
    assert spec.controller == kind and len(h) == 3 and set(h["aero"]) == {"polynomial"}
    first = h[h["index"] == 0].iloc[0]  # the shipped seed, flown: a real flight's metrics
    assert first["status"] == "ok" and first["feasible"]
    assert 0.0 < first["obj.tracking"] * 55.0 < 5.0  # ft of path deviation in 2 s of hover
    knee = load_controller(out / "controllers" / "knee.yaml")
    assert knee.kind == kind
    assert (out / "controllers" / "knee.yaml").read_text().startswith(f"# {kind.upper()} parameters chosen by")


@pytest.fixture
def small(tmp_path):
    return load_bounds(write_bounds(tmp_path))


def test_decode_encode_and_integer_repair(small):
    w_u, kx, hp = small.variables
    assert w_u.search_bounds == (0.0, 2.0) and kx.search_bounds == (0.02, 0.5)
    params = small.decode([1.0, 0.3, 41.6])
    assert params == {"hc": 10, "solver": "daqp", "w_u": pytest.approx(10.0), "kx": 0.3, "hp": 42}
    assert isinstance(params["hp"], int)
    assert small.decode([2.0 + 1e-12, 0.6, 100.0])["w_u"] == 100.0  # clipped to the bounds
    X = IntegerRepair(small)._do(None, np.array([[0.5, 0.1, 33.4], [1.5, 0.2, 33.6]]))
    assert X[:, 2].tolist() == [33.0, 34.0] and X[:, 0].tolist() == [0.5, 1.5]


def _replace(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new, 1)


BAD_BOUNDS = [
    ("unknown top key", lambda t: t + "colour: red\n", "key 'colour': unknown key"),
    ("unknown variable key", lambda t: _replace(t, "scale: log}", "scale: log, step: 2}"), "key 'variables.w_u.step'"),
    ("wrong type", lambda t: _replace(t, "upper: 100.0", "upper: lots"), "key 'variables.w_u.upper': must be a number"),
    ("lower above upper", lambda t: _replace(t, "{lower: 0.02, upper: 0.5}", "{lower: 0.6, upper: 0.5}"),
     "key 'variables.kx.upper': must be above lower"),
    ("log of non-positive", lambda t: _replace(t, "lower: 1.0, upper: 100.0, scale: log", "lower: 0.0, upper: 1.0, scale: log"),
     "key 'variables.w_u.lower': must be above 0 on a log scale"),
    ("non-whole integer bound", lambda t: _replace(t, "lower: 20,", "lower: 20.5,"), "key 'variables.hp.lower'"),
    ("bad scale", lambda t: _replace(t, "scale: log", "scale: exp"), "key 'variables.w_u.scale': must be one of"),
    ("integer not boolean", lambda t: _replace(t, "integer: true", "integer: 1"), "key 'variables.hp.integer'"),
    ("population out of range", lambda t: _replace(t, "population: 8", "population: 0"), "key 'population'"),
    ("generations not whole", lambda t: _replace(t, "generations: 4", "generations: 2.5"), "key 'generations'"),
    ("unknown metric", lambda t: _replace(t, "metric: control_effort_rms", "metric: happiness"),
     "key 'objectives[1].metric': unknown metric 'happiness'"),
    ("reference not positive", lambda t: _replace(t, "reference: 1.0", "reference: 0.0"), "key 'objectives[1].reference'"),
    ("duplicate objective", lambda t: _replace(t, "name: effort", "name: tracking"),
     "key 'objectives[1].name': 'tracking' is the name of another"),
    ("duplicate variable", lambda t: _replace(t, "  kx: {", "  w_u: {lower: 1.0, upper: 2.0}\n  kx: {"),
     "key 'variables.w_u' is given twice"),
    ("fixed and variable", lambda t: _replace(t, "hc: 10,", "hc: 10, kx: 0.1,"), "key 'fixed.kx': is also a variable"),
    ("unknown scenario", lambda t: _replace(t, "scenario: hover_to_60, reference: 1.0", "scenario: cruise, reference: 1.0"),
     "key 'objectives[1].scenario': no scenario named 'cruise'"),
    ("missing scenario file", lambda t: _replace(t, str(HOVER), "nowhere.yaml"), "key 'scenarios[0]': no such scenario file"),
    ("constraint without bound", lambda t: _replace(t, ", max: 0.0}", "}"), "key 'constraints[0].max': missing: a constraint needs max"),
    ("reserved constraint name", lambda t: _replace(t, "name: attitude", "name: no_divergence"),
     "key 'constraints[0].name': 'no_divergence' is the built-in constraint"),
    ("bad variable name", lambda t: _replace(t, "  kx: {", "  k-x: {"), "key 'variables.k-x': must be a name"),
    ("YAML syntax", lambda t: t + "objectives: [\n", "YAML syntax error"),
    ("initial outside bounds", lambda t: t + "initial:\n  - {w_u: 500.0, kx: 0.1, hp: 50}\n",
     "key 'initial[0].w_u': must be between 1 and 100, got 500"),
    ("initial missing a variable", lambda t: t + "initial:\n  - {w_u: 5.0, hp: 50}\n",
     "key 'initial[0].kx' is missing"),
    ("initial unknown key", lambda t: t + "initial:\n  - {w_u: 5.0, kx: 0.1, hp: 50, w_x: 1.0}\n",
     "key 'initial[0].w_x': unknown key (an initial candidate names the variables only)"),
    ("initial integer not whole", lambda t: t + "initial:\n  - {w_u: 5.0, kx: 0.1, hp: 50.5}\n",
     "key 'initial[0].hp': must be a whole number"),
    ("initial too many", lambda t: t + "initial:\n" + "  - {w_u: 5.0, kx: 0.1, hp: 50}\n" * 9,
     "key 'initial': gives 9 candidates, more than the population (8)"),
]


@pytest.mark.parametrize("case, edit, expected", BAD_BOUNDS, ids=[c[0] for c in BAD_BOUNDS])
def test_bad_bounds_files_name_file_and_key(tmp_path, case, edit, expected):
    path = write_bounds(tmp_path, edit(BOUNDS), "bad.yaml")
    with pytest.raises(GuamtuneInputError) as err:
        load_bounds(path)
    assert str(path) in str(err.value)
    assert expected in str(err.value)


def test_scenario_replace_and_add(tmp_path):
    other = tmp_path / "hover_copy.yaml"
    other.write_text(HOVER.read_text().replace("name: hover_to_60", "name: hover_copy"))
    path = write_bounds(tmp_path)
    added = load_bounds(path, add_scenarios=[other])
    assert added.scenario_names == ("hover_to_60", "hover_copy")
    assert added.constraint_labels == ("attitude@hover_to_60", "attitude@hover_copy", "no_divergence")
    with pytest.raises(GuamtuneInputError, match=r"objectives\[0\].scenario'.*--scenario replaced"):
        load_bounds(path, scenarios=[other])
    assert load_bounds(path, scenarios=[HOVER]).scenario_names == ("hover_to_60",)
    with pytest.raises(GuamtuneInputError, match="scenario name 'hover_to_60' is also"):
        load_bounds(path, add_scenarios=[HOVER])


def test_metric_names_are_those_of_compute_metrics():
    """Every numeric metric of ``compute_metrics`` may be used, and every accepted name is one it returns."""
    from guamtune.metrics import FlightLog, compute_metrics
    from guamtune.scenario import Profile, Ramps, profile_trajectory

    traj = profile_trajectory(Profile(20.0, Ramps(30.0), Ramps(0.0), Ramps(0.0)), np.zeros(3), 0.0, "line", {})
    t = np.arange(0.0, 20.0, 0.01)
    ref = traj.evaluate(t)
    n = len(t)
    log = FlightLog(time_s=t, position_ned_ft=ref.position_ned_ft, velocity_ned_ft_s=ref.velocity_ned_ft_s,
                    velocity_body_ft_s=ref.velocity_ned_ft_s, euler_rad=np.zeros((n, 3)), rates_rad_s=np.zeros((n, 3)),
                    commands=np.tile(np.r_[[100.0] * 8, [50.0], [-0.1, 0, 0, 0]], (n, 1)),
                    effectors=np.tile(np.r_[[100.0] * 8, [50.0], [0.0] * 5], (n, 1)))
    metrics = compute_metrics(log, traj)
    numeric = {k for k, v in metrics.items() if not isinstance(v, str) and not k.startswith("solver_")}
    assert numeric <= METRIC_NAMES
    assert METRIC_NAMES - numeric <= {"flight_wall_time_s", "trim_residual"}  # added by the closed-loop runner


def test_cli_bad_bounds_exit_2_without_traceback(tmp_path):
    path = write_bounds(tmp_path, _replace(BOUNDS, "upper: 100.0", "upper: -1.0"), "bad.yaml")
    res = run_cli("optimize", "--bounds", str(path), "--out", str(tmp_path / "out"))
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr + res.stdout
    assert f"{path}: key 'variables.w_u.upper'" in res.stderr
    res = run_cli("optimize", "--bounds", str(tmp_path / "none.yaml"), "--out", str(tmp_path / "out"))
    assert res.returncode == 2 and "no such bounds file" in res.stderr and "Traceback" not in res.stderr


# ------------------------------------------------------------------------------------------------ the engine


def test_same_seed_same_front_whatever_the_job_count(tmp_path):
    _, a = run(tmp_path, "a")
    _, b = run(tmp_path, "b")
    _, c = run(tmp_path, "c", jobs=2, sleep_s=0.002)
    assert len(a.front) >= 3
    pd.testing.assert_frame_equal(a.front[FRONT_COLUMNS], b.front[FRONT_COLUMNS])
    pd.testing.assert_frame_equal(a.front[FRONT_COLUMNS], c.front[FRONT_COLUMNS])
    _, d = run(tmp_path, "d", bounds_text=_replace(BOUNDS, "seed: 7", "seed: 8"))
    assert not a.front[FRONT_COLUMNS].equals(d.front[FRONT_COLUMNS])


def test_initial_candidates_are_flown_first_and_the_rest_is_unchanged(tmp_path):
    given = "initial:\n  - {w_u: 10.0, kx: 0.1, hp: 50}\n  - {w_u: 3.0, kx: 0.45, hp: 21}\n"
    bounds, _ = run(tmp_path, "seeded", bounds_text=BOUNDS + given)
    plain, _ = run(tmp_path, "plain")
    spec = RunSpec.from_bounds(bounds)
    h, p = history_frame(tmp_path / "seeded", spec), history_frame(tmp_path / "plain", spec)
    g0, p0 = h[h["generation"] == 0].set_index("index"), p[p["generation"] == 0].set_index("index")
    assert g0.loc[0, ["param.w_u", "param.kx", "param.hp"]].tolist() == pytest.approx([10.0, 0.1, 50])
    assert g0.loc[1, ["param.w_u", "param.kx", "param.hp"]].tolist() == pytest.approx([3.0, 0.45, 21])
    cols = ["param.w_u", "param.kx", "param.hp"]
    pd.testing.assert_frame_equal(g0.loc[2:, cols], p0.loc[2:, cols])  # the random candidates are the same
    assert not np.allclose(g0.loc[0, cols].to_numpy(float), p0.loc[0, cols].to_numpy(float))


def test_initial_controller_files_join_the_first_generation(tmp_path):
    from guamtune.tuning.bounds import with_initial_controllers

    bounds = load_bounds(write_bounds(tmp_path))
    good = tmp_path / "knee.yaml"
    good.write_text("name: knee\nmpc: {w_u: 20.0, kx: 0.3, hp: 40, hc: 10, w_r: 5.0}\n")
    seeded = with_initial_controllers(bounds, [good])
    assert seeded.initial == ((20.0, 0.3, 40.0),) and seeded.initial_files == (good,)
    assert seeded.fingerprint() != bounds.fingerprint()  # a resumed search must be given the same
    for text, key in (("mpc: {w_u: 200.0, kx: 0.3, hp: 40}", "key 'mpc.w_u': must be between 1 and 100"),
                      ("mpc: {w_u: 20.0, hp: 40}", "key 'mpc.kx' is missing"),
                      ("rslqr: {}", "key 'mpc' is missing")):
        bad = tmp_path / "bad_controller.yaml"
        bad.write_text(text + "\n")
        with pytest.raises(GuamtuneInputError, match=str(bad)) as err:
            with_initial_controllers(bounds, [bad])
        assert key in str(err.value)
    with pytest.raises(GuamtuneInputError, match="more than the population"):
        with_initial_controllers(bounds, [good] * 9)
    result = optimize(seeded, AnalyticEvaluator.for_bounds(seeded), RunOptions(tmp_path / "run"))
    h = history_frame(tmp_path / "run", RunSpec.from_bounds(seeded))
    first = h[(h["generation"] == 0) & (h["index"] == 0)].iloc[0]
    assert [first["param.w_u"], first["param.kx"], first["param.hp"]] == pytest.approx([20.0, 0.3, 40])
    assert (tmp_path / "run" / "inputs" / "initial" / "00_knee.yaml").is_file() and len(result.front)


def test_knee_is_nearest_the_ideal_point_in_the_objectives_units(tmp_path):
    from guamtune.tuning.results import choose

    spec = RunSpec.from_bounds(load_bounds(write_bounds(tmp_path)))
    # effort hardly varies along this front: spread-scaled, C (45 units of tracking for 0.0009 of effort) would
    # be the knee; in the objectives' own units it is A
    front = pd.DataFrame({"obj.tracking": [0.1, 90.0, 45.0], "obj.effort": [0.4245, 0.4233, 0.4236]})
    chosen = choose(front, spec)
    assert chosen == {"knee": 0, "best_tracking": 0, "best_effort": 1}


def test_searches_are_independent_and_fronts_merge(tmp_path):
    bounds, one = run(tmp_path, "one")
    _, two = run(tmp_path, "two", searches=2)
    spec = RunSpec.from_bounds(bounds)
    h1, h2 = history_frame(tmp_path / "one", spec), history_frame(tmp_path / "two", spec)
    s0 = h2[h2["search"] == 0].reset_index(drop=True)
    cols = ["eval_id", "param_hash", "obj.tracking", "obj.effort", "con.attitude@hover_to_60"]
    pd.testing.assert_frame_equal(h1[cols], s0[cols])  # search 0 is the same search with or without search 1
    assert len(h2) == 2 * 8 * 4 and set(h2["search"]) == {0, 1}
    F = two.front[["obj.tracking", "obj.effort"]].to_numpy()
    for f in h2[h2["feasible"]][["obj.tracking", "obj.effort"]].to_numpy():  # nothing dominates the front
        assert not np.any(np.all(f <= F, axis=1) & np.any(f < F, axis=1))
    summary = json.loads((tmp_path / "two" / "summary.json").read_text())
    assert summary["seeds"] == [7, 8] and len(summary["per_generation"][0]["hypervolume_per_search"]) == 2


def test_failures_are_infeasible_and_the_search_goes_on(tmp_path):
    bounds, result = run(tmp_path, raise_above=("kx", 0.35), diverge_above=("hp", 60))
    spec = RunSpec.from_bounds(bounds)
    h = history_frame(tmp_path / "run", spec)
    assert len(h) == 8 * 4 and h["generation"].max() == 3
    errors, diverged = h[h["status"] == "error"], h[h["status"] == "diverged"]
    assert len(errors) and len(diverged)
    assert errors["error"].str.contains("ValueError: analytic evaluator refuses kx").all()
    assert diverged["error"].str.contains("left the envelope").all()
    failed = h[h["status"] != "ok"]
    assert failed["obj.tracking"].isna().all() and not failed["feasible"].any()
    assert ((h["param.kx"] > 0.35) == (h["status"] == "error")).all()
    assert (result.front["param.kx"] <= 0.35).all() and (result.front["param.hp"] <= 60).all()
    assert result.failed == len(failed)


def test_a_worker_killed_once_is_run_again_not_infeasible(tmp_path):
    bounds, result = run(tmp_path, jobs=2, crash_once=str(tmp_path / "crashed"))
    assert (tmp_path / "crashed").exists()  # a worker process died under an evaluation
    h = history_frame(tmp_path / "run", RunSpec.from_bounds(bounds))
    assert len(h) == 8 * 4 and (h["status"] == "ok").all() and result.failed == 0
    _, reference = run(tmp_path, "reference")
    pd.testing.assert_frame_equal(result.front[FRONT_COLUMNS], reference.front[FRONT_COLUMNS])
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["evaluations"]["lost_to_infrastructure"] >= 1


def test_a_worker_that_keeps_dying_stops_the_search_as_interrupted(tmp_path):
    from guamtune.tuning.backends import InfrastructureError

    with pytest.raises(InfrastructureError, match=r"evaluation s0-g\d{3}-i\d{3}, flight hover_to_60: the worker "
                                                  r"process died evaluating it alone \(TerminatedWorkerError\), 2 times \(--retries 1\)"):
        run(tmp_path, jobs=2, retries=1, crash_above=("kx", 0.49))
    bounds = load_bounds(write_bounds(tmp_path))
    h = history_frame(tmp_path / "run", RunSpec.from_bounds(bounds))
    assert len(h) and (h["status"] == "ok").all() and (h["param.kx"] <= 0.49).all()  # nothing recorded infeasible
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["state"] == "interrupted" and "2 times" in summary["sessions"][-1]["reason"]


def test_all_failed_first_generation_stops_the_search(tmp_path):
    with pytest.raises(TuningError, match="every evaluation of the first generation failed.*refuses"):
        run(tmp_path, raise_above=("kx", 0.0))


def test_failed_candidates_get_the_fail_values(small):
    from guamtune.tuning import score

    s = score(small, "diverged", "", {})
    assert s.failed and not s.feasible and s.F(2).tolist() == [FAIL_F, FAIL_F]
    s = score(small, "ok", "", {"hover_to_60": {"max_path_deviation_ft": math.nan, "control_effort_rms": 1.0,
                                                "attitude_violation_time_s": 0.0}})
    assert s.status == "error" and "max_path_deviation_ft" in s.error
    ok = score(small, "ok", "", {"hover_to_60": {"max_path_deviation_ft": 25.0, "control_effort_rms": 0.5,
                                                 "attitude_violation_time_s": 0.5}})
    assert ok.objectives == (0.5, 0.5) and ok.constraints == (0.5, 0.0) and not ok.feasible


def test_evaluator_results_are_checked():
    from guamtune.tuning import evaluate_candidate

    def check(result):
        return evaluate_candidate(lambda params, names: result() if callable(result) else result, {"kx": 0.1}, ["s"])

    ok = check({"status": "ok", "aero": "buildup",
                "metrics": {"s": {"a": np.float64(1.5), "b": np.bool_(True), "c": np.arange(2), "d": "text"}}})
    assert ok.status == "ok" and ok.aero == "buildup" and ok.metrics == {"s": {"a": 1.5, "b": True, "c": [0, 1],
                                                                              "d": "text"}}
    assert type(ok.metrics["s"]["a"]) is float and ok.wall_time_s >= 0.0 and ok.worker
    assert "returned list, not a mapping" in check([1]).error
    assert "status 'fine'" in check({"status": "fine"}).error
    assert "no metrics for scenario(s) s" in check({"status": "ok", "metrics": {}}).error
    assert check(lambda: 1 / 0).error == "ZeroDivisionError: division by zero"
    diverged = check({"status": "diverged", "error": "NaN at\nt = 3 s", "metrics": {}})
    assert diverged.status == "diverged" and diverged.error == "NaN at | t = 3 s"


def test_outputs(tmp_path):
    from guamtune.control.specs import load_controller

    class Count(TuningCallback):
        evaluations = generations = 0

        def evaluation_finished(self, record, replayed):
            Count.evaluations += 1

        def generation_finished(self, stats):
            Count.generations += 1

    bounds = load_bounds(write_bounds(tmp_path))
    result = optimize(bounds, AnalyticEvaluator.for_bounds(bounds), RunOptions(tmp_path / "run", figures=plot_run),
                      [Count()])
    out = tmp_path / "run"
    assert (Count.evaluations, Count.generations) == (32, 4)
    assert (out / "inputs" / "small.yaml").read_text() == BOUNDS
    assert (out / "inputs" / "scenarios" / "hover_to_60.yaml").read_text() == HOVER.read_text()
    pareto = pd.read_csv(out / "pareto.csv")
    assert pareto["eval_id"].tolist() == result.front["eval_id"].tolist()
    assert "max_path_deviation_ft@hover_to_60" in pareto and pareto["chosen"].str.contains("knee").sum() == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["state"] == "finished" and summary["aero"] == ["analytic"]
    assert {"guamtune", "pymoo", "numpy"} <= set(summary["versions"])
    hv = [g["hypervolume"] for g in summary["per_generation"]]
    assert len(hv) == 4 and all(b >= a for a, b in zip(hv, hv[1:])) and hv[-1] > 0
    assert set(result.controllers) == {"knee", "best_tracking", "best_effort"}
    best = result.front[result.front["eval_id"] == result.chosen["best_tracking"]].iloc[0]
    assert best["obj.tracking"] == result.front["obj.tracking"].min()
    for label, path in result.controllers.items():
        text = path.read_text()
        assert text.startswith("# MPC parameters chosen by guamtune optimize") and result.chosen[label] in text
        spec = load_controller(path)  # what `guamtune evaluate` reads
        row = result.front[result.front["eval_id"] == result.chosen[label]].iloc[0]
        assert spec.kind == "mpc" and spec.config.hp == int(row["param.hp"]) and spec.config.hc == 10
        assert spec.config.output_weights[0] == row["param.w_u"] and spec.config.outer_loop.kx == row["param.kx"]
        assert yaml.safe_load(text)["origin"]["eval_id"] == result.chosen[label]
    for name in ("front.png", "variables.png", "hypervolume.png"):
        assert (out / "figures" / name).stat().st_size > 10_000


def test_run_directory_rules(tmp_path):
    bounds = load_bounds(write_bounds(tmp_path))
    evaluator = AnalyticEvaluator.for_bounds(bounds)
    out = tmp_path / "run"
    optimize(bounds, evaluator, RunOptions(out))
    with pytest.raises(GuamtuneInputError, match="exists: pass --resume .* or --overwrite"):
        optimize(bounds, evaluator, RunOptions(out))
    with pytest.raises(GuamtuneInputError, match="exclude each other"):
        optimize(bounds, evaluator, RunOptions(out, resume=True, overwrite=True))
    other = load_bounds(write_bounds(tmp_path, _replace(BOUNDS, "seed: 7", "seed: 9"), "other.yaml"))
    with pytest.raises(GuamtuneInputError, match="cannot resume: the search's seed differ"):
        optimize(other, evaluator, RunOptions(out, resume=True))
    precious = tmp_path / "precious"
    precious.mkdir()
    (precious / "thesis.tex").write_text("years of work")
    with pytest.raises(GuamtuneInputError, match="not a guamtune search directory .* refusing to delete"):
        optimize(bounds, evaluator, RunOptions(precious, overwrite=True))
    assert (precious / "thesis.tex").exists()
    with pytest.raises(GuamtuneInputError, match="not a guamtune search directory"):
        optimize(bounds, evaluator, RunOptions(tmp_path / "nothing", resume=True))
    result = optimize(bounds, evaluator, RunOptions(out, overwrite=True))
    assert result.evaluated == 32


def test_resume_of_a_finished_search_replays_and_can_extend_it(tmp_path):
    bounds = load_bounds(write_bounds(tmp_path))
    evaluator = AnalyticEvaluator.for_bounds(bounds)
    first = optimize(bounds, evaluator, RunOptions(tmp_path / "run"))
    again = optimize(bounds, evaluator, RunOptions(tmp_path / "run", resume=True))
    assert (again.evaluated, again.replayed) == (0, 32)
    pd.testing.assert_frame_equal(first.front[FRONT_COLUMNS], again.front[FRONT_COLUMNS])
    longer = bounds.with_search(generations=6)
    extended = optimize(longer, evaluator, RunOptions(tmp_path / "run", resume=True))
    straight = optimize(longer, evaluator, RunOptions(tmp_path / "straight"))
    assert (extended.evaluated, extended.replayed) == (16, 32)
    pd.testing.assert_frame_equal(extended.front[FRONT_COLUMNS], straight.front[FRONT_COLUMNS])


def test_plot_pareto_on_a_running_search(tmp_path):
    bounds = load_bounds(write_bounds(tmp_path))
    out = tmp_path / "run"
    optimize(bounds, AnalyticEvaluator.for_bounds(bounds), RunOptions(out))
    with (out / "history.csv").open("a") as f:
        f.write("s0-g004-i000,0,4,0,ok,True,,0.1")  # a row torn by a killed search
    res = run_cli("plot-pareto", str(out))
    assert res.returncode == 0, res.stderr
    assert {"front.png", "variables.png", "hypervolume.png"} <= {p.name for p in (out / "figures").iterdir()}
    res = run_cli("plot-pareto", str(out), "--objectives", "effort,happiness")
    assert res.returncode == 2 and "no objective named 'happiness'" in res.stderr and "Traceback" not in res.stderr
    paths = plot_pareto(out, ["effort", "tracking"], tmp_path / "f.png")
    assert paths == [tmp_path / "f.png", tmp_path / "f_variables.png"] and paths[0].stat().st_size > 10_000
    with pytest.raises(GuamtuneInputError, match="not a guamtune search directory"):
        plot_pareto(tmp_path)


def test_three_objectives_give_a_3d_figure(tmp_path):
    text = _replace(BOUNDS, "constraints:", "  - {name: comfort, metric: rms_jerk_g_s, scenario: hover_to_60, "
                                            "reference: 0.1}\nconstraints:")
    bounds, result = run(tmp_path, bounds_text=text, figures=plot_run)
    figures = tmp_path / "run" / "figures"
    assert (figures / "front_3d.png").stat().st_size > 10_000 and (figures / "front.png").exists()
    assert "best_comfort" in result.controllers


#: ``guamtune`` with ``guamtune.tuning.flight_evaluator.make_evaluator`` standing in for the closed-loop evaluator.
CLI_WITH_ANALYTIC_EVALUATOR = f"""
import sys, types
sys.path.insert(0, {str(Path(__file__).parent)!r})
from tuning_fakes import AnalyticEvaluator

def make_evaluator(bounds, scenarios, aero=None, guam_data=None):
    assert [s.name for s in scenarios] == list(bounds.scenario_names)
    return AnalyticEvaluator.for_bounds(bounds)

module = types.ModuleType("guamtune.tuning.flight_evaluator")
module.make_evaluator = make_evaluator
sys.modules[module.__name__] = module
sys.argv = ["guamtune"] + sys.argv[1:]
from guamtune.cli.main import main
main()
"""


def test_cli_optimize_end_to_end(tmp_path):
    bounds, out = write_bounds(tmp_path), tmp_path / "run"

    def cli(*args):
        env = {**os.environ, "COLUMNS": "250"}
        return subprocess.run([sys.executable, "-c", CLI_WITH_ANALYTIC_EVALUATOR, "optimize", "--bounds", str(bounds),
                               "--out", str(out), *args], capture_output=True, text=True, env=env, timeout=120)

    res = cli("--jobs", "2", "--generations", "3")
    assert res.returncode == 0, res.stderr
    # not a terminal: one line per generation, no bar
    line = (r"^generation (\d)/3: (\d+)/24 evaluations done, 0 failed; best tracking [\d.]+ effort [\d.]+; "
            r"hypervolume [\d.]+; [\d.]+ s elapsed$")
    assert re.findall(line, res.stderr, re.M) == [("1", "8"), ("2", "16"), ("3", "24")], res.stderr
    assert "━" not in res.stderr
    assert "chosen controllers" in res.stdout and "best_tracking" in res.stdout and "24 evaluated" in res.stdout
    assert (out / "controllers" / "knee.yaml").is_file()
    res = cli()
    assert res.returncode == 2 and "exists: pass --resume" in res.stderr and "Traceback" not in res.stderr
    res = cli("--resume")  # the bounds' 4 generations: 24 replayed, 8 new
    assert res.returncode == 0, res.stderr
    assert "8 evaluated, 24 from the history" in res.stdout
    res = cli("--overwrite", "--population", "1")
    assert res.returncode == 2 and "--population must be at least 2" in res.stderr

