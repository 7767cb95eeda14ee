"""What a controller knows of faults: one parameter, ``fault_knowledge``, of every controller kind.

- ``none``: told nothing (the paper's baseline RSLQR; the MPC keeps its nominal model);
- ``measured``: what the vehicle's sensors show: each rotor's effectiveness is its measured speed over its last
  command, filtered (``RotorMonitor``); the RSLQR divides its rotor commands by it, the MPC scales its model's
  columns of B (and maps the bounds) as for a declared fault, at a model refresh;
- ``declared``: the scenario's faults as an oracle (which effector, the exact factor, start and stop times).

A rotor's ``effectiveness`` fault (at its commanded speed, a fraction of its forces) is invisible to ``measured``:
the speed is what the sensors show; ``declared`` knows it as a ``scale`` of its column of B.

``estimated`` (an estimator of the effectiveness from the vehicle's motion) is announced, not implemented: it is
rejected as such.  Surfaces are not monitored: near zero deflection their output over command is ill-conditioned,
and the models' surface inputs are ganged (the five physical surfaces drive four inputs).
"""

from __future__ import annotations

import numpy as np

from guamtune.control.parameters import Parameter
from guamtune.errors import GuamtuneInputError

FAULT_KNOWLEDGE_MODES = ("none", "measured", "declared")
PLANNED_MODES = ("estimated",)
DEFAULT_FAULT_KNOWLEDGE = "measured"

#: The shared key of every controller kind's mapping.
FAULT_KNOWLEDGE = Parameter(
    "fault_knowledge", "choice", default=DEFAULT_FAULT_KNOWLEDGE, choices=FAULT_KNOWLEDGE_MODES,
    planned=PLANNED_MODES,
    doc="what it knows of faults: none, measured (rotor speeds over commands), declared (the scenario's, an oracle)")


def check_fault_knowledge(mode: str, where: str) -> str:
    """``mode`` when it is a fault-knowledge mode, else bad input naming ``where`` (an option or a key)."""
    if mode in PLANNED_MODES:
        raise GuamtuneInputError(f"{where}: fault knowledge '{mode}' is not implemented yet "
                                 f"(use one of {', '.join(FAULT_KNOWLEDGE_MODES)}).")
    if mode not in FAULT_KNOWLEDGE_MODES:
        raise GuamtuneInputError(f"{where}: must be one of {', '.join(FAULT_KNOWLEDGE_MODES)}, got '{mode}'.")
    return mode


class RotorMonitor:
    """Each rotor's effectiveness as the sensors show it: measured speed over the last command (rotors commanded
    above ``MIN_COMMAND_RAD_S`` only; the ratio clipped to [``FLOOR``, 1]), filtered by
    ``e <- (1 - GAIN) e + GAIN ratio`` (a time constant of about three samples)."""

    MIN_COMMAND_RAD_S = 10.0
    FLOOR = 0.05
    GAIN = 0.3
    #: An effectiveness within this of 1 is nominal (``faulted``): a nominal flight keeps the nominal model.
    TOLERANCE = 0.05

    def __init__(self, n_rotors: int = 9):
        self.effectiveness = np.ones(n_rotors)

    def reset(self) -> None:
        self.effectiveness[:] = 1.0

    def update(self, last_command: np.ndarray | None, measured: np.ndarray, unseen: slice | None = None) -> None:
        """Take one sample: ``last_command`` (the rotor commands of the previous sample, None at the first) and
        the measured rotor speeds now; rotors in ``unseen`` (stopped or spinning up) count as nominal."""
        if last_command is None:
            return
        n = len(self.effectiveness)
        cmd = np.asarray(last_command)[:n]
        seen = cmd > self.MIN_COMMAND_RAD_S
        if unseen is not None:
            self.effectiveness[unseen] = 1.0
            seen[unseen] = False
        ratio = np.clip(np.asarray(measured)[:n] / np.where(seen, cmd, 1.0), self.FLOOR, 1.0)
        self.effectiveness[seen] = (1.0 - self.GAIN) * self.effectiveness[seen] + self.GAIN * ratio[seen]

    def faulted(self) -> dict[int, float]:
        """The rotors whose effectiveness is below 1 by more than ``TOLERANCE``, with it, by index."""
        return {int(i): float(self.effectiveness[i])
                for i in np.flatnonzero(self.effectiveness < 1.0 - self.TOLERANCE)}
