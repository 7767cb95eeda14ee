"""The rotor regime: the lift rotors' range over airspeed, their stop and restart with hysteresis, the flap."""

from __future__ import annotations

import math

import numpy as np
import pytest

from guamtune.units import RPM_TO_RAD_S
from guamtune.vehicle.regime import BLEND_HIGH_FPS, BLEND_LOW_FPS, REGIME, RotorRegime, RotorRegimeTracker


def test_rotor_range_follows_the_polynomial_models_branches():
    """A turning rotor never below 550 RPM (the hover models' floor below 49 kt; in the blend above it a slower rotor
    costs lift), the ceiling fading to that floor well below 102 kt, where only the cruise branch (rotors at rest) is
    valid: there they are stopped, bounds (0, 0)."""
    assert BLEND_LOW_FPS == pytest.approx(82.70, abs=0.01) and BLEND_HIGH_FPS == pytest.approx(172.16, abs=0.01)
    for v in np.arange(0.0, REGIME.fade_end_fps, 0.5):
        lo, hi = REGIME.rotor_bounds_rad_s(float(v), False)
        assert lo == pytest.approx(550.0 * RPM_TO_RAD_S) and hi >= lo
    assert REGIME.ceiling_rpm_at(BLEND_LOW_FPS) == 1600.0
    assert REGIME.ceiling_rpm_at(REGIME.fade_end_fps - 0.01) == 550.0
    assert REGIME.rotor_bounds_rad_s(REGIME.fade_end_fps, True) == (0.0, 0.0)
    assert REGIME.stopped(REGIME.fade_end_fps) and not REGIME.stopped(REGIME.fade_end_fps - 0.01)
    assert REGIME.fade_end_fps < BLEND_HIGH_FPS - 10.0


def test_ceiling_fades_to_the_floor_without_a_step():
    v = np.linspace(REGIME.fade_start_fps - 5.0, REGIME.fade_end_fps - 0.01, 2001)
    c = np.array([REGIME.ceiling_rpm_at(x) for x in v])
    assert c[0] == 1600.0 and c[-1] == 550.0
    assert np.all(np.diff(c) <= 0.0)
    band = REGIME.fade_end_fps - REGIME.fade_start_fps
    assert np.max(np.abs(np.diff(c))) < 1600.0 * math.pi / (2 * band) * (v[1] - v[0]) * 1.001  # the steepest slope
    assert REGIME.ceiling_rpm_at(0.5 * (REGIME.fade_start_fps + REGIME.fade_end_fps)) == pytest.approx(800.0)


def test_stop_and_restart_have_hysteresis_and_the_rotors_restart_at_their_floor():
    tr = RotorRegimeTracker()
    speeds = [150.0, 159.0, 160.0, 158.0, 155.5, 154.9, 157.0, 160.5]
    seen = [(tr.update(float(i), v), tr.stopped) for i, v in enumerate(speeds)]
    assert [s for _, s in seen] == [False, False, True, True, True, False, False, True]
    assert all(b == (0.0, 0.0) for b, s in seen if s)
    assert tr.restart_time_s == 5.0
    lo, hi = seen[5][0]  # restarted at 154.9 ft/s: to the floor (the ceiling has reached it there)
    assert lo == hi == pytest.approx(550.0 * RPM_TO_RAD_S)


def test_flap_follows_guams_schedule():
    assert math.degrees(REGIME.flap_rad(0.0)) == pytest.approx(-25.0)
    assert math.degrees(REGIME.flap_rad(0.5 * 50 * 1.68780985710119)) == pytest.approx(-12.5)
    assert REGIME.flap_rad(100.0) == 0.0


def test_a_regime_outside_the_blend_window_is_refused():
    with pytest.raises(ValueError, match="172.2"):
        RotorRegime(fade_end_fps=180.0)
    with pytest.raises(ValueError, match="restart"):
        RotorRegime(restart_fps=170.0)


def test_stopped_rotors_schedule_on_wing_borne_grid_points():
    """Decelerating before the restart (155-160 ft/s) the grid's trims have the rotors turning: while stopped a
    controller schedules no slower than the fade's end; turning, at the speed itself, up to the last grid speed of
    trims with turning rotors (``turning_limit_fps``, from the LPV model)."""
    tr = RotorRegimeTracker()
    tr.update(0.0, 150.0)
    assert tr.scheduling_speed(157.0) == 157.0
    tr.update(1.0, 165.0)
    tr.update(2.0, 157.0)
    assert tr.stopped and tr.scheduling_speed(157.0) == REGIME.fade_end_fps
    assert tr.scheduling_speed(170.0) == 170.0
    tr.turning_limit_fps = 157.5
    tr.update(3.0, 150.0)
    assert not tr.stopped and tr.scheduling_speed(159.0) == 157.5 and tr.scheduling_speed(120.0) == 120.0
