"""The RSLQR's per-step work compiled (issue 17): ``RSLQRController.update``'s numpy execution, the reference, as one
numba call on arrays set up once per controller.

The same operations in the same order as the reference (``outer_loop``, ``air_relative``, ``tracked_outputs``,
``RotorRegimeTracker``, ``ScheduleWeights``, ``turn_reference_states``, ``effector_bounds``, ``RotorMonitor``), so
that the commands agree to rounding: scalar arithmetic as Python evaluates it, matrix-vector products through
``np.dot`` on contiguous arrays (numpy's ``@`` calls the same BLAS routine), the C library's elementary functions
(numpy's and Python's ``math`` call them too).  One exception: ``math.hypot`` of the outer loop's horizontal
correction is the C library's here and Python's own there (they differ by an ulp at times), which matters only where
that correction is limited (``max_horizontal_correction_ft_s``).

The ``estimated`` knowledge's estimator stays numpy: ``step`` then stops and says so (``NEEDS_ESTIMATE``); the
caller samples the estimator and continues with ``after_knowledge``.  The redistribution of a faulted lift rotor's
shortfall (``redistribute``) computes numpy's pseudo-inverse as ``np.linalg.pinv`` does (the SVD from LAPACK), in a
kernel of its own (``NEEDS_REDISTRIBUTION``: ``redistribute_and_finish``).

Arrays (``*_SIZE``, the indices below): ``mem`` the controller's state between steps, ``work`` this step's
command and bounds, ``cells`` and ``cell_w`` the scheduling point of the gains (for the redistribution's B), ``p``
the constants (``parameters``), ``ref`` the reference's samples (``REF_*`` columns), ``axes`` the LPV grid's four
axes padded with +inf (their lengths in ``p``), ``table`` the gains and trims on the grid (``TABLE_*`` columns).
"""

from __future__ import annotations

import math

import numpy as np

from guamtune._jit import njit
from guamtune.control.mpc_kernels import lift_fraction as regime_lift_fraction

# mem: the controller's state between steps
MEM_XI, MEM_POSITION_INTEGRAL, MEM_STOPPED, MEM_RESTART_S, MEM_HAS_LAST, MEM_LAST, MEM_ERR, MEM_N_CELLS = \
    0, 4, 7, 8, 9, 10, 23, 27
MEM_SIZE = 28
# work: this step's command, its bounds
WORK_U, WORK_LO, WORK_HI = 0, 13, 26
WORK_SIZE = 39
#: Scheduling cells at most (two per axis of four).
MAX_CELLS = 16
# p: the constants
(P_TS, P_G, P_KX, P_KP, P_KI, P_MAX_INTEGRAL, P_MAX_HORIZONTAL, P_MAX_VERTICAL, P_MAX_RATE, P_MAX_BANK,
 P_WING_BORNE, P_FLOOR_RPM, P_MAX_RPM, P_FADE_START, P_FADE_END, P_RESTART_FPS, P_RPM_TO_RAD_S, P_ROTOR_MAX,
 P_TURNING_LIMIT, P_SPIN_UP_S, P_MIN_COMMAND, P_MONITOR_FLOOR, P_MONITOR_GAIN, P_KNOWLEDGE, P_AXIS_LENGTHS,
 P_XI_LIMIT, P_BOUNDS_LO, P_BOUNDS_HI) = (*range(24), 24, 28, 32, 45)
P_SIZE = 58
# ref columns: position NED (3), velocity NED (3), heading, heading rate
REF_POSITION, REF_VELOCITY, REF_PSI, REF_PSI_DOT = 0, 3, 6, 7
REF_COLUMNS = 8
# table columns: K[:, 4:] (13 x 8, row-major), K[:, :4] (13 x 4), x_trim (8), u_trim (13), B[0, 8], the lift
# rotors' columns of B in the rows their shortfall is made up in (4 x 8, row-major: rslqr.LIFT_ROWS)
TABLE_KX, TABLE_KI, TABLE_X_TRIM, TABLE_U_TRIM, TABLE_PUSHER_B, TABLE_B_LIFT = 0, 104, 156, 164, 177, 178
TABLE_COLUMNS = 210
# fault_knowledge modes, and what ``step`` asks of its caller
KNOWLEDGE_CODES = {"none": 0, "measured": 1, "estimated": 2, "declared": 3}
DONE, NEEDS_REDISTRIBUTION, NEEDS_ESTIMATE = 0, 1, 2
# declared faults' columns
FAULT_INDEX, FAULT_SCALE, FAULT_STUCK, FAULT_START, FAULT_STOP = 0, 1, 2, 3, 4


def parameters(ts: float, g: float, outer, wing_borne: float, regime, rotor_max: float, rpm_to_rad_s: float,
               turning_limit_fps: float, spin_up_s: float, monitor, knowledge: str, axis_lengths, xi_limit,
               bounds_lo: np.ndarray, bounds_hi: np.ndarray) -> np.ndarray:
    """``p``: the sample time, gravity, the outer loop's gains (``OuterLoopGains``), the wing-borne flag (1:
    coordinated), the rotor regime's numbers (``RotorRegime``), the rotor monitor's (``RotorMonitor``), the knowledge
    mode, the grid's axis lengths, the integrators' clamp and the effector bounds but the lift rotors'."""
    p = np.zeros(P_SIZE)
    p[P_TS], p[P_G] = ts, g
    p[P_KX], p[P_KP], p[P_KI] = outer.kx, outer.kp, outer.ki
    p[P_MAX_INTEGRAL], p[P_MAX_HORIZONTAL] = outer.max_integral_ft, outer.max_horizontal_correction_ft_s
    p[P_MAX_VERTICAL], p[P_MAX_RATE] = outer.max_vertical_correction_ft_s, outer.max_heading_rate_rad_s
    p[P_MAX_BANK], p[P_WING_BORNE] = outer.max_bank_rad, wing_borne
    p[P_FLOOR_RPM], p[P_MAX_RPM] = regime.floor_rpm, regime.max_rpm
    p[P_FADE_START], p[P_FADE_END], p[P_RESTART_FPS] = regime.fade_start_fps, regime.fade_end_fps, regime.restart_fps
    p[P_RPM_TO_RAD_S], p[P_ROTOR_MAX], p[P_TURNING_LIMIT] = rpm_to_rad_s, rotor_max, turning_limit_fps
    p[P_SPIN_UP_S], p[P_MIN_COMMAND] = spin_up_s, monitor.MIN_COMMAND_RAD_S
    p[P_MONITOR_FLOOR], p[P_MONITOR_GAIN] = monitor.FLOOR, monitor.GAIN
    p[P_KNOWLEDGE] = KNOWLEDGE_CODES[knowledge]
    p[P_AXIS_LENGTHS:P_AXIS_LENGTHS + 4] = axis_lengths
    p[P_XI_LIMIT:P_XI_LIMIT + 4] = xi_limit
    p[P_BOUNDS_LO:P_BOUNDS_LO + 13], p[P_BOUNDS_HI:P_BOUNDS_HI + 13] = bounds_lo, bounds_hi
    return p


@njit
def _clip(x, lo, hi):
    """``np.clip`` of one number: ``minimum(maximum(x, lo), hi)`` (a NaN stays NaN)."""
    y = lo if x < lo else x
    return hi if y > hi else y


@njit
def _bound(x, lo, hi):
    """``min(max(x, lo), hi)`` with Python's builtins."""
    y = lo if lo > x else x
    return hi if hi < y else y


@njit
def _wrap_pi(angle):
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@njit
def lift_fraction(p, airspeed_fps):
    """``RotorRegime.lift_fraction`` with the fade of the parameters ``p`` (the MPC kernels' one function)."""
    return regime_lift_fraction(airspeed_fps, p[P_FADE_START], p[P_FADE_END])


@njit
def _axis(axes, p, a, value, idx, wts):
    """``_axis_weights`` on axis ``a`` into ``idx[a]``, ``wts[a]``; returns the count (1 or 2)."""
    n = int(p[P_AXIS_LENGTHS + a])
    if n == 1 or value <= axes[a, 0]:
        idx[a, 0], wts[a, 0] = 0, 1.0
        return 1
    if value >= axes[a, n - 1]:
        idx[a, 0], wts[a, 0] = n - 1, 1.0
        return 1
    lo, hi = 0, n  # bisect_right
    while lo < hi:
        mid = (lo + hi) // 2
        if value < axes[a, mid]:
            hi = mid
        else:
            lo = mid + 1
    i = lo - 1
    t = (value - axes[a, i]) / (axes[a, i + 1] - axes[a, i])
    idx[a, 0], wts[a, 0], idx[a, 1], wts[a, 1] = i, 1.0 - t, i + 1, t
    return 2


@njit
def schedule(axes, p, u_fps, w_fps, turn_rate_rps, altitude_ft, cells, cell_w):
    """``ScheduleWeights.on``: the grid cells around the point and their weights (``cells[:n]``, ``cell_w[:n]``,
    zero weights left out, in the reference's order); returns ``n``."""
    idx = np.zeros((4, 2), np.int64)
    wts = np.zeros((4, 2))
    nu = _axis(axes, p, 0, u_fps, idx, wts)
    nw = _axis(axes, p, 1, w_fps, idx, wts)
    nt = _axis(axes, p, 2, turn_rate_rps, idx, wts)
    na = _axis(axes, p, 3, altitude_ft, idx, wts)
    n = 0
    for a in range(nu):  # u outermost, altitude innermost: the reference's order
        for b in range(nw):
            for c in range(nt):
                for d in range(na):
                    weight = wts[0, a] * wts[1, b] * wts[2, c] * wts[3, d]
                    if weight > 0.0:
                        cells[n, 0], cells[n, 1], cells[n, 2], cells[n, 3] = idx[0, a], idx[1, b], idx[2, c], idx[3, d]
                        cell_w[n] = weight
                        n += 1
    return n


@njit
def interpolate(table, cells, cell_w, n, j0, out):
    """``ScheduleWeights.interpolate`` of columns ``j0 .. j0 + len(out)`` of ``table`` (grid-indexed, columns last)
    into ``out``."""
    m = out.shape[0]
    for c in range(n):
        row = table[cells[c, 0], cells[c, 1], cells[c, 2], cells[c, 3]]
        w = cell_w[c]
        if c == 0:
            for j in range(m):
                out[j] = w * row[j0 + j]
        else:
            for j in range(m):
                out[j] += w * row[j0 + j]


@njit
def _scheduling_speed(p, stopped, u_fps):
    """``RotorRegimeTracker.scheduling_speed``."""
    if stopped:
        fe = p[P_FADE_END]
        return fe if fe > u_fps else u_fps
    lim = p[P_TURNING_LIMIT]
    return lim if lim < u_fps else u_fps


@njit
def _heading_rotation(psi):
    c, s = math.cos(psi), math.sin(psi)
    h = np.zeros((3, 3))
    h[0, 0], h[0, 1], h[1, 0], h[1, 1], h[2, 2] = c, s, -s, c, 1.0
    return h


@njit
def step(t_s, k, k_next, state, euler, effectors, wind, ref, axes, table, faults, p, mem, eff, work, cells,
         cell_w):
    """One sample of ``RSLQRController.update``: the command in ``work[WORK_U:]`` (its bounds beside it), the state
    in ``mem`` (and ``eff``, the rotors' effectiveness as known); ``ref`` rows ``k`` (now) and ``k_next`` (the next
    sample).  Returns ``DONE``, ``NEEDS_ESTIMATE`` (the caller samples its estimator, then ``after_knowledge``) or
    ``NEEDS_REDISTRIBUTION`` (the caller's next call is ``redistribute_and_finish``)."""
    ts, g = p[P_TS], p[P_G]
    # the measurement: the air-relative body velocity, the airspeed, the LPV state
    q0, q1, q2, q3 = state[9], state[10], state[11], state[12]
    rot = np.empty((3, 3))
    rot[0, 0] = 1.0 - 2.0 * (q2 * q2 + q3 * q3)
    rot[0, 1] = 2.0 * (q1 * q2 - q0 * q3)
    rot[0, 2] = 2.0 * (q1 * q3 + q0 * q2)
    rot[1, 0] = 2.0 * (q1 * q2 + q0 * q3)
    rot[1, 1] = 1.0 - 2.0 * (q1 * q1 + q3 * q3)
    rot[1, 2] = 2.0 * (q2 * q3 - q0 * q1)
    rot[2, 0] = 2.0 * (q1 * q3 - q0 * q2)
    rot[2, 1] = 2.0 * (q2 * q3 + q0 * q1)
    rot[2, 2] = 1.0 - 2.0 * (q1 * q1 + q2 * q2)
    v_body = np.empty(3)
    v_body[0], v_body[1], v_body[2] = state[3], state[4], state[5]
    air = v_body - np.dot(rot.T, wind)
    airspeed = math.sqrt(np.dot(air, air))
    x8 = np.empty(8)
    x8[0], x8[1], x8[2], x8[3] = air[0], air[2], state[7], euler[1]
    x8[4], x8[5], x8[6], x8[7] = air[1], state[6], state[8], euler[0]
    psi = euler[2]
    lift = lift_fraction(p, airspeed)
    wing_borne = p[P_WING_BORNE] * (1.0 - lift)
    velocity_ned = np.dot(rot, v_body)

    # the outer loop (outer_loop), through the air (air_relative)
    kx, ki = p[P_KX], p[P_KI]
    corr = np.empty(3)
    err3 = np.empty(3)
    for i in range(3):
        err3[i] = ref[k, REF_POSITION + i] - state[i]
        corr[i] = kx * err3[i]
    if ki > 0.0:
        lim = p[P_MAX_INTEGRAL]
        for i in range(3):
            mem[MEM_POSITION_INTEGRAL + i] = _clip(mem[MEM_POSITION_INTEGRAL + i] + err3[i] * ts, -lim, lim)
            corr[i] = corr[i] + ki * mem[MEM_POSITION_INTEGRAL + i]
    h = math.hypot(corr[0], corr[1])
    if h > p[P_MAX_HORIZONTAL]:
        s = p[P_MAX_HORIZONTAL] / h
        corr[0] *= s
        corr[1] *= s
    corr[2] = _bound(corr[2], -p[P_MAX_VERTICAL], p[P_MAX_VERTICAL])
    v_ned = np.empty(3)
    for i in range(3):
        v_ned[i] = ref[k, REF_VELOCITY + i] + corr[i]
    rot_h = _heading_rotation(psi)
    v_cmd = np.dot(rot_h, v_ned)
    psi_dot = ref[k, REF_PSI_DOT] + (1.0 - wing_borne) * p[P_KP] * _wrap_pi(ref[k, REF_PSI] - psi)
    if wing_borne > 0.0:
        course_error = _wrap_pi(math.atan2(v_ned[1], v_ned[0]) - math.atan2(velocity_ned[1], velocity_ned[0]))
        psi_dot += wing_borne * 4.0 * kx * course_error
    psi_dot = _bound(psi_dot, -p[P_MAX_RATE], p[P_MAX_RATE])
    phi_cmd = _bound(math.atan(v_cmd[0] * psi_dot / g), -p[P_MAX_BANK], p[P_MAX_BANK])
    v_air = v_cmd - np.dot(rot_h, wind)

    # the tracked outputs (tracked_outputs)
    u_b, w_b, q_b, theta, v_b, r_b, phi = x8[0], x8[1], x8[2], x8[3], x8[4], x8[6], x8[7]
    cph, sph, cth, sth = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    y = cph * v_b - sph * w_b
    zb = sph * v_b + cph * w_b
    z = np.empty(4)
    z[0] = cth * u_b + sth * zb
    z[1] = -sth * u_b + cth * zb
    z[2] = y
    z[3] = (q_b * math.sin(phi) + r_b * math.cos(phi)) / math.cos(theta)

    # the rotor regime (RotorRegimeTracker.update) and the bounds (effector_bounds)
    was_stopped = mem[MEM_STOPPED] != 0.0
    stopped = airspeed >= (p[P_RESTART_FPS] if was_stopped else p[P_FADE_END])
    if was_stopped and not stopped:
        mem[MEM_RESTART_S] = t_s
    mem[MEM_STOPPED] = 1.0 if stopped else 0.0
    if stopped:
        r_lo, r_hi = 0.0, 0.0
    else:
        floor, ceiling = p[P_FLOOR_RPM], p[P_MAX_RPM] * lift
        r_lo = floor * p[P_RPM_TO_RAD_S]
        r_hi = (floor if floor > ceiling else ceiling) * p[P_RPM_TO_RAD_S]
    for j in range(13):
        work[WORK_LO + j], work[WORK_HI + j] = p[P_BOUNDS_LO + j], p[P_BOUNDS_HI + j]
    rotor_max = p[P_ROTOR_MAX]
    for j in range(8):
        work[WORK_LO + j] = r_lo
        work[WORK_HI + j] = rotor_max if rotor_max < r_hi else r_hi

    # gains at the measured velocity, trims at the commanded one
    altitude = -state[2]
    vx, vy, vz = v_air[0], v_air[1], v_air[2]
    n_z = schedule(axes, p, _scheduling_speed(p, stopped, z[0]), z[1], 0.0, altitude, cells, cell_w)
    mem[MEM_N_CELLS] = n_z
    kx_flat = np.empty(104)
    interpolate(table, cells, cell_w, n_z, TABLE_KX, kx_flat)
    ki_flat = np.empty(52)
    interpolate(table, cells, cell_w, n_z, TABLE_KI, ki_flat)
    gain_x, gain_i = kx_flat.reshape((13, 8)), ki_flat.reshape((13, 4))
    cmd_cells = np.empty((MAX_CELLS, 4), np.int64)
    cmd_w = np.empty(MAX_CELLS)
    n_cmd = schedule(axes, p, _scheduling_speed(p, stopped, vx), vz, 0.0, altitude, cmd_cells, cmd_w)
    trims = np.empty(22)
    interpolate(table, cmd_cells, cmd_w, n_cmd, TABLE_X_TRIM, trims)
    theta_trim, pusher_b = trims[3], trims[21]

    # the reference's motion (RSLQRController._reference_motion)
    banks = np.empty(2)
    crabs = np.empty(2)
    for i in range(2):
        row = k if i == 0 else k_next
        v0, v1 = ref[row, REF_VELOCITY], ref[row, REF_VELOCITY + 1]
        a0, a1 = v0 - wind[0], v1 - wind[1]
        banks[i] = math.atan(math.hypot(v0, v1) * ref[row, REF_PSI_DOT] / g)
        crabs[i] = math.atan2(a1 * v0 - a0 * v1, a0 * v0 + a1 * v1)
    dv = np.empty(3)
    for i in range(3):
        dv[i] = ref[k_next, REF_VELOCITY + i] - ref[k, REF_VELOCITY + i]
    v_next = v_air + np.dot(rot_h, dv)
    n_next = schedule(axes, p, _scheduling_speed(p, stopped, v_next[0]), v_next[2], 0.0, altitude, cmd_cells, cmd_w)
    theta_next = np.empty(1)
    interpolate(table, cmd_cells, cmd_w, n_next, TABLE_X_TRIM + 3, theta_next)
    theta_dot = (theta_next[0] - theta_trim) / ts

    # no sideslip wing-borne, the references (update)
    if wing_borne > 0.0:
        lift_axis = math.sin(theta_trim) * vx + math.cos(theta_trim) * vz
        vy += wing_borne * (-math.tan(phi_cmd) * lift_axis - vy)
        vx_lead = vx if not (1.0 > vx) else 1.0
        lead0 = crabs[0] + math.atan(math.tan(banks[0]) * lift_axis / vx_lead)
        lead1 = crabs[1] + math.atan(math.tan(banks[1]) * lift_axis / vx_lead)
        psi_dot += wing_borne * (lead1 - lead0) / ts
    cth, sth = math.cos(theta_trim), math.sin(theta_trim)
    cph, sph = math.cos(phi_cmd), math.sin(phi_cmd)
    z_rolled = sth * vx + cth * vz
    dx = np.empty(8)
    dx[0] = x8[0] - (cth * vx - sth * vz)
    dx[1] = x8[1] - (cph * z_rolled - sph * vy)
    dx[2] = x8[2] - ((cth * psi_dot) * sph + math.cos(phi_cmd) * theta_dot)
    dx[3] = x8[3] - theta_trim
    dx[4] = x8[4] - (cph * vy + sph * z_rolled)
    dx[5] = x8[5] - (-sth * psi_dot + (banks[1] - banks[0]) / ts)
    dx[6] = x8[6] - ((cth * psi_dot) * cph - math.sin(phi_cmd) * theta_dot)
    dx[7] = x8[7] - phi_cmd
    mem[MEM_ERR] = z[0] - vx
    mem[MEM_ERR + 1] = z[1] - vz
    mem[MEM_ERR + 2] = z[2] - vy
    mem[MEM_ERR + 3] = z[3] - psi_dot

    # the law, and the pitch for what the pusher cannot give
    xi = np.empty(4)
    for i in range(4):
        xi[i] = mem[MEM_XI + i]
    u = trims[8:21] - np.dot(gain_x, dx) - np.dot(gain_i, xi)
    u8 = u[8]
    deficit = pusher_b * (u8 - _bound(u8, work[WORK_LO + 8], work[WORK_HI + 8]))
    pitch = lift * math.atan(-deficit / g)
    for j in range(13):
        work[WORK_U + j] = u[j] + gain_x[j, 3] * pitch

    # what it knows of faults (RSLQRController._know_rotors)
    mode = p[P_KNOWLEDGE]
    if mode == 1.0 and mem[MEM_HAS_LAST] != 0.0:  # measured (RotorMonitor.observe)
        resting = stopped or t_s - mem[MEM_RESTART_S] < p[P_SPIN_UP_S]
        gain = p[P_MONITOR_GAIN]
        for i in range(eff.shape[0]):
            cmd = mem[MEM_LAST + i]
            seen = cmd > p[P_MIN_COMMAND]
            if resting and i < 8:
                eff[i] = 1.0
                seen = False
            if seen:
                ratio = _clip(effectors[i] / cmd, p[P_MONITOR_FLOOR], 1.0)
                eff[i] = (1.0 - gain) * eff[i] + gain * ratio
    elif mode == 2.0:  # estimated: the caller's estimator
        return NEEDS_ESTIMATE
    elif mode == 3.0:  # declared
        eff[:] = 1.0
        for f in range(faults.shape[0]):
            if faults[f, FAULT_START] <= t_s + 1e-9 < faults[f, FAULT_STOP] and faults[f, FAULT_STUCK] == 0.0:
                eff[int(faults[f, FAULT_INDEX])] = max(faults[f, FAULT_SCALE], p[P_MONITOR_FLOOR])
    return after_knowledge(p, mem, eff, work)


@njit
def after_knowledge(p, mem, eff, work):
    """The rest of the step once the effectiveness is known: ``finish``, or ``NEEDS_REDISTRIBUTION`` when a lift
    rotor cannot deliver what the law asks (``redistribute_rotor_shortfall``'s test)."""
    low = False
    for i in range(8):
        if eff[i] < 1.0:
            low = True
    if low:
        for i in range(8):
            lo, hi = work[WORK_LO + i], work[WORK_HI + i]
            want = _clip(work[WORK_U + i], lo, hi)
            if abs(want - _clip(want, lo * eff[i], hi * eff[i])) > 1e-9:
                return NEEDS_REDISTRIBUTION
    finish(p, mem, eff, work)
    return DONE


@njit
def redistribute_and_finish(p, mem, eff, work, table, cells, cell_w):
    """``redistribute`` with B at the gains' scheduling point, then ``finish`` (a kernel of its own: its SVD takes
    numba half a minute to compile, which a flight without a rotor fault then never asks for)."""
    b = np.empty(32)
    interpolate(table, cells, cell_w, int(mem[MEM_N_CELLS]), TABLE_B_LIFT, b)
    u = work[WORK_U:WORK_U + 13].copy()
    work[WORK_U:WORK_U + 13] = redistribute(u, work[WORK_LO:WORK_LO + 13], work[WORK_HI:WORK_HI + 13], eff,
                                            b.reshape((4, 8)))
    finish(p, mem, eff, work)


@njit
def redistribute(u, lo, hi, eff, b):
    """``redistribute_rotor_shortfall`` with ``b = B[LIFT_ROWS, :8]``: ``u`` when no rotor falls short, else a new
    command; numpy's pseudo-inverse (``np.linalg.pinv``: SVD, singular values above ``1e-15`` of the largest)."""
    want = np.empty(8)
    can = np.empty(8)
    short = np.empty(8)
    faulted = np.zeros(8, np.bool_)
    for i in range(8):
        want[i] = _clip(u[i], lo[i], hi[i])
        can[i] = _clip(want[i], lo[i] * eff[i], hi[i] * eff[i])
        short[i] = want[i] - can[i]
        faulted[i] = abs(short[i]) > 1e-9
    n_faulted = 0
    for i in range(8):
        n_faulted += faulted[i]
    if n_faulted == 0:
        return u
    out = u.copy()
    n_free = 0
    for i in range(8):
        if faulted[i]:
            out[i] = can[i]
        elif want[i] > lo[i] and want[i] < hi[i]:
            n_free += 1
    if n_free > 0:
        b_free = np.empty((4, n_free))
        b_faulted = np.empty((4, n_faulted))
        s_faulted = np.empty(n_faulted)
        jf, jt = 0, 0
        for i in range(8):
            if faulted[i]:
                b_faulted[:, jt] = b[:, i]
                s_faulted[jt] = short[i]
                jt += 1
            elif want[i] > lo[i] and want[i] < hi[i]:
                b_free[:, jf] = b[:, i]
                jf += 1
        uu, sv, vt = np.linalg.svd(b_free, full_matrices=False)
        cutoff = 1e-15 * np.max(sv)
        for i in range(sv.shape[0]):
            sv[i] = 1.0 / sv[i] if sv[i] > cutoff else 0.0
        su = np.empty((sv.shape[0], 4))
        for i in range(sv.shape[0]):
            for j in range(4):
                su[i, j] = sv[i] * uu[j, i]
        move = np.dot(np.dot(vt.T, su), np.dot(b_faulted, s_faulted))
        jf = 0
        for i in range(8):
            if not faulted[i] and want[i] > lo[i] and want[i] < hi[i]:
                out[i] = want[i] + move[jf]
                jf += 1
    return out


@njit
def finish(p, mem, eff, work):
    """The command within its bounds, the rotors' divided by their effectiveness; the integrators; the last
    command kept for the monitor."""
    for j in range(9):
        work[WORK_U + j] = _clip(work[WORK_U + j], work[WORK_LO + j], work[WORK_HI + j]) / eff[j]
    for j in range(13):
        work[WORK_U + j] = _clip(work[WORK_U + j], work[WORK_LO + j], work[WORK_HI + j])
        mem[MEM_LAST + j] = work[WORK_U + j]
    mem[MEM_HAS_LAST] = 1.0
    ts = p[P_TS]
    for i in range(4):
        lim = p[P_XI_LIMIT + i]
        mem[MEM_XI + i] = _clip(mem[MEM_XI + i] + ts * mem[MEM_ERR + i], -lim, lim)
