"""The designed trajectory types and their parameters (each field is a YAML key of ``trajectory:``).

Speeds are horizontal ground speeds, climb rates are positive up, and the path starts at the scenario's
initial position on its initial heading.  The LPV grid spans heading-frame ``w`` from -13 ft/s (climb)
to +13 ft/s (descent) (GUAM's trim tables: -7.5 to +11.67), hence the climb and descent limits.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from guamtune.io.strict_yaml import FieldError
from guamtune.scenario.profile import Profile, Ramps, profile_trajectory
from guamtune.scenario.trajectory import Trajectory
from guamtune.trim.equilibrium import MAX_AIRSPEED_FPS
from guamtune.trim.lpv import LPVGrid
from guamtune.units import G_FT_S2

#: The steepest climb and descent a reference may ask for: the LPV grid's range of vertical speed (heading frame,
#: w down), over which every trim converges, so that the controllers' models cover every flight that loads.
MAX_CLIMB_FT_S = -min(LPVGrid().w_fps)
MAX_DESCENT_FT_S = max(LPVGrid().w_fps)
#: Steepest speed change a designed trajectory may ask for (a quarter g).
MAX_ACCEL_FT_S2 = 0.25 * G_FT_S2
TURNS = ("right", "left")


def param(default: Any, lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
          choices: tuple[str, ...] | None = None, doc: str = "") -> Any:
    """A parameter field: its default, its range or choices, what it is (for the YAML reader and errors)."""
    return field(default=default, metadata={"lo": lo, "hi": hi, "lo_open": lo_open, "choices": choices, "doc": doc})


def _check_ramp(key: str, change: float, duration_s: float) -> None:
    peak = 1.5 * abs(change) / duration_s
    if peak > MAX_ACCEL_FT_S2:
        raise FieldError(
            key,
            f"{duration_s:g} s is too short: the speed change of {abs(change):g} ft/s would peak at {peak:.2f} "
            f"ft/s^2 (at most {MAX_ACCEL_FT_S2:.2f}); allow at least {1.5 * abs(change) / MAX_ACCEL_FT_S2:.1f} s",
        )


def _sign(turn: str) -> float:
    return 1.0 if turn == "right" else -1.0


class _Design:
    """What the designed types share: build the trajectory from the profile."""

    kind = ""

    def profile(self) -> Profile:
        raise NotImplementedError

    def build(self, origin_ned_ft: np.ndarray, heading_rad: float) -> Trajectory:
        return profile_trajectory(self.profile(), origin_ned_ft, heading_rad, self.kind, asdict(self))


@dataclass(frozen=True)
class AllRegime(_Design):
    """The paper's all-regime flight, after Cook's RSLQR paper: hover; a constant-radius helical ascent that
    accelerates through the hover speeds and the transition; level-off and turn exit; acceleration to cruise
    speed and a short straight cruise; a constant-radius helical descent decelerating back to hover; hover.

    With the defaults: 250 s, 1200 ft radius (bank 9 deg at 80 ft/s, 15 deg at 100 ft/s), climb 6.3 ft/s and
    descent 4.5 ft/s, which return to the initial altitude (378 ft up, 378 ft down), accelerations at most
    3 ft/s^2.
    """

    kind = "all_regime"
    radius_ft: float = param(1200.0, 200.0, 20000.0, doc="radius of both helices")
    turn: str = param("right", choices=TURNS, doc="direction of both helices")
    hover_start_s: float = param(10.0, 0.0, 600.0, doc="stationary hover at the start")
    low_speed_ft_s: float = param(30.0, 0.0, MAX_AIRSPEED_FPS, lo_open=True, doc="end of the hover-speed ascent")
    ascent_low_s: float = param(30.0, 0.0, 600.0, lo_open=True, doc="accelerating 0 -> low speed while climbing")
    transition_speed_ft_s: float = param(80.0, 0.0, MAX_AIRSPEED_FPS, lo_open=True, doc="end of the helical ascent")
    ascent_transition_s: float = param(30.0, 0.0, 600.0, lo_open=True, doc="accelerating low -> transition speed")
    climb_rate_ft_s: float = param(6.3, 0.0, MAX_CLIMB_FT_S, lo_open=True, doc="climb rate of the ascent")
    blend_s: float = param(6.0, 0.0, 60.0, lo_open=True, doc="turn entry/exit and climb-rate changes")
    cruise_speed_ft_s: float = param(100.0, 0.0, MAX_AIRSPEED_FPS, lo_open=True)
    accelerate_s: float = param(10.0, 0.0, 600.0, lo_open=True, doc="transition -> cruise speed, straight")
    cruise_s: float = param(60.0, 0.0, 3600.0, doc="straight level cruise")
    descent_rate_ft_s: float = param(4.5, 0.0, MAX_DESCENT_FT_S, lo_open=True, doc="descent rate of the descent")
    descent_s: float = param(90.0, 0.0, 600.0, lo_open=True, doc="helical descent decelerating cruise -> 0")
    hover_end_s: float = param(14.0, 0.0, 600.0, doc="stationary hover at the end")

    def __post_init__(self) -> None:
        if not self.low_speed_ft_s < self.transition_speed_ft_s:
            raise FieldError("transition_speed_ft_s", f"must be above low_speed_ft_s ({self.low_speed_ft_s:g})")
        if self.cruise_speed_ft_s < self.transition_speed_ft_s:
            raise FieldError(
                "cruise_speed_ft_s", f"must be at least transition_speed_ft_s ({self.transition_speed_ft_s:g})"
            )
        if self.blend_s > self.ascent_low_s + self.ascent_transition_s:
            raise FieldError("blend_s", "must fit in the ascent (ascent_low_s + ascent_transition_s)")
        if 2.0 * self.blend_s > self.descent_s:
            raise FieldError("blend_s", f"must be at most half of descent_s ({self.descent_s:g})")
        _check_ramp("ascent_low_s", self.low_speed_ft_s, self.ascent_low_s)
        _check_ramp("ascent_transition_s", self.transition_speed_ft_s - self.low_speed_ft_s, self.ascent_transition_s)
        _check_ramp("accelerate_s", self.cruise_speed_ft_s - self.transition_speed_ft_s, self.accelerate_s)
        _check_ramp("descent_s", self.cruise_speed_ft_s, self.descent_s)

    def profile(self) -> Profile:
        t1 = self.hover_start_s
        t2 = t1 + self.ascent_low_s
        t3 = t2 + self.ascent_transition_s  # end of the helical ascent: level off and leave the helix
        t4 = t3 + self.blend_s
        t5 = t4 + self.accelerate_s
        t6 = t5 + self.cruise_s  # enter the descending helix, start decelerating
        t7 = t6 + self.descent_s
        kappa = _sign(self.turn) / self.radius_ft
        speed = (
            Ramps(0.0)
            .to(self.low_speed_ft_s, t1, t2)
            .to(self.transition_speed_ft_s, t2, t3)
            .to(self.cruise_speed_ft_s, t4, t5)
            .to(0.0, t6, t7)
        )
        curvature = Ramps(kappa).to(0.0, t3, t4).to(kappa, t6, t6 + self.blend_s)
        climb = (
            Ramps(0.0)
            .to(self.climb_rate_ft_s, t1, t1 + self.blend_s)
            .to(0.0, t3, t4)
            .to(-self.descent_rate_ft_s, t6, t6 + self.blend_s)
            .to(0.0, t7 - self.blend_s, t7)
        )
        return Profile(t7 + self.hover_end_s, speed, curvature, climb)


@dataclass(frozen=True)
class HoverToCruise(_Design):
    """Hover, then accelerate to cruise speed and hold it: straight, or on a constant-radius turn
    (``radius_ft``), with an optional steady climb or descent from the start of the acceleration."""

    kind = "hover_to_cruise"
    hover_s: float = param(5.0, 0.0, 600.0, doc="stationary hover at the start")
    cruise_speed_ft_s: float = param(100.0, 0.0, MAX_AIRSPEED_FPS, lo_open=True)
    accelerate_s: float = param(40.0, 0.0, 600.0, lo_open=True, doc="hover -> cruise speed")
    cruise_s: float = param(20.0, 0.0, 3600.0, doc="at cruise speed")
    climb_rate_ft_s: float = param(0.0, -MAX_DESCENT_FT_S, MAX_CLIMB_FT_S, doc="positive up")
    radius_ft: float | None = param(None, 200.0, 1.0e6, doc="turn radius; null flies straight")
    turn: str = param("right", choices=TURNS)
    blend_s: float = param(5.0, 0.0, 60.0, lo_open=True, doc="onset of the climb")

    def __post_init__(self) -> None:
        if self.blend_s > self.accelerate_s + self.cruise_s:
            raise FieldError("blend_s", "must fit in accelerate_s + cruise_s")
        _check_ramp("accelerate_s", self.cruise_speed_ft_s, self.accelerate_s)

    def profile(self) -> Profile:
        t1 = self.hover_s
        t2 = t1 + self.accelerate_s
        kappa = 0.0 if self.radius_ft is None else _sign(self.turn) / self.radius_ft
        speed = Ramps(0.0).to(self.cruise_speed_ft_s, t1, t2)
        climb = Ramps(0.0).to(self.climb_rate_ft_s, t1, t1 + self.blend_s)
        return Profile(t2 + self.cruise_s, speed, Ramps(kappa), climb)


@dataclass(frozen=True)
class CruiseClimbingTurn(_Design):
    """Straight level cruise, then a constant-radius climbing (or descending) turn, then straight and level."""

    kind = "cruise_climbing_turn"
    speed_ft_s: float = param(120.0, 0.0, MAX_AIRSPEED_FPS, lo_open=True)
    radius_ft: float = param(2000.0, 200.0, 1.0e6)
    turn: str = param("right", choices=TURNS)
    climb_rate_ft_s: float = param(5.0, -MAX_DESCENT_FT_S, MAX_CLIMB_FT_S, doc="positive up")
    straight_s: float = param(5.0, 0.0, 600.0, doc="straight and level before the turn")
    turn_s: float = param(60.0, 0.0, 3600.0, lo_open=True, doc="in the steady climbing turn")
    blend_s: float = param(5.0, 0.0, 60.0, lo_open=True, doc="turn entry and exit")
    final_s: float = param(10.0, 0.0, 600.0, doc="straight and level after the turn")

    def profile(self) -> Profile:
        t1 = self.straight_s
        t2 = t1 + self.blend_s
        t3 = t2 + self.turn_s
        t4 = t3 + self.blend_s
        kappa = _sign(self.turn) / self.radius_ft
        curvature = Ramps(0.0).to(kappa, t1, t2).to(0.0, t3, t4)
        climb = Ramps(0.0).to(self.climb_rate_ft_s, t1, t2).to(0.0, t3, t4)
        return Profile(t4 + self.final_s, Ramps(self.speed_ft_s), curvature, climb)


DESIGNS: dict[str, type[_Design]] = {cls.kind: cls for cls in (AllRegime, HoverToCruise, CruiseClimbingTurn)}

