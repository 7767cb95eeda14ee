"""One strict validator per file kind, as the user meets it: every bad controller file, bounds file and output
path is exit code 2 and one line naming the file (and the key and line), before anything flies or is written."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import pytest

from guamtune.cli.main import main
from guamtune.errors import GuamtuneInputError
from tuning_fakes import BOUNDS, HOVER, write_bounds


def guamtune(monkeypatch, capsys, *args: object) -> tuple[int, str]:
    """Run the ``guamtune`` console script in this process: its exit code and its output (stdout + stderr).

    An exception other than bad input escapes (a traceback) and fails the test."""
    monkeypatch.setattr(sys, "argv", ["guamtune", *map(str, args)])
    with pytest.raises(SystemExit) as stop:
        main()
    out = capsys.readouterr()
    return stop.value.code, out.out + out.err


def one_error_line(text: str) -> str:
    lines = text.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), text
    assert "Traceback" not in text
    return lines[0]


# ------------------------------------------------------------------------------------------------ controller files

#: (case, file content or None for a directory, what the message says)
BAD_CONTROLLERS = [
    ("nan", b"mpc:\n  hp: 40\n  kx: .nan\n", "key 'mpc.kx': must be a finite number, got nan (line 3)"),
    ("inf", b"mpc:\n  w_r: .inf\n", "key 'mpc.w_r': must be a finite number, got inf (line 2)"),
    ("negative weight", b"mpc:\n  w_u: -1\n", "key 'mpc.w_u': must be at least 0, got -1 (line 2)"),
    ("unknown key", b"name: x\nmpc:\n  w_uu: 1.0\n", "key 'mpc.w_uu': unknown key"),
    ("unknown top key", b"mpc: {}\ncolour: red\n", "key 'colour': unknown key"),
    ("not whole", b"mpc:\n  hp: 40.5\n", "key 'mpc.hp': must be a whole number"),
    ("wrong type", b"mpc:\n  solver: 3\n", "key 'mpc.solver': must be one of daqp, osqp"),
    ("scale not positive", b"mpc:\n  output_scale: [1, 1, 1, 0, 1, 1, 1, 1]\n",
     "key 'mpc.output_scale[3]': must be above 0, got 0 (line 2)"),
    ("hc above hp", b"mpc:\n  hp: 20\n  hc: 30\n", "key 'mpc.hc': the control horizon must not exceed"),
    ("gain twice", b"mpc:\n  kx: 0.2\n  outer_loop: {kx: 0.3}\n", "key 'mpc.kx': is also given under 'outer_loop'"),
    ("rslqr outer loop nan", b"rslqr:\n  outer_loop:\n    kp: .nan\n",
     "key 'rslqr.outer_loop.kp': must be a finite number, got nan (line 3)"),
    ("rslqr zero input weight", b"rslqr:\n  input_weights: [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0]\n",
     "key 'rslqr.input_weights[12]': must be above 0"),
    ("binary", bytes(range(255, 0, -1)), "not a text controller file"),
    ("NUL bytes", b"mpc:\x00\x01\x02\n", "YAML error"),
    ("directory", None, "is a directory, not a controller file"),
    ("empty", b"", "a controller file must be a mapping of keys, got nothing"),
    ("no kind", b"name: x\n", "exactly one of the keys 'rslqr' or 'mpc'"),
]


def _controller_file(folder: Path, content: bytes | None) -> Path:
    path = folder / "controller.yaml"
    if content is None:
        path.mkdir()
    else:
        path.write_bytes(content)
    return path


@pytest.mark.parametrize("case, content, expected", BAD_CONTROLLERS, ids=[c[0] for c in BAD_CONTROLLERS])
def test_bad_controller_file_same_message_from_evaluate_and_initial(tmp_path, monkeypatch, capsys, case, content,
                                                                   expected):
    path = _controller_file(tmp_path, content)
    out = tmp_path / "results"
    code, text = guamtune(monkeypatch, capsys, "evaluate", path, "--scenario", HOVER, "--out", out, "--no-figures")
    line = one_error_line(text)
    assert code == 2 and line.startswith(f"error: {path}: ") and expected in line
    assert not out.exists()
    bounds = write_bounds(tmp_path)
    code, text = guamtune(monkeypatch, capsys, "optimize", "--bounds", bounds, "--out", tmp_path / "search",
                          "--initial", path)
    assert code == 2 and one_error_line(text) == line  # one validator: the same message
    assert not (tmp_path / "search").exists()


def test_candidate_parameters_are_checked_as_strictly():
    from guamtune.control.registry import CONTROLLER_KINDS

    mpc_config_from_mapping = CONTROLLER_KINDS["mpc"].config_from_mapping
    with pytest.raises(GuamtuneInputError, match=r"^candidate parameters: key 'kx': must be a finite number, got nan"):
        mpc_config_from_mapping({"kx": float("nan")}, "candidate parameters")
    with pytest.raises(GuamtuneInputError, match=r"key 'w_uu': unknown key"):
        mpc_config_from_mapping({"w_uu": 1.0}, "candidate parameters")
    assert mpc_config_from_mapping({"w_u": 3, "hp": 30, "kx": 0.5}, "c").outer_loop.kx == 0.5


# ------------------------------------------------------------------------------------------------ bounds files


def _line_of(text: str, fragment: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if fragment in line)


def _replace(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new, 1)


ONE_OBJECTIVE = _replace(BOUNDS, "  - {name: effort, metric: control_effort_rms, scenario: hover_to_60, reference: 1.0}\n", "")

#: (case, bounds text, the key named, the text of the line it is on, what the message says)
BAD_BOUNDS = [
    ("unknown variable", _replace(BOUNDS, "  w_u: {", "  w_uu: {"), "variables.w_uu", "  w_uu: {",
     "the MPC has no parameter 'w_uu'"),
    ("unknown fixed", _replace(BOUNDS, "hc: 10,", "hc: 10, k_zz: 1.0,"), "fixed.k_zz", "fixed:",
     "the MPC has no parameter 'k_zz'"),
    ("one objective", ONE_OBJECTIVE, "objectives", "objectives:", "must list at least two objectives"),
    ("negative weight bound", _replace(BOUNDS, "{lower: 0.02, upper: 0.5}", "{lower: -0.5, upper: 0.5}"),
     "variables.kx.lower", "  kx: {", "must be at least 0, got -0.5"),
    ("bound above the range", _replace(BOUNDS, "{lower: 20, upper: 80,", "{lower: 20, upper: 800,"),
     "variables.hp.upper", "  hp: {", "must be between 1 and 400, got 800"),
    ("log scale from zero", _replace(BOUNDS, "lower: 1.0, upper: 100.0, scale: log", "lower: 0.0, upper: 1.0, scale: log"),
     "variables.w_u.lower", "  w_u: {", "must be above 0 on a log scale"),
    ("whole-number parameter searched as real", _replace(BOUNDS, ", integer: true}", "}"), "variables.hp",
     "  hp: {", "is a whole number: the variable needs 'integer: true'"),
    ("text parameter searched", _replace(BOUNDS, "  kx: {", "  solver: {lower: 0, upper: 1}\n  kx: {"),
     "variables.solver", "  solver: {", "cannot be searched"),
    ("fixed value out of range", _replace(BOUNDS, "hc: 10,", "hc: 500,"), "fixed.hc", "fixed:",
     "must be between 1 and 100, got 500"),
    ("fixed value nan", _replace(BOUNDS, "hc: 10,", "hc: 10, kp: .nan,"), "fixed.kp", "fixed:",
     "must be a finite number"),
    ("parameter of another kind", _replace(BOUNDS, "name: small\n", "name: small\ncontroller: rslqr\n"),
     "variables.hp", "  hp: {", "the RSLQR has no parameter 'hp' (parameters: sample_time_s, integral_weights"),
    ("unknown controller kind", _replace(BOUNDS, "name: small\n", "name: small\ncontroller: lqg\n"), "controller",
     "controller: lqg", "must be one of rslqr, mpc, got 'lqg'"),
]


@pytest.mark.parametrize("case, text, key, on_line, expected", BAD_BOUNDS, ids=[c[0] for c in BAD_BOUNDS])
def test_bad_bounds_rejected_at_load_before_the_run_directory(tmp_path, monkeypatch, capsys, case, text, key,
                                                               on_line, expected):
    path = write_bounds(tmp_path, text, "bad.yaml")
    out = tmp_path / "search"
    code, output = guamtune(monkeypatch, capsys, "optimize", "--bounds", path, "--out", out)
    line = one_error_line(output)
    assert code == 2 and line.startswith(f"error: {path}: key '{key}': ") and expected in line
    assert line.endswith(f"(line {_line_of(text, on_line)}).")
    assert not out.exists()


# ------------------------------------------------------------------------------------------------ output paths


@pytest.fixture
def a_file(tmp_path) -> Path:
    path = tmp_path / "somefile"
    path.write_text("not a directory\n")
    return path


def _path_cases(a_file: Path, bounds: Path) -> list[tuple[str, ...]]:
    evaluate = ("evaluate", "mpc", "--scenario", str(HOVER), "--no-figures")
    return [
        ("optimize", "--bounds", str(bounds), "--out", str(a_file)),
        ("optimize", "--bounds", str(bounds), "--out", str(a_file / "out")),
        (*evaluate, "--out", str(a_file)),
        (*evaluate, "--out", str(a_file / "out")),
        ("guam", "import", str(a_file.parent), "--out", str(a_file)),
        ("guam", "import", str(a_file.parent), "--out", str(a_file / "db")),
        ("lpv", "build", "--rebuild", "--aero", "buildup", "--out", str(a_file / "lpv.npz")),
        ("lpv", "build", "--rebuild", "--aero", "buildup", "--out", str(a_file.parent)),
        ("lpv", "build", "--rebuild", "--aero", "buildup", "--figures", str(a_file)),
        ("lpv", "build", "--rebuild", "--aero", "buildup", "--figures", str(a_file / "figures")),
    ]


def test_unwritable_output_paths_exit_2_at_once(tmp_path, a_file, monkeypatch, capsys):
    for args in _path_cases(a_file, write_bounds(tmp_path)):
        start = time.perf_counter()
        code, output = guamtune(monkeypatch, capsys, *args)
        line = one_error_line(output)
        assert code == 2 and line.startswith(f"error: {args[-2]} {args[-1]}: "), args
        assert "not a directory" in line or "is a directory" in line, line
        assert time.perf_counter() - start < 3.0, args  # checked first: nothing was built or flown
    assert sorted(p.name for p in tmp_path.iterdir()) == ["small.yaml", "somefile"]


def test_plot_pareto_out_is_checked_before_plotting(tmp_path, a_file, monkeypatch, capsys):
    from guamtune.tuning import RunOptions, load_bounds, optimize
    from tuning_fakes import AnalyticEvaluator

    bounds = load_bounds(write_bounds(tmp_path))
    optimize(bounds, AnalyticEvaluator.for_bounds(bounds), RunOptions(tmp_path / "run"))
    code, output = guamtune(monkeypatch, capsys, "plot-pareto", tmp_path / "run", "--objectives", "tracking,effort",
                            "--out", a_file / "front.png")
    assert code == 2 and f"--out {a_file / 'front.png'}: cannot be written: {a_file} is not a directory" in \
        one_error_line(output)


def test_write_probe_reports_a_refused_write_and_creates_nothing(tmp_path, monkeypatch, capsys):
    import tempfile

    from guamtune.cli.common import check_writable

    check_writable(tmp_path / "new" / "deeper", "--out", directory=True)
    check_writable(tmp_path / "new" / "model.npz", "--out", directory=False)
    assert list(tmp_path.iterdir()) == []  # probed, not created

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)  # what a read-only folder does for a user that is not root
    out = tmp_path / "results"
    code, output = guamtune(monkeypatch, capsys, "evaluate", "mpc", "--scenario", HOVER, "--out", out)
    assert code == 2 and one_error_line(output) == f"error: --out {out}: cannot be written (Permission denied)."
