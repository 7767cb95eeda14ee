"""Validation of the two GUAM database files; every error names the file and the key path.

The checks are structural (every key present with the right JSON type and shape) and semantic where a
mistake would otherwise surface deep inside a simulation: coded variables with a zero scale, terms that
name a variable the model does not take, schedules whose breakpoints are not increasing, a propulsor
array that is not 9 long.  Key paths read like ``models.LC_C_ab_Jh_CFM__Cp3FI_cv.coding.u`` or
``models.M.terms.CFx[3][1][0]``.  The real files validate in a few milliseconds.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any, Mapping, NoReturn, Sequence

from guamtune.errors import GuamDataError

#: The ``format`` value each database file must carry.
POLYNOMIAL_FORMAT = "guamtune-guam-polynomial/1"
VEHICLE_FORMAT = "guamtune-guam-vehicle/1"
#: The variables each regime's models may take (MODEL.md, "Static aerodynamics").
SURFACE_INPUTS = ("LA", "RA", "LE", "RE", "RUD")
ROTOR_INPUTS = tuple(f"N{k}" for k in range(1, 9))
REGIME_INPUTS: dict[str, frozenset[str]] = {
    "hover": frozenset(("u", "v", "w", *SURFACE_INPUTS, *ROTOR_INPUTS)),
    "transition": frozenset(("u", "v", "w", *SURFACE_INPUTS, *ROTOR_INPUTS, "N9")),
    "cruise": frozenset(("u", "Beta", "Alpha", *SURFACE_INPUTS, "n9oV")),
    "glider": frozenset(("u", "Beta", "Alpha", *SURFACE_INPUTS)),
}
FORCE_RESPONSES = ("Faxial", "Fside", "Fnormal", "Mroll", "Mpitch", "Myaw")
COEFFICIENT_RESPONSES = ("CFx", "CFy", "CFz", "CMx", "CMy", "CMz")
#: The first six responses a regime's models must return, in this order (only these six are used).
REGIME_RESPONSES = {
    "hover": FORCE_RESPONSES,
    "transition": FORCE_RESPONSES,
    "cruise": COEFFICIENT_RESPONSES,
    "glider": COEFFICIENT_RESPONSES,
}
SCHEDULES = ("hover", "transition", "cruise", "glider")
#: Schedules that blend several models along u and so need breakpoints.
BLENDED_SCHEDULES = ("hover", "transition")
ROTOR_MODEL_INPUTS = frozenset(("Jx", "Jz", "Mtip"))
ROTOR_COEFFICIENTS = ("C_Tx", "C_Ty", "C_Tz", "C_Qx", "C_Qy", "C_Qz")
GLIDER_DAMPING_KEYS = ("Cyp", "Clp", "Cnp", "Cxq", "Czq", "Cmq", "Cyr", "Clr", "Cnr")
N_PROPULSORS = 9

#: ``max(VAR - c, 0)``: the only derived-variable form the rotor model uses (a linear spline knot).
DERIVED_RE = re.compile(r"^max\(\s*([A-Za-z_]\w*)\s*-\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*,\s*0\s*\)$")

_JSON_TYPE = {dict: "an object", list: "an array", str: "a string", bool: "a boolean", type(None): "null"}


def _type_name(val: Any) -> str:
    if isinstance(val, bool):
        return "a boolean"
    if isinstance(val, int):
        return "an integer"
    if isinstance(val, float):
        return "a number"
    return _JSON_TYPE.get(type(val), type(val).__name__)


def _key(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


class _Checker:
    """Small helpers bound to one file so that each check is one line and each error names file and key."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, key: str, msg: str) -> NoReturn:
        raise GuamDataError(f"{self.path}: key '{key}' {msg}.")

    def need(self, obj: Mapping[str, Any], where: str, key: str) -> Any:
        if key not in obj:
            raise GuamDataError(f"{self.path}: missing key '{_key(where, key)}'.")
        return obj[key]

    def obj(self, val: Any, key: str) -> Mapping[str, Any]:
        if not isinstance(val, dict):
            self.fail(key, f"must be an object, not {_type_name(val)}")
        return val

    def arr(self, val: Any, key: str, length: int | None = None, min_length: int = 0) -> Sequence[Any]:
        if not isinstance(val, list):
            self.fail(key, f"must be an array, not {_type_name(val)}")
        if length is not None and len(val) != length:
            self.fail(key, f"must have {length} entries, not {len(val)}")
        if len(val) < min_length:
            self.fail(key, f"must have at least {min_length} entr{'y' if min_length == 1 else 'ies'}")
        return val

    def string(self, val: Any, key: str) -> str:
        if not isinstance(val, str):
            self.fail(key, f"must be a string, not {_type_name(val)}")
        if not val:
            self.fail(key, "must not be an empty string")
        return val

    def num(self, val: Any, key: str) -> float:
        if isinstance(val, bool) or not isinstance(val, (int, float)):
            self.fail(key, f"must be a number, not {_type_name(val)}")
        if not math.isfinite(val):
            self.fail(key, f"must be a finite number, not {val}")
        return float(val)

    def positive(self, val: Any, key: str) -> float:
        x = self.num(val, key)
        if x <= 0.0:
            self.fail(key, f"must be positive, not {val}")
        return x

    def integer(self, val: Any, key: str) -> int:
        if isinstance(val, bool) or not isinstance(val, int):
            self.fail(key, f"must be an integer, not {_type_name(val)}")
        return val

    def names(self, val: Any, key: str, min_length: int = 1) -> list[str]:
        """An array of distinct non-empty strings."""
        items = self.arr(val, key, min_length=min_length)
        seen: set[str] = set()
        for i, item in enumerate(items):
            self.string(item, f"{key}[{i}]")
            if item in seen:
                self.fail(f"{key}[{i}]", f"repeats the name '{item}'")
            seen.add(item)
        return list(items)

    def nums(self, val: Any, key: str, length: int | None = None) -> list[float]:
        items = self.arr(val, key, length=length)
        return [self.num(x, f"{key}[{i}]") for i, x in enumerate(items)]

    def matrix(self, val: Any, key: str, rows: int, cols: int) -> list[list[float]]:
        items = self.arr(val, key, length=rows)
        return [self.nums(row, f"{key}[{i}]", length=cols) for i, row in enumerate(items)]

    def interval(self, val: Any, key: str, strict: bool = False) -> tuple[float, float]:
        lo, hi = self.nums(val, key, length=2)
        if hi < lo or (strict and hi == lo):
            self.fail(key, f"must be an interval [low, high] with low {'<' if strict else '<='} high, not {val}")
        return lo, hi

    def check_format(self, data: Mapping[str, Any], expected: str) -> None:
        fmt = self.need(data, "", "format")
        if not isinstance(fmt, str):
            self.fail("format", f"must be a string, not {_type_name(fmt)}")
        if fmt != expected:
            raise GuamDataError(
                f"{self.path}: unknown format '{fmt}' at key 'format' (expected '{expected}'; "
                f"rebuild the directory with `guamtune guam import`)."
            )

    def terms(self, val: Any, key: str, variables: frozenset[str] | set[str], what: str) -> None:
        """A list of ``[coef, [[var, power], ...]]``; every var must be in ``variables``."""
        items = self.arr(val, key)
        for i, term in enumerate(items):
            tkey = f"{key}[{i}]"
            if not isinstance(term, list) or len(term) != 2:
                self.fail(tkey, f"must be a term [coefficient, [[variable, power], ...]], not {term!r:.80}")
            self.num(term[0], f"{tkey}[0]")
            factors = self.arr(term[1], f"{tkey}[1]")
            for j, factor in enumerate(factors):
                fkey = f"{tkey}[1][{j}]"
                if not isinstance(factor, list) or len(factor) != 2:
                    self.fail(fkey, f"must be a factor [variable, power], not {factor!r:.80}")
                var, power = factor
                if not isinstance(var, str) or var not in variables:
                    self.fail(f"{fkey}[0]", f"names '{var}', which is not among {what} ({', '.join(sorted(variables))})")
                self.integer(power, f"{fkey}[1]")
                if power < 1:
                    self.fail(f"{fkey}[1]", f"must be a positive integer power, not {power}")

    def response_terms(self, model: Mapping[str, Any], where: str, responses: list[str], variables: frozenset[str] | set[str], what: str) -> None:
        terms = self.obj(self.need(model, where, "terms"), _key(where, "terms"))
        for resp in responses:
            self.terms(self.need(terms, _key(where, "terms"), resp), _key(where, f"terms.{resp}"), variables, what)
        for resp in terms:
            if resp not in responses:
                self.fail(_key(where, f"terms.{resp}"), f"is not among the responses ({', '.join(responses)})")


def _validate_model(c: _Checker, name: str, model: Any) -> None:
    where = f"models.{name}"
    model = c.obj(model, where)
    inputs = c.names(c.need(model, where, "inputs"), f"{where}.inputs")
    coding = c.obj(c.need(model, where, "coding"), f"{where}.coding")
    for var in inputs:
        ckey = f"{where}.coding.{var}"
        if var not in coding:
            raise GuamDataError(f"{c.path}: missing key '{ckey}' (every input needs [center, scale]).")
        _center, scale = c.nums(coding[var], ckey, length=2)
        if scale == 0.0:
            c.fail(ckey, "has a zero scale; coded variables are (x - center) / scale")
    for var in coding:
        if var not in inputs:
            c.fail(f"{where}.coding.{var}", f"codes a variable that is not among the inputs ({', '.join(inputs)})")
    if "ranges" in model:
        ranges = c.obj(model["ranges"], f"{where}.ranges")
        for var, rng in ranges.items():
            if var not in inputs:
                c.fail(f"{where}.ranges.{var}", f"is not among the inputs ({', '.join(inputs)})")
            c.interval(rng, f"{where}.ranges.{var}")
    responses = c.names(c.need(model, where, "responses"), f"{where}.responses")
    c.response_terms(model, where, responses, frozenset(inputs), f"the inputs of model '{name}'")


def _validate_schedules(c: _Checker, sched: Mapping[str, Any], models: Mapping[str, Any]) -> None:
    for name in SCHEDULES:
        where = f"schedules.{name}"
        s = c.obj(c.need(sched, "schedules", name), where)
        names = c.names(c.need(s, where, "models"), f"{where}.models")
        for i, m in enumerate(names):
            if m not in models:
                c.fail(f"{where}.models[{i}]", f"names unknown model '{m}' (not under 'models')")
            allowed = REGIME_INPUTS[name]
            extra = [v for v in models[m]["inputs"] if v not in allowed]
            if extra:
                c.fail(f"{where}.models[{i}]", f"names model '{m}', whose inputs {extra} are not {name} variables ({', '.join(sorted(allowed))})")
            want = list(REGIME_RESPONSES[name])
            if models[m]["responses"][:6] != want:
                c.fail(f"{where}.models[{i}]", f"names model '{m}', whose first six responses are not {want}")
        if "variable" in s and s["variable"] != "u":
            c.fail(f"{where}.variable", f"must be 'u', not {s['variable']!r}")
        if "weight" in s and s["weight"] != "quintic":
            c.fail(f"{where}.weight", f"must be 'quintic', not {s['weight']!r}")
        if name in BLENDED_SCHEDULES or len(names) > 1:
            bps = c.nums(c.need(s, where, "breakpoints"), f"{where}.breakpoints", length=len(names))
        elif "breakpoints" in s:
            bps = c.nums(s["breakpoints"], f"{where}.breakpoints")
            if len(bps) > len(names):
                c.fail(f"{where}.breakpoints", f"has {len(bps)} entries for {len(names)} model(s)")
        else:
            bps = []
        for i in range(1, len(bps)):
            if not bps[i] > bps[i - 1]:
                c.fail(f"{where}.breakpoints", f"must be strictly increasing, but entry {i} ({bps[i]}) follows {bps[i - 1]}")


def _validate_rotor_model(c: _Checker, rotor: Any) -> None:
    where = "rotor_model"
    rotor = c.obj(rotor, where)
    if "name" in rotor:
        c.string(rotor["name"], f"{where}.name")
    inputs = c.names(c.need(rotor, where, "inputs"), f"{where}.inputs")
    for i, var in enumerate(inputs):
        if var not in ROTOR_MODEL_INPUTS:
            c.fail(f"{where}.inputs[{i}]", f"is '{var}'; the rotor model takes only {', '.join(sorted(ROTOR_MODEL_INPUTS))}")
    variables = set(inputs)
    derived = c.obj(rotor.get("derived", {}), f"{where}.derived")
    for dname, expr in derived.items():
        dkey = f"{where}.derived.{dname}"
        if dname in variables:
            c.fail(dkey, "redefines an input")
        if not isinstance(expr, str):
            c.fail(dkey, f"must be a string 'max(VAR - c, 0)', not {_type_name(expr)}")
        m = DERIVED_RE.match(expr.strip())
        if m is None:
            c.fail(dkey, f"must have the form 'max(VAR - c, 0)', not '{expr}'")
        if m.group(1) not in inputs:
            c.fail(dkey, f"uses '{m.group(1)}', which is not among the inputs ({', '.join(inputs)})")
        variables.add(dname)
    responses = c.names(c.need(rotor, where, "responses"), f"{where}.responses")
    zeros = c.names(rotor.get("zero_responses", []), f"{where}.zero_responses", min_length=0)
    for group, gkey in ((responses, "responses"), (zeros, "zero_responses")):
        for i, r in enumerate(group):
            if r not in ROTOR_COEFFICIENTS:
                c.fail(f"{where}.{gkey}[{i}]", f"is '{r}', not one of {', '.join(ROTOR_COEFFICIENTS)}")
    both = set(responses) & set(zeros)
    if both:
        c.fail(f"{where}.zero_responses", f"repeats responses that have terms: {sorted(both)}")
    missing = [r for r in ROTOR_COEFFICIENTS if r not in responses and r not in zeros]
    if missing:
        c.fail(f"{where}.responses", f"must cover all of {', '.join(ROTOR_COEFFICIENTS)} (with zero_responses); missing {missing}")
    negate = c.names(rotor.get("negate_after_sum", []), f"{where}.negate_after_sum", min_length=0)
    for i, r in enumerate(negate):
        if r not in responses:
            c.fail(f"{where}.negate_after_sum[{i}]", f"is '{r}', which is not among the responses")
    c.response_terms(rotor, where, responses, frozenset(variables), "the rotor model's inputs and derived variables")


def _validate_pusher_model(c: _Checker, pusher: Any) -> None:
    where = "pusher_model"
    pusher = c.obj(pusher, where)
    for coef in ("CT", "CQ"):
        block = c.obj(c.need(pusher, where, coef), f"{where}.{coef}")
        for k in ("Jx2", "const"):
            c.num(c.need(block, f"{where}.{coef}", k), f"{where}.{coef}.{k}")
        for k in block:
            if k not in ("Jx2", "const"):
                c.fail(f"{where}.{coef}.{k}", "is not a pusher-model term (only Jx2 and const)")
    c.interval(c.need(pusher, where, "Jx_limits"), f"{where}.Jx_limits", strict=True)


def validate_polynomial(data: Mapping[str, Any], path: Path) -> None:
    """Check ``polynomial_v2p1.json``; raise :class:`GuamDataError` naming ``path`` and the key."""
    c = _Checker(path)
    c.obj(data, "(top level)")
    c.check_format(data, POLYNOMIAL_FORMAT)
    models = c.obj(c.need(data, "", "models"), "models")
    if not models:
        c.fail("models", "is empty")
    for name, model in models.items():
        _validate_model(c, name, model)
    _validate_schedules(c, c.obj(c.need(data, "", "schedules"), "schedules"), models)
    _validate_rotor_model(c, c.need(data, "", "rotor_model"))
    _validate_pusher_model(c, c.need(data, "", "pusher_model"))


def _validate_actuators(c: _Checker, act: Any) -> None:
    act = c.obj(act, "actuators")
    for group in ("surfaces", "propulsors"):
        if group not in act:
            continue
        g = c.obj(act[group], f"actuators.{group}")
        for k, v in g.items():
            key = f"actuators.{group}.{k}"
            if k in ("natural_frequency_rad_s", "rate_limit_rad_s", "rate_limit_rad_s_per_s"):
                c.positive(v, key)
            elif k == "damping":
                if c.num(v, key) < 0.0:
                    c.fail(key, f"must not be negative, not {v}")
            elif k.endswith("_limit_deg") or k.endswith("_limit_rpm"):
                c.interval(v, key, strict=True)


def validate_vehicle(data: Mapping[str, Any], path: Path) -> None:
    """Check ``lift_cruise.json``; raise :class:`GuamDataError` naming ``path`` and the key."""
    c = _Checker(path)
    c.obj(data, "(top level)")
    c.check_format(data, VEHICLE_FORMAT)
    c.positive(c.need(data, "", "mass"), "mass")
    inertia = c.matrix(c.need(data, "", "inertia"), "inertia", 3, 3)
    for i in range(3):
        if inertia[i][i] <= 0.0:
            c.fail(f"inertia[{i}][{i}]", f"must be positive, not {inertia[i][i]}")
        for j in range(i):
            if abs(inertia[i][j] - inertia[j][i]) > 1e-9 * max(1.0, abs(inertia[i][j])):
                c.fail(f"inertia[{i}][{j}]", f"must equal inertia[{j}][{i}] (the tensor is symmetric)")
    c.nums(c.need(data, "", "cg_body"), "cg_body", length=3)
    for k in ("wing_area", "mean_chord", "span"):
        c.positive(c.need(data, "", k), k)

    prop = c.obj(c.need(data, "", "propulsors"), "propulsors")
    c.matrix(c.need(prop, "propulsors", "location"), "propulsors.location", 3, N_PROPULSORS)
    for i, d in enumerate(c.arr(c.need(prop, "propulsors", "diameter"), "propulsors.diameter", length=N_PROPULSORS)):
        c.positive(d, f"propulsors.diameter[{i}]")
    for i, s in enumerate(c.arr(c.need(prop, "propulsors", "spin"), "propulsors.spin", length=N_PROPULSORS)):
        if c.num(s, f"propulsors.spin[{i}]") not in (-1.0, 1.0):
            c.fail(f"propulsors.spin[{i}]", f"must be +1 (CW) or -1 (CCW), not {s}")
    for i, r in enumerate(c.arr(c.need(prop, "propulsors", "rotational_inertia"), "propulsors.rotational_inertia", length=N_PROPULSORS)):
        if c.num(r, f"propulsors.rotational_inertia[{i}]") < 0.0:
            c.fail(f"propulsors.rotational_inertia[{i}]", f"must not be negative, not {r}")
    c.matrix(c.need(prop, "propulsors", "orientation_roll_pitch_yaw_deg"), "propulsors.orientation_roll_pitch_yaw_deg", 3, N_PROPULSORS)
    if "polynomial_numbering" in prop:
        num = c.obj(prop["polynomial_numbering"], "propulsors.polynomial_numbering")
        seen: set[int] = set()
        for k in range(1, N_PROPULSORS + 1):
            key = f"propulsors.polynomial_numbering.N{k}"
            e = c.integer(c.need(num, "propulsors.polynomial_numbering", f"N{k}"), key)
            if not 1 <= e <= N_PROPULSORS or e in seen:
                c.fail(key, f"must be a distinct engine number 1..{N_PROPULSORS}, not {e}")
            seen.add(e)

    damping = c.obj(c.need(data, "", "glider_damping"), "glider_damping")
    for k in GLIDER_DAMPING_KEYS:
        c.num(c.need(damping, "glider_damping", k), f"glider_damping.{k}")

    if "surfaces" in data:
        surf = c.obj(data["surfaces"], "surfaces")
        if "order" in surf:
            c.names(surf["order"], "surfaces.order")
            n_surf = len(surf["order"])
        else:
            n_surf = 5
        if "ganged" in surf:
            for g, vec in c.obj(surf["ganged"], "surfaces.ganged").items():
                c.nums(vec, f"surfaces.ganged.{g}", length=n_surf)
    if "actuators" in data:
        _validate_actuators(c, data["actuators"])
    if "constants" in data:
        for k, v in c.obj(data["constants"], "constants").items():
            c.positive(v, f"constants.{k}")
