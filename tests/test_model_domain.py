"""The aero model's domain: the plant stops a run (or records the time) where NASA's polynomial model has no
branch, naming the flag, the rotor or speed and the time; and the optional slow-rotor blending, which gives a lift
rotor below 550 RPM under 49 kt an answer, checked against the buildup model's rotor and momentum theory."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from guamtune.control.specs import load_controller
from guamtune.errors import GuamtuneInputError
from guamtune.scenario.scenario import load_scenario
from guamtune.flight.closed_loop import fly
from guamtune.simulation.plant import STATUS_DOMAIN, Plant, PlantOptions, StopLimits
from guamtune.simulation.simulate import simulate
from guamtune.trim import trim
from guamtune.units import KNOT_FT_S, RPM_TO_RAD_S
from guamtune.vehicle.numbering import gang_surfaces

REPO = Path(__file__).resolve().parents[1]
SHORT = REPO / "configs" / "scenarios" / "hover_to_60.yaml"
RHO0, A0 = 0.0023769, 1116.45
N7 = 6  # paper rotor N7, 0-based


def short_variant(tmp_path: Path, duration_s: float, faults: str = "[]", wind=(0.0, 0.0, 0.0),
                  outside: str | None = None, blending: bool = False) -> Path:
    """hover_to_60 shortened, with faults, a steady wind and the domain keys."""
    text = SHORT.read_text().replace("faults: []", f"faults: {faults}")
    text = text.replace("steady_ned_ft_s: [0.0, 0.0, 0.0]", f"steady_ned_ft_s: [{wind[0]}, {wind[1]}, {wind[2]}]")
    text = text.replace("dt_s: 0.005", f"dt_s: 0.005\nduration_s: {duration_s}")
    if outside:
        text = text.replace("min_altitude_ft: 20.0", f"min_altitude_ft: 20.0\n  outside_model_domain: {outside}")
    if blending:
        text = text.replace("propulsor_model: ideal", "propulsor_model: ideal\n  slow_rotor_blending: true")
    path = tmp_path / "short.yaml"
    path.write_text(text)
    return path


def tailwind_gust(tmp_path: Path, peak_kt: float, hold_kt: float | None = None):
    """3 s of hover in a 1-cosine gust from behind, from 0.5 s over 2 s, peaking at ``peak_kt``."""
    path = short_variant(tmp_path, 3.0)
    text = path.read_text().replace(
        "steady_ned_ft_s: [0.0, 0.0, 0.0]",
        f"steady_ned_ft_s: [0.0, 0.0, 0.0]\n  gusts: [{{start_time_s: 0.5, duration_s: 2.0, "
        f"amplitude_ned_ft_s: [{peak_kt * KNOT_FT_S}, 0.0, 0.0]}}]")
    if hold_kt is not None:
        text = text.replace("propulsor_model: ideal", f"propulsor_model: ideal\n  rearward_hold_kt: {hold_kt}")
    path.write_text(text)
    return load_scenario(path)


def n7_scale(factor: float, start_s: float) -> str:
    return f"[{{effector: N7, kind: scale, factor: {factor}, start_time_s: {start_s}}}]"


def test_tailwind_at_hover_stops_outside_the_hover_model(polynomial_vehicle, lpv, tmp_path):
    """A tailwind gust at hover (30 kt from behind, 1-cosine from 0.5 s over 2 s): once the air-relative u falls
    below the hover model's -5.1 kt, the run stops with the domain reason.  (A steady 15 kt tailwind at hover is
    refused at load: the flight cannot start in equilibrium; tests/test_scenario.py.)"""
    m = fly(tailwind_gust(tmp_path, 30.0), load_controller("rslqr"), polynomial_vehicle, lpv).metrics
    assert not m["completed"] and m["diverged"]
    match = re.fullmatch(r"outside the aero model's domain at t = ([0-9.]+) s: invalid_speed: u = (-[0-9.]+) kt below "
                         r"the model's -5.1 kt edge \(air-relative, flying backwards through the air; "
                         r"vehicle.rearward_hold_kt extends it\)", m["stop_reason"])
    assert match, m["stop_reason"]
    t_exit = float(match.group(1))
    assert 0.5 < t_exit < 1.5 and -6.0 < float(match.group(2)) < -5.1  # on the way up to the gust's 30 kt peak
    assert m["model_domain_exit_time_s"] == pytest.approx(t_exit, abs=1e-9)
    assert m["simulated_time_s"] == pytest.approx(t_exit)


def test_slow_rotor_at_hover_stops_with_the_rotor_named(polynomial_vehicle, lpv, tmp_path):
    """N7 at 32% of its command from t = 1 s (under 500 RPM at hover): no branch under 49 kt."""
    sc = load_scenario(short_variant(tmp_path, 3.0, faults=n7_scale(0.32, 1.0)))
    m = fly(sc, load_controller("rslqr"), polynomial_vehicle, lpv).metrics
    assert not m["completed"] and m["diverged"]
    match = re.fullmatch(r"outside the aero model's domain at t = 1\.005 s: invalid_prop_speed: N7 at (\d+) RPM "
                         r"below the 550 RPM floor at u = (-?[0-9.]+) kt", m["stop_reason"])
    assert match, m["stop_reason"]
    assert 0.32 * 800 < int(match.group(1)) < 550 and abs(float(match.group(2))) < 1.0  # a hover command x 0.32
    assert m["model_domain_exit_time_s"] == pytest.approx(1.005)
    assert m["time_outside_model_domain_s"] == pytest.approx(0.005)


def test_record_flies_on_and_reports_the_time_outside(polynomial_vehicle, lpv, tmp_path):
    sc = load_scenario(short_variant(tmp_path, 2.0, faults=n7_scale(0.32, 1.0), outside="record"))
    m = fly(sc, load_controller("rslqr"), polynomial_vehicle, lpv).metrics
    assert m["completed"], m["stop_reason"]
    assert m["model_domain_exit_time_s"] == pytest.approx(1.005)
    assert m["time_outside_model_domain_s"] == pytest.approx(1.0, abs=0.011)  # every step after the fault
    assert m["model_domain_violation"].startswith("invalid_prop_speed: N7 at")


def test_lift_rotors_turning_above_102_kt_stop_the_run(polynomial_vehicle):
    """Constructed at the plant: level flight at 104 kt with the lift rotors at 300 RPM."""

    class Hold:
        sample_time_s = 0.05

        def __init__(self, u):
            self.u = u

        def reset(self, measurement):
            pass

        def update(self, t_s, measurement):
            return self.u

    plant = Plant(polynomial_vehicle)
    u_fps = 104.0 * KNOT_FT_S
    cruise = trim(polynomial_vehicle, u_fps, 0.0, 0.0, altitude_ft=1000.0, plant=plant)
    cmd = cruise.effectors.copy()
    x0 = plant.initial_state(position_ned_ft=(0.0, 0.0, -1000.0), velocity_body_ft_s=cruise.velocity_body_ft_s,
                             euler_rad=(0.0, cruise.theta_rad, 0.0), effectors13=cmd)
    assert plant.vehicle.is_valid(np.r_[x0[3:6], 0, 0, 0], cmd[:9], gang_surfaces(cmd[9:]), RHO0, A0)
    cmd[:8] = 300.0 * RPM_TO_RAD_S
    result = simulate(plant, Hold(cmd), x0, 1.0, limits=StopLimits(ground_contact=True))
    assert result.diverged and not result.completed
    match = re.fullmatch(r"outside the aero model's domain at t = 0\.005 s: invalid_speed: u = (10\d\.\d) kt with lift "
                         r"rotors turning \(N\d at 300 RPM; above 102 kt the model knows them only stopped\)",
                         result.stop_reason)
    assert match, result.stop_reason
    assert 102.0 < float(match.group(1)) < 104.0  # the body axis' share of 104 kt at the trim's angle of attack
    # the same run in "record" flies its whole second; it slows to 102 kt and rides the edge (no static forces
    # above it): a step starting above 102 kt is outside, and so is one with any of its four evaluations there
    plant_r = Plant(polynomial_vehicle, PlantOptions(outside_model_domain="record"))
    rec = simulate(plant_r, Hold(cmd), x0, 1.0, limits=StopLimits(ground_contact=True))
    assert rec.completed and rec.model_domain_exit_time_s == pytest.approx(0.005)
    u_kt = rec.state[:, 3] / KNOT_FT_S  # ground and air velocity are one here (no wind)
    assert 0.3 < 0.005 * np.sum(u_kt[:-1] > 102.0) <= rec.time_outside_model_domain_s + 1e-9
    assert rec.time_outside_model_domain_s < 1.0


def test_the_plant_flags_every_stage_and_a_fresh_record_never_stops(polynomial_vehicle):
    """``integrate`` (no record given) flies on; a record given in stop mode stops at the first flagged step."""
    plant = Plant(polynomial_vehicle)
    hover = trim(polynomial_vehicle, 0.0, 0.0, 0.0, altitude_ft=200.0, plant=plant)
    x0 = plant.initial_state(position_ned_ft=(0.0, 0.0, -200.0), effectors13=hover.effectors)
    cmd = hover.effectors.copy()
    cmd[N7] = 0.3 * cmd[N7]
    assert len(plant.integrate(x0, cmd, 10)[0]) == 11
    x_log, e_log = np.empty((11, 36)), np.empty((11, 14))
    x_log[0] = x0
    dom = plant.new_domain_record()
    n, status = plant.integrate_into(x_log, e_log, 0, cmd, 0.0, 10, 0.005, plant.new_fault_memory(),
                                     StopLimits().to_array(), domain_record=dom)
    assert (n, status) == (1, STATUS_DOMAIN)
    assert plant.domain_report(dom).violation.startswith("invalid_prop_speed: N7 at")
    # nominal hover: inside, the record stays empty
    dom = plant.new_domain_record()
    assert plant.integrate_into(x_log, e_log, 0, hover.effectors, 0.0, 10, 0.005, plant.new_fault_memory(),
                                StopLimits().to_array(), domain_record=dom) == (10, 0)
    report = plant.domain_report(dom)
    assert not report.left and report.time_outside_s == 0.0 and report.violation == ""


# ------------------------------------------------------------------------------------------ slow-rotor blending


def _hover_point(polynomial_vehicle):
    plant = Plant(polynomial_vehicle)
    hover = trim(polynomial_vehicle, 0.0, 0.0, 0.0, altitude_ft=0.0, plant=plant)
    return hover.effectors[:9].copy(), gang_surfaces(hover.effectors[9:])


def _force(vehicle, rotors, surfaces, k, rpm):
    r = rotors.copy()
    r[k] = rpm * RPM_TO_RAD_S
    return vehicle.forces_moments(np.zeros(6), r, surfaces, RHO0, A0)


def test_slow_rotor_blending_thrust_against_buildup_and_momentum_theory(polynomial_vehicle, blended_vehicle):
    """Thrust of N7 at hover, the others at their hover trim, N7 from 0 to 1550 RPM: ``T(N) = Z(0) - Z(N)``.

    Zero at 0 RPM and monotone; continuous at 550 RPM with NASA's model; ``T ∝ N^2`` below 550 RPM (momentum
    theory of a fixed-pitch rotor in hover: constant C_T) within 2%; within 10% of the buildup model's rotor
    (blade-element and momentum theory, its own parameters) over 50..1550 RPM; the rolling-moment arm of the
    thrust below 550 RPM is N7's own (18.75 ft), as the polynomial's above it (the pitching moment is held, as
    GUAM's transition-cruise blend holds it).
    """
    from guamtune.vehicle.buildup import BuildupVehicle

    rotors, surfaces = _hover_point(polynomial_vehicle)
    rpm = np.r_[0.0, 1.0, np.arange(50.0, 550.0, 50.0), 549.999, 550.0, np.arange(600.0, 1551.0, 50.0)]
    f0 = _force(blended_vehicle, rotors, surfaces, N7, 0.0)
    f = np.array([_force(blended_vehicle, rotors, surfaces, N7, n) for n in rpm])
    thrust = f0[2] - f[:, 2]
    assert thrust[0] == 0.0 and np.all(np.diff(thrust) >= 0.0) and np.all(np.diff(thrust[1:]) > 0.0)
    at_550 = _force(polynomial_vehicle, rotors, surfaces, N7, 550.0)
    np.testing.assert_allclose(_force(blended_vehicle, rotors, surfaces, N7, 550.0 - 1e-6), at_550, atol=1e-3)
    np.testing.assert_array_equal(_force(blended_vehicle, rotors, surfaces, N7, 550.0), at_550)
    slow = (rpm > 0.0) & (rpm <= 550.0)
    t550 = thrust[rpm == 550.0][0]
    np.testing.assert_allclose(thrust[slow], t550 * (rpm[slow] / 550.0) ** 2, rtol=0.02)
    buildup = BuildupVehicle()
    t_bu = np.array([buildup.propulsor_state(N7, np.zeros(3), n * RPM_TO_RAD_S, RHO0).thrust_lbf for n in rpm])
    some = rpm >= 50.0
    np.testing.assert_allclose(thrust[some], t_bu[some], rtol=0.10)
    below = (rpm >= 100.0) & (rpm < 550.0)
    roll_arm = -(f[below, 3] - f0[3]) / thrust[below]
    np.testing.assert_allclose(roll_arm, 18.75, rtol=0.02)
    np.testing.assert_array_equal(f[below, 4], f0[4])
    # without the extension those points are outside the model
    assert not polynomial_vehicle.is_valid(np.zeros(6), np.r_[rotors[:N7], 300 * RPM_TO_RAD_S, rotors[N7 + 1:]],
                                           surfaces, RHO0, A0)


def test_blending_kernels_agree_with_the_reference_and_leave_nasa_model_alone(polynomial_vehicle, blended_vehicle):
    """The specialised kernels against the table-driven ones on the blended branches; where NASA's model has an
    answer the option changes nothing; the option is part of the fingerprint (its own LPV cache)."""
    ref = blended_vehicle.reference_kernels()
    rotors, surfaces = _hover_point(polynomial_vehicle)
    cases = []
    for u_kt, n9, n7 in ((0.0, 0.0, 0.0), (10.0, 0.0, 300.0), (30.0, 300.0, 100.0), (40.0, 1000.0, 400.0),
                         (46.0, 300.0, 200.0), (70.0, 1000.0, 200.0), (-3.0, 0.0, 549.0)):
        r = rotors.copy()
        r[N7] = n7 * RPM_TO_RAD_S
        r[8] = n9 * RPM_TO_RAD_S
        cases.append((np.array([u_kt * KNOT_FT_S, 1.0, 2.0, 0.01, -0.02, 0.03]), r))
    out, st = np.empty(6), np.empty(6)
    for x, r in cases:
        fast = blended_vehicle.forces_moments(x, r, surfaces, RHO0, A0)
        assert ref.forces_moments_full(x, r, surfaces, RHO0, A0, blended_vehicle.params, out, st) == 0
        np.testing.assert_allclose(fast, out, rtol=1e-12, atol=1e-9)
        if polynomial_vehicle.is_valid(x, r, surfaces, RHO0, A0):  # 70 kt: GUAM's own blend, unchanged
            np.testing.assert_array_equal(fast, polynomial_vehicle.forces_moments(x, r, surfaces, RHO0, A0))
    assert blended_vehicle.is_valid(*cases[0], surfaces, RHO0, A0)
    assert not polynomial_vehicle.is_valid(*cases[0], surfaces, RHO0, A0)
    assert blended_vehicle.fingerprint == polynomial_vehicle.fingerprint + ":slow_rotor_blending"


def test_blending_flies_n7_at_25_percent_at_hover(blended_vehicle, lpv, tmp_path):
    """With the blending, N7 at 25% from the start: the first 20 s of hover_to_60 with the RSLQR, never outside."""
    sc = load_scenario(short_variant(tmp_path, 20.0, faults=n7_scale(0.25, 0.0), blending=True))
    assert sc.vehicle.slow_rotor_blending
    m = fly(sc, load_controller("rslqr"), blended_vehicle, lpv).metrics
    assert m["completed"], m["stop_reason"]
    assert m["time_outside_model_domain_s"] == 0.0 and m["model_domain_exit_time_s"] == -1.0


def test_scenario_domain_keys_are_strict(tmp_path):
    sc = load_scenario(SHORT)
    assert sc.abort.outside_model_domain == "stop" and not sc.vehicle.slow_rotor_blending
    assert sc.plant_options().outside_model_domain == "stop"
    sc = load_scenario(short_variant(tmp_path, 2.0, outside="record", blending=True))
    assert sc.plant_options().outside_model_domain == "record" and sc.vehicle.slow_rotor_blending
    bad = short_variant(tmp_path, 2.0, outside="ignore")
    with pytest.raises(GuamtuneInputError, match="abort.outside_model_domain") as err:
        load_scenario(bad)
    assert str(err.value).startswith(str(bad))
    bad.write_text(short_variant(tmp_path, 2.0).read_text().replace(
        "propulsor_model: ideal", "propulsor_model: ideal\n  slow_rotor_blending: 1"))
    with pytest.raises(GuamtuneInputError, match="vehicle.slow_rotor_blending"):
        load_scenario(bad)


# ------------------------------------------------------------------------------------------------ rearward hold

U_KT = np.array([-5.0, -5.1, -5.1 - 1e-9, -6.0, -10.0, -15.0, -20.0])


def _rearward(vehicle, rotors, surfaces, u_kt, q_rad_s=0.0):
    """Full and static forces and the invalid flags at air-relative u (kt) rearward, v = w = 0, pitch rate q."""
    n = len(u_kt)
    x = np.zeros((n, 6))
    x[:, 0], x[:, 4] = np.asarray(u_kt) * KNOT_FT_S, q_rad_s
    return vehicle.evaluate_batch(x, np.tile(rotors, (n, 1)), np.tile(surfaces, (n, 1)), RHO0, A0)


def test_rearward_hold_holds_the_hover_model_at_its_clip_bound(polynomial_vehicle, held_vehicle):
    """From -5.1 kt to -20 kt the static part is NASA's at -5 kt, where it already is from -5 to -5.1 kt (so it is
    continuous at the edge); the damping sees the true velocity; beyond -20 kt, and without the hold beyond -5.1 kt,
    there is no answer.  The buildup model (its own hover trim) says how much the held forces miss: its forces
    change by under 10% of the weight from -5.1 to -20 kt (MAX_REARWARD_HOLD_KT's statement)."""
    from guamtune.vehicle.buildup import BuildupVehicle

    rotors, surfaces = _hover_point(polynomial_vehicle)
    full, static, invalid = _rearward(held_vehicle, rotors, surfaces, U_KT, q_rad_s=0.05)
    nasa_full, nasa_static, nasa_invalid = _rearward(polynomial_vehicle, rotors, surfaces, U_KT, q_rad_s=0.05)
    assert not invalid.any() and list(nasa_invalid) == [False, False, True, True, True, True, True]
    np.testing.assert_array_equal(static, np.tile(nasa_static[0], (len(U_KT), 1)))
    np.testing.assert_array_equal(full[:2], nasa_full[:2])
    np.testing.assert_allclose(full[2], nasa_full[1], rtol=1e-9, atol=1e-9)  # continuous across the edge
    assert np.all(nasa_static[2:] == 0.0)
    damping = full - static * np.array([-1.0, 1.0, -1.0, 1.0, 1.0, 1.0])  # the static part in body axes, removed
    assert np.abs(damping[-1] - damping[0]).max() > 1.0  # the pitch-rate damping grows with the true airspeed
    beyond = _rearward(held_vehicle, rotors, surfaces, [-20.0 - 1e-6, -25.0])
    assert beyond[2].all() and np.all(beyond[1] == 0.0)
    assert "below the rearward hold's -20 kt edge" in held_vehicle.domain_violation(
        np.r_[-21.0 * KNOT_FT_S, np.zeros(5)], rotors)
    buildup = BuildupVehicle()
    bu_trim = trim(buildup, 0.0, 0.0, 0.0, altitude_ft=0.0)
    bu_rotors, bu_surfaces = bu_trim.effectors[:9], gang_surfaces(bu_trim.effectors[9:])
    weight = abs(buildup.forces_moments(np.zeros(6), bu_rotors, bu_surfaces, RHO0, A0)[2])
    bu = np.array([buildup.forces_moments(np.r_[u * KNOT_FT_S, np.zeros(5)], bu_rotors, bu_surfaces, RHO0, A0)
                   for u in U_KT[1:]])
    change = np.abs(bu[:, :3] - bu[0, :3]).max(axis=0)
    assert 0.02 * weight < change.max() < 0.10 * weight  # the hold misses something, but under 10% of the weight
    assert bu[-1, 0] > bu[0, 0] > 0.0  # more drag flying further backwards: the held X is the less


def test_rearward_hold_kernels_agree_with_the_reference(polynomial_vehicle, guam_db):
    """The specialised kernels against the table-driven ones (plain Python) held and held with the slow-rotor
    blending; the option is part of the fingerprint and of the model extensions the metrics record."""
    from guamtune.vehicle.polynomial import PolynomialVehicle

    both = PolynomialVehicle(guam_db, slow_rotor_blending=True, rearward_hold_kt=15.0)
    ref = both.reference_kernels()
    rotors, surfaces = _hover_point(polynomial_vehicle)
    out, st = np.empty(6), np.empty(6)
    for u_kt, n9, n7 in ((-8.0, 0.0, 900.0), (-14.9, 300.0, 900.0), (-10.0, 1000.0, 900.0), (-12.0, 0.0, 300.0)):
        r = rotors.copy()
        r[N7], r[8] = n7 * RPM_TO_RAD_S, n9 * RPM_TO_RAD_S
        x = np.array([u_kt * KNOT_FT_S, 3.0, -2.0, 0.01, -0.02, 0.03])
        fast = both.forces_moments(x, r, surfaces, RHO0, A0)
        assert ref.forces_moments_full(x, r, surfaces, RHO0, A0, both.params, out, st) == 0
        np.testing.assert_allclose(fast, out, rtol=1e-12, atol=1e-9)
        assert np.abs(fast[2]) > 3000.0  # lift, not the zero of no answer
    assert both.fingerprint == polynomial_vehicle.fingerprint + ":slow_rotor_blending:rearward_hold_15kt"
    assert both.model_extensions == "slow_rotor_blending,rearward_hold_15kt" and polynomial_vehicle.model_extensions == ""
    with pytest.raises(GuamtuneInputError, match="rearward_hold_kt"):
        PolynomialVehicle(guam_db, rearward_hold_kt=25.0)


def test_rearward_hold_flies_a_tailwind_gust_and_stops_at_its_own_edge(polynomial_vehicle, held_vehicle, lpv,
                                                                        tmp_path):
    """A 15 kt gust from behind at hover: NASA's model stops at -5.1 kt; held to 20 kt it completes, the metrics
    naming the extension; a 30 kt gust stops with the hold's edge named."""
    spec = load_controller("rslqr")
    nasa = fly(tailwind_gust(tmp_path, 15.0), spec, polynomial_vehicle, lpv).metrics
    assert nasa["stop_reason"].startswith("outside the aero model's domain") and "-5.1 kt edge" in nasa["stop_reason"]
    held = fly(tailwind_gust(tmp_path, 15.0, hold_kt=20.0), spec, held_vehicle, lpv).metrics
    assert held["completed"], held["stop_reason"]
    assert held["time_outside_model_domain_s"] == 0.0 and held["model_extensions"] == "rearward_hold_20kt"
    assert held["airspeed_min_fps"] < 1.0 and held["wind_max_ft_s"] == pytest.approx(15.0 * KNOT_FT_S)
    strong = fly(tailwind_gust(tmp_path, 30.0, hold_kt=20.0), spec, held_vehicle, lpv).metrics
    assert re.fullmatch(r"outside the aero model's domain at t = 1\.[0-9]+ s: invalid_speed: u = -20\.[0-9]+ kt below "
                        r"the rearward hold's -20 kt edge \(air-relative, flying backwards through the air\)",
                        strong["stop_reason"]), strong["stop_reason"]


def test_rearward_hold_key_is_strict_and_lets_a_tailwind_hover_start(tmp_path):
    """A 15 kt tailwind at hover is refused without the hold (the start is outside the model) and starts with it."""
    tail = (15.0 * KNOT_FT_S, 0.0, 0.0)
    with pytest.raises(GuamtuneInputError, match="wind.steady_ned_ft_s.*rearward_hold_kt"):
        load_scenario(short_variant(tmp_path, 2.0, wind=tail))
    path = short_variant(tmp_path, 2.0, wind=tail)
    for bad in ("5.0", "25", "true"):
        path.write_text(short_variant(tmp_path, 2.0).read_text().replace(
            "propulsor_model: ideal", f"propulsor_model: ideal\n  rearward_hold_kt: {bad}"))
        with pytest.raises(GuamtuneInputError, match="vehicle.rearward_hold_kt"):
            load_scenario(path)
    path = short_variant(tmp_path, 2.0, wind=tail)
    path.write_text(path.read_text().replace("propulsor_model: ideal", "propulsor_model: ideal\n  rearward_hold_kt: 20"))
    sc = load_scenario(path)
    assert sc.vehicle.rearward_hold_kt == 20.0 and sc.vehicle.min_u_fps == pytest.approx(-20.0 * KNOT_FT_S)
    assert load_scenario(SHORT).vehicle.rearward_hold_kt == 0.0
