"""The outer loop both controllers share: position error to velocity command, heading error to heading rate.

Commands are in the heading frame (x along the current heading, z down): the velocity command is the
reference velocity plus ``kx`` times the position error, plus ``ki`` times its integral (an extension of the
paper's outer loop, 0 by default: the paper's is proportional; each correction limited), the heading-rate
command the reference heading rate plus ``kp`` times the heading error, and the bank reference is that of
a coordinated turn at the commanded speed and heading rate, ``tan(phi) = V psi_dot / g``.

Wing-borne (a ``wing_borne_share`` of 1; 0, the default, in hover and transition) the heading is not held on
the reference's: a wing flies its velocity along its nose, so the heading-rate command turns the *course* (the
ground velocity's direction) onto the commanded velocity's, and a lateral position error becomes a course
correction, not sideslip.  With the course gain ``4 kx`` the cross-track error obeys ``e'' + 4 kx e' + 4 kx^2 e =
0`` (the commanded velocity turns by ``kx e / V``): critically damped at ``2 kx``, the rate of the proportional
loop's own pole.  Between the two the heading-rate corrections blend with the share.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from guamtune.control.parameters import Parameter, parameter_table, read_parameters
from guamtune.io.strict_yaml import Section
from guamtune.units import G_FT_S2


class Reference(Protocol):
    """What a reference trajectory gives the controllers (NED, ft, ft/s, rad): its point at time ``t_s``, and the
    velocity (n, 3), heading (n,) and heading rate (n,) of its next ``n`` samples after ``t_s`` (the MPC's
    horizon)."""

    def sample(self, t_s: float) -> "ReferencePoint": ...

    def preview(self, t_s: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...


@dataclass(frozen=True)
class ReferencePoint:
    position_ned_ft: np.ndarray
    velocity_ned_ft_s: np.ndarray
    psi_rad: float
    psi_dot_rad_s: float


@dataclass(frozen=True)
class OuterLoopGains:
    """``kx`` (1/s) maps position error to velocity, ``kp`` (1/s) heading error to heading rate."""

    kx: float = 0.1
    kp: float = 0.1
    ki: float = 0.0
    max_integral_ft: float = 200.0
    max_horizontal_correction_ft_s: float = 20.0
    max_vertical_correction_ft_s: float = 5.0
    max_heading_rate_rad_s: float = math.radians(10.0)
    max_bank_rad: float = math.radians(25.0)


_DEFAULT_GAINS = OuterLoopGains()
#: The outer loop's keys in a controller file (``outer_loop:``; the MPC's ``kx``, ``kp``, ``ki`` also at its top),
#: shared by every controller kind.
OUTER_LOOP_PARAMETERS = parameter_table([
    Parameter("kx", "number", 0.0, default=_DEFAULT_GAINS.kx, unit="1/s", doc="position error to velocity command"),
    Parameter("kp", "number", 0.0, default=_DEFAULT_GAINS.kp, unit="1/s", doc="heading error to heading-rate command"),
    Parameter("ki", "number", 0.0, default=_DEFAULT_GAINS.ki, unit="1/s^2",
              doc="integral of the position error to velocity command (0: the paper's proportional loop)"),
    Parameter("max_integral_ft", "number", 0.0, default=_DEFAULT_GAINS.max_integral_ft, unit="ft s",
              doc="clamp of each axis of the position-error integral"),
    Parameter("max_horizontal_correction_ft_s", "number", 0.0, default=_DEFAULT_GAINS.max_horizontal_correction_ft_s,
              unit="ft/s", doc="limit of the horizontal velocity correction"),
    Parameter("max_vertical_correction_ft_s", "number", 0.0, default=_DEFAULT_GAINS.max_vertical_correction_ft_s,
              unit="ft/s", doc="limit of the vertical velocity correction"),
    Parameter("max_heading_rate_rad_s", "number", 0.0, math.pi, default=_DEFAULT_GAINS.max_heading_rate_rad_s,
              unit="rad/s", doc="limit of the heading-rate command"),
    Parameter("max_bank_rad", "number", 0.0, math.radians(80.0), default=_DEFAULT_GAINS.max_bank_rad, unit="rad",
              doc="limit of the coordinated-turn bank reference"),
])


#: The outer-loop gains every kind also takes at the top of its mapping (a search's variables are top-level keys).
OUTER_GAIN_NAMES = ("kx", "kp", "ki")


def add_top_gain(sec: Section, name: str, value: float, outer: dict[str, float]) -> None:
    """Put the gain ``name`` given at the top of ``sec`` into ``outer`` (its ``outer_loop:`` values): once only."""
    if name in outer:
        sec.fail(name, "is also given under 'outer_loop': give it once")
    outer[name] = value


def outer_loop_values(sec: Section) -> dict[str, float]:
    """The outer-loop gains a controller file's ``outer_loop:`` mapping gives, checked (unknown keys rejected)."""
    out = read_parameters(sec, OUTER_LOOP_PARAMETERS)
    sec.done(OUTER_LOOP_PARAMETERS)
    return out


@dataclass(frozen=True)
class InnerLoopCommand:
    """Heading-frame velocity ``[Vx, Vy, Vz]`` (ft/s), heading rate (rad/s), bank reference (rad)."""

    velocity_heading_ft_s: np.ndarray
    psi_dot_rad_s: float
    phi_rad: float


def wrap_pi(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def heading_rotation(psi: float) -> np.ndarray:
    """NED -> heading frame (a rotation about down by ``psi``)."""
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def air_relative(cmd: InnerLoopCommand, psi_rad: float, wind_ned_ft_s: np.ndarray) -> InnerLoopCommand:
    """``cmd`` with its velocity through air moving at ``wind_ned_ft_s``: the inner loops schedule, trim and track
    in air-relative terms (the LPV model's), the outer loop on the ground track; the bank stays the ground track's."""
    return InnerLoopCommand(cmd.velocity_heading_ft_s - heading_rotation(psi_rad) @ wind_ned_ft_s, cmd.psi_dot_rad_s,
                            cmd.phi_rad)


def outer_loop(gains: OuterLoopGains, position_ned_ft: np.ndarray, psi_rad: float, ref: ReferencePoint,
               integral_ft_s: np.ndarray | None = None, dt_s: float = 0.0, velocity_ned_ft_s: np.ndarray | None = None,
               wing_borne_share: float = 0.0) -> InnerLoopCommand:
    """The inner-loop command for the vehicle at ``position_ned_ft`` heading ``psi_rad``.

    ``integral_ft_s`` (3,), the running integral of the position error, is updated in place by ``dt_s``
    when ``ki`` is not zero.  ``wing_borne_share`` (0..1) > 0 turns the course, the direction of the measured
    ground velocity ``velocity_ned_ft_s``, onto the commanded velocity's (see the module docstring).
    """
    err = np.asarray(ref.position_ned_ft) - np.asarray(position_ned_ft)
    corr = gains.kx * err
    if gains.ki > 0.0 and integral_ft_s is not None:
        integral_ft_s += err * dt_s
        np.clip(integral_ft_s, -gains.max_integral_ft, gains.max_integral_ft, out=integral_ft_s)
        corr = corr + gains.ki * integral_ft_s
    h = math.hypot(corr[0], corr[1])
    if h > gains.max_horizontal_correction_ft_s:
        corr[:2] *= gains.max_horizontal_correction_ft_s / h
    corr[2] = min(max(corr[2], -gains.max_vertical_correction_ft_s), gains.max_vertical_correction_ft_s)
    v_ned = np.asarray(ref.velocity_ned_ft_s) + corr
    v_cmd = heading_rotation(psi_rad) @ v_ned
    psi_dot = ref.psi_dot_rad_s + (1.0 - wing_borne_share) * gains.kp * wrap_pi(ref.psi_rad - psi_rad)
    if wing_borne_share > 0.0:
        course_error = wrap_pi(math.atan2(v_ned[1], v_ned[0]) - math.atan2(velocity_ned_ft_s[1], velocity_ned_ft_s[0]))
        psi_dot += wing_borne_share * 4.0 * gains.kx * course_error
    psi_dot = min(max(psi_dot, -gains.max_heading_rate_rad_s), gains.max_heading_rate_rad_s)
    phi = math.atan(v_cmd[0] * psi_dot / G_FT_S2)
    phi = min(max(phi, -gains.max_bank_rad), gains.max_bank_rad)
    return InnerLoopCommand(velocity_heading_ft_s=v_cmd, psi_dot_rad_s=psi_dot, phi_rad=phi)
