"""The one place where GUAM's engine order and the paper's rotor numbering meet.

Paper (and polynomial-model) numbering N1..N9: odd N front row, even N rear row, N9 the pusher.
GUAM engine order n1..n9: 1-4 front row left to right, 5-8 rear row left to right, 9 pusher.
``N1=n1, N2=n5, N3=n2, N4=n6, N5=n3, N6=n7, N7=n4, N8=n8, N9=n9`` (MODEL.md), so rotor N7, the paper's
faulty rotor, is the front-right outer rotor, engine 4.
"""

from __future__ import annotations

import numpy as np

#: ``ENGINE_INDEX_OF_PAPER[k]`` is the 0-based engine index of paper rotor N(k+1).
ENGINE_INDEX_OF_PAPER = np.array([0, 4, 1, 5, 2, 6, 3, 7, 8], dtype=np.int64)

PAPER_ROTOR_NAMES = tuple(f"N{k}" for k in range(1, 10))
SURFACE_NAMES = ("left_aileron", "right_aileron", "left_elevator", "right_elevator", "rudder")
GANGED_SURFACE_NAMES = ("flap", "aileron", "elevator", "rudder")
#: The 13 effector commands of trim, LPV and controllers, in this order.
EFFECTOR_NAMES = PAPER_ROTOR_NAMES + GANGED_SURFACE_NAMES

#: Ganged surface command -> the 5 physical surfaces (MODEL.md); rows: physical surface, columns: flap, aileron, elevator, rudder.
GANG_MATRIX = np.array(
    [
        [1.0, -1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]
)


def engine_to_paper(n_engine: np.ndarray) -> np.ndarray:
    """Reorder propulsor values (last axis, 9 entries) from GUAM engine order to paper order."""
    return np.asarray(n_engine)[..., ENGINE_INDEX_OF_PAPER]


def gang_surfaces(ganged: np.ndarray) -> np.ndarray:
    """``[flap, aileron, elevator, rudder]`` (last axis) -> the 5 physical surface deflections."""
    return np.asarray(ganged) @ GANG_MATRIX.T
