"""Specialise the polynomial kernels to one database: straight-line numba code with the coefficients as literals.

The table-driven kernels in ``kernels.py`` evaluate any database; a response surface compiled to
straight-line code is several times faster (no index loads, common factors shared by the compiler).
This module writes a copy of ``kernels.py`` in which the blocks marked ``<specialised ...>`` are
replaced by generated code (the tables' accessors reading constants, the models as straight-line code),
into the user's cache directory (never the repository: it holds NASA's coefficients), keyed by a hash of
the database and of the kernel source, and imports it.  numba caches its machine code beside it, so the
cost of compiling is paid once per machine.
"""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
import json
import re
import sys
import types
from typing import Any, Mapping

from guamtune._jit import load_generated_module

from guamtune.vehicle.polynomial import kernels
from guamtune.vehicle.polynomial import tables as tables_module
from guamtune.vehicle.polynomial.tables import ROTOR_RESPONSES, ROTOR_SLOTS, PolynomialTables

GENERATOR_VERSION = "2"
_BLOCK = re.compile(r"# <specialised (\w+)>\n.*?# </specialised>\n", re.S)


def _product(coef: float, factors: list[tuple[int, int]], name: str) -> str:
    parts = [repr(float(coef))]
    for var, power in factors:
        parts.extend([f"{name}{var}"] * power)
    return "*".join(parts)


def _model_lines(table, m: int, load: str, store: str) -> list[str]:
    """Lines evaluating model ``m`` of ``table`` like ``kernels.eval_terms``: the coded variables ``x{v}`` from
    ``load.format(v)``, then each response into ``store.format(r)``."""
    stride = kernels.MAX_POWER + 1
    used = sorted({int(i) // stride for t in range(table.term_start[m, 0], table.term_start[m, -1])
                   for i in table.term_index[t] if int(i) % stride})
    lines = [f"    x{v} = ({load.format(v)} - {float(table.center[m, v])!r}) / {float(table.scale[m, v])!r}" for v in used]
    for r in range(table.term_start.shape[1] - 1):
        terms = []
        for t in range(table.term_start[m, r], table.term_start[m, r + 1]):
            factors = [(int(i) // stride, int(i) % stride) for i in table.term_index[t] if int(i) % stride]
            terms.append(_product(table.coef[t], factors, "x"))
        lines.append(f"    {store.format(r)} = {' + '.join(terms) if terms else '0.0'}")
    return lines


def _eval_aero_source(tables: PolynomialTables) -> str:
    n = tables.aero.term_start.shape[0]
    lines: list[str] = []
    for m in range(n):
        lines += ["@njit", f"def _aero_model_{m}(g, out):", *_model_lines(tables.aero, m, "g[{}]", "out[{}]"), ""]
    lines += ["", "@njit_inline", "def eval_aero(T, m, g, out):",
              '    """Model ``m`` at ``g``: straight-line code generated from the database."""']
    for m in range(n):
        lines.append(f"    {'if' if m == 0 else 'elif'} m == {m}:")
        lines.append(f"        _aero_model_{m}(g, out)")
    return "\n".join(lines) + "\n"


def _rotor_source(tables: PolynomialTables) -> str:
    (s0, c0), (s1, c1) = tables.rotor_derived
    neg = [float(x) for x in tables.rotor_negate]
    assert len(neg) == len(ROTOR_RESPONSES) and len(ROTOR_SLOTS) == 5
    lines = ["@njit_inline", "def rotor_coefficients(T, jx, jz, mtip):",
             '    """Isolated lift-rotor model ``(C_Tx, C_Ty, C_Tz, C_Qx, C_Qy, C_Qz)``: generated straight-line code."""',
             "    g0 = jx", "    g1 = jz", "    g2 = mtip",
             f"    g3 = max(g{int(s0)} - {float(c0)!r}, 0.0)",
             f"    g4 = max(g{int(s1)} - {float(c1)!r}, 0.0)",
             *_model_lines(tables.rotor, 0, "g{}", "o{}"),
             "    return " + ", ".join(f"-o{j}" if v < 0 else f"o{j}" for j, v in enumerate(neg))]
    return "\n".join(lines) + "\n"


def _tables_source(tables: PolynomialTables) -> str:
    """The accessors of ``kernels``' ``<specialised tables>`` block with the tables built in (``PARAMS``)."""
    def accessor(name: str, args: str, doc: str, *body: str) -> list[str]:
        return ["@njit_inline", f"def {name}({args}):", f'    """{doc}"""', *[f"    {b}" for b in body], "", ""]

    lines = accessor("tables_of", "P", "The run-time switches alone: the slow-rotor blending and the rearward hold (kt).",
                     "return P[9][2], P[24][0]")
    lines += accessor("slow_blending", "T", "The slow-rotor blending switch (0/1).", "return T[0]")
    lines += accessor("hold_kt", "T", "The rearward hold (kt), 0 when off.", "return T[1]")
    lines += accessor("fixed_wing_models", "T", "The cruise and glider models' indices.",
                      f"return {int(tables.cruise_model)}, {int(tables.glider_model)}")
    lines += accessor("schedule", "T, which", "The hover (0) or transition (1) schedule.",
                      "if which == 0:", "    return PARAMS[5], PARAMS[6]", "return PARAMS[7], PARAMS[8]")
    lines += accessor("propulsor_tables", "T", "Pusher model, hub matrices, arms, diameters, spins, hub groups.",
                      "return PARAMS[17], PARAMS[18], PARAMS[19], PARAMS[20], PARAMS[21], PARAMS[25]")
    lines += accessor("reference_geometry", "T", "``[S, cbar, b]``.", "return PARAMS[22]")
    lines += accessor("airframe_damping", "T", "The airframe damping derivatives.", "return PARAMS[23]")
    return "\n".join(lines).rstrip() + "\n"


def specialised_source(tables: PolynomialTables) -> str:
    """The source of ``kernels.py`` with its ``<specialised>`` blocks generated for ``tables``."""
    generated = {"tables": _tables_source(tables), "eval_aero": _eval_aero_source(tables),
                 "rotor_coefficients": _rotor_source(tables)}
    template = inspect.getsource(kernels)

    def replace(match: re.Match[str]) -> str:
        return generated[match.group(1)]

    source, count = _BLOCK.subn(replace, template)
    if count != len(generated):
        raise RuntimeError("kernels.py lost a <specialised> block")
    header = "# Generated by guamtune.vehicle.polynomial.codegen from a GUAM database; do not edit or commit.\n"
    bound = (
        "\n\n# The database's tables (``PolynomialTables.as_tuple()``, NASA's model), set by the loader before anything is\n"
        "# compiled; numba freezes them as constants.\n"
        "PARAMS = None\n\n\n"
        "@njit\n"
        "def forces_moments_bound(x, rotors, surfaces, rho, a, out):\n"
        '    """``forces_moments`` with the tables built in (NASA model, no extension): the cheapest call from Python."""\n'
        "    forces_moments(x, rotors, surfaces, rho, a, PARAMS, out)\n\n\n"
        "@njit\n"
        "def forces_moments_constant(x, rotors, surfaces, rho, a, switches, out):\n"
        '    """The plant\'s ``forces_moments`` with the tables built in; ``switches`` is ``(P[9],)``, whose entry 2 turns on\n'
        "    the slow-rotor blending.  Tables passed as run-time arrays cost a reference-count update of each of their 26\n"
        '    arrays on entering every kernel; constants cost none."""\n'
        "    st = np.empty(6)\n"
        "    return full_model(x, rotors, surfaces, rho, a, (switches[0][2], 0.0), out, st)\n"
    )
    return header + source + bound


def database_key(polynomial: Mapping[str, Any], vehicle: Mapping[str, Any]) -> str:
    """A hash of the database contents, the kernel source, the tables' derivation and the generator."""
    h = hashlib.sha256()
    h.update(json.dumps(polynomial, sort_keys=True).encode())
    h.update(json.dumps(vehicle, sort_keys=True).encode())
    h.update(inspect.getsource(kernels).encode())
    h.update(inspect.getsource(tables_module).encode())  # what the tables hold (e.g. hub_groups) shapes the code
    h.update(inspect.getsource(sys.modules[__name__]).encode())
    h.update(GENERATOR_VERSION.encode())
    return h.hexdigest()[:16]


def load_specialised(tables: PolynomialTables, key: str) -> types.ModuleType:
    """Import (writing it first if needed) the specialised kernel module for the database ``key``."""
    name = f"guamtune_polynomial_{key}"
    fresh = name not in sys.modules
    module = load_generated_module(name, specialised_source(tables)) if fresh else sys.modules[name]
    if fresh:  # NASA's model (the switches come at run time)
        module.PARAMS = dataclasses.replace(tables, slow_rotor_blending=False, rearward_hold_kt=0.0).as_tuple()
    return module
