"""Scenario files: the shipped ones load, every kind of bad input names the file, the key and the line."""

from __future__ import annotations

import math
import re
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import numpy as np
import pytest

from guamtune.errors import GuamtuneInputError
from guamtune.scenario import InitialCondition, load_scenario
from guamtune.scenario.trajectory import series_trajectory
from guamtune.simulation.effectors import Fault
from guamtune.simulation.plant import Plant
from guamtune.simulation.weather import DiscreteGust, DrydenSpec
from guamtune.trim.equilibrium import TrimResult, trim
from guamtune.units import RPM_TO_RAD_S

SCENARIOS = Path(__file__).resolve().parents[1] / "configs" / "scenarios"

BASE = """\
name: quick
initial:
  altitude_ft: 200.0
trajectory:
  type: hover_to_cruise
  cruise_speed_ft_s: 40.0
  accelerate_s: 20.0
  cruise_s: 5.0
"""


def write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def load_error(path: Path) -> str:
    """The one-paragraph message of a scenario that does not load."""
    with pytest.raises(GuamtuneInputError) as err:
        load_scenario(path)
    message = str(err.value)
    assert "\n" not in message, "one paragraph"
    return message


def error_of(path: Path) -> str:
    message = load_error(path)
    assert message.startswith(str(path)), "names the file"
    return message


# ------------------------------------------------------------------------------------------------ shipped


@pytest.mark.parametrize("name", ["all_regime", "all_regime_n7_50", "all_regime_n7_eff50", "all_regime_n9_50",
                                  "all_regime_n3_0", "hover_to_60"])
def test_shipped_scenarios_load_and_are_commented(name):
    path = SCENARIOS / f"{name}.yaml"
    s = load_scenario(path)
    assert s.name == name and s.vehicle.aero == "auto" and s.dt_s == 0.005
    assert s.duration_s == s.trajectory.duration_s
    assert sum(line.lstrip().startswith("#") for line in path.read_text().splitlines()) >= 3
    assert s.initial.u_fps == 0.0 and s.initial.altitude_ft == 200.0  # a trimmed hover


def test_shipped_all_regime_pair_differs_only_by_the_n7_fault():
    nominal = load_scenario(SCENARIOS / "all_regime.yaml")
    faulty = load_scenario(SCENARIOS / "all_regime_n7_50.yaml")
    assert nominal.trajectory.kind == "all_regime" and 240.0 <= nominal.duration_s <= 260.0
    assert dict(nominal.trajectory.parameters) == dict(faulty.trajectory.parameters)
    assert nominal.initial == faulty.initial and nominal.abort == faulty.abort and nominal.wind == faulty.wind
    assert nominal.faults == ()
    assert faulty.faults == (Fault(effector="N7", kind="scale", start_time_s=0.0, factor=0.5),)
    assert faulty.plant_options().faults == faulty.faults


@pytest.mark.parametrize("name, fault", [
    ("all_regime_n7_eff50", Fault(effector="N7", kind="effectiveness", start_time_s=0.0, factor=0.5)),
    ("all_regime_n9_50", Fault(effector="N9", kind="scale", start_time_s=0.0, factor=0.5)),
    ("all_regime_n3_0", Fault(effector="N3", kind="scale", start_time_s=0.0, factor=0.0))])
def test_shipped_fault_cases_are_all_regime_n7_50_with_another_fault(name, fault):
    paper = load_scenario(SCENARIOS / "all_regime_n7_50.yaml")
    case = load_scenario(SCENARIOS / f"{name}.yaml")
    assert dict(case.trajectory.parameters) == dict(paper.trajectory.parameters)
    assert case.initial == paper.initial and case.abort == paper.abort and case.wind == paper.wind
    assert case.vehicle == paper.vehicle and case.vehicle.slow_rotor_blending  # N3 at 0 RPM needs it
    assert case.faults == (fault,) and case.duration_s == paper.duration_s


def test_shipped_short_scenario_is_under_a_minute():
    s = load_scenario(SCENARIOS / "hover_to_60.yaml")
    assert s.duration_s < 60.0
    v = s.trajectory.velocity_ned_ft_s(s.duration_s)
    assert math.hypot(v[0], v[1]) == pytest.approx(60.0)


#: The whole-envelope scenarios: (duration range s, start and end horizontal speeds ft/s, fastest range ft/s, max bank
#: deg). Each crosses 160 ft/s, where GUAM's schedule stops the lift rotors (and restarts them on the way back).
ENVELOPE_SCENARIOS = {
    "full_envelope": ((600.0, 900.0), (0.0, 0.0), (195.0, 201.0), 20.0),
    "flight_plan_long": ((1200.0, 1800.0), (0.0, 0.0), (176.0, 187.0), 16.0),
    "cruise_climb_turn": ((60.0, 120.0), (168.0, 168.0), (167.9, 168.1), 16.0),
    "accel_200": ((60.0, 180.0), (100.0, 100.0), (199.9, 200.1), 0.1),
    "transition_climb": ((60.0, 120.0), (120.0, 180.0), (179.9, 180.1), 0.1),
    "transition_climb_12": ((60.0, 120.0), (120.0, 180.0), (179.9, 180.1), 0.1),
    "transition_descent": ((60.0, 120.0), (180.0, 120.0), (179.9, 180.1), 0.1),
}


@pytest.mark.parametrize("name", sorted(ENVELOPE_SCENARIOS))
def test_shipped_whole_envelope_scenarios_load_within_the_envelope_and_start_trimmed(name, polynomial_vehicle):
    """Loading checks the reference against the envelope (speed, climb, descent, bank); the start must trim."""
    (lo_s, hi_s), (start_fps, end_fps), (lo_fps, hi_fps), max_bank_deg = ENVELOPE_SCENARIOS[name]
    path = SCENARIOS / f"{name}.yaml"
    s = load_scenario(path)
    assert s.name == name and s.vehicle.aero == "auto" and s.dt_s == 0.005 and s.faults == ()
    assert sum(line.lstrip().startswith("#") for line in path.read_text().splitlines()) >= 3
    assert lo_s <= s.duration_s <= hi_s and s.duration_s == s.trajectory.duration_s
    t = np.linspace(0.0, s.duration_s, int(s.duration_s / 0.05) + 1)
    ref = s.trajectory.evaluate(t)
    v, a = ref.velocity_ned_ft_s, ref.acceleration_ned_ft_s2
    vh = np.hypot(v[:, 0], v[:, 1])
    assert vh[0] == pytest.approx(start_fps, abs=1e-6) and vh[-1] == pytest.approx(end_fps, abs=1e-6)
    assert lo_fps <= vh.max() <= hi_fps
    if name != "cruise_climb_turn":  # entered above the rotor stop and stays there
        assert vh.min() < 160.0 < vh.max()
    bank = np.degrees(np.arctan(np.abs(v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]) / np.maximum(vh, 1.0) / 32.174))
    assert bank.max() <= max_bank_deg
    start = trim(polynomial_vehicle, s.initial.u_fps, s.initial.w_fps, s.initial.turn_rate_rps,
                 altitude_ft=s.initial.altitude_ft)
    assert start.success and start.residual < 1e-6
    assert start.rotors_on == (s.initial.u_fps < 160.0)  # wing-borne starts are trimmed with the lift rotors stopped


def test_the_12_ft_s_climbing_transition_climbs_at_12_ft_s_through_the_rotor_stop_and_trims_along_the_way(
        polynomial_vehicle):
    s = load_scenario(SCENARIOS / "transition_climb_12.yaml")
    t = np.arange(0.0, s.duration_s + 1e-9, 2.5)
    ref = s.trajectory.evaluate(t)
    vh = np.hypot(ref.velocity_ned_ft_s[:, 0], ref.velocity_ned_ft_s[:, 1])
    stop = np.interp(160.0, vh[(t >= 10.0) & (t <= 50.0)], t[(t >= 10.0) & (t <= 50.0)])
    assert s.trajectory.evaluate(np.array([stop])).velocity_ned_ft_s[0, 2] == pytest.approx(-12.0, abs=1e-9)
    plant, seed = Plant(polynomial_vehicle), None
    for ti, p, v, u in zip(t, ref.position_ned_ft, ref.velocity_ned_ft_s, vh):
        seed = trim(polynomial_vehicle, float(u), float(v[2]), altitude_ft=float(-p[2]), initial=seed, plant=plant)
        assert seed.success and abs(np.degrees(seed.theta_rad)) < 20.0, (ti, seed.message)


def test_the_long_flight_plan_is_a_guam_plan_file_shipped_with_the_package():
    s = load_scenario(SCENARIOS / "flight_plan_long.yaml")
    plan = SCENARIOS / "flight_plan_long.json"
    assert s.trajectory.kind == "waypoints" and s.trajectory.parameters["file"] == str(plan)
    assert '"time_wpts"' in plan.read_text()
    pyproject = tomllib.loads((SCENARIOS.parents[1] / "pyproject.toml").read_text())
    package_data = pyproject["tool"]["setuptools"]["package-data"]
    assert "scenarios/*.json" in package_data["guamtune.configs"]
    alt = -s.trajectory.evaluate(np.linspace(0.0, s.duration_s, 2001)).position_ned_ft[:, 2]
    assert alt[0] == pytest.approx(100.0) and alt.max() > 2900.0 and abs(alt[-1] - 100.0) < 5.0


def test_scenario_objects_map_to_the_plant():
    path = SCENARIOS / "all_regime.yaml"
    s = load_scenario(path)
    assert s.source == path and s.wind.turbulence is None
    opts = s.plant_options()
    assert opts.propulsor_model == "ideal" and opts.wind_ned_ft_s == (0.0, 0.0, 0.0)
    stop = s.abort.stop_limits()
    assert stop.ground_contact and stop.max_abs_roll_rad == pytest.approx(math.radians(60.0))
    assert stop.max_body_rate_rad_s == pytest.approx(math.radians(120.0))
    np.testing.assert_allclose(s.initial.position_ned_ft, [0.0, 0.0, -200.0])


def test_initial_rigid_body_state_places_the_trim():
    trim_point = TrimResult(
        success=True, residual=0.0, message="", u_fps=50.0, w_fps=0.0, turn_rate_rps=0.0,
        velocity_body_ft_s=np.array([49.9, 0.0, 2.6]), rates_rad_s=np.zeros(3), phi_rad=0.0, theta_rad=0.05,
        effectors=np.zeros(13), rotors_on=True, rho_slug_ft3=0.0023769, a_fps=1116.0, cost=0.0,
    )
    s = load_scenario(SCENARIOS / "hover_to_60.yaml")
    x = s.initial.rigid_body_state(trim_point)
    np.testing.assert_allclose(x[0:3], [0.0, 0.0, -200.0])
    np.testing.assert_allclose(x[3:6], [49.9, 0.0, 2.6])


# ------------------------------------------------------------------------------------------------ the message


def test_out_of_range_message_names_file_key_path_and_line(tmp_path):
    path = write(tmp_path, BASE + "faults:\n  - effector: N7\n    kind: stuck\n    value_rpm: 1700.0\n")
    assert error_of(path) == f"{path}: key 'faults[0].value_rpm': must be between 0 and 1600, got 1700 (line 12)."


@pytest.mark.parametrize(
    "extra, expected",
    [
        ("durration_s: 10.0\n", "key 'durration_s': unknown key (keys here: "),
        ("duration_s: abc\n", "key 'duration_s': must be a number, got 'abc' (text)"),
        ("duration_s: 1e3\n", "(YAML reads this as text: write it with a dot"),
        ("dt_s: true\n", "key 'dt_s': must be a number, got true (a boolean)"),
        ("dt_s: 0.1\n", "key 'dt_s': must be above 0 and at most 0.05, got 0.1"),
        ("duration_s: .nan\n", "key 'duration_s': must be a finite number"),
        ("vehicle:\n  aero: cfd\n", "key 'vehicle.aero': must be one of auto, polynomial, buildup, got 'cfd' (text)"),
        ("vehicle:\n  propulsor_model: third_order\n", "key 'vehicle.propulsor_model': must be one of ideal"),
        ("vehicle:\n  rotor_spin: ccw\n", "key 'vehicle.rotor_spin': must be one of guam, torque_consistent"),
        ("vehicle:\n  guam_data: nowhere\n", "key 'vehicle.guam_data': no such directory"),
        ("vehicle: polynomial\n", "key 'vehicle': must be a mapping of keys, got 'polynomial' (text)"),
        ("abort:\n  min_altitude_ft: 250.0\n", "key 'initial.altitude_ft': must be above abort.min_altitude_ft (250)"),
        ("abort:\n  max_abs_roll_deg: -5.0\n", "key 'abort.max_abs_roll_deg': must be above 0"),
        ("wind:\n  steady_ned_ft_s: [1.0, 2.0]\n", "key 'wind.steady_ned_ft_s': must be a list of 3 numbers"),
        ("wind:\n  steady_ned_ft_s: [1.0, 2.0, x]\n", "key 'wind.steady_ned_ft_s[2]': must be a finite number"),
        ("wind:\n  turbulence: {intensity: extreme}\n", "key 'wind.turbulence.intensity': must be one of light, moderate, severe"),
        ("wind:\n  turbulence: {seed: -1}\n", "key 'wind.turbulence.seed': must be between 0 and"),
        ("wind:\n  turbulence: {seed: 1.5}\n", "key 'wind.turbulence.seed': must be a whole number"),
        ("faults: N7\n", "key 'faults': must be a list, got 'N7' (text)"),
        ("faults:\n  - effector: N10\n    kind: scale\n", "key 'faults[0].effector': must be one of N1, N2"),
        ("faults:\n  - effector: N7\n    kind: broken\n", "key 'faults[0].kind': must be one of scale, prescale, stuck, limits, bias"),
        ("faults:\n  - effector: N7\n    kind: scale\n", "key 'faults[0].factor' is missing: 'faults[0]' needs it"),
        ("faults:\n  - effector: N7\n    kind: scale\n    factor: 0.5\n    value_rpm: 100.0\n",
         "key 'faults[0].value_rpm': unknown key for a 'scale' fault on a rotor (keys here: effector, factor, kind, start_time_s, stop_time_s)"),
        ("faults:\n  - effector: rudder\n    kind: stuck\n    value_rpm: 100.0\n",
         "key 'faults[0].value_rpm': unknown key for a 'stuck' fault on a surface (keys here: effector, kind, start_time_s, stop_time_s, value_deg)"),
        ("faults:\n  - effector: rudder\n    kind: stuck\n    value_deg: 40.0\n",
         "key 'faults[0].value_deg': must be between -30 and 30, got 40"),
        ("faults:\n  - effector: N1\n    kind: limits\n",
         "key 'faults[0].kind': a 'limits' fault needs lower_rpm, upper_rpm or rate_limit_rpm_s"),
        ("faults:\n  - effector: N1\n    kind: limits\n    lower_rpm: 900.0\n    upper_rpm: 800.0\n",
         "key 'faults[0].upper_rpm': leaves no range"),
        ("faults:\n  - effector: N9\n    kind: limits\n    upper_rpm: 2500.0\n",
         "key 'faults[0].upper_rpm': must be between 0 and 2000"),
        ("faults:\n  - effector: N7\n    kind: scale\n    factor: 0.5\n    start_time_s: 100.0\n",
         "key 'faults[0].start_time_s': must be between 0 and 30, got 100"),
        ("faults:\n  - {effector: N7, kind: scale, factor: 0.5}\n  - {effector: N7, kind: scale, factor: 0.2}\n",
         "key 'faults[1].kind': a second 'scale' fault on N7 (the first is faults[0])"),
        ("faults:\n  - [N7, scale]\n", "key 'faults[0]': must be a mapping of keys"),
        ("faults:\n  - {effector: N7, kind: scale, factor: -1.0}\n",
         "key 'faults[0].factor': must be at least 0 on a propulsor, got -1 (a rotor does not turn backwards; "
         "control reversal, factor -1, is for the surfaces)"),
        ("faults:\n  - {effector: N9, kind: prescale, factor: -0.5}\n", "key 'faults[0].factor': must be at least 0"),
        ("faults:\n  - {effector: rudder, kind: prescale, factor: .inf}\n",
         "key 'faults[0].factor': must be a finite number"),
        ("faults:\n  - {effector: rudder, kind: stuck, start_time_s: 10.0, stop_time_s: 5.0}\n",
         "key 'faults[0].stop_time_s': must be after start_time_s (10), got 5"),
        ("faults:\n  - {effector: rudder, kind: bias}\n", "key 'faults[0].offset_deg' is missing"),
        ("faults:\n  - {effector: rudder, kind: bias, offset_deg: 70.0}\n",
         "key 'faults[0].offset_deg': must be between -60 and 60, got 70"),
        ("faults:\n  - {effector: N2, kind: bias, offset_deg: 5.0}\n",
         "key 'faults[0].offset_rpm' is missing"),  # a rotor's bias is in rpm
    ],
)
def test_bad_values_are_reported_with_their_key(tmp_path, extra, expected):
    path = write(tmp_path, BASE + extra)
    assert expected in error_of(path)


@pytest.mark.parametrize(
    "text, expected",
    [
        ("name: x\ninitial: [1, 2\n", "YAML syntax error at line"),
        ("name: x\n  bad: indent\n", "YAML syntax error at line 2"),
        ("- a\n- b\n", "a scenario file must be a mapping of keys, got a list of 2"),
        ("", "a scenario file must be a mapping of keys, got nothing (null)"),
        ("name: x\ninitial: {altitude_ft: 200.0}\n", "key 'trajectory' is missing: the file needs it"),
        ("name: x\ntrajectory: {type: hover_to_cruise}\n", "key 'initial' is missing"),
        ("name: a\nname: b\n", "key 'name' is given twice (line 2): keep one"),
        ("name: ''\n" + BASE.split("\n", 1)[1], "key 'name': must not be empty"),
    ],
)
def test_malformed_documents(tmp_path, text, expected):
    path = write(tmp_path, text)
    assert expected in error_of(path)


def test_missing_and_unreadable_files(tmp_path):
    assert error_of(tmp_path / "nope.yaml") == f"{tmp_path / 'nope.yaml'}: no such scenario file."
    assert "is a directory" in error_of(tmp_path)


# ------------------------------------------------------------------------------------------------ trajectory keys


@pytest.mark.parametrize(
    "trajectory, expected",
    [
        ("  type: spline\n", "key 'trajectory.type': must be one of all_regime, hover_to_cruise, cruise_climbing_turn, bezier, csv"),
        ("  type: all_regime\n  radius: 1000.0\n", "key 'trajectory.radius': unknown key for trajectory type 'all_regime'"),
        ("  type: all_regime\n  radius_ft: 50.0\n", "key 'trajectory.radius_ft': must be between 200 and 20000, got 50"),
        ("  type: all_regime\n  turn: up\n", "key 'trajectory.turn': must be one of right, left"),
        ("  type: all_regime\n  climb_rate_ft_s: 14.0\n", "key 'trajectory.climb_rate_ft_s': must be above 0 and at most 13"),
        ("  type: all_regime\n  low_speed_ft_s: 85.0\n", "key 'trajectory.transition_speed_ft_s': must be above low_speed_ft_s (85)"),
        ("  type: all_regime\n  accelerate_s: 1.0\n", "key 'trajectory.accelerate_s': 1 s is too short"),
        ("  type: all_regime\n  descent_rate_ft_s: 11.0\n",
         "key 'trajectory.type': the reference descends to -346.0 ft at t = 236.00 s, not above abort.min_altitude_ft (0)"),
        ("  type: cruise_climbing_turn\n  speed_ft_s: 200.0\n  radius_ft: 500.0\n",
         "key 'trajectory.type': the reference needs a 68.1 deg bank"),
        ("  type: hover_to_cruise\n  radius_ft: null\n  cruise_speed_ft_s: 250.0\n",
         "key 'trajectory.cruise_speed_ft_s': must be above 0 and at most 223.8"),
    ],
)
def test_bad_trajectory_keys(tmp_path, trajectory, expected):
    path = write(tmp_path, "initial:\n  altitude_ft: 200.0\ntrajectory:\n" + trajectory)
    assert expected in error_of(path)


def test_designed_trajectories_need_an_altitude(tmp_path):
    path = write(tmp_path, "initial:\n  heading_deg: 10.0\ntrajectory:\n  type: all_regime\n")
    assert "key 'initial.altitude_ft': is needed: trajectory type 'all_regime' starts at the initial position" in error_of(path)


def test_the_initial_condition_defaults_to_the_reference_and_must_agree_with_it(tmp_path):
    cruise = ("initial:\n  altitude_ft: 300.0\n  heading_deg: 90.0\n{extra}"
              "trajectory:\n  type: cruise_climbing_turn\n  speed_ft_s: 120.0\n")
    s = load_scenario(write(tmp_path, cruise.format(extra="")))
    assert s.initial.u_fps == pytest.approx(120.0) and s.initial.w_fps == 0.0 and s.initial.turn_rate_rps == 0.0
    assert s.initial.heading_rad == pytest.approx(math.pi / 2)
    assert s.trajectory.velocity_ned_ft_s(0.0)[1] == pytest.approx(120.0)  # east
    s = load_scenario(write(tmp_path, cruise.format(extra="  u_fps: 120.5\n")))
    assert s.initial.u_fps == 120.5
    message = error_of(write(tmp_path, cruise.format(extra="  u_fps: 100.0\n")))
    assert "key 'initial.u_fps': 100 does not match the reference at t = 0 (120.000, within 1); leave it out" in message
    message = error_of(write(tmp_path, cruise.format(extra="  turn_rate_deg_s: 3.0\n")))
    assert "key 'initial.turn_rate_deg_s': 3 does not match the reference at t = 0 (0.000, within 0.5)" in message


def test_bezier_scenario(tmp_path):
    text = """\
    initial:
      heading_deg: 0.0
    trajectory:
      type: bezier
      waypoints:
        - {t_s: 0.0, north_ft: 10.0, east_ft: 20.0, altitude_ft: 150.0}
        - {t_s: 20.0, north_ft: 400.0, east_ft: 20.0, altitude_ft: 170.0, velocity_ned_ft_s: [30.0, 0.0, -1.0]}
        - {t_s: 40.0, north_ft: 900.0, east_ft: 300.0, altitude_ft: 170.0}
    """
    s = load_scenario(write(tmp_path, text))
    assert s.trajectory.kind == "bezier" and s.duration_s == 40.0
    assert s.initial.position_ne_ft == (10.0, 20.0) and s.initial.altitude_ft == 150.0 and s.initial.u_fps == 0.0
    np.testing.assert_allclose(s.trajectory.velocity_ned_ft_s(20.0), [30.0, 0.0, -1.0])
    assert s.trajectory.parameters["waypoints"][1]["t_s"] == 20.0
    assert "key 'initial.altitude_ft': the reference starts at north 10.0 ft, east 20.0 ft, altitude 150.0 ft" in error_of(
        write(tmp_path, text.replace("heading_deg: 0.0", "altitude_ft: 100.0"))
    )
    assert "key 'trajectory.waypoints[0].t_s': the first waypoint must be at 0 s" in error_of(
        write(tmp_path, text.replace("{t_s: 0.0,", "{t_s: 1.0,"))
    )
    assert "key 'trajectory.waypoints[2].t_s': must be after the previous waypoint's (20 s)" in error_of(
        write(tmp_path, text.replace("{t_s: 40.0,", "{t_s: 20.0,"))
    )
    assert "key 'trajectory.waypoints[1].east_ft' is missing" in error_of(
        write(tmp_path, text.replace("north_ft: 400.0, east_ft: 20.0,", "north_ft: 400.0,"))
    )


def test_csv_scenario_reads_its_file_relative_to_the_scenario(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    t = np.linspace(0.0, 30.0, 31)
    rows = "\n".join(f"{ti},{20.0 * ti},{0.0},{-100.0 - 0.1 * ti}" for ti in t)
    (data / "ref.csv").write_text("t,x,y,z\n" + rows + "\n")
    text = "initial: {heading_deg: 0.0}\ntrajectory:\n  type: csv\n  file: data/ref.csv\n"
    s = load_scenario(write(tmp_path, text))
    assert s.trajectory.kind == "csv" and s.duration_s == 30.0
    assert s.initial.u_fps == pytest.approx(20.0) and s.initial.w_fps == pytest.approx(-0.1)
    np.testing.assert_allclose(s.trajectory.position_ned_ft(15.0), [300.0, 0.0, -101.5], atol=1e-9)

    def bad(content: str) -> str:
        (data / "ref.csv").write_text(content)
        return error_of(write(tmp_path, text))

    assert "key 'trajectory.file':" in bad("t,x,y\n0,0,0\n")
    assert "the header must be 't,x,y,z' or 't,x,y,z,psi'" in bad("t,x,y\n0,0,0\n")
    assert "line 3, column 'y': not a number: 'abc'" in bad("t,x,y,z\n0,0,0,-100\n1,20,abc,-100\n")
    assert "line 3: 3 values, the header has 4" in bad("t,x,y,z\n0,0,0,-100\n1,20,0\n")
    assert "line 4: times must increase" in bad("t,x,y,z\n0,0,0,-100\n1,20,0,-100\n1,40,0,-100\n")
    assert "the first time must be 0, got 1" in bad("t,x,y,z\n1,0,0,-100\n2,20,0,-100\n")
    assert "needs at least two rows of data" in bad("t,x,y,z\n0,0,0,-100\n")
    assert "line 2, column 'z': not finite: 'nan'" in bad("t,x,y,z\n0,0,0,nan\n1,20,0,-100\n")
    (data / "ref.csv").unlink()
    assert "ref.csv: no such file" in error_of(write(tmp_path, text))


def csv_scenario(tmp_path: Path, rows: str, header: str = "t,x,y,z", extra: str = "") -> Path:
    """A CSV reference ``ref.csv`` and a scenario ``s.yaml`` flying it (``extra``: more trajectory keys)."""
    (tmp_path / "ref.csv").write_text(f"{header}\n{rows}\n")
    return write(tmp_path, f"initial: {{heading_deg: 0.0}}\ntrajectory:\n  type: csv\n  file: ref.csv\n{extra}")


#: An L: north at 20 ft/s sampled every second for 10 s, then a straight leg east (north = 200 ft) sampled
#: every 10 s.
L_ROWS = "\n".join([f"{t},{20.0 * t},0,-200" for t in range(11)] + [f"{t},200,{20.0 * (t - 10)},-200" for t in (20, 30, 40)])


def test_sparse_csv_waypoints_on_a_straight_leg_do_not_swerve(tmp_path):
    t = np.linspace(10.0, 40.0, 3001)  # the straight leg east, at north = 200 ft
    rows = np.array([[float(v) for v in line.split(",")] for line in L_ROWS.splitlines()])

    def deviation_ft(interpolation: str) -> float:  # the corner itself is too tight to fly: no envelope check here
        curve = series_trajectory(rows[:, 0], rows[:, 1:], interpolation=interpolation)
        return float(np.max(np.abs(curve.position_ned_ft(t)[:, 0] - 200.0)))

    assert deviation_ft("pchip") < 0.5
    assert deviation_ft("cubic") > 20.0 and deviation_ft("akima") > 5.0  # both swing past the corner
    s = load_scenario(csv_scenario(tmp_path, L_ROWS))  # pchip slows into the corner: flyable
    assert s.trajectory.parameters["interpolation"] == "pchip"  # the default
    linear = load_scenario(csv_scenario(tmp_path, L_ROWS, extra="  interpolation: linear\n")).trajectory
    data = np.loadtxt(tmp_path / "ref.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(linear.position_ned_ft(data[:, 0]), data[:, 1:], atol=1e-9)  # every waypoint
    ref = linear.evaluate(np.array([4.5, 15.0, 25.0]))  # between them: straight, at the segment's speed
    np.testing.assert_allclose(ref.position_ned_ft, [[90.0, 0.0, -200.0], [200.0, 100.0, -200.0],
                                                     [200.0, 300.0, -200.0]], atol=1e-9)
    np.testing.assert_allclose(ref.velocity_ned_ft_s, [[20.0, 0.0, 0.0], [0.0, 20.0, 0.0], [0.0, 20.0, 0.0]])
    assert np.all(ref.acceleration_ned_ft_s2 == 0.0) and np.all(ref.heading_rate_rad_s == 0.0)
    assert deviation_ft("linear") == 0.0


def test_an_unknown_interpolation_names_file_key_and_line(tmp_path):
    path = csv_scenario(tmp_path, L_ROWS, extra="  interpolation: spline\n")
    assert error_of(path) == (f"{path}: key 'trajectory.interpolation': must be one of pchip, akima, linear, cubic, "
                              "got 'spline' (text) (line 5).")
    proc = subprocess.run([sys.executable, "-m", "guamtune.cli.main", "evaluate", "rslqr", "--scenario", str(path),
                           "--out", str(tmp_path / "out")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "key 'trajectory.interpolation': must be one of pchip, akima, linear, cubic" in proc.stderr
    assert str(path) in proc.stderr and "(line 5)" in proc.stderr


@pytest.mark.parametrize(
    "rows, extra, expected",
    [
        # level for 12.5 s, then climbing 187.5 ft in 7.5 s
        ("0,0,0,-200\n10,0,0,-200\n12.5,0,0,-200\n20,0,0,-387.5", "  interpolation: linear\n",
         "the reference's climb rate reaches 25.00 ft/s at t = 12.50 s, beyond the envelope (13.00 ft/s)"),
        ("0,0,0,-300\n10,0,0,-300\n20,0,0,-150", "  interpolation: linear\n",
         "the reference's descent rate reaches 15.00 ft/s at t = 10.00 s, beyond the envelope (13.00 ft/s)"),
        ("0,0,0,-200\n10,0,0,-200\n20,3000,0,-200", "  interpolation: linear\n",
         "the reference reaches 300.0 ft/s at t = 10.00 s, beyond the envelope (223.8 ft/s)"),
    ],
)
def test_a_csv_reference_outside_the_envelope_is_rejected_naming_the_file_and_the_time(tmp_path, rows, extra, expected):
    message = error_of(csv_scenario(tmp_path, rows, extra=extra))
    assert f"key 'trajectory.file': {tmp_path / 'ref.csv'}: {expected}" in message


@pytest.mark.parametrize("interpolation", ["akima", "pchip", "cubic"])
def test_a_csv_turn_too_tight_for_the_bank_limit_is_rejected(tmp_path, interpolation):
    # a circle of 300 ft radius at 80 ft/s needs a 33.6 deg bank; pchip's peaks higher, where it flattens a coordinate
    rows = "\n".join(f"{t},{300 * math.sin(t / 3.75):.6f},{300 * (1 - math.cos(t / 3.75)):.6f},-200" for t in range(31))
    message = error_of(csv_scenario(tmp_path, rows, extra=f"  interpolation: {interpolation}\n"))
    found = re.search(r"key 'trajectory.file': .*ref\.csv: the reference needs a ([0-9.]+) deg bank at t = [0-9.]+ s "
                      r"\(at most 30\)", message)
    assert found and float(found.group(1)) > 33.0, message
    # twice the radius, an 18.3 deg bank: the spline follows it; pchip, as documented, triples its peak bank
    rows = "\n".join(f"{t},{600 * math.sin(t / 7.5):.6f},{600 * (1 - math.cos(t / 7.5)):.6f},-200" for t in range(31))
    path = csv_scenario(tmp_path, rows, extra=f"  interpolation: {interpolation}\n")
    if interpolation != "pchip":
        assert load_scenario(path).trajectory.parameters["interpolation"] == interpolation
    else:
        assert "the reference needs a 45.8 deg bank" in error_of(path)


def starting_at(tmp_path: Path, u_fps: float) -> Path:
    """A CSV reference flying north at ``u_fps`` on heading 0 (its own column): backwards when negative."""
    rows = "\n".join(f"{t},{u_fps * t!r},0,-200,0" for t in range(21))
    return csv_scenario(tmp_path, rows, header="t,x,y,z,psi")


def test_a_reference_starting_within_the_rest_tolerance_of_rest_starts_from_rest(tmp_path, polynomial_vehicle):
    for u_fps in (-1e-60, -0.008):
        s = load_scenario(starting_at(tmp_path, u_fps))
        assert s.trajectory.velocity_ned_ft_s(0.0)[0] == pytest.approx(u_fps, rel=1e-9)
        assert s.initial == InitialCondition(0.0, 0.0, 0.0, 200.0, 0.0, (0.0, 0.0))
    start = trim(polynomial_vehicle, s.initial.u_fps, s.initial.w_fps, s.initial.turn_rate_rps,
                 altitude_ft=s.initial.altitude_ft)
    assert start.success and start.residual < 1e-6


@pytest.mark.parametrize("u_fps, shown", [(-3.0, "-3.0000"), (-0.1, "-0.1000")])
def test_a_reference_starting_backwards_is_rejected_showing_the_digits(tmp_path, u_fps, shown):
    message = error_of(starting_at(tmp_path, u_fps))
    assert (f"key 'trajectory.file': {tmp_path / 'ref.csv'}: the reference starts outside the trim envelope: "
            f"u = {shown} ft/s is below 0 (flying backwards; within 0.05 ft/s of 0 is rest)") in message


def test_guam_data_is_resolved_against_the_scenario_file(tmp_path):
    (tmp_path / "guam").mkdir()
    s = load_scenario(write(tmp_path, BASE + "vehicle:\n  aero: polynomial\n  guam_data: guam\n"))
    assert s.vehicle.aero == "polynomial" and s.vehicle.guam_data == tmp_path / "guam"


def test_rotor_spin_defaults_to_guams_and_is_read(tmp_path):
    assert load_scenario(SCENARIOS / "all_regime.yaml").vehicle.rotor_spin == "guam"
    s = load_scenario(write(tmp_path, BASE + "vehicle:\n  rotor_spin: torque_consistent\n"))
    assert s.vehicle.rotor_spin == "torque_consistent"


def test_fault_units_are_converted_to_the_plants(tmp_path):
    text = BASE + """\
faults:
  - {effector: N3, kind: stuck, value_rpm: 800.0, start_time_s: 2.0}
  - {effector: N5, kind: stuck}
  - {effector: left_elevator, kind: limits, lower_deg: -10.0, upper_deg: 12.0, rate_limit_deg_s: 50.0}
  - {effector: N9, kind: limits, rate_limit_rpm_s: 300.0}
wind:
  steady_ned_ft_s: [5.0, -3.0, 0.0]
  turbulence: {model: dryden, intensity: moderate, seed: 7}
"""
    s = load_scenario(write(tmp_path, text))
    stuck, held, limits, pusher = s.faults
    assert stuck == Fault("N3", "stuck", 2.0, value=800.0 * RPM_TO_RAD_S)
    assert held == Fault("N5", "stuck", 0.0, value=None)
    assert limits.lower == pytest.approx(math.radians(-10.0)) and limits.upper == pytest.approx(math.radians(12.0))
    assert limits.rate_limit == pytest.approx(math.radians(50.0))
    assert pusher.rate_limit == pytest.approx(300.0 * RPM_TO_RAD_S) and pusher.lower is None
    assert s.plant_options().wind_ned_ft_s == (5.0, -3.0, 0.0)
    assert s.wind.turbulence.seed == 7 and s.wind.turbulence.wind_speed_20ft_kt == 30.0


def test_wind_gusts_and_turbulence_keys(tmp_path):
    text = BASE + """\
wind:
  steady_ned_ft_s: [0.0, 5.0, 0.0]
  gusts:
    - {start_time_s: 2.0, duration_s: 4.0, amplitude_ned_ft_s: [0.0, 0.0, -8.0]}
  turbulence: {intensity: severe, seed: 3, specification: mil-f-8785c, span_ft: 40.0}
"""
    s = load_scenario(write(tmp_path, text))
    assert s.wind.gusts == (DiscreteGust(2.0, 4.0, (0.0, 0.0, -8.0)),)
    np.testing.assert_allclose(s.wind.field.ned_at([4.0, 10.0]), [[0.0, 5.0, -8.0], [0.0, 5.0, 0.0]], atol=1e-12)
    gen = s.wind.turbulence.generator(s.dt_s, vehicle_span_ft=47.5)
    assert (gen.spec, gen.seed, gen.dt_s, gen.span_ft) == (DrydenSpec("severe"), 3, 0.005, 40.0)
    plain = load_scenario(write(tmp_path, BASE + "wind:\n  turbulence: {seed: 2}\n")).wind
    assert plain.gusts == () and plain.turbulence.specification == "mil-f-8785c"
    assert plain.turbulence.generator(0.005, vehicle_span_ft=47.5).span_ft == 47.5  # the vehicle's


@pytest.mark.parametrize(
    "wind, expected",
    [
        ("turbulence: {specification: mil-hdbk-1797}",
         "key 'wind.turbulence.specification': must be one of mil-f-8785c, got 'mil-hdbk-1797' (text)"),
        ("turbulence: {model: von_karman}", "key 'wind.turbulence.model': must be one of dryden"),
        ("turbulence: {span_ft: 0.0}", "key 'wind.turbulence.span_ft': must be above 0"),
        ("gusts: {start_time_s: 1.0}", "key 'wind.gusts': must be a list"),
        ("gusts: [{start_time_s: 1.0, amplitude_ned_ft_s: [1.0, 0.0, 0.0]}]",
         "key 'wind.gusts[0].duration_s' is missing"),
        ("gusts: [{start_time_s: 1.0, duration_s: 0.0, amplitude_ned_ft_s: [1.0, 0.0, 0.0]}]",
         "key 'wind.gusts[0].duration_s': must be above 0"),
        ("gusts: [{start_time_s: 1.0e+4, duration_s: 1.0, amplitude_ned_ft_s: [1.0, 0.0, 0.0]}]",
         "key 'wind.gusts[0].start_time_s': must be at least 0 and below"),
        ("gusts: [{start_time_s: 1.0, duration_s: 1.0, amplitude_ned_ft_s: [1.0, 0.0]}]",
         "key 'wind.gusts[0].amplitude_ned_ft_s': must be a list of 3 numbers"),
        ("gusts: [{start_time_s: 1.0, duration_s: 1.0, amplitude_ned_ft_s: [1.0, 0.0, 200.0]}]",
         "key 'wind.gusts[0].amplitude_ned_ft_s[2]': must be between -150 and 150"),
        ("gusts: [{start_time_s: 1.0, duration_s: 1.0, amplitude_ned_ft_s: [1.0, 0.0, 0.0], shape: sine}]",
         "key 'wind.gusts[0].shape': unknown key"),
    ],
)
def test_bad_wind_keys_are_named(tmp_path, wind, expected):
    assert expected in error_of(write(tmp_path, BASE + f"wind:\n  {wind}\n"))


def test_an_unknown_turbulence_specification_exits_2(tmp_path):
    path = write(tmp_path, BASE + "wind:\n  turbulence:\n    specification: mil-hdbk-1797\n")
    proc = subprocess.run([sys.executable, "-m", "guamtune.cli.main", "evaluate", "rslqr", "--scenario", str(path),
                           "--out", str(tmp_path / "out")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert f"{path}: key 'wind.turbulence.specification': must be one of mil-f-8785c" in proc.stderr
    assert "(line 11)" in proc.stderr


def test_faults_in_guams_terms_are_read(tmp_path):
    text = BASE + """\
faults:
  - {effector: left_elevator, kind: scale, factor: -1.0, start_time_s: 2.0}
  - {effector: N9, kind: prescale, factor: 0.78}
  - {effector: N7, kind: scale, factor: 1.2, start_time_s: 5.0, stop_time_s: 25.0}
  - {effector: rudder, kind: bias, offset_deg: -4.0, stop_time_s: 8.0}
  - {effector: N2, kind: bias, offset_rpm: -100.0}
"""
    reversal, prescale, ended, bias, rotor_bias = load_scenario(write(tmp_path, text)).faults
    assert reversal == Fault("left_elevator", "scale", 2.0, factor=-1.0, stop_time_s=math.inf)
    assert prescale == Fault("N9", "prescale", 0.0, factor=0.78)
    assert ended == Fault("N7", "scale", 5.0, factor=1.2, stop_time_s=25.0)
    assert bias.offset == pytest.approx(math.radians(-4.0)) and bias.stop_time_s == 8.0
    assert rotor_bias.offset == pytest.approx(-100.0 * RPM_TO_RAD_S)


def test_a_bad_fault_exits_with_code_2_naming_key_and_line(tmp_path):
    path = write(tmp_path, BASE + "faults:\n  - effector: N9\n    kind: prescale\n    factor: -0.78\n")
    proc = subprocess.run([sys.executable, "-m", "guamtune.cli.main", "evaluate", "rslqr", "--scenario", str(path),
                           "--out", str(tmp_path / "out")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "key 'faults[0].factor': must be at least 0 on a propulsor, got -0.78" in proc.stderr
    assert str(path) in proc.stderr and "(line 12)" in proc.stderr


def test_a_wind_that_leaves_the_start_outside_the_trim_envelope_is_refused(tmp_path):
    """The initial trim is through the air: a hover in a 15 kt tailwind would fly backwards at 25.3 ft/s, beyond
    the hover model's -5.1 kt; a 5 ft/s tailwind is within it."""
    message = error_of(write(tmp_path, BASE + "wind:\n  steady_ned_ft_s: [25.3, 0.0, 0.0]\n"))
    assert "key 'wind.steady_ned_ft_s'" in message and "u = -25.30" in message and "-5.1 kt" in message
    light = load_scenario(write(tmp_path, BASE + "wind:\n  steady_ned_ft_s: [5.0, 0.0, 0.0]\n"))
    np.testing.assert_allclose(light.initial.air_velocity_heading_ft_s(light.wind.field.ned_at(0.0)[0]),
                               [-5.0, 0.0, 0.0])
    side = load_scenario(write(tmp_path, BASE + "wind:\n  steady_ned_ft_s: [0.0, -25.3, 3.0]\n"))  # heading north
    np.testing.assert_allclose(side.initial.air_velocity_heading_ft_s(side.wind.steady_ned_ft_s), [0.0, 25.3, -3.0])
