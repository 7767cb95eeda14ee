"""Units, g and the vehicle's envelope are defined once (guamtune.units, guamtune.vehicle.envelope)."""

from __future__ import annotations

import re
import tokenize
from pathlib import Path

import pytest

import guamtune

PACKAGE = Path(guamtune.__file__).parent
#: The polynomial model's kernels keep GUAM's literal arithmetic: its input conversions (``rotors * 60 / (2 pi)``,
#: ``surfaces * 180 / pi``, bit for bit as the golden tests check them) and its branch edges (550 RPM and others).
POLYNOMIAL_KERNELS = "vehicle/polynomial/kernels.py"
#: Each number (in code, not in text) and the only modules that may write it.
OWNERS = {
    9.80665: {"units.py"},  # standard gravity
    0.3048: {"units.py"},  # the foot
    1.68780985710119: {"units.py"},  # the knot
    32.17404855643044: set(),  # g in ft/s^2, only ever derived
    1600.0: {"vehicle/envelope.py"},  # lift rotors' top speed, RPM
    550.0: {"vehicle/envelope.py", POLYNOMIAL_KERNELS},  # the rotor floor, RPM
    160.0: {"vehicle/regime.py"},  # the rotor stop (the fade band's end), ft/s
    # the pusher's 2000 RPM; the others are a turn radius (ft), a body-rate abort (deg/s), a plot's sample count,
    # the Dryden turbulence table's boundary of medium/high altitude (ft)
    2000.0: {"vehicle/envelope.py", "scenario/designs.py", "scenario/scenario.py", "plotting/flight_plots.py",
             "simulation/weather.py"},
}
#: ``pi / 30``, ``2 pi / 60``, ``60 / (2 pi)``, ``pi / 180``, ``180 / pi``: unit conversions written out.
CONVERSION = re.compile(r"pi\s*/\s*(30|60|180)(\.0)?\b"
                        r"|\b(30|60|180)(\.0)?\s*/\s*\(?\s*(2(\.0)?\s*\*\s*)?(math|np)\s*\.\s*pi")


def _code_tokens(path: Path) -> list[tokenize.TokenInfo]:
    with open(path, "rb") as f:
        return [t for t in tokenize.tokenize(f.readline) if t.type not in (tokenize.COMMENT, tokenize.STRING)]


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:  # hexadecimal, complex
        return None


def _modules() -> list[tuple[str, Path]]:
    return [(p.relative_to(PACKAGE).as_posix(), p) for p in sorted(PACKAGE.rglob("*.py"))]


@pytest.mark.parametrize("value", sorted(OWNERS))
def test_each_constant_is_written_only_by_its_owner(value):
    writers = set()
    for name, path in _modules():
        for tok in _code_tokens(path):
            if tok.type == tokenize.NUMBER and _number(tok.string) == value:
                writers.add(f"{name}:{tok.start[0]}")
    assert {w.split(":")[0] for w in writers} <= OWNERS[value], sorted(writers)


def test_unit_conversions_are_written_only_in_units():
    found = []
    for name, path in _modules():
        lines: dict[int, list[str]] = {}
        for tok in _code_tokens(path):
            lines.setdefault(tok.start[0], []).append(tok.string)
        found += [f"{name}:{n}" for n, toks in lines.items() if CONVERSION.search(" ".join(toks))]
    assert {f.split(":")[0] for f in found} == {"units.py", POLYNOMIAL_KERNELS}, found


def test_units_and_envelope_sit_at_the_bottom_of_the_layers():
    """They import nothing of guamtune but ``guamtune.units`` (and the vehicle's config for a type)."""
    for name in ("units.py", "vehicle/envelope.py"):
        imported = re.findall(r"^\s*(?:from|import) (guamtune[\w.]*)", (PACKAGE / name).read_text(), re.M)
        assert set(imported) <= {"guamtune.units", "guamtune.vehicle.config"}, (name, imported)


def test_values():
    """The values against their definitions, and the envelope against the paper's and GUAM's numbers."""
    from guamtune.units import G_FT_S2, KNOT_FT_S, RAD_S_TO_RPM, RPM_TO_RAD_S
    from guamtune.vehicle.envelope import INPUT_SCALE, PUSHER_MAX_RAD_S, ROTOR_FLOOR_RAD_S, ROTOR_MAX_RAD_S

    assert G_FT_S2 == pytest.approx(32.174049, abs=1e-6)
    assert KNOT_FT_S == pytest.approx(1852.0 / 3600.0 / 0.3048, rel=1e-14)
    assert RPM_TO_RAD_S * RAD_S_TO_RPM == pytest.approx(1.0, rel=1e-15)
    assert ROTOR_MAX_RAD_S == pytest.approx(167.55, abs=0.01)  # the paper's 168 rad/s
    assert PUSHER_MAX_RAD_S == pytest.approx(209.44, abs=0.01)
    assert ROTOR_FLOOR_RAD_S == pytest.approx(57.60, abs=0.01)
    assert INPUT_SCALE[0] == ROTOR_MAX_RAD_S and INPUT_SCALE[8] == PUSHER_MAX_RAD_S


def test_trim_schedule_and_controllers_share_one_rotor_regime():
    import inspect

    from guamtune.control.mpc import MPCController
    from guamtune.control.rslqr import RSLQRController
    from guamtune.trim.equilibrium import TrimSchedule
    from guamtune.vehicle.config import ActuatorConfig
    from guamtune.vehicle.envelope import (
        PUSHER_MAX_RAD_S,
        ROTOR_FLOOR_RPM,
        ROTOR_MAX_RAD_S,
        SURFACE_MAX_RAD,
    )
    from guamtune.vehicle.regime import REGIME

    # one rotor regime for the trims and both controllers, its floor the envelope's
    assert TrimSchedule().regime is REGIME and REGIME.floor_rpm == ROTOR_FLOOR_RPM
    for controller in (MPCController, RSLQRController):
        assert inspect.signature(controller).parameters["regime"].default is REGIME
    act = ActuatorConfig()
    assert act.rotor_speed_limit_rad_s == (0.0, ROTOR_MAX_RAD_S)
    assert act.pusher_speed_limit_rad_s == (0.0, PUSHER_MAX_RAD_S)
    assert act.surface_limit_rad == (-SURFACE_MAX_RAD, SURFACE_MAX_RAD)
