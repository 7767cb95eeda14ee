"""The buildup model's parameters: configuration facts, stated assumptions and calibrated scalars, from YAML.

``load_buildup_model()`` reads the packaged ``lift_cruise.yaml`` (or another file of the same layout) into a
:class:`BuildupModel`; ``BuildupModel.as_params()`` packs it into the arrays the kernels read (``kernels.py``).
The vehicle section has the layout of GUAM's ``lift_cruise.json`` with one entry per propulsor in engine order,
and goes through :meth:`VehicleConfig.from_guam`, the one place where engine order becomes paper order.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import yaml

from guamtune.errors import GuamtuneInputError
from guamtune.units import DEG
from guamtune.vehicle.buildup import kernels as K
from guamtune.vehicle.config import VehicleConfig

FORMAT = "guamtune-buildup/1"
PACKAGED_YAML = "lift_cruise.yaml"


def helmbold_lift_slope(airfoil_slope_per_rad: float, aspect_ratio: float) -> float:
    """Finite-wing lift-curve slope (Helmbold), valid from low to high aspect ratio."""
    k = airfoil_slope_per_rad / (math.pi * aspect_ratio)
    return airfoil_slope_per_rad / (math.sqrt(1.0 + k * k) + k)


def flap_effectiveness(chord_fraction: float) -> float:
    """Thin-airfoil d(alpha_0)/d(delta) of a plain flap of ``chord_fraction`` of the chord (Glauert)."""
    th = math.acos(2.0 * chord_fraction - 1.0)
    return 1.0 - (th - math.sin(th)) / math.pi


def flap_moment(chord_fraction: float) -> float:
    """Thin-airfoil d(cm_c/4)/d(delta) of a plain flap (Glauert): the nose-down moment of a trailing-edge-down flap."""
    th = math.acos(2.0 * chord_fraction - 1.0)
    return -0.5 * math.sin(th) * (1.0 - math.cos(th))


@dataclass(frozen=True)
class RotorBlades:
    """Blade-element description of one kind of propulsor (the 8 lift rotors share one, the pusher has its own).

    ``rotation_sense``: the rotation vector is ``rotation_sense * spin * axis`` (see ``lift_cruise.yaml``).
    """

    solidity: float
    lift_slope_per_rad: float
    collective_75_rad: float
    twist_rad: float
    profile_drag: float
    induced_power_factor: float
    max_blade_loading: float  # C_T / sigma in hover
    loading_advance_ratio: float  # the limit halves at this advance ratio
    fade_advance_ratio: float
    rotation_sense: float
    hub_drag_area_ft2: float

    @property
    def root_collective_rad(self) -> float:
        """Collective at the hub of the linear twist, ``theta_75 - 0.75 theta_tw``."""
        return self.collective_75_rad - 0.75 * self.twist_rad


@dataclass(frozen=True)
class LiftingSurface:
    """One lifting-surface panel, moved by the physical surface of the same index.

    ``zero_lift_incidence_rad`` is the angle of the chord to the body x axis minus the section's zero-lift angle;
    ``control_effectiveness`` is d(alpha)/d(delta) of the whole panel (flap effectiveness times its span fraction).
    """

    name: str
    aero_center_ft: tuple[float, float, float]  # in the model's reference frame, like the CG
    chord_axis: tuple[float, float, float]
    lift_axis: tuple[float, float, float]
    area_ft2: float
    chord_ft: float
    aspect_ratio: float
    airfoil_lift_slope_per_rad: float
    zero_lift_incidence_rad: float
    control_effectiveness: float
    control_moment_per_rad: float
    cl_max: float
    stall_width_rad: float
    profile_drag: float
    oswald: float
    normal_force_90: float
    pitching_moment: float
    dynamic_pressure_ratio: float
    downwash: bool

    @property
    def lift_slope_per_rad(self) -> float:
        return helmbold_lift_slope(self.airfoil_lift_slope_per_rad, self.aspect_ratio)

    @property
    def stall_angle_rad(self) -> float:
        """The effective angle of attack (from zero lift) where the linear lift reaches ``cl_max``."""
        return self.cl_max / self.lift_slope_per_rad


@dataclass(frozen=True)
class Fuselage:
    """Cross-flow drag areas along body x, y, z (ft^2) acting at ``center_ft``, and the Munk moment's volume.

    ``munk_volume_ft3`` is the volume times ``k2 - k1`` (Lamb's apparent-mass factors) times a viscous factor:
    the slender-body moment is ``rho munk_volume_ft3 (0, u w, -u v)``.
    """

    drag_area_ft2: tuple[float, float, float]
    center_ft: tuple[float, float, float]
    munk_volume_ft3: float


@dataclass(frozen=True)
class BuildupModel:
    """Everything the buildup kernels need; ``source`` names the YAML it came from."""

    vehicle: VehicleConfig
    lift_rotor: RotorBlades
    pusher: RotorBlades
    surfaces: tuple[LiftingSurface, ...]
    fuselage: Fuselage
    downwash_per_cl: float  # d(epsilon)/d(CL_wing), lifting-line 2/(pi AR)
    source: str
    #: rotor-wake interference (see the package docstring): the pitching moment ``-arm * T`` of a lift rotor of the
    #: front row (ahead of the CG) and of the rear row, faded out beyond the advance ratio ``wake_advance_ratio``
    wake_pitch_arm_ft: tuple[float, float] = (0.0, 0.0)
    wake_advance_ratio: float = 0.15

    def as_params(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The kernels' ``P = (prop, surf, body)`` (layout in ``kernels.py``)."""
        cfg = self.vehicle
        prop = np.zeros((9, K.N_PROP))
        for k in range(9):
            blades = self.pusher if k == 8 else self.lift_rotor
            radius = 0.5 * cfg.rotor_diameter_ft[k]
            row = prop[k]
            row[K.PX:K.PZ + 1] = cfg.rotor_position_ft[k] - cfg.cg_ft
            row[K.NX:K.NZ + 1] = cfg.rotor_axis_body[k]
            row[K.RADIUS] = radius
            row[K.AREA] = math.pi * radius * radius
            row[K.SOLIDITY] = blades.solidity
            row[K.LIFT_SLOPE] = blades.lift_slope_per_rad
            row[K.THETA0] = blades.root_collective_rad
            row[K.TWIST] = blades.twist_rad
            row[K.CD0] = blades.profile_drag
            row[K.KAPPA] = blades.induced_power_factor
            row[K.LOADING_MAX] = blades.max_blade_loading
            row[K.MU_LOADING] = blades.loading_advance_ratio
            row[K.MU_FADE] = blades.fade_advance_ratio
            row[K.SENSE] = blades.rotation_sense * cfg.rotor_spin[k]
            row[K.HUB_DRAG] = blades.hub_drag_area_ft2
            if k < 8:  # lift rotors: front row ahead of the CG, rear row behind it
                row[K.WAKE_ARM] = self.wake_pitch_arm_ft[0 if row[K.PX] > 0.0 else 1]
            row[K.WAKE_MU] = self.wake_advance_ratio
        surf = np.zeros((len(self.surfaces), K.N_SURF))
        for i, s in enumerate(self.surfaces):
            row = surf[i]
            row[K.SX:K.SZ + 1] = np.asarray(s.aero_center_ft) - cfg.cg_ft
            row[K.CX:K.CZ + 1] = s.chord_axis
            row[K.LX:K.LZ + 1] = s.lift_axis
            row[K.S_AREA] = s.area_ft2
            row[K.S_CHORD] = s.chord_ft
            row[K.S_SLOPE] = s.lift_slope_per_rad
            row[K.S_ALPHA0] = s.zero_lift_incidence_rad
            row[K.S_TAU] = s.control_effectiveness
            row[K.S_STALL] = s.stall_angle_rad
            row[K.S_SHARP] = 1.0 / s.stall_width_rad
            row[K.S_CD0] = s.profile_drag
            row[K.S_KIND] = 1.0 / (math.pi * s.oswald * s.aspect_ratio)
            row[K.S_CD90] = s.normal_force_90
            row[K.S_CM0] = s.pitching_moment
            row[K.S_CMD] = s.control_moment_per_rad
            row[K.S_ETA] = s.dynamic_pressure_ratio
            row[K.S_DOWNWASH] = 1.0 if s.downwash else 0.0
        body = np.zeros(K.N_BODY)
        body[K.FUS_FX:K.FUS_FZ + 1] = self.fuselage.drag_area_ft2
        body[K.FUS_X:K.FUS_Z + 1] = np.asarray(self.fuselage.center_ft) - cfg.cg_ft
        body[K.FUS_MUNK] = self.fuselage.munk_volume_ft3
        body[K.DE_DCL] = self.downwash_per_cl
        return prop, surf, body

    def digest(self) -> str:
        """Hash of the parameters as the kernels see them, the mass properties and the kernels' source code."""
        h = hashlib.sha256()
        for arr in self.as_params():
            h.update(np.ascontiguousarray(arr).tobytes())
        cfg = self.vehicle
        mass = (cfg.mass_slug, cfg.inertia_slugft2.tolist(), cfg.cg_ft.tolist(), cfg.rotor_inertia_slugft2.tolist(),
                cfg.rotor_spin.tolist(), cfg.g_ft_s2, cfg.actuators)
        h.update(repr(mass).encode())
        h.update(Path(K.__file__).read_bytes())
        return h.hexdigest()[:16]


def _get(m: Mapping[str, Any], key: str, where: str) -> Any:
    if not isinstance(m, Mapping) or key not in m:
        raise GuamtuneInputError(f"{where}: missing key '{key}'.")
    return m[key]


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _num(m: Mapping[str, Any], key: str, where: str) -> float:
    value = _get(m, key, where)
    if not _is_number(value):
        raise GuamtuneInputError(f"{where}: '{key}' must be a finite number, got {value!r}.")
    return float(value)


def _vec3(m: Mapping[str, Any], key: str, where: str) -> tuple[float, float, float]:
    value = _get(m, key, where)
    if not (isinstance(value, list) and len(value) == 3 and all(_is_number(v) for v in value)):
        raise GuamtuneInputError(f"{where}: '{key}' must be a list of 3 numbers, got {value!r}.")
    x, y, z = (float(v) for v in value)
    return x, y, z


def _guam_vehicle_mapping(veh: Mapping[str, Any], where: str) -> dict[str, Any]:
    """The YAML vehicle section (one entry per propulsor, engine order) as a ``lift_cruise.json`` mapping."""
    props = _get(veh, "propulsors", where)
    if not isinstance(props, list) or len(props) != 9:
        raise GuamtuneInputError(f"{where}: 'propulsors' must list the 9 propulsors in GUAM engine order.")

    def column(key: str) -> list[Any]:
        return [_get(p, key, f"{where}.propulsors[{i}]") for i, p in enumerate(props)]

    return {
        "mass": _num(veh, "mass_slug", where),
        "inertia": _get(veh, "inertia_slugft2", where),
        "cg_body": list(_vec3(veh, "cg_ft", where)),
        "wing_area": _num(veh, "wing_area_ft2", where),
        "mean_chord": _num(veh, "mean_chord_ft", where),
        "span": _num(veh, "span_ft", where),
        "propulsors": {
            "location": np.asarray(column("location_ft"), dtype=float).T.tolist(),
            "diameter": column("diameter_ft"),
            "spin": column("spin"),
            "rotational_inertia": column("inertia_slugft2"),
            "orientation_roll_pitch_yaw_deg": np.asarray(column("orientation_roll_pitch_yaw_deg"), float).T.tolist(),
        },
        "actuators": _get(veh, "actuators", where),
        "constants": {"g_ft_s2": _num(veh, "g_ft_s2", where)},
    }


def _blades(a: Mapping[str, Any], collective_deg: float, where: str) -> RotorBlades:
    return RotorBlades(
        solidity=_num(a, "solidity", where),
        lift_slope_per_rad=_num(a, "blade_lift_slope_per_rad", where),
        collective_75_rad=collective_deg * DEG,
        twist_rad=_num(a, "twist_deg", where) * DEG,
        profile_drag=_num(a, "profile_drag", where),
        induced_power_factor=_num(a, "induced_power_factor", where),
        max_blade_loading=_num(a, "max_blade_loading", where),
        loading_advance_ratio=_num(a, "loading_advance_ratio", where),
        fade_advance_ratio=_num(a, "fade_advance_ratio", where),
        rotation_sense=_num(a, "rotation_sense", where),
        hub_drag_area_ft2=_num(a, "hub_drag_area_ft2", where),
    )


def _panel(name: str, s: Mapping[str, Any], center: tuple[float, float, float], area: float, chord: float,
           aspect_ratio: float, lift_axis: tuple[float, float, float], incidence_deg: float,
           where: str) -> LiftingSurface:
    control = _get(s, "control", where)
    cf = _num(control, "chord_fraction", f"{where}.control")
    span_fraction = _num(control, "span_fraction", f"{where}.control")
    tau = flap_effectiveness(cf) * _num(control, "viscous_factor", f"{where}.control")
    return LiftingSurface(
        name=name,
        aero_center_ft=center,
        chord_axis=(1.0, 0.0, 0.0),
        lift_axis=lift_axis,
        area_ft2=area,
        chord_ft=chord,
        aspect_ratio=aspect_ratio,
        airfoil_lift_slope_per_rad=_num(s, "airfoil_lift_slope_per_rad", where),
        zero_lift_incidence_rad=incidence_deg * DEG,
        control_effectiveness=tau * span_fraction,
        control_moment_per_rad=flap_moment(cf) * span_fraction,
        cl_max=_num(s, "cl_max", where),
        stall_width_rad=_num(s, "stall_width_deg", where) * DEG,
        profile_drag=_num(s, "profile_drag", where),
        oswald=_num(s, "oswald", where),
        normal_force_90=_num(s, "normal_force_90", where),
        pitching_moment=_num(s, "pitching_moment", where),
        dynamic_pressure_ratio=_num(s, "dynamic_pressure_ratio", where),
        downwash=bool(s.get("downwash", False)),
    )


def _surfaces(cfg: VehicleConfig, a: Mapping[str, Any], wing_incidence_deg: float,
              where: str) -> tuple[LiftingSurface, ...]:
    """Left and right wing, left and right horizontal tail, fin: the order of the physical surfaces."""
    up, left = (0.0, 0.0, -1.0), (0.0, -1.0, 0.0)
    wing = _get(a, "wing", where)
    w = f"{where}.wing"
    wx, _, wz = _vec3(wing, "aero_center_ft", w)
    ar_w = cfg.span_ft**2 / cfg.wing_area_ft2
    panels = [_panel(name, wing, (wx, side * cfg.span_ft / 4.0, wz), cfg.wing_area_ft2 / 2.0, cfg.chord_ft, ar_w, up,
                     wing_incidence_deg, w) for name, side in (("left_wing", -1.0), ("right_wing", 1.0))]
    ht = _get(a, "horizontal_tail", where)
    w = f"{where}.horizontal_tail"
    hx, _, hz = _vec3(ht, "aero_center_ft", w)
    s_h, b_h = _num(ht, "area_ft2", w), _num(ht, "span_ft", w)
    panels += [_panel(name, ht, (hx, side * b_h / 4.0, hz), s_h / 2.0, s_h / b_h, b_h**2 / s_h, up,
                      _num(ht, "incidence_deg", w), w) for name, side in (("left_tail", -1.0), ("right_tail", 1.0))]
    vt = _get(a, "vertical_tail", where)
    w = f"{where}.vertical_tail"
    s_v, h_v = _num(vt, "area_ft2", w), _num(vt, "height_ft", w)
    ar_v = _num(vt, "end_plate_factor", w) * h_v**2 / s_v
    # lift axis -y: a positive rudder pushes the fin to the left and yaws the nose right, as in GUAM
    panels.append(_panel("fin", vt, _vec3(vt, "aero_center_ft", w), s_v, s_v / h_v, ar_v, left, 0.0, w))
    return tuple(panels)


def parse_buildup_model(data: Mapping[str, Any], source: str) -> BuildupModel:
    """Build the model from the parsed YAML ``data`` (``source`` names it in error messages)."""
    if not isinstance(data, Mapping) or data.get("format") != FORMAT:
        raise GuamtuneInputError(f"{source}: not a buildup vehicle file (expected 'format: {FORMAT}').")
    vehicle = VehicleConfig.from_guam(_guam_vehicle_mapping(_get(data, "vehicle", source), f"{source}: vehicle"))
    a = _get(data, "assumptions", source)
    cal = _get(data, "calibrated", source)
    wa, wc = f"{source}: assumptions", f"{source}: calibrated"
    fus = _get(a, "fuselage", wa)
    wf = f"{wa}.fuselage"
    return BuildupModel(
        vehicle=vehicle,
        lift_rotor=_blades(_get(a, "lift_rotor", wa), _num(cal, "lift_rotor_collective_75_deg", wc),
                           f"{wa}.lift_rotor"),
        pusher=_blades(_get(a, "pusher", wa), _num(cal, "pusher_collective_75_deg", wc), f"{wa}.pusher"),
        surfaces=_surfaces(vehicle, a, _num(cal, "wing_zero_lift_incidence_deg", wc), wa),
        fuselage=Fuselage(
            drag_area_ft2=(_num(cal, "fuselage_axial_drag_area_ft2", wc), _num(fus, "side_drag_area_ft2", wf),
                           _num(fus, "vertical_drag_area_ft2", wf)),
            center_ft=_vec3(fus, "center_ft", wf),
            munk_volume_ft3=_num(fus, "volume_ft3", wf) * _num(fus, "apparent_mass_k2_minus_k1", wf)
            * _num(fus, "munk_viscous_factor", wf),
        ),
        downwash_per_cl=2.0 / (math.pi * vehicle.span_ft**2 / vehicle.wing_area_ft2),
        source=source,
        wake_pitch_arm_ft=(_num(cal, "wake_pitch_arm_front_ft", wc), _num(cal, "wake_pitch_arm_rear_ft", wc)),
        wake_advance_ratio=_num(_get(a, "lift_rotor", wa), "wake_advance_ratio", f"{wa}.lift_rotor"),
    )


def load_buildup_model(path: str | Path | None = None) -> BuildupModel:
    """Read a buildup vehicle YAML: ``path``, or the packaged ``lift_cruise.yaml``."""
    if path is None:
        text = resources.files("guamtune.vehicle.buildup").joinpath(PACKAGED_YAML).read_text(encoding="utf-8")
        source = f"guamtune/vehicle/buildup/{PACKAGED_YAML}"
    else:
        p = Path(path)
        if not p.is_file():
            raise GuamtuneInputError(f"{p}: buildup vehicle file not found.")
        text, source = p.read_text(encoding="utf-8"), str(p)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise GuamtuneInputError(f"{source}: not valid YAML ({exc}).") from None
    return parse_buildup_model(data, source)
