"""The adaptive MPC's per-step work and its condensing, compiled (numba): the same arithmetic as the numpy code of
``guamtune.control.mpc``, ``outer_loop``, ``tracking``, ``condensed`` and ``knowledge.RotorMonitor``, in the same
order, so that the compiled controller flies as the numpy one does (``MPCConfig.compiled``; tests/test_mpc_kernels.py).

Per 20 Hz step, three calls: ``begin_step`` (the measurement's LPV state and airspeed, the outer loop through the
air, the rotor regime and bounds, the rotor monitor), then, after the refresh decision, ``step_vectors`` (the trim
at the command, the faults' bounds, the disturbance estimate, the horizon's references, the QP's vectors) and,
after the solve, ``finish_step`` (the command and the next prediction); the step's vectors live in one work array
(``W_*``, ``work_offsets``), the constants in another (``C_*``).  At a model refresh: ``condense`` (the prediction
matrices and the Hessian, from the block-Toeplitz structure of the prediction) and ``block_cumsum`` (the input
rows' product for DAQP).  Where numpy called BLAS, so do the kernels; elsewhere the operations are numpy's, in its
order, so results agree to rounding.  ``guamtune._jit.python_reference`` gives them as plain Python for the tests.
"""

from __future__ import annotations

import math

import numpy as np

from guamtune._jit import njit

N_X, N_U = 8, 13
THETA, PHI = 3, 7


@njit
def vector_norm(xs):
    """``math.hypot(*xs)`` as CPython 3.11 computes it (its ``vector_norm``, a tuple of floats): numba's two-argument
    ``math.hypot`` is the C library's, which differs in the last bit now and then."""
    mx = 0.0
    for x in xs:
        if math.isnan(x):
            return math.nan
        mx = max(mx, abs(x))
    if mx == 0.0 or math.isinf(mx):
        return mx
    _, max_e = math.frexp(mx)
    if max_e < -1023:  # subnormal: the C library's answer
        acc = 0.0
        for x in xs:
            acc = math.hypot(acc, x)
        return acc
    scale = math.ldexp(1.0, -max_e)
    t27 = 134217729.0  # 2^27 + 1: Veltkamp splitting
    csum, frac1, frac2, frac3 = 1.0, 0.0, 0.0, 0.0
    for x in xs:
        x = abs(x) * scale
        t = x * t27
        hi = t - (t - x)
        lo = x - hi
        x = hi * hi
        old = csum
        csum += x
        frac1 += (old - csum) + x
        x = 2.0 * hi * lo
        old = csum
        csum += x
        frac2 += (old - csum) + x
        frac3 += lo * lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2 + frac3))
    t = h * t27
    hi = t - (t - h)
    lo = h - hi
    x = -hi * hi
    old = csum
    csum += x
    frac1 += (old - csum) + x
    x = -2.0 * hi * lo
    old = csum
    csum += x
    frac2 += (old - csum) + x
    x = -lo * lo
    old = csum
    csum += x
    frac3 += (old - csum) + x
    x = csum - 1.0 + (frac1 + frac2 + frac3)
    return (h + x / (2.0 * h)) / scale


@njit
def wrap_pi(angle):
    """``outer_loop.wrap_pi`` (Python's float modulo, which numba follows)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@njit
def clip(x, lo, hi):
    """``np.clip`` of a scalar: ``min(max(x, lo), hi)``."""
    return min(max(x, lo), hi)


#: The controller's constants (``consts``), by index: the sample time, the outer loop's gains and limits, gravity,
#: the rotor regime's speeds, the rotor monitor's constants, the disturbance filter and the attitude limit.
(C_TS, C_KX, C_KP, C_KI, C_MAX_INTEGRAL, C_MAX_HORIZONTAL, C_MAX_VERTICAL, C_MAX_RATE, C_MAX_BANK, C_G,
 C_FADE_START, C_FADE_END, C_RESTART, C_FLOOR_RPM, C_MAX_RPM, C_RPM_TO_RAD_S, C_ROTOR_MAX, C_TURNING_LIMIT,
 C_SPIN_UP, C_MIN_COMMAND, C_MONITOR_FLOOR, C_MONITOR_GAIN, C_MONITOR_TOLERANCE, C_FILTER, C_LIMIT) = range(25)
N_CONSTS = 25
#: The per-step vectors in one work array ``w``, by offset: the LPV state, the command through the air
#: ``[Vx, Vy, Vz, psi_dot, airspeed]``, the trim at the command (x*, u*), the bounds (the lower one with the faults
#: mapped, ``W_LO``), the trim's u* with the faults mapped, the deviation from the trim, the previous prediction, the
#: disturbance estimate, the previous command; then (``work_offsets``) the plan, q, the constraints' bounds, the warm
#: start.
W_X8, W_CMD, W_TRIM, W_LO_IN, W_HI, W_LO, W_UTRIM, W_DX0, W_XPREV, W_D, W_UPREV = \
    0, 8, 13, 34, 47, 60, 73, 86, 94, 102, 110
W_END = 123


@njit
def work_offsets(hp, hc):
    """The offsets of the plan, q, the lower and upper constraint bounds, the warm start, and the work array's size."""
    n = hc * N_U
    plan = W_END
    return plan, plan + n, plan + 2 * n, plan + 3 * n + 2 * hp, plan + 4 * n + 4 * hp, plan + 5 * n + 4 * hp


@njit
def begin_step(k, t_s, state, euler, wind, effectors, ref_pos, ref_vel, ref_psi, ref_psi_dot, c, integral, regime,
               effectiveness, monitor, lo_base, hi_base, w):
    """The first part of a step: the LPV state (air-relative) and the outer loop's command through the air into
    ``w`` (the reference at its sample ``k``, its last one beyond its end; ``integral`` updated in place when
    ``ki > 0``); the rotor regime (``RotorRegimeTracker.update``: ``regime`` = [stopped (-1: not yet known, 0, 1),
    restart time]) and the command bounds (``effector_bounds``, from the other effectors' ``lo_base``,
    ``hi_base``); with ``monitor``, ``RotorMonitor.observe`` of the
    previous command on ``effectiveness``.  Returns whether a rotor's effectiveness is below 1 by
    more than the monitor's tolerance."""
    k = min(k, ref_psi.shape[0] - 1)
    q0, q1, q2, q3 = state[9], state[10], state[11], state[12]  # kinematics.dcm_body_to_ned
    r00, r01, r02 = 1.0 - 2.0 * (q2 * q2 + q3 * q3), 2.0 * (q1 * q2 - q0 * q3), 2.0 * (q1 * q3 + q0 * q2)
    r10, r11, r12 = 2.0 * (q1 * q2 + q0 * q3), 1.0 - 2.0 * (q1 * q1 + q3 * q3), 2.0 * (q2 * q3 - q0 * q1)
    r20, r21, r22 = 2.0 * (q1 * q3 - q0 * q2), 2.0 * (q2 * q3 + q0 * q1), 1.0 - 2.0 * (q1 * q1 + q2 * q2)
    ua = state[3] - (r00 * wind[0] + r10 * wind[1] + r20 * wind[2])
    va = state[4] - (r01 * wind[0] + r11 * wind[1] + r21 * wind[2])
    wa = state[5] - (r02 * wind[0] + r12 * wind[1] + r22 * wind[2])
    x8 = w[W_X8:W_X8 + N_X]
    x8[0], x8[1], x8[2], x8[3] = ua, wa, state[7], euler[1]
    x8[4], x8[5], x8[6], x8[7] = va, state[6], state[8], euler[0]
    airspeed = math.sqrt(ua * ua + va * va + wa * wa)
    # the outer loop (outer_loop.outer_loop, then air_relative)
    psi = euler[2]
    kx, kp, ki = c[C_KX], c[C_KP], c[C_KI]
    corr = np.empty(3)
    for i in range(3):
        err = ref_pos[k, i] - state[i]
        corr[i] = kx * err
        if ki > 0.0:
            integral[i] += err * c[C_TS]
            integral[i] = clip(integral[i], -c[C_MAX_INTEGRAL], c[C_MAX_INTEGRAL])
            corr[i] = corr[i] + ki * integral[i]
    h = vector_norm((corr[0], corr[1]))
    if h > c[C_MAX_HORIZONTAL]:
        f = c[C_MAX_HORIZONTAL] / h
        corr[0] *= f
        corr[1] *= f
    corr[2] = clip(corr[2], -c[C_MAX_VERTICAL], c[C_MAX_VERTICAL])
    vn0, vn1, vn2 = ref_vel[k, 0] + corr[0], ref_vel[k, 1] + corr[1], ref_vel[k, 2] + corr[2]
    cp, sp = math.cos(psi), math.sin(psi)
    w[W_CMD] = (cp * vn0 + sp * vn1) - (cp * wind[0] + sp * wind[1])
    w[W_CMD + 1] = (-sp * vn0 + cp * vn1) - (-sp * wind[0] + cp * wind[1])
    w[W_CMD + 2] = vn2 - wind[2]
    w[W_CMD + 3] = clip(ref_psi_dot[k] + kp * wrap_pi(ref_psi[k] - psi), -c[C_MAX_RATE], c[C_MAX_RATE])
    w[W_CMD + 4] = airspeed
    # the rotor regime and the bounds
    was = regime[0]
    stopped = airspeed >= (c[C_RESTART] if was == 1.0 else c[C_FADE_END])
    if was == 1.0 and not stopped:
        regime[1] = t_s
    regime[0] = 1.0 if stopped else 0.0
    w[W_LO_IN:W_LO_IN + N_U] = lo_base
    w[W_HI:W_HI + N_U] = hi_base
    if stopped:
        r_lo, r_hi = 0.0, 0.0
    else:
        r_lo = c[C_FLOOR_RPM] * c[C_RPM_TO_RAD_S]
        r_hi = max(c[C_MAX_RPM] * lift_fraction(airspeed, c[C_FADE_START], c[C_FADE_END]), c[C_FLOOR_RPM]) \
            * c[C_RPM_TO_RAD_S]
    for i in range(8):
        w[W_LO_IN + i] = r_lo
        w[W_HI + i] = min(r_hi, c[C_ROTOR_MAX])
    if not monitor:
        return False
    # the rotor monitor (RotorMonitor.observe)
    unseen = stopped or t_s - regime[1] < c[C_SPIN_UP]
    low = False
    for i in range(effectiveness.shape[0]):
        command = w[W_UPREV + i]
        seen = command > c[C_MIN_COMMAND]
        if unseen and i < 8:
            effectiveness[i] = 1.0
            seen = False
        if seen:
            ratio = clip(effectors[i] / command, c[C_MONITOR_FLOOR], 1.0)
            effectiveness[i] = (1.0 - c[C_MONITOR_GAIN]) * effectiveness[i] + c[C_MONITOR_GAIN] * ratio
        low = low or effectiveness[i] < 1.0 - c[C_MONITOR_TOLERANCE]
    return low


@njit
def axis_weights(axis, value, index, weight):
    """``lpv._axis_weights``: the cells and weights of ``value`` on ``axis`` into ``index``, ``weight``; how many."""
    n = axis.shape[0]
    if n == 1 or value <= axis[0]:
        index[0], weight[0] = 0, 1.0
        return 1
    if value >= axis[n - 1]:
        index[0], weight[0] = n - 1, 1.0
        return 1
    i = np.searchsorted(axis, value, side="right") - 1
    t = (value - axis[i]) / (axis[i + 1] - axis[i])
    index[0], weight[0], index[1], weight[1] = i, 1.0 - t, i + 1, t
    return 2


@njit
def interpolate(axes_u, axes_w, axes_t, axes_a, table, u, w, turn, alt, out):
    """``LPVModel.weights(u, w, turn, alt).interpolate(table)`` into ``out`` (the same cells, order and sums)."""
    iu, wu = np.empty(2, np.int64), np.empty(2)
    iw, ww = np.empty(2, np.int64), np.empty(2)
    it, wt = np.empty(2, np.int64), np.empty(2)
    ia, wa = np.empty(2, np.int64), np.empty(2)
    nw = axis_weights(axes_w, w, iw, ww)
    nt = axis_weights(axes_t, turn, it, wt)
    na = axis_weights(axes_a, alt, ia, wa)
    nu = axis_weights(axes_u, u, iu, wu)
    first = True
    for a in range(nu):
        for b in range(nw):
            for c in range(nt):
                for d in range(na):
                    wgt = wu[a] * ww[b] * wt[c] * wa[d]
                    if wgt > 0.0:
                        row = table[iu[a], iw[b], it[c], ia[d]]
                        if first:
                            for j in range(out.shape[0]):
                                out[j] = wgt * row[j]
                            first = False
                        else:
                            for j in range(out.shape[0]):
                                out[j] += wgt * row[j]


@njit
def lift_fraction(v, fade_start, fade_end):
    """``RotorRegime.lift_fraction``."""
    if v <= fade_start:
        return 1.0
    if v >= fade_end:
        return 0.0
    x = (v - fade_start) / (fade_end - fade_start)
    return 0.5 * (1.0 + math.cos(math.pi * x))


@njit
def references(k, psi, cmd, ref_vel, ref_psi, ref_psi_dot, x_trim, hp, c, z_w, r):
    """``MPCController._references`` into ``r`` (hp, 8): the outer loop's command ``cmd`` (Vx, Vy, Vz, psi_dot)
    along the reference's preview from its sample ``k``, at the measured heading ``psi``, as coordinated-turn
    states (``tracking.turn_pitch_rad``, ``turn_reference_states``)."""
    rate_max, bank_max, g, fade_start, fade_end = c[C_MAX_RATE], c[C_MAX_BANK], c[C_G], c[C_FADE_START], c[C_FADE_END]
    n = ref_psi.shape[0]
    k0 = min(k, n - 1)
    c0, s0 = math.cos(psi), math.sin(psi)
    corr0, corr1, corr2 = c0 * cmd[0] - s0 * cmd[1], s0 * cmd[0] + c0 * cmd[1], cmd[2]
    d0, d1, d2 = corr0 - ref_vel[k0, 0], corr1 - ref_vel[k0, 1], corr2 - ref_vel[k0, 2]
    dpsi, dpsi_dot = psi - ref_psi[k0], cmd[3] - ref_psi_dot[k0]
    vh = np.empty((hp, 3))
    psi_dot = np.empty(hp)
    phi = np.empty(hp)
    for i in range(hp):
        j = min(k + 1 + i, n - 1)
        vn0, vn1, vn2 = ref_vel[j, 0] + d0, ref_vel[j, 1] + d1, ref_vel[j, 2] + d2
        heading = ref_psi[j] + dpsi
        ch, sh = np.cos(heading), np.sin(heading)
        vh[i, 0] = ch * vn0 + sh * vn1
        vh[i, 1] = ch * vn1 - sh * vn0
        vh[i, 2] = vn2
        psi_dot[i] = min(max(ref_psi_dot[j] + dpsi_dot, -rate_max), rate_max)
        phi[i] = min(max(np.arctan(vh[i, 0] * psi_dot[i] / g), -bank_max), bank_max)
    wing = 1.0 - lift_fraction(vector_norm((vh[0, 0], vh[0, 2])), fade_start, fade_end)
    th0 = x_trim[THETA]
    sth0, cth0 = math.sin(th0), math.cos(th0)
    zw = max(-z_w, 1e-3)
    for i in range(hp):
        vx, vy, vz = vh[i, 0], vh[i, 1], vh[i, 2]
        if wing > 0.0:
            extra_w = wing * g * (1.0 / np.cos(phi[i]) - 1.0) / zw
            w_trim = sth0 * vx + cth0 * vz
            speed = max(np.hypot(vx, vz), 1e-6)
            z = (w_trim + extra_w) / np.cos(phi[i])
            th = np.arcsin(min(max(z / speed, -1.0), 1.0)) - np.arctan2(vz, vx)
            cth, sth = np.cos(th), np.sin(th)
        else:
            th, cth, sth = th0, cth0, sth0
        cph, sph = np.cos(phi[i]), np.sin(phi[i])
        z_rolled = sth * vx + cth * vz
        r[i, 0] = cth * vx - sth * vz
        r[i, 4] = cph * vy + sph * z_rolled
        r[i, 1] = cph * z_rolled - sph * vy
        r[i, 2] = (cth * psi_dot[i]) * sph
        r[i, 5] = -sth * psi_dot[i]
        r[i, 6] = (cth * psi_dot[i]) * cph
        r[i, 3] = th
        r[i, 7] = phi[i]


@njit
def step_vectors(k, psi, alt, c, regime, axes_u, axes_w, axes_t, axes_a, trims, f_index, f_scale, f_stuck, has_prev,
                 ref_vel, ref_psi, ref_psi_dot, z_w, phi_m, psi_m, lam_m, m_mat, qy, tq, hp, hc, w):
    """The QP's vectors of one step (``MPCController.update`` between the model refresh and the solve), the reference
    previewed from its sample ``k``: the trim at the command (``trims`` on the LPV grid, at the regime's scheduling
    speed and the altitude ``alt``), the bounds with the faults mapped, the disturbance estimate (after a first
    step, ``has_prev``), the horizon's references, the linear term q, the constraints' bounds and the shifted plan
    (into ``w``)."""
    n_in = hc * N_U
    o_plan, o_q, o_l, o_u, o_warm, _ = work_offsets(hp, hc)
    vx = w[W_CMD]
    if regime[0] == 1.0:  # RotorRegimeTracker.scheduling_speed
        speed = max(vx, c[C_FADE_END])
    else:
        speed = min(vx, c[C_TURNING_LIMIT])
    trim = w[W_TRIM:W_TRIM + N_X + N_U]
    interpolate(axes_u, axes_w, axes_t, axes_a, trims, speed, w[W_CMD + 2], 0.0, alt, trim)
    x_trim = trim[:N_X]
    u_trim = w[W_UTRIM:W_UTRIM + N_U]
    lo = w[W_LO:W_LO + N_U]
    hi = w[W_HI:W_HI + N_U]
    u_trim[:] = trim[N_X:]
    lo[:] = w[W_LO_IN:W_LO_IN + N_U]
    for f in range(f_index.shape[0]):  # the controller commands; the effector delivers scale * command
        i = f_index[f]
        if not f_stuck[f] and f_scale[f] > 0.0:
            lo[i] = min(lo[i] / f_scale[f], hi[i])
            u_trim[i] = min(u_trim[i] / f_scale[f], hi[i])
    x8, dx0, d = w[W_X8:W_X8 + N_X], w[W_DX0:W_DX0 + N_X], w[W_D:W_D + N_X]
    u_prev = w[W_UPREV:W_UPREV + N_U]
    for i in range(N_X):
        dx0[i] = x8[i] - x_trim[i]
    if has_prev:
        a = c[C_FILTER]
        for i in range(N_X):
            d[i] = a * d[i] + (1.0 - a) * (x8[i] - w[W_XPREV + i])
    r = np.empty((hp, N_X))
    references(k, psi, w[W_CMD:W_CMD + 4], ref_vel, ref_psi, ref_psi_dot, x_trim, hp, c, z_w, r)
    du_prev = u_prev - u_trim
    free = np.dot(phi_m, dx0.copy()) + np.dot(psi_m, du_prev) + np.dot(lam_m, d.copy())
    e = np.empty(hp * N_X)
    for i in range(hp):
        for j in range(N_X):
            e[i * N_X + j] = qy[i * N_X + j] * (free[i * N_X + j] + (x_trim[j] - r[i, j]))
    w[o_q:o_q + n_in] = np.dot(m_mat.T, e) + np.dot(tq, du_prev)
    l_all, u_all = w[o_l:o_l + n_in + 2 * hp], w[o_u:o_u + n_in + 2 * hp]
    for j in range(hc):
        for i in range(N_U):
            l_all[j * N_U + i] = lo[i] - u_prev[i]
            u_all[j * N_U + i] = hi[i] - u_prev[i]
    for f in range(f_index.shape[0]):
        if f_stuck[f]:
            for j in range(hc):
                l_all[j * N_U + f_index[f]] = 0.0
                u_all[j * N_U + f_index[f]] = 0.0
    lim = c[C_LIMIT]
    for i in range(hp):
        bt = x_trim[THETA] + free[i * N_X + THETA]
        bp = x_trim[PHI] + free[i * N_X + PHI]
        l_all[n_in + i], u_all[n_in + i] = -lim - bt, lim - bt
        l_all[n_in + hp + i], u_all[n_in + hp + i] = -lim - bp, lim - bp
    w[o_warm:o_warm + n_in - N_U] = w[o_plan + N_U:o_plan + n_in]
    w[o_warm + n_in - N_U:o_warm + n_in] = 0.0


@njit
def finish_step(solution, solved, ad, bd, hp, hc, w):
    """The plan (the solution, or the shifted plan when the solve failed or is not finite: returns whether it did),
    the command ``u_prev + plan[:13]`` within its bounds (into ``w``'s previous command) and this step's prediction
    of the next state."""
    n_in = hc * N_U
    o_plan, _, _, _, o_warm, _ = work_offsets(hp, hc)
    fallback = not solved
    if solved:
        for i in range(n_in):
            if not math.isfinite(solution[i]):
                fallback = True
                break
    src = o_warm if fallback else -1
    for i in range(n_in):
        w[o_plan + i] = w[src + i] if fallback else solution[i]
    du = np.empty(N_U)
    for i in range(N_U):
        u = min(max(w[W_UPREV + i] + w[o_plan + i], w[W_LO + i]), w[W_HI + i])
        w[W_UPREV + i] = u
        du[i] = u - w[W_UTRIM + i]
    for i in range(N_X):
        ax, bu = 0.0, 0.0
        for j in range(N_X):
            ax += ad[i, j] * w[W_DX0 + j]
        for j in range(N_U):
            bu += bd[i, j] * du[j]
        w[W_XPREV + i] = w[W_TRIM + i] + ax + bu
    return fallback


@njit
def matmul_into(a, b, out):
    """``out = a @ b`` of small matrices (rows of ``b`` scaled and summed in order)."""
    for i in range(a.shape[0]):
        for j in range(b.shape[1]):
            out[i, j] = 0.0
        for k in range(a.shape[1]):
            x = a[i, k]
            for j in range(b.shape[1]):
                out[i, j] += x * b[k, j]


@njit
def condense(ad, bd, qy0, qu, qdu, counts, hp, hc, phi_m, psi_m, lam_m, m_mat, h, a_att):
    """``CondensedQP.model`` of ``x+ = Ad x + Bd u + d`` into ``phi_m``, ``psi_m``, ``lam_m`` (hp*8, ...), ``m_mat``
    (hp*8, hc*13), the Hessian ``h`` (hc*13, hc*13) and the attitude rows ``a_att`` (2 hp, hc*13), for the output
    weights ``qy0`` (8, every step of the horizon) and the input magnitude and rate weights ``qu``, ``qdu`` (13).

    Block (i, j) of ``M`` is ``Psi_{i+1-j}`` (0 for ``i < j``), so block (j, l) of ``M' Qy M`` (j >= l) is
    ``sum_{a=1}^{hp-j} Psi_a' Q Psi_{a+j-l}``: one sum per shift ``j - l`` (hc of them) instead of one per block,
    the terms common to every block (a <= hp - hc + 1) in one product."""
    n = hc * N_U
    powers = np.empty((hp + 1, N_X, N_X))
    powers[0] = np.eye(N_X)
    for i in range(1, hp + 1):
        matmul_into(ad, powers[i - 1], powers[i])
    psi = np.zeros((hp + 1, N_X, N_U))
    lam = np.zeros((hp + 1, N_X, N_X))
    step = np.empty((N_X, N_U))
    for k in range(1, hp + 1):
        matmul_into(powers[k - 1], bd, step)
        psi[k] = psi[k - 1] + step
        lam[k] = lam[k - 1] + powers[k - 1]
    for i in range(hp):
        phi_m[i * N_X:(i + 1) * N_X] = powers[i + 1]
        psi_m[i * N_X:(i + 1) * N_X] = psi[i + 1]
        lam_m[i * N_X:(i + 1) * N_X] = lam[i + 1]
        for j in range(hc):
            s = i + 1 - j
            for r in range(N_X):
                for c in range(N_U):
                    m_mat[i * N_X + r, j * N_U + c] = psi[s, r, c] if s >= 1 else 0.0
    for i in range(hp):
        for j in range(hc):
            for c in range(N_U):
                a_att[i, j * N_U + c] = m_mat[i * N_X + THETA, j * N_U + c]
                a_att[hp + i, j * N_U + c] = m_mat[i * N_X + PHI, j * N_U + c]
    # W_a = Q Psi_a; the common terms a = 1..n0 of every shift s in one product
    n0 = hp - hc + 1
    wq = np.empty((hp + 1, N_X, N_U))
    for a in range(1, hp + 1):
        for r in range(N_X):
            for c in range(N_U):
                wq[a, r, c] = qy0[r] * psi[a, r, c]
    left = np.empty((n0 * N_X, N_U))  # Psi_1..Psi_n0 stacked
    right = np.empty((n0 * N_X, hc * N_U))  # column block s: W_{1+s}..W_{n0+s} stacked
    for a in range(n0):
        left[a * N_X:(a + 1) * N_X] = psi[a + 1]
        for s in range(hc):
            right[a * N_X:(a + 1) * N_X, s * N_U:(s + 1) * N_U] = wq[a + 1 + s]
    common = np.dot(left.T, right)  # (13, hc*13): block s = sum_{a<=n0} Psi_a' Q Psi_{a+s}
    for s in range(hc):
        acc = common[:, s * N_U:(s + 1) * N_U].copy()
        for j in range(hc - 1, s - 1, -1):  # hp - j from n0 up: add the terms a = n0+1 .. hp-j
            if j < hc - 1:
                a = hp - j
                for r in range(N_X):
                    for c1 in range(N_U):
                        p = psi[a, r, c1]
                        for c2 in range(N_U):
                            acc[c1, c2] += p * wq[a + s, r, c2]
            l = j - s
            for r in range(N_U):
                for c in range(N_U):
                    h[j * N_U + r, l * N_U + c] = acc[r, c]
                    h[l * N_U + c, j * N_U + r] = acc[r, c]
    for j in range(hc):
        for l in range(hc):
            for c in range(N_U):
                extra = counts[j, l] * qu[c] + (qdu[c] if j == l else 0.0)
                h[j * N_U + c, l * N_U + c] += extra


@njit
def block_cumsum(a, block, out):
    """``out[j b + r] = sum_{l <= j} a[l b + r]`` (rows, blocks of ``block``): the product of the MPC's input rows
    (cumulative sums of its increments) with ``a``."""
    n_rows, n_cols = a.shape
    for i in range(n_rows):
        if i < block:
            for c in range(n_cols):
                out[i, c] = a[i, c]
        else:
            for c in range(n_cols):
                out[i, c] = out[i - block, c] + a[i, c]


@njit
def least_distance_step(rinv, q, rows, k, block, lo, hi, check, f, x):
    """The least-distance problem's linear term ``f = R^-T q`` and the unconstrained optimum ``x = -R^-1 f``
    (``-H^-1 q``), into ``f`` and ``x``; with ``check``, whether ``x`` satisfies every constraint: the first ``k``
    rows cumulative sums over blocks of ``block`` variables, the others ``rows x``."""
    f[:] = np.dot(rinv.T, q)
    x[:] = np.dot(rinv, -f)
    if not check:
        return False
    acc = np.zeros(block)
    for i in range(k):
        j = i % block
        acc[j] += x[i]
        if acc[j] < lo[i] or acc[j] > hi[i]:
            return False
    s = np.dot(rows, x)
    for i in range(s.shape[0]):
        if s[i] < lo[k + i] or s[i] > hi[k + i]:
            return False
    return True


@njit
def matvec(a, y, out):
    """``out = a @ y`` (BLAS, as ``least_distance_step``)."""
    out[:] = np.dot(a, y)
