"""The plant's state derivative in plain numpy, written apart from the kernels so that tests can check them.

Same equations and conventions as ``plant_kernels.py`` (see its docstring), from the vehicle's configuration
and its Python ``forces_moments``, not from the kernels' packed tables.
"""

from __future__ import annotations

import numpy as np

from guamtune.simulation.atmosphere import standard_atmosphere
from guamtune.simulation.effectors import (
    F_BIAS,
    F_BIAS_T0,
    F_BIAS_T1,
    F_EFFECTIVENESS,
    F_EFFECTIVENESS_T0,
    F_EFFECTIVENESS_T1,
    F_HI,
    F_LIMIT_T0,
    F_LIMIT_T1,
    F_LO,
    F_PRESCALE,
    F_PRESCALE_T0,
    F_PRESCALE_T1,
    F_RATE,
    F_SCALE,
    F_SCALE_T0,
    F_SCALE_T1,
    F_STUCK_T0,
    F_STUCK_T1,
    F_STUCK_VALUE,
    N_ROTORS,
    fault_table,
    nominal_limit_table,
)
from guamtune.simulation.kinematics import dcm_body_to_ned
from guamtune.simulation.plant import ACTUATORS, FAULT_TIME_TOLERANCE_S, ROTOR_RATES, Plant
from guamtune.vehicle.numbering import gang_surfaces


def numpy_derivative(
    plant: Plant, state: np.ndarray, commands13: np.ndarray, t_s: float = 0.0, fault_memory: np.ndarray | None = None
) -> np.ndarray:
    """What ``plant.derivative`` computes, in numpy (``fault_memory`` is read, never written)."""
    cfg = plant.config
    act = cfg.actuators
    model = plant.options.propulsor_model
    x = np.array(state, dtype=float)
    cmd = np.asarray(commands13, dtype=float)
    memory = plant.new_fault_memory() if fault_memory is None else np.array(fault_memory, dtype=float)

    # Effector limits and faults at t_s.
    nominal = nominal_limit_table(act)
    faults = fault_table(plant.options.faults, nominal)
    t = t_s + FAULT_TIME_TOLERANCE_S

    def active(t0: int, t1: int) -> np.ndarray:
        return (faults[:, t0] <= t) & (t < faults[:, t1])

    limited = active(F_LIMIT_T0, F_LIMIT_T1)
    lo = np.where(limited, faults[:, F_LO], nominal[:, 0])
    hi = np.where(limited, faults[:, F_HI], nominal[:, 1])
    rate = np.where(limited, faults[:, F_RATE], nominal[:, 2])
    scale = np.where(active(F_SCALE_T0, F_SCALE_T1), faults[:, F_SCALE], 1.0)
    prescale = np.where(active(F_PRESCALE_T0, F_PRESCALE_T1), faults[:, F_PRESCALE], 1.0)
    bias = np.where(active(F_BIAS_T0, F_BIAS_T1), faults[:, F_BIAS], 0.0)
    effectiveness = np.where(active(F_EFFECTIVENESS_T0, F_EFFECTIVENESS_T1), faults[:, F_EFFECTIVENESS], 1.0)
    stuck_on = active(F_STUCK_T0, F_STUCK_T1)
    given = faults[:, F_STUCK_VALUE]
    capture = np.where(np.isnan(given), np.clip(x[ACTUATORS], lo, hi), given)
    memory = np.where(stuck_on & np.isnan(memory), capture, memory)

    # Commands onto the physical effectors; a stuck actuator is pinned at its position, its command set to it.
    cmd_c = np.clip(prescale * np.concatenate([cmd[:N_ROTORS], gang_surfaces(cmd[N_ROTORS:])]), lo, hi)
    rotor_pos = slice(ACTUATORS.start, ACTUATORS.start + N_ROTORS)
    surface_pos = slice(ACTUATORS.start + N_ROTORS, ACTUATORS.stop)
    if model == "ideal":
        x[rotor_pos] = cmd_c[:N_ROTORS]
        x[ROTOR_RATES] = 0.0
    cmd_c = np.where(stuck_on, memory, cmd_c)
    x[ACTUATORS] = np.where(stuck_on, memory, x[ACTUATORS])
    x[ROTOR_RATES] = np.where(stuck_on[:N_ROTORS], 0.0, x[ROTOR_RATES])

    # Actuator dynamics.
    dx = np.zeros_like(x)
    wn, zeta = act.rotor_natural_frequency_rad_s, act.rotor_damping
    w, r_lim = x[rotor_pos], rate[:N_ROTORS]
    if model == "first_order":
        wdot = np.clip(wn * (cmd_c[:N_ROTORS] - w), -r_lim, r_lim)
        dx[rotor_pos] = wdot
    elif model == "second_order":
        wd = x[ROTOR_RATES]
        wdot = np.clip(wd, -r_lim, r_lim)
        acc = wn**2 * (cmd_c[:N_ROTORS] - w) - 2.0 * zeta * wn * wdot
        acc[((wd >= r_lim) & (acc > 0.0)) | ((wd <= -r_lim) & (acc < 0.0))] = 0.0
        dx[rotor_pos] = wdot
        dx[ROTOR_RATES] = acc
    else:
        wdot = np.zeros(N_ROTORS)
    s_lim = rate[N_ROTORS:]
    dx[surface_pos] = np.clip(act.surface_bandwidth_rad_s * (cmd_c[N_ROTORS:] - x[surface_pos]), -s_lim, s_lim)

    # Effector outputs: scale * clip(position + bias, limits).
    pos = x[ACTUATORS] + bias
    wdot = np.where(((pos[:N_ROTORS] >= hi[:N_ROTORS]) & (wdot > 0.0))
                    | ((pos[:N_ROTORS] <= lo[:N_ROTORS]) & (wdot < 0.0)), 0.0, wdot)
    out = scale * np.clip(pos, lo, hi)
    out_rate = scale[:N_ROTORS] * wdot
    rotors, surfaces = out[:N_ROTORS], out[N_ROTORS:]

    # Rigid body.
    vel, omega, quat = x[3:6], x[6:9], x[9:13]
    dcm = dcm_body_to_ned(quat)
    v_air = vel - dcm.T @ np.asarray(plant.options.wind_ned_ft_s)
    _, _, rho, a = standard_atmosphere(-x[2])
    # An effectiveness fault: the aerodynamics see the rotor at sqrt(effectiveness) x its speed.
    aero = np.sqrt(effectiveness[:N_ROTORS]) * rotors
    fm = plant.vehicle.forces_moments(np.concatenate([v_air, omega]), aero, surfaces, rho, a)
    inertia = np.asarray(cfg.inertia_slugft2, dtype=float)
    h_axis = plant.vehicle.rotor_momentum_axes()
    h = h_axis.T @ rotors
    h_dot = h_axis.T @ out_rate
    dx[0:3] = dcm @ vel
    dx[3:6] = fm[:3] / cfg.mass_slug + dcm.T @ np.array([0.0, 0.0, cfg.g_ft_s2]) - np.cross(omega, vel)
    dx[6:9] = np.linalg.solve(inertia, fm[3:] - np.cross(omega, inertia @ omega) - (h_dot + np.cross(omega, h)))
    q0, q1, q2, q3 = quat
    p, q, r = omega
    dx[9:13] = 0.5 * np.array([-q1 * p - q2 * q - q3 * r, q0 * p + q2 * r - q3 * q, q0 * q + q3 * p - q1 * r,
                               q0 * r + q1 * q - q2 * p])
    return dx
