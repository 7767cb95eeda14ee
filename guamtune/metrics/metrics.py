"""Metrics of one closed-loop run, as a flat JSON-ready dict (names carry their units).

Averages are over time (trapezoid weights on the log's times); rows after the first non-finite one (a
diverged run) are left out, the run's ``diverged`` and ``stop_reason`` say why.  Errors are actual minus
reference, time-synchronised, except the path deviation.

Tracking
    ``max/rms_path_deviation_ft``: distance from the vehicle to the nearest point of the reference path (the
    path sampled every ``PATH_SPACING_FT``, exact segment projection; a vehicle late on its path has none).
    ``max/rms/final_position_error_ft``: |position - reference(t)|.  ``rms/max_velocity_error_ft_s``: NED.
    ``rms_along_track_error_ft``, ``rms/max_cross_track_error_ft`` (positive right), ``rms/max_altitude_error_ft``:
    the horizontal error in the reference's track frame (its velocity direction, its heading below
    ``TRACK_MIN_SPEED_FT_S``) and the altitude error.  ``rms/max_heading_error_deg``: wrapped.
Attitude and damping
    ``rms_roll_error_deg``: roll minus the coordinated-turn bank ``atan(a_lat / g)`` of the reference's lateral
    acceleration.  ``rms_roll_rate_deg_s``, ``rms_pitch_rate_deg_s`` (p, q): oscillation and damping.
    ``rms_heading_rate_error_deg_s``: Euler heading rate minus the reference's.  ``max_abs_roll/pitch_deg``.
Effort (commands divided by the paper's scale factors, ``guamtune.vehicle.envelope.INPUT_SCALE``: rotors 1600 RPM,
pusher 2000 RPM, surfaces 60 deg, the spans of their ranges)
    ``control_effort_rms`` (all 13), ``rotor/pusher/surface_effort_rms``; ``control_rate_rms`` etc.: RMS of the
    normalised commands' rates (1/s) between controller samples.
Comfort
    ``rms/max_specific_force_deviation_g``: |f_body - (0, 0, -g)| / g, the felt acceleration's departure from
    1 g straight down through the seat (zero in steady level flight at zero pitch and roll).
    ``rms/max_jerk_g_s``: rate of change of the body specific force (g/s) between ``JERK_WINDOW_S`` means,
    which removes the steps of held commands that a per-step derivative would turn into spikes.
Cross-axis coupling (rows classified by the reference's acceleration: along-track plus vertical ``a_lon``,
lateral ``a_lat``; a row is a longitudinal manoeuvre when ``a_lon >= MANOEUVRE_ACCEL_FT_S2`` and
``a_lon >= MANOEUVRE_DOMINANCE * a_lat``, lateral likewise the other way; steady flight, a steady climb and
combined manoeuvres are neither)
    ``longitudinal/lateral_manoeuvre_time_s``; ``lateral_error_in_longitudinal_rms/max_ft`` (cross-track
    error) and ``roll_error_in_longitudinal_rms_deg`` during longitudinal manoeuvres;
    ``longitudinal_error_in_lateral_rms/max_ft`` (along-track and altitude error together) and
    ``pitch_rate_in_lateral_rms_deg_s`` during lateral ones.  With no such rows they are 0.
Constraints
    ``attitude_violation_time_s/count/max_deg``: |phi| or |theta| beyond ``ATTITUDE_LIMIT_DEG`` (episodes,
    worst excess); ``command_limit_violation_time_s/fraction``: any command outside its limits (rotors and
    pusher from 0 to their maximum speed, flap -30..0 deg, the other surfaces +-30 deg); ``constraints_satisfied``.
Saturation (within ``SATURATION_TOLERANCE`` of its range from a limit, or beyond it; a propulsor at 0 is off,
not saturated, and the flap's 0 deg bound, where it rests in cruise, does not count)
    ``command_saturation_time_fraction``: time with any controller command at a limit of ``command_limits``
    (what the controller asked for: a faulted rotor held at full command counts though its output is
    scaled down); ``most_saturated_command`` and ``most_saturated_command_fraction``.
    ``output_saturation_time_fraction``: the same of the effector outputs against the actuators' position
    limits (after faults); ``most_saturated_output`` and ``most_saturated_output_fraction``.
The air (what the vehicle flew through)
    ``wind_max_ft_s``: the largest |steady wind + gusts + turbulence| (the air's velocity);
    ``turbulence_rms_ft_s``: RMS over time of |turbulence| (body-axis linear gusts); ``airspeed_min/max_fps``:
    |body velocity - the air's|, the speed through the air the aerodynamics see.
Energy
    ``energy_estimate_kwh``, ``mean_power_kw``: rotor shaft power ``k Omega^3`` of the measured speeds, with
    ``LIFT_ROTOR_POWER_K`` and ``PUSHER_POWER_K`` (see there).
Run
    ``diverged``, ``completed``, ``stop_reason``, ``simulated_time_s``, ``wall_time_s``, ``realtime_factor``
    (0 when the wall time is unknown), ``n_samples``, ``n_nonfinite_samples``; ``time_outside_model_domain_s``
    (steps whose aero evaluations the vehicle model flagged as outside its domain), ``model_domain_exit_time_s``
    (the first such, ``NEVER_LEFT_MODEL_DOMAIN_S`` = -1 when none: the metrics are JSON numbers) and ``model_domain_violation`` (why, then); ``solver_<key>`` for each
    solver statistic (numbers and text as given; numeric sequences as ``_mean`` and ``_max``).
"""

from __future__ import annotations

import math
import weakref
from typing import Any

import numpy as np

from guamtune.metrics.log import FlightLog, dcm_from_euler, specific_force_from_velocity
from guamtune.metrics.path import PathDistance
from guamtune.scenario.trajectory import Trajectory
from guamtune.simulation.effectors import N_ROTORS, PHYSICAL_EFFECTOR_NAMES, nominal_limit_table
from guamtune.units import G_FT_S2
from guamtune.vehicle.config import ActuatorConfig
from guamtune.vehicle.envelope import INPUT_SCALE, command_limits
from guamtune.vehicle.numbering import EFFECTOR_NAMES

ATTITUDE_LIMIT_DEG = 30.0
PATH_SPACING_FT = 1.0
TRACK_MIN_SPEED_FT_S = 1.0
MANOEUVRE_ACCEL_FT_S2 = 0.5
MANOEUVRE_DOMINANCE = 2.0
JERK_WINDOW_S = 0.1
SATURATION_TOLERANCE = 1e-3
#: Lift-rotor shaft power ``P = k Omega^3`` (ft lbf/s, Omega rad/s): momentum theory at the hover trim of the
#: 5,849 lbf vehicle (8 rotors of 10 ft, 731 lbf each at ~95 rad/s, sea level) with a figure of merit of 0.7,
#: ~46,000 ft lbf/s (84 hp) per rotor.
LIFT_ROTOR_POWER_K = 0.054
#: Pusher (9 ft) shaft power ``k Omega^3``: ~585 lbf of drag (L/D ~ 10) at 220 ft/s with 80 % propulsive
#: efficiency at the 136 rad/s wing-borne trim.  A constant power coefficient: an estimate, for comparisons.
PUSHER_POWER_K = 0.063
FT_LBF_TO_J = 1.3558179483314004
_ROTORS, _PUSHER, _SURFACES = slice(0, 8), slice(8, 9), slice(9, 13)


#: ``model_domain_exit_time_s`` of a run that never left the aero model's domain.
NEVER_LEFT_MODEL_DOMAIN_S = -1.0


def _saturation_limits(actuators: ActuatorConfig) -> np.ndarray:
    """(13, 2) limits the saturation metrics hold the 13 commands to: ``command_limits`` with the flap's
    physical range (its 0 deg bound is where it rests in cruise, not a saturation)."""
    lim = command_limits(actuators)
    lim[9] = actuators.surface_limit_rad
    return lim


def _at_limit(x: np.ndarray, lim: np.ndarray) -> np.ndarray:
    """(N, k) whether each column of ``x`` is within ``SATURATION_TOLERANCE`` of its range from a limit of
    ``lim`` (k, 2) or beyond it; the propulsors' lower limit is off, not saturated."""
    band = SATURATION_TOLERANCE * (lim[:, 1] - lim[:, 0])
    at_lo = x <= lim[:, 0] + band
    at_lo[:, :N_ROTORS] = False
    return at_lo | (x >= lim[:, 1] - band)


_PATHS: "weakref.WeakKeyDictionary[Trajectory, PathDistance]" = weakref.WeakKeyDictionary()


def path_distance(trajectory: Trajectory) -> PathDistance:
    """The nearest-point distance to ``trajectory``'s path, built once per trajectory."""
    path = _PATHS.get(trajectory)
    if path is None:
        path = _PATHS[trajectory] = PathDistance(trajectory.sample_path(PATH_SPACING_FT))
    return path


def _wrap(x: np.ndarray) -> np.ndarray:
    return (x + np.pi) % (2.0 * np.pi) - np.pi


class _Time:
    """Time weights (trapezoid, seconds) and weighted statistics over them."""

    def __init__(self, t: np.ndarray) -> None:
        w = np.zeros(len(t))
        if len(t) > 1:
            dt = np.diff(t)
            w[:-1] += 0.5 * dt
            w[1:] += 0.5 * dt
        self.w = w
        self.mean_w = w if w.sum() > 0.0 else np.ones(len(t))

    def seconds(self, mask: np.ndarray) -> float:
        return float(np.sum(self.w[mask]))

    def fraction(self, mask: np.ndarray) -> float:
        return float(np.sum(self.mean_w[mask]) / np.sum(self.mean_w))

    def rms(self, x: np.ndarray, mask: np.ndarray | None = None) -> float:
        """RMS over time of ``x`` (N,) or of the mean square of its columns (N, k); 0 over an empty mask."""
        sq = x * x if x.ndim == 1 else np.mean(x * x, axis=1)
        w = self.mean_w if mask is None else self.mean_w[mask]
        sq = sq if mask is None else sq[mask]
        return float(np.sqrt(np.sum(w * sq) / np.sum(w))) if np.sum(w) > 0.0 else 0.0


def _max(x: np.ndarray, mask: np.ndarray | None = None) -> float:
    x = x if mask is None else x[mask]
    return float(np.max(x)) if len(x) else 0.0


def _finite_rows(log: FlightLog) -> int:
    """The number of leading rows whose every logged value is finite."""
    arrays = [log.position_ned_ft, log.velocity_ned_ft_s, log.velocity_body_ft_s, log.euler_rad, log.rates_rad_s,
              log.commands, log.effectors]
    if log.specific_force_body_ft_s2 is not None:
        arrays.append(log.specific_force_body_ft_s2)
    ok = np.all(np.concatenate([np.isfinite(a) for a in arrays], axis=1), axis=1) & np.isfinite(log.time_s)
    bad = np.flatnonzero(~ok)
    return int(bad[0]) if len(bad) else len(ok)


def compute_metrics(
    log: FlightLog,
    trajectory: Trajectory,
    input_scale: np.ndarray = INPUT_SCALE,
    actuators: ActuatorConfig = ActuatorConfig(),
) -> dict[str, Any]:
    """The metrics of the module docstring for ``log`` flown against ``trajectory``; ``input_scale`` (13,) normalises the commands."""
    n = max(_finite_rows(log), 1)
    t = np.asarray(log.time_s[:n], dtype=float)
    pos, vel = log.position_ned_ft[:n], log.velocity_ned_ft_s[:n]
    euler, rates = log.euler_rad[:n], log.rates_rad_s[:n]
    phi, theta = euler[:, 0], euler[:, 1]
    T = _Time(t)
    ref = trajectory.evaluate(t)
    out: dict[str, Any] = {}

    # Tracking.
    err = pos - ref.position_ned_ft
    err_norm = np.linalg.norm(err, axis=1)
    dev = path_distance(trajectory).distance(pos)
    vel_err = np.linalg.norm(vel - ref.velocity_ned_ft_s, axis=1)
    v_ref = ref.velocity_ned_ft_s
    track = np.where(np.hypot(v_ref[:, 0], v_ref[:, 1]) > TRACK_MIN_SPEED_FT_S,
                     np.arctan2(v_ref[:, 1], v_ref[:, 0]), ref.heading_rad)
    t_hat = np.stack([np.cos(track), np.sin(track)], axis=1)
    n_hat = np.stack([-np.sin(track), np.cos(track)], axis=1)
    along = np.sum(err[:, :2] * t_hat, axis=1)
    cross = np.sum(err[:, :2] * n_hat, axis=1)
    alt_err = -err[:, 2]
    heading_err = np.degrees(_wrap(euler[:, 2] - ref.heading_rad))
    out |= {
        "max_path_deviation_ft": _max(dev),
        "rms_path_deviation_ft": T.rms(dev),
        "max_position_error_ft": _max(err_norm),
        "rms_position_error_ft": T.rms(err_norm),
        "final_position_error_ft": float(err_norm[-1]),
        "rms_velocity_error_ft_s": T.rms(vel_err),
        "max_velocity_error_ft_s": _max(vel_err),
        "rms_along_track_error_ft": T.rms(along),
        "rms_cross_track_error_ft": T.rms(cross),
        "max_cross_track_error_ft": _max(np.abs(cross)),
        "rms_altitude_error_ft": T.rms(alt_err),
        "max_altitude_error_ft": _max(np.abs(alt_err)),
        "rms_heading_error_deg": T.rms(heading_err),
        "max_heading_error_deg": _max(np.abs(heading_err)),
    }

    # Attitude and damping.
    a_ref = ref.acceleration_ned_ft_s2
    a_lat = np.sum(a_ref[:, :2] * n_hat, axis=1)
    a_lon = np.hypot(np.sum(a_ref[:, :2] * t_hat, axis=1), a_ref[:, 2])
    roll_err = np.degrees(phi - np.arctan(a_lat / G_FT_S2))
    p, q, r = rates[:, 0], rates[:, 1], rates[:, 2]
    psi_dot = (q * np.sin(phi) + r * np.cos(phi)) / np.cos(theta)
    out |= {
        "rms_roll_error_deg": T.rms(roll_err),
        "rms_roll_rate_deg_s": T.rms(np.degrees(p)),
        "rms_pitch_rate_deg_s": T.rms(np.degrees(q)),
        "rms_heading_rate_error_deg_s": T.rms(np.degrees(psi_dot - ref.heading_rate_rad_s)),
        "max_abs_roll_deg": _max(np.degrees(np.abs(phi))),
        "max_abs_pitch_deg": _max(np.degrees(np.abs(theta))),
    }

    # Effort and rate, normalised.
    u = log.commands[:n] / input_scale
    k = 1
    if log.command_sample_time_s is not None and n > 1:
        k = max(1, int(round(log.command_sample_time_s / float(np.median(np.diff(t))))))
    us, ts = u[::k], t[::k]
    rate = np.diff(us, axis=0) / np.diff(ts)[:, None] if len(ts) > 1 else np.zeros((1, 13))
    for name, cols in (("control", slice(0, 13)), ("rotor", _ROTORS), ("pusher", _PUSHER), ("surface", _SURFACES)):
        out[f"{name}_effort_rms"] = T.rms(u[:, cols])
        out[f"{name}_rate_rms"] = float(np.sqrt(np.mean(rate[:, cols] ** 2)))

    # Comfort.
    f = log.specific_force_body_ft_s2
    f = specific_force_from_velocity(t, vel, euler) if f is None else f[:n]
    f_dev = np.linalg.norm(f - np.array([0.0, 0.0, -G_FT_S2]), axis=1) / G_FT_S2
    jerk = _windowed_rate(t, f, JERK_WINDOW_S)
    jerk_g = np.linalg.norm(jerk, axis=1) / G_FT_S2
    out |= {
        "rms_specific_force_deviation_g": T.rms(f_dev),
        "max_specific_force_deviation_g": _max(f_dev),
        "rms_jerk_g_s": float(np.sqrt(np.mean(jerk_g**2))) if len(jerk_g) else 0.0,
        "max_jerk_g_s": _max(jerk_g),
    }

    # Cross-axis coupling.
    lon_man = (a_lon >= MANOEUVRE_ACCEL_FT_S2) & (a_lon >= MANOEUVRE_DOMINANCE * np.abs(a_lat))
    lat_man = (np.abs(a_lat) >= MANOEUVRE_ACCEL_FT_S2) & (np.abs(a_lat) >= MANOEUVRE_DOMINANCE * a_lon)
    lon_err = np.hypot(along, alt_err)
    out |= {
        "longitudinal_manoeuvre_time_s": T.seconds(lon_man),
        "lateral_manoeuvre_time_s": T.seconds(lat_man),
        "lateral_error_in_longitudinal_rms_ft": T.rms(cross, lon_man),
        "lateral_error_in_longitudinal_max_ft": _max(np.abs(cross), lon_man),
        "roll_error_in_longitudinal_rms_deg": T.rms(roll_err, lon_man),
        "longitudinal_error_in_lateral_rms_ft": T.rms(lon_err, lat_man),
        "longitudinal_error_in_lateral_max_ft": _max(lon_err, lat_man),
        "pitch_rate_in_lateral_rms_deg_s": T.rms(np.degrees(q), lat_man),
    }

    # Constraints.
    limit = math.radians(ATTITUDE_LIMIT_DEG)
    over = (np.abs(phi) > limit) | (np.abs(theta) > limit)
    episodes = int(np.sum(over[1:] & ~over[:-1]) + over[0])
    worst = max(0.0, out["max_abs_roll_deg"] - ATTITUDE_LIMIT_DEG, out["max_abs_pitch_deg"] - ATTITUDE_LIMIT_DEG)
    lim = command_limits(actuators)
    tol = 1e-9 * (lim[:, 1] - lim[:, 0])
    cmd = log.commands[:n]
    beyond = np.any((cmd < lim[:, 0] - tol) | (cmd > lim[:, 1] + tol), axis=1)
    out |= {
        "attitude_violation_time_s": T.seconds(over),
        "attitude_violation_count": episodes,
        "attitude_violation_max_deg": worst,
        "command_limit_violation_time_s": T.seconds(beyond),
        "command_limit_violation_fraction": T.fraction(beyond),
        "constraints_satisfied": bool(not over.any() and not beyond.any()),
    }

    # Saturation of the commands and of the effector outputs.
    eff = log.effectors[:n]
    if eff.shape[1] == len(PHYSICAL_EFFECTOR_NAMES):
        out_names, out_lim = PHYSICAL_EFFECTOR_NAMES, nominal_limit_table(actuators)[:, :2]
    else:
        out_names, out_lim = EFFECTOR_NAMES, _saturation_limits(actuators)
    for kind, x, names, lim in (("command", cmd, EFFECTOR_NAMES, _saturation_limits(actuators)),
                                ("output", eff, out_names, out_lim)):
        saturated = _at_limit(x, lim)
        per = np.array([T.fraction(saturated[:, j]) for j in range(len(names))])
        j = int(np.argmax(per))
        out |= {
            f"{kind}_saturation_time_fraction": T.fraction(saturated.any(axis=1)),
            f"most_saturated_{kind}": names[j] if per[j] > 0.0 else "",
            f"most_saturated_{kind}_fraction": float(per[j]),
        }

    # The air.
    dcm = dcm_from_euler(euler)
    gust = np.zeros((n, 3)) if log.gust_body_ft_s is None else log.gust_body_ft_s[:n]
    air_ned = np.einsum("nij,nj->ni", dcm, gust)
    if log.wind_ned_ft_s is not None:
        air_ned += log.wind_ned_ft_s[:n]
    airspeed = np.linalg.norm(vel - air_ned, axis=1)
    out |= {
        "wind_max_ft_s": _max(np.linalg.norm(air_ned, axis=1)),
        "turbulence_rms_ft_s": T.rms(np.linalg.norm(gust, axis=1)),
        "airspeed_min_fps": float(np.min(airspeed)),
        "airspeed_max_fps": float(np.max(airspeed)),
    }

    # Energy.
    omega = np.abs(eff[:, :N_ROTORS])
    power_w = (LIFT_ROTOR_POWER_K * np.sum(omega[:, :8] ** 3, axis=1) + PUSHER_POWER_K * omega[:, 8] ** 3) * FT_LBF_TO_J
    out |= {
        "energy_estimate_kwh": float(np.sum(T.w * power_w) / 3.6e6),
        "mean_power_kw": float(np.sum(T.mean_w * power_w) / np.sum(T.mean_w) / 1e3),
    }

    # Run.
    simulated = float(log.time_s[-1] - log.time_s[0])
    out |= {
        "diverged": bool(log.diverged),
        "completed": log.stop_reason == "completed",
        "stop_reason": str(log.stop_reason),
        "simulated_time_s": simulated,
        "wall_time_s": float(log.wall_time_s),
        "realtime_factor": simulated / log.wall_time_s if log.wall_time_s > 0.0 else 0.0,
        "n_samples": int(len(log.time_s)),
        "n_nonfinite_samples": int(len(log.time_s) - _finite_rows(log)),
        "time_outside_model_domain_s": float(log.time_outside_model_domain_s),
        "model_domain_exit_time_s": (float(log.model_domain_exit_time_s)
                                     if math.isfinite(log.model_domain_exit_time_s) else NEVER_LEFT_MODEL_DOMAIN_S),
        "model_domain_violation": str(log.model_domain_violation),
    }
    out |= _solver_stats(log.solver_stats)
    return out


def _windowed_rate(t: np.ndarray, x: np.ndarray, window_s: float) -> np.ndarray:
    """Rate of change of ``x`` (N, k) between the means of consecutive complete windows of ``window_s``."""
    if len(t) < 2:
        return np.zeros((0, x.shape[1]))
    n_windows = int(math.floor((t[-1] - t[0]) / window_s + 1e-9))
    block = np.floor((t - t[0]) / window_s + 1e-9).astype(int)
    keep = block < n_windows
    if n_windows < 2:
        return np.zeros((0, x.shape[1]))
    counts = np.bincount(block[keep], minlength=n_windows)
    means = np.stack([np.bincount(block[keep], x[keep, c], minlength=n_windows) for c in range(x.shape[1])], axis=1)
    full = counts > 0
    means = means[full] / counts[full, None]
    centres = (np.flatnonzero(full) + 0.5) * window_s
    return np.diff(means, axis=0) / np.diff(centres)[:, None]


def _solver_stats(stats: Any) -> dict[str, Any]:
    """``solver_<key>``: numbers, booleans and text as they are, numeric sequences as mean and max."""
    out: dict[str, Any] = {}
    for key, value in dict(stats).items():
        name = f"solver_{key}"
        if isinstance(value, (bool, np.bool_)):
            out[name] = bool(value)
        elif isinstance(value, (int, np.integer)):
            out[name] = int(value)
        elif isinstance(value, (float, np.floating)):
            out[name] = float(value)
        elif isinstance(value, str):
            out[name] = value
        else:
            arr = np.asarray(value, dtype=float).reshape(-1)
            out[f"{name}_mean"] = float(arr.mean()) if len(arr) else 0.0
            out[f"{name}_max"] = float(arr.max()) if len(arr) else 0.0
    return out
