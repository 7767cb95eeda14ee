"""The plant's numba kernels: the state layout they read, RK4 over the 6-DOF with rotor gyroscopics,
actuators and faults, the abort checks; ``bind_kernels`` binds them to a vehicle kernel.

State layout (``N_STATES = 36``):

====== ========================================================================================
0-2    position of the CG, NED, ft (north, east, down; altitude is ``-x[2]``)
3-5    body velocity ``u, v, w`` over the ground, ft/s
6-8    body rates ``p, q, r``, rad/s
9-12   attitude quaternion ``q0..q3``, scalar first, body to NED (renormalised every step)
13-26  actuator positions before faults, physical order: rotors N1..N9 (rad/s), then left/right aileron,
       left/right elevator, rudder (rad)
27-35  rotor speed rates N1..N9, rad/s^2 (states of the second-order propulsors; zero otherwise)
====== ========================================================================================

The first 13 entries are the rigid body (``N_RIGID_BODY``).  Commands are the 13 controller effectors
``[N1..N9, flap, aileron, elevator, rudder]`` (rad/s, rad), held over each step, ganged onto the 5 physical
surfaces, pre-scaled and clipped to the (possibly faulted) position limits before the actuators.  Effector
*outputs*, what the vehicle model and the controller's sensors see, are the actuator positions after faults
(``Fault``: bias, limits, post-scale; a stuck actuator is held).  The vehicle model sees each rotor at its *aero
speed*, its output times sqrt(effectiveness) (``Fault`` kind ``effectiveness``: a rotor making a fraction of its
forces at the speed it turns); the gyroscopic terms, the log and the sensors see its output.

Equations (the paper's Eq. (1) in vector form, MODEL.md "Rigid-body and propulsor gyroscopics")::

    pos' = R v,    v' = F/m + R^T [0, 0, g] - omega x v,
    I omega' = M - omega x (I omega) - (Hdot + omega x H),    H = sum_k axis_k I_k s_k Omega_k,
    quat' = 0.5 quat * [0, omega]

with ``s_k`` the sense of rotation the vehicle gives its rotor k (``Vehicle.rotor_rotation_sign``: GUAM's spin
label for the polynomial model unless ``rotor_spin: torque_consistent``, the sense of its reaction torque for
the buildup model), and ``F, M`` from the vehicle kernel at the air-relative velocity and rates ``v - R^T wind - v_gust`` and
``omega + omega_gust`` and the standard atmosphere at the current altitude.  The air is a row of ``N_AIR = 9``
per step (``AIR_*``): the wind (NED, ft/s), the body-axis linear gusts (ft/s) and the angular gusts (rad/s), the
signs of ``guamtune.simulation.weather``.  Ideal propulsors change speed only at step boundaries, so they add no
``Hdot`` (GUAM's ideal propulsor has none either).

Every evaluation of ``fm`` returns the vehicle model's validity flag (NASA's polynomial model has none outside its
branches, and returns zero forces there); ``integrate`` notes it in the run's domain record (``D_*``, a few floats,
no Python per step) and, unless the record says "record", stops the run with ``STATUS_DOMAIN`` as GUAM's
simulation does.

The kernels that call the vehicle's compiled ``fm`` take it as an argument; ``bind_kernels`` binds it in a generated
module (``guamtune._jit.bind_kernel``) so that numba compiles them once per machine and vehicle kernel and
caches them on disk, like every other kernel.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
from numba import njit

from guamtune.simulation.atmosphere import standard_atmosphere_nb
from guamtune.simulation.effectors import (
    F_BIAS,
    F_BIAS_T0,
    F_EFFECTIVENESS,
    F_EFFECTIVENESS_T0,
    F_HI,
    F_LIMIT_T0,
    F_LO,
    F_PRESCALE,
    F_PRESCALE_T0,
    F_RATE,
    F_SCALE,
    F_SCALE_T0,
    F_STUCK_T0,
    F_STUCK_VALUE,
    N_EFFECTORS,
    N_ROTORS,
    N_SURFACES,
)
from guamtune.vehicle.base import Vehicle
from guamtune.vehicle.numbering import GANG_MATRIX

PROPULSOR_MODELS = ("ideal", "first_order", "second_order")
N_COMMANDS = 13

POSITION = slice(0, 3)
VELOCITY = slice(3, 6)
RATES = slice(6, 9)
QUATERNION = slice(9, 13)
N_RIGID_BODY = 13
ACTUATORS = slice(13, 13 + N_EFFECTORS)
ROTOR_RATES = slice(13 + N_EFFECTORS, 13 + N_EFFECTORS + N_ROTORS)
N_STATES = 13 + N_EFFECTORS + N_ROTORS
#: Columns of a row of the air the kernels read: wind NED ft/s, linear gust body ft/s, angular gust body rad/s.
AIR_WIND, AIR_GUST, AIR_GUST_RATES = slice(0, 3), slice(3, 6), slice(6, 9)
N_AIR = 9
_ACT0 = ACTUATORS.start
_RATE0 = ROTOR_RATES.start

# Layout of the constants vector the kernels read.
_C_MASS, _C_G, _C_I, _C_IINV, _C_H = 0, 1, 2, 11, 20
_C_SURF_BW, _C_WN, _C_ZETA, _C_MODEL = 47, 48, 49, 50
_N_CONSTS = 51

# Columns of the per-step effector table: limits, rate limit, post-scale and pre-scale factors, bias, stuck
# position (NaN: not stuck), aero speed factor (rotors: sqrt of the effectiveness).
_E_LO, _E_HI, _E_RATE, _E_SCALE, _E_PRESCALE, _E_BIAS, _E_STUCK, _E_AERO = range(8)
_N_E = 8

#: State entries smaller than this are set to zero after each step: a state decaying towards exactly zero (a
#: centred surface, a settled rotor's rate) would otherwise turn subnormal, which makes x86 arithmetic ~100x slower.
FLUSH_TO_ZERO_BELOW = 1e-150

#: A fault whose start time is within this of a step's time counts as started (step times are t0 + i*dt).
FAULT_TIME_TOLERANCE_S = 1e-9

STATUS_OK = 0
STATUS_NONFINITE = 1
STATUS_GROUND = 2
STATUS_ROLL = 3
STATUS_PITCH = 4
STATUS_RATE = 5
STATUS_SPEED = 6
STATUS_BAD_COMMAND = 7
STATUS_DOMAIN = 8
STOP_REASONS = {
    STATUS_OK: "completed",
    STATUS_NONFINITE: "non-finite state",
    STATUS_GROUND: "ground contact",
    STATUS_ROLL: "roll limit exceeded",
    STATUS_PITCH: "pitch limit exceeded",
    STATUS_RATE: "body rate limit exceeded",
    STATUS_SPEED: "speed limit exceeded",
    STATUS_BAD_COMMAND: "non-finite command",
    STATUS_DOMAIN: "outside the aero model's domain",
}

# The domain record (``Plant.new_domain_record``), one per run, updated in place by ``integrate``: what to do
# outside the vehicle model's domain (0 stop, 1 record), the time of the first exit (NaN: none; the end of the
# first step any of whose four evaluations the vehicle kernel flagged), the time spent outside (steps with a
# flagged evaluation), a scratch flag of the current step, the kernel's code and its inputs at the first exit.
DOMAIN_STOP, DOMAIN_RECORD = 0.0, 1.0
D_MODE, D_EXIT_T, D_OUTSIDE_S, D_STEP_FLAG, D_EXIT_FLAG = 0, 1, 2, 3, 4
D_X6 = slice(5, 11)
D_ROTORS = slice(11, 11 + N_ROTORS)
D_SURFACES = slice(11 + N_ROTORS, 11 + N_ROTORS + N_SURFACES)
N_DOMAIN = 11 + N_ROTORS + N_SURFACES


# ----------------------------------------------------------------------------------------------------------
# Kernels that do not depend on the vehicle (cached).


@njit(cache=True)
def _clip(x, lo, hi):
    return lo if x < lo else (hi if x > hi else x)


@njit(cache=True)
def _active(t, faults, j, c0):
    """Whether the fault whose (start, stop) columns start at ``c0`` is active on effector ``j`` at ``t``."""
    return faults[j, c0] <= t < faults[j, c0 + 1]


@njit(cache=True)
def _effector_table(t_s, x, nominal, faults, memory, eff):
    """Fill ``eff`` with each effector's limits, factors, bias and stuck position at ``t_s``.

    A stuck fault without a given value captures the actuator's position into ``memory`` the first time it is
    active.
    """
    t = t_s + FAULT_TIME_TOLERANCE_S
    for j in range(N_EFFECTORS):
        if _active(t, faults, j, F_LIMIT_T0):
            lo, hi, rate = faults[j, F_LO], faults[j, F_HI], faults[j, F_RATE]
        else:
            lo, hi, rate = nominal[j, 0], nominal[j, 1], nominal[j, 2]
        stuck = np.nan
        if _active(t, faults, j, F_STUCK_T0):
            if math.isnan(memory[j]):
                given = faults[j, F_STUCK_VALUE]
                memory[j] = _clip(x[_ACT0 + j], lo, hi) if math.isnan(given) else given
            stuck = memory[j]
        eff[j, _E_LO] = lo
        eff[j, _E_HI] = hi
        eff[j, _E_RATE] = rate
        eff[j, _E_SCALE] = faults[j, F_SCALE] if _active(t, faults, j, F_SCALE_T0) else 1.0
        eff[j, _E_PRESCALE] = faults[j, F_PRESCALE] if _active(t, faults, j, F_PRESCALE_T0) else 1.0
        eff[j, _E_BIAS] = faults[j, F_BIAS] if _active(t, faults, j, F_BIAS_T0) else 0.0
        eff[j, _E_STUCK] = stuck
        eff[j, _E_AERO] = math.sqrt(faults[j, F_EFFECTIVENESS]) if _active(t, faults, j, F_EFFECTIVENESS_T0) else 1.0


@njit(cache=True)
def _apply_commands(x, cmd13, eff, consts, cmd_c):
    """Gang, pre-scale and clip the 13 commands onto the 14 physical effectors; ideal propulsors take theirs at
    once; a stuck actuator is pinned at its position (its command set to it, so that its dynamics rest)."""
    for k in range(N_ROTORS):
        cmd_c[k] = _clip(eff[k, _E_PRESCALE] * cmd13[k], eff[k, _E_LO], eff[k, _E_HI])
    for i in range(N_SURFACES):
        s = 0.0
        for c in range(4):
            s += GANG_MATRIX[i, c] * cmd13[N_ROTORS + c]
        j = N_ROTORS + i
        cmd_c[j] = _clip(eff[j, _E_PRESCALE] * s, eff[j, _E_LO], eff[j, _E_HI])
    if consts[_C_MODEL] == 0.0:
        for k in range(N_ROTORS):
            x[_ACT0 + k] = cmd_c[k]
            x[_RATE0 + k] = 0.0
    for j in range(N_EFFECTORS):
        held = eff[j, _E_STUCK]
        if not math.isnan(held):
            cmd_c[j] = held
            x[_ACT0 + j] = held
            if j < N_ROTORS:
                x[_RATE0 + j] = 0.0


@njit(cache=True)
def _effector_outputs(x, cmd_c, eff, consts, rotors, rotor_acc, surfaces):
    """Effector outputs, ``scale * clip(position + bias, limits)``, and the rotor accelerations the gyroscopic
    term needs."""
    model = consts[_C_MODEL]
    for k in range(N_ROTORS):
        lo, hi, rate = eff[k, _E_LO], eff[k, _E_HI], eff[k, _E_RATE]
        held = eff[k, _E_STUCK]
        w = x[_ACT0 + k] if math.isnan(held) else held
        if model == 0.0 or not math.isnan(held):
            wd = 0.0
        elif model == 1.0:
            wd = _clip(consts[_C_WN] * (cmd_c[k] - w), -rate, rate)
        else:
            wd = _clip(x[_RATE0 + k], -rate, rate)
        pos = w + eff[k, _E_BIAS]
        if (pos >= hi and wd > 0.0) or (pos <= lo and wd < 0.0):
            wd = 0.0
        rotors[k] = eff[k, _E_SCALE] * _clip(pos, lo, hi)
        rotor_acc[k] = eff[k, _E_SCALE] * wd
    for i in range(N_SURFACES):
        j = N_ROTORS + i
        held = eff[j, _E_STUCK]
        pos = (x[_ACT0 + j] if math.isnan(held) else held) + eff[j, _E_BIAS]
        surfaces[i] = eff[j, _E_SCALE] * _clip(pos, eff[j, _E_LO], eff[j, _E_HI])


@njit(cache=True)
def _actuator_derivative(x, cmd_c, eff, consts, dx):
    """Surfaces: rate-limited first order; propulsors: none (ideal), first order or second order, rate-limited."""
    model = consts[_C_MODEL]
    wn, zeta = consts[_C_WN], consts[_C_ZETA]
    for k in range(N_ROTORS):
        rate = eff[k, _E_RATE]
        w = x[_ACT0 + k]
        if model == 0.0:
            dx[_ACT0 + k] = 0.0
            dx[_RATE0 + k] = 0.0
        elif model == 1.0:
            dx[_ACT0 + k] = _clip(wn * (cmd_c[k] - w), -rate, rate)
            dx[_RATE0 + k] = 0.0
        else:
            wd = x[_RATE0 + k]
            wd_c = _clip(wd, -rate, rate)
            acc = wn * wn * (cmd_c[k] - w) - 2.0 * zeta * wn * wd_c
            if (wd >= rate and acc > 0.0) or (wd <= -rate and acc < 0.0):
                acc = 0.0
            dx[_ACT0 + k] = wd_c
            dx[_RATE0 + k] = acc
    bw = consts[_C_SURF_BW]
    for i in range(N_SURFACES):
        j = N_ROTORS + i
        dx[_ACT0 + j] = _clip(bw * (cmd_c[j] - x[_ACT0 + j]), -eff[j, _E_RATE], eff[j, _E_RATE])


@njit(cache=True)
def _normalise_quaternion(x):
    n = math.sqrt(x[9] * x[9] + x[10] * x[10] + x[11] * x[11] + x[12] * x[12])
    for i in range(9, 13):
        x[i] /= n


@njit(cache=True)
def _stop_status(x, stop):
    """Which abort condition, if any, the state ``x`` meets (``stop`` from ``StopLimits.to_array``)."""
    if stop[0] > 0.0 and x[2] > 0.0:
        return STATUS_GROUND
    q0, q1, q2, q3 = x[9], x[10], x[11], x[12]
    if stop[1] < math.inf and abs(math.atan2(2.0 * (q0 * q1 + q2 * q3), 1.0 - 2.0 * (q1 * q1 + q2 * q2))) > stop[1]:
        return STATUS_ROLL
    if stop[2] < math.inf and abs(math.asin(_clip(2.0 * (q0 * q2 - q3 * q1), -1.0, 1.0))) > stop[2]:
        return STATUS_PITCH
    if x[6] * x[6] + x[7] * x[7] + x[8] * x[8] > stop[3] * stop[3]:
        return STATUS_RATE
    if x[3] * x[3] + x[4] * x[4] + x[5] * x[5] > stop[4] * stop[4]:
        return STATUS_SPEED
    return STATUS_OK


@njit(cache=True)
def _note_outside(dom, flag, x6, rotors, surfaces):
    """The vehicle kernel flagged an evaluation: mark the step; at the first exit keep the code and the inputs."""
    dom[D_STEP_FLAG] = flag
    if math.isnan(dom[D_EXIT_T]) and dom[D_EXIT_FLAG] == 0.0:
        dom[D_EXIT_FLAG] = flag
        for i in range(6):
            dom[D_X6.start + i] = x6[i]
        for k in range(N_ROTORS):
            dom[D_ROTORS.start + k] = rotors[k]
        for i in range(N_SURFACES):
            dom[D_SURFACES.start + i] = surfaces[i]


@njit(cache=True)
def _workspace():
    """Scratch arrays of one derivative evaluation: rotors, rotor accelerations, surfaces, fm input, fm output,
    rotor aero speeds."""
    return np.empty(N_ROTORS), np.empty(N_ROTORS), np.empty(N_SURFACES), np.empty(6), np.empty(6), np.empty(N_ROTORS)


@njit(cache=True)
def effector_positions_at(x_in, t_s, consts, nominal, faults, memory):
    x = x_in.copy()
    eff = np.empty((N_EFFECTORS, _N_E))
    _effector_table(t_s, x, nominal, faults, memory, eff)
    rotors, rotor_acc, surfaces, _, _, _ = _workspace()
    # Positions do not depend on the commands (only first-order rotor rates do); the states stand in for them.
    _effector_outputs(x, x[_ACT0:_RATE0].copy(), eff, consts, rotors, rotor_acc, surfaces)
    out = np.empty(N_EFFECTORS)
    out[:N_ROTORS] = rotors
    out[N_ROTORS:] = surfaces
    return out


# ----------------------------------------------------------------------------------------------------------
# Kernels that call the vehicle's fm: inlined into the bound entry points of ``bind_kernels`` (so numba never has
# to pass the kernel as a run-time value, which would make the entry points uncachable).


@njit(inline="always")
def _rigid_body_derivative(x, rotors, aero, rotor_acc, surfaces, rho, a, wind, consts, fm, params, x6, fm_out, dom,
                           dx):
    """Write the 13 rigid-body derivatives into ``dx[:13]``; a flagged vehicle evaluation is noted in ``dom``.

    ``rotors`` are the rotor speeds (gyroscopic terms), ``aero`` the speeds the vehicle model sees."""
    u, v, w = x[3], x[4], x[5]
    p, q, r = x[6], x[7], x[8]
    q0, q1, q2, q3 = x[9], x[10], x[11], x[12]
    r00 = 1.0 - 2.0 * (q2 * q2 + q3 * q3)
    r01 = 2.0 * (q1 * q2 - q0 * q3)
    r02 = 2.0 * (q1 * q3 + q0 * q2)
    r10 = 2.0 * (q1 * q2 + q0 * q3)
    r11 = 1.0 - 2.0 * (q1 * q1 + q3 * q3)
    r12 = 2.0 * (q2 * q3 - q0 * q1)
    r20 = 2.0 * (q1 * q3 - q0 * q2)
    r21 = 2.0 * (q2 * q3 + q0 * q1)
    r22 = 1.0 - 2.0 * (q1 * q1 + q2 * q2)
    dx[0] = r00 * u + r01 * v + r02 * w
    dx[1] = r10 * u + r11 * v + r12 * w
    dx[2] = r20 * u + r21 * v + r22 * w

    wn, we, wd = wind[0], wind[1], wind[2]
    x6[0] = u - (r00 * wn + r10 * we + r20 * wd) - wind[3]
    x6[1] = v - (r01 * wn + r11 * we + r21 * wd) - wind[4]
    x6[2] = w - (r02 * wn + r12 * we + r22 * wd) - wind[5]
    x6[3] = p + wind[6]
    x6[4] = q + wind[7]
    x6[5] = r + wind[8]
    code = fm(x6, aero, surfaces, rho, a, params, fm_out)
    if code != 0:
        _note_outside(dom, float(code), x6, aero, surfaces)

    m, g = consts[_C_MASS], consts[_C_G]
    dx[3] = fm_out[0] / m + g * r20 + r * v - q * w
    dx[4] = fm_out[1] / m + g * r21 + p * w - r * u
    dx[5] = fm_out[2] / m + g * r22 + q * u - p * v

    hx = hy = hz = hdx = hdy = hdz = 0.0
    for k in range(N_ROTORS):
        c = _C_H + 3 * k
        hx += consts[c] * rotors[k]
        hy += consts[c + 1] * rotors[k]
        hz += consts[c + 2] * rotors[k]
        hdx += consts[c] * rotor_acc[k]
        hdy += consts[c + 1] * rotor_acc[k]
        hdz += consts[c + 2] * rotor_acc[k]
    ci = _C_I
    lx = consts[ci] * p + consts[ci + 1] * q + consts[ci + 2] * r + hx
    ly = consts[ci + 3] * p + consts[ci + 4] * q + consts[ci + 5] * r + hy
    lz = consts[ci + 6] * p + consts[ci + 7] * q + consts[ci + 8] * r + hz
    mx = fm_out[3] - (q * lz - r * ly) - hdx
    my = fm_out[4] - (r * lx - p * lz) - hdy
    mz = fm_out[5] - (p * ly - q * lx) - hdz
    cv = _C_IINV
    dx[6] = consts[cv] * mx + consts[cv + 1] * my + consts[cv + 2] * mz
    dx[7] = consts[cv + 3] * mx + consts[cv + 4] * my + consts[cv + 5] * mz
    dx[8] = consts[cv + 6] * mx + consts[cv + 7] * my + consts[cv + 8] * mz

    dx[9] = -0.5 * (q1 * p + q2 * q + q3 * r)
    dx[10] = 0.5 * (q0 * p + q2 * r - q3 * q)
    dx[11] = 0.5 * (q0 * q + q3 * p - q1 * r)
    dx[12] = 0.5 * (q0 * r + q1 * q - q2 * p)


@njit(inline="always")
def _state_derivative(x, cmd_c, eff, consts, wind, fm, params, ws, dom, dx):
    rotors, rotor_acc, surfaces, x6, fm_out, aero = ws
    _effector_outputs(x, cmd_c, eff, consts, rotors, rotor_acc, surfaces)
    for k in range(N_ROTORS):
        aero[k] = eff[k, _E_AERO] * rotors[k]
    _, _, rho, a = standard_atmosphere_nb(-x[2])
    _rigid_body_derivative(x, rotors, aero, rotor_acc, surfaces, rho, a, wind, consts, fm, params, x6, fm_out, dom,
                           dx)
    _actuator_derivative(x, cmd_c, eff, consts, dx)


@njit(inline="always")
def _rk4_step(x, cmd_c, eff, consts, wind, dt, fm, params, ws, dom, k, xt):
    """One classical RK4 step of ``x`` in place, commands and effector table held."""
    n = x.shape[0]
    _state_derivative(x, cmd_c, eff, consts, wind, fm, params, ws, dom, k[0])
    for i in range(n):
        xt[i] = x[i] + 0.5 * dt * k[0, i]
    _state_derivative(xt, cmd_c, eff, consts, wind, fm, params, ws, dom, k[1])
    for i in range(n):
        xt[i] = x[i] + 0.5 * dt * k[1, i]
    _state_derivative(xt, cmd_c, eff, consts, wind, fm, params, ws, dom, k[2])
    for i in range(n):
        xt[i] = x[i] + dt * k[2, i]
    _state_derivative(xt, cmd_c, eff, consts, wind, fm, params, ws, dom, k[3])
    h6 = dt / 6.0
    for i in range(n):
        x[i] += h6 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])
    _normalise_quaternion(x)
    if consts[_C_MODEL] == 2.0:
        for j in range(N_ROTORS):
            x[_RATE0 + j] = _clip(x[_RATE0 + j], -eff[j, _E_RATE], eff[j, _E_RATE])


@njit(inline="always")
def _integrate(x_log, eff_log, i0, n_steps, cmd13, t0_s, dt_s, consts, nominal, faults, memory, wind, stop, dom, fm,
               params):
    """Run up to ``n_steps`` RK4 steps from row ``i0`` of ``x_log``, logging rows ``i0+1..``; return (steps, status).

    ``t0_s`` is the time of row ``i0``; ``wind`` is the air (``N_AIR`` columns): (1, 9) steady or (n_steps, 9), one
    row per step; ``dom`` the run's domain record (``D_*``), which says whether leaving the vehicle model's domain
    stops the run.
    """
    for c in range(N_COMMANDS):
        if not math.isfinite(cmd13[c]):
            return 0, STATUS_BAD_COMMAND
    x = x_log[i0].copy()
    eff = np.empty((N_EFFECTORS, _N_E))
    cmd_c = np.empty(N_EFFECTORS)
    ws = _workspace()
    k = np.empty((4, x.shape[0]))
    xt = np.empty(x.shape[0])
    steady = wind.shape[0] == 1
    _effector_table(t0_s, x, nominal, faults, memory, eff)
    for s in range(n_steps):
        _apply_commands(x, cmd13, eff, consts, cmd_c)
        _rk4_step(x, cmd_c, eff, consts, wind[0] if steady else wind[s], dt_s, fm, params, ws, dom, k, xt)
        outside = dom[D_STEP_FLAG] != 0.0
        if outside:
            dom[D_STEP_FLAG] = 0.0
            dom[D_OUTSIDE_S] += dt_s
            if math.isnan(dom[D_EXIT_T]):
                dom[D_EXIT_T] = t0_s + (s + 1) * dt_s
        for i in range(x.shape[0]):
            if not math.isfinite(x[i]):
                return s, STATUS_NONFINITE
            if abs(x[i]) < FLUSH_TO_ZERO_BELOW:
                x[i] = 0.0
        _effector_table(t0_s + (s + 1) * dt_s, x, nominal, faults, memory, eff)
        rotors, rotor_acc, surfaces, _, _, _ = ws
        _effector_outputs(x, cmd_c, eff, consts, rotors, rotor_acc, surfaces)
        row = i0 + s + 1
        x_log[row, :] = x
        eff_log[row, :N_ROTORS] = rotors
        eff_log[row, N_ROTORS:] = surfaces
        if outside and dom[D_MODE] == DOMAIN_STOP:
            return s + 1, STATUS_DOMAIN
        status = _stop_status(x, stop)
        if status != STATUS_OK:
            return s + 1, status
    return n_steps, STATUS_OK


@njit(inline="always")
def _derivative_at(x_in, cmd13, t_s, consts, nominal, faults, memory, wind, fm, params):
    x = x_in.copy()
    eff = np.empty((N_EFFECTORS, _N_E))
    cmd_c = np.empty(N_EFFECTORS)
    _effector_table(t_s, x, nominal, faults, memory, eff)
    _apply_commands(x, cmd13, eff, consts, cmd_c)
    dx = np.empty(x.shape[0])
    _state_derivative(x, cmd_c, eff, consts, wind, fm, params, _workspace(), np.zeros(N_DOMAIN), dx)
    return dx


@njit(inline="always")
def _rigid_body_at(x_rb, rotors, rotor_acc, surfaces, rho, a, consts, fm, params):
    dx = np.empty(N_RIGID_BODY)
    _rigid_body_derivative(
        x_rb, rotors, rotors, rotor_acc, surfaces, rho, a, np.zeros(N_AIR), consts, fm, params, np.empty(6),
        np.empty(6), np.zeros(N_DOMAIN), dx
    )
    return dx


def bind_kernels(fm: Callable[..., None]):
    """The entry kernels with ``fm`` bound, one module per vehicle kernel, compiled once per machine.

    Handing a dispatcher to a numba function from Python costs ~4.5 us a call (numba types it anew each time),
    as much as several plant steps; bound as a module global it costs nothing and numba can cache the result.
    """
    import sys

    from guamtune._jit import bind_kernel

    return bind_kernel(sys.modules[__name__], {"integrate": "_integrate", "derivative": "_derivative_at",
                                               "rigid_body": "_rigid_body_at"}, fm)


def plant_constants(vehicle: Vehicle, propulsor_model: str) -> np.ndarray:
    """The constants vector the kernels read (layout ``_C_*``): mass, g, inertia, rotor momentum axes, actuators."""
    cfg = vehicle.config
    act = cfg.actuators
    inertia = np.asarray(cfg.inertia_slugft2, dtype=float).reshape(3, 3)
    h_axis = vehicle.rotor_momentum_axes()
    c = np.empty(_N_CONSTS)
    c[_C_MASS] = cfg.mass_slug
    c[_C_G] = cfg.g_ft_s2
    c[_C_I : _C_I + 9] = inertia.ravel()
    c[_C_IINV : _C_IINV + 9] = np.linalg.inv(inertia).ravel()
    c[_C_H : _C_H + 3 * N_ROTORS] = h_axis.ravel()
    c[_C_SURF_BW] = act.surface_bandwidth_rad_s
    c[_C_WN] = act.rotor_natural_frequency_rad_s
    c[_C_ZETA] = act.rotor_damping
    c[_C_MODEL] = float(PROPULSOR_MODELS.index(propulsor_model))
    return c
