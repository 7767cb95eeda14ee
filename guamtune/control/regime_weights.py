"""The MPC's regime-dependent weights: a weight's value at hover, in transition and wing-borne, blended on airspeed.

The paper's MPC kept about -27 deg of flap in cruise; it proposes a regime-dependent flap penalty.  Any output
weight ``w_X`` and any input weight (``k_a``, ``k_ra``, ``k_r``, ``k_rr``, and ``k_flap``: the flap's share of
``k_a``) may have a ``<name>_transition`` and a ``<name>_wing_borne`` value; the base value is the hover value.
Blended on the airspeed V with the rotor regime's own breakpoints (``guamtune.vehicle.regime``):

    V <= hover_end (90 ft/s)            the hover value
    hover_end .. fade_start (145)       half cosine from the hover to the transition value
    fade_start .. fade_end (160)        half cosine from the transition to the wing-borne value (1 - lift_fraction)
    V >= fade_end                       the wing-borne value

An unset transition value is the hover value, an unset wing-borne value the transition value; so a controller
file without these keys flies as before.  The regime values scale the base weight: a weight of base 0 has none.  The one exception: ``w_theta_wing_borne`` unset is 50 x ``w_theta``
(wing-borne, the flight path is held by pitch; see ``guamtune.control.mpc``).
"""

from __future__ import annotations

import math
import re
from typing import Sequence

import numpy as np

from guamtune.control.parameters import Parameter
from guamtune.vehicle.regime import RotorRegime

#: The regimes a weight may take another value in, after hover (the base value).
REGIMES = ("transition", "wing_borne")
#: ``w_theta_wing_borne`` unset: this factor times ``w_theta`` (see the module docstring).
WING_BORNE_THETA_FACTOR = 50.0


def transition_share(regime: RotorRegime, airspeed_fps: float) -> float:
    """0 up to the hover's end, 1 from the fade's start, a half cosine between: the way into transition."""
    lo, hi = regime.hover_end_fps, regime.fade_start_fps
    if airspeed_fps <= lo:
        return 0.0
    if airspeed_fps >= hi:
        return 1.0
    return 0.5 * (1.0 - math.cos(math.pi * (airspeed_fps - lo) / (hi - lo)))


def regime_shares(regime: RotorRegime, airspeed_fps: float) -> tuple[float, float]:
    """``(into transition, into wing-borne)`` at this airspeed, each 0..1 (see the module docstring)."""
    return transition_share(regime, airspeed_fps), 1.0 - regime.lift_fraction(airspeed_fps)


def regime_factors(base: Sequence[float], transition: Sequence[float | None], wing_borne: Sequence[float | None],
                   shares: tuple[float, float], wing_borne_default: Sequence[float | None] = ()) -> np.ndarray:
    """Per weight, its value at ``shares`` over its base value (a weight whose base is 0 stays 0: the controller
    file's reader rejects a regime value of one).

    As factors so that an unset weight's factor is exactly 1 and the default pitch factor exactly
    ``1 + 49 x share`` (the controller's arithmetic before the regime weights existed).  ``wing_borne_default``:
    per weight, the factor an unset wing-borne value has (None or missing: the transition value's)."""
    s_t, s_w = shares
    out = np.ones(len(base))
    for j, h in enumerate(base):
        if h <= 0.0:
            continue
        r_t = 1.0 if transition[j] is None else transition[j] / h
        default = wing_borne_default[j] if j < len(wing_borne_default) else None
        if wing_borne[j] is not None:
            r_w = wing_borne[j] / h
        else:
            r_w = r_t if default is None else default
        out[j] = 1.0 + (r_t - 1.0) * s_t + (r_w - r_t) * s_w
    return out


def regime_parameters(base: Parameter, wing_borne_default_text: str | None = None) -> list[Parameter]:
    """The ``_transition`` and ``_wing_borne`` parameters of the weight ``base`` (default None: see the module
    docstring; ``wing_borne_default_text`` documents another default)."""
    what = re.sub(r"^weight of the | \(normalised.*\)$", "", base.doc)
    docs = {"transition": f"{what}: weight in transition (unset: {base.name})",
            "wing_borne": f"{what}: weight wing-borne, from 160 ft/s (unset: "
                          f"{wing_borne_default_text or base.name + '_transition'})"}
    return [Parameter(f"{base.name}_{r}", "number", base.lower, base.upper, default=None, unit=base.unit,
                      doc=docs[r]) for r in REGIMES]
