"""The 14 physical effectors, their nominal limits, and faults on them, as tables for the plant's kernels.

Physical effector order (the plant's actuator states and logged outputs): rotors N1..N9 (paper order,
rad/s), then ``left_aileron, right_aileron, left_elevator, right_elevator, rudder`` (rad).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from guamtune.errors import GuamtuneInputError
from guamtune.vehicle.config import ActuatorConfig
from guamtune.vehicle.numbering import PAPER_ROTOR_NAMES, SURFACE_NAMES

PHYSICAL_EFFECTOR_NAMES = PAPER_ROTOR_NAMES + SURFACE_NAMES
N_ROTORS = len(PAPER_ROTOR_NAMES)
N_SURFACES = len(SURFACE_NAMES)
N_EFFECTORS = len(PHYSICAL_EFFECTOR_NAMES)
FAULT_KINDS = ("scale", "prescale", "stuck", "limits", "bias", "effectiveness")

# Columns of the fault table (N_EFFECTORS, N_FAULT_COLUMNS): for each kind its start and stop times (a start
# of +inf means "no such fault"; active while start <= t < stop; the stop column follows the start column, as
# the kernels read it) and its parameters.
(F_SCALE_T0, F_SCALE_T1, F_SCALE, F_PRESCALE_T0, F_PRESCALE_T1, F_PRESCALE, F_STUCK_T0, F_STUCK_T1, F_STUCK_VALUE,
 F_LIMIT_T0, F_LIMIT_T1, F_LO, F_HI, F_RATE, F_BIAS_T0, F_BIAS_T1, F_BIAS, F_EFFECTIVENESS_T0, F_EFFECTIVENESS_T1,
 F_EFFECTIVENESS) = range(20)
N_FAULT_COLUMNS = 20
#: Each kind's (start, stop) columns.
FAULT_TIME_COLUMNS = {"scale": (F_SCALE_T0, F_SCALE_T1), "prescale": (F_PRESCALE_T0, F_PRESCALE_T1),
                      "stuck": (F_STUCK_T0, F_STUCK_T1), "limits": (F_LIMIT_T0, F_LIMIT_T1),
                      "bias": (F_BIAS_T0, F_BIAS_T1), "effectiveness": (F_EFFECTIVENESS_T0, F_EFFECTIVENESS_T1)}


@dataclass(frozen=True)
class Fault:
    """A fault on one physical effector, active from ``start_time_s`` until ``stop_time_s`` (default: never ends).

    Values are in the effector's units: rad/s (rate limit rad/s^2) for propulsors, rad (rate limit rad/s)
    for surfaces.  The kinds, in GUAM's terms (``SimPar.Value.Fail``: its failure types ``FailInit`` and the
    parameters they read, as in its ``Challenge_Problems`` failure data):

    ============ =========================================== =================================================
    kind         GUAM                                        here
    ============ =========================================== =================================================
    ``scale``    3 Post-Scale (``PostScale``); 8 Control     output = ``factor`` x the actuator's output,
                 Reversal = post-scale ``factor: -1``        any finite factor; negative (reversal) on
                                                             surfaces only, as GUAM's reversal
    ``prescale`` 2 Pre-Scale (``PreScale``)                  command x ``factor`` before the actuator; its
                                                             limits and rate limit act on the scaled command
    ``stuck``    1 Hold Last                                 the actuator frozen at its position at the start
                                                             (or at ``value``); on release it moves on from
                                                             there through its dynamics
    ``limits``   4 Pos Limits (``LwrPlim``, ``UpPlim``),     new position limits ``lower``/``upper`` (on the
                 5 Rate Limits (``LwrRlim``, ``UpRlim``)     command and the output) and/or ``rate_limit``;
                                                             None keeps the nominal one
    ``bias``     ``PosBias`` (6 Generic)                     ``offset`` added to the actuator's position,
                                                             within the position limits, before the post-scale
    ``effectiveness`` (none; rotors N1..N9 only)             the rotor turns at its actuator's speed (measured,
                                                             logged, in the gyroscopic terms) but makes
                                                             ``factor`` (0..1) of its forces and moments: a
                                                             fault no sensor shows
    ============ =========================================== =================================================

    On one effector: output = ``scale`` x clip(position + ``offset``, limits), position the actuator's state
    driven by clip(``prescale`` x command, limits) (held while ``stuck``).  A propulsor's factors must be >= 0:
    a rotor does not turn backwards (GUAM applies control reversal to aero surfaces only), and its output never
    goes below its lower limit (0).

    ``effectiveness``: the vehicle models are whole-vehicle (NASA's polynomial model has no per-rotor force), so
    the aerodynamics see the rotor at the equivalent speed ``sqrt(factor) x`` its output.  Thrust and torque go as
    N^2 at a given advance ratio, so this is exact for a rotor in still air (hover); in forward flight lowering N
    raises the advance ratio, and the model's advance-ratio terms then make the forces differ from ``factor`` x
    the healthy ones.  An equivalent speed below 550 RPM at low airspeed leaves the polynomial model's domain
    (the run stops there unless ``vehicle.slow_rotor_blending``).
    """

    effector: str
    kind: str
    start_time_s: float = 0.0
    factor: float = 1.0
    value: float | None = None
    lower: float | None = None
    upper: float | None = None
    rate_limit: float | None = None
    offset: float = 0.0
    stop_time_s: float = math.inf

    def __post_init__(self) -> None:
        where = f"fault on '{self.effector}'"
        if self.effector not in PHYSICAL_EFFECTOR_NAMES:
            raise GuamtuneInputError(
                f"{where}: unknown effector (physical effectors: {', '.join(PHYSICAL_EFFECTOR_NAMES)})."
            )
        if self.kind not in FAULT_KINDS:
            raise GuamtuneInputError(f"{where}: unknown kind '{self.kind}' (kinds: {', '.join(FAULT_KINDS)}).")
        if not math.isfinite(self.start_time_s) or self.start_time_s < 0.0:
            raise GuamtuneInputError(f"{where}: start_time_s must be a finite time >= 0, got {self.start_time_s}.")
        if math.isnan(self.stop_time_s) or not self.stop_time_s > self.start_time_s:
            raise GuamtuneInputError(
                f"{where}: stop_time_s ({self.stop_time_s}) must be after start_time_s ({self.start_time_s})."
            )
        if self.kind in ("scale", "prescale"):
            if not math.isfinite(self.factor):
                raise GuamtuneInputError(f"{where}: a {self.kind} factor must be finite, got {self.factor}.")
            if self.factor < 0.0 and self.index < N_ROTORS:
                raise GuamtuneInputError(
                    f"{where}: a propulsor's {self.kind} factor must be >= 0, got {self.factor} (a rotor does not "
                    "turn backwards; control reversal, factor -1, is for the surfaces)."
                )
        if self.kind == "effectiveness":
            if self.index >= N_ROTORS:
                raise GuamtuneInputError(f"{where}: an effectiveness fault is for the rotors "
                                         f"({', '.join(PAPER_ROTOR_NAMES)}) only; on a surface use 'scale'.")
            if not 0.0 <= self.factor <= 1.0:
                raise GuamtuneInputError(f"{where}: an effectiveness factor must be in [0, 1], got {self.factor}.")
        if self.kind == "stuck" and self.value is not None and not math.isfinite(self.value):
            raise GuamtuneInputError(f"{where}: a stuck value must be finite, got {self.value}.")
        if self.kind == "bias" and not math.isfinite(self.offset):
            raise GuamtuneInputError(f"{where}: a bias offset must be finite, got {self.offset}.")
        if self.kind == "limits":
            if self.lower is None and self.upper is None and self.rate_limit is None:
                raise GuamtuneInputError(f"{where}: a limits fault needs lower, upper or rate_limit.")
            if self.rate_limit is not None and not (math.isfinite(self.rate_limit) and self.rate_limit > 0.0):
                raise GuamtuneInputError(f"{where}: rate_limit must be finite and > 0, got {self.rate_limit}.")
            if self.lower is not None and self.upper is not None and not self.lower < self.upper:
                raise GuamtuneInputError(f"{where}: lower ({self.lower}) must be below upper ({self.upper}).")

    @property
    def index(self) -> int:
        """Position of the effector in the physical order."""
        return PHYSICAL_EFFECTOR_NAMES.index(self.effector)


def nominal_limit_table(actuators: ActuatorConfig) -> np.ndarray:
    """(N_EFFECTORS, 3) position limits (lower, upper) and rate limits (rad/s for surfaces, rad/s^2 for
    propulsors) of the healthy effectors."""
    table = np.empty((N_EFFECTORS, 3))
    table[: N_ROTORS - 1] = (*actuators.rotor_speed_limit_rad_s, actuators.rotor_accel_limit_rad_s2)
    table[N_ROTORS - 1] = (*actuators.pusher_speed_limit_rad_s, actuators.rotor_accel_limit_rad_s2)
    table[N_ROTORS:] = (*actuators.surface_limit_rad, actuators.surface_rate_limit_rad_s)
    return table


def fault_table(faults: tuple[Fault, ...], nominal: np.ndarray) -> np.ndarray:
    """(N_EFFECTORS, N_FAULT_COLUMNS) fault table for the kernels; limits left open by a fault are filled from
    ``nominal``."""
    table = np.full((N_EFFECTORS, N_FAULT_COLUMNS), np.nan)
    for t0, t1 in FAULT_TIME_COLUMNS.values():
        table[:, t0] = table[:, t1] = np.inf
    table[:, [F_SCALE, F_PRESCALE, F_EFFECTIVENESS]] = 1.0
    table[:, F_BIAS] = 0.0
    table[:, [F_LO, F_HI, F_RATE]] = nominal
    seen: set[tuple[str, str]] = set()
    for f in faults:
        if (f.effector, f.kind) in seen:
            raise GuamtuneInputError(f"fault on '{f.effector}': more than one '{f.kind}' fault on the same effector.")
        seen.add((f.effector, f.kind))
        j = f.index
        t0, t1 = FAULT_TIME_COLUMNS[f.kind]
        table[j, t0], table[j, t1] = f.start_time_s, f.stop_time_s
        if f.kind == "scale":
            table[j, F_SCALE] = f.factor
        elif f.kind == "prescale":
            table[j, F_PRESCALE] = f.factor
        elif f.kind == "bias":
            table[j, F_BIAS] = f.offset
        elif f.kind == "effectiveness":
            table[j, F_EFFECTIVENESS] = f.factor
        elif f.kind == "stuck":
            table[j, F_STUCK_VALUE] = np.nan if f.value is None else f.value
        else:
            for col, v in ((F_LO, f.lower), (F_HI, f.upper), (F_RATE, f.rate_limit)):
                if v is not None:
                    table[j, col] = v
            if not table[j, F_LO] < table[j, F_HI]:
                raise GuamtuneInputError(
                    f"fault on '{f.effector}': limits [{table[j, F_LO]}, {table[j, F_HI]}] are empty."
                )
    return table
