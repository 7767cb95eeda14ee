"""The weather in flight: turbulence and gusts reach the aerodynamics, reproducibly from the seed; a flight in a
steady wind starts in equilibrium through the air; the metrics say what the air did."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from guamtune.control.specs import load_controller
from guamtune.scenario.scenario import load_scenario
from guamtune.flight.closed_loop import fly
from guamtune.simulation.kinematics import dcm_body_to_ned, euler_from_quaternion
from guamtune.simulation.plant import Plant
from guamtune.trim import trim

REPO = Path(__file__).resolve().parents[1]
SHORT = REPO / "configs" / "scenarios" / "hover_to_60.yaml"
STEADY_LINE = "  steady_ned_ft_s: [0.0, 0.0, 0.0]   # the air's velocity, NED"
WALL_CLOCK = {"wall_time_s", "flight_wall_time_s", "realtime_factor"}
KT_15_FPS = 25.3


def short(tmp_path: Path, wind: str, name: str, duration_s: float = 20.0):
    """hover_to_60 for ``duration_s`` in ``wind`` (the lines of its ``wind:`` mapping)."""
    text = SHORT.read_text()
    assert STEADY_LINE in text
    text = text.replace(STEADY_LINE, wind).replace("dt_s: 0.005", f"duration_s: {duration_s}\ndt_s: 0.005")
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return load_scenario(path)


def turbulent(seed: int) -> str:
    return f"  steady_ned_ft_s: [0.0, 0.0, 0.0]\n  turbulence: {{intensity: moderate, seed: {seed}}}"


@pytest.fixture(scope="module")
def flights(polynomial_vehicle, lpv, tmp_path_factory):
    """Calm, moderate turbulence of seeds 1 (twice) and 2, the RSLQR, 20 s of hover_to_60."""
    tmp = tmp_path_factory.mktemp("weather")
    rslqr = load_controller("rslqr")
    out = {"calm": fly(short(tmp, STEADY_LINE, "calm"), rslqr, polynomial_vehicle, lpv)}
    for name, seed in (("seed1", 1), ("seed1_again", 1), ("seed2", 2)):
        out[name] = fly(short(tmp, turbulent(seed), name), rslqr, polynomial_vehicle, lpv)
    out["scenario1"] = short(tmp, turbulent(1), "seed1")
    return out


def test_turbulence_changes_the_flight(flights):
    calm, turb = flights["calm"], flights["seed1"]
    assert calm.metrics["completed"] and turb.metrics["completed"]
    moved = np.linalg.norm(turb.log.position_ned_ft - calm.log.position_ned_ft, axis=1)
    assert moved.max() > 0.5
    assert abs(turb.metrics["max_path_deviation_ft"] - calm.metrics["max_path_deviation_ft"]) > 0.1
    # the metrics say what the air did: moderate at 200 ft is sigma_w = 5 ft/s, sigma_u = sigma_v = 7.8 ft/s
    assert calm.metrics["turbulence_rms_ft_s"] == 0.0 and calm.metrics["wind_max_ft_s"] == 0.0
    assert 4.0 < turb.metrics["turbulence_rms_ft_s"] < 20.0
    assert turb.metrics["wind_max_ft_s"] > turb.metrics["turbulence_rms_ft_s"]
    assert turb.metrics["airspeed_min_fps"] > 0.0 and calm.metrics["airspeed_min_fps"] < 1e-6


def test_the_same_seed_gives_the_same_flight_and_another_a_different_one(flights):
    one, again, two = flights["seed1"], flights["seed1_again"], flights["seed2"]
    np.testing.assert_array_equal(one.simulation.state, again.simulation.state)
    strip = lambda m: {k: v for k, v in m.items() if k not in WALL_CLOCK}  # noqa: E731
    assert strip(one.metrics) == strip(again.metrics)
    assert not np.array_equal(one.simulation.state, two.simulation.state)
    assert one.metrics["max_path_deviation_ft"] != two.metrics["max_path_deviation_ft"]
    assert one.metrics["turbulence_rms_ft_s"] != two.metrics["turbulence_rms_ft_s"]


def test_the_logged_gusts_are_the_generators_stream_at_the_flights_airspeed(flights, polynomial_vehicle):
    """Rebuilt from the log: per controller sample (10 plant steps), the stream at the airspeed and altitude of the
    sample's start; the angular gusts too; and the wind metric is their largest magnitude (no steady wind)."""
    flight, sc = flights["seed1"], flights["scenario1"]
    sim = flight.simulation
    gen = sc.turbulence_generator(polynomial_vehicle.config.span_ft)
    n_sub = round(0.05 / sc.dt_s)
    n = len(sim.time_s) - 1
    for i in range(0, n, n_sub):
        x = sim.state[i]
        airspeed = float(np.linalg.norm(x[3:6] - dcm_body_to_ned(x[9:13]).T @ sim.wind_ned_ft_s[i]))
        lin, ang = gen.advance(min(n_sub, n - i), airspeed, -x[2])
        np.testing.assert_array_equal(sim.gust_body_ft_s[i : i + n_sub], lin)
        np.testing.assert_array_equal(sim.gust_rates_rad_s[i : i + n_sub], ang)
    assert flight.metrics["wind_max_ft_s"] == pytest.approx(np.linalg.norm(sim.gust_body_ft_s, axis=1).max(),
                                                             rel=1e-12)


def test_a_1_cosine_gust_perturbs_the_flight_only_after_its_start(flights, polynomial_vehicle, lpv, tmp_path):
    t0, duration, amplitude = 8.0, 2.0, 12.0
    wind = (f"  steady_ned_ft_s: [0.0, 0.0, 0.0]\n  gusts:\n    - {{start_time_s: {t0}, duration_s: {duration}, "
            f"amplitude_ned_ft_s: [0.0, {amplitude}, 0.0]}}")
    gusty = fly(short(tmp_path, wind, "gust"), load_controller("rslqr"), polynomial_vehicle, lpv)
    calm = flights["calm"]
    t = gusty.simulation.time_s
    before = t < t0 - 1e-9
    np.testing.assert_array_equal(gusty.simulation.state[before], calm.simulation.state[before])
    moved = np.linalg.norm(gusty.log.position_ned_ft - calm.log.position_ned_ft, axis=1)
    assert moved[t > t0 + duration].max() > 0.2
    # the wind logged is the gust's, peaking at its amplitude half-way
    assert gusty.metrics["wind_max_ft_s"] == pytest.approx(amplitude, rel=1e-9)
    k = int(np.argmax(gusty.simulation.wind_ned_ft_s[:, 1]))
    assert t[k] == pytest.approx(t0 + duration / 2)


def cruise_60(tmp_path: Path, steady: tuple[float, float, float], name: str):
    """Straight and level at 60 ft/s over the ground, 5 s, in a steady wind."""
    path = tmp_path / f"{name}.yaml"
    path.write_text(f"""\
name: {name}
initial: {{altitude_ft: 500.0}}
trajectory: {{type: cruise_climbing_turn, speed_ft_s: 60.0, straight_s: 10.0, turn_s: 10.0, final_s: 5.0}}
wind: {{steady_ned_ft_s: [{steady[0]}, {steady[1]}, {steady[2]}]}}
duration_s: 5.0
""")
    return load_scenario(path)


def first_second_acceleration(flight) -> float:
    """The largest |dv/dt| (NED, ft/s^2) over the first second: zero at an equilibrium."""
    t, v = flight.log.time_s, flight.log.velocity_ned_ft_s
    k = int(np.searchsorted(t, 1.0))
    return float(np.max(np.linalg.norm(np.diff(v[: k + 1], axis=0), axis=1) / np.diff(t[: k + 1])))


@pytest.mark.parametrize("controller", ["rslqr", "mpc"])
def test_a_steady_headwind_starts_in_equilibrium_through_the_air(polynomial_vehicle, lpv, tmp_path, controller):
    """A 15 kt headwind at a 60 ft/s ground speed: trimmed at 85.3 ft/s through the air, the first second as
    steady as the calm one's (trimmed over the ground, the vehicle would see 25 ft/s more drag and lift)."""
    spec = load_controller(controller)
    calm = fly(cruise_60(tmp_path, (0.0, 0.0, 0.0), "calm"), spec, polynomial_vehicle, lpv)
    head = fly(cruise_60(tmp_path, (-KT_15_FPS, 0.0, 0.0), "head"), spec, polynomial_vehicle, lpv)
    assert calm.metrics["completed"] and head.metrics["completed"], head.metrics["stop_reason"]
    assert head.metrics["airspeed_min_fps"] == pytest.approx(60.0 + KT_15_FPS, abs=0.5)
    assert head.metrics["wind_max_ft_s"] == pytest.approx(KT_15_FPS)
    a_calm, a_head = first_second_acceleration(calm), first_second_acceleration(head)
    assert a_head < 0.1 and a_head < 2.0 * a_calm + 0.02, (a_head, a_calm)
    assert head.metrics["max_path_deviation_ft"] < 1.0


def test_a_crosswind_hover_is_trimmed_with_sideslip_and_flown(polynomial_vehicle, lpv, tmp_path):
    """15 kt from the side at hover: the initial state (the air at -25.3 ft/s along body y) is an equilibrium of
    the plant in that wind.  (The controllers' LPV trims have no sideslip: their feed-forward differs from this
    trim, a transient the integrators remove.)"""
    sc = short(tmp_path, f"  steady_ned_ft_s: [0.0, {KT_15_FPS}, 0.0]", "cross", duration_s=4.0)
    plant = Plant(polynomial_vehicle, sc.plant_options())
    ic = sc.initial
    u, v, w = ic.air_velocity_heading_ft_s(sc.wind.field.ned_at(0.0)[0])
    assert (u, v, w) == (0.0, -KT_15_FPS, 0.0)
    start = trim(polynomial_vehicle, u, w, altitude_ft=ic.altitude_ft, plant=plant, v_fps=v)
    assert start.success
    x_rb = ic.rigid_body_state(start, sc.wind.steady_ned_ft_s)
    np.testing.assert_allclose(dcm_body_to_ned(x_rb[9:13]) @ x_rb[3:6], 0.0, atol=1e-12)  # at rest on the ground
    x0 = plant.initial_state(x_rb[0:3], x_rb[3:6], x_rb[6:9], euler_from_quaternion(x_rb[9:13]), start.effectors)
    assert np.max(np.abs(plant.derivative(x0, start.effectors)[3:9])) < 1e-9
    calm = Plant(polynomial_vehicle).derivative(x0, start.effectors)[3:9]  # the same state in still air is not
    assert np.max(np.abs(calm)) > 1.0
    flight = fly(sc, load_controller("rslqr"), polynomial_vehicle, lpv)
    assert flight.metrics["completed"] and flight.metrics["max_path_deviation_ft"] < 5.0
    assert flight.metrics["airspeed_min_fps"] == pytest.approx(KT_15_FPS, abs=2.0)
