"""A closed-loop flight scenario, read from YAML with strict validation.

Keys (all validated; units in the names; see ``configs/scenarios/*.yaml`` for commented examples)::

    name, description
    vehicle:    aero (auto|polynomial|buildup), guam_data (directory, relative to the file), propulsor_model,
                rotor_spin (guam|torque_consistent: the polynomial model's rotor angular momentum, ROTOR_SPIN_MODES),
                slow_rotor_blending (default false: the polynomial model's optional extension for lift rotors
                below 550 RPM under 49 kt, see ``guamtune.vehicle.polynomial.kernels.static``),
                rearward_hold_kt (default none: the polynomial model's optional extension for flying backwards
                through the air beyond its -5.1 kt edge, down to this many kt; ``PolynomialVehicle``)
    initial:    altitude_ft, position_ne_ft, heading_deg, u_fps, w_fps, turn_rate_deg_s
    trajectory: type (all_regime|hover_to_cruise|cruise_climbing_turn|bezier|csv|waypoints) and that type's keys
                (csv: file, interpolation (pchip|akima|linear|cubic, default pchip; see ``series_trajectory``);
                waypoints: a GUAM flight plan, here or in ``file`` (.yaml, .yml or .json), see below)
    faults:     [{effector, kind (scale|prescale|stuck|limits|bias|effectiveness), start_time_s, stop_time_s,
                 factor | value_* | lower_*, upper_*, rate_limit_* | offset_*}] (``Fault``: GUAM's names)
    wind:       steady_ned_ft_s (the air's velocity, NED ft/s),
                gusts: [{start_time_s, duration_s, amplitude_ned_ft_s: [n, e, d]}] (1-cosine, NED: ``DiscreteGust``),
                turbulence: {model: dryden, intensity: light|moderate|severe, seed, specification: mil-f-8785c,
                span_ft (the wingspan of the angular gusts; default the vehicle's)} (``guamtune.simulation.weather``)
    duration_s (default: the trajectory's), dt_s (default 0.005)
    abort:      max_abs_roll_deg, max_abs_pitch_deg, max_body_rate_deg_s, max_path_deviation_ft, min_altitude_ft,
                outside_model_domain (stop|record, default stop: a run whose aero model leaves its domain stops, as
                GUAM's does, or flies on with the time outside in the metrics)

A ``waypoints`` plan is GUAM's piecewise-Bernstein reference (``RefInput.Bezier``; ``waypoint_trajectory``):
per axis, waypoint times (from 0, increasing, every axis ending together) and one ``[position, velocity,
acceleration]`` row per time; each segment is the quintic matching the rows at both ends.  Our keys:
``time_s`` (one list for every axis, or ``{north, east, down[, heading]}``), ``north_ft``, ``east_ft``,
``down_ft`` (NED ft) and optionally ``heading_deg`` (else the heading follows the velocity); or GUAM's:
``waypoints: {x, y, z}`` and ``time_wpts: {x, y, z}`` (the same rows, NED ft).

The initial condition is a trim request (heading-frame velocity ``(u, 0, w)``, w down, and turn rate) placed
at a position and heading; the velocity is over the ground, and the trim is at the velocity through the air the
wind implies at t = 0 (``InitialCondition.air_velocity_heading_ft_s``), which must lie in the trim envelope.  The
designed trajectories start there; Bezier, waypoint and CSV references carry their own start, which the initial
condition must match.  ``u_fps``, ``w_fps`` and ``turn_rate_deg_s`` default to the reference's at t = 0, and when
given must agree with it (1 ft/s, 0.5 deg/s): a scenario that starts off its reference is almost always a mistake.
A reference starting within ``REST_TOLERANCE_FPS`` of rest starts
from rest.  The reference must stay within the envelope: speed up to the trim's 223.8 ft/s, climb up to
13 ft/s and descent up to 13 ft/s (the LPV grid's vertical speeds, as for the designed trajectories), a
coordinated-turn bank up to 30 deg (the attitude constraint), and above ``abort.min_altitude_ft``.  For a
CSV reference the velocity and acceleration checked are those of its interpolation.  A reference read from a
file (CSV, waypoint plan) is rejected under the ``file`` key, naming the file.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Mapping, NoReturn

import numpy as np

from guamtune.errors import GuamtuneInputError
from guamtune.io.strict_yaml import REQUIRED, Document, FieldError, Section, describe
from guamtune.scenario.designs import DESIGNS, MAX_CLIMB_FT_S, MAX_DESCENT_FT_S
from guamtune.scenario.trajectory import (
    INTERPOLATIONS,
    Trajectory,
    bezier_trajectory,
    series_trajectory,
    waypoint_trajectory,
)
from guamtune.simulation.effectors import FAULT_KINDS, PHYSICAL_EFFECTOR_NAMES, Fault
from guamtune.simulation.kinematics import dcm_body_to_ned
from guamtune.simulation.plant import (DEFAULT_DT_S, OUTSIDE_MODEL_DOMAIN_ACTIONS, PROPULSOR_MODELS, PlantOptions,
                                       StopLimits)
from guamtune.simulation.weather import (
    SPECIFICATIONS,
    TURBULENCE_INTENSITIES,
    TURBULENCE_W20_KT,
    DiscreteGust,
    DrydenSpec,
    TurbulenceGenerator,
    WindField,
)
from guamtune.trim.equilibrium import MAX_AIRSPEED_FPS, MIN_U_FPS, TrimResult
from guamtune.units import G_FT_S2, KNOT_FT_S, RPM_TO_RAD_S
from guamtune.vehicle.config import ROTOR_SPIN_MODES, ActuatorConfig
from guamtune.vehicle.envelope import HOVER_MIN_U_KT, MAX_REARWARD_HOLD_KT, PUSHER_SPEED_RANGE_RPM, ROTOR_SPEED_RANGE_RPM
from guamtune.vehicle.numbering import PAPER_ROTOR_NAMES

AERO_MODELS = ("auto", "polynomial", "buildup")
TRAJECTORY_TYPES = tuple(DESIGNS) + ("bezier", "csv", "waypoints")
CSV_COLUMNS = ("t", "x", "y", "z")
#: A waypoint plan's axes: their key, their key under a per-axis ``time_s`` and GUAM's name (``RefInput.Bezier``).
WAYPOINT_AXES = (("north_ft", "north", "x"), ("east_ft", "east", "y"), ("down_ft", "down", "z"))
WAYPOINT_HEADING = ("heading_deg", "heading", None)
#: What a waypoint plan's ``file`` may be.
PLAN_SUFFIXES = (".yaml", ".yml", ".json")
TURBULENCE_MODELS = ("dryden",)
#: Wind speeds (steady, gust amplitudes; ft/s) a scenario may give, per axis.
MAX_WIND_FT_S = 150.0
#: The trim envelope (``guamtune.trim.equilibrium``): |w| and |turn rate| limits.
MAX_TRIM_W_FPS = 30.0
MAX_TRIM_TURN_RATE_RPS = 0.5
#: How closely a given initial condition must agree with the reference at t = 0.
SPEED_TOLERANCE_FPS = 1.0
TURN_RATE_TOLERANCE_DEG_S = 0.5
POSITION_TOLERANCE_FT = 1.0
HEADING_TOLERANCE_DEG = 1.0
#: A reference whose speed along its heading at t = 0 is negative by at most this (a spline's round-off, a
#: CSV's noise) starts from rest: the initial trim is asked for u = 0, which is well within
#: ``SPEED_TOLERANCE_FPS`` of the reference.  Anything more negative is flying backwards, outside the trim.
REST_TOLERANCE_FPS = 0.05
#: The initial keys a designed trajectory replacing a scenario's own decides (``designed_scenario``).
DESIGN_DECIDES = ("u_fps", "w_fps", "turn_rate_deg_s")
#: Largest coordinated-turn bank a reference may need: the attitude constraint of the paper.
MAX_REFERENCE_BANK_DEG = 30.0


@dataclass(frozen=True)
class VehicleSpec:
    """Which vehicle model flies (``guam_data``: the NASA database directory, resolved against the file)."""

    aero: str = "auto"
    guam_data: Path | None = None
    propulsor_model: str = "ideal"
    rotor_spin: str = "guam"
    slow_rotor_blending: bool = False
    #: 0: off (NASA's model); else the optional rearward hold of the polynomial model, kt (``PolynomialVehicle``).
    rearward_hold_kt: float = 0.0

    @property
    def min_u_fps(self) -> float:
        """The lowest air-relative u (ft/s) the polynomial model answers for with these options."""
        return -self.rearward_hold_kt * KNOT_FT_S if self.rearward_hold_kt else MIN_U_FPS


@dataclass(frozen=True)
class InitialCondition:
    """Trim request (heading-frame velocity ``(u, 0, w)``, w positive down, turn rate) and placement."""

    u_fps: float
    w_fps: float
    turn_rate_rps: float
    altitude_ft: float
    heading_rad: float
    position_ne_ft: tuple[float, float] = (0.0, 0.0)

    @property
    def position_ned_ft(self) -> np.ndarray:
        return np.array([self.position_ne_ft[0], self.position_ne_ft[1], -self.altitude_ft])

    def air_velocity_heading_ft_s(self, wind_ned_ft_s: np.ndarray) -> np.ndarray:
        """The heading-frame velocity ``(u, v, w)`` through air moving at ``wind_ned_ft_s``: the trim's request.

        The initial condition is a ground track (the reference's); the air velocity is ground minus wind.
        """
        c, s = math.cos(self.heading_rad), math.sin(self.heading_rad)
        wn, we, wd = (float(x) for x in wind_ned_ft_s)
        return np.array([self.u_fps - (c * wn + s * we), -(-s * wn + c * we), self.w_fps - wd])

    def rigid_body_state(self, trim_point: TrimResult, wind_ned_ft_s: np.ndarray = (0.0, 0.0, 0.0)) -> np.ndarray:
        """The plant's 13 rigid-body states at ``trim_point`` (trimmed at this condition's air velocity in
        ``wind_ned_ft_s``, ``air_velocity_heading_ft_s``), placed here: the body velocity over the ground is the
        trim's through the air plus the wind."""
        x = trim_point.rigid_body_state(self.heading_rad)
        x[0:3] = self.position_ned_ft
        x[3:6] += dcm_body_to_ned(x[9:13]).T @ np.asarray(wind_ned_ft_s, dtype=float)
        return x


@dataclass(frozen=True)
class Turbulence:
    """Dryden turbulence of a MIL-F-8785C intensity, from a seeded random stream.

    ``span_ft`` overrides the vehicle's wingspan in the angular gusts (None: the vehicle's).
    """

    model: str = "dryden"
    intensity: str = "light"
    seed: int = 0
    specification: str = "mil-f-8785c"
    span_ft: float | None = None

    @property
    def wind_speed_20ft_kt(self) -> float:
        """The intensity's wind speed at 20 ft (sigma_w = 0.1 x this, low altitude)."""
        return TURBULENCE_W20_KT[self.intensity]

    def generator(self, dt_s: float, vehicle_span_ft: float) -> TurbulenceGenerator:
        """The seeded stream at plant step ``dt_s``, for a vehicle of span ``vehicle_span_ft`` unless overridden."""
        span = self.span_ft if self.span_ft is not None else vehicle_span_ft
        return TurbulenceGenerator(DrydenSpec(self.intensity, self.specification), self.seed, dt_s, span)


@dataclass(frozen=True)
class Wind:
    """Steady wind (the air's velocity, NED ft/s), discrete gusts and optional turbulence."""

    steady_ned_ft_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    turbulence: Turbulence | None = None
    gusts: tuple[DiscreteGust, ...] = ()

    @property
    def field(self) -> WindField:
        """The deterministic part: steady wind plus gusts."""
        return WindField(self.steady_ned_ft_s, self.gusts)


@dataclass(frozen=True)
class AbortLimits:
    """A run stops, as failed, beyond any of these."""

    max_abs_roll_deg: float = 60.0
    max_abs_pitch_deg: float = 60.0
    max_body_rate_deg_s: float = 120.0
    max_path_deviation_ft: float = 1000.0
    min_altitude_ft: float = 0.0
    outside_model_domain: str = "stop"

    def stop_limits(self) -> StopLimits:
        """The limits the plant checks every step (attitude, body rate, ground); path and altitude are the runner's."""
        return StopLimits(
            ground_contact=True,
            max_abs_roll_rad=math.radians(self.max_abs_roll_deg),
            max_abs_pitch_rad=math.radians(self.max_abs_pitch_deg),
            max_body_rate_rad_s=math.radians(self.max_body_rate_deg_s),
        )


@dataclass(frozen=True)
class Scenario:
    """One closed-loop flight: vehicle, initial trim, reference, faults, wind, duration, abort limits."""

    name: str
    description: str
    source: Path | None
    vehicle: VehicleSpec
    initial: InitialCondition
    trajectory: Trajectory
    faults: tuple[Fault, ...]
    wind: Wind
    duration_s: float
    dt_s: float
    abort: AbortLimits

    def turbulence_generator(self, vehicle_span_ft: float) -> TurbulenceGenerator | None:
        """The flight's turbulence stream at its plant step (None: no turbulence)."""
        turbulence = self.wind.turbulence
        return None if turbulence is None else turbulence.generator(self.dt_s, vehicle_span_ft)

    def plant_options(self) -> PlantOptions:
        return PlantOptions(
            propulsor_model=self.vehicle.propulsor_model, wind_ned_ft_s=self.wind.steady_ned_ft_s, faults=self.faults,
            outside_model_domain=self.abort.outside_model_domain,
        )


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; any mistake raises ``GuamtuneInputError`` naming the file and key."""
    return _load(Document(path, "scenario"), Path(path))


def designed_scenario(path: str | Path, trajectory: Mapping[str, Any]) -> Scenario:
    """The scenario of file ``path`` with its trajectory replaced by the designed one ``trajectory`` (``{type,
    its keys}``), validated as the file would be with that ``trajectory:`` section.  The initial keys
    ``DESIGN_DECIDES`` and ``duration_s`` are left to the new reference (they default to its values at t = 0, so
    that a design starting at cruise speed starts trimmed there); the initial altitude, position and heading,
    the vehicle, faults, wind and abort limits are the file's.  Messages name the file, its trajectory replaced."""
    doc = Document(path, "scenario")
    data = {k: v for k, v in doc.data.items() if k != "duration_s"}
    data["trajectory"] = dict(trajectory)
    if isinstance(data.get("initial"), dict):
        data["initial"] = {k: v for k, v in data["initial"].items() if k not in DESIGN_DECIDES}
    designed = Document.in_memory(data, str(path))
    designed.file = f"{path} (its trajectory replaced by a '{trajectory.get('type')}' design)"
    return _load(designed, Path(path))


def _load(doc: Document, path: Path) -> Scenario:
    root = doc.root()
    name = root.text("name", Path(path).stem)
    if not name.strip():
        root.fail("name", "must not be empty")
    description = root.text("description", "")
    vehicle = _vehicle(root.section("vehicle"))
    abort = _abort(root.section("abort"))

    init = root.section("initial", required=True)
    given = {
        "altitude_ft": init.number("altitude_ft", None, lo=0.0, hi=30000.0),
        "position_ne_ft": init.vector("position_ne_ft", 2, None, lo=-1.0e7, hi=1.0e7),
        "heading_deg": init.number("heading_deg", None, lo=-360.0, hi=360.0),
        "u_fps": init.number("u_fps", None, lo=0.0, hi=MAX_AIRSPEED_FPS),
        "w_fps": init.number("w_fps", None, lo=-MAX_TRIM_W_FPS, hi=MAX_TRIM_W_FPS),
        "turn_rate_deg_s": init.number(
            "turn_rate_deg_s", None, lo=-math.degrees(MAX_TRIM_TURN_RATE_RPS), hi=math.degrees(MAX_TRIM_TURN_RATE_RPS)
        ),
    }
    init.done()

    traj_section = root.section("trajectory", required=True)
    trajectory = _trajectory(traj_section, init, given)
    initial = _initial(init, traj_section, trajectory, given)
    if initial.altitude_ft <= abort.min_altitude_ft:
        init.fail("altitude_ft", f"must be above abort.min_altitude_ft ({abort.min_altitude_ft:g})")
    _check_reference(traj_section, trajectory, abort)

    duration_s = root.number("duration_s", trajectory.duration_s, lo=0.0, hi=7200.0, lo_open=True)
    dt_s = root.number("dt_s", DEFAULT_DT_S, lo=0.0, hi=0.05, lo_open=True)
    if duration_s < dt_s:
        root.fail("duration_s", f"must be at least one step (dt_s = {dt_s:g} s)")
    faults = _faults(root, duration_s)
    wind = _wind(root.section("wind"), duration_s, initial, vehicle.min_u_fps)
    root.done()
    return Scenario(name, description, Path(path), vehicle, initial, trajectory, faults, wind, duration_s, dt_s, abort)


def _vehicle(sec: Section) -> VehicleSpec:
    aero = sec.choice("aero", AERO_MODELS, "auto")
    propulsor_model = sec.choice("propulsor_model", PROPULSOR_MODELS, "ideal")
    rotor_spin = sec.choice("rotor_spin", ROTOR_SPIN_MODES, "guam")
    slow_rotor_blending = sec.boolean("slow_rotor_blending", False)
    rearward_hold_kt = sec.number("rearward_hold_kt", 0.0, lo=-HOVER_MIN_U_KT, hi=MAX_REARWARD_HOLD_KT, lo_open=True)
    guam_data = sec.text("guam_data", None)
    resolved = None
    if guam_data is not None:
        resolved = sec.doc.resolve(guam_data)
        if not resolved.is_dir():
            sec.fail("guam_data", f"no such directory '{resolved}' (relative paths are read from the file's directory)")
    sec.done()
    return VehicleSpec(aero, resolved, propulsor_model, rotor_spin, slow_rotor_blending, rearward_hold_kt)


def _abort(sec: Section) -> AbortLimits:
    d = AbortLimits()

    def positive(name: str, hi: float) -> float:
        return sec.number(name, getattr(d, name), lo=0.0, hi=hi, lo_open=True)

    limits = AbortLimits(
        max_abs_roll_deg=positive("max_abs_roll_deg", 180.0),
        max_abs_pitch_deg=positive("max_abs_pitch_deg", 90.0),
        max_body_rate_deg_s=positive("max_body_rate_deg_s", 2000.0),
        max_path_deviation_ft=positive("max_path_deviation_ft", 1.0e6),
        min_altitude_ft=sec.number("min_altitude_ft", d.min_altitude_ft, lo=-1000.0, hi=30000.0),
        outside_model_domain=sec.choice("outside_model_domain", OUTSIDE_MODEL_DOMAIN_ACTIONS, d.outside_model_domain),
    )
    sec.done()
    return limits


# ------------------------------------------------------------------------------------------------ trajectory


def _trajectory(sec: Section, init: Section, given: dict[str, Any]) -> Trajectory:
    kind = sec.choice("type", TRAJECTORY_TYPES)
    if kind in DESIGNS:
        cls = DESIGNS[kind]
        values = {}
        for f in fields(cls):
            m = f.metadata
            if m["choices"] is not None:
                values[f.name] = sec.choice(f.name, m["choices"], f.default)
            else:
                values[f.name] = sec.number(f.name, f.default, lo=m["lo"], hi=m["hi"], lo_open=m["lo_open"])
        sec.done(context=f" for trajectory type '{kind}'")
        try:
            design = cls(**values)
        except FieldError as exc:
            sec.reraise(exc)
        if given["altitude_ft"] is None:
            init.fail("altitude_ft", f"is needed: trajectory type '{kind}' starts at the initial position")
        ne = given["position_ne_ft"] or (0.0, 0.0)
        origin = np.array([ne[0], ne[1], -given["altitude_ft"]])
        return design.build(origin, math.radians(given["heading_deg"] or 0.0))
    heading0 = math.radians(given["heading_deg"] or 0.0)
    if kind == "bezier":
        return _bezier(sec, heading0)
    if kind == "waypoints":
        return _waypoints(sec, heading0)
    return _csv(sec, heading0)


def _bezier(sec: Section, heading0_rad: float) -> Trajectory:
    points = sec.sections("waypoints")
    if len(points) < 2:
        sec.fail("waypoints", "needs at least two: {t_s, north_ft, east_ft, altitude_ft[, velocity_ned_ft_s]} each")
    t, p, v, record = [], [], [], []
    for i, wp in enumerate(points):
        ti = wp.number("t_s", REQUIRED, lo=0.0, hi=7200.0)
        if i == 0 and ti != 0.0:
            wp.fail("t_s", "the first waypoint must be at 0 s")
        if i > 0 and ti <= t[-1]:
            wp.fail("t_s", f"must be after the previous waypoint's ({t[-1]:g} s)")
        north = wp.number("north_ft", REQUIRED, lo=-1.0e7, hi=1.0e7)
        east = wp.number("east_ft", REQUIRED, lo=-1.0e7, hi=1.0e7)
        alt = wp.number("altitude_ft", REQUIRED, lo=-1000.0, hi=30000.0)
        vel = wp.vector("velocity_ned_ft_s", 3, None, lo=-MAX_AIRSPEED_FPS, hi=MAX_AIRSPEED_FPS)
        wp.done()
        t.append(ti)
        p.append((north, east, -alt))
        v.append(vel if vel is not None else (math.nan,) * 3)
        record.append({"t_s": ti, "north_ft": north, "east_ft": east, "altitude_ft": alt, "velocity_ned_ft_s": vel})
    sec.done(context=" for trajectory type 'bezier'")
    return bezier_trajectory(np.array(t), np.array(p), np.array(v), heading0_rad, {"waypoints": record})


def _waypoints(sec: Section, heading0_rad: float) -> Trajectory:
    """A waypoint plan written here or in the YAML or JSON ``file`` it names (read as strictly, its own keys)."""
    parameters: dict[str, Any] = {}
    plan = sec
    if sec.has("file"):
        path = sec.doc.resolve(sec.text("file"))
        sec.done(context=" for trajectory type 'waypoints' with a file (the plan is in the file)")
        if path.suffix.lower() not in PLAN_SUFFIXES:
            sec.fail("file", f"{path}: a flight plan is a {', '.join(PLAN_SUFFIXES)} file")
        if not path.is_file():
            sec.fail("file", f"{path}: no such file (relative paths are read from the scenario's directory)")
        plan = Document(path, "flight plan").root()
        parameters["file"] = str(path)
    times, rows = _waypoint_axes(plan)
    plan.done(context=" for a waypoint plan")
    parameters.update(time_s=[t.tolist() for t in times], rows=[r.tolist() for r in rows])
    return waypoint_trajectory(times, rows, heading0_rad, parameters)


def _waypoint_axes(plan: Section) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Times and ``[position, velocity, acceleration]`` rows per axis (the heading's in rad), in our keys or GUAM's.

    Ours: ``time_s`` (one list for every axis, or a mapping per axis) and ``north_ft``, ``east_ft``, ``down_ft``
    [, ``heading_deg``]; GUAM's ``RefInput.Bezier``: ``waypoints`` and ``time_wpts``, mappings of x, y, z.
    """
    if plan.has("waypoints"):
        where, when = plan.section("waypoints", required=True), plan.section("time_wpts", required=True)
        axes = [(when, guam, where, guam) for _, _, guam in WAYPOINT_AXES]
        subsections = [where, when]
    else:
        shared = isinstance(plan.mapping.get("time_s"), list)
        when = plan if shared else plan.section("time_s", required=True)
        names = WAYPOINT_AXES + ((WAYPOINT_HEADING,) if plan.has(WAYPOINT_HEADING[0]) else ())
        axes = [(when, "time_s" if shared else short, plan, key) for key, short, _ in names]
        subsections = [] if shared else [when]
    times, rows = [], []
    for tsec, tkey, rsec, rkey in axes:
        t = _waypoint_times(tsec, tkey)
        if times and t[-1] != times[0][-1]:
            tsec.fail(tkey, f"ends at {t[-1]:g} s, '{axes[0][0].key(axes[0][1])}' at {times[0][-1]:g} s: every axis "
                            "must end at the same time")
        times.append(t)
        rows.append(_waypoint_rows(rsec, rkey, len(t), tsec.key(tkey)))
    if len(rows) == 4:
        rows[3] = np.radians(rows[3])
    for sub in subsections:
        sub.done(context=" for a waypoint plan")
    return times, rows


def _waypoint_times(sec: Section, key: str) -> np.ndarray:
    value = sec.raw(key)
    if not isinstance(value, list) or len(value) < 2:
        sec.fail(key, f"must be a list of at least two waypoint times (s), got {describe(value)}")
    t = np.array([sec.check_number(f"{key}[{i}]", v, lo=0.0, hi=7200.0) for i, v in enumerate(value)])
    if t[0] != 0.0:
        sec.fail(f"{key}[0]", f"the first waypoint must be at 0 s, got {t[0]:g}")
    for i in range(1, len(t)):
        if t[i] <= t[i - 1]:
            sec.fail(f"{key}[{i}]", f"{t[i]:g} s is not after the previous waypoint's ({t[i - 1]:g} s): times increase")
    return t


def _waypoint_rows(sec: Section, key: str, n: int, times_key: str) -> np.ndarray:
    value = sec.raw(key)
    if not isinstance(value, list) or len(value) != n:
        sec.fail(key, f"must be a list of {n} rows [position, velocity, acceleration], one per time of "
                      f"'{times_key}', got {describe(value)}")
    out = np.empty((n, 3))
    for i, row in enumerate(value):
        if not isinstance(row, list) or len(row) != 3:
            sec.fail(f"{key}[{i}]", f"must be a row [position, velocity, acceleration], got {describe(row)}")
        out[i] = [sec.check_number(f"{key}[{i}][{j}]", v, lo=-1.0e7, hi=1.0e7) for j, v in enumerate(row)]
    return out


def _csv(sec: Section, heading0_rad: float) -> Trajectory:
    name = sec.text("file")
    interpolation = sec.choice("interpolation", INTERPOLATIONS, "pchip")
    sec.done(context=" for trajectory type 'csv'")
    path = sec.doc.resolve(name)

    def bad(detail: str) -> None:
        sec.fail("file", f"{path}: {detail}")

    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except FileNotFoundError:
        bad("no such file (relative paths are read from the scenario's directory)")
    except (OSError, UnicodeDecodeError) as exc:
        bad(f"cannot read it ({exc})")
    rows = [r for r in rows if any(c.strip() for c in r)]
    header = tuple(c.strip() for c in rows[0]) if rows else ()
    if header not in (CSV_COLUMNS, CSV_COLUMNS + ("psi",)):
        bad(f"the header must be 't,x,y,z' or 't,x,y,z,psi' (t s, x y z NED ft, psi deg), got '{','.join(header)}'")
    data = np.empty((len(rows) - 1, len(header)))
    for i, row in enumerate(rows[1:]):
        if len(row) != len(header):
            bad(f"line {i + 2}: {len(row)} values, the header has {len(header)}")
        for j, cell in enumerate(row):
            try:
                data[i, j] = float(cell)
            except ValueError:
                bad(f"line {i + 2}, column '{header[j]}': not a number: '{cell.strip()}'")
            if not math.isfinite(data[i, j]):
                bad(f"line {i + 2}, column '{header[j]}': not finite: '{cell.strip()}'")
    if len(data) < 2:
        bad("needs at least two rows of data")
    if data[0, 0] != 0.0:
        bad(f"the first time must be 0, got {data[0, 0]:g}")
    steps = np.diff(data[:, 0])
    if np.any(steps <= 0.0):
        bad(f"line {int(np.argmax(steps <= 0.0)) + 3}: times must increase")
    psi = np.radians(data[:, 4]) if len(header) == 5 else None
    parameters = {"file": str(path), "interpolation": interpolation}
    return series_trajectory(data[:, 0], data[:, 1:4], psi, heading0_rad, parameters, interpolation)


# ------------------------------------------------------------------------------------------------ initial


def _initial(init: Section, traj: Section, trajectory: Trajectory, given: dict[str, Any]) -> InitialCondition:
    """The initial condition: the given keys, checked against the reference at t = 0, else the reference's."""
    ref = trajectory.evaluate(0.0)
    psi = float(ref.heading_rad)
    vn, ve, vd = ref.velocity_ned_ft_s
    u_h = vn * math.cos(psi) + ve * math.sin(psi)
    v_h = -vn * math.sin(psi) + ve * math.cos(psi)
    turn = float(ref.heading_rate_rad_s)
    if abs(v_h) > SPEED_TOLERANCE_FPS:
        _reference_fail(traj, trajectory, f"the reference starts moving sideways ({v_h:.2f} ft/s): a trim has no "
                                          "sideslip")
    for key, ref_value, tol in (("u_fps", u_h, SPEED_TOLERANCE_FPS), ("w_fps", vd, SPEED_TOLERANCE_FPS),
                                ("turn_rate_deg_s", math.degrees(turn), TURN_RATE_TOLERANCE_DEG_S)):
        value = given[key]
        if value is not None and abs(value - ref_value) > tol:
            init.fail(key, f"{value:g} does not match the reference at t = 0 ({ref_value:.3f}, within {tol:g}); "
                           "leave it out to start from the reference")
    gap = ref.position_ned_ft - _given_position(given, ref.position_ned_ft)
    if np.linalg.norm(gap) > POSITION_TOLERANCE_FT:
        key = "altitude_ft" if abs(gap[2]) > POSITION_TOLERANCE_FT else "position_ne_ft"
        n, e, d = ref.position_ned_ft
        init.fail(key, f"the reference starts at north {n:.1f} ft, east {e:.1f} ft, altitude {-d:.1f} ft; "
                       "leave it out to start there")
    if given["heading_deg"] is not None:
        off = (given["heading_deg"] - math.degrees(psi) + 180.0) % 360.0 - 180.0
        if abs(off) > HEADING_TOLERANCE_DEG:
            init.fail("heading_deg", f"the reference starts moving on heading {math.degrees(psi) % 360.0:.1f} deg; "
                                     "leave it out to start on it")
    u = given["u_fps"] if given["u_fps"] is not None else u_h
    if -REST_TOLERANCE_FPS <= u < 0.0:
        u = 0.0
    w = given["w_fps"] if given["w_fps"] is not None else vd
    turn_rps = math.radians(given["turn_rate_deg_s"]) if given["turn_rate_deg_s"] is not None else turn
    turn_deg_s, max_turn_deg_s = math.degrees(turn_rps), math.degrees(MAX_TRIM_TURN_RATE_RPS)
    for inside, what in (
        (u >= 0.0, f"u = {u:.4f} ft/s is below 0 (flying backwards; within {REST_TOLERANCE_FPS:g} ft/s of 0 is rest)"),
        (u <= MAX_AIRSPEED_FPS, f"u = {u:.4f} ft/s is above {MAX_AIRSPEED_FPS:.1f} ft/s"),
        (abs(w) <= MAX_TRIM_W_FPS, f"w = {w:.4f} ft/s is beyond +-{MAX_TRIM_W_FPS:g} ft/s"),
        (abs(turn_rps) <= MAX_TRIM_TURN_RATE_RPS,
         f"the turn rate {turn_deg_s:.4f} deg/s is beyond +-{max_turn_deg_s:.2f} deg/s"),
    ):
        if not inside:
            _reference_fail(traj, trajectory, f"the reference starts outside the trim envelope: {what}")
    p = ref.position_ned_ft
    return InitialCondition(float(u), float(w), float(turn_rps), float(-p[2]), psi, (float(p[0]), float(p[1])))


def _given_position(given: dict[str, Any], ref_position: np.ndarray) -> np.ndarray:
    ne = given["position_ne_ft"] if given["position_ne_ft"] is not None else ref_position[:2]
    alt = given["altitude_ft"] if given["altitude_ft"] is not None else -ref_position[2]
    return np.array([ne[0], ne[1], -alt])


def _reference_fail(sec: Section, trajectory: Trajectory, detail: str) -> NoReturn:
    """Reject the reference: one read from a file (CSV, waypoint plan) under its ``file`` key, naming the file;
    the others' under ``type``."""
    if "file" in trajectory.parameters:
        sec.fail("file", f"{trajectory.parameters['file']}: {detail}")
    sec.fail("type", detail)


def _check_reference(sec: Section, trajectory: Trajectory, abort: AbortLimits) -> None:
    """The reference must stay in the envelope the vehicle and the constraints allow.

    Checked every 0.02 s and at the breakpoints (where a linear interpolation's velocity steps).
    """
    grid = np.linspace(0.0, trajectory.duration_s, max(2, int(trajectory.duration_s / 0.02) + 1))
    t = np.union1d(grid, trajectory.table.x)
    ref = trajectory.evaluate(t)
    v, a = ref.velocity_ned_ft_s, ref.acceleration_ned_ft_s2
    vh = np.hypot(v[:, 0], v[:, 1])
    speed = np.linalg.norm(v, axis=1)
    k = int(np.argmax(speed))
    if speed[k] > MAX_AIRSPEED_FPS:
        _reference_fail(sec, trajectory, f"the reference reaches {speed[k]:.1f} ft/s at t = {t[k]:.2f} s, beyond "
                                         f"the envelope ({MAX_AIRSPEED_FPS:.1f} ft/s)")
    for what, rate, limit in (("climb", -v[:, 2], MAX_CLIMB_FT_S), ("descent", v[:, 2], MAX_DESCENT_FT_S)):
        k = int(np.argmax(rate))
        if rate[k] > limit:
            _reference_fail(sec, trajectory, f"the reference's {what} rate reaches {rate[k]:.2f} ft/s at t = "
                                             f"{t[k]:.2f} s, beyond the envelope ({limit:.2f} ft/s)")
    lateral = np.where(vh > 1.0, (v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]) / np.maximum(vh, 1.0), 0.0)
    bank = np.degrees(np.arctan(np.abs(lateral) / G_FT_S2))
    k = int(np.argmax(bank))
    if bank[k] > MAX_REFERENCE_BANK_DEG:
        _reference_fail(sec, trajectory, f"the reference needs a {bank[k]:.1f} deg bank at t = {t[k]:.2f} s (at "
                                         f"most {MAX_REFERENCE_BANK_DEG:g}): widen the turn or slow down")
    alt = -ref.position_ned_ft[:, 2]
    k = int(np.argmin(alt))
    if alt[k] <= abort.min_altitude_ft:
        _reference_fail(sec, trajectory, f"the reference descends to {alt[k]:.1f} ft at t = {t[k]:.2f} s, not "
                                         f"above abort.min_altitude_ft ({abort.min_altitude_ft:g})")


# ------------------------------------------------------------------------------------------------ faults, wind


_ROTOR_RANGE_RPM = {name: ROTOR_SPEED_RANGE_RPM for name in PAPER_ROTOR_NAMES[:-1]} | \
    {PAPER_ROTOR_NAMES[-1]: PUSHER_SPEED_RANGE_RPM}


def _faults(root: Section, duration_s: float) -> tuple[Fault, ...]:
    act = ActuatorConfig()
    out: list[Fault] = []
    seen: dict[tuple[str, str], int] = {}
    for i, sec in enumerate(root.sections("faults")):
        effector = sec.choice("effector", PHYSICAL_EFFECTOR_NAMES)
        kind = sec.choice("kind", FAULT_KINDS)
        start = sec.number("start_time_s", 0.0, lo=0.0, hi=duration_s)
        stop = sec.number("stop_time_s", math.inf)  # absent: the fault never ends
        if stop <= start:
            sec.fail("stop_time_s", f"must be after start_time_s ({start:g}), got {stop:g}")
        if (effector, kind) in seen:
            sec.fail("kind", f"a second '{kind}' fault on {effector} (the first is faults[{seen[effector, kind]}])")
        seen[effector, kind] = i
        rotor = effector in PAPER_ROTOR_NAMES
        if rotor:
            unit, rate_unit, to_si, rate_to_si = "rpm", "rpm_s", RPM_TO_RAD_S, RPM_TO_RAD_S
            (lo, hi), rate_hi = _ROTOR_RANGE_RPM[effector], act.rotor_accel_limit_rad_s2 / RPM_TO_RAD_S
        else:
            unit, rate_unit, to_si, rate_to_si = "deg", "deg_s", math.radians(1.0), math.radians(1.0)
            lo, hi = (math.degrees(x) for x in act.surface_limit_rad)
            rate_hi = math.degrees(act.surface_rate_limit_rad_s)
        kw: dict[str, Any] = {}
        if kind == "effectiveness":
            if not rotor:
                sec.fail("kind", f"an 'effectiveness' fault is for the rotors ({', '.join(PAPER_ROTOR_NAMES)}), not "
                                 f"the surface {effector} (use 'scale' there)")
            kw["factor"] = sec.number("factor", REQUIRED, lo=0.0, hi=1.0)
        elif kind in ("scale", "prescale"):
            kw["factor"] = sec.number("factor", REQUIRED)
            if rotor and kw["factor"] < 0.0:
                sec.fail("factor", f"must be at least 0 on a propulsor, got {kw['factor']:g} (a rotor does not turn "
                                   "backwards; control reversal, factor -1, is for the surfaces)")
        elif kind == "bias":
            kw["offset"] = sec.number(f"offset_{unit}", REQUIRED, lo=lo - hi, hi=hi - lo) * to_si
        elif kind == "stuck":
            value = sec.number(f"value_{unit}", None, lo=lo, hi=hi)
            kw["value"] = None if value is None else value * to_si
        else:
            lower = sec.number(f"lower_{unit}", None, lo=lo, hi=hi)
            upper = sec.number(f"upper_{unit}", None, lo=lo, hi=hi)
            rate = sec.number(f"rate_limit_{rate_unit}", None, lo=0.0, hi=rate_hi, lo_open=True)
            if lower is None and upper is None and rate is None:
                sec.fail("kind", f"a 'limits' fault needs lower_{unit}, upper_{unit} or rate_limit_{rate_unit}")
            if not (lower if lower is not None else lo) < (upper if upper is not None else hi):
                key = f"upper_{unit}" if upper is not None else f"lower_{unit}"
                sec.fail(key, "leaves no range: lower must be below upper")
            kw.update(lower=None if lower is None else lower * to_si, upper=None if upper is None else upper * to_si,
                      rate_limit=None if rate is None else rate * rate_to_si)
        sec.done(context=f" for a '{kind}' fault on a {'rotor' if rotor else 'surface'}")
        try:
            out.append(Fault(effector=effector, kind=kind, start_time_s=start, stop_time_s=stop, **kw))
        except GuamtuneInputError as exc:
            sec.fail("kind", str(exc))
    return tuple(out)


def _wind(sec: Section, duration_s: float, initial: InitialCondition, min_u_fps: float = MIN_U_FPS) -> Wind:
    steady = sec.vector("steady_ned_ft_s", 3, (0.0, 0.0, 0.0), lo=-MAX_WIND_FT_S, hi=MAX_WIND_FT_S)
    gusts = []
    for gsec in sec.sections("gusts"):
        gusts.append(DiscreteGust(
            start_time_s=gsec.number("start_time_s", REQUIRED, lo=0.0, hi=duration_s, hi_open=True),
            duration_s=gsec.number("duration_s", REQUIRED, lo=0.0, hi=7200.0, lo_open=True),
            amplitude_ned_ft_s=gsec.vector("amplitude_ned_ft_s", 3, REQUIRED, lo=-MAX_WIND_FT_S, hi=MAX_WIND_FT_S),
        ))
        gsec.done()
    present = sec.has("turbulence")
    tsec = sec.section("turbulence")
    turbulence = None
    if present:
        turbulence = Turbulence(
            model=tsec.choice("model", TURBULENCE_MODELS, "dryden"),
            intensity=tsec.choice("intensity", TURBULENCE_INTENSITIES, "light"),
            seed=tsec.integer("seed", 0, lo=0, hi=2**32 - 1),
            specification=tsec.choice("specification", SPECIFICATIONS, "mil-f-8785c"),
            span_ft=tsec.number("span_ft", None, lo=0.0, hi=1000.0, lo_open=True),
        )
    tsec.done()
    sec.done()
    wind = Wind(steady, turbulence, tuple(gusts))
    u, _, w = initial.air_velocity_heading_ft_s(wind.field.ned_at(0.0)[0])
    if not (min_u_fps <= u <= MAX_AIRSPEED_FPS and abs(w) <= MAX_TRIM_W_FPS):
        key = "steady_ned_ft_s" if any(steady) else "gusts"
        sec.fail(key, f"the flight starts at u = {initial.u_fps:g}, w = {initial.w_fps:g} ft/s over the ground on "
                      f"heading {math.degrees(initial.heading_rad):g} deg, which in this wind is u = {u:.2f}, "
                      f"w = {w:.2f} ft/s through the air: outside the trim envelope ({min_u_fps:.2f} <= u <= "
                      f"{MAX_AIRSPEED_FPS:.1f}, |w| <= {MAX_TRIM_W_FPS:g} ft/s), so it cannot start in equilibrium "
                      "(flying backwards through the air, the hover model has no valid answer below -5.1 kt; "
                      "vehicle.rearward_hold_kt, an optional extension of the polynomial model, extends it)")
    return wind
