"""What the terminal says: units and bracketed names survive rich's markup in help texts, tables and messages."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import click
import typer
from typer.testing import CliRunner

from guamtune.cli.main import app

GUAMTUNE = Path(sys.executable).with_name("guamtune")


def _commands(group: click.Group, path: tuple[str, ...] = ()):
    """Every command of the CLI with its path of names."""
    for name, cmd in group.commands.items():
        if isinstance(cmd, click.Group):
            yield from _commands(cmd, path + (name,))
        else:
            yield path + (name,), cmd


def _help(*args: str) -> str:
    res = CliRunner().invoke(app, [*args, "--help"], env={"COLUMNS": "250"})
    assert res.exit_code == 0, res.output
    return res.output


def test_trim_help_shows_the_units():
    text = _help("trim")
    for unit in ("speed [ft/s]", "Heading rate [deg/s]", "Altitude [ft]"):
        assert unit in text, text


def test_every_bracket_of_every_help_text_is_shown():
    """Each ``[...]`` written in a command's docstring or an option's help (escaped for rich) is in its --help."""
    found = 0
    for path, cmd in _commands(typer.main.get_command(app)):
        written = " ".join([cmd.help or ""] + [getattr(p, "help", None) or "" for p in cmd.params])
        tokens = re.findall(r"\[[^\]\s]*\]", written.replace("\\[", "["))
        found += len(tokens)
        shown = _help(*path)
        for token in tokens:
            assert token in shown, (path, token)
    assert found >= 4  # trim's units at least


def test_evaluate_table_shows_units_and_bracketed_names(capsys):
    from guamtune.cli.evaluate_cmd import _print_table

    metrics = {"max_path_deviation_ft": 1.234, "rms_velocity_error_ft_s": 0.5, "command_saturation_time_fraction": 0.45,
               "most_saturated_command": "N7", "stop_reason": "abort: roll beyond [60 deg]"}
    _print_table({"hover [n7 50%]": {"mpc[b]": metrics}}, [SimpleNamespace(name="mpc[b]")])
    out = capsys.readouterr().out
    for text in ("max path deviation (ft)", "RMS velocity error (ft/s)", "time with a command at its limit (fraction)",
                 "hover [n7 50%]", "mpc[b]", "1.23", "0.450", "N7", "abort: roll beyond [60 deg]"):
        assert text in out, (text, out)


def test_trim_reports_the_turn_rate_in_the_units_it_was_given():
    env = {**os.environ, "COLUMNS": "250"}
    res = subprocess.run([str(GUAMTUNE), "trim", "--u", "60", "--turn-rate", "30", "--aero", "buildup"],
                         capture_output=True, text=True, env=env, timeout=120)
    assert res.returncode == 2, res.stderr
    assert "--turn-rate 30 deg/s" in res.stderr and "28.6 deg/s" in res.stderr
    assert "rad/s" not in res.stderr and "Traceback" not in res.stderr


def test_progress_bars_show_bracketed_names(capsys):
    from guamtune.cli.common import progress_bar

    with progress_bar("flights") as bar:
        task = bar.add_task("hover [n7 50%] / mpc[b]", total=2, note="t = 3 [s]")
        bar.update(task, completed=2)
    err = capsys.readouterr().err
    assert "hover [n7 50%] / mpc[b]" in err and "t = 3 [s]" in err


def test_evaluate_refuses_two_scenarios_of_one_name(tmp_path):
    """Results, histories and figures are filed by scenario name: a second one of the same name would overwrite."""
    hover = Path(__file__).resolve().parents[1] / "configs" / "scenarios" / "hover_to_60.yaml"
    faulted = tmp_path / "hover_n7.yaml"
    faulted.write_text(hover.read_text().replace("faults: []", "faults: [{effector: N7, kind: scale, factor: 0.5}]"))
    for second in (faulted, hover):
        res = subprocess.run([str(GUAMTUNE), "evaluate", "rslqr", "--scenario", str(hover), "--scenario", str(second),
                              "--out", str(tmp_path / "out")], capture_output=True, text=True, timeout=120)
        assert res.returncode == 2, res.stderr
        assert f"{second}: key 'name': scenario name 'hover_to_60'" in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "out").exists()
