"""Altitude: trims in the standard atmosphere's thinner air, the LPV model's altitude axis, and both controllers
scheduling on the measured altitude."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from guamtune.simulation.atmosphere import standard_atmosphere
from guamtune.simulation.plant import Plant
from guamtune.trim import trim
from guamtune.trim.linearize import linearize
from guamtune.trim.lpv import LPVGrid, LPVModel
from guamtune.vehicle.envelope import INPUT_SCALE, OUTPUT_SCALE

REPO = Path(__file__).resolve().parents[1]
SIGMA_5000 = standard_atmosphere(5000.0)[2] / standard_atmosphere(0.0)[2]  # 0.862


def _rotor_rpm(r) -> float:
    return float(np.mean(r.effectors[:8]) * 60.0 / (2.0 * np.pi))


def test_the_default_grid_reaches_5000_ft():
    assert LPVGrid().altitude_ft[0] == 0.0 and LPVGrid().altitude_ft[-1] >= 5000.0


def test_hover_at_5000_ft_needs_the_rotor_speed_momentum_theory_asks_for():
    """The buildup model's rotors make thrust ~ rho N^2: hovering in air 0.862 as dense takes 1/sqrt(0.862) = 1.077
    times the sea-level rotor speed."""
    from guamtune.vehicle.buildup import BuildupVehicle

    vehicle = BuildupVehicle()
    sea, high = trim(vehicle, 0.0), trim(vehicle, 0.0, altitude_ft=5000.0)
    assert sea.success and high.success and high.residual < 1e-6
    assert high.rho_slug_ft3 == pytest.approx(SIGMA_5000 * sea.rho_slug_ft3)
    assert _rotor_rpm(high) / _rotor_rpm(sea) == pytest.approx(SIGMA_5000 ** -0.5, rel=0.005)


def test_the_polynomial_models_hover_does_not_change_with_density(polynomial_vehicle):
    """NASA's hover and transition schedules are forces and moments, not coefficients: only the rotor corrections and
    the damping see the density, so a hover at 5,000 ft trims as at sea level (to 0.5%), unlike the buildup model's."""
    sea, high = trim(polynomial_vehicle, 0.0), trim(polynomial_vehicle, 0.0, altitude_ft=5000.0)
    assert high.success and high.residual < 1e-6
    assert _rotor_rpm(high) == pytest.approx(_rotor_rpm(sea), rel=0.005)


@pytest.mark.parametrize("aero", ["polynomial", "buildup"])
@pytest.mark.parametrize("w_fps", [0.0, -13.0])
def test_wing_borne_trims_at_5000_ft_fly_at_a_higher_angle_of_attack(polynomial_vehicle, aero, w_fps):
    """The wing lifts qbar S CL: at the same airspeed in thinner air it needs a higher CL, so a higher angle of
    attack (pitch, on the same flight path) and, for that lift's drag and a propeller in thinner air, more pusher."""
    from guamtune.vehicle.buildup import BuildupVehicle

    vehicle = polynomial_vehicle if aero == "polynomial" else BuildupVehicle()
    sea, high = trim(vehicle, 180.0, w_fps), trim(vehicle, 180.0, w_fps, altitude_ft=5000.0)
    assert high.success and high.residual < 1e-6 and not high.rotors_on
    assert np.degrees(high.theta_rad - sea.theta_rad) > 1.0
    assert high.effectors[8] > sea.effectors[8]


def _normalised(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``[A, B]`` in the paper's normalised states and inputs (so that every entry weighs alike)."""
    rows = OUTPUT_SCALE[:, None]
    return np.hstack([A * OUTPUT_SCALE[None, :] / rows, B * INPUT_SCALE[None, :] / rows])


@pytest.mark.parametrize("u_fps, w_fps", [(40.0, 0.0), (120.0, -7.5), (180.0, 0.0), (200.0, 5.85)])
def test_the_model_interpolated_at_2500_ft_is_closer_to_a_direct_linearisation_than_sea_levels(
        polynomial_vehicle, lpv, u_fps, w_fps):
    """On grid speeds and climb rates, half-way between the grid's altitudes: the interpolated model, trim state and
    trim effectors against a trim and linearisation at 2,500 ft, and against the sea-level model."""
    plant = Plant(polynomial_vehicle)
    r = trim(polynomial_vehicle, u_fps, w_fps, altitude_ft=2500.0, plant=plant)
    direct = linearize(plant, r)
    assert 0.0 < 2500.0 < lpv.grid.altitude_ft[-1] and 2500.0 not in lpv.grid.altitude_ft
    at, sea = lpv.at(u_fps, w_fps, altitude_ft=2500.0), lpv.at(u_fps, w_fps, altitude_ft=0.0)
    target = _normalised(direct.A, direct.B)
    err_at = np.linalg.norm(_normalised(at.A, at.B) - target)
    err_sea = np.linalg.norm(_normalised(sea.A, sea.B) - target)
    assert err_at < 0.2 * err_sea
    for name, scale in (("x_trim", OUTPUT_SCALE), ("u_trim", INPUT_SCALE)):
        err_at = np.linalg.norm((getattr(at, name) - getattr(direct, name)) / scale)
        err_sea = np.linalg.norm((getattr(sea, name) - getattr(direct, name)) / scale)
        assert err_at <= max(0.5 * err_sea, 1e-4), name  # 1e-4: the rotor-borne trims do not change (polynomial)


def _sea_level_only(lpv: LPVModel) -> LPVModel:
    """The LPV model's sea-level models alone (every altitude then schedules them): the models before altitude."""
    s = lambda a: a[:, :, :, :1]  # noqa: E731
    return LPVModel(grid=replace(lpv.grid, altitude_ft=(0.0,)), A=s(lpv.A), B=s(lpv.B), C=s(lpv.C), D=s(lpv.D),
                    x_trim=s(lpv.x_trim), u_trim=s(lpv.u_trim), residual=s(lpv.residual), success=s(lpv.success),
                    key=lpv.key + "-sea-level")


@pytest.fixture(scope="module")
def cruise_at_5000_ft(tmp_path_factory) -> Path:
    """The shipped wing-borne climbing turn (168 ft/s), flown from 5,000 ft instead of 1,000 ft, its first 20 s."""
    text = (REPO / "configs" / "scenarios" / "cruise_climb_turn.yaml").read_text()
    assert text.count("  altitude_ft: 1000.0\n") == 1 and "\ndt_s:" in text
    text = text.replace("  altitude_ft: 1000.0\n", "  altitude_ft: 5000.0\n")
    text = text.replace("\ndt_s:", "\nduration_s: 20.0\ndt_s:")
    path = tmp_path_factory.mktemp("altitude") / "cruise_5000.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("controller", ["mpc_tuned", "rslqr"])
def test_a_wing_borne_flight_at_5000_ft_tracks_better_scheduled_on_altitude(polynomial_vehicle, lpv, cruise_at_5000_ft,
                                                                           controller):
    """With only the sea-level models the MPC holds the sea-level trim's pitch, 1.85 deg low at 5,000 ft, and sinks
    (65 ft off the path in 20 s, 376 ft over the whole turn, against 8.6 ft scheduled); the RSLQR drifts less (max
    13.9 against 12.1 ft, RMS 9.0 against 5.8 ft in 20 s)."""
    from guamtune.control.specs import load_controller
    from guamtune.flight.closed_loop import fly
    from guamtune.scenario.scenario import load_scenario

    scenario = load_scenario(cruise_at_5000_ft)
    assert scenario.initial.altitude_ft == 5000.0 and scenario.duration_s == 20.0
    spec = load_controller(REPO / "configs" / "controllers" / f"{controller}.yaml")
    scheduled = fly(scenario, spec, polynomial_vehicle, lpv).metrics
    sea_level = fly(scenario, spec, polynomial_vehicle, _sea_level_only(lpv)).metrics
    for m in (scheduled, sea_level):
        assert m["completed"] and m["attitude_violation_count"] == 0 and m["command_limit_violation_time_s"] == 0.0
    assert scheduled["max_path_deviation_ft"] < sea_level["max_path_deviation_ft"]
    assert scheduled["rms_path_deviation_ft"] < 0.7 * sea_level["rms_path_deviation_ft"]
    if controller == "mpc_tuned":
        assert scheduled["max_path_deviation_ft"] < 10.0 < 30.0 < sea_level["max_path_deviation_ft"]


@pytest.mark.parametrize("altitude_ft", [0.0, 2500.0, 5000.0, 7000.0])
def test_no_interpolation_across_the_rotor_stop_at_any_altitude(lpv, altitude_ft):
    """At and above the rotor stop (160 ft/s) every grid point a scheduling point uses has the lift rotors at rest,
    whatever the altitude (the regime is one of airspeed; the altitude axis only adds corners)."""
    for u_fps in (160.0, 161.0, 165.0):
        for w_fps in (-13.0, -5.0, 0.0, 13.0):
            wts = lpv.weights(u_fps, w_fps, altitude_ft=altitude_ft)
            assert {i[3] for i in wts.indices} <= set(range(len(lpv.grid.altitude_ft)))
            assert all(lpv.grid.u_fps[i[0]] >= 160.0 and not lpv.u_trim[i][:8].any() for i in wts.indices)


def test_the_mpc_refreshes_its_model_when_the_altitude_has_moved_enough(polynomial_vehicle):
    """Level at 180 ft/s: a flight 600 ft above the model's altitude keeps the model (600 / MODEL_UPDATE_FT_PER_FPS
    = 1.5 < 2 ft/s), one 1,000 ft above it refreshes it there."""
    from guamtune.control.mpc import MODEL_UPDATE_FT_PER_FPS, MPCConfig, MPCController
    from guamtune.control.outer_loop import ReferencePoint
    from guamtune.simulation.simulate import simulate
    from guamtune.trim.lpv import build_lpv

    assert MODEL_UPDATE_FT_PER_FPS == 400.0 and MPCConfig().model_update_fps == 2.0
    lpv = build_lpv(polynomial_vehicle, LPVGrid(u_fps=(175.0, 180.0, 185.0), w_fps=(0.0,), altitude_ft=(0.0, 5000.0)))

    class Level:
        altitude_ft = 1000.0

        def sample(self, t):
            return ReferencePoint(np.array([180.0 * t, 0.0, -self.altitude_ft]), np.array([180.0, 0.0, 0.0]), 0.0, 0.0)

        def preview(self, t, n):
            return np.tile([180.0, 0.0, 0.0], (n, 1)), np.zeros(n), np.zeros(n)

    plant, ref = Plant(polynomial_vehicle), Level()
    ctrl = MPCController(lpv, MPCConfig(), ref)
    updates = []
    for h in (1000.0, 1600.0, 2000.0):
        ref.altitude_ft = h
        r = trim(polynomial_vehicle, 180.0, altitude_ft=h, plant=plant)
        x0 = plant.initial_state(position_ned_ft=(0, 0, -h), velocity_body_ft_s=r.velocity_body_ft_s,
                                 euler_rad=(r.phi_rad, r.theta_rad, 0.0), effectors13=r.effectors)
        simulate(plant, ctrl, x0, 0.1)
        updates.append(ctrl.statistics.model_updates)
    assert updates == [1, 1, 2]
    assert ctrl._model_p[2] == pytest.approx(2000.0, abs=0.5)
