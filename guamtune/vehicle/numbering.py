"""The one place where GUAM's engine order and the paper's rotor numbering meet.

Paper (and polynomial-model) numbering N1..N9: odd N front row, even N rear row, N9 the pusher.
GUAM engine order n1..n9: 1-4 front row left to right, 5-8 rear row left to right, 9 pusher.
``N1=n1, N2=n5, N3=n2, N4=n6, N5=n3, N6=n7, N7=n4, N8=n8, N9=n9`` (MODEL.md), so rotor N7, the paper's
faulty rotor, is the front-right outer rotor, engine 4.  The tables of GUAM's conventions (engine order,
surfaces, ganging) are :mod:`guamtune.io.guam_conventions`, which the importer writes from.
"""

from __future__ import annotations

import numpy as np

from guamtune.io.guam_conventions import ENGINE_INDEX_OF_PAPER, GANG_MATRIX, GANGED_SURFACE_NAMES, SURFACE_NAMES

PAPER_ROTOR_NAMES = tuple(f"N{k}" for k in range(1, 10))
#: The 13 effector commands of trim, LPV and controllers, in this order.
EFFECTOR_NAMES = PAPER_ROTOR_NAMES + GANGED_SURFACE_NAMES


def engine_to_paper(n_engine: np.ndarray) -> np.ndarray:
    """Reorder propulsor values (last axis, 9 entries) from GUAM engine order to paper order."""
    return np.asarray(n_engine)[..., ENGINE_INDEX_OF_PAPER]


def gang_surfaces(ganged: np.ndarray) -> np.ndarray:
    """``[flap, aileron, elevator, rudder]`` (last axis) -> the 5 physical surface deflections."""
    return np.asarray(ganged) @ GANG_MATRIX.T

