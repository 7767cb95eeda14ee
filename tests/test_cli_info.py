"""``guamtune info`` and ``guamtune guam check`` as a user runs them: exit codes, messages, no tracebacks."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from guamtune import __version__
from guamtune.io.guam_data import ENV_VAR, VEHICLE_FILE

GUAMTUNE = Path(sys.executable).with_name("guamtune")


def run_cli(*args: str, env_data: str | None = None) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != ENV_VAR}
    env["COLUMNS"] = "250"  # keep rich from wrapping the lines the tests look for
    if env_data is not None:
        env[ENV_VAR] = env_data
    return subprocess.run([str(GUAMTUNE), *args], capture_output=True, text=True, env=env, timeout=120)


def test_help_lists_the_commands():
    res = run_cli("--help")
    assert res.returncode == 0
    assert "info" in res.stdout and "guam" in res.stdout
    res = run_cli("guam", "--help")
    assert res.returncode == 0
    assert "import" in res.stdout and "check" in res.stdout


def test_info_without_data_says_so():
    res = run_cli("info")
    assert res.returncode == 0, res.stderr
    assert f"guamtune {__version__}" in res.stdout
    assert "NASA GUAM data: not found" in res.stdout
    assert "polynomial" in res.stdout and "needs NASA GUAM data" in res.stdout
    assert "-> buildup (no GUAM data given)" in res.stdout
    for pkg in ("numpy", "numba", "scipy", "osqp", "pymoo"):
        assert pkg in res.stdout


def test_info_with_bad_guam_data_exits_0_and_says_it_is_invalid(tmp_path):
    res = run_cli("info", "--guam-data", str(tmp_path / "BAD"))
    assert res.returncode == 0, res.stderr
    assert f"the directory given is invalid: {tmp_path / 'BAD'} (from --guam-data)" in res.stdout
    assert f"{tmp_path / 'BAD'}: GUAM database directory not found" in res.stdout
    assert "-> error (the GUAM data directory given is invalid)" in res.stdout  # not "-> buildup"
    assert "Traceback" not in res.stderr
    (tmp_path / "empty").mkdir()
    res = run_cli("info", env_data=str(tmp_path / "empty"))
    assert res.returncode == 0, res.stderr
    assert f"the directory given is invalid: {tmp_path / 'empty'} (from ${ENV_VAR})" in res.stdout
    assert f"{tmp_path / 'empty' / 'polynomial_v2p1.json'}: file not found" in res.stdout


def test_info_finds_the_real_data(guam_data_dir):
    res = run_cli("info", "--guam-data", str(guam_data_dir))
    assert res.returncode == 0, res.stderr
    assert f"found at {guam_data_dir} (from --guam-data)" in res.stdout
    assert "usable (NASA data found)" in res.stdout
    res = run_cli("info", env_data=str(guam_data_dir))
    assert f"found at {guam_data_dir} (from ${ENV_VAR})" in res.stdout


def test_check_real_data(guam_data_dir):
    res = run_cli("guam", "check", str(guam_data_dir))
    assert res.returncode == 0, res.stderr
    assert "valid GUAM database" in res.stdout
    assert "14 (" in res.stdout  # 14 response-surface models
    res = run_cli("guam", "check", env_data=str(guam_data_dir))
    assert res.returncode == 0 and "valid GUAM database" in res.stdout


@pytest.mark.parametrize("case", ["missing_dir", "bad_json", "no_dir_given"])
def test_check_bad_data_exits_2_without_traceback(tmp_path, case):
    if case == "missing_dir":
        res = run_cli("guam", "check", str(tmp_path / "BAD"))
        expected = f"error: {tmp_path / 'BAD'}: GUAM database directory not found"
    elif case == "bad_json":
        (tmp_path / "db").mkdir()
        (tmp_path / "db" / "polynomial_v2p1.json").write_text("{}")
        (tmp_path / "db" / VEHICLE_FILE).write_text('{\n "format": \n}')
        res = run_cli("guam", "check", str(tmp_path / "db"))
        expected = f"{tmp_path / 'db' / VEHICLE_FILE}: not valid JSON (line 3"
    else:
        res = run_cli("guam", "check")
        expected = "no GUAM database given"
    assert res.returncode == 2
    assert "Traceback" not in res.stderr
    assert expected in res.stderr
