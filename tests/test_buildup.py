"""The buildup model: interface, rotor physics against momentum theory, symmetry, control signs, kernels, trims.

Comparisons with NASA's polynomial model (``polynomial_vehicle``) are skipped where the data is not available;
everything else runs on a fresh install.
"""

from __future__ import annotations

import json
import math
import re
from importlib import resources

import numpy as np
import pytest
import yaml

from guamtune.errors import GuamDataError, GuamtuneInputError
from guamtune.io.guam_data import POLYNOMIAL_FILE
from guamtune.simulation.plant import Plant
from guamtune.trim import trim
from guamtune.trim.linearize import STATE_NAMES, linearize
from guamtune.vehicle import AERO_MODELS, load_vehicle, resolve_aero
from guamtune.vehicle.buildup import BuildupVehicle, load_buildup_model
from guamtune.vehicle.buildup.parameters import parse_buildup_model
from guamtune.vehicle.config import VehicleConfig
from guamtune.vehicle.numbering import gang_surfaces

RPM = 2 * math.pi / 60
RHO, A = 0.0023769, 1116.45
DEG = math.pi / 180
#: paper index of each rotor's mirror image (N1<->N7, N2<->N8, N3<->N5, N4<->N6); the pusher has none
MIRROR = [6, 7, 4, 5, 2, 3, 0, 1, 8]


@pytest.fixture(scope="module")
def vehicle() -> BuildupVehicle:
    return load_vehicle("buildup")


@pytest.fixture(scope="module")
def plant(vehicle) -> Plant:
    return Plant(vehicle)


@pytest.fixture(scope="module")
def level_sweep(vehicle, plant):
    """Level trims from hover to 220 ft/s every 10 ft/s, each seeded with the previous one."""
    seed, out = None, {}
    for u in np.arange(0.0, 220.0 + 1e-9, 10.0):
        seed = trim(vehicle, float(u), 0.0, plant=plant, initial=seed)
        out[float(u)] = seed
    return out


def flight(speed: float, alpha_deg: float) -> np.ndarray:
    """``[u, v, w, p, q, r]`` of symmetric flight at ``speed`` ft/s and angle of attack ``alpha_deg``."""
    a = alpha_deg * DEG
    return np.array([speed * math.cos(a), 0.0, speed * math.sin(a), 0.0, 0.0, 0.0])


# ---------------------------------------------------------------- interface


def test_load_and_interface(vehicle):
    assert isinstance(vehicle, BuildupVehicle) and vehicle.aero == "buildup"
    assert "buildup" in AERO_MODELS
    assert vehicle.fingerprint.startswith("buildup:") and vehicle.fingerprint == BuildupVehicle().fingerprint
    x, rotors = flight(120.0, 5.0), np.r_[np.full(8, 700 * RPM), 900 * RPM]
    surf = np.array([0.05, -0.02, 0.03, 0.03, 0.01])
    fm = vehicle.forces_moments(x, rotors, surf, RHO, A)
    assert fm.shape == (6,) and np.all(np.isfinite(fm))
    tile = lambda a: np.tile(a, (3, 1))  # noqa: E731
    np.testing.assert_array_equal(vehicle.forces_moments_batch(tile(x), tile(rotors), tile(surf), RHO, A), tile(fm))
    assert vehicle.is_valid(x, rotors, surf, RHO, A)
    assert not vehicle.is_valid(x * np.nan, rotors, surf, RHO, A)


def test_fingerprint_follows_the_parameters():
    text = resources.files("guamtune.vehicle.buildup").joinpath("lift_cruise.yaml").read_text(encoding="utf-8")
    data = yaml.safe_load(text)
    data["assumptions"]["wing"]["oswald"] = 0.7
    other = BuildupVehicle(parse_buildup_model(data, "modified"))
    assert other.fingerprint != BuildupVehicle(load_buildup_model()).fingerprint


def test_bad_yaml_is_an_input_error(tmp_path):
    bad = tmp_path / "v.yaml"
    bad.write_text("format: something-else\n")
    with pytest.raises(GuamtuneInputError, match="not a buildup vehicle file"):
        BuildupVehicle.from_yaml(bad)
    with pytest.raises(GuamtuneInputError, match="not found"):
        BuildupVehicle.from_yaml(tmp_path / "missing.yaml")


def test_configuration_facts_are_guams(vehicle, guam_data_dir):
    """The YAML states GUAM's facts; converted to paper order they equal ``VehicleConfig.from_guam`` of NASA's file."""
    ref = VehicleConfig.from_guam(json.loads((guam_data_dir / "lift_cruise.json").read_text()))
    got = vehicle.config
    for name in ("inertia_slugft2", "cg_ft", "rotor_position_ft", "rotor_diameter_ft", "rotor_spin",
                 "rotor_inertia_slugft2", "rotor_axis_body"):
        np.testing.assert_allclose(getattr(got, name), getattr(ref, name), rtol=0, atol=1e-12, err_msg=name)
    for name in ("mass_slug", "wing_area_ft2", "chord_ft", "span_ft", "g_ft_s2"):
        assert getattr(got, name) == pytest.approx(getattr(ref, name), rel=1e-12), name
    assert got.actuators == ref.actuators


def test_auto_is_buildup_without_nasa_data(tmp_path, monkeypatch):
    monkeypatch.delenv("GUAMTUNE_GUAM_DATA", raising=False)
    assert resolve_aero("auto", None) == "buildup"
    assert load_vehicle("auto", None).aero == "buildup"
    assert resolve_aero("auto", tmp_path) == "polynomial"  # a directory given: auto never falls back from it
    with pytest.raises(GuamDataError, match=re.escape(f"{tmp_path / POLYNOMIAL_FILE}: file not found") + ".*"
                       "Aero model 'auto' flies the buildup model only when no GUAM data directory is given"):
        load_vehicle("auto", tmp_path)
    assert resolve_aero("buildup", None) == "buildup" and resolve_aero("polynomial", None) == "polynomial"
    with pytest.raises(GuamtuneInputError, match="unknown aero model"):
        resolve_aero("vortex-lattice")


def test_auto_is_polynomial_with_nasa_data(guam_data_dir, monkeypatch):
    monkeypatch.delenv("GUAMTUNE_GUAM_DATA", raising=False)
    assert resolve_aero("auto", guam_data_dir) == "polynomial"
    monkeypatch.setenv("GUAMTUNE_GUAM_DATA", str(guam_data_dir))
    assert resolve_aero("auto", None) == "polynomial"


# ---------------------------------------------------------------- rotor physics


def test_hover_rotor_against_momentum_theory(vehicle):
    """Hover: ``T = 2 rho A v_i^2`` and ``P = T v_i / FM`` with FM from the stated blade parameters."""
    blades = vehicle.model.lift_rotor
    radius = 5.0
    area = math.pi * radius**2
    for rpm in (600.0, 900.0, 1300.0):
        omega = rpm * RPM
        s = vehicle.propulsor_state(0, np.zeros(3), omega, RHO)
        t, vi = s.thrust_lbf, s.induced_velocity_fps
        assert t > 0
        assert t == pytest.approx(2 * RHO * area * vi**2, rel=1e-10)
        ct = t / (RHO * area * (omega * radius) ** 2)
        ideal = ct**1.5 / math.sqrt(2)
        fm = ideal / (blades.induced_power_factor * ideal + blades.solidity * blades.profile_drag / 8)
        assert s.torque_ftlbf * omega == pytest.approx(t * vi / fm, rel=1e-10)
        assert 0.6 < fm < 0.85
        np.testing.assert_allclose(s.h_force_lbf, 0.0, atol=1e-12)
    # blade-element thrust of the stated collective and twist, with the stated blade-loading limit
    s = vehicle.propulsor_state(0, np.zeros(3), 900 * RPM, RHO)
    tip = 900 * RPM * radius
    lam = s.induced_velocity_fps / tip
    rho_a_tip2 = RHO * area * tip**2
    t_lin = rho_a_tip2 * blades.solidity * blades.lift_slope_per_rad / 2 * (blades.collective_75_rad / 3 - lam / 2)
    t_max = rho_a_tip2 * blades.solidity * blades.max_blade_loading
    assert s.thrust_lbf == pytest.approx(t_lin / (1 + (t_lin / t_max) ** 4) ** 0.25, rel=1e-10)


def test_rotor_inflow_climb_edgewise_and_stopped(vehicle):
    omega = 900 * RPM
    hover = vehicle.propulsor_state(0, np.zeros(3), omega, RHO)
    climb = vehicle.propulsor_state(0, np.array([0.0, 0.0, -10.0]), omega, RHO)  # moving up, along the thrust
    descent = vehicle.propulsor_state(0, np.array([0.0, 0.0, 10.0]), omega, RHO)
    assert climb.thrust_lbf < hover.thrust_lbf < descent.thrust_lbf
    edge = vehicle.propulsor_state(0, np.array([60.0, 0.0, 0.0]), omega, RHO)
    assert edge.thrust_lbf > hover.thrust_lbf  # translational lift
    assert edge.induced_velocity_fps < hover.induced_velocity_fps
    assert edge.h_force_lbf[0] < 0 and abs(edge.h_force_lbf[1]) < 1e-9  # H-force against the edgewise flow
    # the advancing side lifts more: a rolling moment about the flight direction, opposite for opposite rotation
    mirror = vehicle.propulsor_state(MIRROR[0], np.array([60.0, 0.0, 0.0]), omega, RHO)
    assert edge.hub_moment_ftlbf[0] < -10.0  # N1 turns counter-clockwise seen from above: advancing on the right
    assert mirror.hub_moment_ftlbf[0] == pytest.approx(-edge.hub_moment_ftlbf[0], rel=1e-12)
    stopped = vehicle.propulsor_state(0, np.array([200.0, 0.0, 15.0]), 0.0, RHO)
    assert stopped.thrust_lbf == 0.0 and stopped.torque_ftlbf == 0.0 and np.all(stopped.h_force_lbf == 0.0)
    # the thrust of a slow rotor falls smoothly to nothing (continuation for the linearisation about stopped rotors)
    slow = [vehicle.propulsor_state(0, np.array([200.0, 0.0, 15.0]), w, RHO).thrust_lbf for w in (1e-3, 1e-2, 1e-1)]
    assert all(abs(t) < 1e-3 for t in slow)


def test_pusher_thrust_falls_with_airspeed(vehicle):
    omega = 1200 * RPM
    t = [vehicle.propulsor_state(8, np.array([u, 0.0, 0.0]), omega, RHO).thrust_lbf for u in (0.0, 100.0, 200.0, 260.0)]
    assert t[0] > t[1] > t[2] > 0 > t[3]


def test_reaction_torque_follows_spin(vehicle):
    """Speeding up a lift rotor yaws the airframe against its rotation: spin +1 (GUAM's label) nose left, as in GUAM."""
    x, base = np.zeros(6), np.r_[np.full(8, 900 * RPM), 0.0]
    f0 = vehicle.forces_moments(x, base, np.zeros(5), RHO, A)
    for k in (0, 1, 6, 7):  # outer rotors: no cant, the yawing moment is their torque alone
        r = base.copy()
        r[k] += 20 * RPM
        dn = vehicle.forces_moments(x, r, np.zeros(5), RHO, A)[5] - f0[5]
        assert np.sign(dn) == -vehicle.config.rotor_spin[k]


# ---------------------------------------------------------------- symmetry


@pytest.mark.parametrize("x", [np.zeros(6), np.array([0.0, 0, -7.5, 0, 0, 0]), flight(60.0, 4.0), flight(200.0, 5.0)])
def test_symmetric_flight_has_no_lateral_loads(vehicle, x):
    """Mirror-symmetric rotor speeds (mirror rotors turn opposite ways, so their torques cancel), symmetric surfaces,
    pusher off (its torque rolls the airframe): no side force, rolling or yawing moment."""
    rotors = np.r_[np.full(8, 750 * RPM), 0.0]
    surf = gang_surfaces(np.array([-10 * DEG, 0.0, 3 * DEG, 0.0]))
    fm = vehicle.forces_moments(x, rotors, surf, RHO, A)
    scale = 1.0 + abs(fm[2])
    assert abs(fm[1]) < 1e-9 * scale
    assert abs(fm[3]) < 1e-6 * scale and abs(fm[5]) < 1e-6 * scale  # the CG is 1.4e-7 ft off the plane of symmetry


def test_mirror_image(vehicle):
    """Any state and its mirror image: X, Z, M equal, Y, L, N opposite (pusher off)."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        x = np.r_[rng.uniform(-20, 200), rng.uniform(-20, 20, 2), rng.uniform(-0.5, 0.5, 3)]
        rotors = np.r_[rng.uniform(0, 1500, 8) * RPM, 0.0]
        surf = rng.uniform(-0.5, 0.5, 5)
        xm = x * np.array([1, -1, 1, -1, 1, -1])
        sm = surf[[1, 0, 3, 2, 4]] * np.array([1, 1, 1, 1, -1])
        f = vehicle.forces_moments(x, rotors, surf, RHO, A)
        g = vehicle.forces_moments(xm, rotors[MIRROR], sm, RHO, A)
        flip = np.array([1, -1, 1, -1, 1, -1])
        np.testing.assert_allclose(g, f * flip, rtol=1e-9, atol=1e-5 * (1 + np.abs(f).max()))


# ---------------------------------------------------------------- control derivatives


def _effector_signs(v, x, rotors, flap_deg=0.0) -> dict[str, np.ndarray]:
    """Sign of each force/moment change for each effector increase (surfaces by 5 deg, rotors by 30 RPM)."""
    base_g = np.array([flap_deg * DEG, 0.0, 0.0, 0.0])
    f0 = v.forces_moments(x, rotors, gang_surfaces(base_g), RHO, A)
    out = {}
    for j, name in enumerate(("flap", "aileron", "elevator", "rudder")):
        g = base_g.copy()
        g[j] += 5 * DEG
        out[name] = np.sign(np.round(v.forces_moments(x, rotors, gang_surfaces(g), RHO, A) - f0, 6))
    for k in range(9):
        r = rotors.copy()
        r[k] += 30 * RPM
        out[f"N{k + 1}"] = np.sign(np.round(v.forces_moments(x, r, gang_surfaces(base_g), RHO, A) - f0, 6))
    return out


CRUISE = (flight(200.0, 4.8), np.r_[np.zeros(8), 1200 * RPM])
TRANSITION = (flight(100.0, 6.7), np.r_[np.full(8, 700 * RPM), 940 * RPM])
HOVER = (np.zeros(6), np.r_[np.full(8, 900 * RPM), 0.0])
X_, Y_, Z_, L_, M_, N_ = range(6)


def test_control_derivative_signs(vehicle):
    s = _effector_signs(vehicle, *CRUISE)
    assert s["flap"][Z_] < 0  # trailing edge down: more lift
    assert s["elevator"][M_] < 0  # trailing edge down: nose down
    assert s["aileron"][L_] < 0  # right flaperon down, left up: roll left, GUAM's sign
    assert s["rudder"][N_] > 0 and s["rudder"][Y_] < 0  # nose right, fin pushed left
    assert s["N9"][X_] > 0  # pusher: thrust
    h = _effector_signs(vehicle, *HOVER)
    for k in range(8):
        assert h[f"N{k + 1}"][Z_] < 0  # rotor speed: thrust (up)
        assert h[f"N{k + 1}"][M_] == (1 if k % 2 == 0 else -1)  # odd N front: nose up; even N rear: nose down
        assert h[f"N{k + 1}"][L_] == (1 if k < 4 else -1)  # N1-N4 left of the plane: roll right; N5-N8: roll left


#: effector -> the forces and moments it is meant to move, compared where it has authority
SURFACES = {"flap": [Z_], "aileron": [L_], "elevator": [M_], "rudder": [Y_, N_], "N9": [X_]}
LIFT_ROTORS = {f"N{k}": [Z_, L_, M_] for k in range(1, 9)}


@pytest.mark.parametrize("case, primary", [
    (CRUISE, SURFACES),
    (TRANSITION, SURFACES | LIFT_ROTORS),
    (HOVER, {f"N{k}": [Z_, L_, M_, N_] for k in range(1, 9)}),  # in hover the yawing moment is the rotor torque
], ids=["cruise", "transition", "hover"])
def test_control_derivative_signs_match_the_polynomial_model(vehicle, polynomial_vehicle, case, primary):
    """Each effector moves its forces and moments the same way in both models (GUAM's sign conventions).

    Secondary effects may differ: in transition the yaw of an outer rotor is its H-force's moment against its
    torque, and the flaperons' yaw is adverse in ours, proverse in the polynomial model.
    """
    b, p = _effector_signs(vehicle, *case, flap_deg=-5.0), _effector_signs(polynomial_vehicle, *case, flap_deg=-5.0)
    for name, axes in primary.items():
        for i in axes:
            assert b[name][i] == p[name][i], (name, "XYZLMN"[i], b[name], p[name])


def test_damping_from_the_surfaces_motion(vehicle):
    """Rates change the local angles of attack: roll, pitch and yaw damping in cruise."""
    x, rotors = CRUISE
    f0 = vehicle.forces_moments(x, rotors, np.zeros(5), RHO, A)
    for axis in range(3):
        xr = x.copy()
        xr[3 + axis] = 0.1
        assert vehicle.forces_moments(xr, rotors, np.zeros(5), RHO, A)[3 + axis] < f0[3 + axis] - 100.0


def test_stall_and_post_stall(vehicle):
    """The wing's lift peaks near its stated cl_max, falls beyond, and the flat plate carries it to 90 deg smoothly."""
    alphas = np.arange(-10.0, 91.0, 0.5)
    fm = vehicle.forces_moments_batch(np.array([flight(150.0, a) for a in alphas]), np.zeros((alphas.size, 9)),
                                      np.zeros((alphas.size, 5)), RHO, A)
    a = alphas * DEG
    lift = -(fm[:, 2] * np.cos(a) - fm[:, 0] * np.sin(a)) / (0.5 * RHO * 150.0**2 * vehicle.config.wing_area_ft2)
    peak = int(np.argmax(lift))
    assert 10.0 < alphas[peak] < 20.0
    assert 1.2 < lift[peak] < 1.8
    assert lift[-1] < 0.3 * lift[peak]
    assert np.max(np.abs(np.diff(lift))) < 0.1  # no jump anywhere


# ---------------------------------------------------------------- kernels


def test_compiled_kernel_agrees_with_pure_python(vehicle):
    ref = vehicle.reference_kernels()
    rng = np.random.default_rng(7)
    n = 60
    X = np.c_[rng.uniform(-30, 230, n), rng.uniform(-20, 20, n), rng.uniform(-40, 40, n),
              rng.uniform(-0.5, 0.5, (n, 3))]
    X[:5] = 0.0  # at rest
    R = np.c_[rng.uniform(0, 1600, (n, 8)), rng.uniform(0, 2000, n)] * RPM
    R[5:10, :8] = 0.0  # stopped rotors
    S = rng.uniform(-0.6, 0.6, (n, 5))
    got = vehicle.forces_moments_batch(X, R, S, RHO, A)
    for i in range(n):
        out = np.empty(6)
        ref.forces_moments(X[i], R[i], S[i], RHO, A, vehicle.params, out)
        np.testing.assert_allclose(got[i], out, rtol=1e-11, atol=1e-9)
    assert np.all(np.isfinite(got))


def test_at_rest_with_rotors_stopped_nothing_acts(vehicle):
    fm = vehicle.forces_moments(np.zeros(6), np.zeros(9), np.full(5, 0.3), RHO, A)
    np.testing.assert_array_equal(fm, np.zeros(6))


# ---------------------------------------------------------------- trims


def test_level_trims_from_hover_to_220(level_sweep, plant):
    for u, r in level_sweep.items():
        assert r.success and r.residual < 1e-6, (u, r.residual, r.message)
        acc = plant.rigid_body_derivative(r.rigid_body_state(), r.effectors, r.rho_slug_ft3, r.a_fps)[3:9]
        assert np.max(np.abs(acc)) < 1e-6
        assert abs(r.theta_rad) < 15 * DEG and abs(r.phi_rad) < 1 * DEG
    hover = level_sweep[0.0].effectors[:8] / RPM
    assert np.all((hover > 650) & (hover < 1150))


@pytest.mark.parametrize("w_fps", [-7.5, 11.7])
def test_climb_and_descent_trims(vehicle, plant, w_fps):
    wing = vehicle.model.surfaces[0]
    seed = None
    for u in np.arange(0.0, 200.0 + 1e-9, 10.0):
        seed = trim(vehicle, float(u), w_fps, plant=plant, initial=seed)
        assert seed.success and seed.residual < 1e-6, (u, w_fps, seed.residual, seed.message)
        if u >= 100.0:  # where the wing carries most of the weight, it does so below its stall
            vel = seed.velocity_body_ft_s
            alpha_eff = math.atan2(vel[2], vel[0]) + wing.zero_lift_incidence_rad
            assert alpha_eff < wing.stall_angle_rad - 2 * DEG, (u, w_fps, math.degrees(alpha_eff))


def test_trims_compare_with_the_polynomial_model(level_sweep, polynomial_vehicle):
    """Hover rotor speeds each within 10% of the polynomial model's, pitch within 3 deg at 100, 160, 200 ft/s."""
    poly_plant = Plant(polynomial_vehicle)
    poly = {u: trim(polynomial_vehicle, u, 0.0, plant=poly_plant) for u in (0.0, 100.0, 160.0, 200.0)}
    ours, theirs = level_sweep[0.0].effectors[:8], poly[0.0].effectors[:8]
    assert ours.mean() == pytest.approx(theirs.mean(), rel=0.10)
    # the CG lies 1.9 ft behind the rotors' centroid, but the wake-interference moment moves each row's effective
    # thrust line toward the CG: nearly equal rows, as in the polynomial model, rotor by rotor
    assert np.all(np.abs(ours / theirs - 1.0) < 0.10), ours / theirs
    for u in (100.0, 160.0, 200.0):
        assert abs(level_sweep[u].theta_rad - poly[u].theta_rad) < 3 * DEG, u


def test_hover_pitch_arms_compare_with_the_polynomial_model(level_sweep, vehicle, polynomial_vehicle):
    """Each rotor's hover pitching-moment arm dM/dT (wake interference included) within 0.5 ft of the polynomial's."""
    poly_hover = trim(polynomial_vehicle, 0.0, 0.0, plant=Plant(polynomial_vehicle))
    arms = []
    for v, r in ((vehicle, level_sweep[0.0]), (polynomial_vehicle, poly_hover)):
        rotors, surf = r.effectors[:9], gang_surfaces(r.effectors[9:13])
        f0 = v.forces_moments(np.zeros(6), rotors, surf, RHO, A)
        arm = []
        for k in range(8):
            rp = rotors.copy()
            rp[k] += 5 * RPM
            df = v.forces_moments(np.zeros(6), rp, surf, RHO, A) - f0
            arm.append(df[M_] / -df[Z_])
        arms.append(np.array(arm))
    np.testing.assert_allclose(arms[0], arms[1], atol=0.5)


def test_linearisation_about_a_transition_trim(level_sweep, plant):
    lin = linearize(plant, level_sweep[100.0])
    assert np.all(np.isfinite(lin.A)) and np.all(np.isfinite(lin.B))
    q = STATE_NAMES.index("q")
    assert lin.A[q, q] < 0  # pitch damping
