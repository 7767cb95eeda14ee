"""Compile NASA's polynomial database (JSON) into flat arrays the numba kernels evaluate.

A response surface is a sum of terms ``coef * prod(x_cv[var] ** power)``.  All models are packed into
one table: for model ``m`` and response ``r`` the terms are ``term_start[m, r] .. term_start[m, r+1]``;
term ``t`` is ``coef[t] * prod_f pw[term_index[t, f]]`` where ``pw`` is the table of powers of the coded
variables, flattened as ``pw[var * (MAX_POWER + 1) + power]`` (unused factors point at ``pw[0] = 1``).
Fixed-width factor rows keep the kernel's inner loop free of branches.  Variables live in fixed slots of one input vector (``STATIC_SLOTS`` for the
aero models, ``ROTOR_SLOTS`` for the isolated lift-rotor model) so every model reads the same vector.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from guamtune.errors import GuamDataError

#: Slots of the static-aero input vector: velocities in knots, angles in degrees, rotor speeds in RPM.
STATIC_SLOTS = ("u", "v", "w", "Beta", "Alpha", "LA", "RA", "LE", "RE", "RUD",
                "N1", "N2", "N3", "N4", "N5", "N6", "N7", "N8", "N9", "n9oV")
SLOT = {name: i for i, name in enumerate(STATIC_SLOTS)}
#: The six responses used, in the order of each model family.
FORCE_RESPONSES = ("Faxial", "Fside", "Fnormal", "Mroll", "Mpitch", "Myaw")
COEF_RESPONSES = ("CFx", "CFy", "CFz", "CMx", "CMy", "CMz")
#: Slots of the isolated lift-rotor model; the last two are its derived ``max(var - c, 0)`` variables.
ROTOR_SLOTS = ("Jx", "Jz", "Mtip", "Mtip_0p3", "Jz_0p2")
ROTOR_RESPONSES = ("C_Tx", "C_Ty", "C_Tz", "C_Qx", "C_Qy", "C_Qz")

#: Highest power of a variable in any term (the kernels tabulate powers up to it).
MAX_POWER = 6

_DERIVED = re.compile(r"^\s*max\(\s*([A-Za-z_]\w*)\s*-\s*([0-9.eE+-]+)\s*,\s*0\s*\)\s*$")


@dataclass(frozen=True)
class TermTable:
    """Packed response surfaces (see module docstring)."""

    center: np.ndarray  # (M, NV)
    scale: np.ndarray  # (M, NV)
    term_start: np.ndarray  # (M, NR + 1) int64
    coef: np.ndarray  # (T,)
    term_index: np.ndarray  # (T, F) int64 into the flattened power table

    def as_tuple(self) -> tuple[np.ndarray, ...]:
        return (self.center, self.scale, self.term_start, self.coef, self.term_index)


def pack_models(
    models: Sequence[Mapping[str, Any]], responses: Sequence[Sequence[str]], slots: Sequence[str], names: Sequence[str]
) -> TermTable:
    """Pack ``models`` (JSON mappings) evaluating ``responses[m]`` over the variable ``slots``."""
    slot = {n: i for i, n in enumerate(slots)}
    nv, nr = len(slots), len(responses[0])
    center = np.zeros((len(models), nv))
    scale = np.ones((len(models), nv))
    term_start = np.zeros((len(models), nr + 1), dtype=np.int64)
    coef: list[float] = []
    index: list[list[int]] = []
    for m, (model, resp, name) in enumerate(zip(models, responses, names)):
        for var, (c, s) in model.get("coding", {}).items():
            if var not in slot:
                raise GuamDataError(f"model '{name}': coded variable '{var}' is not one the model can be given.")
            center[m, slot[var]] = float(c)
            scale[m, slot[var]] = float(s)
        for r, rname in enumerate(resp):
            term_start[m, r] = len(coef)
            for c, factors in model["terms"].get(rname, []):
                row = []
                for var, power in factors:
                    if var not in slot:
                        raise GuamDataError(f"model '{name}': response '{rname}' uses unknown variable '{var}'.")
                    if not 0 <= int(power) <= MAX_POWER:
                        raise GuamDataError(f"model '{name}': response '{rname}' has power {power} of '{var}' (at most {MAX_POWER}).")
                    row.append(slot[var] * (MAX_POWER + 1) + int(power))
                coef.append(float(c))
                index.append(row)
        term_start[m, nr] = len(coef)
    width = max(1, max((len(r) for r in index), default=1))
    term_index = np.zeros((len(index), width), dtype=np.int64)
    for t, row in enumerate(index):
        term_index[t, : len(row)] = row
    return TermTable(center=center, scale=scale, term_start=term_start,
                     coef=np.asarray(coef, dtype=float), term_index=term_index)


@dataclass(frozen=True)
class PolynomialTables:
    """Everything the polynomial kernels need, as arrays."""

    aero: TermTable
    hover_models: np.ndarray  # int64 indices into aero
    hover_breaks_kt: np.ndarray
    trans_models: np.ndarray
    trans_breaks_kt: np.ndarray
    cruise_model: int
    glider_model: int
    rotor: TermTable
    rotor_derived: np.ndarray  # (2, 2): [source slot, offset] of Mtip_0p3 and Jz_0p2
    rotor_negate: np.ndarray  # (6,) +1/-1 applied after summing
    pusher: np.ndarray  # [CT_Jx2, CT_const, CQ_Jx2, CQ_const, Jx_lo, Jx_hi]
    # geometry, GUAM engine order (the kernel reproduces GUAM's mixing of numberings)
    hub_matrix: np.ndarray  # (9, 3, 3) body -> hub
    arm_ft: np.ndarray  # (9, 3) propulsor position minus CG
    diameter_ft: np.ndarray  # (9,)
    spin: np.ndarray  # (9,)
    # reference geometry and airframe damping [Cyp, Clp, Cnp, Cxq, Czq, Cmq, Cyr, Clr, Cnr]
    ref: np.ndarray  # [S, cbar, b]
    damping: np.ndarray
    #: The optional model extension ``vehicle.slow_rotor_blending`` (``kernels.static``); off is NASA's model.
    slow_rotor_blending: bool = False
    #: The optional model extension ``vehicle.rearward_hold_kt`` (``kernels.forces_moments_full``); 0 is NASA's model.
    rearward_hold_kt: float = 0.0

    def as_tuple(self) -> tuple[Any, ...]:
        """The ``params`` tuple of the kernels (the kernels index it by position)."""
        return (
            *self.aero.as_tuple(),
            self.hover_models, self.hover_breaks_kt, self.trans_models, self.trans_breaks_kt,
            # the static model's switches (P[9]): its cruise and glider models, the slow-rotor blending (0/1)
            np.array([self.cruise_model, self.glider_model, int(self.slow_rotor_blending)], dtype=np.int64),
            *self.rotor.as_tuple(), self.rotor_derived, self.rotor_negate, self.pusher,
            self.hub_matrix, self.arm_ft, self.diameter_ft, self.spin, self.ref, self.damping,
            np.array([self.rearward_hold_kt], dtype=float),  # P[24]: the rearward hold (kt), 0 when off
            hub_groups(self.hub_matrix),  # P[25]
        )


def hub_groups(hub_matrix: np.ndarray) -> np.ndarray:
    """Per propulsor, the first one with its hub matrix bit for bit (rotors mounted alike share flow angles)."""
    flat = [m.tobytes() for m in np.asarray(hub_matrix, dtype=float)]
    return np.array([flat.index(m) for m in flat], dtype=np.int64)


DAMPING_KEYS = ("Cyp", "Clp", "Cnp", "Cxq", "Czq", "Cmq", "Cyr", "Clr", "Cnr")


def compile_tables(polynomial: Mapping[str, Any], vehicle: Mapping[str, Any]) -> PolynomialTables:
    """Build the kernel tables from the two database files (already validated)."""
    from guamtune.vehicle.config import hub_rotation

    models = polynomial["models"]
    names = list(models)
    index = {n: i for i, n in enumerate(names)}

    def responses_of(name: str) -> tuple[str, ...]:
        resp = models[name]["responses"]
        if resp[:6] == list(FORCE_RESPONSES):
            return FORCE_RESPONSES
        if resp[:6] == list(COEF_RESPONSES):
            return COEF_RESPONSES
        raise GuamDataError(f"model '{name}': responses {resp[:6]} are neither forces nor coefficients.")

    aero = pack_models([models[n] for n in names], [responses_of(n) for n in names], STATIC_SLOTS, names)
    sched = polynomial["schedules"]

    def schedule(name: str) -> tuple[np.ndarray, np.ndarray]:
        s = sched[name]
        return (np.array([index[m] for m in s["models"]], dtype=np.int64),
                np.asarray(s.get("breakpoints", []), dtype=float))

    hov_m, hov_b = schedule("hover")
    tr_m, tr_b = schedule("transition")

    rm = polynomial["rotor_model"]
    derived = np.zeros((2, 2))
    for j, dname in enumerate(ROTOR_SLOTS[3:]):
        match = _DERIVED.match(rm["derived"][dname])
        if match is None:
            raise GuamDataError(f"rotor_model.derived.{dname}: cannot read '{rm['derived'][dname]}' (expected 'max(VAR - c, 0)').")
        derived[j] = (ROTOR_SLOTS.index(match.group(1)), float(match.group(2)))
    rotor = pack_models([rm], [ROTOR_RESPONSES], ROTOR_SLOTS, [rm.get("name", "rotor_model")])
    negate = np.array([-1.0 if r in rm.get("negate_after_sum", []) else 1.0 for r in ROTOR_RESPONSES])
    pm = polynomial["pusher_model"]
    pusher = np.array([pm["CT"]["Jx2"], pm["CT"]["const"], pm["CQ"]["Jx2"], pm["CQ"]["const"], *pm["Jx_limits"]], dtype=float)

    prop = vehicle["propulsors"]
    loc = np.asarray(prop["location"], dtype=float).T
    ori = np.deg2rad(np.asarray(prop["orientation_roll_pitch_yaw_deg"], dtype=float)).T
    cg = np.asarray(vehicle["cg_body"], dtype=float)
    return PolynomialTables(
        aero=aero,
        hover_models=hov_m, hover_breaks_kt=hov_b, trans_models=tr_m, trans_breaks_kt=tr_b,
        cruise_model=index[sched["cruise"]["models"][0]], glider_model=index[sched["glider"]["models"][0]],
        rotor=rotor, rotor_derived=derived, rotor_negate=negate, pusher=pusher,
        hub_matrix=np.array([hub_rotation(*o) for o in ori]),
        arm_ft=loc - cg,
        diameter_ft=np.asarray(prop["diameter"], dtype=float),
        spin=np.asarray(prop["spin"], dtype=float),
        ref=np.array([vehicle["wing_area"], vehicle["mean_chord"], vehicle["span"]], dtype=float),
        damping=np.array([vehicle["glider_damping"][k] for k in DAMPING_KEYS], dtype=float),
    )
