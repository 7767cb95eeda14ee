"""Which vehicle a command flies: a GUAM data directory given and invalid is an error (exit 2), never a fallback;
``aero: auto`` flies the buildup model only when no directory is given at all.  The real CLI, as a user runs it."""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import pytest

from guamtune.errors import GuamDataError
from guamtune.io.guam_data import ENV_VAR, POLYNOMIAL_FILE, VEHICLE_FILE
from guamtune.scenario import load_scenario
from guamtune.tuning import load_bounds
from guamtune.tuning.flight_evaluator import make_evaluator
from tuning_fakes import HOVER, write_bounds

GUAMTUNE = Path(sys.executable).with_name("guamtune")
AUTO_NOTE = "Aero model 'auto' flies the buildup model only when no GUAM data directory is given"

#: ``guamtune`` with the real ``make_evaluator`` and ``FlightEvaluator`` (vehicle choice, fingerprint), whose
#: flights are replaced by tuning_fakes' analytic metrics: a search in a second.
CLI_WITH_ANALYTIC_FLIGHTS = f"""
import sys
sys.path.insert(0, {str(Path(__file__).parent)!r})
from tuning_fakes import AnalyticEvaluator
from guamtune.tuning.flight_evaluator import FlightEvaluator

fake = AnalyticEvaluator([("w_u", 1.0, 100.0, "log"), ("kx", 0.02, 0.5, "linear"), ("hp", 20, 80, "linear")])
FlightEvaluator.prepare = lambda self: {{name: aero for name, _, aero, _ in self.scenarios}}
FlightEvaluator.__call__ = lambda self, params, names: {{**fake(params, names), "aero": self.scenarios[0][2]}}
sys.argv = ["guamtune"] + sys.argv[1:]
from guamtune.cli.main import main
main()
"""


def run_cli(*args: str, env_data: str | None = None, script: str | None = None) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != ENV_VAR}
    env["COLUMNS"] = "250"
    if env_data is not None:
        env[ENV_VAR] = env_data
    command = [sys.executable, "-c", script] if script else [str(GUAMTUNE)]
    return subprocess.run([*command, *args], capture_output=True, text=True, env=env, timeout=120)


def _bad_directories(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    """Directories that are not GUAM databases, and what the error says about each."""
    (tmp_path / "empty").mkdir()
    (tmp_path / "a_file").write_text("not a directory\n")
    (tmp_path / "garbage").mkdir()
    (tmp_path / "garbage" / POLYNOMIAL_FILE).write_text("{ garbage\n")
    (tmp_path / "garbage" / VEHICLE_FILE).write_text("{}\n")
    (tmp_path / "no_polynomial").mkdir()
    (tmp_path / "no_polynomial" / VEHICLE_FILE).write_text("{}\n")
    return {
        "nonexistent": (tmp_path / "nonexistent", f"{tmp_path / 'nonexistent'}: GUAM database directory not found"),
        "empty": (tmp_path / "empty", f"{tmp_path / 'empty' / POLYNOMIAL_FILE}: file not found"),
        "a_file": (tmp_path / "a_file", f"{tmp_path / 'a_file'}: GUAM database is not a directory"),
        "garbage": (tmp_path / "garbage", f"{tmp_path / 'garbage' / POLYNOMIAL_FILE}: not valid JSON (line 1"),
        "no_polynomial": (tmp_path / "no_polynomial", f"{tmp_path / 'no_polynomial' / POLYNOMIAL_FILE}: file not found"),
    }


def _assert_refused(res: subprocess.CompletedProcess[str], expected: str) -> None:
    assert res.returncode == 2, (res.stdout, res.stderr)
    assert "Traceback" not in res.stderr
    assert expected in res.stderr and AUTO_NOTE in res.stderr


@pytest.mark.parametrize("case", ["nonexistent", "empty", "a_file", "garbage", "no_polynomial"])
def test_trim_refuses_a_bad_directory_given_by_option(tmp_path, case):
    where, expected = _bad_directories(tmp_path)[case]
    _assert_refused(run_cli("trim", "--u", "60", "--guam-data", str(where)), expected)  # --aero defaults to auto


@pytest.mark.parametrize("case", ["a_file", "garbage"])
def test_trim_refuses_a_bad_directory_given_by_the_environment(tmp_path, case):
    where, expected = _bad_directories(tmp_path)[case]
    res = run_cli("trim", "--u", "60", "--aero", "auto", env_data=str(where))
    _assert_refused(res, expected)
    assert f"(The directory comes from ${ENV_VAR}.)" in res.stderr


def test_lpv_build_refuses_a_bad_directory(tmp_path):
    where, expected = _bad_directories(tmp_path)["empty"]
    _assert_refused(run_cli("lpv", "build", "--guam-data", str(where)), expected)


def test_evaluate_refuses_a_bad_directory_from_the_scenario(tmp_path):
    where, expected = _bad_directories(tmp_path)["garbage"]
    scenario = tmp_path / "hover.yaml"
    scenario.write_text(HOVER.read_text().replace("  aero: auto ", f"  guam_data: {where}\n  aero: auto "))
    assert load_scenario(scenario).vehicle.guam_data == where
    res = run_cli("evaluate", "rslqr", "--scenario", str(scenario), "--out", str(tmp_path / "out"))
    _assert_refused(res, expected)
    assert not (tmp_path / "out").exists()
    res = run_cli("evaluate", "rslqr", "--scenario", str(HOVER), "--out", str(tmp_path / "out"), "--aero", "auto",
                  env_data=str(tmp_path / "empty"))
    _assert_refused(res, f"{tmp_path / 'empty' / POLYNOMIAL_FILE}: file not found")


def test_without_any_directory_auto_flies_buildup():
    res = run_cli("trim", "--u", "60")
    assert res.returncode == 0, res.stderr
    assert "vehicle: aero model 'buildup'" in res.stderr and "(buildup)" in res.stdout


def test_optimize_takes_the_vehicle_options():
    res = run_cli("optimize", "--help")
    assert res.returncode == 0, res.stderr
    assert "--guam-data" in res.stdout and "--aero" in res.stdout


def test_optimize_refuses_a_bad_directory_before_creating_the_run(tmp_path):
    bounds = write_bounds(tmp_path)
    where, expected = _bad_directories(tmp_path)["garbage"]
    out = tmp_path / "run"
    _assert_refused(run_cli("optimize", "--bounds", str(bounds), "--out", str(out), "--guam-data", str(where)), expected)
    assert not out.exists()
    _assert_refused(run_cli("optimize", "--bounds", str(bounds), "--out", str(out), env_data=str(where)), expected)
    assert not out.exists()


def test_the_evaluator_carries_the_vehicle_to_its_workers(tmp_path, guam_data_dir, monkeypatch):
    """Decided in the main process, with the documented precedence, and carried in the pickled evaluator."""
    bounds = load_bounds(write_bounds(tmp_path))
    scenarios = tuple(load_scenario(s.path) for s in bounds.scenarios)
    bad = _bad_directories(tmp_path)

    def vehicles(**kw):
        evaluator = make_evaluator(bounds, scenarios, **kw)
        assert pickle.loads(pickle.dumps(evaluator)) == evaluator
        return evaluator.fingerprint()["vehicles"]["hover_to_60"]

    monkeypatch.delenv(ENV_VAR, raising=False)
    assert vehicles() == {"aero": "buildup", "guam_data": None}
    assert vehicles(aero="buildup", guam_data=guam_data_dir) == {"aero": "buildup", "guam_data": None}
    polynomial = {"aero": "polynomial", "guam_data": str(guam_data_dir.absolute())}
    assert vehicles(guam_data=guam_data_dir) == polynomial
    monkeypatch.setenv(ENV_VAR, str(guam_data_dir))
    assert vehicles() == polynomial  # read here: a worker's environment plays no part
    assert vehicles(aero="buildup") == {"aero": "buildup", "guam_data": None}
    monkeypatch.setenv(ENV_VAR, str(bad["garbage"][0]))
    assert vehicles(guam_data=guam_data_dir) == polynomial  # the option before the environment
    with pytest.raises(GuamDataError, match="comes from"):
        vehicles()
    (tmp_path / "link").symlink_to(guam_data_dir)
    scenario = tmp_path / "hover.yaml"
    scenario.write_text(HOVER.read_text().replace("  aero: auto ", "  guam_data: link\n  aero: auto "))
    scenarios = (load_scenario(scenario),)
    assert vehicles() == {"aero": "polynomial", "guam_data": str(tmp_path / "link")}  # the scenario before it
    with pytest.raises(GuamDataError, match="not valid JSON"):
        vehicles(guam_data=bad["garbage"][0])  # and the option before the scenario


def test_resume_refuses_another_vehicle(tmp_path, guam_data_dir):
    bounds, out = write_bounds(tmp_path), tmp_path / "run"

    def optimize(*args, env_data=None):
        return run_cli("optimize", "--bounds", str(bounds), "--out", str(out), "--generations", "1", *args,
                       env_data=env_data, script=CLI_WITH_ANALYTIC_FLIGHTS)

    res = optimize("--aero", "buildup")
    assert res.returncode == 0, res.stderr
    assert "vehicle: aero model buildup on hover_to_60" in res.stderr
    buildup = {"hover_to_60": {"aero": "buildup", "guam_data": None}}
    assert json.loads((out / "run.json").read_text())["fingerprint"]["vehicles"] == buildup
    assert json.loads((out / "summary.json").read_text())["vehicles"] == buildup
    res = optimize("--resume", "--guam-data", str(guam_data_dir))  # the scenario's auto: now polynomial
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "cannot resume: the search's vehicles differ" in res.stderr
    res = optimize("--resume", env_data=str(guam_data_dir))
    assert res.returncode == 2 and "the search's vehicles differ" in res.stderr
    res = optimize("--resume", "--aero", "buildup", env_data=str(guam_data_dir))
    assert res.returncode == 0, res.stderr
    assert "0 evaluated, 8 from the history" in res.stdout
