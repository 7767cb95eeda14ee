"""The closed-loop driver: sampling, zero-order hold, logging, early stops, what the controller measures."""

from __future__ import annotations

import numpy as np
import pytest

from guamtune.errors import GuamtuneInputError
from guamtune.simulation.effectors import Fault
from guamtune.simulation.plant import Plant, PlantOptions, StopLimits
from guamtune.simulation.simulate import simulate
from guamtune.vehicle.numbering import engine_to_paper
from plant_fakes import toy_vehicle, zero_vehicle

G = 9.80665 / 0.3048


class Recorder:
    """Commands a fixed schedule ``f(t)`` and records what it was called with."""

    def __init__(self, sample_time_s, schedule):
        self.sample_time_s = sample_time_s
        self.schedule = schedule
        self.calls = []
        self.reset_with = None

    def reset(self, measurement):
        self.reset_with = measurement

    def update(self, t_s, measurement):
        self.calls.append((t_s, measurement))
        return self.schedule(t_s)


def hold(u):
    return lambda t: u


def test_samples_at_the_controller_rate_and_holds_commands():
    plant = Plant(zero_vehicle())
    ramp = lambda t: np.r_[np.full(9, 100.0 * t), 0.0, 0.0, 0.0, 0.0]
    ctrl = Recorder(0.02, ramp)
    x0 = plant.initial_state(position_ned_ft=(0.0, 0.0, -500.0))
    res = simulate(plant, ctrl, x0, 1.0)
    assert res.completed and not res.diverged
    assert len(res.time_s) == 201 and res.state.shape == (201, 36) and res.effectors.shape == (201, 14)
    np.testing.assert_allclose([c[0] for c in ctrl.calls], np.arange(50) * 0.02, atol=1e-12)
    assert ctrl.reset_with is not None and ctrl.reset_with.t_s == 0.0
    # each command is held for 4 plant steps; ideal rotors follow it one step later
    k = np.arange(200)
    np.testing.assert_allclose(res.commands[:200, 0], 100.0 * 0.02 * (k // 4), atol=1e-12)
    np.testing.assert_allclose(res.effectors[1:, 0], res.commands[:200, 0])
    # what the controller saw is what was logged
    t_s, meas = ctrl.calls[10]
    np.testing.assert_array_equal(meas.state, res.state[40])
    assert meas.altitude_ft == pytest.approx(-res.state[40, 2])
    with pytest.raises(ValueError):
        meas.state[0] = 1.0  # read-only


def test_chunked_simulation_equals_one_long_integration():
    plant = Plant(toy_vehicle(seed=1), PlantOptions(propulsor_model="second_order"))
    u = np.r_[np.full(9, 90.0), -0.3, 0.02, -0.01, 0.01]
    x0 = plant.initial_state(position_ned_ft=(0.0, 0.0, -300.0), velocity_body_ft_s=(20.0, 1.0, 0.0))
    res = simulate(plant, Recorder(0.05, hold(u)), x0, 2.0)
    states, effectors = plant.integrate(x0, u, 400)
    np.testing.assert_array_equal(res.state, states)
    np.testing.assert_array_equal(res.effectors, effectors)


def test_stops_on_ground_contact():
    plant = Plant(zero_vehicle())
    x0 = plant.initial_state(position_ned_ft=(0.0, 0.0, -10.0))
    res = simulate(plant, Recorder(0.01, hold(np.zeros(13))), x0, 5.0, limits=StopLimits(ground_contact=True))
    assert res.stop_reason == "ground contact" and not res.diverged and not res.completed
    assert res.time_s[-1] == pytest.approx(np.sqrt(2 * 10.0 / G), abs=0.005)
    assert res.state[-1, 2] > 0.0 >= res.state[-2, 2]


def test_stops_on_attitude_limit():
    plant = Plant(zero_vehicle())
    x0 = plant.initial_state(position_ned_ft=(0.0, 0.0, -1000.0), rates_rad_s=(0.5, 0.0, 0.0))
    res = simulate(plant, Recorder(0.01, hold(np.zeros(13))), x0, 5.0, limits=StopLimits(max_abs_roll_rad=0.5))
    assert res.stop_reason == "roll limit exceeded" and res.diverged
    assert res.time_s[-1] == pytest.approx(1.0, abs=0.006)
    assert abs(res.euler_rad[-1, 0]) > 0.5 >= abs(res.euler_rad[-2, 0])


def test_stops_on_a_non_finite_state_keeping_the_finite_history():
    veh = toy_vehicle(seed=0)
    damping = np.zeros((6, 6))
    damping[2, 2] = -1e7  # far too stiff for the explicit step: the integration explodes
    veh._params = (damping,) + veh._params[1:]
    plant = Plant(veh)
    x0 = plant.initial_state(position_ned_ft=(0.0, 0.0, -1000.0), velocity_body_ft_s=(0.0, 0.0, 1.0))
    res = simulate(plant, Recorder(0.02, hold(np.zeros(13))), x0, 20.0)
    assert res.stop_reason == "non-finite state" and res.diverged
    assert res.time_s[-1] < 1.0
    assert np.all(np.isfinite(res.state)) and np.all(np.isfinite(res.effectors))


def test_stops_on_a_non_finite_command():
    plant = Plant(zero_vehicle())
    bad = lambda t: np.full(13, np.nan) if t >= 0.1 - 1e-9 else np.zeros(13)
    res = simulate(plant, Recorder(0.02, bad), plant.initial_state(position_ned_ft=(0, 0, -100.0)), 1.0)
    assert res.stop_reason == "non-finite command" and res.diverged
    assert res.time_s[-1] == pytest.approx(0.1)
    assert np.isnan(res.commands[-1, 0]) and np.all(res.commands[:-1] == 0.0)


def test_controller_measures_the_faulty_rotor_speed():
    fault = Fault("N7", "scale", start_time_s=0.5, factor=0.5)
    plant = Plant(zero_vehicle(), PlantOptions(faults=(fault,)))
    ctrl = Recorder(0.1, hold(np.r_[np.full(9, 120.0), 0.0, 0.0, 0.0, 0.0]))
    simulate(plant, ctrl, plant.initial_state(position_ned_ft=(0, 0, -1000.0)), 1.0)
    seen = {round(t, 6): m.rotor_speeds_rad_s.copy() for t, m in ctrl.calls}
    assert seen[0.4][6] == 120.0 and seen[0.5][6] == 60.0 and seen[0.9][6] == 60.0
    assert np.all(np.delete(seen[0.9], 6) == 120.0)


def test_progress_callback_and_sample_time_checks():
    plant = Plant(zero_vehicle())
    seen = []
    simulate(plant, Recorder(0.1, hold(np.zeros(13))), plant.initial_state(), 0.5,
             progress=lambda t, total: seen.append((t, total)))
    np.testing.assert_allclose([t for t, _ in seen], [0.1, 0.2, 0.3, 0.4, 0.5])
    with pytest.raises(GuamtuneInputError, match="whole multiple"):
        simulate(plant, Recorder(0.0123, hold(np.zeros(13))), plant.initial_state(), 0.5)
    with pytest.raises(ValueError, match="shape"):
        simulate(plant, Recorder(0.01, hold(np.zeros(12))), plant.initial_state(), 0.5)


class HoverHold:
    """A crude PD hold of altitude, roll and pitch about GUAM's hover trim by collective and differential rotors."""

    sample_time_s = 0.02
    LEFT = np.r_[np.ones(4), -np.ones(4)]  # paper order: N1..N4 left, N5..N8 right
    FRONT = np.tile([1.0, -1.0], 4)  # odd N front, even N rear

    def __init__(self, trim_u, altitude_ft):
        self.trim_u = trim_u
        self.altitude_ft = altitude_ft

    def reset(self, measurement):
        pass

    def update(self, t_s, m):
        phi, theta, _ = m.euler_rad
        p, q, _ = m.rates_rad_s
        collective = 0.8 * (self.altitude_ft - m.altitude_ft) + 1.5 * m.velocity_body_ft_s[2]
        roll = -(20.0 * phi + 10.0 * p)  # more thrust on the side that drops
        pitch = -(20.0 * theta + 20.0 * q)  # more thrust aft when the nose rises
        u = self.trim_u.copy()
        u[:8] += collective + roll * self.LEFT + pitch * self.FRONT
        return u


def test_polynomial_hover_holds_altitude(polynomial_vehicle):
    """The real GUAM model near hover trim under a crude PD hold stays near 100 ft for 20 s."""
    plant = Plant(polynomial_vehicle)
    engine = np.array([94.810303, 94.810303, 92.150168, 92.150168, 94.808006, 94.808006, 97.266873, 97.266873,
                       0.378182])
    trim_u = np.r_[engine_to_paper(engine), -0.436354, 0.000109, -0.000010, 0.000104]
    x0 = plant.initial_state(position_ned_ft=(0.0, 0.0, -95.0), euler_rad=(-0.000048, 0.008538, 0.0),
                             effectors13=trim_u)
    limits = StopLimits(max_abs_roll_rad=0.5, max_abs_pitch_rad=0.5)
    res = simulate(plant, HoverHold(trim_u, 100.0), x0, 20.0, limits=limits)
    assert res.completed, res.stop_reason
    alt = -res.state[:, 2]
    assert abs(alt[-1] - 100.0) < 1.0
    assert np.max(np.abs(res.euler_rad[:, :2])) < 0.05
