"""The controllers' shared reference states: a banked, turning state flies the commanded heading-frame velocity."""

from __future__ import annotations

import math

import numpy as np

from guamtune.control.tracking import heading_velocity, tracked_outputs, turn_pitch_rad, turn_reference_states
from guamtune.trim import trim


def test_reference_states_invert_the_heading_velocity():
    rng = np.random.default_rng(3)
    n = 50
    x_trim = np.zeros(8)
    vh = rng.uniform(-30.0, 150.0, (n, 3))
    psi_dot = rng.uniform(-0.2, 0.2, n)
    phi = rng.uniform(-0.5, 0.5, n)
    x_trim[3] = 0.1
    ref = turn_reference_states(x_trim, vh, psi_dot, phi)
    for k in range(n):
        np.testing.assert_allclose(heading_velocity(ref[k]), vh[k], atol=1e-10)
        out = tracked_outputs(ref[k])
        assert math.isclose(out[3], psi_dot[k], abs_tol=1e-12)
        assert ref[k, 3] == x_trim[3] and ref[k, 7] == phi[k]


def test_banked_reference_keeps_the_track_on_the_heading():
    # at angle of attack a bank needs body v = w sin(phi): without it the track slips off the heading
    x_trim = np.array([99.3, 11.6, 0.0, math.radians(6.66), 0.0, 0.0, 0.0, 0.0])
    vh = heading_velocity(x_trim)
    phi = math.radians(15.0)
    ref = turn_reference_states(x_trim, vh, 0.08, phi)[0]
    assert ref[4] > 0.25 * x_trim[1]  # ~ w sin(15 deg)
    naive = x_trim.copy()
    naive[7] = phi
    assert abs(heading_velocity(naive)[1]) > 2.5  # ft/s of slip, what the old reference asked for


def test_reference_states_match_a_turning_trim(polynomial_vehicle):
    # the steady turn found by the trim solver is the state the reference asks for at its bank and pitch
    turn_rate = 100.0 / 1200.0
    t = trim(polynomial_vehicle, 100.0, 0.0, turn_rate)
    assert t.success
    x8 = t.state8
    level = x8.copy()
    level[7] = 0.0
    ref = turn_reference_states(level, [[100.0, 0.0, 0.0]], turn_rate, t.phi_rad)[0]
    np.testing.assert_allclose(ref, x8, atol=1e-8)
    assert abs(t.phi_rad) > math.radians(10.0)


def test_turn_pitch_gives_the_body_w_asked_for():
    """Banked at the pitch of ``turn_pitch_rad`` the reference state's body w is the level trim's plus the extra
    (a second route: the exact inverse in ``turn_reference_states``); unbanked and with no extra it is the trim's
    pitch; and the trim's pitch alone, banked, would lose body w (angle of attack) by the factor cos(phi)."""
    rng = np.random.default_rng(5)
    n = 40
    theta_trim = 0.12
    vh = np.column_stack([rng.uniform(150.0, 200.0, n), np.zeros(n), rng.uniform(-13.0, 13.0, n)])
    phi = rng.uniform(-0.4, 0.4, n)
    extra = rng.uniform(0.0, 3.0, n)
    w_trim = math.sin(theta_trim) * vh[:, 0] + math.cos(theta_trim) * vh[:, 2]
    x_trim = np.zeros(8)
    x_trim[3] = theta_trim
    theta = turn_pitch_rad(theta_trim, vh, phi, extra)
    ref = turn_reference_states(x_trim, vh, 0.0, phi, theta)
    np.testing.assert_allclose(ref[:, 1], w_trim + extra, atol=1e-9)
    np.testing.assert_allclose(ref[:, 3], theta)
    for k in range(n):
        np.testing.assert_allclose(heading_velocity(ref[k]), vh[k], atol=1e-9)
    np.testing.assert_allclose(turn_pitch_rad(theta_trim, vh, np.zeros(n), np.zeros(n)), theta_trim, atol=1e-12)
    level = turn_reference_states(x_trim, vh, 0.0, phi)
    np.testing.assert_allclose(level[:, 1], np.cos(phi) * w_trim, atol=1e-9)
