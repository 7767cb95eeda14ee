"""The RSLQR flies like a wing when wing-borne and brakes by pitch when the pusher cannot (polynomial model): a
coordinated turn at 180 ft/s without sideslip, on its path; a deceleration to hover with the pusher at rest, on
time.  Each a short straight-and-level-or-turning flight."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from guamtune.control.specs import load_controller
from guamtune.flight.closed_loop import fly
from guamtune.scenario.profile import Profile, Ramps, profile_trajectory
from guamtune.scenario.scenario import load_scenario

from tests.test_closed_loop import REPO


def _fly(vehicle, lpv, name: str, profile: Profile, altitude_ft: float):
    base = load_scenario(REPO / "configs" / "scenarios" / "all_regime.yaml")
    trajectory = profile_trajectory(profile, np.array([0.0, 0.0, -altitude_ft]), 0.0, name, {})
    initial = dataclasses.replace(base.initial, u_fps=profile.speed_ft_s.initial, w_fps=0.0, turn_rate_rps=0.0,
                                  altitude_ft=altitude_ft, position_ne_ft=(0.0, 0.0))
    scenario = dataclasses.replace(base, name=name, trajectory=trajectory, initial=initial,
                                   duration_s=profile.duration_s)
    return fly(scenario, load_controller("rslqr"), vehicle, lpv)


@pytest.fixture(scope="module")
def turn(polynomial_vehicle, lpv):
    """180 ft/s, into a right turn of 3600 ft radius (bank 15.6 deg) over 2-6 s, out of it over 14-18 s."""
    curvature = Ramps(0.0).to(1.0 / 3600.0, 2.0, 6.0).to(0.0, 14.0, 18.0)
    return _fly(polynomial_vehicle, lpv, "wing_borne_turn", Profile(22.0, Ramps(180.0), curvature, Ramps(0.0)),
                1000.0)


def test_a_wing_borne_turn_is_coordinated_and_on_its_path(turn):
    """Banked at angle of attack, the nose leads the course into the turn and the body's lateral velocity stays
    near 0 (held on the reference's heading, the RSLQR slipped at 10.8 ft/s and left the path by 9.0 ft)."""
    m = turn.metrics
    assert m["completed"], m["stop_reason"]
    assert m["attitude_violation_time_s"] == 0.0 and m["command_limit_violation_time_s"] == 0.0
    log = turn.log
    bank_deg = np.degrees(log.euler_rad[:, 0])
    assert bank_deg.max() > 14.0  # the turn was flown, banked
    assert np.abs(log.velocity_body_ft_s[:, 1]).max() < 2.0
    assert m["max_path_deviation_ft"] < 5.0


@pytest.fixture(scope="module")
def to_hover(polynomial_vehicle, lpv):
    """40 ft/s to hover over 2-16 s (peak 4.3 ft/s^2: the pusher, at rest, cannot brake), then 6 s of hover."""
    speed = Ramps(40.0).to(0.0, 2.0, 16.0)
    return _fly(polynomial_vehicle, lpv, "to_hover", Profile(22.0, speed, Ramps(0.0), Ramps(0.0)), 300.0)


def test_a_deceleration_beyond_the_pushers_reach_is_flown_by_pitch(to_hover):
    """Braking with the pusher at rest is the rotors' thrust tilted back: without the pitch taking over what the
    pusher cannot give, the RSLQR ran 54 ft off its reference, pitched to 54 deg and flew backwards out of the
    model's domain."""
    m = to_hover.metrics
    assert m["completed"], m["stop_reason"]
    assert m["attitude_violation_time_s"] == 0.0
    assert np.degrees(to_hover.log.euler_rad[:, 1]).max() > 5.0  # braked by pitch
    assert m["max_position_error_ft"] < 10.0
