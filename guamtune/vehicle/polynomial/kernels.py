"""NASA's polynomial aero-propulsive model of the Lift+Cruise, as numba kernels (MODEL.md, step by step).

``P`` is ``PolynomialTables.as_tuple()``.  Inside ``static`` the units are the polynomial models' own:
velocities in knots, angles in degrees, rotor speeds in RPM, rotors in the polynomial (= paper) order.
The propulsor geometry is indexed in GUAM's engine order while the speeds are in polynomial order, and
the static propulsor corrections receive knots as if they were ft/s: GUAM does both, and so do we.
"""

from __future__ import annotations

import math

import numpy as np

from guamtune._jit import njit, njit_inline
from guamtune.units import KNOT_FT_S
from guamtune.vehicle.numbering import ENGINE_INDEX_OF_PAPER
from guamtune.vehicle.polynomial.tables import MAX_POWER


# Branch edges, as the products GUAM writes.
HOVER_U_LO = -5 * 1.02
HOVER_U_HI = 45 * 1.02
TRANS_U_HI = 95 * 1.02
SLOW_PUSHER_U_LO = 45 * 0.98
CRUISE_U_LO = 50 * 0.98
CRUISE_U_HI = 130 * 1.02
TC_BLEND_U_HI = 100 * 1.02
#: The hover and transition branches' lower clip bound of u (kt): the optional rearward hold evaluates them there.
HOVER_CLIP_U_LO = -5.0

# Slots of the static input vector (tables.STATIC_SLOTS).
U, V, W, BETA, ALPHA, SURF0, ROT0, N9, N9OV = 0, 1, 2, 3, 4, 5, 10, 18, 19
NSLOT = 20


@njit_inline
def clip(x, lo, hi):
    """Hold ``x`` at the nearer bound outside ``[lo, hi]``."""
    if x < lo:
        return lo
    if x > hi:
        return hi
    return x


@njit_inline
def eval_terms(center, scale, term_start, coef, term_index, m, g, pw, out):
    """Evaluate every response of packed model ``m`` at the input vector ``g`` into ``out``.

    ``pw`` is scratch space for the power table, ``len(g) * (MAX_POWER + 1)`` long.
    """
    stride = MAX_POWER + 1
    for i in range(g.shape[0]):
        x = (g[i] - center[m, i]) / scale[m, i]
        base = i * stride
        pw[base] = 1.0
        for k in range(1, stride):
            pw[base + k] = pw[base + k - 1] * x
    width = term_index.shape[1]
    for r in range(term_start.shape[1] - 1):
        acc = 0.0
        for t in range(term_start[m, r], term_start[m, r + 1]):
            val = coef[t]
            for f in range(width):
                val *= pw[term_index[t, f]]
            acc += val
        out[r] = acc


# <specialised eval_aero>
@njit_inline
def eval_aero(P, m, g, out):
    """Model ``m`` of the aero table at ``g``; ``codegen`` replaces this with straight-line code per model."""
    pw = np.empty(NSLOT * (MAX_POWER + 1))
    eval_terms(P[0], P[1], P[2], P[3], P[4], m, g, pw, out)
# </specialised>


@njit
def eval_schedule(P, models, breaks, g, out):
    """A schedule of sub-models blended along u (knots) with the quintic weight."""
    k = models.shape[0]
    u = g[U]
    if k == 1 or u < breaks[0]:
        eval_aero(P, models[0], g, out)
        return
    if u >= breaks[k - 1]:
        eval_aero(P, models[k - 1], g, out)
        return
    for i in range(k - 1):
        if breaks[i] <= u < breaks[i + 1]:
            x = (breaks[i + 1] - u) / (breaks[i + 1] - breaks[i])
            w1 = 6.0 * x**5 - 15.0 * x**4 + 10.0 * x**3
            tmp = np.empty(6)
            eval_aero(P, models[i], g, out)
            eval_aero(P, models[i + 1], g, tmp)
            for j in range(6):
                out[j] = w1 * out[j] + (1.0 - w1) * tmp[j]
            return


# <specialised rotor_coefficients>
@njit_inline
def rotor_coefficients(P, jx, jz, mtip, g, pw, out):
    """Isolated lift-rotor model: ``[C_Tx, C_Ty, C_Tz, C_Qx, C_Qy, C_Qz]`` in the flow frame.

    ``g`` (5) and ``pw`` (5 * (MAX_POWER + 1)) are scratch arrays.
    """
    g[0] = jx
    g[1] = jz
    g[2] = mtip
    derived = P[15]
    for j in range(2):
        g[3 + j] = max(g[int(derived[j, 0])] - derived[j, 1], 0.0)
    eval_terms(P[10], P[11], P[12], P[13], P[14], 0, g, pw, out)
    neg = P[16]
    for j in range(6):
        out[j] *= neg[j]
# </specialised>


@njit_inline
def same_value(x, y):
    """``x`` and ``y`` are the same float, zeros of one sign (so that functions of them agree bit for bit)."""
    return x == y and math.copysign(1.0, x) == math.copysign(1.0, y)


@njit_inline
def earlier_same_flow(geo, k, vb0, vb1, vb2, vh0, vh1, vh2):
    """An earlier row of ``geo`` with these body and hub velocities (its angles are then those of rotor ``k``), or -1."""
    for j in range(k):
        if (same_value(geo[j, 0], vb0) and same_value(geo[j, 1], vb1) and same_value(geo[j, 2], vb2)
                and same_value(geo[j, 3], vh0) and same_value(geo[j, 4], vh1) and same_value(geo[j, 5], vh2)):
            return j
    return -1


@njit
def isolated_propulsors(P, u, v, w, p, q, r, nrev, rho, a, out):
    """Sum of the 9 isolated propulsors' forces and moments about the CG (body axes), ``nrev`` in rev/s.

    Rotors mounted alike see the same flow when the body does not rotate (four of the lift rotors, and two pairs):
    their flow angles are computed once (``geo``: per rotor its body and hub velocities, speed and the cosines and sines
    of its inflow and flow angles; a NaN row is a rotor not turning).
    """
    hub, arm, diam, spin, pusher = P[18], P[19], P[20], P[21], P[17]
    for j in range(6):
        out[j] = 0.0
    idle = True  # no rotor turns (the static blends' pusher corrections at 0 RPM): skip the scratch arrays
    for k in range(9):
        idle = idle and nrev[k] <= 0.01
    if idle:
        return
    if math.sqrt(u * u + v * v + w * w) < 1e-4:
        u = 1e-4
    c = np.empty(6)
    g = np.empty(5)
    pw = np.empty(5 * (MAX_POWER + 1))
    geo = np.empty((9, 11))
    for k in range(9):
        n = nrev[k]
        if n <= 0.01:
            geo[k, 0] = np.nan
            continue
        dx, dy, dz = arm[k, 0], arm[k, 1], arm[k, 2]
        vb0 = u + q * dz - r * dy
        vb1 = v + r * dx - p * dz
        vb2 = w + p * dy - q * dx
        M = hub[k]
        vh0 = M[0, 0] * vb0 + M[0, 1] * vb1 + M[0, 2] * vb2
        vh1 = M[1, 0] * vb0 + M[1, 1] * vb1 + M[1, 2] * vb2
        vh2 = M[2, 0] * vb0 + M[2, 1] * vb1 + M[2, 2] * vb2
        same = earlier_same_flow(geo, k, vb0, vb1, vb2, vh0, vh1, vh2)
        if same >= 0:
            for i in range(11):
                geo[k, i] = geo[same, i]
        else:
            inflow = math.acos(clip(vh0 / math.sqrt(vh0 * vh0 + vh1 * vh1 + vh2 * vh2), -1.0, 1.0))
            flow = math.atan2(vh1, vh2)
            geo[k, 0], geo[k, 1], geo[k, 2], geo[k, 3], geo[k, 4], geo[k, 5] = vb0, vb1, vb2, vh0, vh1, vh2
            geo[k, 6] = math.sqrt(vb0 * vb0 + vb1 * vb1 + vb2 * vb2)
            geo[k, 7], geo[k, 8] = math.cos(inflow), math.sin(inflow)
            geo[k, 9], geo[k, 10] = math.cos(flow), math.sin(flow)
        vmag = geo[k, 6]
        d = diam[k]
        J = vmag / (n * d)
        mtip = math.pi * n * d / a
        jx = J * geo[k, 7]
        jz = J * geo[k, 8]
        if k < 8:
            rotor_coefficients(P, clip(jx, -0.2, 0.2), clip(jz, 0.0, 1.9), mtip, g, pw, c)
            if spin[k] == 1.0:
                c[1] = -c[1]
                c[3] = -c[3]
                c[5] = -c[5]
        else:
            jx = clip(jx, pusher[4], pusher[5])
            c[0] = pusher[0] * jx * jx + pusher[1]
            c[3] = pusher[2] * jx * jx + pusher[3]
            c[1] = c[2] = c[4] = c[5] = 0.0
        kt = rho * n * n * d**4
        kq = kt * d
        cf, sf = geo[k, 9], geo[k, 10]
        # flow frame -> hub (R_f) -> body (M^T), for thrust then torque
        t0, t1, t2 = c[0] * kt, c[1] * kt, c[2] * kt
        h0, h1, h2 = t0, cf * t1 + sf * t2, -sf * t1 + cf * t2
        tb0 = M[0, 0] * h0 + M[1, 0] * h1 + M[2, 0] * h2
        tb1 = M[0, 1] * h0 + M[1, 1] * h1 + M[2, 1] * h2
        tb2 = M[0, 2] * h0 + M[1, 2] * h1 + M[2, 2] * h2
        t0, t1, t2 = c[3] * kq, c[4] * kq, c[5] * kq
        h0, h1, h2 = t0, cf * t1 + sf * t2, -sf * t1 + cf * t2
        qb0 = M[0, 0] * h0 + M[1, 0] * h1 + M[2, 0] * h2
        qb1 = M[0, 1] * h0 + M[1, 1] * h1 + M[2, 1] * h2
        qb2 = M[0, 2] * h0 + M[1, 2] * h1 + M[2, 2] * h2
        ex, ey, ez = -dx, -dy, -dz
        out[0] += tb0
        out[1] += tb1
        out[2] += tb2
        out[3] += qb0 + tb1 * ez - tb2 * ey
        out[4] += qb1 + tb2 * ex - tb0 * ez
        out[5] += qb2 + tb0 * ey - tb1 * ex


@njit
def props(P, g, n_rpm, nlim_rpm, model_lim, rho, a, out):
    """Isolated-propulsor correction in the static sign convention; u, v, w are the knots of ``g`` as if ft/s."""
    tmp = np.empty(6)
    isolated_propulsors(P, g[U], g[V], g[W], 0.0, 0.0, 0.0, n_rpm / 60.0, rho, a, tmp)
    out[0] = -tmp[0]
    out[1] = tmp[1]
    out[2] = -tmp[2]
    out[3] = tmp[3]
    out[4] = tmp[4]
    out[5] = tmp[5]
    if model_lim > 0.0:
        isolated_propulsors(P, g[U], g[V], g[W], 0.0, 0.0, 0.0, nlim_rpm / 60.0, rho, a, tmp)
        out[0] += tmp[0]
        out[1] -= tmp[1]
        out[2] += tmp[2]
        out[3] -= tmp[3]
        out[4] -= tmp[4]
        out[5] -= tmp[5]


@njit
def pusher_only(n9):
    v = np.zeros(9)
    v[8] = n9
    return v


@njit
def coef_to_fm(P, C, qbar, out):
    ref = P[22]
    qs = qbar * ref[0]
    out[0] = qs * C[0]
    out[1] = qs * C[1]
    out[2] = qs * C[2]
    out[3] = qs * C[3] * ref[2] / 2.0
    out[4] = qs * C[4] * ref[1] / 2.0
    out[5] = qs * C[5] * ref[2] / 2.0


@njit
def clip_common(g, u_lo, u_hi, rot_lo, n9_lo, n9_hi):
    """The clipping shared by the hover/transition branches."""
    g[U] = clip(g[U], u_lo, u_hi)
    g[V] = clip(g[V], -10.0, 10.0)
    g[W] = clip(g[W], -10.0, 10.0)
    for j in range(5):
        g[SURF0 + j] = clip(g[SURF0 + j], -30.0, 30.0)
    for j in range(8):
        g[ROT0 + j] = clip(g[ROT0 + j], rot_lo, 1550.0)
    g[N9] = clip(g[N9], n9_lo, n9_hi)


@njit
def clip_fixed_wing(g, n9_lo, n9_hi):
    """The clipping of the cruise/glider branches."""
    g[U] = clip(g[U], 50.0, 130.0)
    g[BETA] = clip(g[BETA], -6.0, 6.0)
    g[ALPHA] = clip(g[ALPHA], 0.0, 12.0)
    for j in range(5):
        g[SURF0 + j] = clip(g[SURF0 + j], -30.0, 30.0)
    g[N9] = clip(g[N9], n9_lo, n9_hi)


@njit
def blend_weight(n_low_end, n_blend):
    """GUAM's blending method 2 (sin^2), weight on model 1."""
    x = (n_low_end - n_blend) / (n_low_end - 0.0)
    w1 = math.sin(x * math.pi / 2.0) ** 2
    if w1 < 0.0 or w1 > 1.0 or x < 0.0 or x > 1.0:
        raise ValueError("polynomial aero: blend weight outside [0, 1]")
    return w1


@njit
def add(out, b):
    for j in range(6):
        out[j] += b[j]


@njit
def static_slow_rotors(P, vel_fps, rho, a, g0, out):
    """The static part where NASA's model has none because lift rotors turn below 550 RPM at ``u < 49 kt``: the
    optional slow-rotor blending (``P[9][2]``, the option ``vehicle.slow_rotor_blending``); returns 0 valid, 1 not.

    Evaluated as GUAM's transition-cruise blend (branch 6b) treats such rotors: the branch the point would take with
    those rotors at 550 RPM (hover, transition, hover-transition), plus the isolated-rotor difference
    ``props(N_slow, 550, 550)`` of those rotors with its pitching moment set to zero, as 6b does (the polynomial's
    own pitching-moment arm of a lift rotor's thrust in hover is ~3 ft, the isolated model's geometric one 5-9 ft).
    Unlike GUAM's ``props`` calls, the extension gives each slow rotor's speed to its own geometry (engine order),
    so a rotor's lost thrust acts at that rotor; like them, it reads the clipped u, v, w in knots as if ft/s.
    """
    if g0[U] >= CRUISE_U_LO or not slow_lift_rotor(g0):
        return 1
    g1 = g0.copy()
    for j in range(8):
        g1[ROT0 + j] = max(g1[ROT0 + j], 550.0)
    g = np.empty(NSLOT)
    if static(P, vel_fps, rho, a, g1, g, out) != 0:
        return 1
    slow_rotor_difference(P, g0, g, rho, a, out)
    return 0


@njit
def slow_rotor_difference(P, g0, g, rho, a, out):
    """Add ``props(N_slow, 550, 550)`` of the lift rotors of ``g0`` below 550 RPM, each at its own geometry, at the
    clipped u, v, w of ``g``, with the pitching moment held (``static``)."""
    rot = np.zeros(9)
    rot_lim = np.zeros(9)
    for j in range(8):
        n = g0[ROT0 + j]
        if n < 550.0:
            e = ENGINE_INDEX_OF_PAPER[j]
            rot[e] = n
            rot_lim[e] = 550.0
    tmp = np.empty(6)
    props(P, g, rot, rot_lim, 550.0, rho, a, tmp)
    tmp[4] = 0.0
    add(out, tmp)


@njit_inline
def slow_lift_rotor(g0):
    """Whether a lift rotor turns below 550 RPM and none backwards (a point for the slow-rotor blending)."""
    slow = False
    for j in range(8):
        n = g0[ROT0 + j]
        if n < 0.0:
            return False
        slow = slow or n < 550.0
    return slow


@njit
def static(P, vel_fps, rho, a, g0, g, out):
    """Static aero-propulsive part ``[Faxial, Fside, Fnormal, Mroll, Mpitch, Myaw]``; returns 0 valid, 1 invalid.

    ``g0`` holds the unclipped inputs in the slots of ``tables.STATIC_SLOTS`` (knots, deg, RPM); ``g`` receives
    them as the branch taken clipped them.
    """
    u = g0[U]
    rmin = g0[ROT0]
    rmax = g0[ROT0]
    rabs = abs(g0[ROT0])
    rsum = 0.0
    for j in range(8):
        x = g0[ROT0 + j]
        rmin = min(rmin, x)
        rmax = max(rmax, x)
        rabs = max(rabs, abs(x))
        rsum += x
    n9 = g0[N9]
    qbar = 0.5 * rho * vel_fps * vel_fps
    for j in range(NSLOT):
        g[j] = g0[j]
    tmp = np.empty(6)
    m2 = np.empty(6)
    cr, gl = P[9][0], P[9][1]
    if HOVER_U_LO <= u <= HOVER_U_HI and rmin >= 550.0 and n9 == 0.0:
        clip_common(g, -5.0, 45.0, 550.0, 0.0, 0.0)
        eval_schedule(P, P[5], P[6], g, out)
        return 0
    if HOVER_U_LO <= u <= TRANS_U_HI and rmin >= 550.0 and n9 >= 750.0:
        clip_common(g, -5.0, 95.0, 550.0, 750.0, 1750.0)
        eval_schedule(P, P[7], P[8], g, out)
        return 0
    if SLOW_PUSHER_U_LO < u <= TRANS_U_HI and rmin >= 550.0 and 0.0 <= n9 < 750.0:
        clip_common(g, -5.0, 95.0, 550.0, 0.0, 750.0)
        n9c = g[N9]
        g[N9] = 750.0
        eval_schedule(P, P[7], P[8], g, out)
        props(P, g, pusher_only(n9c), pusher_only(750.0), 750.0, rho, a, tmp)
        add(out, tmp)
        return 0
    if CRUISE_U_LO <= u <= CRUISE_U_HI and rabs <= 1.0 and n9 >= 550.0:
        clip_fixed_wing(g, 550.0, 1750.0)
        g[N9OV] = (g[N9] / 60.0) / vel_fps
        eval_aero(P, cr, g, tmp)
        coef_to_fm(P, tmp, qbar, out)
        return 0
    if CRUISE_U_LO <= u <= CRUISE_U_HI and rabs == 0.0 and n9 == 0.0:
        clip_fixed_wing(g, 0.0, 0.0)
        eval_aero(P, gl, g, tmp)
        coef_to_fm(P, tmp, qbar, out)
        return 0
    # Blends of two regimes.
    if HOVER_U_LO <= u <= HOVER_U_HI and rmin >= 550.0 and 0.0 < n9 < 750.0:
        w1 = blend_weight(750.0, n9)
        clip_common(g, -5.0, 45.0, 550.0, 0.0, 750.0)
        n9c = g[N9]
        eval_schedule(P, P[5], P[6], g, out)
        props(P, g, pusher_only(n9c), np.zeros(9), 0.0, rho, a, tmp)
        add(out, tmp)
        g[N9] = 750.0
        eval_schedule(P, P[7], P[8], g, m2)
        props(P, g, pusher_only(n9c), pusher_only(750.0), 750.0, rho, a, tmp)
        add(m2, tmp)
        for j in range(6):
            out[j] = w1 * out[j] + (1.0 - w1) * m2[j]
        return 0
    if CRUISE_U_LO <= u <= TC_BLEND_U_HI and rmax > 0.0:
        w1 = blend_weight(550.0, min(rsum / 8.0, 550.0))
        g[U] = clip(g[U], 50.0, 100.0)
        g[V] = clip(g[V], -10.0, 10.0)
        g[W] = clip(g[W], -10.0, 10.0)
        g[BETA] = clip(g[BETA], -6.0, 6.0)
        g[ALPHA] = clip(g[ALPHA], 0.0, 12.0)
        for j in range(5):
            g[SURF0 + j] = clip(g[SURF0 + j], -30.0, 30.0)
        for j in range(8):
            g[ROT0 + j] = clip(g[ROT0 + j], 0.0, 1550.0)
        g[N9] = clip(g[N9], 0.0, 1750.0)
        n9c = g[N9]
        rot = np.zeros(9)
        rot_rot = np.zeros(9)
        rot_lim = np.zeros(9)
        for j in range(8):
            rot[j] = g[ROT0 + j]
        # model 1: cruise with the lift rotors' isolated contribution
        if n9c < 550.0:
            n9p, n9r, n9rl = 550.0, n9c, 550.0
        else:
            n9p, n9r, n9rl = n9c, 0.0, 0.0
        g[N9OV] = (n9p / 60.0) / vel_fps
        eval_aero(P, cr, g, tmp)
        coef_to_fm(P, tmp, qbar, out)
        props(P, g, rot, np.zeros(9), 0.0, rho, a, tmp)
        tmp[4] = 0.0
        add(out, tmp)
        props(P, g, pusher_only(n9r), pusher_only(n9rl), 550.0, rho, a, tmp)
        add(out, tmp)
        # model 2: transition at the rotor speeds it knows, isolated rotors for the rest
        for j in range(8):
            if rot[j] < 550.0:
                rot_rot[j] = rot[j]
                rot_lim[j] = 550.0
                g[ROT0 + j] = 550.0
        if n9c < 750.0:
            g[N9] = 750.0
            n9r, n9rl = n9c, 750.0
        else:
            n9r, n9rl = 0.0, 0.0
        eval_schedule(P, P[7], P[8], g, m2)
        props(P, g, rot_rot, rot_lim, 550.0, rho, a, tmp)
        tmp[4] = 0.0
        add(m2, tmp)
        props(P, g, pusher_only(n9r), pusher_only(n9rl), 750.0, rho, a, tmp)
        add(m2, tmp)
        for j in range(6):
            out[j] = w1 * out[j] + (1.0 - w1) * m2[j]
        return 0
    if CRUISE_U_LO <= u <= CRUISE_U_HI and rmin == 0.0 and 0.0 < n9 < 550.0:
        w1 = blend_weight(550.0, n9)
        clip_fixed_wing(g, 0.0, 550.0)
        n9c = g[N9]
        eval_aero(P, gl, g, tmp)
        coef_to_fm(P, tmp, qbar, out)
        props(P, g, pusher_only(n9c), np.zeros(9), 0.0, rho, a, tmp)
        add(out, tmp)
        g[N9OV] = (550.0 / 60.0) / vel_fps
        eval_aero(P, cr, g, tmp)
        coef_to_fm(P, tmp, qbar, m2)
        props(P, g, pusher_only(n9c), pusher_only(550.0), 550.0, rho, a, tmp)
        add(m2, tmp)
        for j in range(6):
            out[j] = w1 * out[j] + (1.0 - w1) * m2[j]
        return 0
    for j in range(6):
        out[j] = 0.0
    return 1


@njit
def forces_moments_full(x, rotors, surfaces, rho, a, P, out, static_out):
    """Full model (static + airframe damping + propulsor damping) in body axes; returns the invalid flag."""
    u, v, w, p, q, r = x[0], x[1], x[2], x[3], x[4], x[5]
    vel = math.sqrt(u * u + v * v + w * w)
    if u > 0.01:
        alpha = math.degrees(math.atan(w / u))
        beta = math.degrees(math.asin(v / vel))
    else:
        alpha = 0.0
        beta = 0.0
    g = np.empty(NSLOT)
    g[U] = u / KNOT_FT_S
    g[V] = v / KNOT_FT_S
    g[W] = w / KNOT_FT_S
    g[BETA] = beta
    g[ALPHA] = alpha
    for j in range(5):
        g[SURF0 + j] = surfaces[j] * 180.0 / math.pi
    rpm = np.empty(9)
    for j in range(9):
        rpm[j] = rotors[j] * 60.0 / (2.0 * math.pi)
        g[ROT0 + j] = rpm[j]
    g[N9OV] = 0.0
    invalid = static(P, vel, rho, a, g, np.empty(NSLOT), static_out)
    if invalid != 0 and -P[24][0] <= g[U] < HOVER_U_LO:
        # the optional rearward hold (``P[24][0]`` kt, 0 when off, the option ``vehicle.rearward_hold_kt``): below
        # the hover/transition branches' -5.1 kt edge, down to the hold, those branches at their clip bound of u
        g[U] = HOVER_CLIP_U_LO
        invalid = static(P, vel, rho, a, g, np.empty(NSLOT), static_out)
    if invalid != 0 and P[9][2] != 0:
        invalid = static_slow_rotors(P, vel, rho, a, g, static_out)
    out[0] = -static_out[0]
    out[1] = static_out[1]
    out[2] = -static_out[2]
    out[3] = static_out[3]
    out[4] = static_out[4]
    out[5] = static_out[5]
    qbar = 0.5 * rho * vel * vel
    if qbar > 0.01:
        S, cbar, b = P[22][0], P[22][1], P[22][2]
        dmp = P[23]
        cyp, clp, cnp, cxq, czq, cmq, cyr, clr, cnr = dmp[0], dmp[1], dmp[2], dmp[3], dmp[4], dmp[5], dmp[6], dmp[7], dmp[8]
        ph = p * b / (2.0 * vel)
        qh = q * cbar / (2.0 * vel)
        rh = r * b / (2.0 * vel)
        qs = qbar * S
        out[0] += qs * cxq * qh
        out[1] += qs * (cyp * ph + cyr * rh)
        out[2] += qs * czq * qh
        out[3] += qs * b * (clp * ph + clr * rh)
        out[4] += qs * cbar * cmq * qh
        out[5] += qs * b * (cnp * ph + cnr * rh)
    nrev = rpm / 60.0
    d1 = np.empty(6)
    d0 = np.empty(6)
    isolated_propulsors(P, u, v, w, p, q, r, nrev, rho, a, d1)
    isolated_propulsors(P, u, v, w, 0.0, 0.0, 0.0, nrev, rho, a, d0)
    for j in range(6):
        out[j] += d1[j] - d0[j]
    return invalid


@njit
def forces_moments(x, rotors, surfaces, rho, a, P, out):
    """The vehicle kernel: ``[X, Y, Z, L, M, N]`` into ``out``; returns 1 outside the model's domain (the plant calls this)."""
    st = np.empty(6)
    return forces_moments_full(x, rotors, surfaces, rho, a, P, out, st)


@njit
def forces_moments_batch(X, R, S, rho, a, P, out, static_out, invalid):
    """Row by row over N points; ``invalid`` receives the validity flag of each row."""
    for i in range(X.shape[0]):
        invalid[i] = forces_moments_full(X[i], R[i], S[i], rho[i], a[i], P, out[i], static_out[i])
