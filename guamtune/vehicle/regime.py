"""The flight regimes of the Lift+Cruise, stated once: where the lift rotors turn, fade, stop and restart.

Shared by the trim schedule, the LPV grid and both controllers.  The numbers follow the polynomial model's
branches (MODEL.md) and what the model can trim:

- below 82.7 ft/s (49 kt) only the hover and transition branches apply, and they need every lift rotor at or
  above 550 RPM; so the rotors' floor is 550 RPM below ``floor_release_fps`` (90 ft/s, with margin);
- from 82.7 to 172.2 ft/s (49-102 kt) the transition-cruise blend applies to any rotor speed, so the floor is 0;
- above 172.2 ft/s only the cruise branch applies, which needs every lift rotor at rest;
- the wing and the pusher alone trim level flight from about 147.5 ft/s (flap retracted; the cruise model
  clips the angle of attack at 12 deg).

So the rotors' ceiling fades from 1600 RPM at ``fade_start_fps`` (145 ft/s) to 0 at ``fade_end_fps`` (160 ft/s)
(a half cosine, continuous with its slope at both ends), the same accelerating and decelerating; from
``fade_end_fps`` on the rotors are *stopped*: commanded exactly 0 and no longer effectors.  They rejoin the
effector set, decelerating, only below ``restart_fps`` (155 ft/s): this hysteresis keeps the effector set from
chattering at the stop, and a restarting rotor comes back from rest through its own spin-up dynamics, with the
ceiling of its airspeed (400 RPM at 155 ft/s, rising as the vehicle slows).  The pusher takes over as the
ceiling falls: speed is held by the pusher and the path by pitch, elevator, ailerons and rudder once wing-borne.
The flap follows GUAM's schedule: -25 deg at hover, retracting linearly to 0 at 50 kt.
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
    floor_release_fps: float = 90.0
    max_rpm: float = ROTOR_SPEED_RANGE_RPM[1]
    fade_start_fps: float = 145.0
    fade_end_fps: float = 160.0
    restart_fps: float = 155.0
    flap_hover_deg: float = -25.0
    flap_zero_fps: float = 50.0 * KNOT_FT_S

    def __post_init__(self) -> None:
        if not (BLEND_LOW_FPS < self.floor_release_fps < self.fade_start_fps < self.fade_end_fps < BLEND_HIGH_FPS):
            raise ValueError("the rotor regime's speeds must satisfy 82.7 < floor release < fade start < fade end "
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

    def floor_rpm_at(self, airspeed_fps: float) -> float:
        """The rotors' lower bound while they turn: 550 RPM below the floor release, 0 in the blend window."""
        return self.floor_rpm if airspeed_fps < self.floor_release_fps else 0.0

    def ceiling_rpm_at(self, airspeed_fps: float) -> float:
        """The rotors' upper bound: the full range faded by ``lift_fraction``, and never below the floor."""
        return max(self.max_rpm * self.lift_fraction(airspeed_fps), self.floor_rpm_at(airspeed_fps))

    def rotor_bounds_rad_s(self, airspeed_fps: float, stopped: bool) -> tuple[float, float]:
        """``(lower, upper)`` of each lift rotor's command, rad/s: ``(0, 0)`` while stopped."""
        if stopped:
            return 0.0, 0.0
        return self.floor_rpm_at(airspeed_fps) * RPM_TO_RAD_S, self.ceiling_rpm_at(airspeed_fps) * RPM_TO_RAD_S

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

    def scheduling_speed(self, u_fps: float) -> float:
        """The speed at which to take the LPV model: while the rotors are stopped, no slower than the fade's end,
        so that the model and trim are wing-borne ones (below it, decelerating before the restart, the grid's
        trims have the rotors turning)."""
        return max(u_fps, self.regime.fade_end_fps) if self.stopped else u_fps
