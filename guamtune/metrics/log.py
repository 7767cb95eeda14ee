"""The closed-loop log the metrics read: one row per logged time, plain numpy arrays."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from guamtune.simulation.kinematics import euler_from_quaternion
from guamtune.simulation.simulate import SimulationResult
from guamtune.units import G_FT_S2


def dcm_from_euler(euler_rad: np.ndarray) -> np.ndarray:
    """(N, 3, 3) body-to-NED rotations of 3-2-1 Euler angles ``[phi, theta, psi]`` (N, 3)."""
    phi, theta, psi = (np.asarray(euler_rad, dtype=float)[..., i] for i in range(3))
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    return np.stack(
        [
            np.stack([ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp], axis=-1),
            np.stack([ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp], axis=-1),
            np.stack([-st, sf * ct, cf * ct], axis=-1),
        ],
        axis=-2,
    )


def specific_force_from_velocity(
    time_s: np.ndarray, velocity_ned_ft_s: np.ndarray, euler_rad: np.ndarray
) -> np.ndarray:
    """Body-axis specific force (what an accelerometer reads, ft/s^2) from the NED velocity's derivative."""
    if len(time_s) < 2:
        accel = np.zeros_like(velocity_ned_ft_s)
    else:
        accel = np.gradient(velocity_ned_ft_s, time_s, axis=0)
    f_ned = accel - np.array([0.0, 0.0, G_FT_S2])
    return np.einsum("nji,nj->ni", dcm_from_euler(euler_rad), f_ned)


@dataclass(frozen=True, eq=False)
class FlightLog:
    """What a closed-loop run logged, for the metrics.

    ``commands`` are the 13 controller commands ``[N1..N9 rad/s, flap, aileron, elevator, rudder rad]``;
    ``effectors`` the effector outputs, either the 14 physical ones (rotors N1..N9 rad/s, then left/right
    aileron, left/right elevator, rudder rad) or 13 in the command order.  ``specific_force_body_ft_s2`` is
    computed from the velocity when not given.  ``command_sample_time_s`` is the controller's sample time:
    command rates are taken between its samples (the log's step when None).  The air: ``wind_ned_ft_s`` (steady
    wind and gusts, NED) and the turbulence ``gust_body_ft_s`` (body axes); None: still air, no turbulence.
    The ``model_domain`` fields say when the vehicle model first left its domain (NaN: never), for how long and
    why (``SimulationResult``).  ``effectiveness_estimate``: with fault knowledge ``estimated``, each rotor's
    effectiveness (force fraction) as the controller used it, held between its samples.
    """

    time_s: np.ndarray  # (N,)
    position_ned_ft: np.ndarray  # (N, 3)
    velocity_ned_ft_s: np.ndarray  # (N, 3)
    velocity_body_ft_s: np.ndarray  # (N, 3)
    euler_rad: np.ndarray  # (N, 3) phi, theta, psi
    rates_rad_s: np.ndarray  # (N, 3) p, q, r
    commands: np.ndarray  # (N, 13)
    effectors: np.ndarray  # (N, 14) or (N, 13)
    specific_force_body_ft_s2: np.ndarray | None = None  # (N, 3)
    diverged: bool = False
    stop_reason: str = "completed"
    wall_time_s: float = 0.0
    command_sample_time_s: float | None = None
    solver_stats: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    wind_ned_ft_s: np.ndarray | None = None  # (N, 3)
    gust_body_ft_s: np.ndarray | None = None  # (N, 3)
    model_domain_exit_time_s: float = math.nan
    time_outside_model_domain_s: float = 0.0
    model_domain_violation: str = ""
    effectiveness_estimate: np.ndarray | None = None  # (N, 9): knowledge estimated, the rotors' as used

    def __post_init__(self) -> None:
        n = len(self.time_s)
        shapes = {
            "position_ned_ft": 3, "velocity_ned_ft_s": 3, "velocity_body_ft_s": 3, "euler_rad": 3, "rates_rad_s": 3,
            "commands": 13,
        }
        for name in ("specific_force_body_ft_s2", "wind_ned_ft_s", "gust_body_ft_s"):
            if getattr(self, name) is not None:
                shapes[name] = 3
        if self.effectiveness_estimate is not None:
            shapes["effectiveness_estimate"] = 9
        for name, cols in shapes.items():
            if np.shape(getattr(self, name)) != (n, cols):
                raise ValueError(f"FlightLog.{name} must have shape ({n}, {cols}), got {np.shape(getattr(self, name))}")
        if np.shape(self.effectors) not in ((n, 13), (n, 14)):
            raise ValueError(f"FlightLog.effectors must have shape ({n}, 13 or 14), got {np.shape(self.effectors)}")
        if n < 1:
            raise ValueError("a FlightLog needs at least one row")

    @classmethod
    def from_simulation(
        cls,
        result: SimulationResult,
        command_sample_time_s: float | None = None,
        solver_stats: Mapping[str, Any] | None = None,
    ) -> "FlightLog":
        """The log of a ``simulate`` run (specific force from the velocity, as the plant does not log it)."""
        euler = euler_from_quaternion(result.state[:, 9:13])
        v_body = result.state[:, 3:6]
        return cls(
            time_s=result.time_s,
            position_ned_ft=result.state[:, 0:3],
            velocity_ned_ft_s=np.einsum("nij,nj->ni", dcm_from_euler(euler), v_body),
            velocity_body_ft_s=v_body,
            euler_rad=euler,
            rates_rad_s=result.state[:, 6:9],
            commands=result.commands,
            effectors=result.effectors,
            diverged=result.diverged,
            stop_reason=result.stop_reason,
            wall_time_s=result.wall_time_s,
            command_sample_time_s=command_sample_time_s,
            solver_stats=MappingProxyType(dict(solver_stats or {})),
            wind_ned_ft_s=result.wind_ned_ft_s,
            gust_body_ft_s=result.gust_body_ft_s,
            model_domain_exit_time_s=result.model_domain_exit_time_s,
            time_outside_model_domain_s=result.time_outside_model_domain_s,
            model_domain_violation=result.model_domain_violation,
        )
