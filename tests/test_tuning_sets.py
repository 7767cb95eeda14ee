"""Scenario sets: deterministic sampling, disjoint splits, aggregates, racing, re-scoring, flight-level resume."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from guamtune.errors import GuamtuneInputError
from guamtune.tuning import RunOptions, RunSpec, history_frame, load_bounds, optimize, score
from guamtune.tuning.flights import FLIGHTS_FILE, FlightRecord, hardest_first, read_flights
from guamtune.tuning.results import pareto_front, rescore
from guamtune.tuning.sets import aggregate, flight_scenario
from tuning_fakes import HOVER, AnalyticEvaluator, write_bounds

REPO = Path(__file__).resolve().parents[1]
ALL_REGIME = REPO / "configs" / "scenarios" / "all_regime.yaml"
FAKES = Path(__file__).with_name("tuning_fakes.py")

SET = f"""
name: robust_small
sets:
  - name: rob
    seed: 5
    base: [{HOVER}, {ALL_REGIME}]
    vehicle: [polynomial, buildup]
    faults: {{probability: 0.8, effectors: [N1, N7, left_elevator], kinds: [scale, stuck], factor: [0.3, 0.9],
              start_time_s: [2, 20]}}
    wind: {{probability: 0.5, speed_ft_s: [0, 15]}}
    initial_altitude_ft: [150, 400]
    train: {{count: 6}}
    validate: {{count: 4, files: [{HOVER}]}}
variables:
  w_u: {{lower: 1.0, upper: 100.0, scale: log}}
  kx: {{lower: 0.02, upper: 0.5}}
  hp: {{lower: 20, upper: 80, integer: true}}
fixed: {{hc: 10, solver: daqp}}
objectives:
  - {{name: tracking, metric: max_path_deviation_ft, set: rob, aggregate: max, reference: 50.0}}
  - {{name: effort, metric: control_effort_rms, set: rob, aggregate: mean, reference: 1.0}}
constraints:
  - {{name: attitude, metric: attitude_violation_time_s, set: rob, aggregate: max, max: 0.0}}
  - {{name: completes, set: rob, max_failures: 1}}
population: 8
generations: 4
seed: 7
"""
#: Flights that diverge above a value of kx: two of them exceed the set's max_failures (1).
FAILS = (("rob/train/001", "kx", 0.3), ("rob/train/004", "kx", 0.25), ("rob/train/002", "w_u", 60.0))


def _bounds(tmp_path: Path, text: str = SET, name: str = "set.yaml"):
    return load_bounds(write_bounds(tmp_path, text, name))


def test_sampling_is_deterministic_and_the_splits_disjoint(tmp_path):
    a, b = _bounds(tmp_path).sets[0], _bounds(tmp_path, name="again.yaml").sets[0]
    assert a == dataclasses.replace(b)  # same seed, same flights
    assert [f.name for f in a.train] == [f"rob/train/{i:03d}" for i in range(6)]
    assert [f.name for f in a.validate] == [f"rob/validate/{i:03d}" for i in range(5)]
    assert a.validate[0].variation == type(a.validate[0].variation)()  # the file, flown as it is
    assert not {f.sha256 for f in a.train} & {f.sha256 for f in a.validate}
    assert len({f.sha256 for f in a.train + a.validate}) == 11
    other = _bounds(tmp_path, SET.replace("seed: 5", "seed: 6"), "seed6.yaml").sets[0]
    assert [f.sha256 for f in other.train] != [f.sha256 for f in a.train]
    more = _bounds(tmp_path, SET.replace("count: 4,", "count: 9,"), "more.yaml").sets[0]
    assert more.train == a.train  # train is drawn first: the validate count leaves it alone
    variations = [f.variation for f in a.train + a.validate[1:]]
    assert {v.aero for v in variations} == {"polynomial", "buildup"}
    faults = [v.fault for v in variations if v.fault]
    assert faults and all(e in ("N1", "N7", "left_elevator") and k in ("scale", "stuck") and 0.3 <= x <= 0.9
                          and 2 <= t <= 20 for e, k, x, t in faults)
    winds = [v.wind_ned_ft_s for v in variations if v.wind_ned_ft_s]
    assert winds and all(math.hypot(n, e) <= 15.0 + 1e-6 and d == 0.0 for n, e, d in winds)
    # materialised: the base scenario with the variation, named by the flight
    flight = next(f for f in a.train if f.variation.fault and f.variation.wind_ned_ft_s)
    sc = flight_scenario(flight)
    effector, kind, factor, start = flight.variation.fault
    assert sc.name == flight.name and sc.vehicle.aero == flight.variation.aero
    assert (sc.faults[-1].effector, sc.faults[-1].kind, sc.faults[-1].start_time_s) == (effector, kind, start)
    assert sc.wind.steady_ned_ft_s == flight.variation.wind_ned_ft_s
    # moved to its initial altitude: the whole reference with it
    base = flight_scenario(dataclasses.replace(flight, variation=dataclasses.replace(flight.variation,
                                                                                       altitude_ft=None)))
    up = flight.variation.altitude_ft - base.initial.altitude_ft
    assert 150 <= flight.variation.altitude_ft <= 400 and sc.initial.altitude_ft == flight.variation.altitude_ft
    t = np.linspace(0.0, sc.duration_s, 7)
    assert np.allclose(sc.trajectory.position_ned_ft(t) - base.trajectory.position_ned_ft(t), [0.0, 0.0, -up])


def test_sets_without_designs_draw_as_before(tmp_path):
    """The flights of a set without designs or effectiveness are those of the code before them (digests of the
    variations drawn by commit 70726b6, which had neither): the RNG stream is consumed as it was."""
    import hashlib

    def digest(b) -> str:
        drawn = [{k: v for k, v in dataclasses.asdict(f.variation).items() if k != "design"} | {"path": f.path.name}
                 for s in b.sets for f in s.train + s.validate]
        assert all(f.variation.design is None for s in b.sets for f in s.train + s.validate)
        return hashlib.sha256(json.dumps(drawn, sort_keys=True).encode()).hexdigest()[:16]

    robust = load_bounds(REPO / "configs" / "bounds" / "mpc_robust.yaml")
    assert digest(_bounds(tmp_path, SET, "before.yaml")) == "d8916bd3a784c9d1"
    assert digest(robust) == "4922d4238e61b282"  # as drawn by commit e65099b, which ran results/mpc_robust
    # and their fingerprints (results/mpc_robust resumes and validates on these flights)
    fps = "".join(f.sha256 for f in robust.sets[0].train + robust.sets[0].validate)
    assert hashlib.sha256(fps.encode()).hexdigest() == ("3cb443b4285a3267bb1f7eff90b9c20a853adb7b74f9745d3f278126"
                                                        "006e7542")


DESIGNS = SET.replace("    base: [", f"""    designs:
      - base: {HOVER}
        type: hover_to_cruise
        cruise_speed_ft_s: [40.0, 200.0]
        accelerate_s: [70, 80]
        climb_rate_ft_s: [-1.0, 5.0]
        turn: [left, right]
      - base: {REPO / "configs" / "scenarios" / "cruise_climb_turn.yaml"}
        type: cruise_climbing_turn
        speed_ft_s: [80.0, 200.0]
        radius_ft: 4000.0
        turn_s: 20.0
    base: [""").replace("kinds: [scale, stuck]", "kinds: [scale, stuck, effectiveness]").replace(
    "count: 6}", "count: 12}")


def test_designs_draw_trajectories_with_ranges(tmp_path):
    from guamtune.scenario.designs import CruiseClimbingTurn, HoverToCruise

    a, again = (_bounds(tmp_path, DESIGNS, n).sets[0] for n in ("d.yaml", "again.yaml"))
    assert a == again  # deterministic
    flights = a.train + a.validate
    designed = [f for f in flights if f.variation.design]
    kinds = {dict(f.variation.design)["type"] for f in designed}
    assert kinds == {"hover_to_cruise", "cruise_climbing_turn"} and len(designed) < len(flights) - 1  # and bases
    for f in designed:
        d = dict(f.variation.design)
        if d["type"] == "hover_to_cruise":
            assert 40.0 <= d["cruise_speed_ft_s"] <= 200.0 and 70 <= d["accelerate_s"] <= 80
            assert -1.0 <= d["climb_rate_ft_s"] <= 5.0 and d["turn"] in ("left", "right")
        else:
            assert 80.0 <= d["speed_ft_s"] <= 200.0 and d["radius_ft"] == 4000.0 and d["turn_s"] == 20.0
        sc = flight_scenario(f)
        params = {k: v for k, v in d.items() if k != "type"}
        design = (HoverToCruise if d["type"] == "hover_to_cruise" else CruiseClimbingTurn)(**params)
        end = sc.trajectory.evaluate(sc.trajectory.duration_s - 1e-6)
        speed = design.cruise_speed_ft_s if d["type"] == "hover_to_cruise" else design.speed_ft_s
        assert np.hypot(*end.velocity_ned_ft_s[:2]) == pytest.approx(speed, rel=1e-6)  # the drawn trajectory
        assert sc.duration_s == pytest.approx(design.profile().duration_s)  # the design's, not the base file's
        # it starts trimmed on its reference: a climbing turn at the drawn speed, a hover_to_cruise at rest
        assert sc.initial.u_fps == pytest.approx(0.0 if d["type"] == "hover_to_cruise" else speed, abs=1e-6)
        if f.variation.altitude_ft is not None:
            assert sc.initial.altitude_ft == f.variation.altitude_ft
    # the drawn keys are in the fingerprint: another value, another flight
    f = designed[0]
    other = dataclasses.replace(f.variation, design=tuple((k, v + 1.0 if isinstance(v, float) else v)
                                                          for k, v in f.variation.design))
    from guamtune.tuning.sets import _fingerprint, describe_flight

    assert _fingerprint("x", other) != _fingerprint("x", f.variation)
    assert dict(f.variation.design)["type"] in describe_flight(f)
    # effectiveness faults: rotors only, the surfaces drawing the other kinds
    faults = [f.variation.fault for f in flights if f.variation.fault]
    assert {k for _, k, _, _ in faults} == {"scale", "stuck", "effectiveness"}
    assert all(e != "left_elevator" for e, k, _, _ in faults if k == "effectiveness")
    assert any(e == "left_elevator" for e, _, _, _ in faults)
    eff = next(f for f in flights if f.variation.fault and f.variation.fault[1] == "effectiveness")
    fault = flight_scenario(eff).faults[-1]
    assert (fault.effector, fault.kind, fault.factor) == eff.variation.fault[:3]
    # what each flight flies, written with the run's inputs
    from guamtune.tuning.sets import write_set_flights

    write_set_flights(tmp_path / "set_flights.csv", [a])
    table = pd.read_csv(tmp_path / "set_flights.csv")
    assert list(table["flight"]) == [f.name for f in flights]
    assert table["flies"].str.contains("cruise_climbing_turn\\(speed_ft_s=").any()


@pytest.mark.parametrize("change, message", [
    ("accelerate_s: [70, 80]", r"designs\[0\]\.accelerate_s.*ends of its ranges.*too short.*ft/s\^2"),
    ("accelerate_s: [70, 80]", r"designs\[0\]\.cruise_speed_ft_s\[0\].*must be above 0"),
    ("accelerate_s: [70, 80]", r"designs\[0\]\.turn\[1\].*must be one of right, left"),
    ("accelerate_s: [70, 80]", r"designs\[0\]\.speed_ft_s': unknown key for design type 'hover_to_cruise'"),
    ("climb_rate_ft_s: [-1.0, 5.0]", r"designs\[0\]\.type.*descends to .* abort\.min_altitude_ft"),
    ("radius_ft: 4000.0", r"designs\[1\]\.type.*bank"),
    ("kinds: [scale, stuck, effectiveness]", r"faults\.kinds.*effectiveness is a rotor's fault.*left_elevator"),
    ("factor: [0.3, 0.9]", r"faults\.factor.*within \[0, 1\] with kind effectiveness"),
])
def test_bad_designs_and_effectiveness_name_the_bounds_file_and_key(tmp_path, change, message):
    bad = {r"designs\[0\]\.accelerate_s.*ends of its ranges.*too short.*ft/s\^2": "accelerate_s: [20, 80]",
           r"designs\[0\]\.cruise_speed_ft_s\[0\].*must be above 0": "accelerate_s: [70, 80]\n"
           "        cruise_speed_ft_s: [0.0, 100.0]",
           r"designs\[0\]\.turn\[1\].*must be one of right, left": "accelerate_s: [70, 80]\n        turn: [left, up]",
           r"designs\[0\]\.speed_ft_s': unknown key for design type 'hover_to_cruise'": "accelerate_s: [70, 80]\n"
           "        speed_ft_s: 3.0",
           r"designs\[0\]\.type.*descends to .* abort\.min_altitude_ft": "climb_rate_ft_s: [-5.0, 5.0]",
           r"designs\[1\]\.type.*bank": "radius_ft: [1000.0, 4000.0]",
           r"faults\.kinds.*effectiveness is a rotor's fault.*left_elevator": "kinds: [effectiveness]",
           r"faults\.factor.*within \[0, 1\] with kind effectiveness": "factor: [0.3, 1.2]"}[message]
    text = DESIGNS.replace(change, bad)
    if "turn: [left, up]" in bad:
        text = text.replace("        turn: [left, right]\n", "", 1)
    if "cruise_speed_ft_s: [0.0" in bad:
        text = text.replace("        cruise_speed_ft_s: [40.0, 200.0]\n", "", 1)
    assert text != DESIGNS
    with pytest.raises(GuamtuneInputError, match=r"bad\.yaml: key 'sets\[0\]\." + message):
        _bounds(tmp_path, text, "bad.yaml")


def test_a_design_starting_at_cruise_speed_starts_trimmed_and_flies(tmp_path):
    """A wing-borne climbing turn drawn at 150-200 ft/s from a base that starts at 168 ft/s: trimmed at the
    drawn speed (its reference's at t = 0), and the RSLQR flies it (buildup model)."""
    from guamtune.control.specs import load_controller
    from guamtune.flight.setup import FlightSetup

    text = TINY.replace("base: [short.yaml]", f"""designs:
      - base: {REPO / "configs" / "scenarios" / "cruise_climb_turn.yaml"}
        type: cruise_climbing_turn
        speed_ft_s: [150.0, 200.0]
        radius_ft: 5000.0
        straight_s: 2.0
        turn_s: 8.0
        final_s: 2.0""").replace("    faults: {probability: 1.0, effectors: [N1, left_elevator], kinds: [scale], "
                                 "factor: [0.5, 0.9],\n             start_time_s: [1, 3]}\n", "")
    assert "faults" not in text.split("variables:")[0]
    flight = _bounds(tmp_path, text, "cruise.yaml").sets[0].train[0]
    sc = flight_scenario(flight)
    speed = dict(flight.variation.design)["speed_ft_s"]
    assert 150.0 <= speed <= 200.0 and sc.initial.u_fps == pytest.approx(speed) and sc.duration_s == pytest.approx(22)
    m = FlightSetup.load([sc]).fly(load_controller("rslqr"), sc.name).metrics
    assert m["completed"] and m["aero"] == "buildup" and m["trim_residual"] < 1e-6
    assert m["max_path_deviation_ft"] < 30.0


def test_shipped_designs_bounds_load():
    b = load_bounds(REPO / "configs" / "bounds" / "mpc_robust_designs.yaml")
    (s,) = b.sets
    assert len(s.train) >= 16 and len(s.validate) >= 16
    for split in (s.train, s.validate):
        types = {dict(f.variation.design)["type"] if f.variation.design else f.path.name for f in split}
        assert types == {"hover_to_cruise", "cruise_climbing_turn", "all_regime.yaml"}
    assert "effectiveness" in {f.variation.fault[1] for f in s.train + s.validate if f.variation.fault}


@pytest.mark.parametrize("change, message", [
    ("effectors: [N1, N7, left_elevator]", "effectors: [N1, N17]"),
    ("train: {count: 6}", "train: {count: 6, files: [HOVER]}"),
    ("kinds: [scale, stuck]", "kinds: [limits]"),
    ("aggregate: mean", "aggregate: cvar(1.5)"),
    ("count: 4, ", "count: 4, extra: 1, "),
    ("initial_altitude_ft: [150, 400]", "initial_altitude_ft: [5, 10]"),
])
def test_bad_sets_name_the_file_and_key(tmp_path, change, message):
    text = SET.replace(change, message.replace("HOVER", str(HOVER)))
    expected = {"effectors: [N1, N17]": r"sets\[0\]\.faults\.effectors\[1\]",
                "train: {count: 6, files: [HOVER]}": r"sets\[0\]\.validate.*in both splits",
                "kinds: [limits]": r"sets\[0\]\.faults\.kinds\[0\]",
                "aggregate: cvar(1.5)": r"objectives\[1\]\.aggregate",
                "count: 4, extra: 1, ": r"sets\[0\]\.validate\.extra",
                "initial_altitude_ft: [5, 10]": r"sets\[0\]\.initial_altitude_ft.*below its abort"}[message]
    with pytest.raises(GuamtuneInputError, match=r"bad\.yaml.*" + expected):
        _bounds(tmp_path, text, "bad.yaml")


def test_aggregates_by_hand():
    x = [1.0, 2.0, 3.0, 4.0, 10.0]
    assert aggregate("max", x) == 10.0 and aggregate("min", x) == 1.0 and aggregate("mean", x) == 4.0
    assert aggregate("quantile(0.5)", x) == 3.0
    assert aggregate("quantile(0.9)", x) == pytest.approx(4.0 + 0.6 * 6.0)  # linear between the 4th and 5th
    assert aggregate("cvar(0.8)", x) == 10.0  # the worst 20 %: one flight of five
    assert aggregate("cvar(0.6)", x) == 7.0  # the worst two
    assert aggregate("cvar(0)", x) == 4.0  # all of them: the mean


def test_score_aggregates_hand_made_per_flight_metrics(tmp_path):
    b = _bounds(tmp_path)
    tracking = [12.0, 30.0, 18.0, 25.0, 40.0, 16.0]
    metrics = {f"rob/train/{i:03d}": {"max_path_deviation_ft": t, "control_effort_rms": 0.1 * (i + 1),
                                      "attitude_violation_time_s": 0.0}
               for i, t in enumerate(tracking)}
    s = score(b, "ok", "", metrics)
    assert s.objectives == pytest.approx((40.0 / 50.0, 0.35))
    assert s.constraints == (0.0, 0.0)
    metrics["rob/train/002"]["attitude_violation_time_s"] = 0.7
    assert not score(b, "ok", "", metrics).feasible
    cvar = load_bounds(write_bounds(tmp_path, SET.replace("aggregate: max, reference", "aggregate: cvar(0.5), "
                                                          "reference"), "cvar.yaml"))
    assert score(cvar, "ok", "", metrics).objectives[0] == pytest.approx((40.0 + 30.0 + 25.0) / 3 / 50.0)


def _run(bounds, out: Path, jobs: int = 1, **kw):
    evaluator = AnalyticEvaluator.for_bounds(bounds, fail_flights=FAILS, **kw)
    return optimize(bounds, evaluator, RunOptions(out, jobs=jobs))


@pytest.mark.parametrize("jobs", [1, 2])
def test_racing_skips_flights_and_changes_no_score(tmp_path, jobs):
    b = _bounds(tmp_path)
    # flights of 20 ms on two processes: joblib starts a flight when one finishes, before this process has seen
    # the result, so racing decides a flight or two late (flights of seconds make that nothing)
    raced = _run(b, tmp_path / "raced", jobs=jobs, sleep_s=0.02 if jobs > 1 else 0.0)
    full = _run(dataclasses.replace(b, racing=False), tmp_path / "full")
    spec = RunSpec.from_bounds(b)
    cols = ["eval_id", "param_hash", "status", "feasible", "obj.tracking", "obj.effort", "con.attitude",
            "con.no_divergence"]
    hr, hf = history_frame(tmp_path / "raced", spec), history_frame(tmp_path / "full", spec)
    if jobs > 1:
        assert hr["worker"].str.contains(";").any()  # a candidate's flights flew on both worker processes
    pd.testing.assert_frame_equal(hr[cols], hf[cols])
    pd.testing.assert_frame_equal(raced.front[cols], full.front[cols])
    assert raced.chosen == full.chosen
    fr, ff = read_flights(tmp_path / "raced" / FLIGHTS_FILE), read_flights(tmp_path / "full" / FLIGHTS_FILE)
    flown_r = [r for r in fr if r.status != "skipped"]
    skipped = [r for r in fr if r.status == "skipped"]
    assert not any(r.status == "skipped" for r in ff)
    assert skipped and len(flown_r) + len(skipped) == len(ff)
    assert all(r.error == "racing: set rob: 2 failed (limit 1)" for r in skipped)
    saved = json.loads((tmp_path / "raced" / "summary.json").read_text())["flights"]["racing_saved"]
    assert saved == {"infeasible": len(skipped), "dominated": 0}  # mean effort: no lower bound dominated here
    # a candidate that failed by racing: its history says so, and names the flights that failed
    failed = hr[hr["status"] == "diverged"]
    assert failed["error"].str.contains("set rob: 2 train flights failed \\(max_failures 1\\)").all()
    assert failed["error"].str.contains("racing skipped").any()
    # one failure within the limit does not fail the candidate: kx in (0.25, 0.3] flies on
    kx = hr["param.kx"]
    assert (hr.loc[(kx > 0.25) & (kx <= 0.3) & (hr["param.w_u"] <= 60), "status"] == "ok").all()
    print(f"racing: {len(flown_r)} flights flown, {len(skipped)} skipped, of {len(ff)} without racing")


#: The dominance racing test's problem: tracking (ZDT1's f1) and position (ZDT1's g) have no trade-off, so that
#: offspring are often dominated by a whole population; position is the mean of the worst half of the flights
#: (cvar(0.5)), so that a lower bound from a few flights is below the truth.
RACE = SET.replace("{name: effort, metric: control_effort_rms, set: rob, aggregate: mean, reference: 1.0}",
                   "{name: position, metric: max_position_error_ft, set: rob, aggregate: cvar(0.5), reference: 10.0}"
                   ).replace("generations: 4", "generations: 8")


def _recording_populations(monkeypatch) -> list[list[tuple[str, tuple[float, ...]]]]:
    """Every generation's surviving population of the searches run from here on: (param hash, F) in order."""
    from pymoo.algorithms.moo.nsga2 import NSGA2

    from guamtune.tuning import engine
    from guamtune.tuning.history import param_hash

    populations: list[list[tuple[str, tuple[float, ...]]]] = []

    class Recording(NSGA2):
        def tell(self, *args, **kwargs):
            out = super().tell(*args, **kwargs)
            b = self.problem.tuning
            populations.append([(param_hash({v.name: b.decode(x)[v.name] for v in b.variables}), tuple(F))
                                for x, F in zip(self.pop.get("X"), self.pop.get("F"))])
            return out

    monkeypatch.setattr(engine, "NSGA2", Recording)
    return populations


@pytest.mark.parametrize("jobs", [1, 2])
def test_dominance_racing_never_changes_the_search(tmp_path, monkeypatch, jobs):
    """The same seed raced and unraced: the same surviving population every generation, the same front and
    hypervolume, fewer flights flown; every candidate racing stopped is off the front."""
    populations = _recording_populations(monkeypatch)
    b = _bounds(tmp_path, RACE, "race.yaml")
    raced = _run(b, tmp_path / "raced", jobs=jobs, sleep_s=0.005 if jobs > 1 else 0.0)
    n_raced_pops = len(populations)
    full = _run(dataclasses.replace(b, racing=False), tmp_path / "full")
    assert n_raced_pops == b.generations and len(populations) == 2 * b.generations
    for g in range(b.generations):  # (a) the survivors of every generation, in order, and their objectives
        assert populations[g] == populations[b.generations + g], f"generation {g}"
    spec = RunSpec.from_bounds(b)
    cols = ["eval_id", "param_hash", "status", "obj.tracking", "obj.position"]
    pd.testing.assert_frame_equal(raced.front[cols], full.front[cols])  # (b)
    assert [s.hypervolume for s in raced.generations] == [s.hypervolume for s in full.generations]
    assert raced.chosen == full.chosen
    fr, ff = read_flights(tmp_path / "raced" / FLIGHTS_FILE), read_flights(tmp_path / "full" / FLIGHTS_FILE)
    flown_r = [r for r in fr if r.status != "skipped"]
    dominated = [r for r in fr if r.status == "skipped" and r.error.startswith("racing: dominated by ")]
    # (c) (two processes decide a flight or two late: flights of 5 ms leave dominance nothing to stop)
    assert (len(flown_r) < len(ff) and dominated) if jobs == 1 else len(flown_r) <= len(ff)
    assert all(int(r.error.split()[3]) >= b.population for r in dominated)
    assert not {r.param_hash for r in fr if r.status == "skipped"} & set(raced.front["param_hash"])  # (d)
    # a candidate stopped as dominated: status raced, its objectives lower bounds of the unraced run's
    hr, hf = history_frame(tmp_path / "raced", spec), history_frame(tmp_path / "full", spec)
    assert list(hr["eval_id"]) == list(hf["eval_id"]) and list(hr["param_hash"]) == list(hf["param_hash"])
    r = hr["status"] == "raced"
    assert r.any() or jobs > 1
    assert not hr.loc[r, "feasible"].any() and hr.loc[r, "error"].str.contains("lower bounds").all()
    objs = ["obj.tracking", "obj.position"]
    assert (hr.loc[r, objs].to_numpy() <= hf.loc[r, objs].to_numpy() + 1e-12).all()
    pd.testing.assert_frame_equal(hr.loc[~r, objs], hf.loc[~r, objs])
    assert (hf.loc[r, "status"] != "raced").all()
    summary = json.loads((tmp_path / "raced" / "summary.json").read_text())
    saved = summary["flights"]["racing_saved"]
    assert saved["dominated"] == len(dominated) and saved["infeasible"] + saved["dominated"] == len(fr) - len(
        flown_r)
    assert summary["flights"]["raced_candidates_this_session"] == int(r.sum())
    # re-scored, a raced candidate is not re-scorable: no objectives, on no front
    again = rescore(tmp_path / "raced", b)
    assert (again.loc[r, "status"] == "raced").all() and again.loc[r, "obj.tracking"].isna().all()
    assert again.loc[r, "error"].str.startswith("not re-scorable").all()
    print(f"dominance racing: {len(flown_r)} flights flown of {len(ff)} ({saved}), {int(r.sum())} candidates raced")


def test_lower_bounds_by_hand(tmp_path):
    from guamtune.tuning.problem import lower_bounds

    b = _bounds(tmp_path, RACE, "race.yaml")
    names = [f"rob/train/{i:03d}" for i in range(6)]
    m = {n: {"max_path_deviation_ft": 10.0 * (i + 1), "max_position_error_ft": float(i),
             "attitude_violation_time_s": 0.0} for i, n in enumerate(names)}
    # all flown: exactly score's objectives
    assert lower_bounds(b, m, names) == score(b, "ok", "", m).objectives
    # two flown (50, 60 ft; 4, 5 ft): max 60/50; cvar(0.5) of [4, 5, 0, 0, 0, 0] = mean of 5, 4, 0, over 10
    lb = lower_bounds(b, m, names[4:])
    assert lb == pytest.approx((60.0 / 50.0, 0.3))
    for flown in (names[:1], names[2:], names[1:4]):  # never above the truth, whatever is flown
        assert all(lo <= hi for lo, hi in zip(lower_bounds(b, m, flown), score(b, "ok", "", m).objectives))
    # a maximised objective, or a negative value so far: no bound
    up = _bounds(tmp_path, RACE.replace("reference: 10.0}", "reference: 10.0, sense: maximise}"), "up.yaml")
    assert lower_bounds(up, m, names[4:])[1] == -math.inf
    m[names[4]]["max_position_error_ft"] = -1.0
    assert lower_bounds(b, m, names[4:])[1] == -math.inf


def test_flights_run_hardest_first(tmp_path):
    b = _bounds(tmp_path)
    log = [FlightRecord("h1", "rob/train/003", "ok", "", {"max_path_deviation_ft": 30.0}),
           FlightRecord("h1", "rob/train/005", "diverged", "", {"max_path_deviation_ft": 300.0}),
           FlightRecord("h2", "rob/train/005", "ok", "", {"max_path_deviation_ft": 10.0}),
           FlightRecord("h1", "rob/train/001", "ok", "", {"max_path_deviation_ft": 50.0}),
           FlightRecord("h2", "rob/train/002", "skipped", "racing", {})]
    assert hardest_first(b, log) == ["rob/train/005", "rob/train/001", "rob/train/003", "rob/train/000",
                                     "rob/train/002", "rob/train/004"]


def test_rescore_with_another_aggregate_flies_nothing(tmp_path):
    b = _bounds(tmp_path)
    _run(b, tmp_path / "run")
    flights_before = (tmp_path / "run" / FLIGHTS_FILE).read_text()
    mean = load_bounds(write_bounds(tmp_path, SET.replace("aggregate: max, reference", "aggregate: mean, "
                                                          "reference"), "mean.yaml"))
    df = rescore(tmp_path / "run", mean)
    assert (tmp_path / "run" / FLIGHTS_FILE).read_text() == flights_before
    ok = df[df["status"] == "ok"]
    assert len(ok) > 5
    for _, row in ok.iterrows():
        m = json.loads(row["metrics"])
        by_hand = np.mean([m[f"rob/train/{i:03d}"]["max_path_deviation_ft"] for i in range(6)]) / 50.0
        assert row["obj.tracking"] == pytest.approx(by_hand)
    original = history_frame(tmp_path / "run", RunSpec.from_bounds(b))
    assert (df["obj.tracking"][df["status"] == "ok"] < original["obj.tracking"][df["status"] == "ok"]).all()
    front = pareto_front(df, RunSpec.from_bounds(mean))
    assert len(front) > 0
    env = {**os.environ, "PYTHONPATH": str(FAKES.parent)}
    done = subprocess.run([sys.executable, str(FAKES), "guamtune", "rescore", str(tmp_path / "run"), "--bounds",
                           str(mean.path), "--out", str(tmp_path / "front.csv")], capture_output=True, text=True,
                          env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    assert list(pd.read_csv(tmp_path / "front.csv")["eval_id"]) == list(front["eval_id"])
    assert "knee: " in done.stdout
    other = load_bounds(write_bounds(tmp_path, SET.replace("kx: {lower: 0.02", "kx: {lower: 0.03"), "other.yaml"))
    with pytest.raises(GuamtuneInputError, match="variables are not those of the search"):
        rescore(tmp_path / "run", other)


def test_kill_9_then_resume_flies_no_flight_twice(tmp_path):
    bounds_path = write_bounds(tmp_path, SET, "set.yaml")
    out, flown = tmp_path / "killed", tmp_path / "flown.log"
    proc = subprocess.Popen([sys.executable, str(FAKES), str(bounds_path), str(out), "--sleep", "0.05", "--jobs", "2",
                             "--flown-log", str(flown)], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    log = out / FLIGHTS_FILE
    deadline = time.monotonic() + 60.0
    while not log.exists() or log.read_text().count("\n") < 40:  # into generation 0's flights, not finished
        assert proc.poll() is None, proc.stderr.read().decode()
        assert time.monotonic() < deadline, "the search did not get going"
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    proc.stderr.close()
    time.sleep(1.5)  # its workers notice within 0.5 s, and exit
    before = log.read_text()
    before = before[: before.rfind("\n") + 1]
    recorded = {(r.param_hash, r.flight) for r in read_flights(log) if r.status != "skipped"}
    n_killed = len(flown.read_text().splitlines())
    b = load_bounds(bounds_path)
    optimize(b, AnalyticEvaluator.for_bounds(b, flown_log=str(flown)), RunOptions(out, resume=True))
    straight = optimize(b, AnalyticEvaluator.for_bounds(b), RunOptions(tmp_path / "straight"))
    assert log.read_text().startswith(before)  # nothing recorded is lost
    records = read_flights(log)
    keys = [(r.param_hash, r.flight) for r in records if r.status != "skipped"]
    assert len(keys) == len(set(keys))  # no flight recorded twice
    spec = RunSpec.from_bounds(b)
    cols = ["eval_id", "param_hash", "obj.tracking", "obj.effort", "con.attitude"]
    pd.testing.assert_frame_equal(history_frame(out, spec)[cols], history_frame(tmp_path / "straight", spec)[cols])
    resumed = [tuple(line.split("|")) for line in flown.read_text().splitlines()[n_killed:]]
    assert recorded and not recorded & set(resumed)  # nothing recorded before the kill flew again
    assert sorted(resumed) == sorted(set(keys) - recorded)  # the rest flew once each
    assert straight.evaluated == len(history_frame(out, spec))


TINY = """
name: tiny
sets:
  - name: tiny
    seed: 3
    base: [short.yaml]
    vehicle: [buildup]
    faults: {probability: 1.0, effectors: [N1, left_elevator], kinds: [scale], factor: [0.5, 0.9],
             start_time_s: [1, 3]}
    wind: {probability: 1.0, speed_ft_s: [0, 10]}
    initial_altitude_ft: [150, 400]
    train: {count: 3}
    validate: {count: 2}
variables:
  kx: {lower: 0.05, upper: 0.3}
  w_u: {lower: 5.0, upper: 20.0, scale: log}
objectives:
  - {name: tracking, metric: max_path_deviation_ft, set: tiny, aggregate: max, reference: 10.0}
  - {name: comfort, metric: rms_jerk_g_s, set: tiny, aggregate: mean, reference: 0.01}
population: 4
generations: 1
seed: 1
"""


def test_real_flights_kill_9_then_resume_at_flight_granularity(tmp_path):
    """The closed-loop evaluator on three 20 s hover_to_60 variations (buildup model, faults, wind): a search
    killed mid-run keeps every flight it recorded, and the resumed one flies each missing flight once."""
    from guamtune.scenario import load_scenario
    from guamtune.tuning.flight_evaluator import make_evaluator

    text = HOVER.read_text().replace("name: hover_to_60", "name: hover_short")
    (tmp_path / "short.yaml").write_text(text.replace("# duration_s defaults", "duration_s: 20.0\n#"))
    bounds_path = write_bounds(tmp_path, TINY, "tiny.yaml")
    out = tmp_path / "run"
    log = out / FLIGHTS_FILE
    guamtune = Path(sys.executable).with_name("guamtune")
    proc = subprocess.Popen([str(guamtune), "optimize", "--bounds", str(bounds_path), "--out", str(out)],
                            start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120.0
    while not log.exists() or log.read_text().count("\n") < 4:  # 3 of the 12 flights recorded
        assert proc.poll() is None, proc.stderr.read().decode()
        assert time.monotonic() < deadline, "the search did not get going"
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    proc.stderr.close()
    before = log.read_text()
    before = before[: before.rfind("\n") + 1]
    n_before = before.count("\n") - 1
    assert 3 <= n_before < 12 and not (out / "history.csv").read_text().count("\n") > 1 + n_before // 3

    b = load_bounds(bounds_path)
    evaluator = make_evaluator(b, [load_scenario(s.path) for s in b.scenarios])
    result = optimize(b, evaluator, RunOptions(out, resume=True))
    records = read_flights(log)
    assert log.read_text().startswith(before)
    keys = [(r.param_hash, r.flight) for r in records]
    assert len(keys) == len(set(keys)) == 12  # 4 candidates x 3 flights, each flown once over both sessions
    assert all(r.status == "ok" and r.aero == "buildup" for r in records)
    assert result.evaluated + result.replayed == 4 and len(result.front) > 0
    h = history_frame(out, RunSpec.from_bounds(b))
    assert [sorted(json.loads(m)) for m in h["metrics"]] == [[f"tiny/train/{i:03d}" for i in range(3)]] * 4

    # validate, with a shipped controller of another kind flying beside the chosen ones (validate --controller)
    from guamtune.control.specs import load_controller
    from guamtune.flight.setup import FlightSetup, vehicle_request
    from guamtune.tuning.sets import flight_scenario
    from guamtune.tuning.validate import validate_run

    rslqr = load_controller("rslqr")
    v = validate_run(out, b, evaluator, controllers=[rslqr])
    row = v.table[v.table["controller"] == "rslqr"]
    assert list(row["split"]) == ["validate"] and int(row["flights"].iloc[0]) == 2
    flights = b.sets[0].validate
    scenarios = [flight_scenario(f) for f in flights]
    setup = FlightSetup.load(scenarios, [vehicle_request(sc) for sc in scenarios])
    direct = max(setup.fly(rslqr, f.name).metrics["max_path_deviation_ft"] for f in flights)
    assert row["max max_path_deviation_ft"].iloc[0] == pytest.approx(direct, rel=1e-12)  # the same flights
    assert validate_run(out, b, evaluator, controllers=[rslqr]).flights_flown == 0  # recorded in validate/
    with pytest.raises(GuamtuneInputError, match="name 'rslqr' is taken"):
        validate_run(out, b, evaluator, controllers=[rslqr, rslqr])


def test_shipped_robust_bounds_load():
    from guamtune.simulation.effectors import SURFACE_NAMES

    b = load_bounds(REPO / "configs" / "bounds" / "mpc_robust.yaml")
    (s,) = b.sets
    assert len(s.train) >= 16 and len(s.validate) >= 16 and s.max_failures == 0
    for split in (s.train, s.validate):
        v = [f.variation for f in split]
        assert {x.aero for x in v} >= {"polynomial", "buildup"}
        assert "all_regime.yaml" in {f.path.name for f in split}  # hover, transitions both ways (to 100 ft/s)
        effectors = {x.fault[0] for x in v if x.fault}
        assert effectors & set(SURFACE_NAMES) and effectors - set(SURFACE_NAMES)  # surfaces and rotors
        assert sum(x.wind_ned_ft_s is not None for x in v) >= 4 and sum(x.turbulence is not None for x in v) >= 2
        assert {f.path.name for f in split} & {"accel_200.yaml", "cruise_climb_turn.yaml"}  # wing-borne cruise
    assert not {f.sha256 for f in s.train} & {f.sha256 for f in s.validate}
    assert b.flight_names == tuple(f.name for f in s.train) and b.racing


def test_validate_flies_the_chosen_controllers_on_the_validate_split(tmp_path):
    from guamtune.plotting.validation import plot_validation
    from guamtune.tuning.validate import validate_run

    b = _bounds(tmp_path)
    result = _run(b, tmp_path / "run")
    evaluator = AnalyticEvaluator.for_bounds(b, fail_flights=(("rob/validate/003", "kx", 0.0),))
    v = validate_run(tmp_path / "run", b, evaluator)
    unique = len({result.chosen[k] for k in result.chosen})
    assert v.flights_flown == 5 * unique
    t = v.table
    assert list(t["split"]) == ["train", "validate"] * len(result.chosen)
    assert (t.loc[t["split"] == "validate", "failed"] == 1).all()  # rob/validate/003 fails for every controller
    assert (t.loc[t["split"] == "train", ["failed", "violating"]] == 0).all().all()
    knee = result.front[result.front["eval_id"] == result.chosen["knee"]].iloc[0]
    train = t[(t["controller"] == "knee") & (t["split"] == "train")].iloc[0]
    assert train["max max_path_deviation_ft"] == pytest.approx(knee["obj.tracking"] * 50.0)
    assert train["mean control_effort_rms"] == pytest.approx(knee["obj.effort"])
    md = v.markdown.read_text()
    assert "| knee | " in md and "validate" in md and v.csv.is_file()
    assert plot_validation(t, tmp_path / "v.png").stat().st_size > 1000
    assert validate_run(tmp_path / "run", b, evaluator).flights_flown == 0  # all in validate/flights.csv already
    other = _bounds(tmp_path, SET.replace("seed: 5", "seed: 9"), "other.yaml")
    with pytest.raises(GuamtuneInputError, match="set flights differ from the search's"):
        validate_run(tmp_path / "run", other, evaluator)


def test_validate_command(tmp_path):
    b = _bounds(tmp_path)
    _run(b, tmp_path / "run")
    env = {**os.environ, "PYTHONPATH": str(FAKES.parent)}
    done = subprocess.run([sys.executable, str(FAKES), "guamtune", "validate", str(tmp_path / "run")],
                          capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "train vs validate (" in done.stdout
    assert all((tmp_path / "run" / "validate" / f"validation.{x}").is_file() for x in ("md", "csv", "png"))
    bad = subprocess.run([sys.executable, str(FAKES), "guamtune", "validate", str(tmp_path / "nothing")],
                         capture_output=True, text=True, env=env, timeout=120)
    assert bad.returncode == 2 and "not a guamtune search directory" in bad.stderr + bad.stdout
