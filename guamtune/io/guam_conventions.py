"""GUAM's fixed conventions, which no GUAM file states: the engine order against the paper's rotor numbering,
the order of the physical surfaces and their ganging (MODEL.md).

They sit here, below the vehicle models, because the importer writes them into ``lift_cruise.json``;
:mod:`guamtune.vehicle.numbering` applies them.
"""

from __future__ import annotations

import numpy as np

#: ``ENGINE_INDEX_OF_PAPER[k]`` is the 0-based engine index of paper rotor N(k+1).
ENGINE_INDEX_OF_PAPER = np.array([0, 4, 1, 5, 2, 6, 3, 7, 8], dtype=np.int64)

SURFACE_NAMES = ("left_aileron", "right_aileron", "left_elevator", "right_elevator", "rudder")
GANGED_SURFACE_NAMES = ("flap", "aileron", "elevator", "rudder")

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
