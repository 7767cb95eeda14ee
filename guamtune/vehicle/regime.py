"""The flight regimes of the Lift+Cruise, stated once: where the lift rotors turn, fade, stop and restart.

Shared by the trim schedule, the LPV grid and both controllers.  The numbers follow the polynomial model's
branches (MODEL.md) and what the model can trim:

- below 82.7 ft/s (49 kt) only the hover and transition branches apply, and they need every lift rotor at or
  above 550 RPM;
- from 82.7 to 172.2 ft/s (49-102 kt) the transition-cruise blend applies to any rotor speed, but below 550 RPM it
  holds the polynomial at 550 RPM and adds the isolated-rotor model's difference: a rotor between rest and 550 RPM
  costs lift (at 300 RPM no trim exists anywhere in 100-170 ft/s) and behaves unlike any linear model of it;
- above 172.2 ft/s only the cruise branch applies, which needs every lift rotor at rest;
- the wing and the pusher alone trim level flight from about 147.5 ft/s (flap retracted; the cruise model
  clips the angle of attack at 12 deg).

So a turning lift rotor never goes below its 550 RPM floor, at any speed: its ceiling fades from 1600 RPM at
``fade_start_fps`` (145 ft/s) towards 0 as a half cosine and is held at the floor once it reaches it (about
154 ft/s); at ``fade_end_fps`` (160 ft/s) the rotors *stop*: commanded exactly 0 and no longer effectors, they spin
down from the floor through their own dynamics.  They rejoin the effector set, decelerating, only below
``restart_fps`` (155 ft/s), at the floor: this hysteresis keeps the effector set from chattering at the stop, and a
restarting rotor comes back from rest through its own spin-up dynamics.  The rotors' speed thus passes through
the lift-costing band only in the plant's spin-down and spin-up, never as a commanded or trimmed speed.  The pusher
takes over as the ceiling falls: speed is held by the pusher and the path by pitch, elevator, ailerons and rudder
once wing-borne.  ``hover_end_fps`` (90 ft/s) ends the hover regime of the regime-dependent weights.  The flap
follows GUAM's schedule: -25 deg at hover, retracting linearly to 0 at 50 kt.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from guamtune.units import DEG, KNOT_FT_S, RPM_TO_RAD_S
from guamtune.vehicle.envelope import ROTOR_FLOOR_RPM, ROTOR_SPEED_RANGE_RPM

#: The polynomial model's transition-cruise blend window (49-102 kt), in ft/s.
BLEND_LOW_FPS = 49.0 * KNOT_FT_S
BLEND_HIGH_FPS = 102.0 * KNOT_FT_S


@dataclass(frozen=True)
class RotorRegime:
    """The lift rotors' allowed range ``[floor(V), ceiling(V)]`` over airspeed, their stop and restart, and the
    flap schedule (see the module docstring)."""

    floor_rpm: float = ROTOR_FLOOR_RPM
    hover_end_fps: float = 90.0
    max_rpm: float = ROTOR_SPEED_RANGE_RPM[1]
    fade_start_fps: float = 145.0
    fade_end_fps: float = 160.0
    restart_fps: float = 155.0
    flap_hover_deg: float = -25.0
    flap_zero_fps: float = 50.0 * KNOT_FT_S

    def __post_init__(self) -> None:
        if not (BLEND_LOW_FPS < self.hover_end_fps < self.fade_start_fps < self.fade_end_fps < BLEND_HIGH_FPS):
            raise ValueError("the rotor regime's speeds must satisfy 82.7 < hover end < fade start < fade end "
                             "< 172.2 ft/s (the polynomial model's transition-cruise blend)")
        if not (self.fade_start_fps <= self.restart_fps <= self.fade_end_fps):
            raise ValueError("the rotors' restart speed must lie in the fade band")

    def lift_fraction(self, airspeed_fps: float) -> float:
        """1 below the fade band, 0 from its end on, a half cosine between: the share of the rotors' range."""
        if airspeed_fps <= self.fade_start_fps:
            return 1.0
        if airspeed_fps >= self.fade_end_fps:
            return 0.0
        x = (airspeed_fps - self.fade_start_fps) / (self.fade_end_fps - self.fade_start_fps)
        return 0.5 * (1.0 + math.cos(math.pi * x))

    def stopped(self, airspeed_fps: float, was_stopped: bool | None = None) -> bool:
        """Whether the rotors are stopped at this airspeed; ``was_stopped`` (the last step's answer) applies the
        hysteresis (stop at ``fade_end_fps``, restart below ``restart_fps``); None gives the trims' answer."""
        edge = self.restart_fps if was_stopped else self.fade_end_fps
        return airspeed_fps >= edge

    def ceiling_rpm_at(self, airspeed_fps: float) -> float:
        """The rotors' upper bound while they turn: the full range faded by ``lift_fraction``, never below the floor."""
        return max(self.max_rpm * self.lift_fraction(airspeed_fps), self.floor_rpm)

    def rotor_bounds_rad_s(self, airspeed_fps: float, stopped: bool) -> tuple[float, float]:
        """``(lower, upper)`` of each lift rotor's command, rad/s: ``(0, 0)`` while stopped."""
        if stopped:
            return 0.0, 0.0
        return self.floor_rpm * RPM_TO_RAD_S, self.ceiling_rpm_at(airspeed_fps) * RPM_TO_RAD_S

    def flap_rad(self, airspeed_fps: float) -> float:
        """GUAM's flap schedule: ``flap_hover_deg`` at hover, linearly to 0 at ``flap_zero_fps``, then 0."""
        frac = min(max(airspeed_fps / self.flap_zero_fps, 0.0), 1.0)
        return self.flap_hover_deg * (1.0 - frac) * DEG


#: The regime every part of guamtune uses unless told otherwise.
REGIME = RotorRegime()
#: After a restart the rotors spin up from rest (about 0.6 s to the 550 RPM floor at GUAM's 100 rad/s^2): their
#: effectiveness is not measured meanwhile, lest the lag read as lost authority.
SPIN_UP_S = 1.0


class RotorRegimeTracker:
    """A controller's view of the regime in flight: whether the rotors are stopped (with the hysteresis) and
    their command bounds now; ``restart_time_s`` is when they last rejoined the effector set."""

    def __init__(self, regime: RotorRegime = REGIME):
        self.regime = regime
        self.stopped: bool | None = None
        self.restart_time_s = -math.inf

    def update(self, t_s: float, airspeed_fps: float) -> tuple[float, float]:
        """Advance to this sample; the lift rotors' command bounds ``(lower, upper)`` in rad/s."""
        stopped = self.regime.stopped(airspeed_fps, self.stopped)
        if self.stopped and not stopped:
            self.restart_time_s = t_s
        self.stopped = stopped
        return self.regime.rotor_bounds_rad_s(airspeed_fps, stopped)

    def resting(self, t_s: float) -> bool:
        """The lift rotors are stopped, or spinning up for ``SPIN_UP_S`` after a restart: not to be measured."""
        return bool(self.stopped) or t_s - self.restart_time_s < SPIN_UP_S

    #: The highest grid speed of trims with the rotors turning (``LPVModel.turning_speed_limit_fps``), set by the
    #: controller: while the rotors turn they are scheduled no faster.
    turning_limit_fps = math.inf

    def scheduling_speed(self, u_fps: float) -> float:
        """The speed at which to take the LPV model: while the rotors are stopped, no slower than the fade's end,
        so that the model and trim are wing-borne ones (below it, decelerating before the restart, the grid's
        trims have the rotors turning)."""
        return max(u_fps, self.regime.fade_end_fps) if self.stopped else min(u_fps, self.turning_limit_fps)
