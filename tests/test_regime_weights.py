"""The MPC's regime-dependent weights (guamtune.control.regime_weights), the whole-envelope bounds file, and the
figures' regime shading."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from guamtune.control.condensed import THETA, CondensedQP
from guamtune.control.registry import CONTROLLER_KINDS
from guamtune.control.specs import load_controller
from guamtune.control.regime_weights import regime_shares
from guamtune.errors import GuamtuneInputError
from guamtune.vehicle.regime import REGIME

REPO = Path(__file__).resolve().parents[1]
MPC = CONTROLLER_KINDS["mpc"]


def _output_weight(config, name: str, airspeed_fps: float) -> float:
    from guamtune.control.mpc import WEIGHT_NAMES

    j = WEIGHT_NAMES.index(name)
    return config.output_weights[j] * config.output_weight_factors(regime_shares(REGIME, airspeed_fps))[j]


def test_a_weight_blends_from_its_hover_through_its_transition_to_its_wing_borne_value():
    config = MPC.config_from_mapping({"w_u": 10.0, "w_u_transition": 20.0, "w_u_wing_borne": 40.0}, "blend")
    assert _output_weight(config, "w_u", 0.0) == pytest.approx(10.0)
    assert _output_weight(config, "w_u", 90.0) == pytest.approx(10.0)  # the hover value up to the hover's end
    # half cosine from 90 to 145 ft/s: halfway (117.5) the mean of hover and transition
    assert _output_weight(config, "w_u", 117.5) == pytest.approx(15.0)
    assert _output_weight(config, "w_u", 145.0) == pytest.approx(20.0)
    # half cosine across the fade band 145..160: at 148.75 a quarter, (1 - cos(pi/4)) / 2 = 0.1464 of the way
    assert _output_weight(config, "w_u", 148.75) == pytest.approx(20.0 + 20.0 * 0.1464466, rel=1e-6)
    assert _output_weight(config, "w_u", 160.0) == pytest.approx(40.0)
    assert _output_weight(config, "w_u", 250.0) == pytest.approx(40.0)
    # the others keep their base value everywhere
    assert _output_weight(config, "w_w", 200.0) == config.output_weights[1]


def test_unset_the_pitch_weight_goes_to_50_times_its_value_across_the_fade_and_others_stay():
    config = MPC.config_from_mapping({"w_theta": 2.0}, "default")
    assert _output_weight(config, "w_theta", 100.0) == 2.0
    assert _output_weight(config, "w_theta", 152.5) == pytest.approx(2.0 * 25.5)  # halfway: 1 + 49 / 2
    assert _output_weight(config, "w_theta", 165.0) == pytest.approx(100.0)
    factors = config.output_weight_factors(regime_shares(REGIME, 165.0))
    assert np.all(np.delete(factors, THETA) == 1.0)
    given = MPC.config_from_mapping({"w_theta": 2.0, "w_theta_wing_borne": 6.0}, "given")
    assert _output_weight(given, "w_theta", 165.0) == pytest.approx(6.0)


def test_the_flap_has_its_own_wing_borne_magnitude_weight_and_the_qp_follows_the_regime():
    config = MPC.config_from_mapping({"k_a": 0.5, "k_flap_wing_borne": 100.0, "hp": 4, "hc": 2}, "flap")
    hover, cruise = regime_shares(REGIME, 0.0), regime_shares(REGIME, 170.0)
    assert np.all(config.input_weights(hover)[9:] == 0.5)
    assert config.input_weights(cruise)[9] == pytest.approx(100.0)
    assert np.all(config.input_weights(cruise)[10:] == 0.5) and np.all(config.input_weights(cruise)[:9] == config.k_r)
    qp = CondensedQP(config)
    flap, aileron = qp.h_u[9, 9], qp.h_u[10, 10]
    # the first diagonal entry: hp x magnitude weight + rate weight, so hover (4 x 0.5 + 10), wing-borne (4 x 100 + 10)
    qp.set_regime(np.ones(8), cruise)
    assert qp.h_u[9, 9] == pytest.approx(flap * 410.0 / 12.0) and qp.h_u[10, 10] == aileron
    qp.set_regime(np.ones(8), hover)
    assert qp.h_u[9, 9] == pytest.approx(flap)


def test_a_regime_value_of_a_zero_weight_is_refused_naming_the_key():
    with pytest.raises(GuamtuneInputError, match="w_phi_wing_borne.*w_phi"):
        MPC.config_from_mapping({"w_phi": 0.0, "w_phi_wing_borne": 1.0}, "zero")


def test_the_full_envelope_bounds_file_loads_with_the_wing_borne_weights_and_mpc_tuned_as_its_start():
    from guamtune.tuning.bounds import load_bounds

    bounds = load_bounds(REPO / "configs" / "bounds" / "mpc_full_envelope.yaml")
    names = [v.name for v in bounds.variables]
    assert {"ki", "w_theta_wing_borne", "w_u_wing_borne", "k_flap_wing_borne"} <= set(names)
    assert {"all_regime", "all_regime_n7_50"} <= {o.scenario for o in bounds.objectives}
    assert ("envelope", "max") in {(o.scenario, o.aggregate) for o in bounds.objectives}
    assert (bounds.population, bounds.generations) == (40, 25)
    start = bounds.decode(bounds.initial_search_points()[0])
    tuned = load_controller(REPO / "configs" / "controllers" / "mpc_tuned_all_regime.yaml").config
    candidate = MPC.config_from_mapping({**bounds.fixed, **start}, "candidate")
    cruise = regime_shares(REGIME, 200.0)
    assert np.allclose(candidate.output_weight_factors(cruise) * candidate.output_weights,
                       tuned.output_weight_factors(cruise) * tuned.output_weights, rtol=1e-5)
    assert np.allclose(candidate.input_weights(cruise), tuned.input_weights(cruise), rtol=1e-5)


@pytest.mark.parametrize("name", ["hover_to_60", "transition_climb"])  # the second through the fade and the stop
def test_the_new_keys_at_their_unset_values_fly_as_unset(polynomial_vehicle, lpv, name):
    """mpc_tuned_all_regime.yaml (no regime keys) with every regime value written out at what unset means (the
    base weight; w_theta's wing-borne value 50 x w_theta; the flap's k_a) flies bit for bit as the file without
    them."""
    import dataclasses

    from guamtune.control.mpc import WEIGHT_NAMES, WING_BORNE_THETA_FACTOR
    from guamtune.control.specs import ControllerSpec
    from guamtune.flight.closed_loop import fly
    from guamtune.scenario.scenario import load_scenario

    scenario = load_scenario(REPO / "configs" / "scenarios" / f"{name}.yaml")
    tuned = load_controller(REPO / "configs" / "controllers" / "mpc_tuned_all_regime.yaml")
    cfg = tuned.config
    explicit = {f"{n}_{r}": w * (WING_BORNE_THETA_FACTOR if (n, r) == ("w_theta", "wing_borne") else 1.0)
                for n, w in zip(WEIGHT_NAMES, cfg.output_weights) if w > 0 for r in ("transition", "wing_borne")}
    explicit.update({f"k_flap_{r}": cfg.k_a for r in ("transition", "wing_borne")})
    mapping = {**{n: w for n, w in zip(WEIGHT_NAMES, cfg.output_weights)}, "k_a": cfg.k_a, "k_ra": cfg.k_ra,
               "k_r": cfg.k_r, "k_rr": cfg.k_rr, "kx": cfg.outer_loop.kx, "kp": cfg.outer_loop.kp,
               "ki": cfg.outer_loop.ki, "solver": cfg.solver, "fault_knowledge": cfg.fault_knowledge}
    written = MPC.config_from_mapping({**mapping, **explicit}, "written out")
    assert written != cfg  # the regime values are set, not unset
    plain = fly(scenario, tuned, polynomial_vehicle, lpv).metrics
    spec = dataclasses.replace(tuned, config=written) if dataclasses.is_dataclass(tuned) else ControllerSpec(
        tuned.name, tuned.kind, written)
    again = fly(scenario, spec, polynomial_vehicle, lpv).metrics
    assert again["max_path_deviation_ft"] == plain["max_path_deviation_ft"]
    assert again["rms_jerk_g_s"] == plain["rms_jerk_g_s"]


def test_regime_spans_and_the_rotor_stop_and_restart_along_a_flight():
    from guamtune.plotting.flight_plots import regime_spans

    t = np.arange(0.0, 41.0)
    v = np.r_[np.linspace(0.0, 200.0, 21), np.linspace(190.0, 0.0, 20)]  # 10 ft/s per second up, then down
    spans, stops, restarts = regime_spans(t, v)
    assert [s[0] for s in spans] == ["hover", "transition", "fade", "wing-borne", "fade", "transition", "hover"]
    assert spans[3][1] == 16.0  # 160 ft/s at 16 s
    assert stops == [16.0]  # at 160 ft/s ...
    assert restarts == [25.0]  # ... and again below 155: 150 ft/s at 25 s (160 at 24 s does not restart them)


def test_the_time_axes_are_shaded_by_regime_with_the_stops_marked():
    from guamtune.plotting.flight_plots import _shade_regimes
    from guamtune.plotting.style import plt

    t = np.arange(0.0, 41.0)
    speed = np.r_[np.linspace(0.0, 200.0, 21), np.linspace(190.0, 0.0, 20)]
    log = SimpleNamespace(time_s=t, velocity_ned_ft_s=np.c_[speed, np.zeros((41, 2))], wind_ned_ft_s=None)
    fig, axes = plt.subplots(2, 1)
    _shade_regimes(axes, SimpleNamespace(log=log))
    for ax in axes:
        assert len(ax.patches) == 5  # transition, fade, wing-borne, fade, transition (hover is not shaded)
        assert len(ax.lines) == 2  # the stop and the restart
    plt.close(fig)
