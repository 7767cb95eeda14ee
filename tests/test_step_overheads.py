"""The controllers' per-step shortcuts (issue 17): bounds built once per rotor range, the measurement's air
velocity and airspeed computed once; same numbers as the arithmetic they replace."""

from __future__ import annotations

import math

import numpy as np
import pytest

from guamtune.simulation.kinematics import quaternion_from_euler
from guamtune.simulation.simulate import Measurement
from guamtune.vehicle.envelope import FLAP_MAX_RAD, PUSHER_MAX_RAD_S, ROTOR_MAX_RAD_S, SURFACE_MAX_RAD, \
    effector_bounds


def test_effector_bounds_shared_read_only_and_the_envelopes():
    lo, hi = effector_bounds((57.6, 250.0))  # a ceiling above the rotors' range: capped at it
    assert effector_bounds((57.6, 250.0))[0] is lo  # built once per range
    with pytest.raises(ValueError):
        lo[0] = 0.0  # shared, so read-only
    assert lo.tolist() == [57.6] * 8 + [0.0, -SURFACE_MAX_RAD, -SURFACE_MAX_RAD, -SURFACE_MAX_RAD, -SURFACE_MAX_RAD]
    assert hi.tolist() == [ROTOR_MAX_RAD_S] * 8 + [PUSHER_MAX_RAD_S, FLAP_MAX_RAD, SURFACE_MAX_RAD, SURFACE_MAX_RAD,
                                                   SURFACE_MAX_RAD]
    lo0, hi0 = effector_bounds((0.0, 0.0))  # stopped rotors
    assert lo0[:8].tolist() == hi0[:8].tolist() == [0.0] * 8 and lo0[8:].tolist() == lo[8:].tolist()


def test_measurement_air_velocity_once_and_airspeed_as_numpy_norm():
    state = np.zeros(36)
    state[3:6] = [150.0, 3.0, 7.0]
    state[9:13] = quaternion_from_euler(*np.radians([10.0, 5.0, 40.0]))
    m = Measurement(0.0, state, np.zeros(3), np.zeros(14), np.array([12.0, -9.0, 1.5]))
    v = m.air_velocity_body_ft_s
    assert m.air_velocity_body_ft_s is v and not v.flags.writeable
    assert not np.allclose(v, state[3:6], atol=1.0)  # the wind counts
    assert m.airspeed_ft_s == float(np.linalg.norm(v))  # bit for bit: the controllers scheduled on this
    assert math.isclose(m.airspeed_ft_s, math.dist(v, (0.0, 0.0, 0.0)), rel_tol=1e-14)
