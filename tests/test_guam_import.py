"""``guamtune guam import``: parse a GUAM checkout written here in NASA's text format, with made-up numbers.

The writers below produce files shaped like NASA's generated ``.m`` files (function line, header comment with
ranges, ``X_cv = ( X-(c) )/(s);`` coding lines, ``R = ... coef .* X_cv.^p + ... ;`` blocks, ``C = [...]``), so
no NASA file is needed; the round trip against the real database (when present) writes the real numbers to a
temporary directory only.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path
from typing import Any, Mapping, Sequence

import pytest

from guamtune.errors import GuamDataError, GuamtuneInputError
from guamtune.io.guam_data import POLYNOMIAL_FILE, VEHICLE_FILE, load_guam_database
from guamtune.io.guam_import import (
    ACTUATORS_FILE,
    DAMPING_FILE,
    ENGINES_FILE,
    HOVER_SCHEDULE_FILE,
    ISO_PROP_FILE,
    MODELS_DIR,
    PARAMS_FILE,
    PUSHER_FILE,
    ROTOR_FILE,
    TRANSITION_SCHEDULE_FILE,
    import_guam_checkout,
)

GUAMTUNE = Path(sys.executable).with_name("guamtune")

# --------------------------------------------------------------------------------------------------------------
# Writers of NASA's file formats (from a database-shaped dict)
# --------------------------------------------------------------------------------------------------------------


def _num(x: float) -> str:
    return f"{x:+.16E}"  # 17 significant digits: reads back to the same double


def _factor_text(factors: Sequence[Sequence[Any]], coded: bool) -> str:
    if not factors:
        return "1"
    suffix = "_cv" if coded else ""
    return " .* ".join(f"{v}{suffix}" + (f".^{p}" if p > 1 else "") for v, p in factors)


def _poly_block(name: str, terms: Sequence[Sequence[Any]], coded: bool) -> list[str]:
    lines = [f"% {name} Model", "", f"{name} = ..."]
    for i, (coef, factors) in enumerate(terms):
        end = " ;      " if i == len(terms) - 1 else "  + ... "
        lines.append(f"  {_num(coef)} .* {_factor_text(factors, coded):>20}{end}")
    lines.append("")
    return lines


def model_text(name: str, model: Mapping[str, Any]) -> str:
    inputs = model["inputs"]
    lines = [
        f"function [C]={name}({','.join(inputs)})",
        f"% {name} - Aerodynamic model written by the guamtune tests",
        "%",
        "% INPUTS:",
        "%       The variables are in the following order:",
        f"%       [{','.join(inputs)}]",
        "%       Units: deg for angles, kts for velocity, rpm for rotor speed",
        "%",
        "%   Explantory variable ranges used to develop model:",
    ]
    for v, (lo, hi) in model.get("ranges", {}).items():
        lines.append(f"%   {v:>12}: [{lo:+}, {hi:+}] units")
    lines += ["%", "", "% Conversion from natural variables to coded variables"]
    for v in inputs:
        c, s = model["coding"][v]
        lines.append(f"{v}_cv = ( {v}-({c:.16E}) )/({s:.16E});")
    lines += ["", "", ""]
    for r in model["responses"]:
        lines += _poly_block(r, model["terms"][r], coded=True)
    lines += ["", "% Output response variable predictions", f"C = [{','.join(model['responses'])}];", "", "return", ""]
    return "\n".join(lines)


def schedule_text(fname: str, args: Sequence[str], models: Sequence[str], bounds: Sequence[str]) -> str:
    """A ``*_GlobalModel_L.m`` blend; ``bounds`` are the breakpoints as MATLAB expressions."""
    call = f"({','.join(args)});"
    lines = [
        f"function [C]={fname}({','.join(args)})",
        "% blends local models written by the guamtune tests",
        "UpperBound=0;", "LowerBound=0;", "C=zeros(1,8);", "C1=zeros(1,8);", "C2=zeros(1,8);", "Blend=0;", "",
        "switch true",
        f"   case u<({bounds[0]})",
        f"      [C]={models[0]}{call}",
        "      Blend=0; % no model blending is required",
    ]
    for i in range(1, len(models)):
        lines += [
            f"   case u>=({bounds[i - 1]}) && u<({bounds[i]})",
            f"      [C1]={models[i - 1]}{call}",
            f"      [C2]={models[i]}{call}",
            "      Blend = 1; % model blending is required",
            f"      UpperBound = {bounds[i]};",
            f"      LowerBound = {bounds[i - 1]};",
        ]
    lines += [
        f"   case u>=({bounds[-1]})",
        f"      [C]={models[-1]}{call}",
        "      Blend=0;",
        "end",
        "",
        "if Blend==1",
        "   wx= (UpperBound-u)/(UpperBound-LowerBound);",
        "   w1=6*wx.^5-15*wx.^4+10*wx.^3;",
        "   w2=1-w1;",
        "   C = w1*C1 + w2*C2;",
        "end",
        "",
        "return",
        "",
    ]
    return "\n".join(lines)


def rotor_text(rotor: Mapping[str, Any]) -> str:
    order = [r for r in ("C_Tx", "C_Ty", "C_Tz", "C_Qx", "C_Qy", "C_Qz") if r in rotor["responses"] or r in rotor["zero_responses"]]
    lines = [f"function [C]={rotor['name']}({','.join(rotor['inputs'])})", "% rotor model written by the guamtune tests", ""]
    for dname, expr in rotor["derived"].items():
        m = re.match(r"max\((\w+) - ([0-9.eE+-]+), 0\)", expr)
        assert m is not None
        lines += [f"% spline variable", f"{dname} = {m.group(1)}-{m.group(2)};", f"{dname}({dname}<0) = 0;", ""]
    lines += ["% initialize the output", "C = zeros(1,6);", ""]
    for r in order:
        if r in rotor["zero_responses"]:
            lines += [f"{r} = zeros(size({rotor['inputs'][0]})); ", ""]
        else:
            lines += _poly_block(r, rotor["terms"][r], coded=False)[2:]
    for r in rotor["negate_after_sum"]:
        lines.append(f"{r}=-1*{r};")
    lines += ["", f"C = [{','.join(order)}];", "", "return", ""]
    return "\n".join(lines)


def pusher_text(pusher: Mapping[str, Any]) -> str:
    ct, cq = pusher["CT"], pusher["CQ"]
    return "\n".join([
        "function [CT,CQ]=LpC_PusherProp_Model(Jx)",
        "% pusher model written by the guamtune tests",
        "",
        "% thrust coefficient",
        f"CT = {ct['Jx2']:.16e}.*Jx.^2 {ct['const']:+.16e};",
        "",
        "% torque coefficient",
        f"CQ = {cq['Jx2']:.16e}.*Jx.^2 + {cq['const']:.16e};",
        "",
        "end",
    ])


def iso_text(limits: Sequence[float]) -> str:
    return "\n".join([
        "function [Txb_k]=LpC_Iso_PropFM(J,Mtip,n_revps,i_deg,Prop_flow_dir_deg,rho,current_cg_location,motor_loc,Model)",
        "np=9;",
        "for pk=1:np",
        "    Jx=J(pk)*cosd(i_deg(pk));",
        "    if n_revps(pk)>0.01",
        "        if pk<=8 && pk>=1",
        "            Jx=check_fac_limits(Jx, -0.2, 0.2, 1e12);",
        "        elseif pk==9",
        "            % pusher",
        f"            Jx=check_fac_limits(Jx, {limits[0]!r}, {limits[1]!r}, 1e12);",
        "        else",
        "            error('incorrect propeller index; it''s 1..9')",
        "        end",
        "    end",
        "end",
        "",
    ])


def damping_text(d: Mapping[str, float]) -> str:
    lines = ["function [Xd,Yd,Zd,Ld,Md,Nd] = LpC_glider_damping(V_fps,rho,p_rps,q_rps,r_rps,Model)", "qbar=1/2.*rho.*V_fps.^2;", ""]
    lines += [f"{k} = {d[k]!r};" for k in ("Cyp", "Clp", "Cnp", "Cxq", "Czq", "Cmq", "Cyr", "Clr", "Cnr")]
    lines += ["", "if qbar>0.01", "    Xd=qbar*Model.S*Cxq;", "    Cyp=0;", "else", "    Xd=0;", "end", "return", ""]
    return "\n".join(lines)


def _mrow(values: Sequence[float]) -> str:
    return ", ".join(repr(float(v)) for v in values)


def params_text(veh: Mapping[str, Any]) -> str:
    p = veh["propulsors"]
    inertia = veh["inertia"]
    diag = all(inertia[i][j] == 0 for i in range(3) for j in range(3) if i != j)
    i_text = f"diag([{_mrow([inertia[k][k] for k in range(3)])}])" if diag else "[" + "; ".join(_mrow(r) for r in inertia) + "]"
    d = p["diameter"]
    d_text = f"[{d[0]!r}*ones(1,8),{d[8]!r}]" if len(set(d[:8])) == 1 else f"[{_mrow(d)}]"
    loc = p["location"]
    ang = p["orientation_roll_pitch_yaw_deg"]
    return "\n".join([
        "function [Model]=LpC_model_parameters(SimIn)",
        "% model parameters written by the guamtune tests",
        "",
        f"Model.mass= {veh['mass']!r}; % slug",
        "% Model.mass= 1.0; % a commented-out alternative",
        f"Model.I = {i_text};",
        f"Model.cm_b = [{_mrow(veh['cg_body'])}];",
        f"Model.S= {veh['wing_area']!r};",
        f"Model.cbar={veh['mean_chord']!r};",
        f"Model.b={veh['span']!r};",
        "Model.Prop_location = ...",
        "      [ " + ",  ".join(repr(float(v)) for v in loc[0]) + ";",
        "        " + ",  ".join(repr(float(v)) for v in loc[1]) + ";",
        "        " + ",  ".join(repr(float(v)) for v in loc[2]) + "];",
        f"Model.Prop_D={d_text};",
        "Model.prop_spin = [ " + "  ".join(f"{int(s)}" for s in p["spin"]) + "];",
        f"Model.Ip=[{_mrow(p['rotational_inertia'])}];",
        "Model.Prop_angles=[  " + ",   ".join(repr(float(v)) for v in ang[0]),
        "                   " + ",   ".join(repr(float(v)) for v in ang[1]),
        "                   " + ",   ".join(repr(float(v)) for v in ang[2]) + "];",
        "Model.Prop_R_BH=zeros(3,3,SimIn.numEngines);",
        "for ii=1:SimIn.numEngines",
        "    phi=Model.Prop_angles(1,ii)*pi/180;",
        "    Model.Prop_R_BH(:,:,ii)=eye(3)';",
        "end",
        "",
    ])


def actuators_text(wn: float, zeta: float, rl: float, lim_deg: float) -> str:
    return "\n".join([
        "function Out = setupActuators(SimIn)",
        "deg = SimIn.Units.deg;",
        "nCS = SimIn.numSurfaces;",
        f"wn   = {wn!r}; % rad/s",
        "freq = wn / (2*pi); % Hz",
        f"zeta = {zeta!r};",
        f"rl   = {rl!r}; % rad/s",
        f"EleLim  = [-{lim_deg!r};  {lim_deg!r}] * deg;",
        f"AilLim  = [-{lim_deg!r};  {lim_deg!r}] * deg;",
        "Out.BW        = repmat(freq,nCS,1); % (Hz)",
        "Out.Bias      = SimIn.IC.bias.Surfaces;",
        "",
    ])


def engines_text(wn_text: str, rotor_rpm: float, pusher_rpm: float) -> str:
    return "\n".join([
        "function Out = setupEngines(SimIn)",
        f"wn   = {wn_text}; % rad/s",
        "zeta = 0.7;",
        "rl   = 100.0; % rad/s",
        "if SimIn.fmType==ForceMomentEnum.SFunction % Sfunction enumeration",
        "    RotorLim  = [0;  350.0]; % Rotor limits (rad/s)",
        "    PropLim  =  [0;  350.0];",
        "elseif SimIn.fmType ==ForceMomentEnum.Polynomial % Polynomial enumeration",
        f"    RotorLim  = [0;  {rotor_rpm!r}] * 2*pi/60; % Rotor limits (rad/s)",
        f"    PropLim  =  [0;  {pusher_rpm!r}] * 2*pi/60;",
        "end",
        "Out.PosLim_hi = [RotorLim(2)*ones(8,1);PropLim(2)]; % (rad/s)",
        "",
    ])


HOVER_ARGS = ("u", "v", "w", "LA", "RA", "LE", "RE", "RUD", "N1", "N2", "N3", "N4", "N5", "N6", "N7", "N8")
TRANS_ARGS = HOVER_ARGS + ("N9",)


def write_checkout(root: Path, poly: Mapping[str, Any], veh: Mapping[str, Any], bounds: Mapping[str, Sequence[str]] | None = None) -> Path:
    """Write a fake GUAM checkout under ``root`` holding ``poly`` and ``veh`` (database-shaped) in NASA's formats."""
    def put(rel: Path, text: str) -> None:
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")

    for name, model in poly["models"].items():
        put(MODELS_DIR / f"{name}.m", model_text(name, model))
    for regime, rel, args in (("hover", HOVER_SCHEDULE_FILE, HOVER_ARGS), ("transition", TRANSITION_SCHEDULE_FILE, TRANS_ARGS)):
        s = poly["schedules"][regime]
        b = (bounds or {}).get(regime) or [repr(float(x)) for x in s["breakpoints"]]
        put(rel, schedule_text(rel.stem, args, s["models"], b))
    put(ROTOR_FILE, rotor_text(poly["rotor_model"]))
    put(PUSHER_FILE, pusher_text(poly["pusher_model"]))
    put(ISO_PROP_FILE, iso_text(poly["pusher_model"]["Jx_limits"]))
    put(DAMPING_FILE, damping_text(veh["glider_damping"]))
    put(PARAMS_FILE, params_text(veh))
    act = veh["actuators"]
    put(ACTUATORS_FILE, actuators_text(act["surfaces"]["natural_frequency_rad_s"], act["surfaces"]["damping"],
                                       act["surfaces"]["rate_limit_rad_s"], act["surfaces"]["position_limit_deg"][1]))
    put(ENGINES_FILE, engines_text("4*pi", act["propulsors"]["rotor_speed_limit_rpm"][1], act["propulsors"]["pusher_speed_limit_rpm"][1]))
    return root


# --------------------------------------------------------------------------------------------------------------
# A tiny made-up database
# --------------------------------------------------------------------------------------------------------------

FORCES = ["Faxial", "Fside", "Fnormal", "Mroll", "Mpitch", "Myaw"]
COEFS = ["CFx", "CFy", "CFz", "CMx", "CMy", "CMz", "CL", "CD"]


def _force_model(k: float) -> dict[str, Any]:
    return {
        "inputs": ["u", "w", "N1", "N9"] if k > 2 else ["u", "w", "N1"],
        "coding": {"u": [7.5, 12.5], "w": [0.0, 10.0], "N1": [1050.0, 500.0], **({"N9": [1250.0, 500.0]} if k > 2 else {})},
        "ranges": {"u": [-5.0, 20.0], "w": [-10.0, 10.0], "N1": [550.0, 1550.0]},
        "responses": FORCES + ["Flift", "Fdrag"],
        "terms": {
            r: [[k * (i + 1) + 0.125, []], [-(k + 0.1) * 3.0e2, [["u", 1]]], [1.5e-3 * (i - 2), [["w", 2], ["N1", 1]]]]
            for i, r in enumerate(FORCES + ["Flift", "Fdrag"])
        },
    }


def _coef_model(with_pusher: bool) -> dict[str, Any]:
    inputs = ["u", "Alpha", "RUD"] + (["n9oV"] if with_pusher else [])
    return {
        "inputs": inputs,
        "coding": {"u": [90.0, 40.0], "Alpha": [6.00000002274929, 6.00000002274929], "RUD": [0.0, 30.0],
                   **({"n9oV": [0.19309030914728, 0.152449413151176]} if with_pusher else {})},
        "ranges": {"u": [50.0, 130.0], "Alpha": [0.0, 12.0], "RUD": [-30.0, 30.0], **({"n9oV": [0.040641, 0.34554]} if with_pusher else {})},
        "responses": COEFS,
        "terms": {r: [[-0.0123 * (i + 1), [["Alpha", 1]]], [4.5e-2, []], [1e-4, [["u", 1], ["RUD", 3]] + ([["n9oV", 2]] if with_pusher else [])]]
                  for i, r in enumerate(COEFS)},
    }


def tiny_database() -> tuple[dict[str, Any], dict[str, Any]]:
    poly = {
        "models": {"Hover_A_cv": _force_model(1.0), "Hover_B_cv": _force_model(2.0), "Trans_A_cv": _force_model(3.0),
                   "Cruise_cv": _coef_model(True), "Glider_cv": _coef_model(False)},
        "schedules": {
            "hover": {"variable": "u", "weight": "quintic", "models": ["Hover_A_cv", "Hover_B_cv"], "breakpoints": [7.5, 20.0]},
            "transition": {"variable": "u", "weight": "quintic", "models": ["Trans_A_cv"], "breakpoints": [1.25]},
            "cruise": {"models": ["Cruise_cv"]},
            "glider": {"models": ["Glider_cv"]},
        },
        "rotor_model": {
            "name": "Tiny_RotorModel", "inputs": ["Jx", "Jz", "Mtip"],
            "derived": {"Mtip_0p3": "max(Mtip - 0.3, 0)", "Jz_0p2": "max(Jz - 0.2, 0)"},
            "responses": ["C_Tx", "C_Tz", "C_Qx", "C_Qy", "C_Qz"], "zero_responses": ["C_Ty"], "negate_after_sum": ["C_Qx", "C_Qz"],
            "terms": {
                "C_Tx": [[0.15, []], [-0.1, [["Jx", 1]]], [0.2, [["Jz_0p2", 1]]], [-0.05, [["Jx", 2], ["Mtip_0p3", 2]]]],
                "C_Tz": [[-0.02, [["Jz", 1]]]],
                "C_Qx": [[0.01, []], [-0.4, [["Mtip_0p3", 4]]]],
                "C_Qy": [[0.03, [["Jz", 1]]]],
                "C_Qz": [[0.028, [["Jz", 1]]], [-0.17, [["Jx", 3], ["Jz", 1]]]],
            },
        },
        "pusher_model": {"CT": {"Jx2": -0.21, "const": 0.39}, "CQ": {"Jx2": 0.037, "const": -0.066}, "Jx_limits": [-2.25, 2.25]},
    }
    veh = {
        "mass": 150.25, "inertia": [[1000.5, 0.0, -12.0], [0.0, 2000.0, 0.0], [-12.0, 0.0, 3000.0]],
        "cg_body": [-10.0, 0.001, -4.5], "wing_area": 180.0, "mean_chord": 3.0, "span": 45.0,
        "propulsors": {
            "location": [[-5.0] * 4 + [-19.0] * 4 + [-31.0], [-18.0, -8.0, 8.0, 18.0] * 2 + [0.0], [-6.5] * 8 + [-7.5]],
            "diameter": [10.0] * 8 + [9.0], "spin": [-1, 1, -1, 1, 1, -1, 1, -1, 1],
            "rotational_inertia": [13.0] * 8 + [17.0],
            "orientation_roll_pitch_yaw_deg": [[0.0] * 9, [-90.0] * 8 + [0.0], [0.0, 8.0, -8.0, 0.0, 0.0, 8.0, -8.0, 0.0, 0.0]],
        },
        "glider_damping": {"Cyp": -0.1, "Clp": -0.6, "Cnp": -0.0003, "Cxq": -0.2, "Czq": -0.7, "Cmq": -25.0, "Cyr": 0.3, "Clr": 0.15, "Cnr": -0.11},
        "actuators": {
            "surfaces": {"natural_frequency_rad_s": 18.0, "damping": 0.6, "rate_limit_rad_s": 90.0, "position_limit_deg": [-25.0, 25.0]},
            "propulsors": {"rotor_speed_limit_rpm": [0.0, 1500.0], "pusher_speed_limit_rpm": [0.0, 1900.0]},
        },
    }
    return poly, veh


@pytest.fixture()
def tiny_checkout(tmp_path: Path) -> tuple[Path, dict[str, Any], dict[str, Any]]:
    poly, veh = tiny_database()
    # hover breakpoints written the way NASA writes them: (8 + 1/(-2)) is 7.5
    root = write_checkout(tmp_path / "GUAM", poly, veh, bounds={"hover": ["8 + 1/(-2)", "20"], "transition": ["1 + 1/(4)"]})
    return root, poly, veh


# --------------------------------------------------------------------------------------------------------------
# Tests
# --------------------------------------------------------------------------------------------------------------


def test_import_tiny_checkout_round_trips(tiny_checkout, tmp_path):
    root, poly, veh = tiny_checkout
    report = import_guam_checkout(root, tmp_path / "db")
    db = load_guam_database(tmp_path / "db")
    assert report.files_written == (tmp_path / "db" / POLYNOMIAL_FILE, tmp_path / "db" / VEHICLE_FILE)
    assert set(report.models) == set(poly["models"])
    for name, model in poly["models"].items():
        got = db.polynomial["models"][name]
        assert got["inputs"] == model["inputs"]
        assert got["coding"] == model["coding"]
        assert got["responses"] == model["responses"]
        assert got["terms"] == model["terms"], name  # exact floats, same order
        assert got["ranges"] == model["ranges"]
    assert db.polynomial["schedules"] == poly["schedules"]
    assert db.polynomial["rotor_model"] == poly["rotor_model"]
    assert db.polynomial["pusher_model"] == poly["pusher_model"]
    for key in ("mass", "inertia", "cg_body", "wing_area", "mean_chord", "span", "glider_damping"):
        want = veh[key]
        got = db.vehicle[key]
        if key == "glider_damping":
            got = {k: v for k, v in got.items() if k != "nondim"}
        assert got == want, key
    for key, want in veh["propulsors"].items():
        assert db.vehicle["propulsors"][key] == want, key
    act = db.vehicle["actuators"]
    assert act["surfaces"] == veh["actuators"]["surfaces"]
    assert act["propulsors"]["rotor_speed_limit_rpm"] == [0.0, 1500.0]
    assert act["propulsors"]["pusher_speed_limit_rpm"] == [0.0, 1900.0]
    assert act["propulsors"]["natural_frequency_rad_s"] == pytest.approx(12.566370614359172, rel=0, abs=0)
    # provenance names the parameter file and line of each fact
    prov = dict(report.provenance)
    assert prov["mass"] == f"{PARAMS_FILE}:4"
    assert prov["glider_damping.Cmq"].startswith(f"{DAMPING_FILE}:")
    assert prov["polynomial.pusher_model.Jx_limits"].startswith(f"{ISO_PROP_FILE}:")


def test_import_writes_the_format_of_the_shared_database(tiny_checkout, tmp_path):
    root, _poly, _veh = tiny_checkout
    import_guam_checkout(root, tmp_path / "db")
    poly = json.loads((tmp_path / "db" / POLYNOMIAL_FILE).read_text())
    veh = json.loads((tmp_path / "db" / VEHICLE_FILE).read_text())
    assert poly["format"] == "guamtune-guam-polynomial/1"
    assert veh["format"] == "guamtune-guam-vehicle/1"
    assert list(poly) == ["format", "source", "units", "models", "schedules", "rotor_model", "pusher_model"]
    assert veh["propulsors"]["polynomial_numbering"] == {"N1": 1, "N2": 5, "N3": 2, "N4": 6, "N5": 3, "N6": 7, "N7": 4, "N8": 8, "N9": 9}
    assert veh["surfaces"]["ganged"]["aileron"] == [-1.0, 1.0, 0.0, 0.0, 0.0]


def test_unused_model_file_is_reported_not_written(tiny_checkout, tmp_path):
    root, poly, _veh = tiny_checkout
    (root / MODELS_DIR / "Spare_cv.m").write_text(model_text("Spare_cv", poly["models"]["Hover_A_cv"]))
    report = import_guam_checkout(root, tmp_path / "db")
    assert report.ignored_models == ("Spare_cv",)
    assert "Spare_cv" not in load_guam_database(tmp_path / "db").polynomial["models"]


def _corrupt(path: Path, old: str, new: str) -> int:
    """Replace the first ``old`` by ``new`` in ``path``; return the 1-based line where it was."""
    text = path.read_text()
    idx = text.index(old)
    path.write_text(text[:idx] + new + text[idx + len(old):])
    return text[:idx].count("\n") + 1


@pytest.mark.parametrize(
    "rel, old, new, what",
    [
        (MODELS_DIR / "Hover_B_cv.m", " .* ", " .* * ", "expected a number or a variable"),
        (MODELS_DIR / "Hover_B_cv.m", "w_cv.^2", "q_cv.^2", "'q_cv' is not a coded input"),
        (MODELS_DIR / "Cruise_cv.m", "u_cv = ( u-(", "u_cv = ( u+(", "unexpected assignment to 'u_cv'"),
        (MODELS_DIR / "Glider_cv.m", "RUD_cv.^3", "RUD_cv.^1.5", "positive integer power"),
        (ROTOR_FILE, "C_Qx=-1*C_Qx;", "C_Qx=-1*C_Qx*(;", "'(' is never closed"),
        (PUSHER_FILE, ".*Jx.^2 ", ".*Jx.^3 ", "not of the form a*Jx^2 + b"),
        (HOVER_SCHEDULE_FILE, "case u>=(8 + 1/(-2))", "case u>=(8 + )", "cannot evaluate the bound"),
        (PARAMS_FILE, "Model.S= ", "Model.S= 2*/", "unexpected"),
    ],
)
def test_syntax_error_names_file_and_line(tiny_checkout, tmp_path, rel, old, new, what):
    root, _poly, _veh = tiny_checkout
    line = _corrupt(root / rel, old, new)
    with pytest.raises(GuamDataError) as err:
        import_guam_checkout(root, tmp_path / "db")
    msg = str(err.value)
    assert str(root / rel) in msg
    assert f"line {line}:" in msg
    assert what in msg
    assert not (tmp_path / "db").exists()  # nothing written on failure


def test_missing_files_and_directories(tmp_path, tiny_checkout):
    with pytest.raises(GuamDataError, match="checkout directory not found"):
        import_guam_checkout(tmp_path / "nowhere", tmp_path / "db")
    (tmp_path / "empty").mkdir()
    with pytest.raises(GuamDataError, match="not a GUAM checkout"):
        import_guam_checkout(tmp_path / "empty", tmp_path / "db")
    root, _poly, _veh = tiny_checkout
    (root / ROTOR_FILE).unlink()
    with pytest.raises(GuamDataError, match=re.escape(str(root / ROTOR_FILE)) + ".*file not found"):
        import_guam_checkout(root, tmp_path / "db")


def test_missing_vehicle_facts_can_come_from_a_facts_file(tiny_checkout, tmp_path):
    root, _poly, veh = tiny_checkout
    (root / PARAMS_FILE).unlink()
    with pytest.raises(GuamDataError, match=r"mass \(Model.mass in .*--vehicle-facts"):
        import_guam_checkout(root, tmp_path / "db")
    facts = {k: veh[k] for k in ("mass", "inertia", "cg_body", "wing_area", "mean_chord", "span")}
    facts["propulsors"] = veh["propulsors"]
    facts["glider_damping"] = {"Cmq": -30.0}  # overrides the checkout's value
    facts_file = tmp_path / "facts.yaml"
    import yaml

    facts_file.write_text(yaml.safe_dump(facts))
    report = import_guam_checkout(root, tmp_path / "db", vehicle_facts=facts_file)
    db = load_guam_database(tmp_path / "db")
    assert db.vehicle["mass"] == veh["mass"]
    assert db.vehicle["glider_damping"]["Cmq"] == -30.0
    assert db.vehicle["glider_damping"]["Clp"] == veh["glider_damping"]["Clp"]
    assert dict(report.provenance)["mass"] == f"vehicle facts {facts_file}"


def test_bad_facts_file(tiny_checkout, tmp_path):
    root, _poly, _veh = tiny_checkout
    bad = tmp_path / "facts.yaml"
    bad.write_text("mass: [1, 2\n")
    with pytest.raises(GuamtuneInputError, match=r"facts.yaml: not valid YAML/JSON \(line 2"):
        import_guam_checkout(root, tmp_path / "db", vehicle_facts=bad)
    bad.write_text("mas: 3\n")
    with pytest.raises(GuamtuneInputError, match="unknown key 'mas'"):
        import_guam_checkout(root, tmp_path / "db", vehicle_facts=bad)
    bad.write_text("mass: -3\n")
    with pytest.raises(GuamDataError, match=r"key 'mass' must be positive.*taken from vehicle facts"):
        import_guam_checkout(root, tmp_path / "db", vehicle_facts=bad)


def test_refuses_non_empty_output_without_overwrite(tiny_checkout, tmp_path):
    root, _poly, _veh = tiny_checkout
    out = tmp_path / "db"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(GuamtuneInputError, match="not empty; pass --overwrite"):
        import_guam_checkout(root, out)
    import_guam_checkout(root, out, overwrite=True)
    assert (out / "notes.txt").read_text() == "mine"  # only the database files are replaced
    load_guam_database(out)


def test_real_database_round_trip(guam_db, tmp_path):
    """Write the real database in NASA's formats (to a temporary directory only), import it, compare exactly."""
    root = write_checkout(tmp_path / "GUAM", guam_db.polynomial, guam_db.vehicle)
    import_guam_checkout(root, tmp_path / "db")
    db = load_guam_database(tmp_path / "db")
    for key in ("models", "schedules", "rotor_model", "pusher_model"):
        assert db.polynomial[key] == guam_db.polynomial[key], key
    for key in ("mass", "inertia", "cg_body", "wing_area", "mean_chord", "span", "surfaces", "constants"):
        assert db.vehicle[key] == guam_db.vehicle[key], key
    for key in ("Cyp", "Clp", "Cnp", "Cxq", "Czq", "Cmq", "Cyr", "Clr", "Cnr"):
        assert db.vehicle["glider_damping"][key] == guam_db.vehicle["glider_damping"][key], key
    for key in ("location", "diameter", "spin", "rotational_inertia", "orientation_roll_pitch_yaw_deg", "polynomial_numbering"):
        assert db.vehicle["propulsors"][key] == guam_db.vehicle["propulsors"][key], key
    assert db.vehicle["actuators"]["surfaces"] == guam_db.vehicle["actuators"]["surfaces"]
    for key in ("natural_frequency_rad_s", "damping", "rate_limit_rad_s_per_s", "rotor_speed_limit_rpm", "pusher_speed_limit_rpm"):
        assert db.vehicle["actuators"]["propulsors"][key] == guam_db.vehicle["actuators"]["propulsors"][key], key


# --------------------------------------------------------------------------------------------------------------
# CLI
# --------------------------------------------------------------------------------------------------------------


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(GUAMTUNE), *args], capture_output=True, text=True, timeout=120)


def test_cli_import_prints_what_it_wrote(tiny_checkout, tmp_path):
    root, _poly, _veh = tiny_checkout
    out = tmp_path / "db"
    res = run_cli("guam", "import", str(root), "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert POLYNOMIAL_FILE in res.stdout and VEHICLE_FILE in res.stdout
    load_guam_database(out)
    res = run_cli("guam", "import", str(root), "--out", str(out))
    assert res.returncode == 2
    assert "--overwrite" in res.stderr and "Traceback" not in res.stderr
    res = run_cli("guam", "import", str(root), "--out", str(out), "--overwrite")
    assert res.returncode == 0, res.stderr


def test_cli_import_unparseable_file_exits_2(tiny_checkout, tmp_path):
    root, _poly, _veh = tiny_checkout
    line = _corrupt(root / PUSHER_FILE, "CT = ", "CT = = ")
    res = run_cli("guam", "import", str(root), "--out", str(tmp_path / "db"))
    assert res.returncode == 2
    assert "Traceback" not in res.stderr
    assert f"{root / PUSHER_FILE}, line {line}" in res.stderr


def test_cli_import_missing_directory_exits_2(tmp_path):
    res = run_cli("guam", "import", str(tmp_path / "no_such_checkout"), "--out", str(tmp_path / "db"))
    assert res.returncode == 2
    assert "Traceback" not in res.stderr
    assert "no_such_checkout" in res.stderr
