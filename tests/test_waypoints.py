"""GUAM's piecewise-Bernstein waypoint plans: the segments against hand-worked Hermite quintics, the YAML and JSON
readers (our keys and GUAM's), and bad input named by file, key and line."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from guamtune.errors import GuamtuneInputError
from guamtune.scenario import load_scenario, waypoint_trajectory
from test_scenario import load_error as error_of  # a plan file's errors name the plan, not the scenario
from test_scenario import write

GUAMTUNE = Path(sys.executable).parent / "guamtune"


def pva(trajectory, t, axis: int) -> np.ndarray:
    """Position, velocity and acceleration of one NED axis at times ``t``: shape (len(t), 3)."""
    r = trajectory.evaluate(np.asarray(t, dtype=float))
    return np.stack([r.position_ned_ft[:, axis], r.velocity_ned_ft_s[:, axis], r.acceleration_ned_ft_s2[:, axis]], 1)


def still(n: int, value: float = 0.0) -> np.ndarray:
    return np.array([[value, 0.0, 0.0]] * n)


def quintic(t0: float, t1: float, start: tuple[float, float, float], end: tuple[float, float, float]) -> np.ndarray:
    """Coefficients ``c`` of ``p(t) = sum c_k (t - t0)^k`` matching [p, v, a] at both ends: the 6 x 6 system."""
    h = t1 - t0
    rows = []
    for tau in (0.0, h):
        rows.append([tau**k for k in range(6)])
        rows.append([k * tau ** (k - 1) if k >= 1 else 0.0 for k in range(6)])
        rows.append([k * (k - 1) * tau ** (k - 2) if k >= 2 else 0.0 for k in range(6)])
    return np.linalg.solve(np.array(rows), np.array([*start, *end], dtype=float))


def quintic_pva(c: np.ndarray, t0: float, t: np.ndarray) -> np.ndarray:
    tau = np.asarray(t, dtype=float) - t0
    p = sum(c[k] * tau**k for k in range(6))
    v = sum(k * c[k] * tau ** (k - 1) for k in range(1, 6))
    a = sum(k * (k - 1) * c[k] * tau ** (k - 2) for k in range(2, 6))
    return np.stack([p, v, a], axis=1)


# ------------------------------------------------------------------------------------------------ the segments


def test_a_rest_to_rest_segment_is_the_minimum_jerk_quintic():
    t = np.array([0.0, 10.0])
    traj = waypoint_trajectory([t, t, t], [np.array([[0.0, 0, 0], [100.0, 0, 0]]), still(2), still(2, -200.0)])
    for ti in (2.5, 5.0, 7.5):
        s = ti / 10.0
        expected = [100.0 * (10 * s**3 - 15 * s**4 + 6 * s**5),
                    100.0 * (30 * s**2 - 60 * s**3 + 30 * s**4) / 10.0,
                    100.0 * (60 * s - 180 * s**2 + 120 * s**3) / 100.0]
        np.testing.assert_allclose(pva(traj, [ti], 0)[0], expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(pva(traj, [2.5, 5.0, 7.5], 2)[:, 0], -200.0, rtol=0, atol=1e-9)
    assert traj.kind == "waypoints" and traj.duration_s == 10.0


def test_segments_with_moving_ends_are_the_quintics_solved_by_hand_and_join_c2():
    t = np.array([0.0, 4.0, 10.0])
    north = np.array([[0.0, 20.0, 1.0], [120.0, 35.0, -2.0], [300.0, 25.0, 0.5]])
    east = np.array([[5.0, -3.0, 0.0], [-10.0, 4.0, 0.8], [30.0, 10.0, -1.0]])
    down = np.array([[-300.0, 0.0, 0.0], [-320.0, -7.0, 0.3], [-350.0, 0.0, 0.0]])
    traj = waypoint_trajectory([t, t, t], [north, east, down])
    for axis, rows in enumerate((north, east, down)):
        for i in range(2):
            c = quintic(t[i], t[i + 1], rows[i], rows[i + 1])
            ts = np.linspace(t[i], t[i + 1], 7)[1:-1]
            np.testing.assert_allclose(pva(traj, ts, axis), quintic_pva(c, t[i], ts), rtol=0, atol=1e-9)
        # continuity: from either side of the inner waypoint, p, v, a approach its row (jerk x 1e-9 s apart)
        for side in (-1e-9, 1e-9):
            np.testing.assert_allclose(pva(traj, [4.0 + side], axis)[0], rows[1], rtol=0, atol=1e-6)
        np.testing.assert_allclose(pva(traj, t, axis), rows, rtol=0, atol=1e-9)


def test_each_axis_has_its_own_times():
    """North in one segment, down in three: the union of the breakpoints splits north without changing it."""
    north = waypoint_trajectory([np.array([0.0, 10.0])] * 3,
                                [np.array([[0.0, 0, 0], [100.0, 0, 0]]), still(2), still(2, -200.0)])
    td = np.array([0.0, 3.0, 6.5, 10.0])
    down = np.array([[-200.0, 0.0, 0.0], [-210.0, -5.0, 0.0], [-230.0, -4.0, 1.0], [-240.0, 0.0, 0.0]])
    traj = waypoint_trajectory([np.array([0.0, 10.0]), np.array([0.0, 10.0]), td],
                               [np.array([[0.0, 0, 0], [100.0, 0, 0]]), still(2), down])
    np.testing.assert_array_equal(traj.table.x, td)
    ts = np.linspace(0.0, 10.0, 41)
    np.testing.assert_allclose(pva(traj, ts, 0), pva(north, ts, 0), rtol=0, atol=1e-9)
    np.testing.assert_allclose(pva(traj, td, 2), down, rtol=0, atol=1e-9)
    c = quintic(3.0, 6.5, down[1], down[2])
    np.testing.assert_allclose(pva(traj, [4.0, 5.5], 2), quintic_pva(c, 3.0, [4.0, 5.5]), rtol=0, atol=1e-9)


def test_a_heading_axis_is_flown_as_given_else_the_heading_follows_the_velocity():
    t = np.array([0.0, 10.0])
    east = np.array([[0.0, 0.0, 0.0], [500.0, 50.0, 0.0]])
    plan = [t, t, t], [still(2), east, still(2, -100.0)]
    follows = waypoint_trajectory(*plan, heading0_rad=0.3)
    assert follows.heading_rad(0.0) == pytest.approx(0.3) and follows.heading_rad(9.0) == pytest.approx(math.pi / 2)
    heading = np.array([[0.0, 0.0, 0.0], [0.5, 0.1, 0.0]])
    given = waypoint_trajectory([t, t, t, t], [still(2), east, still(2, -100.0), heading])
    c = quintic(0.0, 10.0, heading[0], heading[1])
    assert given.heading_rad(4.0) == pytest.approx(quintic_pva(c, 0.0, [4.0])[0, 0], abs=1e-12)
    assert given.heading_rate_rad_s(4.0) == pytest.approx(quintic_pva(c, 0.0, [4.0])[0, 1], abs=1e-12)


@pytest.mark.parametrize("times, rows, expected", [
    ([[0.0, 5.0, 5.0]] * 3, [still(3)] * 3, "from 0 and increasing"),
    ([[0.0, 5.0]] * 3, [still(2), still(2), np.zeros((2, 2))], "one row of 3 per time"),
    ([[0.0, 5.0], [0.0, 5.0], [0.0, 6.0]], [still(2)] * 3, "must end at the same time"),
    ([[0.0, 5.0]] * 2, [still(2)] * 2, "3 axes"),
])
def test_the_builder_refuses_malformed_plans(times, rows, expected):
    with pytest.raises(ValueError, match=expected):
        waypoint_trajectory([np.array(t) for t in times], rows)


# ------------------------------------------------------------------------------------------------ the readers

INLINE = """\
initial: {heading_deg: 0.0}
trajectory:
  type: waypoints
  time_s: [0.0, 10.0, 20.0]
  north_ft:
    - [0.0, 0.0, 0.0]
    - [100.0, 20.0, 0.0]
    - [400.0, 30.0, 0.0]
  east_ft: [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
  down_ft: [[-200.0, 0.0, 0.0], [-200.0, 0.0, 0.0], [-210.0, -1.0, 0.0]]
"""


def test_an_inline_plan_starts_where_it_says_and_passes_through_its_rows(tmp_path):
    s = load_scenario(write(tmp_path, INLINE))
    assert s.trajectory.kind == "waypoints" and s.duration_s == 20.0
    assert s.initial.altitude_ft == 200.0 and s.initial.u_fps == 0.0
    np.testing.assert_allclose(s.trajectory.evaluate(10.0).velocity_ned_ft_s, [20.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(s.trajectory.evaluate(20.0).position_ned_ft, [400.0, 0.0, -210.0], atol=1e-9)


def test_per_axis_times_and_a_heading_axis_in_degrees(tmp_path):
    text = """\
    initial: {altitude_ft: 200.0}
    trajectory:
      type: waypoints
      time_s: {north: [0.0, 10.0], east: [0.0, 4.0, 10.0], down: [0.0, 10.0], heading: [0.0, 10.0]}
      north_ft: [[0.0, 0.0, 0.0], [100.0, 0.0, 0.0]]
      east_ft: [[0.0, 0.0, 0.0], [8.0, 3.0, 0.0], [30.0, 0.0, 0.0]]
      down_ft: [[-200.0, 0.0, 0.0], [-200.0, 0.0, 0.0]]
      heading_deg: [[0.0, 0.0, 0.0], [90.0, 0.0, 0.0]]
    """
    s = load_scenario(write(tmp_path, text))
    np.testing.assert_array_equal(s.trajectory.table.x, [0.0, 4.0, 10.0])
    np.testing.assert_allclose(s.trajectory.evaluate(4.0).position_ned_ft[1], 8.0, atol=1e-9)
    assert s.trajectory.heading_rad(5.0) == pytest.approx(math.pi / 4, abs=1e-12)  # the minimum-jerk midpoint
    assert s.trajectory.heading_rad(10.0) == pytest.approx(math.pi / 2, abs=1e-12)


def test_a_plan_file_in_guams_keys_as_json_and_in_ours_as_yaml(tmp_path):
    plan = {"waypoints": {"x": [[0.0, 0.0, 0.0], [100.0, 20.0, 0.0], [400.0, 30.0, 0.0]],
                          "y": [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
                          "z": [[-200.0, 0.0, 0.0], [-200.0, 0.0, 0.0], [-210.0, -1.0, 0.0]]},
            "time_wpts": {"x": [0.0, 10.0, 20.0], "y": [0.0, 20.0], "z": [0.0, 10.0, 20.0]}}
    (tmp_path / "plans").mkdir()
    (tmp_path / "plans" / "plan.json").write_text(json.dumps(plan, indent=1))
    s = load_scenario(write(tmp_path, "trajectory: {type: waypoints, file: plans/plan.json}\ninitial: {}\n"))
    inline = load_scenario(write(tmp_path, INLINE, "inline.yaml"))
    t = np.linspace(0.0, 20.0, 9)
    np.testing.assert_allclose(s.trajectory.evaluate(t).position_ned_ft, inline.trajectory.evaluate(t).position_ned_ft,
                               atol=1e-9)
    assert s.trajectory.parameters["file"] == str(tmp_path / "plans" / "plan.json")
    (tmp_path / "plan.yaml").write_text(textwrap.dedent("\n".join(INLINE.splitlines()[3:])))
    s = load_scenario(write(tmp_path, "trajectory: {type: waypoints, file: plan.yaml}\ninitial: {}\n"))
    np.testing.assert_allclose(s.trajectory.evaluate(t).position_ned_ft, inline.trajectory.evaluate(t).position_ned_ft,
                               atol=1e-9)


@pytest.mark.parametrize("change, expected", [
    (("time_s: [0.0, 10.0, 20.0]", "time_s: [0.0, 10.0, 10.0]"),
     "key 'trajectory.time_s[2]': 10 s is not after the previous waypoint's (10 s): times increase (line 4)."),
    (("time_s: [0.0, 10.0, 20.0]", "time_s: [1.0, 10.0, 20.0]"),
     "key 'trajectory.time_s[0]': the first waypoint must be at 0 s, got 1 (line 4)."),
    (("    - [100.0, 20.0, 0.0]", "    - [100.0, 20.0]"),
     "key 'trajectory.north_ft[1]': must be a row [position, velocity, acceleration], got a list of 2 (line 7)."),
    (("    - [100.0, 20.0, 0.0]", "    - [100.0, fast, 0.0]"),
     "key 'trajectory.north_ft[1][1]': must be a number, got 'fast' (text) (line 7)."),
    (("east_ft: [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]", "east_ft: [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]"),
     "key 'trajectory.east_ft': must be a list of 3 rows [position, velocity, acceleration], one per time of "
     "'trajectory.time_s', got a list of 2 (line 9)."),
    (("  down_ft:", "  heading: [[0.0, 0.0, 0.0]]\n  down_ft:"),
     "key 'trajectory.heading': unknown key for a waypoint plan"),
    (("  time_s: [0.0, 10.0, 20.0]", "  time_s: {north: &t [0.0, 10.0, 20.0], east: *t, down: [0.0, 20.0]}"),
     "key 'trajectory.down_ft': must be a list of 2 rows"),
    (("  time_s: [0.0, 10.0, 20.0]", "  time_s: {north: &t [0.0, 10.0, 20.0], east: *t, down: [0.0, 10.0, 21.0]}"),
     "key 'trajectory.time_s.down': ends at 21 s, 'trajectory.time_s.north' at 20 s: every axis must end at the same "
     "time (line 4)."),
    (("    - [400.0, 30.0, 0.0]", "    - [4000.0, 300.0, 0.0]"),
     "key 'trajectory.type': the reference reaches"),
])
def test_bad_inline_plans_name_the_file_the_key_and_the_line(tmp_path, change, expected):
    path = write(tmp_path, INLINE.replace(*change))
    message = error_of(path)
    assert message.startswith(f"{path}: ") and expected in message, message


def test_bad_plan_files_are_named_with_their_key_and_line(tmp_path):
    scenario = write(tmp_path, "initial: {}\ntrajectory:\n  type: waypoints\n  file: plan.json\n")
    good = {"waypoints": {"x": [[0, 0, 0], [100, 0, 0]], "y": [[0, 0, 0], [0, 0, 0]],
                          "z": [[-100, 0, 0], [-100, 0, 0]]},
            "time_wpts": {"x": [0, 10], "y": [0, 10], "z": [0, 10]}}
    assert "key 'trajectory.file': " + str(tmp_path / "plan.json") + ": no such file" in error_of(scenario)
    (tmp_path / "plan.json").write_text(json.dumps(good).replace('"z": [0, 10]', '"z": [0, 10,\n 5]'))
    message = error_of(scenario)
    assert message.startswith(f"{tmp_path / 'plan.json'}: key 'time_wpts.z[2]': 5 s is not after")
    assert message.endswith("(line 2).")
    (tmp_path / "plan.json").write_text('{"waypoints": {"x": [[0, 0, 0]],\n "y": }}')
    assert error_of(scenario).startswith(f"{tmp_path / 'plan.json'}: JSON syntax error at line 2, column 7")
    bad = json.loads(json.dumps(good))
    del bad["time_wpts"]
    (tmp_path / "plan.json").write_text(json.dumps(bad))
    assert "key 'time_wpts' is missing" in error_of(scenario)
    (tmp_path / "plan.json").write_text(json.dumps(good))
    assert load_scenario(scenario).duration_s == 10.0
    both = "initial: {}\ntrajectory:\n  type: waypoints\n  file: plan.json\n  time_s: [0]\n"
    message = error_of(write(tmp_path, both))
    assert "key 'trajectory.time_s': unknown key for trajectory type 'waypoints' with a file" in message
    (tmp_path / "plan.txt").write_text("")
    message = error_of(write(tmp_path, "initial: {}\ntrajectory:\n  type: waypoints\n  file: plan.txt\n"))
    assert "plan.txt: a flight plan is a .yaml, .yml, .json file (line 4)." in message


def test_the_command_line_reports_a_bad_plan_in_one_paragraph_with_exit_code_2(tmp_path):
    path = write(tmp_path, INLINE.replace("    - [100.0, 20.0, 0.0]", "    - [100.0, 20.0]"))
    res = subprocess.run([str(GUAMTUNE), "evaluate", "rslqr", "--scenario", str(path), "--out", str(tmp_path / "out")],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2, res.stderr
    assert f"{path}: key 'trajectory.north_ft[1]': must be a row [position, velocity, acceleration]" in res.stderr
    assert "(line 7)" in res.stderr and "Traceback" not in res.stderr
