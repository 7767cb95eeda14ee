"""Loading and validating a GUAM database directory: every failure names the file and the key."""

from __future__ import annotations

import copy
import json
import re
import time
from pathlib import Path
from typing import Any

import pytest

from guamtune.errors import GuamDataError, GuamtuneInputError
from guamtune.io.guam_data import (
    ENV_VAR,
    POLYNOMIAL_FILE,
    VEHICLE_FILE,
    find_guam_data,
    guam_data_status,
    load_guam_database,
    summarize_guam_database,
)

FORCES = ["Faxial", "Fside", "Fnormal", "Mroll", "Mpitch", "Myaw"]
COEFS = ["CFx", "CFy", "CFz", "CMx", "CMy", "CMz"]


def _model(inputs: list[str], responses: list[str]) -> dict[str, Any]:
    return {
        "inputs": inputs,
        "coding": {v: [1.0, 2.0] for v in inputs},
        "ranges": {inputs[0]: [0.0, 10.0]},
        "responses": responses,
        "terms": {r: [[0.5, []], [-1.25, [[inputs[0], 1], [inputs[-1], 2]]]] for r in responses},
    }


def minimal_database() -> tuple[dict[str, Any], dict[str, Any]]:
    """The smallest database the schema accepts: one model per regime, made-up numbers."""
    poly = {
        "format": "guamtune-guam-polynomial/1",
        "models": {
            "H1": _model(["u", "w", "N1"], FORCES + ["Flift", "Fdrag"]),
            "H2": _model(["u", "N2"], FORCES),
            "T1": _model(["u", "N1", "N9"], FORCES),
            "C1": _model(["u", "Alpha", "n9oV"], COEFS + ["CL", "CD"]),
            "G1": _model(["u", "Beta"], COEFS),
        },
        "schedules": {
            "hover": {"variable": "u", "weight": "quintic", "models": ["H1", "H2"], "breakpoints": [5.0, 20.0]},
            "transition": {"models": ["T1"], "breakpoints": [1.25]},
            "cruise": {"models": ["C1"]},
            "glider": {"models": ["G1"]},
        },
        "rotor_model": {
            "name": "R", "inputs": ["Jx", "Jz", "Mtip"], "derived": {"Mtip_0p3": "max(Mtip - 0.3, 0)"},
            "responses": ["C_Tx", "C_Tz", "C_Qx", "C_Qy", "C_Qz"], "zero_responses": ["C_Ty"], "negate_after_sum": ["C_Qx"],
            "terms": {r: [[0.1, [["Jz", 1], ["Mtip_0p3", 2]]]] for r in ["C_Tx", "C_Tz", "C_Qx", "C_Qy", "C_Qz"]},
        },
        "pusher_model": {"CT": {"Jx2": -0.2, "const": 0.4}, "CQ": {"Jx2": 0.04, "const": -0.07}, "Jx_limits": [-2.25, 2.25]},
    }
    veh = {
        "format": "guamtune-guam-vehicle/1",
        "mass": 180.0, "inertia": [[1.0e4, 0, 0], [0, 1.5e4, 0], [0, 0, 2.0e4]], "cg_body": [-13.0, 0.0, -4.5],
        "wing_area": 186.0, "mean_chord": 3.2, "span": 47.0,
        "propulsors": {
            "location": [[-5.0] * 9, [0.0] * 9, [-7.0] * 9], "diameter": [10] * 8 + [9], "spin": [-1, 1] * 4 + [1],
            "rotational_inertia": [13.0] * 9, "orientation_roll_pitch_yaw_deg": [[0] * 9, [-90] * 8 + [0], [0] * 9],
            "polynomial_numbering": {f"N{k}": e for k, e in zip(range(1, 10), [1, 5, 2, 6, 3, 7, 4, 8, 9])},
        },
        "glider_damping": {k: -0.1 for k in ("Cyp", "Clp", "Cnp", "Cxq", "Czq", "Cmq", "Cyr", "Clr", "Cnr")},
        "actuators": {"surfaces": {"natural_frequency_rad_s": 20.0, "position_limit_deg": [-30, 30]}},
    }
    return poly, veh


def write_database(where: Path, poly: dict[str, Any], veh: dict[str, Any]) -> Path:
    where.mkdir(parents=True, exist_ok=True)
    (where / POLYNOMIAL_FILE).write_text(json.dumps(poly, indent=1))
    (where / VEHICLE_FILE).write_text(json.dumps(veh, indent=1))
    return where


_STEP = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def _walk(d: Any, path: str) -> tuple[Any, Any]:
    steps = [int(i) if i else k for k, i in _STEP.findall(path)]
    for s in steps[:-1]:
        d = d[s]
    return d, steps[-1]


def set_key(d: Any, path: str, value: Any) -> None:
    parent, last = _walk(d, path)
    parent[last] = value


def del_key(d: Any, path: str) -> None:
    parent, last = _walk(d, path)
    del parent[last]


@pytest.fixture()
def db_dir(tmp_path: Path) -> Path:
    poly, veh = minimal_database()
    return write_database(tmp_path / "db", poly, veh)


def test_minimal_database_loads(db_dir):
    db = load_guam_database(db_dir)
    assert db.path == db_dir
    s = summarize_guam_database(db)
    assert (s.n_models, s.n_propulsors) == (5, 9)
    assert dict(s.schedules) == {"hover": 2, "transition": 1, "cruise": 1, "glider": 1}


def test_real_database_validates_fast(guam_data_dir):
    load_guam_database(guam_data_dir)  # warm the file cache
    best = min(_timed(lambda: load_guam_database(guam_data_dir)) for _ in range(3))
    assert best < 0.1, f"loading and validating took {best * 1e3:.1f} ms"


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def test_real_database_model_key_is_named(guam_data_dir, tmp_path):
    """The key path of the brief's example: a coding entry of the cruise model."""
    poly = json.loads((guam_data_dir / POLYNOMIAL_FILE).read_text())
    veh = json.loads((guam_data_dir / VEHICLE_FILE).read_text())
    del poly["models"]["LC_C_ab_Jh_CFM__Cp3FI_cv"]["coding"]["u"]
    where = write_database(tmp_path / "db", poly, veh)
    with pytest.raises(GuamDataError) as err:
        load_guam_database(where)
    assert str(where / POLYNOMIAL_FILE) in str(err.value)
    assert "'models.LC_C_ab_Jh_CFM__Cp3FI_cv.coding.u'" in str(err.value)


def test_missing_directory(tmp_path):
    with pytest.raises(GuamDataError, match=re.escape(str(tmp_path / "nope")) + ": GUAM database directory not found"):
        load_guam_database(tmp_path / "nope")
    (tmp_path / "afile").write_text("x")
    with pytest.raises(GuamDataError, match="is not a directory"):
        load_guam_database(tmp_path / "afile")


def test_no_directory_given(monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)
    assert find_guam_data() is None
    with pytest.raises(GuamDataError, match="no GUAM database given.*--guam-data"):
        load_guam_database()
    monkeypatch.setenv(ENV_VAR, "/some/where")
    assert find_guam_data() == Path("/some/where")
    assert find_guam_data("/explicit") == Path("/explicit")


@pytest.mark.parametrize("name", [POLYNOMIAL_FILE, VEHICLE_FILE])
def test_missing_file(db_dir, name):
    (db_dir / name).unlink()
    with pytest.raises(GuamDataError, match=re.escape(str(db_dir / name)) + ": file not found"):
        load_guam_database(db_dir)


def test_malformed_json_names_line(db_dir):
    text = (db_dir / VEHICLE_FILE).read_text().splitlines()
    text[3] = text[3] + " oops"
    (db_dir / VEHICLE_FILE).write_text("\n".join(text))
    with pytest.raises(GuamDataError, match=re.escape(str(db_dir / VEHICLE_FILE)) + r": not valid JSON \(line 4, column"):
        load_guam_database(db_dir)


def test_nan_is_not_json(db_dir):
    text = (db_dir / VEHICLE_FILE).read_text().replace('"mass": 180.0', '"mass": NaN')
    (db_dir / VEHICLE_FILE).write_text(text)
    with pytest.raises(GuamDataError, match="not valid JSON.*NaN"):
        load_guam_database(db_dir)


def test_top_level_must_be_an_object(db_dir):
    (db_dir / POLYNOMIAL_FILE).write_text("[1, 2]")
    with pytest.raises(GuamDataError, match="top level must be a JSON object"):
        load_guam_database(db_dir)


@pytest.mark.parametrize("which, name", [("poly", POLYNOMIAL_FILE), ("veh", VEHICLE_FILE)])
def test_unknown_format(tmp_path, which, name):
    poly, veh = minimal_database()
    (poly if which == "poly" else veh)["format"] = "guamtune-guam-polynomial/99"
    where = write_database(tmp_path / "db", poly, veh)
    with pytest.raises(GuamDataError, match=re.escape(str(where / name)) + ": unknown format 'guamtune-guam-polynomial/99' at key 'format'"):
        load_guam_database(where)


MISSING = [
    ("poly", "models"),
    ("poly", "models.H1.inputs"),
    ("poly", "models.H1.coding.w"),
    ("poly", "models.H1.terms.Fside"),
    ("poly", "schedules.glider"),
    ("poly", "schedules.hover.breakpoints"),
    ("poly", "rotor_model.responses"),
    ("poly", "pusher_model.CQ.const"),
    ("poly", "pusher_model.Jx_limits"),
    ("veh", "mass"),
    ("veh", "propulsors.location"),
    ("veh", "propulsors.polynomial_numbering.N7"),
    ("veh", "glider_damping.Cmq"),
]


@pytest.mark.parametrize("which, key", MISSING)
def test_missing_key_names_file_and_key(tmp_path, which, key):
    poly, veh = minimal_database()
    del_key(poly if which == "poly" else veh, key)
    where = write_database(tmp_path / "db", poly, veh)
    name = POLYNOMIAL_FILE if which == "poly" else VEHICLE_FILE
    with pytest.raises(GuamDataError) as err:
        load_guam_database(where)
    msg = str(err.value)
    assert msg.startswith(f"{where / name}: missing key '{key}'"), msg


BAD = [
    # (file, key to set, value, key named in the message, words of the message)
    ("poly", "models", [], "models", "must be an object"),
    ("poly", "models.H1.inputs", "u", "models.H1.inputs", "must be an array"),
    ("poly", "models.H1.inputs[1]", "u", "models.H1.inputs[1]", "repeats the name 'u'"),
    ("poly", "models.H1.coding.u", "x", "models.H1.coding.u", "must be an array"),
    ("poly", "models.H1.coding.u", [1.0], "models.H1.coding.u", "must have 2 entries"),
    ("poly", "models.H1.coding.u", [1.0, 0.0], "models.H1.coding.u", "zero scale"),
    ("poly", "models.H1.coding.u[0]", True, "models.H1.coding.u[0]", "must be a number, not a boolean"),
    ("poly", "models.H1.coding.q", [0.0, 1.0], "models.H1.coding.q", "not among the inputs"),
    ("poly", "models.H1.ranges.u", [3.0, 1.0], "models.H1.ranges.u", "low <= high"),
    ("poly", "models.H1.terms.Fside[0]", [1.0], "models.H1.terms.Fside[0]", "must be a term"),
    ("poly", "models.H1.terms.Fside[0][0]", "1", "models.H1.terms.Fside[0][0]", "must be a number"),
    ("poly", "models.H1.terms.Fside[1][1][0][0]", "N9", "models.H1.terms.Fside[1][1][0][0]", "names 'N9', which is not among"),
    ("poly", "models.H1.terms.Fside[1][1][0][1]", 0, "models.H1.terms.Fside[1][1][0][1]", "positive integer power"),
    ("poly", "models.H1.terms.Fside[1][1][0][1]", 1.5, "models.H1.terms.Fside[1][1][0][1]", "must be an integer"),
    ("poly", "models.H1.terms.Extra", [], "models.H1.terms.Extra", "not among the responses"),
    ("poly", "schedules.hover.models[1]", "Nope", "schedules.hover.models[1]", "unknown model 'Nope'"),
    ("poly", "schedules.hover.models[1]", "T1", "schedules.hover.models[1]", "not hover variables"),
    ("poly", "schedules.cruise.models[0]", "H2", "schedules.cruise.models[0]", "['N2'] are not cruise variables"),
    ("poly", "schedules.hover.breakpoints", [20.0, 5.0], "schedules.hover.breakpoints", "strictly increasing"),
    ("poly", "schedules.hover.breakpoints", [5.0], "schedules.hover.breakpoints", "must have 2 entries"),
    ("poly", "schedules.hover.weight", "linear", "schedules.hover.weight", "must be 'quintic'"),
    ("poly", "rotor_model.inputs[0]", "J", "rotor_model.inputs[0]", "takes only"),
    ("poly", "rotor_model.derived.Mtip_0p3", "min(Mtip - 0.3, 0)", "rotor_model.derived.Mtip_0p3", "max(VAR - c, 0)"),
    ("poly", "rotor_model.derived.Mtip_0p3", "max(Vtip - 0.3, 0)", "rotor_model.derived.Mtip_0p3", "not among the inputs"),
    ("poly", "rotor_model.zero_responses", [], "rotor_model.responses", "must cover all of"),
    ("poly", "rotor_model.negate_after_sum[0]", "C_Ty", "rotor_model.negate_after_sum[0]", "not among the responses"),
    ("poly", "rotor_model.terms.C_Tx[0][1][0][0]", "Jy", "rotor_model.terms.C_Tx[0][1][0][0]", "names 'Jy'"),
    ("poly", "pusher_model.CT.Jx2", "big", "pusher_model.CT.Jx2", "must be a number"),
    ("poly", "pusher_model.CT.Jx3", 1.0, "pusher_model.CT.Jx3", "only Jx2 and const"),
    ("poly", "pusher_model.Jx_limits", [2.0, -2.0], "pusher_model.Jx_limits", "interval"),
    ("veh", "mass", "heavy", "mass", "must be a number, not a string"),
    ("veh", "mass", 0, "mass", "must be positive"),
    ("veh", "inertia", [[1, 0], [0, 1]], "inertia", "must have 3 entries"),
    ("veh", "inertia[0]", [1, 0], "inertia[0]", "must have 3 entries"),
    ("veh", "inertia[0][1]", 5.0, "inertia[1][0]", "symmetric"),
    ("veh", "inertia[2][2]", -1.0, "inertia[2][2]", "must be positive"),
    ("veh", "cg_body", [0.0, 0.0], "cg_body", "must have 3 entries"),
    ("veh", "span", None, "span", "must be a number, not null"),
    ("veh", "propulsors.location", [[0.0] * 9] * 2, "propulsors.location", "must have 3 entries"),
    ("veh", "propulsors.location[1]", [0.0] * 8, "propulsors.location[1]", "must have 9 entries"),
    ("veh", "propulsors.diameter", [10.0] * 8, "propulsors.diameter", "must have 9 entries"),
    ("veh", "propulsors.spin[3]", 2, "propulsors.spin[3]", "+1 (CW) or -1 (CCW)"),
    ("veh", "propulsors.rotational_inertia[0]", -1, "propulsors.rotational_inertia[0]", "must not be negative"),
    ("veh", "propulsors.orientation_roll_pitch_yaw_deg[0][0]", "0", "propulsors.orientation_roll_pitch_yaw_deg[0][0]", "must be a number"),
    ("veh", "propulsors.polynomial_numbering.N2", 1, "propulsors.polynomial_numbering.N2", "distinct engine number"),
    ("veh", "glider_damping.Clp", [1.0], "glider_damping.Clp", "must be a number, not an array"),
    ("veh", "actuators.surfaces.position_limit_deg", [30, -30], "actuators.surfaces.position_limit_deg", "interval"),
]


@pytest.mark.parametrize("which, key, value, named, words", BAD, ids=[f"{b[1]}={b[2]!r}"[:60] for b in BAD])
def test_wrong_value_names_file_and_key(tmp_path, which, key, value, named, words):
    poly, veh = minimal_database()
    set_key(poly if which == "poly" else veh, key, copy.deepcopy(value))
    where = write_database(tmp_path / "db", poly, veh)
    name = POLYNOMIAL_FILE if which == "poly" else VEHICLE_FILE
    with pytest.raises(GuamDataError) as err:
        load_guam_database(where)
    msg = str(err.value)
    assert msg.startswith(f"{where / name}: key '{named}' "), msg
    assert re.search(words if "|" in words else re.escape(words), msg), msg


def test_schedule_model_must_return_the_regime_responses(tmp_path):
    poly, veh = minimal_database()
    g1 = poly["models"]["G1"]
    g1["responses"] = FORCES
    g1["terms"] = {r: [] for r in FORCES}
    where = write_database(tmp_path / "db", poly, veh)
    with pytest.raises(GuamDataError, match=re.escape("key 'schedules.glider.models[0]' names model 'G1', whose first six responses are not")):
        load_guam_database(where)


def test_errors_are_input_errors(tmp_path):
    """The CLI turns GuamtuneInputError into exit code 2; GuamDataError must be one."""
    with pytest.raises(GuamtuneInputError):
        load_guam_database(tmp_path / "nope")


def test_status_never_raises(tmp_path, db_dir, monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)
    none = guam_data_status()
    assert (none.ok, none.origin, none.path) == (False, "none", None)
    bad = guam_data_status(tmp_path / "nope")
    assert (bad.ok, bad.origin) == (False, "option") and "not found" in bad.message
    monkeypatch.setenv(ENV_VAR, str(db_dir))
    good = guam_data_status()
    assert (good.ok, good.origin, good.path, good.message) == (True, "env", db_dir, "")


def test_a_bad_directory_from_the_environment_says_so(tmp_path, monkeypatch):
    """The user did not type $GUAMTUNE_GUAM_DATA on the command line: the error names the variable too."""
    (tmp_path / "a_file").write_text("not a directory")
    monkeypatch.setenv(ENV_VAR, str(tmp_path / "a_file"))
    with pytest.raises(GuamDataError, match=re.escape(f"{tmp_path / 'a_file'}: GUAM database is not a directory")
                       + r".*\(The directory comes from \$GUAMTUNE_GUAM_DATA\.\)"):
        load_guam_database()
    with pytest.raises(GuamDataError) as given:  # the same directory given explicitly: no such note
        load_guam_database(tmp_path / "a_file")
    assert ENV_VAR not in str(given.value)
