"""The vehicle's configuration facts (mass properties, geometry, propulsor layout, actuators)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from guamtune.vehicle.numbering import ENGINE_INDEX_OF_PAPER

RPM_TO_RAD_S = 2.0 * np.pi / 60.0
KNOT_FT_S = 1.68780985710119

#: The sense of the polynomial model's rotor angular momentum (a vehicle option, ``vehicle.rotor_spin``): "guam",
#: as GUAM's equations of motion (STARS) take it from the spin labels (+1 CW from below, so along the thrust
#: axis); "torque_consistent", the sense the polynomial data's reaction torques imply, which is the opposite for
#: the eight lift rotors and the same for the pusher.  The buildup model always turns its rotors one way, that
#: of its reaction torques.
ROTOR_SPIN_MODES = ("guam", "torque_consistent")


def check_rotor_spin(mode: str) -> None:
    """A ``GuamtuneInputError`` unless ``mode`` is one of ``ROTOR_SPIN_MODES``."""
    from guamtune.errors import GuamtuneInputError

    if mode not in ROTOR_SPIN_MODES:
        raise GuamtuneInputError(f"unknown rotor_spin '{mode}' (choose {', '.join(ROTOR_SPIN_MODES)}).")


def hub_rotation(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """GUAM's body-to-hub rotation of a propulsor (MODEL.md, "Isolated propulsors"); used exactly as NASA does."""
    cph, sph = np.cos(roll_rad), np.sin(roll_rad)
    cth, sth = np.cos(pitch_rad), np.sin(pitch_rad)
    cps, sps = np.cos(yaw_rad), np.sin(yaw_rad)
    return np.array(
        [
            [cps * cth, cps * sph * sth - cph * sps, sph * sps + cph * cps * sth],
            [cth * sps, cph * cps + sph * sps * sth, cph * sps * sth - cps * sph],
            [-sth, cth * sph, cph * cth],
        ]
    )


@dataclass(frozen=True)
class ActuatorConfig:
    """Effector dynamics and limits as GUAM models them."""

    surface_bandwidth_rad_s: float = 20.0
    surface_rate_limit_rad_s: float = 100.0
    surface_limit_rad: tuple[float, float] = (np.deg2rad(-30.0), np.deg2rad(30.0))
    rotor_natural_frequency_rad_s: float = 4.0 * np.pi
    rotor_damping: float = 0.7
    rotor_accel_limit_rad_s2: float = 100.0
    rotor_speed_limit_rad_s: tuple[float, float] = (0.0, 1600.0 * RPM_TO_RAD_S)
    pusher_speed_limit_rad_s: tuple[float, float] = (0.0, 2000.0 * RPM_TO_RAD_S)


@dataclass(frozen=True)
class VehicleConfig:
    """Mass properties, reference geometry and propulsor layout; propulsor arrays in **paper order** N1..N9.

    ``rotor_axis_body`` is each propulsor's thrust axis in body axes, ``rotor_spin`` +1 CW / -1 CCW
    (rotors viewed from below, pusher from the rear), ``rotor_inertia_slugft2`` its rotational inertia.
    """

    mass_slug: float
    inertia_slugft2: np.ndarray  # (3, 3)
    cg_ft: np.ndarray  # (3,) body-frame position of the CG in the model's reference frame
    wing_area_ft2: float
    chord_ft: float
    span_ft: float
    rotor_position_ft: np.ndarray  # (9, 3)
    rotor_diameter_ft: np.ndarray  # (9,)
    rotor_spin: np.ndarray  # (9,)
    rotor_inertia_slugft2: np.ndarray  # (9,)
    rotor_axis_body: np.ndarray  # (9, 3)
    g_ft_s2: float = 9.80665 / 0.3048
    actuators: ActuatorConfig = ActuatorConfig()

    @classmethod
    def from_guam(cls, vehicle: Mapping[str, Any]) -> "VehicleConfig":
        """Build from the ``lift_cruise.json`` mapping, reordering GUAM's engine-order arrays to paper order."""
        prop = vehicle["propulsors"]
        loc = np.asarray(prop["location"], dtype=float).T  # (9, 3) engine order
        ori = np.deg2rad(np.asarray(prop["orientation_roll_pitch_yaw_deg"], dtype=float)).T
        axes = np.array([hub_rotation(*o).T @ np.array([1.0, 0.0, 0.0]) for o in ori])
        idx = ENGINE_INDEX_OF_PAPER
        act = vehicle.get("actuators", {})
        surf = act.get("surfaces", {})
        rot = act.get("propulsors", {})
        defaults = ActuatorConfig()
        actuators = ActuatorConfig(
            surface_bandwidth_rad_s=float(surf.get("natural_frequency_rad_s", defaults.surface_bandwidth_rad_s)),
            surface_rate_limit_rad_s=float(surf.get("rate_limit_rad_s", defaults.surface_rate_limit_rad_s)),
            surface_limit_rad=tuple(np.deg2rad(surf.get("position_limit_deg", [-30.0, 30.0])).tolist()),
            rotor_natural_frequency_rad_s=float(rot.get("natural_frequency_rad_s", defaults.rotor_natural_frequency_rad_s)),
            rotor_damping=float(rot.get("damping", defaults.rotor_damping)),
            rotor_accel_limit_rad_s2=float(rot.get("rate_limit_rad_s_per_s", defaults.rotor_accel_limit_rad_s2)),
            rotor_speed_limit_rad_s=tuple((np.asarray(rot.get("rotor_speed_limit_rpm", [0, 1600]), float) * RPM_TO_RAD_S).tolist()),
            pusher_speed_limit_rad_s=tuple((np.asarray(rot.get("pusher_speed_limit_rpm", [0, 2000]), float) * RPM_TO_RAD_S).tolist()),
        )
        g = vehicle.get("constants", {}).get("g_ft_s2", 9.80665 / 0.3048)
        return cls(
            mass_slug=float(vehicle["mass"]),
            inertia_slugft2=np.asarray(vehicle["inertia"], dtype=float),
            cg_ft=np.asarray(vehicle["cg_body"], dtype=float),
            wing_area_ft2=float(vehicle["wing_area"]),
            chord_ft=float(vehicle["mean_chord"]),
            span_ft=float(vehicle["span"]),
            rotor_position_ft=loc[idx],
            rotor_diameter_ft=np.asarray(prop["diameter"], dtype=float)[idx],
            rotor_spin=np.asarray(prop["spin"], dtype=float)[idx],
            rotor_inertia_slugft2=np.asarray(prop["rotational_inertia"], dtype=float)[idx],
            rotor_axis_body=axes[idx],
            g_ft_s2=float(g),
            actuators=actuators,
        )
