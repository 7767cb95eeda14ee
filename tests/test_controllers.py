"""The registry of controller kinds (each parameter declared once, the declarations the readers and bounds files
use), ``guamtune controllers``, and the QP solvers' one interface against an exact solution."""

from __future__ import annotations

import itertools
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from guamtune.control.outer_loop import OUTER_LOOP_PARAMETERS
from guamtune.control.qp import SOLVERS, QPResult
from guamtune.control.registry import CONTROLLER_KINDS
from guamtune.control.specs import shipped_controllers
from guamtune.errors import GuamtuneInputError
from guamtune.tuning.bounds import load_bounds
from guamtune.tuning.flight_evaluator import FlightEvaluator

from tuning_fakes import BOUNDS, write_bounds

GUAMTUNE = Path(sys.executable).with_name("guamtune")


def test_registry_lists_both_kinds_with_every_parameter_of_the_shipped_controller_files():
    assert set(CONTROLLER_KINDS) == {"rslqr", "mpc"}
    seen = set()
    for path in shipped_controllers().values():
        data = yaml.safe_load(path.read_text())
        (kind,) = [k for k in data if k in CONTROLLER_KINDS]
        seen.add(kind)
        declared = CONTROLLER_KINDS[kind].parameters
        body = data[kind]
        assert set(body) - {"outer_loop"} <= set(declared), (path.name, set(body) - set(declared))
        assert set(body.get("outer_loop", {})) <= set(OUTER_LOOP_PARAMETERS)
    assert seen == {"rslqr", "mpc"}
    listed = {kind: dict(entry.all_parameters()) for kind, entry in CONTROLLER_KINDS.items()}
    assert {"outer_loop.kx", "outer_loop.max_bank_rad", "integral_limit"} <= set(listed["rslqr"])
    assert {"w_phi", "k_rr", "kx", "outer_loop.kx", "solver"} <= set(listed["mpc"])


def _config_value(config, name: str):
    """The value of parameter ``name`` in a config of either kind."""
    from guamtune.control.mpc import INPUT_WEIGHT_NAMES, WEIGHT_NAMES
    from guamtune.control.regime_weights import REGIMES
    from guamtune.control.rslqr import WEIGHT_ENTRIES, RSLQRDesign

    if isinstance(config, RSLQRDesign):
        for vector, entries in WEIGHT_ENTRIES.items():
            if name in entries:
                return getattr(config, vector)[entries[name][0]]
    if name in WEIGHT_NAMES:
        return config.output_weights[WEIGHT_NAMES.index(name)]
    for regime in REGIMES:
        base = name.removesuffix(f"_{regime}")
        if base != name:
            group, names = ("output", WEIGHT_NAMES) if base in WEIGHT_NAMES else ("input", INPUT_WEIGHT_NAMES)
            return getattr(config, f"{group}_weights_{regime}")[names.index(base)]
    if name in OUTER_LOOP_PARAMETERS:
        return getattr(config.outer_loop, name)
    return getattr(config, name)


@pytest.mark.parametrize("kind", sorted(CONTROLLER_KINDS))
def test_declared_defaults_are_those_an_empty_mapping_flies(kind):
    entry = CONTROLLER_KINDS[kind]
    config = entry.config_from_mapping({}, "empty")
    for name, p in entry.parameters.items():
        assert _config_value(config, name) == p.default, name
    for name, p in OUTER_LOOP_PARAMETERS.items():
        assert getattr(config.outer_loop, name) == p.default, name


@pytest.mark.parametrize("kind", sorted(CONTROLLER_KINDS))
def test_declared_ranges_are_enforced_by_the_kinds_reader(kind):
    entry = CONTROLLER_KINDS[kind]
    checked = 0
    for name, p in entry.parameters.items():
        if p.numeric and p.upper is not None:
            bad = p.upper * 2 + 1
            message = rf"^candidate: key '{name}': must be .*got {re.escape(f'{bad:g}')}"
            with pytest.raises(GuamtuneInputError, match=message):
                entry.config_from_mapping({name: int(bad) if p.kind == "integer" else bad}, "candidate")
            checked += 1
    assert checked >= 1


#: The small search of ``tuning_fakes`` tuning the RSLQR's sample time.
RSLQR_BOUNDS = BOUNDS.replace("name: small\n", "name: small\ncontroller: rslqr\n").replace(
    "  w_u: {lower: 1.0, upper: 100.0, scale: log}\n  kx: {lower: 0.02, upper: 0.5}\n"
    "  hp: {lower: 20, upper: 80, integer: true}\nfixed: {hc: 10, solver: daqp}",
    "  sample_time_s: {lower: 0.02, upper: 0.1}\nfixed: {state_weights: [1, 1, 1, 2, 1, 1, 1, 1]}")


def test_a_bounds_file_tunes_the_kind_it_names_and_the_evaluator_reads_that_kind(tmp_path):
    assert "controller: rslqr" in RSLQR_BOUNDS and "sample_time_s" in RSLQR_BOUNDS
    bounds = load_bounds(write_bounds(tmp_path, RSLQR_BOUNDS))
    assert bounds.controller == "rslqr" and [v.name for v in bounds.variables] == ["sample_time_s"]
    assert load_bounds(write_bounds(tmp_path)).controller == "mpc"  # the default
    # a candidate is checked as a controller file of the evaluator's kind (no scenario: nothing flies)
    assert FlightEvaluator((), "rslqr")({"sample_time_s": 0.05}, [])["status"] == "ok"
    out = FlightEvaluator((), "rslqr")({"sample_time_s": 0.05, "k_a": 1.0}, [])
    assert out["status"] == "error" and "key 'k_a': unknown key" in out["error"]
    assert FlightEvaluator((), "mpc")({"k_a": 1.0}, [])["status"] == "ok"


def test_rslqr_scalar_weights_set_entries_of_its_weight_vectors_and_its_gains_are_at_the_top_too():
    entry = CONTROLLER_KINDS["rslqr"]
    d = entry.config_from_mapping({"w_theta": 2.0, "wi_vz": 3.0, "r_lift": 0.5, "r_surfaces": 4.0, "kx": 0.3,
                                   "ki": 0.05}, "candidate")
    assert d.state_weights == (1.0, 1.0, 1.0, 2.0, 1.0, 1.0, 1.0, 1.0)
    assert d.integral_weights == (1.0, 3.0, 1.0, 1.0)
    assert d.input_weights == (0.5,) * 8 + (1.0,) + (4.0,) * 4
    assert (d.outer_loop.kx, d.outer_loop.kp, d.outer_loop.ki) == (0.3, 0.1, 0.05)
    assert d == entry.config_from_mapping({"state_weights": [1, 1, 1, 2, 1, 1, 1, 1], "integral_weights": [1, 3, 1, 1],
                                           "input_weights": [0.5] * 8 + [1.0] + [4.0] * 4,
                                           "outer_loop": {"kx": 0.3, "ki": 0.05}}, "file")
    for mapping, message in (({"state_weights": [1] * 8, "w_theta": 2.0},
                              "key 'w_theta': sets entries of 'state_weights', which is given too"),
                             ({"kx": 0.3, "outer_loop": {"kx": 0.2}}, "key 'kx': is also given under 'outer_loop'"),
                             ({"r_pusher": 0.0}, "key 'r_pusher': must be")):
        with pytest.raises(GuamtuneInputError, match=re.escape(message)):
            entry.config_from_mapping(mapping, "candidate")



def test_a_search_of_another_kind_writes_controllers_of_that_kind(tmp_path):
    from guamtune.control.specs import load_controller
    from guamtune.tuning import RunOptions, optimize
    from guamtune.tuning.rundir import RunSpec
    from tuning_fakes import AnalyticEvaluator

    bounds = load_bounds(write_bounds(tmp_path, RSLQR_BOUNDS))
    optimize(bounds, AnalyticEvaluator.for_bounds(bounds), RunOptions(tmp_path / "run"))
    knee = load_controller(tmp_path / "run" / "controllers" / "knee.yaml")
    assert knee.kind == "rslqr" and knee.config.state_weights == (1.0, 1.0, 1.0, 2.0, 1.0, 1.0, 1.0, 1.0)
    assert 0.02 <= knee.config.sample_time_s <= 0.1
    assert RunSpec.load(tmp_path / "run").controller == "rslqr"
    assert bounds.fingerprint()["controller"] == "rslqr" and "controller" not in load_bounds(
        write_bounds(tmp_path)).fingerprint()  # an MPC search's fingerprint is that of searches before kinds


def test_controllers_command_lists_parameters_with_their_units():
    env = {**os.environ, "COLUMNS": "250"}
    res = subprocess.run([str(GUAMTUNE), "controllers"], capture_output=True, text=True, env=env, timeout=120)
    assert res.returncode == 0, res.stderr
    out = res.stdout
    for fragment in ("rslqr:", "mpc:", "sample_time_s", "outer_loop.max_bank_rad", "daqp | osqp", "1/s^2",
                     "[ft, ft, ft, rad]", "[rad/s x 9, rad x 4]"):  # markup-like text printed as is
        assert fragment in out, fragment
    bad = subprocess.run([str(GUAMTUNE), "controllers", "lqg"], capture_output=True, text=True, env=env, timeout=120)
    assert bad.returncode == 2 and "no controller kind 'lqg'" in bad.stderr and "Traceback" not in bad.stderr


# ------------------------------------------------------------------------------------------------ QP solvers


def _exact_qp(H, q, A, lo, hi):
    """The minimiser of ``0.5 x'Hx + q'x`` s.t. ``lo <= Ax <= hi`` by enumerating the active sets (small m only):
    the feasible stationary point of least cost over every choice of rows held at a bound."""
    n, m = H.shape[0], A.shape[0]
    best, best_cost = None, math.inf
    for sides in itertools.product((None, "lo", "hi"), repeat=m):
        rows = [i for i in range(m) if sides[i] is not None]
        b = np.array([lo[i] if sides[i] == "lo" else hi[i] for i in rows])
        kkt = np.block([[H, A[rows].T], [A[rows], np.zeros((len(rows), len(rows)))]])
        try:
            x = np.linalg.solve(kkt, np.r_[-q, b])[:n]
        except np.linalg.LinAlgError:
            continue
        if np.all(A @ x >= lo - 1e-10) and np.all(A @ x <= hi + 1e-10):
            cost = 0.5 * x @ H @ x + q @ x
            if cost < best_cost:
                best, best_cost = x, cost
    return best


@pytest.mark.parametrize("kind", sorted(SOLVERS))
def test_qp_solvers_give_the_exact_solution_of_a_small_constrained_qp(kind):
    rng = np.random.default_rng(5)
    n = 4
    L = rng.normal(size=(n, n))
    H = L @ L.T + n * np.eye(n)
    q = rng.normal(size=n) * 5.0
    A = np.vstack([np.eye(n), rng.normal(size=(2, n))])
    lo, hi = np.r_[np.full(n, -0.4), -1.0, -1.0], np.r_[np.full(n, 0.4), 0.3, 1.0]
    exact = _exact_qp(H, q, A, lo, hi)
    unconstrained = -np.linalg.solve(H, q)
    assert np.any((A @ unconstrained < lo) | (A @ unconstrained > hi))  # the constraints matter
    solver = SOLVERS[kind](n, A != 0, 10000, 1e-9)
    solver.update_matrices(H, A)
    res = solver.solve(q, lo, hi, None)
    assert isinstance(res, QPResult) and res.solved and res.iterations >= 1
    np.testing.assert_allclose(res.x, exact, atol=1e-5)
