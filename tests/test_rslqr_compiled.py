"""The RSLQR's compiled step (``guamtune.control.rslqr_kernels``) against its numpy reference
(``RSLQRController.update_reference``), issue 17: real short flights (polynomial model) flown by the reference, then
the same measurements stepped through a compiled controller, sample by sample; and whole flights flown each way."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from guamtune.control import rslqr as rslqr_module
from guamtune.control import rslqr_kernels
from guamtune.control.outer_loop import OuterLoopGains
from guamtune.control.rslqr import LIFT_ROWS, RSLQRController, redistribute_rotor_shortfall
from guamtune.control.specs import load_controller, with_fault_knowledge
from guamtune.flight import closed_loop
from guamtune.flight.closed_loop import SampledReference, build_controller
from guamtune.scenario.profile import Profile, Ramps, profile_trajectory
from guamtune.scenario.scenario import load_scenario
from guamtune.simulation.effectors import Fault
from guamtune.vehicle.envelope import effector_bounds

from tests.test_closed_loop import REPO

N7 = 6  # in the 13-command order


def _hand_over_in_wind(tmp_path):
    """145 -> 175 ft/s (the rotors fade and stop), 175 -> 145 ft/s (they restart and spin up), in a 12 ft/s wind
    from the side and behind: every branch of the step but the faults'."""
    text = (REPO / "configs" / "scenarios" / "all_regime.yaml").read_text()
    text = text.replace("steady_ned_ft_s: [0.0, 0.0, 0.0]", "steady_ned_ft_s: [4.0, -11.0, 0.0]")
    path = tmp_path / "windy.yaml"
    path.write_text(text)
    base = load_scenario(path)
    speed = Ramps(145.0).to(175.0, 1.0, 9.0).to(145.0, 12.0, 20.0)
    profile = Profile(24.0, speed, Ramps(0.0), Ramps(0.0))
    trajectory = profile_trajectory(profile, np.array([0.0, 0.0, -1000.0]), 0.0, "hand_over_wind", {})
    initial = dataclasses.replace(base.initial, u_fps=145.0, w_fps=0.0, turn_rate_rps=0.0, altitude_ft=1000.0,
                                  position_ne_ft=(0.0, 0.0))
    return dataclasses.replace(base, name="hand_over_wind", trajectory=trajectory, initial=initial,
                               duration_s=profile.duration_s)


@pytest.fixture(scope="module")
def hover_n7_half():
    """hover_to_60's first 9 s with N7 at half speed from 1 s: beyond what it can give, so its shortfall is
    redistributed (measured, declared) and the estimator isolates it (estimated)."""
    base = load_scenario(REPO / "configs" / "scenarios" / "hover_to_60.yaml")
    return dataclasses.replace(base, duration_s=9.0, faults=(Fault("N7", "scale", start_time_s=1.0, factor=0.5),))


def _fly(scenario, spec, vehicle, lpv, monkeypatch, compiled: bool):
    """The flight, and per controller sample the measurement, the command and the integrators."""
    samples = []
    original = closed_loop.build_controller

    def build(*args, **kwargs):
        ctrl = original(*args, **kwargs)
        assert isinstance(ctrl, RSLQRController) and ctrl.compiled  # compiled unless told
        ctrl.compiled = compiled
        update = ctrl.update

        def recording(t_s, measurement):
            u = update(t_s, measurement)
            samples.append((t_s, measurement, u.copy(), np.array(ctrl.xi)))
            return u

        ctrl.update = recording
        return ctrl

    with monkeypatch.context() as m:
        m.setattr(closed_loop, "build_controller", build)
        result = closed_loop.fly(scenario, spec, vehicle, lpv)
    return result, samples


def _step_compiled(scenario, spec, lpv, samples, reference=None):
    """A compiled controller fed the reference flight's measurements: its commands and integrators, per sample."""
    ref = reference or SampledReference(scenario.trajectory, spec.config.sample_time_s, scenario.duration_s)
    ctrl = build_controller(spec, lpv, ref, scenario)
    assert ctrl.compiled
    ctrl.reset(samples[0][1])
    return [(ctrl.update(t_s, m).copy(), np.array(ctrl.xi)) for t_s, m, _, _ in samples], ctrl


def _assert_steps_agree(samples, stepped):
    assert len(samples) == len(stepped)
    for (t_s, _, u_ref, xi_ref), (u, xi) in zip(samples, stepped):
        np.testing.assert_allclose(u, u_ref, rtol=1e-12, atol=1e-12, err_msg=f"commands at t = {t_s}")
        np.testing.assert_allclose(xi, xi_ref, rtol=1e-12, atol=1e-12, err_msg=f"integrators at t = {t_s}")


@pytest.fixture(scope="module")
def windy_reference(tmp_path_factory, polynomial_vehicle, lpv):
    scenario = _hand_over_in_wind(tmp_path_factory.mktemp("windy"))
    with pytest.MonkeyPatch.context() as mp:
        result, samples = _fly(scenario, load_controller("rslqr"), polynomial_vehicle, lpv, mp, compiled=False)
    return scenario, result, samples


def test_the_compiled_step_agrees_with_numpy_through_the_hand_over_in_wind(windy_reference, lpv):
    scenario, result, samples = windy_reference
    assert result.metrics["completed"], result.metrics["stop_reason"]
    speed = np.array([m.airspeed_ft_s for _, m, _, _ in samples])
    stopped = np.array([(u[:8] == 0.0).all() for _, _, u, _ in samples])
    assert speed.max() > 170.0 and stopped.any() and not stopped[-1]  # stopped, then restarted
    stepped, ctrl = _step_compiled(scenario, load_controller("rslqr"), lpv, samples)
    _assert_steps_agree(samples, stepped)


def test_a_reference_without_rows_is_copied_in_each_step_to_the_same_commands(windy_reference, lpv):
    """Any ``Reference`` (only ``sample`` and ``preview``) is copied into the kernel's two rows."""
    scenario, _, samples = windy_reference
    spec = load_controller("rslqr")
    sampled = SampledReference(scenario.trajectory, spec.config.sample_time_s, scenario.duration_s)

    class Plain:
        sample, preview = sampled.sample, sampled.preview

    stepped, ctrl = _step_compiled(scenario, spec, lpv, samples[:200], reference=Plain())
    assert ctrl._ref.shape == (2, rslqr_kernels.REF_COLUMNS)
    _assert_steps_agree(samples[:200], stepped)


def test_the_outer_loops_integral_and_limits_and_sideslip_turns_agree_too(windy_reference, lpv):
    """Branches the shipped controllers leave out: the position-error integral (``ki``, clamped), the horizontal
    and vertical corrections limited, heading held by sideslip wing-borne; both fed the flight's measurements."""
    scenario, _, samples = windy_reference
    base = load_controller("rslqr")
    outer = OuterLoopGains(kx=0.1, kp=0.1, ki=0.05, max_integral_ft=2.0, max_horizontal_correction_ft_s=0.02,
                           max_vertical_correction_ft_s=0.01)
    spec = dataclasses.replace(base, config=dataclasses.replace(base.config, outer_loop=outer,
                                                                wing_borne_turns="sideslip"))
    sampled = SampledReference(scenario.trajectory, spec.config.sample_time_s, scenario.duration_s)
    err = np.array([sampled.sample(t).position_ned_ft - m.position_ned_ft for t, m, _, _ in samples])
    assert np.hypot(err[:, 0], err[:, 1]).max() * outer.kx > 5 * outer.max_horizontal_correction_ft_s
    reference = build_controller(spec, lpv, sampled, scenario)
    reference.compiled = False
    reference.reset(samples[0][1])
    expected = []
    for t_s, m, _, _ in samples:
        expected.append((t_s, m, reference.update(t_s, m).copy(), np.array(reference.xi)))
        assert np.abs(reference.position_integral).max() <= outer.max_integral_ft
    assert np.abs(reference.position_integral).max() == outer.max_integral_ft  # clamped
    stepped, _ = _step_compiled(scenario, spec, lpv, samples)
    _assert_steps_agree(expected, stepped)
    assert not np.allclose([u for _, _, u, _ in expected], [u for _, _, u, _ in samples], atol=1e-3)


@pytest.mark.parametrize("mode", ["none", "measured", "estimated", "declared"])
def test_each_fault_knowledge_agrees_with_numpy_with_a_rotor_at_half_speed(mode, hover_n7_half, blended_vehicle,
                                                                           lpv, monkeypatch):
    spec = with_fault_knowledge(load_controller("rslqr"), mode)
    calls = []
    redistribute = rslqr_module.redistribute_rotor_shortfall

    def counted(u, *args):  # the calls that redistribute (the reference also calls it to find out)
        out = redistribute(u, *args)
        if out is not u:
            calls.append(u.copy())
        return out

    monkeypatch.setattr(rslqr_module, "redistribute_rotor_shortfall", counted)
    result, samples = _fly(hover_n7_half, spec, blended_vehicle, lpv, monkeypatch, compiled=False)
    n_reference = len(calls)
    stepped, ctrl = _step_compiled(hover_n7_half, spec, lpv, samples)
    _assert_steps_agree(samples, stepped)
    assert not calls[n_reference:]  # the compiled controller redistributes in its kernel
    if mode == "none":
        assert n_reference == 0 and (ctrl.effectiveness == 1.0).all()
    else:  # the shortfall redistributed, by both
        assert n_reference > 20 and ctrl.effectiveness[N7] < 0.8

def test_the_kernels_redistribution_is_numpys():
    """``rslqr_kernels.redistribute`` against ``redistribute_rotor_shortfall`` on random demands, bounds and faults:
    one to three rotors short, some rotors on a bound (not free), stopped rotors, none short."""
    rng = np.random.default_rng(7)
    lo, hi = effector_bounds((57.6, 167.6))
    shorts = 0
    for case in range(400):
        B = rng.normal(size=(8, 13)) * np.r_[1.0, 5.0, 0.3, 1.0, 1.0, 0.3, 0.1, 1.0][:, None]
        u = rng.uniform(40.0, 180.0, size=13)
        eff = np.ones(9)
        eff[rng.choice(8, size=case % 4, replace=False)] = rng.uniform(0.2, 0.99, size=case % 4)
        lo_c, hi_c = (np.zeros(13), np.zeros(13)) if case % 37 == 0 else (lo.copy(), hi.copy())
        if case % 37 == 0:  # stopped
            lo_c[8:], hi_c[8:] = lo[8:], hi[8:]
        want = redistribute_rotor_shortfall(u, lo_c, hi_c, eff, B)
        got = rslqr_kernels.redistribute(u, lo_c, hi_c, eff, np.ascontiguousarray(B[LIFT_ROWS, :8]))
        assert (got is u) == (want is u)
        shorts += want is not u
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    assert 150 < shorts < 300


def test_a_whole_flight_flies_the_same_compiled_or_not(windy_reference, polynomial_vehicle, lpv, monkeypatch):
    """Closed loop, the compiled controller's own flight: the same metrics as the reference's to 1e-9."""
    scenario, reference, _ = windy_reference
    compiled, _ = _fly(scenario, load_controller("rslqr"), polynomial_vehicle, lpv, monkeypatch, compiled=True)
    numbers = {k: v for k, v in reference.metrics.items() if isinstance(v, float) and "time" not in k
               and "realtime" not in k}
    assert len(numbers) > 10
    for key, value in numbers.items():
        assert compiled.metrics[key] == pytest.approx(value, rel=1e-9, abs=1e-12, nan_ok=True), key
    np.testing.assert_allclose(compiled.simulation.state, reference.simulation.state, rtol=1e-9, atol=1e-9)
