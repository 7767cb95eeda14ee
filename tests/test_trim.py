"""Trim across the envelope: equilibrium residuals, limits, continuity, and GUAM's own trims as a reference."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from guamtune.errors import GuamtuneInputError
from guamtune.simulation.plant import Plant
from guamtune.trim import TrimSchedule, trim
from guamtune.units import KNOT_FT_S
from guamtune.vehicle.numbering import engine_to_paper
from guamtune.vehicle.regime import REGIME, RotorRegime

RPM = 2 * math.pi / 60


@pytest.fixture(scope="module")
def plant(polynomial_vehicle):
    return Plant(polynomial_vehicle)


@pytest.fixture(scope="module")
def level_sweep(polynomial_vehicle, plant):
    seed, out = None, []
    for u in np.arange(0.0, 220.0 + 1e-9, 5.0):
        seed = trim(polynomial_vehicle, float(u), 0.0, plant=plant, initial=seed)
        out.append(seed)
    return out


def _check_limits(r):
    e = r.effectors
    assert abs(r.theta_rad) <= math.radians(30) + 1e-12 and abs(r.phi_rad) <= math.radians(30) + 1e-12
    assert np.all(e[:8] >= -1e-12) and np.all(e[:8] <= 1600 * RPM + 1e-9)
    assert 0.0 <= e[8] <= 2000 * RPM + 1e-9
    assert -math.radians(30) - 1e-12 <= e[9] <= 1e-12
    assert np.all(np.abs(e[10:]) <= math.radians(30) + 1e-12)


def test_level_trims_converge_everywhere(level_sweep, plant):
    for r in level_sweep:
        assert r.success, (r.u_fps, r.residual, r.message)
        assert r.residual < 1e-6
        _check_limits(r)
        # the residual is what the 6-DOF says at the returned state: recompute it independently
        acc = plant.rigid_body_derivative(r.rigid_body_state(), r.effectors, r.rho_slug_ft3, r.a_fps)[3:9]
        assert np.max(np.abs(acc)) < 1e-6


@pytest.mark.parametrize("w_fps", [-7.5, 11.7])
def test_climb_and_descent_trims_converge(polynomial_vehicle, plant, w_fps):
    seed = None
    for u in np.arange(0.0, 200.0 + 1e-9, 10.0):
        seed = trim(polynomial_vehicle, float(u), w_fps, plant=plant, initial=seed)
        assert seed.success and seed.residual < 1e-6, (u, w_fps, seed.residual, seed.message)
        _check_limits(seed)
        # heading-frame velocity: the flight path is what was asked for
        vel = seed.velocity_body_ft_s
        cth, sth, cph, sph = math.cos(seed.theta_rad), math.sin(seed.theta_rad), math.cos(seed.phi_rad), math.sin(seed.phi_rad)
        rot = np.array([[cth, sth * sph, sth * cph], [0, cph, -sph], [-sth, cth * sph, cth * cph]])  # body -> heading
        np.testing.assert_allclose(rot @ vel, [u, 0.0, w_fps], atol=1e-9)


def test_schedule_like_guams(level_sweep):
    """Pusher off at hover, rotors within the regime's range (550 RPM floor at low speed, at most the fading
    ceiling, stopped from the fade's end), flap from -25 deg to 0, pitch within GUAM's range."""
    by_u = {r.u_fps: r for r in level_sweep}
    assert by_u[0.0].effectors[8] == 0.0
    assert all(np.all(r.effectors[:8] == 0.0) and not r.rotors_on for r in level_sweep if r.u_fps >= 160.0)
    assert all(np.all(r.effectors[:8] >= 550 * RPM - 1e-9) for r in level_sweep if r.u_fps < 90.0)
    assert all(np.all(r.effectors[:8] <= REGIME.ceiling_rpm_at(r.u_fps) * RPM + 1e-9) for r in level_sweep)
    assert by_u[0.0].effectors[9] == pytest.approx(math.radians(-25), abs=math.radians(1.0))
    assert all(r.effectors[9] > math.radians(-1.0) for r in level_sweep if r.u_fps >= 90.0)
    # hover rotor speeds near GUAM's (~900 RPM), no rotor idle and none near its limit
    hover_rpm = by_u[0.0].effectors[:8] / RPM
    assert np.all((hover_rpm > 820) & (hover_rpm < 1000))


def test_schedule_continuous_except_in_the_fade_band(level_sweep):
    """The trims leave the rotors for the wing once, inside the fade band (145-160 ft/s): there the rotors' trim
    family (about 550 RPM) ends where the ceiling falls below it."""
    rows = np.array([np.r_[math.degrees(r.theta_rad), r.effectors[:9] / RPM, np.degrees(r.effectors[9:])] for r in level_sweep])
    u = np.array([r.u_fps for r in level_sweep])
    jumps = np.abs(np.diff(rows, axis=0))
    smooth = ~((u[:-1] >= REGIME.fade_start_fps) & (u[1:] <= REGIME.fade_end_fps))
    # per 5 ft/s: under 2 deg of pitch, 4 deg of a surface (the elevator takes over
    # the pitch trim once the rear rotors reach their floor), 120 RPM of a lift rotor and 200 RPM of the pusher
    # (it starts from rest at hover, its speed roughly proportional to airspeed), except across the rotor stop
    assert np.all(jumps[smooth][:, 0] < 2.0)
    assert np.all(jumps[smooth][:, 1:9] < 120.0)
    assert np.all(jumps[smooth][:, 9] < 200.0)
    assert np.all(jumps[smooth][:, 10:] < 4.0)


def test_cruise_matches_guam_trim_table(polynomial_vehicle, plant, guam_data_dir):
    """Wing-borne, the trim is determined by physics: pitch and pusher speed match NASA's own trims."""
    table = pd.read_csv(guam_data_dir / "trim_table_poly.csv")
    for _, row in table[(table.u_cmd > 161.0) & (table.u_cmd < 221.0)].iterrows():
        r = trim(polynomial_vehicle, float(row.u_cmd), float(row.w_cmd), plant=plant)
        assert r.success
        assert math.degrees(r.theta_rad) == pytest.approx(math.degrees(row.theta), abs=0.5)
        assert r.effectors[8] == pytest.approx(row.n9, rel=0.03)


def test_guam_hover_trim_is_an_equilibrium_of_our_plant(plant, guam_data_dir):
    """NASA's level trims are equilibria of NASA's model; ours must agree (to GUAM's 1.3e-4 ft/s^2)."""
    from guamtune.simulation.kinematics import quaternion_from_euler
    from guamtune.trim.equilibrium import body_velocity

    table = pd.read_csv(guam_data_dir / "trim_table_poly.csv")
    for _, row in table[table.w_cmd == 0.0].iterrows():
        x = np.zeros(13)
        x[3:6] = body_velocity(row.u, row.w, row.phi, row.theta)
        x[6:9] = (row.p, row.q, row.r)
        x[9:13] = quaternion_from_euler(row.phi, row.theta, 0.0)
        eff = np.r_[engine_to_paper(row[[f"n{k}" for k in range(1, 10)]].to_numpy(float)),
                    row.flap, row.aileron, row.elevator, row.rudder]
        acc = plant.rigid_body_derivative(x, eff, 0.0023769, 1116.45)[3:6]
        assert np.max(np.abs(acc)) < 2e-3, (row.u_cmd, acc)


def test_turning_trim(polynomial_vehicle, plant):
    """A coordinated turn: banked into the turn, body rates of the heading rate, still an equilibrium."""
    turn = math.radians(6.0)
    r = trim(polynomial_vehicle, 100.0, 0.0, turn, plant=plant)
    assert r.success and r.residual < 1e-6
    assert r.phi_rad > math.radians(3.0)  # right turn, right bank: tan(phi) ~ V psi_dot / g
    assert math.degrees(r.phi_rad) == pytest.approx(math.degrees(math.atan(100.0 * turn / 32.174)), abs=1.5)
    np.testing.assert_allclose(np.linalg.norm(r.rates_rad_s), turn, rtol=1e-9)


def test_left_right_symmetry_of_level_hover(level_sweep):
    r = level_sweep[0]
    assert abs(math.degrees(r.phi_rad)) < 0.5
    assert abs(math.degrees(r.effectors[10])) < 2.0


def test_out_of_envelope_is_refused(polynomial_vehicle, plant):
    with pytest.raises(GuamtuneInputError, match="outside the envelope"):
        trim(polynomial_vehicle, 300.0, plant=plant)
    with pytest.raises(GuamtuneInputError):
        trim(polynomial_vehicle, -10.0, plant=plant)


def test_impossible_trim_reports_failure_with_residual(polynomial_vehicle, plant):
    """Wing-borne at 90 ft/s, the wing cannot carry the vehicle: no success, the residual is reported."""
    sched = TrimSchedule(regime=RotorRegime(hover_end_fps=84.0, fade_start_fps=85.0, fade_end_fps=88.0,
                                            restart_fps=87.0))
    r = trim(polynomial_vehicle, 90.0, plant=plant, schedule=sched)
    assert not r.success
    assert r.residual > 1e-3
    assert "no equilibrium" in r.message or "no valid branch" in r.message


def model_branch(u_kt: float, rotors_rpm: np.ndarray, n9_rpm: float) -> str | None:
    """The polynomial model's branch at a trim, by MODEL.md's rules in their order (None: no valid branch)."""
    lo, hi, amax = float(np.min(rotors_rpm)), float(np.max(rotors_rpm)), float(np.max(np.abs(rotors_rpm)))
    if -5.1 <= u_kt <= 45.9 and lo >= 550 and n9_rpm == 0:
        return "hover"
    if -5.1 <= u_kt <= 96.9 and lo >= 550 and n9_rpm >= 750:
        return "transition"
    if 44.1 < u_kt <= 96.9 and lo >= 550 and 0 <= n9_rpm < 750:
        return "transition, slow pusher"
    if 49 <= u_kt <= 132.6 and amax <= 1 and n9_rpm >= 550:
        return "cruise"
    if 49 <= u_kt <= 132.6 and amax == 0 and n9_rpm == 0:
        return "glider"
    if -5.1 <= u_kt <= 45.9 and lo >= 550 and 0 < n9_rpm < 750:
        return "hover-transition blend"
    if 49 <= u_kt <= 102 and hi > 0:
        return "transition-cruise blend"
    if 49 <= u_kt <= 132.6 and lo == 0 and 0 < n9_rpm < 550:
        return "cruise-glider blend"
    return None


@pytest.mark.parametrize("w_fps", [-13.0, 0.0, 13.0])
def test_trims_across_the_hand_over_converge_in_the_models_domain(polynomial_vehicle, plant, w_fps):
    """Every 2.5 ft/s over 100-200 ft/s (level, climbing and descending at 13 ft/s): converged to 1e-6, in a valid
    branch by MODEL.md's rules (the transition-cruise blend while the rotors turn, the cruise branch above 102 kt),
    the rotors within the regime's range, stopped from the fade's end."""
    seed, branches = None, set()
    for u in np.arange(100.0, 200.0 + 1e-9, 2.5):
        r = trim(polynomial_vehicle, float(u), w_fps, plant=plant, initial=seed)
        assert r.success and r.residual < 1e-6, (u, r.residual, r.message)
        seed = r
        rotors_rpm, n9_rpm = r.effectors[:8] / RPM, r.effectors[8] / RPM
        branch = model_branch(r.velocity_body_ft_s[0] / KNOT_FT_S, rotors_rpm, n9_rpm)
        assert branch is not None, u
        assert np.all(rotors_rpm <= REGIME.ceiling_rpm_at(r.airspeed_fps) + 1e-6)
        if r.airspeed_fps >= REGIME.fade_end_fps:
            assert np.all(rotors_rpm == 0.0) and branch == "cruise", (u, branch)
        branches.add(branch)
    assert "cruise" in branches and branches <= {"transition", "transition-cruise blend", "cruise"}
