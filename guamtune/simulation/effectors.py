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
FAULT_KINDS = ("scale", "stuck", "limits")

# Columns of the fault table (N_EFFECTORS, 8); a start time of +inf means "no such fault".
F_SCALE_T0, F_SCALE, F_STUCK_T0, F_STUCK_VALUE, F_LIMIT_T0, F_LO, F_HI, F_RATE = range(8)
N_FAULT_COLUMNS = 8


@dataclass(frozen=True)
class Fault:
    """A fault on one physical effector, active from ``start_time_s`` on.

    Values are in the effector's units: rad/s (rate limit rad/s^2) for propulsors, rad (rate limit rad/s)
    for surfaces.

    - ``scale``: loss of authority; the effector's output is ``factor`` times what its actuator delivers
      (GUAM's post-scale failure: the rotor turns at ``factor`` x the commanded speed, and that is what is measured).
    - ``stuck``: held at ``value``, or at its output at the start time when ``value`` is None.
    - ``limits``: new position limits ``lower``/``upper`` and/or ``rate_limit``; None keeps the nominal one.
    """

    effector: str
    kind: str
    start_time_s: float = 0.0
    factor: float = 1.0
    value: float | None = None
    lower: float | None = None
    upper: float | None = None
    rate_limit: float | None = None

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
        if self.kind == "scale" and not (math.isfinite(self.factor) and self.factor >= 0.0):
            raise GuamtuneInputError(f"{where}: a scale factor must be finite and >= 0, got {self.factor}.")
        if self.kind == "stuck" and self.value is not None and not math.isfinite(self.value):
            raise GuamtuneInputError(f"{where}: a stuck value must be finite, got {self.value}.")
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
    """(N_EFFECTORS, 8) fault table for the kernels; limits left open by a fault are filled from ``nominal``."""
    table = np.full((N_EFFECTORS, N_FAULT_COLUMNS), np.nan)
    table[:, [F_SCALE_T0, F_STUCK_T0, F_LIMIT_T0]] = np.inf
    table[:, F_SCALE] = 1.0
    table[:, [F_LO, F_HI, F_RATE]] = nominal
    seen: set[tuple[str, str]] = set()
    for f in faults:
        if (f.effector, f.kind) in seen:
            raise GuamtuneInputError(f"fault on '{f.effector}': more than one '{f.kind}' fault on the same effector.")
        seen.add((f.effector, f.kind))
        j = f.index
        if f.kind == "scale":
            table[j, F_SCALE_T0], table[j, F_SCALE] = f.start_time_s, f.factor
        elif f.kind == "stuck":
            table[j, F_STUCK_T0] = f.start_time_s
            table[j, F_STUCK_VALUE] = np.nan if f.value is None else f.value
        else:
            table[j, F_LIMIT_T0] = f.start_time_s
            for col, v in ((F_LO, f.lower), (F_HI, f.upper), (F_RATE, f.rate_limit)):
                if v is not None:
                    table[j, col] = v
            if not table[j, F_LO] < table[j, F_HI]:
                raise GuamtuneInputError(
                    f"fault on '{f.effector}': limits [{table[j, F_LO]}, {table[j, F_HI]}] are empty."
                )
    return table
