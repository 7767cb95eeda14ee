"""Parsers of NASA's generated GUAM files, each into its piece of the ``polynomial_v2p1.json`` format.

One parser per kind of file (response-surface model, isolated lift-rotor model, pusher model, pusher ``Jx``
limits, hover/transition schedule); each takes the file as read by :mod:`guamtune.io.matlab.source` and raises
:meth:`Source.error <guamtune.io.matlab.source.Source.error>` naming the line of anything it does not recognise.
Which file holds what is described in :mod:`guamtune.io.guam_import`.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Mapping

from guamtune.io.matlab.expressions import Term, arith, parse_polynomial
from guamtune.io.matlab.source import NUM, Source, Stmt

#: Where a GUAM checkout keeps the files the importer reads (relative to the checkout).
POLY_DIR = Path("vehicles/Lift+Cruise/AeroProp/Polynomial")
MODELS_DIR = POLY_DIR / "LpC_Polynomial_Models_v2p1" / "MOF_k0p2"
HOVER_SCHEDULE_FILE = MODELS_DIR / "LpC_Hover_GlobalModel_L.m"
TRANSITION_SCHEDULE_FILE = MODELS_DIR / "LpC_Trans_GlobalModel_L.m"
INTERP_FILE = POLY_DIR / "LpC_interp_p_v2.m"
ROTOR_FILE = POLY_DIR / "RotorModels" / "LpC_CCW_RotorModel_J040914.m"
PUSHER_FILE = POLY_DIR / "RotorModels" / "LpC_PusherProp_Model.m"
ISO_PROP_FILE = POLY_DIR / "RotorModels" / "LpC_Iso_PropFM.m"
DAMPING_FILE = POLY_DIR / "LpC_glider_damping.m"
PARAMS_FILE = Path("vehicles/Lift+Cruise/setup/LpC_model_parameters.m")
ACTUATORS_FILE = Path("vehicles/Lift+Cruise/setup/setupActuators.m")
ENGINES_FILE = Path("vehicles/Lift+Cruise/setup/setupEngines.m")


# --------------------------------------------------------------------------------------------------------------
# NASA's generated response-surface models
# --------------------------------------------------------------------------------------------------------------

_SNUM = rf"[-+]?{NUM}"
_FUNC_RE = re.compile(r"^function\s+(?:\[\s*([\w\s,]*?)\s*\]|(\w+))\s*=\s*(\w+)\s*\(([^)]*)\)$")
_CODING_RE = re.compile(rf"^(\w+)_cv\s*=\s*\(\s*(\w+)\s*-\s*\(\s*({_SNUM})\s*\)\s*\)\s*\.?/\s*\(\s*({_SNUM})\s*\)$")
_OUTPUT_RE = re.compile(r"^(\w+)\s*=\s*\[([\w\s,]*)\]$")
_ASSIGN_RE = re.compile(r"^(\w+)\s*=(?!=)")
_RANGE_RE = re.compile(rf"^\s*(\w+)\s*:\s*\[\s*({_SNUM})\s*,\s*({_SNUM})\s*\]")
_SKIP_RE = re.compile(r"^(?:return|end)$")


def _names(text: str) -> list[str]:
    return [n for n in re.split(r"[\s,]+", text.strip()) if n]


def _header(src: Source) -> tuple[list[str], str, list[str], Stmt]:
    if not src.stmts:
        raise src.error("the file is empty", 1)
    st = src.stmts[0]
    m = _FUNC_RE.match(st.text)
    if m is None:
        raise src.error("expected a 'function [C]=NAME(inputs)' line first", st.line)
    outs = _names(m.group(1)) if m.group(1) is not None else [m.group(2)]
    return outs, m.group(3), _names(m.group(4)), st


def parse_model(src: Source) -> tuple[str, dict[str, Any]]:
    """One generated response-surface model file -> (name, model in the database format)."""
    outs, name, inputs, head = _header(src)
    if len(outs) != 1:
        raise src.error(f"a response-surface model returns one matrix, not {outs}", head.line)
    out = outs[0]
    if len(set(inputs)) != len(inputs) or not inputs:
        raise src.error(f"the inputs {inputs} must be distinct and not empty", head.line)
    coding: dict[str, list[float]] = {}
    terms: dict[str, list[Term]] = {}
    responses: list[str] | None = None
    coded = {f"{v}_cv": v for v in inputs}

    def variable(n: str) -> str | None:
        return coded.get(n)

    for st in src.stmts[1:]:
        text = st.text
        if _SKIP_RE.match(text):
            continue
        m = _CODING_RE.match(text)
        if m is not None:
            var, var2, center, scale = m.groups()
            if var != var2 or var not in inputs:
                raise src.error(f"'{var}_cv' must code the input '{var}' (inputs: {', '.join(inputs)})", st.line)
            if var in coding:
                raise src.error(f"'{var}_cv' is coded twice", st.line)
            coding[var] = [float(center), float(scale)]
            continue
        m = _OUTPUT_RE.match(text)
        if m is not None and m.group(1) == out:
            responses = _names(m.group(2))
            continue
        m = _ASSIGN_RE.match(text)
        if m is not None:
            resp = m.group(1)
            if resp in inputs or resp in coded or resp == out:
                raise src.error(f"unexpected assignment to '{resp}'", st.line)
            if resp in terms:
                raise src.error(f"the response '{resp}' is defined twice", st.line)
            terms[resp] = parse_polynomial(st, m.end(), variable, "a coded input (NAME_cv) of this model")
            continue
        raise src.error(f"unrecognised statement {text[:60]!r}", st.line)
    last = src.stmts[-1].line
    if responses is None:
        raise src.error(f"no output line '{out} = [...]' naming the responses", last)
    missing = [v for v in inputs if v not in coding]
    if missing:
        raise src.error(f"no coding line 'X_cv = ( X-(center) )/(scale)' for {missing}", last)
    for v, (_c, s) in coding.items():
        if s == 0.0:
            raise src.error(f"'{v}_cv' has a zero scale", last)
    undefined = [r for r in responses if r not in terms]
    if undefined:
        raise src.error(f"the responses {undefined} have no polynomial", last)
    unused = [r for r in terms if r not in responses]
    if unused:
        raise src.error(f"the polynomials {unused} are not among the outputs {responses}", last)
    ranges: dict[str, list[float]] = {}
    for _ln, comment in src.comments:
        m = _RANGE_RE.match(comment)
        if m is not None and m.group(1) in coding and m.group(1) not in ranges:
            ranges[m.group(1)] = [float(m.group(2)), float(m.group(3))]
    model: dict[str, Any] = {"inputs": inputs, "coding": {v: coding[v] for v in inputs}}
    if ranges:
        model["ranges"] = {v: ranges[v] for v in inputs if v in ranges}
    model["responses"] = responses
    model["terms"] = {r: terms[r] for r in responses}
    return name, model


_DERIVED_RE = re.compile(rf"^(\w+)\s*=\s*(\w+)\s*-\s*({NUM})$")
_CLAMP_RE = re.compile(r"^(\w+)\s*\(\s*(\w+)\s*<\s*0\s*\)\s*=\s*0$")
_ZEROS_RE = re.compile(r"^(\w+)\s*=\s*zeros\s*\(.*\)$")
_NEGATE_RE = re.compile(r"^(\w+)\s*=\s*-\s*(?:1\s*\.?\*\s*)?(\w+)$")


def parse_rotor_model(src: Source) -> dict[str, Any]:
    """NASA's isolated lift-rotor model file -> the database's ``rotor_model``."""
    outs, name, inputs, head = _header(src)
    if len(outs) != 1:
        raise src.error(f"the rotor model returns one matrix, not {outs}", head.line)
    out = outs[0]
    derived: dict[str, str] = {}
    zeros: list[str] = []
    negate: set[str] = set()
    terms: dict[str, list[Term]] = {}
    order: list[str] | None = None
    stmts = src.stmts[1:]

    def variable(n: str) -> str | None:
        return n if n in inputs or n in derived else None

    i = 0
    while i < len(stmts):
        st = stmts[i]
        text = st.text
        i += 1
        if _SKIP_RE.match(text):
            continue
        m = _DERIVED_RE.match(text)
        if m is not None and m.group(2) in inputs and i < len(stmts):
            c = _CLAMP_RE.match(stmts[i].text)
            if c is not None and c.group(1) == m.group(1) and c.group(2) == m.group(1):
                if m.group(1) in inputs or m.group(1) in derived:
                    raise src.error(f"'{m.group(1)}' is defined twice", st.line)
                derived[m.group(1)] = f"max({m.group(2)} - {float(m.group(3))!r}, 0)"
                i += 1
                continue
        m = _ZEROS_RE.match(text)
        if m is not None:
            if m.group(1) != out:
                zeros.append(m.group(1))
            continue
        m = _OUTPUT_RE.match(text)
        if m is not None and m.group(1) == out:
            order = _names(m.group(2))
            continue
        m = _NEGATE_RE.match(text)
        if m is not None and m.group(1) == m.group(2):
            if m.group(1) not in terms:
                raise src.error(f"'{m.group(1)}' is negated before it is defined", st.line)
            negate ^= {m.group(1)}
            continue
        m = _ASSIGN_RE.match(text)
        if m is not None:
            resp = m.group(1)
            if resp in inputs or resp in derived or resp == out or resp in terms or resp in zeros:
                raise src.error(f"unexpected assignment to '{resp}'", st.line)
            terms[resp] = parse_polynomial(st, m.end(), variable, "an input or spline variable of the rotor model")
            continue
        raise src.error(f"unrecognised statement {text[:60]!r}", st.line)
    last = src.stmts[-1].line
    if order is None:
        raise src.error(f"no output line '{out} = [...]'", last)
    unknown = [r for r in order if r not in terms and r not in zeros]
    if unknown:
        raise src.error(f"the outputs {unknown} are neither polynomials nor zeros", last)
    return {
        "name": name,
        "inputs": inputs,
        "derived": derived,
        "responses": [r for r in order if r in terms],
        "zero_responses": [r for r in order if r in zeros],
        "negate_after_sum": [r for r in order if r in negate],
        "terms": {r: terms[r] for r in order if r in terms},
    }


def parse_pusher_model(src: Source) -> dict[str, Any]:
    """NASA's pusher-propeller model file -> ``{"CT": {"Jx2", "const"}, "CQ": {...}}`` (limits added later)."""
    outs, _name, inputs, head = _header(src)
    if sorted(outs) != ["CQ", "CT"] or len(inputs) != 1:
        raise src.error(f"expected 'function [CT,CQ]=NAME(Jx)', found outputs {outs} and inputs {inputs}", head.line)
    jx = inputs[0]
    result: dict[str, dict[str, float]] = {}
    for st in src.stmts[1:]:
        if _SKIP_RE.match(st.text):
            continue
        m = _ASSIGN_RE.match(st.text)
        if m is None or m.group(1) not in outs:
            raise src.error(f"unrecognised statement {st.text[:60]!r}", st.line)
        if m.group(1) in result:
            raise src.error(f"'{m.group(1)}' is defined twice", st.line)
        block = {"Jx2": 0.0, "const": 0.0}
        for coef, factors in parse_polynomial(st, m.end(), lambda n: n if n == jx else None, f"the input '{jx}'"):
            if factors == []:
                block["const"] += coef
            elif factors == [[jx, 2]]:
                block["Jx2"] += coef
            else:
                raise src.error(f"'{m.group(1)}' has a term {factors} that is not of the form a*{jx}^2 + b", st.line)
        result[m.group(1)] = block
    for k in ("CT", "CQ"):
        if k not in result:
            raise src.error(f"no '{k} = ...' line", src.stmts[-1].line)
    return {"CT": result["CT"], "CQ": result["CQ"]}


_LIMIT_RE = re.compile(rf"^\w+\s*=\s*check_fac_limits\s*\(\s*(\w+)\s*,\s*({_SNUM})\s*,\s*({_SNUM})\s*,")


def parse_pusher_limits(src: Source) -> tuple[list[float], int]:
    """The ``Jx`` clip of the pusher branch (``pk==9``) of ``LpC_Iso_PropFM.m``; returns (limits, line)."""
    in_pusher = False
    for st in src.stmts:
        if re.search(r"\bpk\s*==\s*9\b", st.text):
            in_pusher = True
            continue
        if in_pusher:
            m = _LIMIT_RE.match(st.text)
            if m is not None and m.group(1) == "Jx":
                return [float(m.group(2)), float(m.group(3))], st.line
    raise src.error("no 'Jx=check_fac_limits(Jx, lo, hi, ...)' in the pusher branch (pk==9)", src.stmts[-1].line if src.stmts else 1)


_CASE_RE = re.compile(r"^case\s+(.+)$")
_CALL_RE = re.compile(r"^\[\s*(\w+)\s*\]\s*=\s*(\w+)\s*\(")
_BOUND_RE = re.compile(r"^u\s*(<|>=)\s*(.+)$")
_QUINTIC = "w1=6*wx.^5-15*wx.^4+10*wx.^3"


def parse_schedule(src: Source, models: Mapping[str, Any]) -> dict[str, Any]:
    """A ``*_GlobalModel_L.m`` blend -> ``{"variable": "u", "weight": "quintic", "models": [...], "breakpoints": [...]}``."""
    cases: list[tuple[int, float | None, float | None, list[str]]] = []
    quintic = False
    for st in src.stmts:
        m = _CASE_RE.match(st.text)
        if m is not None:
            lo = hi = None
            for part in m.group(1).split("&&"):
                b = _BOUND_RE.match(part.strip())
                if b is None:
                    raise src.error(f"a case must bound u as 'u<(...)' and/or 'u>=(...)', not {part.strip()!r}", st.line)
                try:
                    val = arith(b.group(2))
                except (ValueError, SyntaxError, ZeroDivisionError):
                    raise src.error(f"cannot evaluate the bound {b.group(2).strip()!r}", st.line) from None
                if b.group(1) == "<":
                    hi = val
                else:
                    lo = val
            cases.append((st.line, lo, hi, []))
            continue
        m = _CALL_RE.match(st.text)
        if m is not None and cases and m.group(2) != "zeros":
            if m.group(2) not in models:
                raise src.error(f"the case calls '{m.group(2)}', which is not a model file in {MODELS_DIR}", st.line)
            cases[-1][3].append(m.group(2))
            continue
        if st.text.replace(" ", "") == _QUINTIC:
            quintic = True
    if len(cases) < 2:
        raise src.error(f"expected 'case u<(...)' blocks selecting models, found {len(cases)}", src.stmts[-1].line if src.stmts else 1)
    if not quintic:
        raise src.error(f"the blend weight is not the quintic '{_QUINTIC}' the database format describes", src.stmts[-1].line)
    # case 0: u < B0 -> [M0]; case i: B(i-1) <= u < B(i) -> [M(i-1), M(i)]; last: u >= B(K-1) -> [M(K-1)]
    line0, lo0, hi0, calls0 = cases[0]
    if lo0 is not None or hi0 is None or len(calls0) != 1:
        raise src.error("the first case must be 'u<(B0)' and call one model", line0)
    names = [calls0[0]]
    bps = [hi0]
    for line, lo, hi, calls in cases[1:-1]:
        if lo != bps[-1] or hi is None or len(calls) != 2 or calls[0] != names[-1]:
            raise src.error(f"expected 'u>=({bps[-1]}) && u<(...)' blending '{names[-1]}' with the next model", line)
        if not hi > lo:
            raise src.error(f"the case's bounds {lo} and {hi} are not increasing", line)
        names.append(calls[1])
        bps.append(hi)
    line, lo, hi, calls = cases[-1]
    if lo != bps[-1] or hi is not None or calls != [names[-1]]:
        raise src.error(f"the last case must be 'u>=({bps[-1]})' calling '{names[-1]}' alone", line)
    return {"variable": "u", "weight": "quintic", "models": names, "breakpoints": bps}

