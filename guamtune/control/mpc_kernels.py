"""The adaptive MPC's per-step work and its condensing, compiled (numba): the same arithmetic as the numpy code of
``guamtune.control.mpc``, ``outer_loop``, ``tracking``, ``condensed`` and ``knowledge.RotorMonitor``, in the same
order, so that the compiled controller flies as the numpy one does (``MPCConfig.compiled``; tests/test_mpc_kernels.py).

Per 20 Hz step: ``outer_step`` (the measurement's LPV state and airspeed, the outer loop through the air),
``monitor_step`` (the rotor monitor), ``step_vectors`` (the trim at the command, the bounds, the disturbance
estimate, the horizon's references, the QP's vectors) and ``finish_step`` (the command and the next prediction).
At a model refresh: ``condense`` (the prediction matrices and the Hessian, exploiting the block-Toeplitz
structure of the prediction).  ``guamtune._jit.python_reference`` gives them as plain Python for the tests.
"""

from __future__ import annotations

import math

import numpy as np

from guamtune._jit import njit

N_X, N_U = 8, 13
THETA, PHI = 3, 7


@njit
def hypot2(a, b):
    """``math.hypot(a, b)`` as CPython 3.11 computes it (its ``vector_norm``: numba's is the C library's, which
    differs in the last bit now and then)."""
    a, b = abs(a), abs(b)
    mx = max(a, b)
    if mx == 0.0 or math.isinf(mx) or math.isnan(a) or math.isnan(b):
        return math.hypot(a, b)
    _, max_e = math.frexp(mx)
    if max_e < -1023:
        return math.hypot(a, b)
    scale = math.ldexp(1.0, -max_e)
    t27 = 134217729.0  # 2^27 + 1: Veltkamp splitting
    csum, frac1, frac2, frac3 = 1.0, 0.0, 0.0, 0.0
    for x in (a, b):
        x *= scale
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


@njit
def outer_step(k, ts, state, euler, wind, ref_pos, ref_vel, ref_psi, ref_psi_dot, gains, integral, x8, out):
    """The LPV state (air-relative) into ``x8`` and the outer loop's command through the air into ``out``:
    ``[Vx, Vy, Vz, psi_dot, airspeed]``, the reference at its sample ``k`` (its last one beyond its end).
    ``gains``: kx, kp, ki, max_integral, max_horizontal, max_vertical, max_heading_rate; ``integral`` is updated
    in place by ``ts`` (``ki > 0``)."""
    k = min(k, ref_psi.shape[0] - 1)
    q0, q1, q2, q3 = state[9], state[10], state[11], state[12]  # kinematics.dcm_body_to_ned
    r00, r01, r02 = 1.0 - 2.0 * (q2 * q2 + q3 * q3), 2.0 * (q1 * q2 - q0 * q3), 2.0 * (q1 * q3 + q0 * q2)
    r10, r11, r12 = 2.0 * (q1 * q2 + q0 * q3), 1.0 - 2.0 * (q1 * q1 + q3 * q3), 2.0 * (q2 * q3 - q0 * q1)
    r20, r21, r22 = 2.0 * (q1 * q3 - q0 * q2), 2.0 * (q2 * q3 + q0 * q1), 1.0 - 2.0 * (q1 * q1 + q2 * q2)
    ua = state[3] - (r00 * wind[0] + r10 * wind[1] + r20 * wind[2])
    va = state[4] - (r01 * wind[0] + r11 * wind[1] + r21 * wind[2])
    wa = state[5] - (r02 * wind[0] + r12 * wind[1] + r22 * wind[2])
    x8[0], x8[1], x8[2], x8[3] = ua, wa, state[7], euler[1]
    x8[4], x8[5], x8[6], x8[7] = va, state[6], state[8], euler[0]
    airspeed = math.sqrt(ua * ua + va * va + wa * wa)
    psi = euler[2]
    kx, kp, ki = gains[0], gains[1], gains[2]
    corr = np.empty(3)
    for i in range(3):
        err = ref_pos[k, i] - state[i]
        corr[i] = kx * err
        if ki > 0.0:
            integral[i] += err * ts
            integral[i] = clip(integral[i], -gains[3], gains[3])
            corr[i] = corr[i] + ki * integral[i]
    h = hypot2(corr[0], corr[1])
    if h > gains[4]:
        f = gains[4] / h
        corr[0] *= f
        corr[1] *= f
    corr[2] = clip(corr[2], -gains[5], gains[5])
    vn0, vn1, vn2 = ref_vel[k, 0] + corr[0], ref_vel[k, 1] + corr[1], ref_vel[k, 2] + corr[2]
    c, s = math.cos(psi), math.sin(psi)
    psi_dot = clip(ref_psi_dot[k] + kp * wrap_pi(ref_psi[k] - psi), -gains[6], gains[6])
    out[0] = (c * vn0 + s * vn1) - (c * wind[0] + s * wind[1])
    out[1] = (-s * vn0 + c * vn1) - (-s * wind[0] + c * wind[1])
    out[2] = vn2 - wind[2]
    out[3] = psi_dot
    out[4] = airspeed


@njit
def monitor_step(effectiveness, last_command, measured, unseen, min_command, floor, gain, tolerance):
    """``RotorMonitor.update`` (lift rotors ``unseen``: nominal); whether a rotor is now below 1 by more than
    ``tolerance`` (``RotorMonitor.faulted`` not empty)."""
    n = effectiveness.shape[0]
    low = False
    for i in range(n):
        seen = last_command[i] > min_command
        if unseen and i < 8:
            effectiveness[i] = 1.0
            seen = False
        if seen:
            ratio = clip(measured[i] / last_command[i], floor, 1.0)
            effectiveness[i] = (1.0 - gain) * effectiveness[i] + gain * ratio
        low = low or effectiveness[i] < 1.0 - tolerance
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
def references(k, psi, cmd, ref_vel, ref_psi, ref_psi_dot, x_trim, hp, rate_max, bank_max, g, fade_start, fade_end,
               z_w, r):
    """``MPCController._references`` into ``r`` (hp, 8): the outer loop's commands along the reference's preview,
    as coordinated-turn states (``tracking.turn_pitch_rad``, ``turn_reference_states``)."""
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
    wing = 1.0 - lift_fraction(hypot2(vh[0, 0], vh[0, 2]), fade_start, fade_end)
    th0 = x_trim[THETA]
    if wing > 0.0:  # wing-borne, the turn's load factor is carried by angle of attack (turn_pitch_rad)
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
        else:
            th = th0
        cth, sth = np.cos(th), np.sin(th)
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
def step_vectors(k, x8, cmd, psi, trim, lo_in, hi_in, f_index, f_scale, f_stuck, u_prev, x_prev, has_prev, d, a,
                 ref_vel, ref_psi, ref_psi_dot, rate_max, bank_max, g, fade_start, fade_end, z_w,
                 phi_m, psi_m, lam_m, m_mat, qy, tq, hp, hc, lim, plan, q, l_all, u_all, warm, lo, u_trim, dx0):
    """The QP's vectors of one step (``MPCController.update`` between the model refresh and the solve), the reference
    previewed from its sample ``k``: given the trim at the command ``trim`` (21), the bounds (faults mapped: ``lo``, ``u_trim``), the disturbance estimate
    ``d`` (in place), the references, the linear term ``q``, the constraint bounds ``l_all``, ``u_all`` and the
    shifted plan ``warm``; ``dx0`` the state's deviation from the trim."""
    x_trim = trim[:N_X]
    u_trim[:] = trim[N_X:]
    lo[:] = lo_in
    for f in range(f_index.shape[0]):  # the controller commands; the effector delivers scale * command
        i = f_index[f]
        if not f_stuck[f] and f_scale[f] > 0.0:
            lo[i] = min(lo[i] / f_scale[f], hi_in[i])
            u_trim[i] = min(u_trim[i] / f_scale[f], hi_in[i])
    for i in range(N_X):
        dx0[i] = x8[i] - x_trim[i]
    if has_prev:
        for i in range(N_X):
            d[i] = a * d[i] + (1.0 - a) * (x8[i] - x_prev[i])
    r = np.empty((hp, N_X))
    references(k, psi, cmd, ref_vel, ref_psi, ref_psi_dot, x_trim, hp, rate_max, bank_max, g, fade_start,
               fade_end, z_w, r)
    du_prev = u_prev - u_trim
    free = np.dot(phi_m, dx0) + np.dot(psi_m, du_prev) + np.dot(lam_m, d)
    e = np.empty(hp * N_X)
    for i in range(hp):
        for j in range(N_X):
            e[i * N_X + j] = qy[i * N_X + j] * (free[i * N_X + j] + (x_trim[j] - r[i, j]))
    q[:] = np.dot(m_mat.T, e) + np.dot(tq, du_prev)
    n_in = hc * N_U
    for j in range(hc):
        for i in range(N_U):
            l_all[j * N_U + i] = lo[i] - u_prev[i]
            u_all[j * N_U + i] = hi_in[i] - u_prev[i]
    for f in range(f_index.shape[0]):
        if f_stuck[f]:
            for j in range(hc):
                l_all[j * N_U + f_index[f]] = 0.0
                u_all[j * N_U + f_index[f]] = 0.0
    for i in range(hp):
        bt = x_trim[THETA] + free[i * N_X + THETA]
        bp = x_trim[PHI] + free[i * N_X + PHI]
        l_all[n_in + i], u_all[n_in + i] = -lim - bt, lim - bt
        l_all[n_in + hp + i], u_all[n_in + hp + i] = -lim - bp, lim - bp
    warm[: n_in - N_U] = plan[N_U:]
    warm[n_in - N_U:] = 0.0


@njit
def finish_step(plan, u_prev, lo, hi, x_trim, u_trim, dx0, ad, bd, x_prev):
    """The command ``u_prev + plan[:13]`` within its bounds (returned, and into ``u_prev``) and this step's
    prediction of the next state into ``x_prev``."""
    u = np.empty(N_U)
    for i in range(N_U):
        u[i] = min(max(u_prev[i] + plan[i], lo[i]), hi[i])
    x_prev[:] = x_trim + np.dot(ad, dx0) + np.dot(bd, u - u_trim)
    u_prev[:] = u
    return u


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
        powers[i] = np.dot(ad, powers[i - 1])
    psi = np.zeros((hp + 1, N_X, N_U))
    lam = np.zeros((hp + 1, N_X, N_X))
    for k in range(1, hp + 1):
        psi[k] = psi[k - 1] + np.dot(powers[k - 1], bd)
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
                acc += np.dot(psi[a].T, wq[a + s])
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
