"""The regime hand-over flown both ways: accelerate through the rotors' fade band to wing-borne flight, decelerate
back until they restart (the RSLQR and the tuned MPC, polynomial model, 42 s of straight and level flight); and a
wing-borne coordinated turn, whose load factor the wing carries by angle of attack."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from guamtune.control.specs import load_controller
from guamtune.scenario.profile import Profile, Ramps, profile_trajectory
from guamtune.scenario.scenario import load_scenario
from guamtune.simulation.atmosphere import standard_atmosphere
from guamtune.flight.closed_loop import fly
from guamtune.vehicle.regime import REGIME

from tests.test_closed_loop import REPO

ALTITUDE_FT = 1000.0


@pytest.fixture(scope="module", params=["rslqr", "mpc_tuned"])
def hand_over(request, polynomial_vehicle, lpv):
    """145 -> 175 ft/s (rotors fade and stop), 5 s wing-borne, 175 -> 145 ft/s (they restart)."""
    base = load_scenario(REPO / "configs" / "scenarios" / "all_regime.yaml")
    speed = Ramps(145.0).to(175.0, 3.0, 17.0).to(145.0, 22.0, 36.0)
    profile = Profile(42.0, speed, Ramps(0.0), Ramps(0.0))
    trajectory = profile_trajectory(profile, np.array([0.0, 0.0, -ALTITUDE_FT]), 0.0, "hand_over", {})
    initial = dataclasses.replace(base.initial, u_fps=145.0, w_fps=0.0, turn_rate_rps=0.0, altitude_ft=ALTITUDE_FT,
                                  position_ne_ft=(0.0, 0.0))
    scenario = dataclasses.replace(base, name="hand_over", trajectory=trajectory, initial=initial,
                                   duration_s=profile.duration_s)
    return fly(scenario, load_controller(request.param), polynomial_vehicle, lpv)


def test_hand_over_is_flown_both_ways(hand_over):
    m = hand_over.metrics
    assert m["completed"], m["stop_reason"]
    assert m["max_path_deviation_ft"] < 10.0
    assert m["attitude_violation_time_s"] == 0.0 and m["command_limit_violation_time_s"] == 0.0
    log = hand_over.log
    airspeed = np.linalg.norm(log.velocity_body_ft_s, axis=1)
    assert airspeed.max() > 170.0 and airspeed[-1] < 150.0


def test_a_stopped_rotor_receives_no_command(hand_over):
    """From the first control sample at the rotor stop until the airspeed falls below the restart speed (5 ft/s
    lower: the hysteresis) the lift rotors are commanded exactly 0 and are at rest; they turn before and after."""
    log = hand_over.log
    airspeed = np.linalg.norm(log.velocity_body_ft_s, axis=1)
    first = int(np.argmax(airspeed >= REGIME.fade_end_fps)) + 10  # the next control sample (10 plant steps)
    last = first + int(np.argmax(airspeed[first:] < REGIME.restart_fps))  # the restart
    assert airspeed[first - 10] >= REGIME.fade_end_fps and (last - first) * 0.005 > 15.0  # seconds stopped
    assert airspeed[first:last].min() < REGIME.fade_end_fps - 4.0  # the hysteresis was flown
    assert np.all(log.commands[first:last, :8] == 0.0)
    assert np.all(np.abs(log.effectors[first:last, :8]) <= 1.0 * 2 * np.pi / 60)  # |N| <= 1 RPM: the cruise branch
    assert np.all(log.commands[0, :8] > 0.0)
    assert np.all(log.commands[last + 10:, :8].max(axis=0) > 0.0) and np.all(log.effectors[-1, :8] > 0.0)


def test_every_aero_call_stayed_in_the_models_domain(hand_over, polynomial_vehicle):
    """The polynomial model's own validity flags on the logged states and effector outputs."""
    log = hand_over.log
    x = np.hstack([log.velocity_body_ft_s, log.rates_rad_s])
    _, _, rho, a = standard_atmosphere(ALTITUDE_FT)
    invalid = polynomial_vehicle.evaluate_batch(x, log.effectors[:, :9], log.effectors[:, 9:14], rho, a)[2]
    assert not invalid.any(), np.flatnonzero(invalid)[:5]


def test_a_wing_borne_turn_holds_its_altitude(polynomial_vehicle, lpv):
    """180 ft/s, rotors stopped, into a 16 deg coordinated turn for 40 s: the tuned MPC holds the altitude.  Before
    the turn's pitch reference (``turn_pitch_rad``), its pitch weight held the level trim's pitch and it sank about
    1 ft/s in the turn (56 ft on flight_plan_long)."""
    base = load_scenario(REPO / "configs" / "scenarios" / "all_regime.yaml")
    speed_fps = 180.0
    curvature = np.tan(np.radians(16.0)) * 32.174 / speed_fps**2
    profile = Profile(50.0, Ramps(speed_fps), Ramps(0.0).to(curvature, 3.0, 8.0), Ramps(0.0))
    trajectory = profile_trajectory(profile, np.array([0.0, 0.0, -ALTITUDE_FT]), 0.0, "wing_borne_turn", {})
    initial = dataclasses.replace(base.initial, u_fps=speed_fps, w_fps=0.0, turn_rate_rps=0.0,
                                  altitude_ft=ALTITUDE_FT, position_ne_ft=(0.0, 0.0))
    scenario = dataclasses.replace(base, name="wing_borne_turn", trajectory=trajectory, initial=initial,
                                   duration_s=profile.duration_s)
    flight = fly(scenario, load_controller("mpc_tuned"), polynomial_vehicle, lpv)
    m = flight.metrics
    assert m["completed"], m["stop_reason"]
    half = flight.log.time_s > 25.0
    assert np.degrees(np.median(np.abs(flight.log.euler_rad[half, 0]))) > 14.0  # banked: the turn was flown
    assert m["max_path_deviation_ft"] < 3.0  # 5.2 ft before (1.7 ft after)


def test_turning_rotors_are_never_trimmed_below_their_floor(lpv):
    """Every trim of the LPV grid has its lift rotors at rest or at 550 RPM and above (NASA's blend makes a slower
    rotor cost lift); the last grid speed with turning rotors is below the stop, the first stopped one at it."""
    rpm = lpv.u_trim[..., :8] * 60.0 / (2.0 * np.pi)
    assert np.all((np.abs(rpm) <= 1e-6) | (rpm >= 550.0 - 1e-6))
    limit = lpv.turning_speed_limit_fps()
    assert REGIME.restart_fps < limit < REGIME.fade_end_fps
    stopped = np.asarray(lpv.grid.u_fps) >= REGIME.fade_end_fps
    assert np.all(np.abs(rpm[stopped]) <= 1e-6) and np.all(rpm[np.asarray(lpv.grid.u_fps) <= limit] >= 550.0 - 1e-6)
