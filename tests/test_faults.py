"""Faults in GUAM's terms (``Fault``): each kind on the plant against a hand-worked response, the stop time, what
the MPC is told, and short closed-loop flights with each of the issue's faults."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

from guamtune.control.mpc import EffectorFaultModel
from guamtune.control.specs import load_controller
from guamtune.errors import GuamtuneInputError
from guamtune.scenario.scenario import load_scenario
from guamtune.flight.closed_loop import fly
from guamtune.simulation.effectors import PHYSICAL_EFFECTOR_NAMES, Fault
from guamtune.simulation.plant import ACTUATORS, Plant, PlantOptions
from guamtune.units import RPM_TO_RAD_S
from plant_fakes import zero_vehicle

SHORT = Path(__file__).resolve().parents[1] / "configs" / "scenarios" / "hover_to_60.yaml"
DT = 0.005
N2, N7, N9 = (PHYSICAL_EFFECTOR_NAMES.index(n) for n in ("N2", "N7", "N9"))
LEFT_ELEVATOR, RIGHT_ELEVATOR, RUDDER = (PHYSICAL_EFFECTOR_NAMES.index(n)
                                         for n in ("left_elevator", "right_elevator", "rudder"))
SURFACE_LIMIT = math.radians(30.0)
SURFACE_BW = 20.0  # rad/s, GUAM's first-order surfaces


def commands(rotors=0.0, elevator=0.0, rudder=0.0) -> np.ndarray:
    return np.r_[np.broadcast_to(np.asarray(rotors, float), (9,)), 0.0, 0.0, elevator, rudder]


def fly_plant(faults, u, n_steps, model="ideal", start=None):
    """Effector outputs (n+1, 14), actuator states (n+1, 14) and times of ``n_steps`` steps with ``u`` held."""
    plant = Plant(zero_vehicle(), PlantOptions(propulsor_model=model, faults=tuple(faults)))
    states, eff = plant.integrate(plant.initial_state(effectors13=start), u, n_steps)
    return eff, states[:, ACTUATORS], np.arange(len(eff)) * DT


# ------------------------------------------------------------------------------------------------ each kind


def test_prescale_scales_the_command_before_the_actuator():
    # N9 trimmed at 150 rad/s; from 0.5 s it receives 0.78 x its command: the second-order actuator moves to 117
    prescale = Fault("N9", "prescale", start_time_s=0.5, factor=0.78)
    eff, act, t = fly_plant([prescale], commands(150.0), 800, "second_order", start=commands(150.0))
    np.testing.assert_allclose(eff[t < 0.5 - 1e-9, N9], 150.0, rtol=1e-12)
    assert eff[-1, N9] == pytest.approx(0.78 * 150.0, abs=1e-3)
    np.testing.assert_allclose(eff[:, N9], act[:, N9], rtol=0, atol=0)  # the actuator itself delivers it
    assert eff[:, N9].min() < 117.0 - 0.5  # a second-order response: it undershoots on its way there
    np.testing.assert_allclose(eff[:, N2], 150.0, rtol=1e-12)  # the others are untouched


def test_prescale_above_one_stops_at_the_limit_a_postscale_goes_beyond():
    u = commands(180.0)
    pre, _, _ = fly_plant([Fault("N9", "prescale", factor=1.3)], u, 1)
    post, _, _ = fly_plant([Fault("N9", "scale", factor=1.3)], u, 1)
    assert pre[1, N9] == pytest.approx(2000.0 * RPM_TO_RAD_S)  # 234 rad/s commanded, clipped at 2000 RPM
    assert post[1, N9] == pytest.approx(1.3 * 180.0)  # after the actuator: nothing clips it


def test_reversal_of_one_elevator_outputs_minus_its_actuator():
    reversal = Fault("left_elevator", "scale", factor=-1.0)
    eff, act, t = fly_plant([reversal], commands(elevator=0.1), 200)
    right = 0.1 * (1.0 - np.exp(-SURFACE_BW * t))
    np.testing.assert_allclose(eff[:, RIGHT_ELEVATOR], right, atol=1e-7)
    np.testing.assert_allclose(act[:, LEFT_ELEVATOR], right, atol=1e-7)  # the actuator moves as commanded...
    np.testing.assert_allclose(eff[:, LEFT_ELEVATOR], -act[:, LEFT_ELEVATOR], rtol=0, atol=0)  # ...the output reversed
    assert eff[-1, LEFT_ELEVATOR] == pytest.approx(-0.1, abs=1e-6)


def test_rate_limit_on_the_rudder_bounds_the_slope_of_its_output():
    limited = Fault("rudder", "limits", rate_limit=0.2)
    eff, _, t = fly_plant([limited], commands(rudder=0.3), 600)
    slope = np.diff(eff[:, RUDDER]) / DT
    assert slope.max() <= 0.2 * (1 + 1e-12)
    # 0.2 rad/s until 20 (0.3 - x) < 0.2, at x = 0.29 (t = 1.45 s), then first order: a ramp first
    np.testing.assert_allclose(eff[t <= 1.44, RUDDER], 0.2 * t[t <= 1.44], rtol=1e-9)
    assert eff[-1, RUDDER] == pytest.approx(0.3, abs=1e-6)


def test_bias_offsets_the_output_within_the_position_limits():
    bias = Fault("rudder", "bias", start_time_s=0.2, offset=0.05)
    eff, act, t = fly_plant([bias], commands(rudder=0.1), 400)
    np.testing.assert_allclose(eff[t < 0.2 - 1e-9, RUDDER], act[t < 0.2 - 1e-9, RUDDER], rtol=0, atol=0)
    np.testing.assert_allclose(eff[t >= 0.2 - 1e-9, RUDDER], act[t >= 0.2 - 1e-9, RUDDER] + 0.05, rtol=1e-12)
    assert eff[-1, RUDDER] == pytest.approx(0.15, abs=1e-6)  # the actuator is at its command, the output 0.05 off
    at_stop, _, _ = fly_plant([bias], commands(rudder=0.6), 400)
    assert at_stop[-1, RUDDER] == pytest.approx(SURFACE_LIMIT)  # 30 deg + bias: the surface is at its stop
    # a rotor's negative bias: 100 -> 70 rad/s; 20 -> 0, never below its lower limit
    slow = Fault("N2", "bias", offset=-30.0)
    eff, _, _ = fly_plant([slow], commands(np.r_[100.0, 100.0, 20.0, 0, 0, 0, 0, 0, 0]), 1)
    assert eff[1, N2] == pytest.approx(70.0)
    eff, _, _ = fly_plant([slow], commands(20.0), 1)
    assert eff[1, N2] == 0.0


def test_propulsors_do_not_reverse():
    for kind in ("scale", "prescale"):
        with pytest.raises(GuamtuneInputError, match="a rotor does not turn backwards"):
            Fault("N7", kind, factor=-1.0)
    with pytest.raises(GuamtuneInputError, match="stop_time_s .* must be after start_time_s"):
        Fault("rudder", "stuck", start_time_s=5.0, stop_time_s=5.0)
    with pytest.raises(GuamtuneInputError, match="bias offset must be finite"):
        Fault("rudder", "bias", offset=math.nan)


# ------------------------------------------------------------------------------------------------ stop times


def test_a_stuck_surface_follows_its_command_again_after_the_stop_time():
    stuck = Fault("rudder", "stuck", start_time_s=0.05, stop_time_s=0.5)
    eff, _, t = fly_plant([stuck], commands(rudder=0.2), 300)
    held = 0.2 * (1.0 - np.exp(-SURFACE_BW * 0.05))
    during = (t >= 0.05 - 1e-9) & (t < 0.5 - 1e-9)
    np.testing.assert_allclose(eff[during, RUDDER], held, rtol=1e-5)
    after = t >= 0.5 - 1e-9  # the actuator moves on from where it was held, through its first-order dynamics
    np.testing.assert_allclose(eff[after, RUDDER], 0.2 - (0.2 - held) * np.exp(-SURFACE_BW * (t[after] - 0.5)),
                               atol=1e-7)


def test_a_scale_fault_ends_at_its_stop_time():
    fault = Fault("N7", "scale", start_time_s=1.0, stop_time_s=1.5, factor=0.5)
    eff, _, t = fly_plant([fault], commands(100.0), 400, start=commands(100.0))
    during = (t >= 1.0 - 1e-9) & (t < 1.5 - 1e-9)
    np.testing.assert_allclose(eff[during, N7], 50.0, rtol=1e-12)
    np.testing.assert_allclose(eff[~during, N7], 100.0, rtol=1e-12)


# ------------------------------------------------------------------------------------------------ the MPC


def test_what_the_mpc_is_told_of_each_kind():
    n7 = 6  # in the 13-command order
    assert EffectorFaultModel.of(Fault("N7", "scale", 2.0, factor=0.5, stop_time_s=9.0)) == \
        EffectorFaultModel(index=n7, scale=0.5, start_time_s=2.0, stop_time_s=9.0)
    assert EffectorFaultModel.of(Fault("N7", "prescale", factor=0.78)) == EffectorFaultModel(index=n7, scale=0.78)
    assert EffectorFaultModel.of(Fault("N7", "stuck", value=80.0)) == EffectorFaultModel(index=n7, stuck=True)
    assert EffectorFaultModel.of(Fault("N7", "bias", offset=-5.0)) is None
    assert EffectorFaultModel.of(Fault("N7", "limits", upper=100.0)) is None
    assert EffectorFaultModel.of(Fault("left_elevator", "scale", factor=-1.0)) is None  # the model's inputs are ganged


# ------------------------------------------------------------------------------------------------ closed loop


#: The issue's faults, in a 45 s flight (hover, then accelerate to 60 ft/s on a climbing turn).
FLIGHT_FAULTS = {
    "left_elevator_reversed": Fault("left_elevator", "scale", start_time_s=5.0, factor=-1.0),
    "n9_prescale_78": Fault("N9", "prescale", start_time_s=5.0, factor=0.78),
    # the rudder moves at up to 0.01 (rslqr) and 0.05 rad/s (mpc_tuned) on this flight: 0.003 rad/s bites
    "rudder_rate_limit": Fault("rudder", "limits", start_time_s=5.0, rate_limit=0.003),
    "n7_half_for_20_s": Fault("N7", "scale", start_time_s=10.0, stop_time_s=30.0, factor=0.5),
}


@pytest.fixture(scope="module")
def short():
    return load_scenario(SHORT)


@pytest.mark.parametrize("controller", ["rslqr", "mpc_tuned"])
@pytest.mark.parametrize("case", list(FLIGHT_FAULTS))
def test_the_issues_faults_fly(blended_vehicle, lpv, short, controller, case):
    fault = FLIGHT_FAULTS[case]
    scenario = dataclasses.replace(short, faults=(fault,))
    spec = load_controller(controller)
    flight = fly(scenario, spec, blended_vehicle, lpv)  # N7 at half turns below 550 RPM at hover
    m = flight.metrics
    assert m["completed"] and not m["diverged"], m["stop_reason"]
    assert m["constraints_satisfied"]
    assert m["max_path_deviation_ft"] < 50.0
    log = flight.log
    j = fault.index
    on = (log.time_s >= fault.start_time_s + 0.1) & (log.time_s < fault.stop_time_s - 0.1)
    if case == "left_elevator_reversed":  # the elevators are ganged: the left one deflects against the right
        e = log.effectors[on]
        assert np.all(e[:, LEFT_ELEVATOR] * e[:, RIGHT_ELEVATOR] <= 0.0)
        assert np.abs(e[:, LEFT_ELEVATOR]).max() > math.radians(0.5)
    elif case == "rudder_rate_limit":  # the slope of its output reaches the limit, never beyond
        slope = np.abs(np.diff(log.effectors[:, j]) / np.diff(log.time_s))[on[1:]]
        assert 0.99 * 0.003 < slope.max() <= 0.003 * (1 + 1e-9)
    elif case == "n9_prescale_78":  # ideal propulsors: the pusher turns at 78 % of what it is asked
        ratio = log.effectors[1:, j] / np.maximum(log.commands[:-1, j], 1e-9)
        pushing = on[1:] & (log.commands[:-1, j] > 10.0)
        assert pushing.sum() > 100
        np.testing.assert_allclose(ratio[pushing], 0.78, rtol=1e-9)
    elif case == "n7_half_for_20_s":  # half its command while failed, all of it again after
        ratio = log.effectors[1:, j] / log.commands[:-1, j]  # a row's output: the command held over the step to it
        t = log.time_s[1:]
        np.testing.assert_allclose(ratio[on[1:]], 0.5, rtol=1e-9)
        np.testing.assert_allclose(ratio[t >= 30.0], 1.0, rtol=1e-9)


# ------------------------------------------------------------------------------------------------ effectiveness


def _cruise(plant, n9_rad_s):
    """A cruise point (100 ft/s, 2 deg nose up, no body rates: no gyroscopic term), lift rotors stopped."""
    x = plant.initial_state(position_ned_ft=(0.0, 0.0, -300.0), velocity_body_ft_s=(100.0, 0.0, 3.5),
                            euler_rad=(0.0, math.radians(2.0), 0.0))
    return x, commands(np.r_[np.zeros(8), n9_rad_s], elevator=math.radians(-2.0))


def test_effectiveness_makes_the_forces_of_the_rotor_at_its_equivalent_speed(polynomial_vehicle):
    # N9 at 1500 RPM making half its forces: the aero sees it at sqrt(0.5) x 1500 = 1060.7 RPM, until 4 s
    n9 = 1500.0 * RPM_TO_RAD_S
    weak = Plant(polynomial_vehicle, PlantOptions(faults=(Fault("N9", "effectiveness", start_time_s=1.0,
                                                                 stop_time_s=4.0, factor=0.5),)))
    healthy = Plant(polynomial_vehicle)
    x, u = _cruise(weak, n9)
    _, u_eq = _cruise(weak, math.sqrt(0.5) * n9)
    d_weak = weak.derivative(x, u, t_s=2.0)[3:9]
    np.testing.assert_allclose(d_weak, healthy.derivative(x, u_eq)[3:9], rtol=1e-12, atol=1e-12)
    d_full = healthy.derivative(x, u)[3:9]
    assert d_weak[0] < d_full[0] - 1.0  # less thrust: ft/s^2 less forward acceleration
    np.testing.assert_array_equal(weak.derivative(x, u, t_s=0.5)[3:9], d_full)  # before the start...
    np.testing.assert_array_equal(weak.derivative(x, u, t_s=4.0)[3:9], d_full)  # ...and from the stop time
    # what is measured and logged is the speed the rotor turns at, its command
    _, eff = weak.integrate(weak.initial_state(effectors13=u), u, 1, t0_s=2.0)
    assert eff[1, N9] == n9
    np.testing.assert_array_equal(weak.effector_positions(x, t_s=2.0)[N9], x[ACTUATORS][N9])


def test_effectiveness_is_for_rotors_and_declared_as_the_speed_gain_of_its_force_fraction():
    with pytest.raises(GuamtuneInputError, match="effectiveness fault is for the rotors"):
        Fault("rudder", "effectiveness", factor=0.5)
    with pytest.raises(GuamtuneInputError, match=r"effectiveness factor must be in \[0, 1\]"):
        Fault("N3", "effectiveness", factor=1.2)
    assert EffectorFaultModel.of(Fault("N7", "effectiveness", 2.0, factor=0.4, stop_time_s=9.0)) == \
        EffectorFaultModel(index=6, scale=math.sqrt(0.4), start_time_s=2.0, stop_time_s=9.0)  # 40% of the force


def _with_faults(tmp_path, faults: str) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text(SHORT.read_text().replace("faults: []", f"faults: {faults}"))
    return path


def test_scenario_reads_an_effectiveness_fault_and_refuses_it_on_a_surface(tmp_path):
    sc = load_scenario(_with_faults(tmp_path, "[{effector: N9, kind: effectiveness, factor: 0.5, start_time_s: 2.0, "
                                              "stop_time_s: 4.0}]"))
    assert sc.faults == (Fault("N9", "effectiveness", start_time_s=2.0, stop_time_s=4.0, factor=0.5),)
    with pytest.raises(GuamtuneInputError, match=r"s\.yaml.*kind.*'effectiveness' fault is for the rotors.*"
                                                 r"left_aileron"):
        load_scenario(_with_faults(tmp_path, "[{effector: left_aileron, kind: effectiveness, factor: 0.5}]"))
    with pytest.raises(GuamtuneInputError, match=r"s\.yaml.*factor"):
        load_scenario(_with_faults(tmp_path, "[{effector: N9, kind: effectiveness, factor: 1.5}]"))
    with pytest.raises(GuamtuneInputError, match=r"s\.yaml.*factor"):
        load_scenario(_with_faults(tmp_path, "[{effector: N9, kind: effectiveness}]"))


def test_effectiveness_below_the_550_rpm_floor_stops_the_run_unless_blended(polynomial_vehicle, blended_vehicle, lpv,
                                                                             short):
    # N7 at 10 %: the aero sees it at 0.32 x its hover speed, under 550 RPM; the sensors see nothing
    sc = dataclasses.replace(short, duration_s=2.0, faults=(Fault("N7", "effectiveness", start_time_s=1.0,
                                                                   factor=0.1),))
    m = fly(sc, load_controller("rslqr"), polynomial_vehicle, lpv).metrics
    assert not m["completed"] and m["model_domain_exit_time_s"] == pytest.approx(1.005)
    assert re.search(r"invalid_prop_speed: N7 at \d+ RPM below the 550 RPM floor", m["stop_reason"]), m["stop_reason"]
    m = fly(sc, load_controller("rslqr"), blended_vehicle, lpv).metrics
    assert m["completed"], m["stop_reason"]


def test_a_hidden_effectiveness_fault_at_hover_costs_path(blended_vehicle, lpv, short):
    """N7 making half its forces from 5 s (the aero sees it at 0.71 x its ~880 RPM, above the floor; blended
    anyway), flown by the RSLQR measuring rotor speeds: it sees nothing (each rotor turns at its command) and
    flies on, further off the path than without the fault."""
    fault = Fault("N7", "effectiveness", start_time_s=5.0, factor=0.5)
    spec = load_controller("rslqr")
    assert spec.config.fault_knowledge == "measured"
    nominal = fly(dataclasses.replace(short, duration_s=15.0), spec, blended_vehicle, lpv)
    flight = fly(dataclasses.replace(short, duration_s=15.0, faults=(fault,)), spec, blended_vehicle, lpv)
    m = flight.metrics
    assert m["completed"], m["stop_reason"]
    log = flight.log
    on = log.time_s[1:] >= 5.0
    np.testing.assert_allclose(log.effectors[1:, N7][on], log.commands[:-1, N7][on], rtol=1e-12)
    assert m["max_path_deviation_ft"] > nominal.metrics["max_path_deviation_ft"] + 0.05  # measured 1.04 vs 0.91 ft
    # to hold the vehicle it turns N7 faster than without the fault (measured 1014 against 879 RPM at 15 s)
    assert log.commands[-1, N7] > 1.1 * nominal.log.commands[-1, N7]
