"""NASA's polynomial aero-propulsive model of the Lift+Cruise, as numba kernels (MODEL.md, step by step).

``P`` is ``PolynomialTables.as_tuple()``; the kernels read it through ``T = tables_of(P)`` and the accessors of the
``<specialised tables>`` block: here ``T`` is ``P``, while ``codegen`` builds the tables in as constants and makes ``T``
the run-time switches alone (two scalars), so that no call passes arrays of tables.  The kernels allocate a few
scratch arrays per evaluation and pass small results as tuples.  Inside ``static`` the units are the polynomial models' own:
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


# <specialised tables>
@njit_inline
def tables_of(P):
    """``T``, what the kernels read the tables through: ``P`` itself (``codegen``: the run-time switches alone)."""
    return P


@njit_inline
def slow_blending(T):
    """The slow-rotor blending switch (0/1)."""
    return T[9][2]


@njit_inline
def hold_kt(T):
    """The rearward hold (kt), 0 when off."""
    return T[24][0]


@njit_inline
def fixed_wing_models(T):
    """The cruise and glider models' indices."""
    return T[9][0], T[9][1]


@njit_inline
def schedule(T, which):
    """The models and breakpoints of the hover (``which`` 0) or transition (1) schedule."""
    if which == 0:
        return T[5], T[6]
    return T[7], T[8]


@njit_inline
def propulsor_tables(T):
    """Pusher model, hub matrices, arms, diameters, spins and hub groups of the propulsors (engine order)."""
    return T[17], T[18], T[19], T[20], T[21], T[25]


@njit_inline
def reference_geometry(T):
    """``[S, cbar, b]``."""
    return T[22]


@njit_inline
def airframe_damping(T):
    """``[Cyp, Clp, Cnp, Cxq, Czq, Cmq, Cyr, Clr, Cnr]``."""
    return T[23]
# </specialised>


# <specialised eval_aero>
@njit_inline
def eval_aero(T, m, g, out):
    """Model ``m`` of the aero table at ``g``; ``codegen`` replaces this with straight-line code per model."""
    pw = np.empty(NSLOT * (MAX_POWER + 1))
    eval_terms(T[0], T[1], T[2], T[3], T[4], m, g, pw, out)
# </specialised>


@njit
def eval_schedule(T, which, g, out, tmp):
    """Schedule ``which`` (``schedule``): sub-models blended along u (knots) with the quintic weight; ``tmp`` (6) is
    scratch."""
    models, breaks = schedule(T, which)
    k = models.shape[0]
    u = g[U]
    if k == 1 or u < breaks[0]:
        eval_aero(T, models[0], g, out)
        return
    if u >= breaks[k - 1]:
        eval_aero(T, models[k - 1], g, out)
        return
    for i in range(k - 1):
        if breaks[i] <= u < breaks[i + 1]:
            x = (breaks[i + 1] - u) / (breaks[i + 1] - breaks[i])
            w1 = 6.0 * x**5 - 15.0 * x**4 + 10.0 * x**3
            eval_aero(T, models[i], g, out)
            eval_aero(T, models[i + 1], g, tmp)
            for j in range(6):
                out[j] = w1 * out[j] + (1.0 - w1) * tmp[j]
            return


# <specialised rotor_coefficients>
@njit_inline
def rotor_coefficients(T, jx, jz, mtip):
    """Isolated lift-rotor model: ``(C_Tx, C_Ty, C_Tz, C_Qx, C_Qy, C_Qz)`` in the flow frame."""
    g = np.empty(5)
    pw = np.empty(5 * (MAX_POWER + 1))
    c = np.empty(6)
    g[0] = jx
    g[1] = jz
    g[2] = mtip
    derived = T[15]
    for j in range(2):
        g[3 + j] = max(g[int(derived[j, 0])] - derived[j, 1], 0.0)
    eval_terms(T[10], T[11], T[12], T[13], T[14], 0, g, pw, c)
    neg = T[16]
    return c[0] * neg[0], c[1] * neg[1], c[2] * neg[2], c[3] * neg[3], c[4] * neg[4], c[5] * neg[5]
# </specialised>


@njit_inline
def same_value(x, y):
    """``x`` and ``y`` are the same float, zeros of one sign (so that functions of them agree bit for bit)."""
    return x == y and math.copysign(1.0, x) == math.copysign(1.0, y)


# A flow buffer (``flow_buffers``): rows 0-8 one per propulsor, row ``F_KEY`` the call's inputs it holds results for.
# Per propulsor: its body velocity, speed, the cosines and sines of its inflow and flow angles (``F_DONE``: computed),
# the rev/s its coefficients ``F_C`` were computed at, and the rev/s of its contribution ``F_OUT`` (forces, moments).
F_KEY = 9
F_VB, F_VMAG, F_CI, F_SI, F_CF, F_SF, F_DONE, F_C_N, F_C, F_OUT_N, F_OUT = 0, 3, 4, 5, 6, 7, 8, 9, 10, 16, 17
N_FLOW = 23


@njit
def flow_buffers(n):
    """``n`` empty flow buffers for ``isolated_propulsors``."""
    geo = np.empty((n, F_KEY + 1, N_FLOW))
    for i in range(n):
        geo[i, F_KEY, 0] = np.nan
    return geo


@njit
def isolated_propulsors(T, u, v, w, p, q, r, rpm, rho, a, geo):
    """Sum of the 9 isolated propulsors' forces and moments about the CG (body axes), a 6-tuple; ``rpm`` in RPM.

    ``geo`` (``flow_buffers``) keeps what the calls at the same ``u..r, rho, a`` share: each propulsor's flow angles,
    and its coefficients and contribution at the last speed it turned at.  Rotors mounted alike (``T``'s hub groups)
    see the same flow when the body does not rotate, and share angles, and coefficients at equal speeds.  Each value
    is computed by the same operations whoever computes it, so sharing changes no bit.  A propulsor at 0.01 rev/s or
    less contributes nothing; a NaN speed is not "not turning".
    """
    pusher, hub, arm, diam, spin, group = propulsor_tables(T)
    idle = True  # no rotor turns (the static blends' pusher corrections at 0 RPM): the buffer is not touched
    for k in range(9):
        idle = idle and rpm[k] / 60.0 <= 0.01
    if idle:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if math.sqrt(u * u + v * v + w * w) < 1e-4:
        u = 1e-4
    if not (same_value(geo[F_KEY, 0], u) and same_value(geo[F_KEY, 1], v) and same_value(geo[F_KEY, 2], w)
            and same_value(geo[F_KEY, 3], p) and same_value(geo[F_KEY, 4], q) and same_value(geo[F_KEY, 5], r)
            and same_value(geo[F_KEY, 6], rho) and same_value(geo[F_KEY, 7], a)):
        geo[F_KEY, 0], geo[F_KEY, 1], geo[F_KEY, 2], geo[F_KEY, 3] = u, v, w, p
        geo[F_KEY, 4], geo[F_KEY, 5], geo[F_KEY, 6], geo[F_KEY, 7] = q, r, rho, a
        for k in range(9):
            geo[k, F_DONE] = 0.0
            geo[k, F_C_N] = np.nan
            geo[k, F_OUT_N] = np.nan
    still = p == 0.0 and q == 0.0 and r == 0.0
    o0 = o1 = o2 = o3 = o4 = o5 = 0.0
    for k in range(9):
        n = rpm[k] / 60.0
        if n <= 0.01:
            continue
        if geo[k, F_OUT_N] != n:
            dx, dy, dz = arm[k, 0], arm[k, 1], arm[k, 2]
            if geo[k, F_DONE] == 0.0:
                flow_geometry(hub, group, k, u + q * dz - r * dy, v + r * dx - p * dz, w + p * dy - q * dx, still,
                              geo)
            d = diam[k]
            if geo[k, F_C_N] != n:
                coefficients(T, pusher, diam, group, k, n, a, still, geo)
            c0, c1, c2, c3, c4, c5 = (geo[k, F_C], geo[k, F_C + 1], geo[k, F_C + 2], geo[k, F_C + 3],
                                      geo[k, F_C + 4], geo[k, F_C + 5])
            if k < 8 and spin[k] == 1.0:
                c1 = -c1
                c3 = -c3
                c5 = -c5
            kt = rho * n * n * d**4
            kq = kt * d
            cf, sf = geo[k, F_CF], geo[k, F_SF]
            # flow frame -> hub (R_f) -> body (M^T), for thrust then torque
            t0, t1, t2 = c0 * kt, c1 * kt, c2 * kt
            h0, h1, h2 = t0, cf * t1 + sf * t2, -sf * t1 + cf * t2
            tb0 = hub[k, 0, 0] * h0 + hub[k, 1, 0] * h1 + hub[k, 2, 0] * h2
            tb1 = hub[k, 0, 1] * h0 + hub[k, 1, 1] * h1 + hub[k, 2, 1] * h2
            tb2 = hub[k, 0, 2] * h0 + hub[k, 1, 2] * h1 + hub[k, 2, 2] * h2
            t0, t1, t2 = c3 * kq, c4 * kq, c5 * kq
            h0, h1, h2 = t0, cf * t1 + sf * t2, -sf * t1 + cf * t2
            qb0 = hub[k, 0, 0] * h0 + hub[k, 1, 0] * h1 + hub[k, 2, 0] * h2
            qb1 = hub[k, 0, 1] * h0 + hub[k, 1, 1] * h1 + hub[k, 2, 1] * h2
            qb2 = hub[k, 0, 2] * h0 + hub[k, 1, 2] * h1 + hub[k, 2, 2] * h2
            ex, ey, ez = -dx, -dy, -dz
            geo[k, F_OUT_N] = n
            geo[k, F_OUT] = tb0
            geo[k, F_OUT + 1] = tb1
            geo[k, F_OUT + 2] = tb2
            geo[k, F_OUT + 3] = qb0 + tb1 * ez - tb2 * ey
            geo[k, F_OUT + 4] = qb1 + tb2 * ex - tb0 * ez
            geo[k, F_OUT + 5] = qb2 + tb0 * ey - tb1 * ex
        o0 += geo[k, F_OUT]
        o1 += geo[k, F_OUT + 1]
        o2 += geo[k, F_OUT + 2]
        o3 += geo[k, F_OUT + 3]
        o4 += geo[k, F_OUT + 4]
        o5 += geo[k, F_OUT + 5]
    return o0, o1, o2, o3, o4, o5


@njit_inline
def flow_geometry(hub, group, k, vb0, vb1, vb2, still, geo):
    """Propulsor ``k``'s row of ``geo`` at body velocity ``vb``: an earlier rotor's of its hub group at the same velocity
    when the body does not rotate (the same hub velocity, so the same angles), else computed."""
    if still:
        for j in range(k):
            if (group[j] == group[k] and geo[j, F_DONE] != 0.0 and same_value(geo[j, F_VB], vb0)
                    and same_value(geo[j, F_VB + 1], vb1) and same_value(geo[j, F_VB + 2], vb2)):
                for i in range(F_DONE + 1):
                    geo[k, i] = geo[j, i]
                return
    vh0 = hub[k, 0, 0] * vb0 + hub[k, 0, 1] * vb1 + hub[k, 0, 2] * vb2
    vh1 = hub[k, 1, 0] * vb0 + hub[k, 1, 1] * vb1 + hub[k, 1, 2] * vb2
    vh2 = hub[k, 2, 0] * vb0 + hub[k, 2, 1] * vb1 + hub[k, 2, 2] * vb2
    inflow = math.acos(clip(vh0 / math.sqrt(vh0 * vh0 + vh1 * vh1 + vh2 * vh2), -1.0, 1.0))
    flow = math.atan2(vh1, vh2)
    geo[k, F_VB], geo[k, F_VB + 1], geo[k, F_VB + 2] = vb0, vb1, vb2
    geo[k, F_VMAG] = math.sqrt(vb0 * vb0 + vb1 * vb1 + vb2 * vb2)
    geo[k, F_CI], geo[k, F_SI] = math.cos(inflow), math.sin(inflow)
    geo[k, F_CF], geo[k, F_SF] = math.cos(flow), math.sin(flow)
    geo[k, F_DONE] = 1.0


@njit_inline
def coefficients(T, pusher, diam, group, k, n, a, still, geo):
    """Propulsor ``k``'s coefficients at ``n`` rev/s into ``geo`` (before the spin's signs): an earlier rotor's of its
    hub group at the same speed, diameter and flow when the body does not rotate, else the rotor or pusher model."""
    d = diam[k]
    vmag, ci, si = geo[k, F_VMAG], geo[k, F_CI], geo[k, F_SI]
    geo[k, F_C_N] = n
    if still and k < 8:
        for j in range(k):
            if (group[j] == group[k] and geo[j, F_C_N] == n and diam[j] == d and same_value(geo[j, F_VMAG], vmag)
                    and same_value(geo[j, F_CI], ci) and same_value(geo[j, F_SI], si)):
                for i in range(6):
                    geo[k, F_C + i] = geo[j, F_C + i]
                return
    J = vmag / (n * d)
    mtip = math.pi * n * d / a
    jx = J * ci
    jz = J * si
    if k < 8:
        c = rotor_coefficients(T, clip(jx, -0.2, 0.2), clip(jz, 0.0, 1.9), mtip)
        for i in range(6):
            geo[k, F_C + i] = c[i]
    else:
        jx = clip(jx, pusher[4], pusher[5])
        geo[k, F_C] = pusher[0] * jx * jx + pusher[1]
        geo[k, F_C + 3] = pusher[2] * jx * jx + pusher[3]
        geo[k, F_C + 1] = geo[k, F_C + 2] = geo[k, F_C + 4] = geo[k, F_C + 5] = 0.0


@njit
def props(T, g, n_rpm, nlim_rpm, model_lim, rho, a, geo):
    """Isolated-propulsor correction in the static sign convention, a 6-tuple; u, v, w are the knots of ``g`` as if
    ft/s; speeds in RPM (9-tuples or arrays); ``geo`` a flow buffer."""
    t = isolated_propulsors(T, g[U], g[V], g[W], 0.0, 0.0, 0.0, n_rpm, rho, a, geo)
    if model_lim > 0.0:
        s = isolated_propulsors(T, g[U], g[V], g[W], 0.0, 0.0, 0.0, nlim_rpm, rho, a, geo)
        return -t[0] + s[0], t[1] - s[1], -t[2] + s[2], t[3] - s[3], t[4] - s[4], t[5] - s[5]
    return -t[0], t[1], -t[2], t[3], t[4], t[5]


@njit_inline
def pusher_only(n9):
    """Speeds (RPM) with the pusher alone turning."""
    return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, n9


@njit_inline
def lift_speeds(g, low, part):
    """The lift rotors' speeds of ``g`` split at ``low`` (MODEL.md's ``split``), the pusher at 0: ``part`` 0 all of them,
    1 ``N_rot`` (those below ``low``), 2 ``N_rot_lim`` (``low`` where below)."""
    n = (g[ROT0], g[ROT0 + 1], g[ROT0 + 2], g[ROT0 + 3], g[ROT0 + 4], g[ROT0 + 5], g[ROT0 + 6], g[ROT0 + 7])
    if part == 0:
        return n[0], n[1], n[2], n[3], n[4], n[5], n[6], n[7], 0.0
    s = (split_part(n[0], low, part), split_part(n[1], low, part), split_part(n[2], low, part),
         split_part(n[3], low, part), split_part(n[4], low, part), split_part(n[5], low, part),
         split_part(n[6], low, part), split_part(n[7], low, part))
    return s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], 0.0


@njit_inline
def split_part(n, low, part):
    """``N_rot`` (``part`` 1) or ``N_rot_lim`` (2) of ``split(n, low)``."""
    if n < low:
        return n if part == 1 else low
    return 0.0


@njit
def coef_to_fm(T, C, qbar, out):
    ref = reference_geometry(T)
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
def add_no_pitch(out, b):
    """``add`` with the pitching moment of ``b`` set to zero."""
    for j in range(6):
        out[j] += b[j] if j != 4 else 0.0


@njit
def static_slow_rotors(T, vel_fps, rho, a, g0, out, tmp, m2, geo):
    """The static part where NASA's model has none because lift rotors turn below 550 RPM at ``u < 49 kt``: the
    optional slow-rotor blending (``slow_blending``, the option ``vehicle.slow_rotor_blending``); returns 0 valid, 1 not.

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
    if static(T, vel_fps, rho, a, g1, g, out, tmp, m2, geo) != 0:
        return 1
    slow_rotor_difference(T, g0, g, rho, a, out, geo)
    return 0


@njit
def slow_rotor_difference(T, g0, g, rho, a, out, geo):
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
    add_no_pitch(out, props(T, g, rot, rot_lim, 550.0, rho, a, geo))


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
def static(T, vel_fps, rho, a, g0, g, out, tmp, m2, geo):
    """Static aero-propulsive part ``[Faxial, Fside, Fnormal, Mroll, Mpitch, Myaw]``; returns 0 valid, 1 invalid.

    ``g0`` holds the unclipped inputs in the slots of ``tables.STATIC_SLOTS`` (knots, deg, RPM); ``g`` receives
    them as the branch taken clipped them.  ``tmp`` and ``m2`` (6) are scratch, ``geo`` a flow buffer: every
    ``props`` of a branch reads the same clipped u, v, w.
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
    cr, gl = fixed_wing_models(T)
    if HOVER_U_LO <= u <= HOVER_U_HI and rmin >= 550.0 and n9 == 0.0:
        clip_common(g, -5.0, 45.0, 550.0, 0.0, 0.0)
        eval_schedule(T, 0, g, out, tmp)
        return 0
    if HOVER_U_LO <= u <= TRANS_U_HI and rmin >= 550.0 and n9 >= 750.0:
        clip_common(g, -5.0, 95.0, 550.0, 750.0, 1750.0)
        eval_schedule(T, 1, g, out, tmp)
        return 0
    if SLOW_PUSHER_U_LO < u <= TRANS_U_HI and rmin >= 550.0 and 0.0 <= n9 < 750.0:
        clip_common(g, -5.0, 95.0, 550.0, 0.0, 750.0)
        n9c = g[N9]
        g[N9] = 750.0
        eval_schedule(T, 1, g, out, tmp)
        add(out, props(T, g, pusher_only(n9c), pusher_only(750.0), 750.0, rho, a, geo))
        return 0
    if CRUISE_U_LO <= u <= CRUISE_U_HI and rabs <= 1.0 and n9 >= 550.0:
        clip_fixed_wing(g, 550.0, 1750.0)
        g[N9OV] = (g[N9] / 60.0) / vel_fps
        eval_aero(T, cr, g, tmp)
        coef_to_fm(T, tmp, qbar, out)
        return 0
    if CRUISE_U_LO <= u <= CRUISE_U_HI and rabs == 0.0 and n9 == 0.0:
        clip_fixed_wing(g, 0.0, 0.0)
        eval_aero(T, gl, g, tmp)
        coef_to_fm(T, tmp, qbar, out)
        return 0
    # Blends of two regimes.
    if HOVER_U_LO <= u <= HOVER_U_HI and rmin >= 550.0 and 0.0 < n9 < 750.0:
        w1 = blend_weight(750.0, n9)
        clip_common(g, -5.0, 45.0, 550.0, 0.0, 750.0)
        n9c = g[N9]
        eval_schedule(T, 0, g, out, tmp)
        add(out, props(T, g, pusher_only(n9c), pusher_only(0.0), 0.0, rho, a, geo))
        g[N9] = 750.0
        eval_schedule(T, 1, g, m2, tmp)
        add(m2, props(T, g, pusher_only(n9c), pusher_only(750.0), 750.0, rho, a, geo))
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
        rot = lift_speeds(g, 550.0, 0)
        rot_rot = lift_speeds(g, 550.0, 1)
        rot_lim = lift_speeds(g, 550.0, 2)
        # model 1: cruise with the lift rotors' isolated contribution
        if n9c < 550.0:
            n9p, n9r, n9rl = 550.0, n9c, 550.0
        else:
            n9p, n9r, n9rl = n9c, 0.0, 0.0
        g[N9OV] = (n9p / 60.0) / vel_fps
        eval_aero(T, cr, g, tmp)
        coef_to_fm(T, tmp, qbar, out)
        add_no_pitch(out, props(T, g, rot, pusher_only(0.0), 0.0, rho, a, geo))
        add(out, props(T, g, pusher_only(n9r), pusher_only(n9rl), 550.0, rho, a, geo))
        # model 2: transition at the rotor speeds it knows, isolated rotors for the rest
        for j in range(8):
            if g[ROT0 + j] < 550.0:
                g[ROT0 + j] = 550.0
        if n9c < 750.0:
            g[N9] = 750.0
            n9r, n9rl = n9c, 750.0
        else:
            n9r, n9rl = 0.0, 0.0
        eval_schedule(T, 1, g, m2, tmp)
        add_no_pitch(m2, props(T, g, rot_rot, rot_lim, 550.0, rho, a, geo))
        add(m2, props(T, g, pusher_only(n9r), pusher_only(n9rl), 750.0, rho, a, geo))
        for j in range(6):
            out[j] = w1 * out[j] + (1.0 - w1) * m2[j]
        return 0
    if CRUISE_U_LO <= u <= CRUISE_U_HI and rmin == 0.0 and 0.0 < n9 < 550.0:
        w1 = blend_weight(550.0, n9)
        clip_fixed_wing(g, 0.0, 550.0)
        n9c = g[N9]
        eval_aero(T, gl, g, tmp)
        coef_to_fm(T, tmp, qbar, out)
        add(out, props(T, g, pusher_only(n9c), pusher_only(0.0), 0.0, rho, a, geo))
        g[N9OV] = (550.0 / 60.0) / vel_fps
        eval_aero(T, cr, g, tmp)
        coef_to_fm(T, tmp, qbar, m2)
        add(m2, props(T, g, pusher_only(n9c), pusher_only(550.0), 550.0, rho, a, geo))
        for j in range(6):
            out[j] = w1 * out[j] + (1.0 - w1) * m2[j]
        return 0
    for j in range(6):
        out[j] = 0.0
    return 1


@njit
def full_model(x, rotors, surfaces, rho, a, T, out, static_out):
    """``forces_moments_full`` reading the tables through ``T``."""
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
    for j in range(9):
        g[ROT0 + j] = rotors[j] * 60.0 / (2.0 * math.pi)
    g[N9OV] = 0.0
    clipped = np.empty(NSLOT)
    tmp = np.empty(6)
    m2 = np.empty(6)
    geo = flow_buffers(3)  # the static part's props, the propulsor damping with and without the rates
    invalid = static(T, vel, rho, a, g, clipped, static_out, tmp, m2, geo[0])
    if invalid != 0 and -hold_kt(T) <= g[U] < HOVER_U_LO:
        # the optional rearward hold (``hold_kt``, 0 when off, the option ``vehicle.rearward_hold_kt``): below
        # the hover/transition branches' -5.1 kt edge, down to the hold, those branches at their clip bound of u
        g[U] = HOVER_CLIP_U_LO
        invalid = static(T, vel, rho, a, g, clipped, static_out, tmp, m2, geo[0])
    if invalid != 0 and slow_blending(T) != 0:
        invalid = static_slow_rotors(T, vel, rho, a, g, static_out, tmp, m2, geo[0])
    out[0] = -static_out[0]
    out[1] = static_out[1]
    out[2] = -static_out[2]
    out[3] = static_out[3]
    out[4] = static_out[4]
    out[5] = static_out[5]
    qbar = 0.5 * rho * vel * vel
    if qbar > 0.01:
        ref = reference_geometry(T)
        S, cbar, b = ref[0], ref[1], ref[2]
        dmp = airframe_damping(T)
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
    rpm = (g[ROT0], g[ROT0 + 1], g[ROT0 + 2], g[ROT0 + 3], g[ROT0 + 4], g[ROT0 + 5], g[ROT0 + 6], g[ROT0 + 7], g[N9])
    d0 = isolated_propulsors(T, u, v, w, 0.0, 0.0, 0.0, rpm, rho, a, geo[2])
    if same_value(p, 0.0) and same_value(q, 0.0) and same_value(r, 0.0):
        d1 = d0  # the same call
    else:
        d1 = isolated_propulsors(T, u, v, w, p, q, r, rpm, rho, a, geo[1])
    for j in range(6):
        out[j] += d1[j] - d0[j]
    return invalid


@njit_inline
def forces_moments_full(x, rotors, surfaces, rho, a, P, out, static_out):
    """Full model (static + airframe damping + propulsor damping) in body axes; returns the invalid flag."""
    return full_model(x, rotors, surfaces, rho, a, tables_of(P), out, static_out)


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
