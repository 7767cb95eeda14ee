"""The ``estimated`` fault knowledge: the effectiveness estimator's least squares against a hand-worked case and a
batch solve of the same flight's data, its convergence on a rotor no sensor shows failed, no false detection in
turbulence, and both controller kinds consuming it."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from guamtune.control.knowledge import EffectivenessEstimator, true_force_fraction
from guamtune.control.specs import load_controller, with_fault_knowledge
from guamtune.flight import closed_loop
from guamtune.flight.closed_loop import fly
from guamtune.metrics.labels import METRIC_LABELS
from guamtune.scenario.scenario import Turbulence, load_scenario
from guamtune.simulation.effectors import Fault

HOVER = Path(__file__).resolve().parents[1] / "configs" / "scenarios" / "hover_to_60.yaml"
N7 = 6
N7_EFFECTIVENESS_HALF = Fault("N7", "effectiveness", start_time_s=1.0, factor=0.5)


@pytest.fixture(scope="module")
def hover():
    """hover_to_60's first 10 s: hover, then the start of the acceleration."""
    return dataclasses.replace(load_scenario(HOVER), duration_s=10.0)


def _fly_estimated(monkeypatch, scenario, vehicle, lpv, kind: str):
    """The flight of ``kind`` with knowledge ``estimated``, and its controller (to read the estimator's history)."""
    built = []
    build = closed_loop.build_controller
    monkeypatch.setattr(closed_loop, "build_controller", lambda *a: built.append(build(*a)) or built[-1])
    flight = fly(scenario, with_fault_knowledge(load_controller(kind), "estimated"), vehicle, lpv)
    return flight, built[0]


def _estimator_fed(lpv, samples):
    """An estimator whose residuals are ``samples`` (weighted residual (6,), contributions (6, 9)) in turn."""
    est = EffectivenessEstimator(lpv, 0.05)
    for r, g in samples:
        est._prediction = (None, np.zeros(4), None)
        est.residual = lambda *a, r=r, g=g: (np.asarray(r, float), np.asarray(g, float))
        est._learn(None, np.zeros(4), np.zeros(13))
    return est


def test_the_update_is_the_hand_worked_least_squares_with_forgetting(lpv):
    # rotor N1 acts on w (10) and p (5), N2 on w (10) and p (-5), the others not at all: the common loss is w (20).
    # One sample of N1 at half its forces and a common loss of 0.1: r = -(0.5 g1 + 0.1 g_all) = (0, -7, 0, 0, -2.5, 0)
    g = np.zeros((6, 9))
    g[[1, 4], 0] = 10.0, 5.0
    g[[1, 4], 1] = 10.0, -5.0
    r = np.array([0.0, -7.0, 0.0, 0.0, -2.5, 0.0])
    est = _estimator_fed(lpv, [(r, g)])
    # by hand, with ts = 0.05: info = ts [[g1.g1, g1.g_all], [., g_all.g_all]] = [[6.25, 10], [10, 20]],
    # moment = -ts [g1.r, g_all.r] = [4.125, 7]: theta = (4.125 * 20 - 10 * 7) / 25 = 0.5, beta = 0.1
    np.testing.assert_allclose(est.info[0], [[6.25, 10.0], [10.0, 20.0]])
    np.testing.assert_allclose(est.moment[0], [4.125, 7.0])
    theta, information, fit = est.solve(est.info[0], est.moment[0], est.energy[0])
    assert theta == pytest.approx(0.5, rel=1e-6) and information == pytest.approx(1.25, rel=1e-6)
    assert fit == pytest.approx(1.0, rel=1e-6)
    assert not est.info[2:].any()  # rotors that do not act learn nothing
    # a second sample with no residual: the first is forgotten by 1 - ts / MEMORY_S = 0.975:
    # theta = 0.975 * 0.5 / (1 + 0.975), with information 1.975 * 1.25 (below MIN_INFORMATION: not used yet)
    est = _estimator_fed(lpv, [(r, g), (np.zeros(6), g)])
    theta, information, _ = est.solve(est.info[0], est.moment[0], est.energy[0])
    assert theta == pytest.approx(0.975 * 0.5 / 1.975, rel=1e-6)
    assert information == pytest.approx(1.975 * 1.25, rel=1e-6)
    assert est.force_fraction[0] == 1.0


def test_the_recursive_fit_is_the_batch_weighted_least_squares_of_the_same_flight(monkeypatch, blended_vehicle, lpv,
                                                                                  hover):
    samples = []
    residual = EffectivenessEstimator.residual

    def recorded(self, *args):
        out = residual(self, *args)
        samples.append(out)
        return out

    monkeypatch.setattr(EffectivenessEstimator, "residual", recorded)
    scenario = dataclasses.replace(hover, faults=(N7_EFFECTIVENESS_HALF,), duration_s=6.0)
    _, controller = _fly_estimated(monkeypatch, scenario, blended_vehicle, lpv, "rslqr")
    est = controller.monitor
    assert len(samples) > 100
    # the second method: every sample N7 acted at, stacked, weighted by forget^(its age in such samples), solved at once
    rows = [(r, np.c_[g[:, N7], g[:, :8].sum(axis=1)]) for r, g in samples
            if np.linalg.norm(g[:, N7]) > est.MIN_EXCITATION]
    age = np.arange(len(rows))[::-1]
    w = np.sqrt(est.ts * est.forget ** age)
    Phi = np.vstack([wk * phi for wk, (_, phi) in zip(w, rows)])
    y = np.concatenate([-wk * r for wk, (r, _) in zip(w, rows)])
    batch = np.linalg.lstsq(Phi, y, rcond=None)[0]
    theta, _, _ = est.solve(est.info[N7], est.moment[N7], est.energy[N7])
    assert theta == pytest.approx(batch[0], rel=1e-6)
    assert 0.4 < batch[0] < 0.6  # and the data say what the fault is: half of N7's forces lost


@pytest.mark.parametrize("kind", ["rslqr", "mpc_tuned"])
def test_a_rotor_no_sensor_shows_failed_is_isolated_and_its_effectiveness_estimated(monkeypatch, blended_vehicle, lpv,
                                                                                   hover, kind):
    flight, controller = _fly_estimated(monkeypatch, dataclasses.replace(hover, faults=(N7_EFFECTIVENESS_HALF,)),
                                        blended_vehicle, lpv, kind)
    m = flight.metrics
    assert flight.log.diverged is False and m["fault_knowledge"] == "estimated"
    # detected within 4 s of the fault's start (1 s), N7 isolated; from then on within 0.05 of the true 0.5
    assert m["estimator_isolated_rotor"] == "N7"
    assert 0.0 < m["estimator_detection_delay_s"] <= 4.0
    assert m["estimator_detection_time_s"] == pytest.approx(1.0 + m["estimator_detection_delay_s"])
    est = controller.monitor
    t, history = np.array(est.history_t_s), np.array(est.history)
    after = t >= m["estimator_detection_time_s"]
    assert np.abs(history[after, N7] - 0.5).max() <= 0.05
    assert (history[~after] == 1.0).all() and (np.delete(history, N7, axis=1) == 1.0).all()
    assert m["estimator_effectiveness_N7"] == pytest.approx(history[-1, N7])
    # the flight log holds it too, held between samples: what the history CSV writes
    logged = flight.log.effectiveness_estimate
    assert logged.shape == (len(flight.log.time_s), 9)
    np.testing.assert_array_equal(logged[::10][: len(history)], history)
    assert m["estimator_final_error"] == pytest.approx(abs(history[-1, N7] - 0.5)) and m["estimator_final_error"] < 0.05
    # consumed as a speed gain: sqrt(0.5) on N7, so N7 turns faster than its mirror image N8 (at the same thrust)
    assert controller.monitor.effectiveness[N7] == pytest.approx(np.sqrt(history[-1, N7]))
    late = flight.log.time_s > m["estimator_detection_time_s"] + 2.0
    assert np.median(flight.log.effectors[late, N7] / flight.log.effectors[late, N7 + 1]) > 1.2
    assert all(k in METRIC_LABELS for k in m if k.startswith("estimator_"))


@pytest.mark.parametrize("kind", ["rslqr", "mpc_tuned"])
def test_no_false_detection_on_a_nominal_flight_in_turbulence(monkeypatch, blended_vehicle, lpv, hover, kind):
    turbulent = dataclasses.replace(hover, duration_s=20.0, wind=dataclasses.replace(
        hover.wind, turbulence=Turbulence(intensity="moderate", seed=1)))
    flight, controller = _fly_estimated(monkeypatch, turbulent, blended_vehicle, lpv, kind)
    assert flight.metrics["turbulence_rms_ft_s"] > 4.0
    assert flight.metrics["estimator_isolated_rotor"] == "" and flight.metrics["estimator_detection_time_s"] == -1.0
    assert (np.array(controller.monitor.history) == 1.0).all()
    if kind == "rslqr":  # nothing detected: exactly the flight of the controller told nothing
        told_nothing = fly(turbulent, load_controller("rslqr_paper"), blended_vehicle, lpv)
        np.testing.assert_array_equal(flight.log.commands, told_nothing.log.commands)


def test_the_truth_of_the_error_is_the_force_fraction_of_each_fault_kind():
    faults = (Fault("N7", "scale", factor=0.5), Fault("N3", "effectiveness", factor=0.3), Fault("N9", "stuck"),
              Fault("rudder", "scale", factor=0.5))
    np.testing.assert_allclose(true_force_fraction(faults), [1, 1, 0.3, 1, 1, 1, 0.25, 1, 1])
