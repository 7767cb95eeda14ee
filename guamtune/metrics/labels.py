"""Human labels, with units, of the metrics' keys: the one table the terminal's tables and the figures use.

Units are in parentheses (a square bracket is markup to rich).  Besides every key ``compute_metrics`` returns,
the table names what the closed-loop runner adds, the MPC's solver statistics (``solver_<key>``) and the
time series the metrics summarise (``path_deviation_ft``, ``position_error_ft``), which the figures plot.
"""

from __future__ import annotations

from types import MappingProxyType

from guamtune.metrics.metrics import ATTITUDE_LIMIT_DEG
from guamtune.vehicle.numbering import PAPER_ROTOR_NAMES

METRIC_LABELS = MappingProxyType({
    # Tracking.
    "max_path_deviation_ft": "max path deviation (ft)",
    "rms_path_deviation_ft": "RMS path deviation (ft)",
    "max_position_error_ft": "max position error (ft)",
    "rms_position_error_ft": "RMS position error (ft)",
    "final_position_error_ft": "final position error (ft)",
    "rms_velocity_error_ft_s": "RMS velocity error (ft/s)",
    "max_velocity_error_ft_s": "max velocity error (ft/s)",
    "rms_along_track_error_ft": "RMS along-track error (ft)",
    "rms_cross_track_error_ft": "RMS cross-track error (ft)",
    "max_cross_track_error_ft": "max cross-track error (ft)",
    "rms_altitude_error_ft": "RMS altitude error (ft)",
    "max_altitude_error_ft": "max altitude error (ft)",
    "rms_heading_error_deg": "RMS heading error (deg)",
    "max_heading_error_deg": "max heading error (deg)",
    # Attitude and damping.
    "rms_roll_error_deg": "RMS roll error from the coordinated-turn bank (deg)",
    "rms_roll_rate_deg_s": "RMS roll rate (deg/s)",
    "rms_pitch_rate_deg_s": "RMS pitch rate (deg/s)",
    "rms_heading_rate_error_deg_s": "RMS heading-rate error (deg/s)",
    "max_abs_roll_deg": "max |roll| (deg)",
    "max_abs_pitch_deg": "max |pitch| (deg)",
    # Effort.
    "control_effort_rms": "control effort, RMS (normalised)",
    "rotor_effort_rms": "lift-rotor effort, RMS (normalised)",
    "pusher_effort_rms": "pusher effort, RMS (normalised)",
    "surface_effort_rms": "surface effort, RMS (normalised)",
    "control_rate_rms": "control rate, RMS (normalised, 1/s)",
    "rotor_rate_rms": "lift-rotor rate, RMS (normalised, 1/s)",
    "pusher_rate_rms": "pusher rate, RMS (normalised, 1/s)",
    "surface_rate_rms": "surface rate, RMS (normalised, 1/s)",
    # Comfort.
    "rms_specific_force_deviation_g": "RMS specific-force deviation (g)",
    "max_specific_force_deviation_g": "max specific-force deviation (g)",
    "rms_jerk_g_s": "RMS jerk (g/s)",
    "max_jerk_g_s": "max jerk (g/s)",
    # Cross-axis coupling.
    "longitudinal_manoeuvre_time_s": "time in longitudinal manoeuvres (s)",
    "lateral_manoeuvre_time_s": "time in lateral manoeuvres (s)",
    "lateral_error_in_longitudinal_rms_ft": "cross-track error in longitudinal manoeuvres, RMS (ft)",
    "lateral_error_in_longitudinal_max_ft": "cross-track error in longitudinal manoeuvres, max (ft)",
    "roll_error_in_longitudinal_rms_deg": "roll error in longitudinal manoeuvres, RMS (deg)",
    "longitudinal_error_in_lateral_rms_ft": "along-track and altitude error in lateral manoeuvres, RMS (ft)",
    "longitudinal_error_in_lateral_max_ft": "along-track and altitude error in lateral manoeuvres, max (ft)",
    "pitch_rate_in_lateral_rms_deg_s": "pitch rate in lateral manoeuvres, RMS (deg/s)",
    # Constraints.
    "attitude_violation_time_s": f"time beyond the {ATTITUDE_LIMIT_DEG:g} deg attitude limit (s)",
    "attitude_violation_count": f"excursions beyond the {ATTITUDE_LIMIT_DEG:g} deg attitude limit",
    "attitude_violation_max_deg": f"worst excess over the {ATTITUDE_LIMIT_DEG:g} deg attitude limit (deg)",
    "command_limit_violation_time_s": "time with a command beyond its limits (s)",
    "command_limit_violation_fraction": "time with a command beyond its limits (fraction)",
    "constraints_satisfied": "constraints satisfied (attitude, command limits)",
    # Saturation.
    "command_saturation_time_fraction": "time with a command at its limit (fraction)",
    "most_saturated_command": "command longest at its limit",
    "most_saturated_command_fraction": "its time at the limit (fraction)",
    "output_saturation_time_fraction": "time with an effector output at its limit (fraction)",
    "most_saturated_output": "effector output longest at its limit",
    "most_saturated_output_fraction": "its time at the limit, output (fraction)",
    # The air.
    "wind_max_ft_s": "max wind, steady + gusts + turbulence (ft/s)",
    "turbulence_rms_ft_s": "RMS turbulence (ft/s)",
    "airspeed_min_fps": "min airspeed (ft/s)",
    "airspeed_max_fps": "max airspeed (ft/s)",
    # Energy.
    "energy_estimate_kwh": "energy estimate (kWh)",
    "mean_power_kw": "mean shaft power estimate (kW)",
    # Run.
    "diverged": "diverged",
    "completed": "completed",
    "stop_reason": "stop reason",
    "simulated_time_s": "simulated time (s)",
    "wall_time_s": "wall time (s)",
    "realtime_factor": "faster than real time (x)",
    "n_samples": "logged samples",
    "n_nonfinite_samples": "non-finite samples",
    "time_outside_model_domain_s": "time outside the aero model's domain (s)",
    "model_domain_exit_time_s": "first exit from the aero model's domain, -1 if none (s)",
    "model_domain_violation": "why the aero model was outside its domain (first exit)",
    # Added by the closed-loop runner.
    "flight_wall_time_s": "wall time of the flight (s)",
    "trim_residual": "initial trim residual (ft/s^2, rad/s^2)",
    "aero": "aero model",
    "model_extensions": "the aero model's optional extensions flown (vehicle.slow_rotor_blending, rearward_hold_kt)",
    "fault_knowledge": "fault knowledge (none, measured, estimated, declared)",
    # The effectiveness estimator's (fault knowledge estimated).
    "estimator_isolated_rotor": "rotor the estimator isolated as failed",
    "estimator_detection_time_s": "estimator's detection time, -1 if none (s)",
    "estimator_detection_delay_s": "estimator's detection time after the fault's start, -1 if none (s)",
    **{f"estimator_effectiveness_{name}": f"estimated effectiveness of {name} at the end (force fraction)"
       for name in PAPER_ROTOR_NAMES},
    "estimator_final_error": "estimated effectiveness, worst error over the rotors at the end",
    "estimator_rms_error_after_detection": "estimated effectiveness, worst error over the rotors, RMS after the "
                                           "detection (-1 if none)",
    # The MPC's solver statistics.
    "solver_solves": "QP solves",
    "solver_mean_iterations": "mean QP iterations",
    "solver_max_iterations": "max QP iterations",
    "solver_mean_solve_ms": "mean QP solve time (ms)",
    "solver_max_solve_ms": "max QP solve time (ms)",
    "solver_mean_build_ms": "mean QP build time (ms)",
    "solver_model_updates": "MPC model updates",
    "solver_fallbacks": "QP fallbacks",
    "solver_fallback_fraction": "QP fallbacks (fraction of solves)",
    # Time series the metrics summarise.
    "path_deviation_ft": "path deviation (ft)",
    "position_error_ft": "position error (ft)",
})


def metric_label(key: str) -> str:
    """The label of ``key``; an unknown key (a new solver statistic) as it is."""
    return METRIC_LABELS.get(key, key)
