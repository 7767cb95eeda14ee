"""Every metric on a hand-made flight whose answer is known analytically."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from guamtune.metrics import (
    LIFT_ROTOR_POWER_K,
    PUSHER_POWER_K,
    FlightLog,
    PathDistance,
    compute_metrics,
    dcm_from_euler,
    specific_force_from_velocity,
)
from guamtune.scenario import Profile, Ramps, profile_trajectory
from guamtune.simulation.kinematics import dcm_body_to_ned, quaternion_from_euler
from guamtune.simulation.simulate import SimulationResult
from guamtune.units import RPM_TO_RAD_S

G = 9.80665 / 0.3048
DT = 0.005
R, V = 1000.0, 50.0
ROTOR_MAX = 1600.0 * RPM_TO_RAD_S
HOVER_CMD = np.r_[[100.0] * 8, [0.0], [-0.3, 0.0, 0.0, 0.0]]
MID_EFFECTORS = np.r_[[100.0] * 8, [50.0], [0.0] * 5]


def circle(duration_s=60.0):
    """A level right-hand circle of radius R at speed V, from the origin heading north (centre R east)."""
    return profile_trajectory(Profile(duration_s, Ramps(V), Ramps(1.0 / R), Ramps(0.0)), np.zeros(3), 0.0, "circle", {})


def straight(duration_s=30.0, speed=Ramps(V)):
    return profile_trajectory(Profile(duration_s, speed, Ramps(0.0), Ramps(0.0)), np.zeros(3), 0.0, "line", {})


def make_log(t, pos, vel, euler=None, rates=None, commands=None, effectors=None, **kw):
    n = len(t)
    if euler is None:
        euler = np.zeros((n, 3))
    return FlightLog(
        time_s=t,
        position_ned_ft=pos,
        velocity_ned_ft_s=vel,
        velocity_body_ft_s=vel,
        euler_rad=euler,
        rates_rad_s=np.zeros((n, 3)) if rates is None else rates,
        commands=np.tile(HOVER_CMD, (n, 1)) if commands is None else commands,
        effectors=np.tile(MID_EFFECTORS, (n, 1)) if effectors is None else effectors,
        **kw,
    )


def follow(traj, t, offset=None, lag_s=0.0):
    """A log that flies ``traj`` exactly (delayed by ``lag_s``), displaced by ``offset(ref)`` (N, 3)."""
    ref = traj.evaluate(t - lag_s)
    pos = ref.position_ned_ft + (0.0 if offset is None else offset(ref))
    euler = np.stack([np.zeros(len(t)), np.zeros(len(t)), ref.heading_rad], axis=1)
    return make_log(t, pos, ref.velocity_ned_ft_s, euler=euler)


def radial(ref, delta):
    """``delta`` outward from the circle's centre (0, R)."""
    d = ref.position_ned_ft[:, :2] - np.array([0.0, R])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return np.concatenate([delta * d, np.zeros((len(d), 1))], axis=1)


T60 = np.arange(0.0, 60.0 + DT / 2, DT)


# ------------------------------------------------------------------------------------------------ tracking


@pytest.mark.parametrize("delta", [12.0, -12.0])
def test_a_parallel_offset_circle_deviates_by_the_offset(delta):
    traj = circle()
    m = compute_metrics(follow(traj, T60, lambda ref: radial(ref, delta)), traj)
    chord_error = 1.1**2 / (8 * R)  # sag of the sampled polyline at 1 to 1.1 ft spacing
    assert m["max_path_deviation_ft"] == pytest.approx(abs(delta), abs=chord_error + 1e-9)
    assert m["rms_path_deviation_ft"] == pytest.approx(abs(delta), abs=chord_error + 1e-9)
    assert m["max_position_error_ft"] == pytest.approx(abs(delta), abs=1e-9)
    assert m["rms_position_error_ft"] == pytest.approx(abs(delta), abs=1e-9)
    # all of it across the track, none along it
    assert m["rms_cross_track_error_ft"] == pytest.approx(abs(delta), abs=1e-9)
    assert m["rms_along_track_error_ft"] == pytest.approx(0.0, abs=1e-9)
    assert m["rms_altitude_error_ft"] == 0.0


def test_a_time_lag_along_a_straight_line_is_a_position_error_but_no_path_deviation():
    traj = straight()
    lag = 0.8
    t = np.arange(lag, 30.0 + DT / 2, DT)  # from when the lagging vehicle is on the path
    m = compute_metrics(follow(traj, t, lag_s=lag), traj)
    assert m["max_path_deviation_ft"] == pytest.approx(0.0, abs=1e-9)
    assert m["max_position_error_ft"] == pytest.approx(V * lag, rel=1e-12)
    assert m["rms_position_error_ft"] == pytest.approx(V * lag, rel=1e-12)
    assert m["final_position_error_ft"] == pytest.approx(V * lag, rel=1e-12)
    assert m["rms_along_track_error_ft"] == pytest.approx(V * lag, rel=1e-12)
    assert m["rms_cross_track_error_ft"] == pytest.approx(0.0, abs=1e-9)
    assert m["rms_velocity_error_ft_s"] == pytest.approx(0.0, abs=1e-9)


def test_a_lag_on_a_circle_stays_on_the_path():
    traj = circle()
    lag = 2.0
    t = np.arange(lag, 60.0 + DT / 2, DT)
    m = compute_metrics(follow(traj, t, lag_s=lag), traj)
    assert m["max_path_deviation_ft"] < 1.1**2 / (8 * R) + 1e-9
    assert m["max_position_error_ft"] == pytest.approx(2 * R * math.sin(V * lag / R / 2), rel=1e-9)


def test_an_altitude_offset_is_a_path_deviation_and_an_altitude_error():
    traj = straight()
    m = compute_metrics(follow(traj, T60[T60 <= 30.0], lambda ref: np.array([0.0, 0.0, -7.0])), traj)
    assert m["max_path_deviation_ft"] == pytest.approx(7.0, abs=1e-9)
    assert m["rms_altitude_error_ft"] == pytest.approx(7.0) and m["max_altitude_error_ft"] == pytest.approx(7.0)
    assert m["rms_cross_track_error_ft"] == pytest.approx(0.0, abs=1e-12)


def test_velocity_and_heading_errors():
    traj = straight()
    t = T60[T60 <= 30.0]
    ref = traj.evaluate(t)
    euler = np.zeros((len(t), 3))
    euler[:, 2] = math.radians(5.0)
    log = make_log(t, ref.position_ned_ft, ref.velocity_ned_ft_s + np.array([1.0, 2.0, 2.0]), euler=euler)
    m = compute_metrics(log, traj)
    assert m["rms_velocity_error_ft_s"] == pytest.approx(3.0) and m["max_velocity_error_ft_s"] == pytest.approx(3.0)
    assert m["rms_heading_error_deg"] == pytest.approx(5.0) and m["max_heading_error_deg"] == pytest.approx(5.0)


def test_heading_errors_wrap():
    traj = profile_trajectory(Profile(10.0, Ramps(V), Ramps(0.0), Ramps(0.0)), np.zeros(3), math.radians(179.0), "l", {})
    t = np.arange(0.0, 10.0 + DT / 2, DT)
    ref = traj.evaluate(t)
    euler = np.zeros((len(t), 3))
    euler[:, 2] = math.radians(-179.0)
    m = compute_metrics(make_log(t, ref.position_ned_ft, ref.velocity_ned_ft_s, euler=euler), traj)
    assert m["rms_heading_error_deg"] == pytest.approx(2.0)


# ------------------------------------------------------------------------------------------------ attitude, damping


def test_roll_error_is_measured_from_the_coordinated_turn_bank():
    traj = circle()
    ref = traj.evaluate(T60)
    bank = math.atan(V**2 / R / G)
    euler = np.stack([np.full(len(T60), bank), np.zeros(len(T60)), ref.heading_rad], axis=1)
    n = len(T60)
    # a steady coordinated turn: body rates of heading rate V/R at this bank
    rates = (V / R) * np.stack([np.zeros(n), np.full(n, math.sin(bank)), np.full(n, math.cos(bank))], axis=1)
    log = make_log(T60, ref.position_ned_ft, ref.velocity_ned_ft_s, euler=euler, rates=rates)
    m = compute_metrics(log, traj)
    assert m["rms_roll_error_deg"] == pytest.approx(0.0, abs=1e-9)
    assert m["rms_heading_rate_error_deg_s"] == pytest.approx(0.0, abs=1e-9)
    assert m["max_abs_roll_deg"] == pytest.approx(math.degrees(bank))
    assert m["rms_pitch_rate_deg_s"] == pytest.approx(math.degrees(V / R * math.sin(bank)))
    level = make_log(T60, ref.position_ned_ft, ref.velocity_ned_ft_s, euler=euler * [0, 1, 1])
    assert compute_metrics(level, traj)["rms_roll_error_deg"] == pytest.approx(math.degrees(bank))


def test_body_rate_rms_of_an_oscillation():
    traj = straight()
    t = np.arange(0.0, 30.0 + DT / 2, DT)
    ref = traj.evaluate(t)
    rates = np.zeros((len(t), 3))
    rates[:, 0] = math.radians(4.0) * np.sin(2 * np.pi * t / 3.0)  # 10 whole periods
    rates[:, 1] = math.radians(2.0)
    log = make_log(t, ref.position_ned_ft, ref.velocity_ned_ft_s, rates=rates)
    m = compute_metrics(log, traj)
    assert m["rms_roll_rate_deg_s"] == pytest.approx(4.0 / math.sqrt(2.0), rel=1e-6)
    assert m["rms_pitch_rate_deg_s"] == pytest.approx(2.0)


# ------------------------------------------------------------------------------------------------ effort


def test_constant_commands_have_no_rate_and_their_normalised_effort():
    traj = straight()
    t = np.arange(0.0, 30.0 + DT / 2, DT)
    ref = traj.evaluate(t)
    cmd = np.r_[[ROTOR_MAX] * 8, [1000.0 * RPM_TO_RAD_S], [math.radians(-15.0)] + [math.radians(15.0)] * 3]
    log = make_log(t, ref.position_ned_ft, ref.velocity_ned_ft_s, commands=np.tile(cmd, (len(t), 1)),
                   command_sample_time_s=0.05)
    m = compute_metrics(log, traj)
    assert m["control_rate_rms"] == 0.0 and m["rotor_rate_rms"] == 0.0 and m["surface_rate_rms"] == 0.0
    assert m["rotor_effort_rms"] == pytest.approx(1.0) and m["pusher_effort_rms"] == pytest.approx(0.5)
    # the paper's surface scale factor is the span of [-30, 30] deg: 15 deg is a quarter of it
    assert m["surface_effort_rms"] == pytest.approx(0.25)
    assert m["control_effort_rms"] == pytest.approx(math.sqrt((8 + 0.25 + 4 * 0.25**2) / 13))
    half = np.r_[[800.0 * RPM_TO_RAD_S] * 8, [1000.0 * RPM_TO_RAD_S], [math.radians(30.0)] * 4]
    m_half = compute_metrics(log, traj, half)
    assert m_half["rotor_effort_rms"] == pytest.approx(2.0) and m_half["surface_effort_rms"] == pytest.approx(0.5)


def test_a_held_command_ramp_has_its_slope_as_rate():
    traj = straight()
    t = np.arange(0.0, 30.0 + DT / 2, DT)
    ref = traj.evaluate(t)
    ts = 0.05
    slope = 2.0  # rad/s per s on the elevator, held at the controller's samples
    cmd = np.tile(HOVER_CMD, (len(t), 1))
    cmd[:, 11] = slope * ts * np.floor(t / ts + 1e-9)
    log = make_log(t, ref.position_ned_ft, ref.velocity_ned_ft_s, commands=cmd, command_sample_time_s=ts)
    m = compute_metrics(log, traj)
    per_channel = slope / math.radians(60.0)  # the span of [-30, 30] deg
    assert m["surface_rate_rms"] == pytest.approx(per_channel / 2.0, rel=1e-9)  # one of four surfaces
    assert m["control_rate_rms"] == pytest.approx(per_channel / math.sqrt(13.0), rel=1e-9)
    assert m["rotor_rate_rms"] == 0.0


# ------------------------------------------------------------------------------------------------ comfort


def test_specific_force_deviation_and_jerk():
    traj = straight()
    t = np.arange(0.0, 30.0 + DT / 2, DT)
    ref = traj.evaluate(t)
    f = np.tile([0.0, 0.0, -G], (len(t), 1))
    m = compute_metrics(make_log(t, ref.position_ned_ft, ref.velocity_ned_ft_s, specific_force_body_ft_s2=f), traj)
    assert m["rms_specific_force_deviation_g"] == 0.0 and m["rms_jerk_g_s"] == 0.0
    f2 = f.copy()
    f2[:, 0] = 0.1 * G
    m = compute_metrics(make_log(t, ref.position_ned_ft, ref.velocity_ned_ft_s, specific_force_body_ft_s2=f2), traj)
    assert m["rms_specific_force_deviation_g"] == pytest.approx(0.1) and m["max_specific_force_deviation_g"] == pytest.approx(0.1)
    jerk = 0.02 * G  # ft/s^3: a linearly growing side force
    f3 = f.copy()
    f3[:, 1] = jerk * t
    m = compute_metrics(make_log(t, ref.position_ned_ft, ref.velocity_ned_ft_s, specific_force_body_ft_s2=f3), traj)
    assert m["rms_jerk_g_s"] == pytest.approx(0.02, rel=1e-9) and m["max_jerk_g_s"] == pytest.approx(0.02, rel=1e-9)


def test_specific_force_from_the_velocity_when_not_logged():
    traj = straight(speed=Ramps(0.0).to(40.0, 0.0, 20.0))
    t = np.arange(0.0, 20.0 + DT / 2, DT)
    a = 1.5  # ft/s^2 north, constant
    vel = np.stack([a * t, np.zeros_like(t), np.zeros_like(t)], axis=1)
    f = specific_force_from_velocity(t, vel, np.zeros((len(t), 3)))
    np.testing.assert_allclose(f, np.tile([a, 0.0, -G], (len(t), 1)), atol=1e-9)
    log = make_log(t, traj.position_ned_ft(t), vel)
    assert compute_metrics(log, traj)["rms_specific_force_deviation_g"] == pytest.approx(a / G, rel=1e-9)
    # at rest, pitched 10 deg: gravity leans in the seat by 10 deg
    pitched = np.zeros((len(t), 3))
    pitched[:, 1] = math.radians(10.0)
    f = specific_force_from_velocity(t, np.zeros((len(t), 3)), pitched)
    dev = np.linalg.norm(f - [0.0, 0.0, -G], axis=1) / G
    np.testing.assert_allclose(dev, 2 * math.sin(math.radians(5.0)), rtol=1e-12)


# ------------------------------------------------------------------------------------------------ coupling


def test_lateral_error_during_a_longitudinal_manoeuvre():
    T, dv = 20.0, 40.0  # smoothstep 0 -> 40 ft/s over 20 s along a straight line
    traj = straight(T, Ramps(0.0).to(dv, 0.0, T))
    t = np.arange(0.0, T + DT / 2, DT)
    m = compute_metrics(follow(traj, t, lambda ref: np.array([0.0, 6.0, 0.0])), traj)
    # acceleration 6 dv/T tau (1 - tau) >= 0.5 ft/s^2 between the roots of tau^2 - tau + 0.5 T / (6 dv) = 0
    c = 0.5 * T / (6 * dv)
    expected = T * math.sqrt(1 - 4 * c)
    assert m["longitudinal_manoeuvre_time_s"] == pytest.approx(expected, abs=2 * DT)
    assert m["lateral_manoeuvre_time_s"] == 0.0
    assert m["lateral_error_in_longitudinal_rms_ft"] == pytest.approx(6.0)
    assert m["lateral_error_in_longitudinal_max_ft"] == pytest.approx(6.0)
    assert m["longitudinal_error_in_lateral_rms_ft"] == 0.0  # no lateral manoeuvre: nothing measured


def test_longitudinal_error_during_a_lateral_manoeuvre():
    traj = circle()
    m = compute_metrics(follow(traj, T60, lambda ref: np.array([0.0, 0.0, 4.0])), traj)  # 4 ft low
    assert V**2 / R >= 0.5
    assert m["lateral_manoeuvre_time_s"] == pytest.approx(60.0) and m["longitudinal_manoeuvre_time_s"] == 0.0
    assert m["longitudinal_error_in_lateral_rms_ft"] == pytest.approx(4.0)
    assert m["longitudinal_error_in_lateral_max_ft"] == pytest.approx(4.0)
    assert m["lateral_error_in_longitudinal_rms_ft"] == 0.0


# ------------------------------------------------------------------------------------------------ constraints


def test_attitude_violations_of_a_roll_oscillation():
    traj = straight()
    t = np.arange(0.0, 30.0 + DT / 2, DT)
    ref = traj.evaluate(t)
    euler = np.zeros((len(t), 3))
    euler[:, 0] = math.radians(40.0) * np.sin(2 * np.pi * t / 10.0)  # three periods
    m = compute_metrics(make_log(t, ref.position_ned_ft, ref.velocity_ned_ft_s, euler=euler), traj)
    fraction = 1.0 - (2.0 / math.pi) * math.asin(30.0 / 40.0)
    assert m["attitude_violation_time_s"] == pytest.approx(30.0 * fraction, abs=6 * DT)  # DT/2 per edge
    assert m["attitude_violation_count"] == 6  # twice per period
    assert m["attitude_violation_max_deg"] == pytest.approx(10.0, abs=1e-6)
    assert m["constraints_satisfied"] is False


def test_command_limit_violations():
    traj = straight()
    t = np.arange(0.0, 30.0 + DT / 2, DT)
    ref = traj.evaluate(t)
    cmd = np.tile(HOVER_CMD, (len(t), 1))
    cmd[t < 7.5, 9] = math.radians(5.0)  # flap above 0 deg for a quarter of the time
    cmd[:, 0] = ROTOR_MAX  # at the limit is allowed
    m = compute_metrics(make_log(t, ref.position_ned_ft, ref.velocity_ned_ft_s, commands=cmd), traj)
    assert m["command_limit_violation_fraction"] == pytest.approx(0.25, abs=DT / 30)
    assert m["command_limit_violation_time_s"] == pytest.approx(7.5, abs=DT)
    assert m["constraints_satisfied"] is False
    cmd[t < 7.5, 9] = 0.0
    m = compute_metrics(make_log(t, ref.position_ned_ft, ref.velocity_ned_ft_s, commands=cmd), traj)
    assert m["command_limit_violation_time_s"] == 0.0 and m["constraints_satisfied"] is True


def test_saturation_time_of_the_effector_outputs():
    traj = straight()
    t = np.arange(0.0, 30.0 + DT / 2, DT)
    ref = traj.evaluate(t)
    eff = np.tile(MID_EFFECTORS, (len(t), 1))
    eff[:, 0:8] = 0.0  # stopped lift rotors: off, not saturated
    eff[t < 9.0, 13] = math.radians(30.0)  # rudder hard over for 30 % of the time
    m = compute_metrics(make_log(t, ref.position_ned_ft, ref.velocity_ned_ft_s, effectors=eff), traj)
    assert m["output_saturation_time_fraction"] == pytest.approx(0.3, abs=DT / 30)
    assert m["most_saturated_output"] == "rudder"
    assert m["most_saturated_output_fraction"] == pytest.approx(0.3, abs=DT / 30)
    assert m["command_saturation_time_fraction"] == 0.0 and m["most_saturated_command"] == ""
    eff[:, 13] = 0.0
    eff[:, 3] = ROTOR_MAX  # N4 at full speed all the time
    m = compute_metrics(make_log(t, ref.position_ned_ft, ref.velocity_ned_ft_s, effectors=eff), traj)
    assert m["output_saturation_time_fraction"] == pytest.approx(1.0) and m["most_saturated_output"] == "N4"
    # a 13-column (ganged) effector log: the flap hard over
    ganged = np.tile(np.r_[[100.0] * 9, [math.radians(-30.0), 0.0, 0.0, 0.0]], (len(t), 1))
    m = compute_metrics(make_log(t, ref.position_ned_ft, ref.velocity_ned_ft_s, effectors=ganged), traj)
    assert m["most_saturated_output"] == "flap" and m["output_saturation_time_fraction"] == pytest.approx(1.0)


def test_saturation_of_a_command_held_at_its_limit_while_its_output_is_scaled_down():
    """N7 commanded at the controller's limit for 40 % of the flight, turning at half of it (a 50 % post-scale
    fault): the commands saturate, the outputs do not."""
    from guamtune.vehicle.envelope import ROTOR_MAX_RAD_S, SURFACE_MAX_RAD

    traj = straight()
    t = np.arange(0.0, 30.0 + DT / 2, DT)
    ref = traj.evaluate(t)
    cmd = np.tile(HOVER_CMD, (len(t), 1))
    cmd[:, 8] = 0.0  # the pusher off: not saturated
    cmd[:, 9] = 0.0  # the flap at rest (its 0 deg bound): not saturated
    cmd[t < 12.0, 6] = ROTOR_MAX_RAD_S
    eff = np.tile(MID_EFFECTORS, (len(t), 1))
    eff[:, 6] = 0.5 * cmd[:, 6]
    m = compute_metrics(make_log(t, ref.position_ned_ft, ref.velocity_ned_ft_s, commands=cmd, effectors=eff), traj)
    assert m["command_saturation_time_fraction"] == pytest.approx(0.4, abs=DT / 30)
    assert m["most_saturated_command"] == "N7"
    assert m["most_saturated_command_fraction"] == pytest.approx(0.4, abs=DT / 30)
    assert m["output_saturation_time_fraction"] == 0.0 and m["most_saturated_output"] == ""
    # the rudder hard over for the last 20 % as well: any command at a limit counts
    cmd[t > 24.0, 12] = -SURFACE_MAX_RAD
    m = compute_metrics(make_log(t, ref.position_ned_ft, ref.velocity_ned_ft_s, commands=cmd, effectors=eff), traj)
    assert m["command_saturation_time_fraction"] == pytest.approx(0.6, abs=DT / 30)
    assert m["most_saturated_command"] == "N7"


def test_every_metric_has_a_label_with_its_units():
    from guamtune.metrics import METRIC_LABELS, metric_label

    traj = straight()
    m = compute_metrics(follow(traj, np.arange(0.0, 30.0 + DT / 2, DT)), traj)
    assert not set(m) - set(METRIC_LABELS)
    units = {"_ft": "(ft)", "_ft_s": "(ft/s)", "_deg": "(deg)", "_deg_s": "(deg/s)", "_g": "(g)", "_g_s": "(g/s)",
             "_kwh": "(kWh)", "_kw": "(kW)", "_time_s": "(s)", "_fraction": "(fraction)"}
    for key in m:
        label = metric_label(key)
        assert "_" not in label and "[" not in label, label  # words, not a key; a square bracket is rich markup
        for suffix, unit in units.items():
            if key.endswith(suffix):
                assert unit in label, (key, label)
    assert metric_label("solver_something_new") == "solver_something_new"


# ------------------------------------------------------------------------------------------------ energy, run


def test_energy_of_constant_rotor_speeds():
    traj = straight()
    t = np.arange(0.0, 30.0 + DT / 2, DT)
    ref = traj.evaluate(t)
    m = compute_metrics(make_log(t, ref.position_ned_ft, ref.velocity_ned_ft_s), traj)
    power_w = (LIFT_ROTOR_POWER_K * 8 * 100.0**3 + PUSHER_POWER_K * 50.0**3) * 1.3558179483314004
    assert m["mean_power_kw"] == pytest.approx(power_w / 1e3)
    assert m["energy_estimate_kwh"] == pytest.approx(power_w * 30.0 / 3.6e6)
    assert 300.0 < LIFT_ROTOR_POWER_K * 8 * 95.0**3 * 1.3558 / 1e3 < 700.0  # hover power of a 5,800 lb eVTOL, kW


def test_run_fields_solver_statistics_and_json():
    traj = straight()
    t = np.arange(0.0, 30.0 + DT / 2, DT)
    log = follow(traj, t)
    log = FlightLog(**{**log.__dict__, "wall_time_s": 0.1, "stop_reason": "completed",
                       "solver_stats": {"failures": np.int64(2), "ok": np.bool_(True), "solver": "osqp",
                                        "solve_time_s": [0.001, 0.003], "objective": np.float32(1.5)}})
    m = compute_metrics(log, traj)
    assert m["simulated_time_s"] == pytest.approx(30.0) and m["wall_time_s"] == 0.1
    assert m["realtime_factor"] == pytest.approx(300.0)
    assert m["diverged"] is False and m["completed"] is True and m["stop_reason"] == "completed"
    assert m["n_samples"] == len(t) and m["n_nonfinite_samples"] == 0
    assert m["solver_failures"] == 2 and m["solver_ok"] is True and m["solver_solver"] == "osqp"
    assert m["solver_solve_time_s_mean"] == pytest.approx(0.002) and m["solver_solve_time_s_max"] == 0.003
    assert m["solver_objective"] == 1.5
    text = json.dumps(m, allow_nan=False)
    assert json.loads(text) == m
    assert all(type(v) in (float, int, bool, str) for v in m.values())


def test_a_diverged_run_is_scored_on_its_finite_rows():
    traj = straight()
    t = np.arange(0.0, 30.0 + DT / 2, DT)
    log = follow(traj, t, lambda ref: np.array([0.0, 3.0, 0.0]))
    pos = log.position_ned_ft.copy()
    pos[-100:] = np.nan
    log = FlightLog(**{**log.__dict__, "position_ned_ft": pos, "diverged": True, "stop_reason": "non-finite state"})
    m = compute_metrics(log, traj)
    assert m["diverged"] is True and m["completed"] is False and m["n_nonfinite_samples"] == 100
    assert m["max_position_error_ft"] == pytest.approx(3.0)
    json.dumps(m, allow_nan=False)


# ------------------------------------------------------------------------------------------------ path distance, log


def test_path_distance_is_exact_against_brute_force():
    rng = np.random.default_rng(3)
    traj = circle()
    path = PathDistance(traj.sample_path(1.0))
    q = traj.position_ned_ft(rng.uniform(0, 60, 500)) + rng.normal(0, 30, (500, 3))
    a, b = path.points[:-1], path.points[1:]
    d = b - a
    brute = []
    for x in q:
        tau = np.clip(np.sum((x - a) * d, axis=1) / np.sum(d * d, axis=1), 0, 1)
        brute.append(np.min(np.linalg.norm(x - (a + tau[:, None] * d), axis=1)))
    np.testing.assert_allclose(path.distance(q), brute, rtol=0, atol=1e-9)


def test_path_distance_kernel_against_its_python_execution_and_the_vectorised_form():
    """The compiled kernel, the same code run by Python (``python_reference``), and the numpy form it replaced
    (einsum over (N, k, 3) arrays) agree to rounding (bit for bit where einsum sums as the kernel does)."""
    from guamtune._jit import python_reference
    from guamtune.metrics import path as path_module

    rng = np.random.default_rng(5)
    traj = circle()
    path = PathDistance(traj.sample_path(1.0))
    q = traj.position_ned_ft(rng.uniform(0, 60, 300)) + rng.normal(0, 20, (300, 3))
    idx = path.tree.query(q, k=4)[1]
    compiled = path_module.near_distance(path.points, q, idx)
    pure = python_reference(path_module).near_distance(path.points, q, idx)
    np.testing.assert_array_equal(compiled, pure)

    def segment_distance2(qq, a, b):
        d, qa = b - a, qq - a
        dd = np.einsum("nki,nki->nk", d, d)
        tau = np.clip(np.einsum("nki,nki->nk", qa, d) / np.where(dd > 0.0, dd, 1.0), 0.0, 1.0)
        gap = qa - tau[..., None] * d
        return np.einsum("nki,nki->nk", gap, gap)

    p, last = path.points, len(path.points) - 1
    lo, hi = np.clip(idx - 1, 0, last), np.clip(idx + 1, 0, last)
    vectorised = np.sqrt(np.minimum(segment_distance2(q[:, None, :], p[lo], p[idx]),
                                    segment_distance2(q[:, None, :], p[idx], p[hi])).min(axis=1))
    np.testing.assert_allclose(compiled, vectorised, rtol=1e-15, atol=1e-12)


def test_path_distance_finds_a_long_segment_beyond_the_nearest_vertices():
    # eight vertices 6 ft from the origin, then far away, then a long segment passing 5 ft from it
    angle = np.radians(np.linspace(200.0, 340.0, 8))
    ring = np.stack([6 * np.cos(angle), 6 * np.sin(angle), np.zeros(8)], axis=1)
    path = np.concatenate([ring, [[60.0, -60.0, 0.0], [50.0, 5.0, 0.0], [-50.0, 5.0, 0.0]]])
    assert PathDistance(path).distance(np.zeros((1, 3)))[0] == pytest.approx(5.0)
    angle = np.linspace(0.0, 2 * np.pi, 41)  # a closed 40-gon of radius 10: nearest at the middle of a side
    polygon = np.stack([10 * np.cos(angle), 10 * np.sin(angle), np.zeros_like(angle)], axis=1)
    assert PathDistance(polygon).distance(np.zeros((1, 3)))[0] == pytest.approx(10 * math.cos(np.pi / 40))
    assert PathDistance(np.zeros((1, 3))).distance(np.array([[3.0, 4.0, 0.0]]))[0] == pytest.approx(5.0)


def test_path_deviation_of_fifty_thousand_rows_from_the_cached_path():
    """A 250 s flight at 200 Hz: the path built once and cached scores the same log the same (its speed is
    measured by ``python -m bench``, not here: these machines are shared)."""
    traj = profile_trajectory(
        Profile(250.0, Ramps(0.0).to(100.0, 10.0, 100.0).to(0.0, 150.0, 240.0), Ramps(1.0 / 1200.0),
                Ramps(0.0).to(5.0, 10.0, 20.0)),
        np.zeros(3), 0.0, "helix", {},
    )
    t = np.arange(0.0, 250.0, DT)
    assert len(t) == 50_000
    log = follow(traj, t, lambda ref: np.random.default_rng(0).normal(0.0, 20.0, ref.position_ned_ft.shape))
    first = compute_metrics(log, traj)  # builds and caches the path
    again = compute_metrics(log, traj)
    assert 20.0 < first["max_path_deviation_ft"] < 200.0  # 20 ft noise per axis: the largest of 50,000 rows
    assert {k: v for k, v in again.items() if "wall" not in k} == {k: v for k, v in first.items() if "wall" not in k}


def test_flight_log_from_a_simulation_result():
    n = 5
    phi, theta, psi = 0.1, -0.2, 2.5
    state = np.zeros((n, 36))
    state[:, 0:3] = [10.0, 20.0, -300.0]
    state[:, 3:6] = [50.0, 1.0, 3.0]
    state[:, 6:9] = [0.01, 0.02, 0.03]
    state[:, 9:13] = quaternion_from_euler(phi, theta, psi)
    result = SimulationResult(
        time_s=np.arange(n) * DT, state=state, commands=np.tile(HOVER_CMD, (n, 1)),
        effectors=np.tile(MID_EFFECTORS, (n, 1)), stop_reason="completed", diverged=False, wall_time_s=0.01,
    )
    log = FlightLog.from_simulation(result, command_sample_time_s=0.05, solver_stats={"failures": 0})
    dcm = dcm_body_to_ned(state[0, 9:13])
    np.testing.assert_allclose(dcm_from_euler(np.array([[phi, theta, psi]]))[0], dcm, atol=1e-15)
    np.testing.assert_allclose(log.velocity_ned_ft_s, np.tile(dcm @ [50.0, 1.0, 3.0], (n, 1)), atol=1e-12)
    np.testing.assert_allclose(log.euler_rad, np.tile([phi, theta, psi], (n, 1)), atol=1e-12)
    assert log.command_sample_time_s == 0.05 and log.solver_stats["failures"] == 0 and log.wall_time_s == 0.01
    with pytest.raises(ValueError, match="commands must have shape"):
        FlightLog(**{**log.__dict__, "commands": np.zeros((n, 12))})
    with pytest.raises(ValueError, match="effectors must have shape"):
        FlightLog(**{**log.__dict__, "effectors": np.zeros((n, 9))})
