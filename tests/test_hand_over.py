"""The regime hand-over flown both ways: accelerate through the rotors' fade band to wing-borne flight, decelerate
back until they restart (RSLQR, polynomial model, 42 s of straight and level flight)."""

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


@pytest.fixture(scope="module")
def hand_over(polynomial_vehicle, lpv):
    """145 -> 175 ft/s (rotors fade and stop), 5 s wing-borne, 175 -> 145 ft/s (they restart)."""
    base = load_scenario(REPO / "configs" / "scenarios" / "all_regime.yaml")
    speed = Ramps(145.0).to(175.0, 3.0, 17.0).to(145.0, 22.0, 36.0)
    profile = Profile(42.0, speed, Ramps(0.0), Ramps(0.0))
    trajectory = profile_trajectory(profile, np.array([0.0, 0.0, -ALTITUDE_FT]), 0.0, "hand_over", {})
    initial = dataclasses.replace(base.initial, u_fps=145.0, w_fps=0.0, turn_rate_rps=0.0, altitude_ft=ALTITUDE_FT,
                                  position_ne_ft=(0.0, 0.0))
    scenario = dataclasses.replace(base, name="hand_over", trajectory=trajectory, initial=initial,
                                   duration_s=profile.duration_s)
    return fly(scenario, load_controller("rslqr"), polynomial_vehicle, lpv)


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
    assert airspeed[first] >= REGIME.fade_end_fps and (last - first) * 0.005 > 15.0  # seconds stopped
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
