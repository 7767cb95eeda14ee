"""Physics of the plant: rigid body, gyroscopics, actuators, faults, the numba kernels against the numpy reference."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from guamtune.errors import GuamtuneInputError
from guamtune.simulation.atmosphere import standard_atmosphere
from guamtune.simulation.effectors import PHYSICAL_EFFECTOR_NAMES, Fault
from guamtune.simulation.kinematics import dcm_body_to_ned, euler_from_quaternion
from guamtune.simulation.plant import ACTUATORS, ROTOR_RATES, Plant, PlantOptions
from guamtune.simulation.plant_numpy import numpy_derivative
from guamtune.units import RPM_TO_RAD_S
from guamtune.vehicle.config import VehicleConfig
from guamtune.vehicle.numbering import engine_to_paper, gang_surfaces
from plant_fakes import RHO0, constant_vehicle, probe_vehicle, toy_vehicle, zero_vehicle

G = 9.80665 / 0.3048
N7 = PHYSICAL_EFFECTOR_NAMES.index("N7")
LEFT_AILERON = PHYSICAL_EFFECTOR_NAMES.index("left_aileron")
RUDDER = PHYSICAL_EFFECTOR_NAMES.index("rudder")


def commands(rotors=0.0, flap=0.0, aileron=0.0, elevator=0.0, rudder=0.0) -> np.ndarray:
    return np.r_[np.broadcast_to(np.asarray(rotors, float), (9,)), flap, aileron, elevator, rudder]


# ---------------------------------------------------------------------------------------------------- rigid body


def test_free_fall_follows_g_t2_over_2():
    plant = Plant(zero_vehicle())
    euler = (0.3, -0.2, 1.1)
    x0 = plant.initial_state(position_ned_ft=(10.0, -5.0, -3000.0), euler_rad=euler)
    d = plant.derivative(x0, commands())
    theta, phi = euler[1], euler[0]
    np.testing.assert_allclose(d[3:6], G * np.array([-np.sin(theta), np.cos(theta) * np.sin(phi),
                                                     np.cos(theta) * np.cos(phi)]), rtol=1e-14)
    states, _ = plant.integrate(x0, commands(), 1000)  # 5 s
    t = 5.0
    # NED acceleration is exactly g down; RK4 integrates the quadratic exactly.
    np.testing.assert_allclose(states[-1, 0:3], [10.0, -5.0, -3000.0 + 0.5 * G * t * t], rtol=1e-12)
    v_ned = dcm_body_to_ned(states[-1, 9:13]) @ states[-1, 3:6]
    np.testing.assert_allclose(v_ned, [0.0, 0.0, G * t], atol=1e-11)
    np.testing.assert_allclose(euler_from_quaternion(states[-1, 9:13]), euler, atol=1e-14)


def _angular_momentum_ned(plant: Plant, x: np.ndarray) -> np.ndarray:
    cfg = plant.config
    h_rotors = (cfg.rotor_axis_body * (cfg.rotor_inertia_slugft2 * cfg.rotor_spin)[:, None]).T @ x[ACTUATORS][:9]
    return dcm_body_to_ned(x[9:13]) @ (cfg.inertia_slugft2 @ x[6:9] + h_rotors)


def test_torque_free_body_with_spinning_rotors_conserves_momentum_and_energy():
    plant = Plant(zero_vehicle())
    rotors = np.array([80.0, 95.0, 110.0, 60.0, 130.0, 70.0, 100.0, 90.0, 150.0])
    u = commands(rotors)
    x0 = plant.initial_state(rates_rad_s=(0.4, -0.3, 0.6), euler_rad=(0.2, 0.1, -0.5), effectors13=u)
    states, _ = plant.integrate(x0, u, 2000)  # 10 s
    inertia = plant.config.inertia_slugft2
    h0 = _angular_momentum_ned(plant, x0)
    h = np.array([_angular_momentum_ned(plant, x) for x in states])
    energy = 0.5 * np.einsum("ni,ij,nj->n", states[:, 6:9], inertia, states[:, 6:9])
    np.testing.assert_allclose(h, np.broadcast_to(h0, h.shape), rtol=0, atol=1e-9 * np.linalg.norm(h0))
    np.testing.assert_allclose(energy, energy[0], rtol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(states[:, 9:13], axis=1), 1.0, atol=1e-14)
    # Not trivially true: the body precesses, and the body's own momentum alone is not conserved.
    assert np.linalg.norm(states[-1, 6:9] - x0[6:9]) > 0.05
    body_only = np.array([dcm_body_to_ned(x[9:13]) @ inertia @ x[6:9] for x in states])
    assert np.max(np.linalg.norm(body_only - body_only[0], axis=1)) > 1e-3 * np.linalg.norm(body_only[0])


def test_gyroscopic_moment_of_rotor_acceleration():
    """A spinning-up rotor reacts on the body: I omega' = -Hdot at zero body rate."""
    plant = Plant(zero_vehicle(), PlantOptions(propulsor_model="second_order"))
    x = plant.initial_state(effectors13=commands(100.0))
    x[ROTOR_RATES] = 0.0
    x[ROTOR_RATES.start + 2] = 40.0  # rotor N3 accelerating at 40 rad/s^2
    d = plant.derivative(x, commands(100.0))
    cfg = plant.config
    h_dot = cfg.rotor_axis_body[2] * cfg.rotor_inertia_slugft2[2] * cfg.rotor_spin[2] * 40.0
    np.testing.assert_allclose(cfg.inertia_slugft2 @ d[6:9], -h_dot, atol=1e-10)


def test_wind_gives_the_air_relative_velocity():
    """Vehicle at rest heading east in a 10 ft/s northerly flow sees the air coming from its left: v_air = +10."""
    damping = np.zeros((6, 6))
    damping[0, 0] = damping[1, 1] = -3.0
    veh = toy_vehicle()
    veh._params = (damping, np.zeros(9), veh._params[2], np.zeros((3, 5)))
    plant = Plant(veh, PlantOptions(wind_ned_ft_s=(10.0, 0.0, 0.0)))
    x = plant.initial_state(euler_rad=(0.0, 0.0, np.pi / 2))
    d = plant.derivative(x, commands())
    sigma = standard_atmosphere(0.0)[2] / RHO0  # the toy model scales with density
    np.testing.assert_allclose(d[3:5], [0.0, -3.0 * 10.0 * sigma / plant.config.mass_slug], rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(d[0:3], 0.0, atol=1e-12)  # the ground track is the body velocity


def test_per_step_wind_is_the_turbulence_hook():
    veh = toy_vehicle(seed=4)
    calm = Plant(veh)
    x0 = calm.initial_state(position_ned_ft=(0.0, 0.0, -500.0), velocity_body_ft_s=(30.0, 0.0, 2.0))
    u = commands(80.0, flap=-0.2)
    steady, _ = Plant(veh, PlantOptions(wind_ned_ft_s=(5.0, -3.0, 1.0))).integrate(x0, u, 50)
    rows, _ = calm.integrate(x0, u, 50, wind_ned_ft_s=np.tile([5.0, -3.0, 1.0], (50, 1)))
    np.testing.assert_array_equal(rows, steady)
    gust = np.zeros((50, 3))
    gust[25:, 2] = -10.0  # an updraft from step 25 on
    gusty, _ = calm.integrate(x0, u, 50, wind_ned_ft_s=gust)
    still, _ = calm.integrate(x0, u, 50)
    np.testing.assert_array_equal(gusty[:26], still[:26])
    assert abs(gusty[-1, 5] - still[-1, 5]) > 1e-3


def test_gusts_enter_the_air_relative_velocity_and_rates_with_the_weather_signs():
    """The aerodynamics see v - R^T wind - gust and omega + gust rates (guamtune.simulation.weather's signs).

    No forces but gravity and no rates: the last call (RK4's fourth stage, a step ``dt`` on) is at body velocity
    ``(0, 0, g dt)``, level, heading east, so ``R^T`` takes the northerly wind to body ``-y``.
    """
    veh = probe_vehicle()
    plant = Plant(veh, PlantOptions(wind_ned_ft_s=(4.0, 0.0, 0.0)))
    x0 = plant.initial_state(position_ned_ft=(0.0, 0.0, -500.0), euler_rad=(0.0, 0.0, np.pi / 2))
    dt = 0.005
    gust, rates = np.array([[3.0, -2.0, 1.0]]), np.array([[0.01, -0.02, 0.03]])
    plant.integrate(x0, commands(), 1, dt_s=dt, gust_body_ft_s=gust, gust_rates_rad_s=rates)
    g = plant.config.g_ft_s2
    np.testing.assert_allclose(veh._params[0], [-3.0, 4.0 + 2.0, g * dt - 1.0, 0.01, -0.02, 0.03], atol=1e-12)
    plant.integrate(x0, commands(), 1, dt_s=dt)  # without them: the steady wind alone
    np.testing.assert_allclose(veh._params[0], [0.0, 4.0, g * dt, 0.0, 0.0, 0.0], atol=1e-12)
    with pytest.raises(ValueError, match="gust_rates_rad_s must have shape"):
        plant.integrate(x0, commands(), 2, gust_rates_rad_s=rates)


# ---------------------------------------------------------------------------------------------------- actuators


def test_surface_first_order_step_and_ganging():
    plant = Plant(zero_vehicle())
    x0 = plant.initial_state()
    states, eff = plant.integrate(x0, commands(aileron=0.1), 400)
    t = np.arange(len(states)) * 0.005
    right = eff[:, LEFT_AILERON + 1]
    np.testing.assert_allclose(eff[:, LEFT_AILERON], -right, atol=1e-15)  # left = flap - aileron
    assert right[10] == pytest.approx(0.1 * (1.0 - np.exp(-1.0)), rel=1e-5)  # 63 % at 1/20 s
    np.testing.assert_allclose(right, 0.1 * (1.0 - np.exp(-20.0 * t)), atol=1e-7)
    assert np.max(np.abs(np.diff(right))) / 0.005 <= 100.0


def test_surface_rate_and_position_limits():
    slow = Fault("left_aileron", "limits", rate_limit=0.5)
    plant = Plant(zero_vehicle(), PlantOptions(faults=(slow,)))
    _, eff = plant.integrate(plant.initial_state(), commands(flap=0.3, elevator=1.0), 200)
    la = eff[:, LEFT_AILERON]
    assert la[40] == pytest.approx(0.1, rel=1e-9)  # 0.5 rad/s for 0.2 s, exactly the rate limit
    assert np.max(np.diff(la)) <= 0.5 * 0.005 * (1 + 1e-12)
    assert eff[-1, LEFT_AILERON + 1] == pytest.approx(0.3, rel=1e-6)  # the healthy right aileron got there
    elevators = eff[:, LEFT_AILERON + 2 : LEFT_AILERON + 4]
    assert np.max(elevators) <= np.deg2rad(30.0)
    assert elevators[-1] == pytest.approx(np.deg2rad(30.0), rel=1e-6)


def test_ideal_propulsors_clip_to_speed_limits():
    plant = Plant(zero_vehicle())
    u = commands(np.r_[300.0, -20.0, 100.0, 0, 0, 0, 0, 0, 300.0])
    _, eff = plant.integrate(plant.initial_state(), u, 1)
    assert eff[1, 0] == pytest.approx(1600.0 * RPM_TO_RAD_S)
    assert eff[1, 1] == 0.0
    assert eff[1, 2] == 100.0
    assert eff[1, 8] == pytest.approx(2000.0 * RPM_TO_RAD_S)


def test_second_order_rotor_step_overshoot_for_zeta_0p7():
    plant = Plant(zero_vehicle(), PlantOptions(propulsor_model="second_order"))
    x0 = plant.initial_state(effectors13=commands(100.0))
    states, eff = plant.integrate(x0, commands(105.0), 800)
    w = eff[:, 0]
    zeta, wn = 0.7, 4 * np.pi
    overshoot = np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2))  # 4.60 %
    assert (w.max() - 105.0) / 5.0 == pytest.approx(overshoot, rel=1e-3)
    t_peak = np.pi / (wn * np.sqrt(1 - zeta**2))
    assert np.argmax(w) * 0.005 == pytest.approx(t_peak, abs=0.005)
    assert w[-1] == pytest.approx(105.0, abs=1e-4)
    # unscathed by the 100 rad/s^2 limit at this step size
    assert np.max(np.abs(states[:, ROTOR_RATES.start])) < 100.0


def test_second_order_rotor_respects_acceleration_limit():
    plant = Plant(zero_vehicle(), PlantOptions(propulsor_model="second_order"))
    states, eff = plant.integrate(plant.initial_state(), commands(160.0), 800)
    rate = np.diff(eff[:, 0]) / 0.005
    assert np.max(rate) <= 100.0 * (1 + 1e-9)
    assert np.max(rate) > 99.9  # the limit is what bounds the spin-up
    assert eff[-1, 0] == pytest.approx(160.0, abs=0.05)
    assert np.max(eff[:, 0]) <= 1600.0 * RPM_TO_RAD_S


def test_first_order_rotor_time_constant():
    plant = Plant(zero_vehicle(), PlantOptions(propulsor_model="first_order"))
    _, eff = plant.integrate(plant.initial_state(effectors13=commands(100.0)), commands(102.0), 100)
    tau = 1.0 / (4 * np.pi)
    t = np.arange(len(eff)) * 0.005
    np.testing.assert_allclose(eff[:, 0], 100.0 + 2.0 * (1.0 - np.exp(-t / tau)), atol=1e-6)


# ---------------------------------------------------------------------------------------------------- faults


@pytest.mark.parametrize("model", ["ideal", "second_order"])
def test_scale_fault_halves_rotor_output_from_its_start(model):
    fault = Fault("N7", "scale", start_time_s=1.0, factor=0.5)
    plant = Plant(toy_vehicle(), PlantOptions(propulsor_model=model, faults=(fault,)))
    u = commands(100.0)
    x0 = plant.initial_state(effectors13=u)
    states, eff = plant.integrate(x0, u, 400)
    t = np.arange(len(eff)) * 0.005
    before, after = t < 1.0 - 1e-9, t >= 1.0 - 1e-9
    np.testing.assert_allclose(eff[before, N7], 100.0, rtol=1e-12)
    np.testing.assert_allclose(eff[after, N7], 50.0, rtol=1e-12)
    np.testing.assert_allclose(eff[:, [k for k in range(9) if k != N7]], 100.0, rtol=1e-12)
    np.testing.assert_allclose(states[:, ACTUATORS.start + N7], 100.0, rtol=1e-12)  # the actuator itself is healthy
    # the vehicle feels the halved rotor
    d_healthy = plant.derivative(states[150], u, t_s=0.75)
    d_faulty = plant.derivative(states[150], u, t_s=1.25)
    assert abs(d_healthy[5] - d_faulty[5]) > 1.0


def test_stuck_fault_holds_its_value_at_start_time():
    stuck = Fault("rudder", "stuck", start_time_s=0.05)
    plant = Plant(zero_vehicle(), PlantOptions(faults=(stuck,)))
    _, eff = plant.integrate(plant.initial_state(), commands(rudder=0.2), 100)
    held = 0.2 * (1 - np.exp(-1.0))
    assert eff[10, RUDDER] == pytest.approx(held, rel=1e-5)
    np.testing.assert_allclose(eff[10:, RUDDER], eff[10, RUDDER], rtol=0, atol=0)
    assert eff[9, RUDDER] < eff[10, RUDDER]


def test_stuck_fault_at_a_given_value_on_a_rotor():
    stuck = Fault("N2", "stuck", start_time_s=0.5, value=42.0)
    plant = Plant(zero_vehicle(), PlantOptions(propulsor_model="second_order", faults=(stuck,)))
    memory = plant.new_fault_memory()
    _, eff = plant.integrate(plant.initial_state(), commands(120.0), 200, fault_memory=memory)
    assert eff[99, 1] > 42.0
    np.testing.assert_allclose(eff[100:, 1], 42.0)
    assert memory[1] == 42.0


def test_limits_fault_clips_output_and_command():
    limited = Fault("rudder", "limits", start_time_s=0.5, lower=-0.05, upper=0.05)
    plant = Plant(zero_vehicle(), PlantOptions(faults=(limited,)))
    states, eff = plant.integrate(plant.initial_state(), commands(rudder=0.2), 200)
    assert eff[99, RUDDER] > 0.19
    np.testing.assert_allclose(eff[100:, RUDDER], 0.05)
    # the actuator chases the clipped command
    assert states[-1, ACTUATORS.start + RUDDER] == pytest.approx(0.05, abs=1e-5)


def test_fault_validation():
    with pytest.raises(GuamtuneInputError, match="unknown effector"):
        Fault("aileron", "scale", factor=0.5)
    with pytest.raises(GuamtuneInputError, match="unknown kind"):
        Fault("N7", "broken")
    with pytest.raises(GuamtuneInputError, match="more than one"):
        Plant(zero_vehicle(), PlantOptions(faults=(Fault("N7", "scale", factor=0.5), Fault("N7", "scale", factor=0.2))))
    with pytest.raises(GuamtuneInputError, match="rate limit"):
        Plant(zero_vehicle(), PlantOptions(faults=(Fault("N1", "limits", rate_limit=10.0),)))
    with pytest.raises(GuamtuneInputError, match="empty"):
        Plant(zero_vehicle(), PlantOptions(faults=(Fault("rudder", "limits", lower=0.6),)))


# ---------------------------------------------------------------------------------------------------- kernels


def _random_state(plant: Plant, rng: np.random.Generator) -> np.ndarray:
    x = plant.initial_state(
        position_ned_ft=rng.normal(0.0, 500.0, 3) - np.array([0.0, 0.0, 3000.0]),
        velocity_body_ft_s=rng.normal(0.0, 40.0, 3),
        rates_rad_s=rng.normal(0.0, 0.5, 3),
        euler_rad=rng.uniform([-1.0, -0.7, -3.0], [1.0, 0.7, 3.0]),
    )
    x[9:13] *= 1.0 + rng.normal(0.0, 1e-3)  # RK4 stages see quaternions slightly off unit length
    x[ACTUATORS] = np.r_[rng.uniform(-10.0, 180.0, 8), rng.uniform(-10.0, 220.0), rng.uniform(-0.6, 0.6, 5)]
    x[ROTOR_RATES] = rng.uniform(-120.0, 120.0, 9)
    return x


@pytest.mark.parametrize("model", ["ideal", "first_order", "second_order"])
def test_numba_derivative_equals_numpy_reference(model):
    faults = (
        Fault("N7", "scale", start_time_s=0.5, factor=0.5, stop_time_s=0.9),
        Fault("N3", "stuck", start_time_s=0.2, stop_time_s=0.8),
        Fault("N1", "prescale", start_time_s=0.1, factor=0.78, stop_time_s=0.7),
        Fault("N2", "bias", offset=-20.0, stop_time_s=0.6),
        Fault("left_elevator", "scale", start_time_s=0.2, factor=-1.0, stop_time_s=0.7),
        Fault("left_aileron", "prescale", factor=1.4),
        Fault("rudder", "bias", start_time_s=0.4, offset=0.05),
        Fault("right_elevator", "stuck", start_time_s=0.0, value=0.1),
        Fault("rudder", "limits", start_time_s=0.3, lower=-0.1, upper=0.2, rate_limit=3.0),
        Fault("N5", "limits", start_time_s=0.0, upper=120.0, **({} if model == "ideal" else {"rate_limit": 40.0})),
        Fault("N8", "effectiveness", start_time_s=0.3, factor=0.4, stop_time_s=0.85),
    )
    options = PlantOptions(propulsor_model=model, wind_ned_ft_s=(12.0, -7.0, 2.0), faults=faults)
    plant = Plant(toy_vehicle(seed=3), options)
    rng = np.random.default_rng(11)
    for _ in range(40):
        x = _random_state(plant, rng)
        u = np.r_[rng.uniform(-20.0, 250.0, 9), rng.uniform(-0.8, 0.8, 4)]
        t = rng.uniform(0.0, 1.0)
        memory = plant.new_fault_memory()
        if rng.uniform() < 0.5:
            memory[2] = 77.0  # N3 already captured
        d_ref = numpy_derivative(plant, x, u, t, memory)
        d = plant.derivative(x, u, t, memory)
        scale = np.maximum(np.abs(d_ref), 1e-9 * np.max(np.abs(d_ref)))
        assert np.max(np.abs(d - d_ref) / scale) < 1e-12


def test_rigid_body_derivative_agrees_with_full_derivative():
    plant = Plant(toy_vehicle(seed=5))
    rng = np.random.default_rng(2)
    x = _random_state(plant, rng)
    x[2] = 0.0  # sea level
    u = np.r_[rng.uniform(0.0, 160.0, 9), rng.uniform(-0.4, 0.4, 4)]
    full = plant.derivative(x, u)
    applied = x.copy()
    applied[ACTUATORS.start : ACTUATORS.start + 9] = u[:9]  # ideal rotors run at their commands
    _, _, rho, a = standard_atmosphere(0.0)
    rb = plant.rigid_body_derivative(x[:13], plant.effector_positions(applied), rho, a)
    np.testing.assert_allclose(rb, full[:13], rtol=1e-13, atol=1e-13)
    # the 13 ganged commands give the same as the 14 physical positions
    rb13 = plant.rigid_body_derivative(x[:13], u, rho, a)
    rb14 = plant.rigid_body_derivative(x[:13], np.r_[u[:9], gang_surfaces(u[9:])], rho, a)
    np.testing.assert_array_equal(rb13, rb14)


# ---------------------------------------------------------------------------------------------------- GUAM trims


def _read_csv(path: Path) -> list[dict[str, float]]:
    with path.open() as fh:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def test_rigid_body_balances_nasa_level_trim_forces(guam_data_dir):
    """NASA's forces and moments at its own level trims, fed through our rigid body, give no acceleration."""
    cfg = VehicleConfig.from_guam(json.loads((guam_data_dir / "lift_cruise.json").read_text()))
    trims = _read_csv(guam_data_dir / "trim_table_poly.csv")
    forces = _read_csv(guam_data_dir / "golden" / "aero_guam_trims.csv")
    checked = 0
    for trim, fm in zip(trims, forces):
        if trim["w_cmd"] != 0.0:
            continue  # NASA's climbing rows are not exact equilibria
        plant = Plant(constant_vehicle(np.array([fm[k] for k in "XYZLMN"]), cfg))
        x = plant.initial_state(velocity_body_ft_s=[fm["u_fps"], fm["v_fps"], fm["w_fps"]],
                                euler_rad=[trim["phi"], trim["theta"], trim["psi"]])
        d = plant.rigid_body_derivative(x[:13], np.zeros(14), fm["rho_slug_ft3"], fm["a_fps"])
        assert np.max(np.abs(d[3:6])) < 2e-4, trim["u_cmd"]
        # at zero rates and steady rotors the moment equation is I omega' = M, NASA's small trim residual
        np.testing.assert_allclose(cfg.inertia_slugft2 @ d[6:9], [fm["L"], fm["M"], fm["N"]], rtol=1e-9, atol=1e-12)
        checked += 1
    assert checked == 28


def test_guam_hover_trim_is_an_equilibrium_of_the_polynomial_plant(guam_data_dir):
    from guamtune.vehicle import load_vehicle

    veh = load_vehicle("polynomial", guam_data=guam_data_dir)
    plant = Plant(veh)
    engine = np.array([94.810303, 94.810303, 92.150168, 92.150168, 94.808006, 94.808006, 97.266873, 97.266873,
                       0.378182])
    u = np.r_[engine_to_paper(engine), -0.436354, 0.000109, -0.000010, 0.000104]
    x = plant.initial_state(euler_rad=(-0.000048, 0.008538, 0.0))
    d = plant.rigid_body_derivative(x[:13], u, 0.0023769, 1116.45)
    assert np.max(np.abs(d[3:6])) < 1e-3
    assert np.max(np.abs(plant.config.inertia_slugft2 @ d[6:9])) < 0.01


# ------------------------------------------------------------------------------- the rotors' sense of rotation


def torque_sense(vehicle) -> np.ndarray:
    """(9,) the sense of rotation each propulsor's reaction torque implies (+1: along its thrust axis).

    Speeding a propulsor up at hover turns the airframe about the thrust axis against the rotor's rotation; the
    thrust has no moment about its own line, so the moment along the axis is the reaction torque alone.
    """
    axes = vehicle.config.rotor_axis_body
    x, rotors, surfaces = np.zeros(6), np.full(9, 1000.0 * RPM_TO_RAD_S), np.zeros(5)
    sense = np.empty(9)
    for k in range(9):
        d = np.zeros(9)
        d[k] = 5.0 * RPM_TO_RAD_S
        dm = (vehicle.forces_moments(x, rotors + d, surfaces, RHO0, 1116.45)
              - vehicle.forces_moments(x, rotors - d, surfaces, RHO0, 1116.45))[3:]
        sense[k] = -np.sign(dm @ axes[k])
    return sense


def _momentum_sense(vehicle) -> np.ndarray:
    """(9,) the sign of each rotor's angular momentum along its thrust axis, as the plant takes it."""
    return np.sign(np.einsum("ki,ki->k", vehicle.rotor_momentum_axes(), vehicle.config.rotor_axis_body))


def test_buildup_rotors_angular_momentum_turns_the_way_of_their_torque():
    from guamtune.vehicle.buildup import BuildupVehicle

    vehicle = BuildupVehicle()
    sense = torque_sense(vehicle)
    np.testing.assert_array_equal(_momentum_sense(vehicle), sense)
    # not GUAM's labels: the lift rotors turn the other way (rotation_sense -1), the pusher GUAM's (+1)
    np.testing.assert_array_equal(sense, np.r_[-vehicle.config.rotor_spin[:8], vehicle.config.rotor_spin[8]])
    from guamtune.vehicle import load_vehicle

    with pytest.raises(GuamtuneInputError, match="rotor_spin 'ccw'"):
        load_vehicle("buildup", rotor_spin="ccw")


def test_polynomial_rotor_spin_is_guams_by_default_and_the_option_follows_the_torque(guam_db, polynomial_vehicle):
    from guamtune.vehicle.polynomial import PolynomialVehicle

    guam = polynomial_vehicle
    consistent = PolynomialVehicle(guam_db, rotor_spin="torque_consistent")
    np.testing.assert_array_equal(_momentum_sense(guam), guam.config.rotor_spin)
    np.testing.assert_array_equal(_momentum_sense(consistent), torque_sense(guam))
    np.testing.assert_array_equal(_momentum_sense(consistent)[:8], -_momentum_sense(guam)[:8])  # lift rotors flip
    assert _momentum_sense(consistent)[8] == _momentum_sense(guam)[8]  # the pusher does not
    assert consistent.fingerprint != guam.fingerprint  # a distinct LPV model
    with pytest.raises(GuamtuneInputError, match="rotor_spin 'ccw'"):
        PolynomialVehicle(guam_db, rotor_spin="ccw")


def test_rotor_spin_option_reverses_the_lift_rotors_gyroscopic_moment(guam_db, polynomial_vehicle):
    from guamtune.vehicle.polynomial import PolynomialVehicle

    cfg = polynomial_vehicle.config
    # lift rotors of GUAM's spin +1 faster than those of spin -1, so that they carry a net angular momentum
    rotors = np.r_[np.where(cfg.rotor_spin[:8] > 0, 120.0, 80.0), 100.0]
    omega = np.array([0.1, 0.2, -0.1])
    guam, consistent = (Plant(v) for v in (polynomial_vehicle, PolynomialVehicle(guam_db, "torque_consistent")))
    x = guam.initial_state(velocity_body_ft_s=(10.0, 0.0, 0.0), rates_rad_s=omega, effectors13=commands(rotors))
    d_guam, d_consistent = guam.derivative(x, commands(rotors)), consistent.derivative(x, commands(rotors))
    np.testing.assert_array_equal(d_guam[3:6], d_consistent[3:6])  # same forces
    h_lift = (cfg.rotor_axis_body[:8] * (cfg.rotor_inertia_slugft2[:8] * cfg.rotor_spin[:8] * rotors[:8])[:, None]).sum(0)
    assert np.linalg.norm(h_lift) > 1000.0  # slug ft^2/s
    # the lift rotors' gyroscopic moment -omega x H changes sign: the two differ by twice it
    np.testing.assert_allclose(cfg.inertia_slugft2 @ (d_guam[6:9] - d_consistent[6:9]), -2.0 * np.cross(omega, h_lift),
                               rtol=1e-9, atol=1e-9)
