"""Reference trajectories: velocity and acceleration are the derivatives of position, the all-regime design."""

from __future__ import annotations

import math

import numpy as np
import pytest

from guamtune.scenario import (
    HEADING_MIN_SPEED_FT_S,
    AllRegime,
    CruiseClimbingTurn,
    HoverToCruise,
    Ramps,
    bezier_trajectory,
    series_trajectory,
)
from guamtune.io.strict_yaml import FieldError
from guamtune.scenario.designs import MAX_ACCEL_FT_S2

G = 9.80665 / 0.3048
ORIGIN = np.array([100.0, -50.0, -200.0])
H = 1e-5  # finite-difference step, s


def all_regime(**kw):
    return AllRegime(**kw).build(ORIGIN, 0.0)


def bezier():
    t = np.array([0.0, 10.0, 25.0, 35.0, 50.0])
    p = np.array([[0, 0, -100], [200, 50, -120], [600, 400, -150], [600, 400, -150], [300, 900, -130.0]])
    v = np.full((5, 3), np.nan)
    v[2] = v[3] = 0.0  # a dwell between waypoints 2 and 3
    return bezier_trajectory(t, p, v, heading0_rad=0.4)


def series(with_heading, interpolation="pchip"):
    t = np.linspace(0.0, 40.0, 81)
    p = np.stack([30.0 * t + 0.2 * t**2, 200.0 * np.sin(t / 15.0), -150.0 - 0.5 * t], axis=1)
    psi = np.radians(10.0 * t) if with_heading else None
    return series_trajectory(t, p, psi, heading0_rad=0.0, interpolation=interpolation)


TRAJECTORIES = {
    "all_regime": lambda: all_regime(),
    "hover_to_cruise": lambda: HoverToCruise(radius_ft=1500.0, climb_rate_ft_s=2.0).build(ORIGIN, 1.0),
    "cruise_climbing_turn": lambda: CruiseClimbingTurn(turn="left").build(ORIGIN, -2.0),
    "bezier": bezier,
    "csv": lambda: series(False),
    "csv_with_heading": lambda: series(True),
    "csv_cubic": lambda: series(False, "cubic"),
}
#: Piecewise cubics that are C1 at their waypoints (their acceleration steps there); the others are C2.
C1_ONLY = ("bezier", "csv", "csv_with_heading")


# ------------------------------------------------------------------------------------------------ Ramps


def test_ramps_value_rate_accel_integral_are_consistent():
    r = Ramps(2.0).to(10.0, 1.0, 5.0).to(-3.0, 8.0, 9.5)
    t = np.linspace(0.0, 12.0, 120001)
    v = r.value(t)
    assert v[0] == 2.0 and r.value(3.0) == pytest.approx(6.0) and v[-1] == -3.0 and r.final == -3.0
    assert np.allclose(np.gradient(v, t), r.rate(t), atol=2e-3)
    away = np.min(np.abs(t[:, None] - np.array(r.breakpoints)), axis=1) > 2e-4  # the accel steps at ramp ends
    assert np.allclose(np.gradient(r.rate(t), t)[away], r.accel(t)[away], atol=1e-3)
    cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    assert np.allclose(r.integral(t), cumulative, atol=1e-6)
    assert np.max(np.abs(r.rate(t))) == pytest.approx(1.5 * 13.0 / 1.5, rel=1e-6)  # 1.5 change / duration
    assert r.breakpoints == [1.0, 5.0, 8.0, 9.5]


def test_a_ramp_to_the_current_value_is_no_ramp_and_a_backwards_ramp_is_refused():
    assert Ramps(1.0).to(1.0, 0.0, 1.0).steps == ()
    with pytest.raises(ValueError):
        Ramps(0.0).to(1.0, 2.0, 2.0)


# ------------------------------------------------------------------------------------------------ derivatives


@pytest.mark.parametrize("name", TRAJECTORIES)
def test_velocity_acceleration_and_heading_rate_are_the_derivatives(name):
    traj = TRAJECTORIES[name]()
    t = np.linspace(2 * H, traj.duration_s - 2 * H, 4001)
    ref, plus, minus = traj.evaluate(t), traj.evaluate(t + H), traj.evaluate(t - H)
    v_fd = (plus.position_ned_ft - minus.position_ned_ft) / (2 * H)
    a_fd = (plus.velocity_ned_ft_s - minus.velocity_ned_ft_s) / (2 * H)
    assert np.max(np.abs(v_fd - ref.velocity_ned_ft_s)) < 1e-4 * (1.0 + np.max(np.abs(ref.velocity_ned_ft_s)))
    smooth = np.min(np.abs(t[:, None] - traj.table.x), axis=1) > 2 * H if name in C1_ONLY else np.full(len(t), True)
    a_ref = ref.acceleration_ned_ft_s2
    assert np.max(np.abs(a_fd - a_ref)[smooth]) < 1e-3 * (1.0 + np.max(np.abs(a_ref)))
    rate_fd = (plus.heading_rad - minus.heading_rad) / (2 * H)
    # headings that follow the velocity step where the speed crosses the threshold: skip those instants (and the
    # track's rate, from the acceleration, steps where the acceleration does)
    steady = np.abs(plus.heading_rad - minus.heading_rad) < 0.01
    assert np.max(np.abs(rate_fd - ref.heading_rate_rad_s)[steady & smooth]) < 1e-4
    assert steady.mean() > 0.99


@pytest.mark.parametrize("name", [n for n in TRAJECTORIES if n != "csv_with_heading"])
def test_heading_follows_the_velocity_when_moving(name):
    traj = TRAJECTORIES[name]()
    ref = traj.evaluate(np.linspace(0.0, traj.duration_s, 3001))
    v = ref.velocity_ned_ft_s
    moving = np.hypot(v[:, 0], v[:, 1]) > HEADING_MIN_SPEED_FT_S
    off = (ref.heading_rad - np.arctan2(v[:, 1], v[:, 0]) + np.pi) % (2 * np.pi) - np.pi
    assert np.max(np.abs(off[moving])) < 1e-7


def test_vectorised_and_scalar_evaluation_agree_and_shapes_follow_the_input():
    traj = all_regime()
    t = np.array([[0.0, 12.3], [100.0, 249.0]])
    ref = traj.evaluate(t)
    assert ref.position_ned_ft.shape == (2, 2, 3) and ref.heading_rad.shape == (2, 2)
    one = traj.evaluate(12.3)
    assert one.position_ned_ft.shape == (3,) and one.heading_rad.shape == ()
    np.testing.assert_allclose(one.position_ned_ft, ref.position_ned_ft[0, 1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.position_ned_ft(100.0), ref.position_ned_ft[1, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.velocity_ned_ft_s(100.0), ref.velocity_ned_ft_s[1, 0], rtol=0, atol=1e-12)
    assert traj.heading_rad(249.0) == pytest.approx(ref.heading_rad[1, 1])
    assert traj.heading_rate_rad_s(100.0) == pytest.approx(ref.heading_rate_rad_s[1, 0])


def test_beyond_its_ends_the_reference_flies_straight_at_its_end_velocity():
    traj = CruiseClimbingTurn().build(ORIGIN, 0.0)  # ends in straight cruise
    T = traj.duration_s
    end, later = traj.evaluate(T), traj.evaluate(T + 3.0)
    np.testing.assert_allclose(later.position_ned_ft, end.position_ned_ft + 3.0 * end.velocity_ned_ft_s, atol=1e-9)
    np.testing.assert_allclose(later.velocity_ned_ft_s, end.velocity_ned_ft_s)
    assert np.all(later.acceleration_ned_ft_s2 == 0.0) and later.heading_rate_rad_s == 0.0
    assert later.heading_rad == pytest.approx(end.heading_rad)
    before = traj.evaluate(-2.0)
    np.testing.assert_allclose(before.position_ned_ft, ORIGIN + np.array([-240.0, 0.0, 0.0]), atol=1e-9)


# ------------------------------------------------------------------------------------------------ all-regime


def test_all_regime_phases_with_the_default_parameters():
    p = AllRegime()
    traj = all_regime()
    assert traj.duration_s == 250.0 and traj.kind == "all_regime" and traj.parameters["radius_ft"] == 1200.0
    hover = traj.evaluate(np.linspace(0.0, p.hover_start_s, 50))
    assert np.allclose(hover.position_ned_ft, ORIGIN, atol=1e-9) and np.allclose(hover.velocity_ned_ft_s, 0.0)
    end = traj.evaluate(np.linspace(250.0 - p.hover_end_s, 250.0, 50))
    assert np.allclose(end.velocity_ned_ft_s, 0.0, atol=1e-9)
    assert np.allclose(end.position_ned_ft[:, 2], ORIGIN[2], atol=1e-6)  # back at the initial altitude

    def speed(t):
        v = traj.velocity_ned_ft_s(t)
        return math.hypot(v[0], v[1])

    assert speed(40.0) == pytest.approx(30.0) and speed(70.0) == pytest.approx(80.0)
    assert speed(86.0) == pytest.approx(100.0) and speed(146.0) == pytest.approx(100.0) and speed(236.0) == pytest.approx(0.0)
    assert -traj.velocity_ned_ft_s(40.0)[2] == pytest.approx(6.3)  # climbing
    assert traj.velocity_ned_ft_s(200.0)[2] == pytest.approx(4.5)  # descending
    assert traj.velocity_ned_ft_s(110.0)[2] == pytest.approx(0.0, abs=1e-12)  # level cruise
    peak_alt = -traj.position_ned_ft(110.0)[2] + ORIGIN[2]
    assert peak_alt == pytest.approx(6.3 * 60.0, abs=1e-6)  # 378 ft up


def test_all_regime_helices_have_constant_radius():
    p = AllRegime()
    traj = all_regime()
    # the ascent helix starts at the origin heading north, turning right: its centre is R to the east
    t = np.linspace(0.0, 70.0, 2001)
    xy = traj.position_ned_ft(t)[:, :2]
    r = np.linalg.norm(xy - (ORIGIN[:2] + [0.0, p.radius_ft]), axis=1)
    assert np.max(np.abs(r - p.radius_ft)) < 1e-6
    # the descent helix: after its entry blend, the path curves at 1/R about a fixed centre
    t = np.linspace(152.0, 236.0, 2001)
    ref = traj.evaluate(t)
    v, a = ref.velocity_ned_ft_s, ref.acceleration_ned_ft_s2
    centre = ref.position_ned_ft[:, :2] + p.radius_ft * np.stack([-np.sin(ref.heading_rad), np.cos(ref.heading_rad)], 1)
    moving = np.hypot(v[:, 0], v[:, 1]) > 1.0
    assert np.max(np.ptp(centre[moving], axis=0)) < 1e-6
    assert np.all(ref.heading_rate_rad_s[moving] > 0.0)  # right turn


def test_all_regime_is_smooth_gentle_and_within_the_envelope():
    traj = all_regime()
    profile = AllRegime().profile()
    # continuity of velocity and acceleration across every breakpoint of the design
    for tb in profile.breakpoints:
        lo, hi = traj.evaluate(tb - 1e-7), traj.evaluate(tb + 1e-7)
        assert np.max(np.abs(hi.velocity_ned_ft_s - lo.velocity_ned_ft_s)) < 1e-5
        assert np.max(np.abs(hi.acceleration_ned_ft_s2 - lo.acceleration_ned_ft_s2)) < 1e-4
    ref = traj.evaluate(np.linspace(0.0, 250.0, 25001))
    v, a = ref.velocity_ned_ft_s, ref.acceleration_ned_ft_s2
    vh = np.hypot(v[:, 0], v[:, 1])
    along = np.where(vh > 1e-9, (v[:, 0] * a[:, 0] + v[:, 1] * a[:, 1]) / np.maximum(vh, 1e-9), 0.0)
    lateral = np.where(vh > 1e-9, (v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]) / np.maximum(vh, 1e-9), 0.0)
    assert np.max(np.abs(along)) <= 3.0 + 1e-9  # 1.5 * 20 ft/s / 10 s, the steepest ramp
    assert np.max(vh) == pytest.approx(100.0)
    bank = np.degrees(np.arctan(np.max(np.abs(lateral)) / G))
    assert 10.0 < bank < 15.0
    assert -7.5 <= np.min(v[:, 2]) and np.max(v[:, 2]) <= 35.0 / 3.0


def test_all_regime_rejects_inconsistent_parameters():
    with pytest.raises(FieldError, match="transition_speed_ft_s"):
        AllRegime(low_speed_ft_s=90.0)
    with pytest.raises(FieldError, match="cruise_speed_ft_s"):
        AllRegime(cruise_speed_ft_s=60.0)
    with pytest.raises(FieldError, match="accelerate_s.*too short") as err:
        AllRegime(accelerate_s=2.0)
    assert f"{MAX_ACCEL_FT_S2:.2f}" in str(err.value)
    with pytest.raises(FieldError, match="blend_s"):
        AllRegime(blend_s=50.0)


def test_left_turns_mirror_right_turns():
    right = AllRegime().build(np.zeros(3), 0.0)
    left = AllRegime(turn="left").build(np.zeros(3), 0.0)
    t = np.linspace(0.0, 250.0, 501)
    pr, pl = right.position_ned_ft(t), left.position_ned_ft(t)
    np.testing.assert_allclose(pl[:, [0, 2]], pr[:, [0, 2]], atol=1e-9)
    np.testing.assert_allclose(pl[:, 1], -pr[:, 1], atol=1e-9)


# ------------------------------------------------------------------------------------------------ other types


def test_hover_to_cruise_and_cruise_climbing_turn():
    htc = HoverToCruise(hover_s=5.0, cruise_speed_ft_s=60.0, accelerate_s=30.0, cruise_s=10.0).build(ORIGIN, 0.5)
    assert htc.duration_s == 45.0
    end = htc.evaluate(45.0)
    assert np.linalg.norm(end.velocity_ned_ft_s) == pytest.approx(60.0)
    # straight along the initial heading: 30 s of smoothstep from 0 to 60 ft/s covers 900 ft, then 600 ft
    np.testing.assert_allclose(end.position_ned_ft, ORIGIN + 1500.0 * np.array([math.cos(0.5), math.sin(0.5), 0.0]),
                               atol=1e-6)
    cct = CruiseClimbingTurn(speed_ft_s=120.0, radius_ft=2000.0, climb_rate_ft_s=5.0).build(ORIGIN, 0.0)
    mid = cct.evaluate(40.0)
    assert mid.heading_rate_rad_s == pytest.approx(120.0 / 2000.0)
    assert -mid.velocity_ned_ft_s[2] == pytest.approx(5.0)
    assert np.linalg.norm(mid.velocity_ned_ft_s[:2]) == pytest.approx(120.0)


def test_bezier_passes_through_its_waypoints_with_their_velocities():
    traj = bezier()
    ref = traj.evaluate(np.array([0.0, 10.0, 25.0, 35.0, 50.0]))
    np.testing.assert_allclose(ref.position_ned_ft[[0, 2, 4]], [[0, 0, -100], [600, 400, -150], [300, 900, -130]],
                               atol=1e-9)
    np.testing.assert_allclose(ref.velocity_ned_ft_s[[0, 2, 3, 4]], 0.0, atol=1e-9)
    # Bessel tangent at waypoint 1: the slopes of its two segments weighted by the other's duration
    s0 = np.array([200, 50, -20.0]) / 10.0
    s1 = np.array([400, 350, -30.0]) / 15.0
    np.testing.assert_allclose(ref.velocity_ned_ft_s[1], (s0 * 15.0 + s1 * 10.0) / 25.0, atol=1e-9)


def test_a_stationary_reference_holds_its_heading():
    traj = bezier()
    assert traj.heading_rad(0.0) == pytest.approx(0.4)  # at rest at the start: the initial heading
    assert traj.heading_rate_rad_s(0.0) == 0.0
    # the dwell (25 s to 35 s): the heading of the motion that ended it, held
    before = traj.evaluate(np.linspace(20.0, 25.0, 2001))
    v = before.velocity_ned_ft_s
    last_moving = np.flatnonzero(np.hypot(v[:, 0], v[:, 1]) >= HEADING_MIN_SPEED_FT_S)[-1]
    held = traj.evaluate(np.linspace(25.0, 35.0, 50))
    assert np.ptp(held.heading_rad) == 0.0 and np.all(held.heading_rate_rad_s == 0.0)
    assert held.heading_rad[0] == pytest.approx(before.heading_rad[last_moving], abs=1e-3)


def test_headings_are_continuous_through_full_turns():
    traj = CruiseClimbingTurn(radius_ft=1000.0, speed_ft_s=100.0, turn_s=130.0).build(ORIGIN, 3.0)
    psi = traj.heading_rad(np.linspace(0.0, traj.duration_s, 5001))
    assert np.max(np.abs(np.diff(psi))) < 0.01 and psi[-1] - psi[0] > 4 * math.pi
    t = np.linspace(0.0, 50.0, 1001)  # a Bezier circle through many turns, heading from its velocity
    p = np.stack([500 * np.sin(t / 5), 500 * (1 - np.cos(t / 5)), np.zeros_like(t)], axis=1)
    circle = series_trajectory(t, p)
    psi = circle.heading_rad(np.linspace(0.5, 49.5, 5001))
    assert np.max(np.abs(np.diff(psi))) < 0.01 and psi[-1] - psi[0] == pytest.approx(49.0 / 5.0, rel=1e-3)


def test_a_time_series_with_a_heading_column_uses_it():
    traj = series(True)
    np.testing.assert_allclose(traj.heading_rad(np.array([0.0, 20.0, 40.0])), np.radians([0.0, 200.0, 400.0]), atol=1e-9)
    assert traj.heading_rate_rad_s(13.0) == pytest.approx(math.radians(10.0))


def test_a_linear_time_series_has_each_segments_velocity_and_no_acceleration():
    t = np.array([0.0, 2.0, 5.0])
    p = np.array([[0.0, 0.0, -100.0], [20.0, 0.0, -100.0], [20.0, 30.0, -106.0]])
    ref = series_trajectory(t, p, interpolation="linear").evaluate(np.array([0.0, 1.0, 2.0, 4.0, 5.0]))
    np.testing.assert_allclose(ref.position_ned_ft[[0, 2, 4]], p, atol=1e-12)
    np.testing.assert_allclose(ref.position_ned_ft[[1, 3]], [[10.0, 0.0, -100.0], [20.0, 20.0, -104.0]], atol=1e-12)
    # at a sample, the segment that starts there; at the end, the last segment's
    np.testing.assert_allclose(ref.velocity_ned_ft_s, [[10, 0, 0], [10, 0, 0], [0, 10, -2], [0, 10, -2], [0, 10, -2]])
    assert np.all(ref.acceleration_ned_ft_s2 == 0.0)
    np.testing.assert_allclose(ref.heading_rad, [0.0, 0.0, math.pi / 2, math.pi / 2, math.pi / 2])  # steps
    with pytest.raises(ValueError, match="interpolation must be one of pchip, akima, linear, cubic"):
        series_trajectory(t, p, interpolation="spline")


# ------------------------------------------------------------------------------------------------ path sampling


def test_sample_path_is_dense_evenly_spaced_and_keeps_both_ends():
    traj = all_regime()
    pts = traj.sample_path(2.0)
    gaps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert np.all(gaps <= 2.0 * 1.1) and np.median(gaps) == pytest.approx(2.0, rel=0.05)
    np.testing.assert_allclose(pts[0], traj.position_ned_ft(0.0))
    np.testing.assert_allclose(pts[-1], traj.position_ned_ft(traj.duration_s))
    # the hovers collapse to single points; the total length is the path's
    ref = traj.evaluate(np.linspace(0.0, 250.0, 250001))
    length = np.sum(np.linalg.norm(np.diff(ref.position_ned_ft, axis=0), axis=1))
    assert np.sum(gaps) == pytest.approx(length, rel=1e-4)
    with pytest.raises(ValueError):
        traj.sample_path(0.0)
