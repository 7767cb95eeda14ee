"""The buildup model's forces and moments as numba kernels (see the package docstring for the physics).

``P = (prop, surf, body)``: ``prop`` (9, N_PROP) one row per propulsor in paper order N1..N9, ``surf`` (5, N_SURF)
one row per lifting-surface panel in the order of the physical surfaces (left wing, right wing, left and right
horizontal tail, fin: each moved by the surface of the same index), ``body`` (N_BODY,) the fuselage and the
downwash.  Positions are relative to the CG, body axes; feet, slugs, seconds, radians throughout.
"""

from __future__ import annotations

import math

from guamtune._jit import njit, njit_inline

# propulsor row
PX, PY, PZ = 0, 1, 2  # hub relative to the CG, ft
NX, NY, NZ = 3, 4, 5  # thrust axis, unit
(RADIUS, AREA, SOLIDITY, LIFT_SLOPE, THETA0, TWIST, CD0, KAPPA, LOADING_MAX, MU_LOADING, MU_FADE, SENSE,
 HUB_DRAG, WAKE_ARM, WAKE_MU) = range(6, 21)  # SENSE: the rotation vector is SENSE * Omega * axis
# WAKE_ARM: the wake-interference pitching moment is -WAKE_ARM * T, faded out beyond the advance ratio WAKE_MU
N_PROP = 21
# lifting-surface row
SX, SY, SZ = 0, 1, 2  # aerodynamic centre relative to the CG, ft
CX, CY, CZ = 3, 4, 5  # chord axis (forward), unit
LX, LY, LZ = 6, 7, 8  # lift axis at zero angle of attack, unit
(S_AREA, S_CHORD, S_SLOPE, S_ALPHA0, S_TAU, S_STALL, S_SHARP, S_CD0, S_KIND, S_CD90, S_CM0, S_CMD, S_ETA,
 S_DOWNWASH) = range(9, 23)
N_SURF = 23
# body vector
FUS_FX, FUS_FY, FUS_FZ, FUS_X, FUS_Y, FUS_Z, FUS_MUNK, DE_DCL = range(8)
N_BODY = 8

#: Profile-torque growth with advance ratio, radial flow included (Leishman, Principles of Helicopter Aerodynamics).
PROFILE_MU2 = 4.65
_TINY4 = 1e-40  # lbf^4 and ft^4/s^4 floors that keep 0/0 at rest finite
_EPS2 = 1e-12  # (ft/s)^2
_MAX_NEWTON = 60


@njit_inline
def _saturation(t_lin, t_max4, t_max):
    """Smooth blade-loading limit ``T = t_lin * sat``: ``|T| -> t_max`` when the linear thrust exceeds it."""
    den = t_max4 + t_lin**4 + _TINY4
    sat = t_max / math.sqrt(math.sqrt(den))
    return sat, sat * (t_max4 + _TINY4) / den  # sat, d(sat * t_lin)/d t_lin


@njit
def propulsor(c, vx, vy, vz, omega, rho):
    """One propulsor at hub velocity ``(vx, vy, vz)`` (through the air, body axes) and speed ``omega`` rad/s.

    Returns ``(T, Hx, Hy, Hz, Mx, My, Mz, Q, v_i)``: thrust along the axis (lbf), in-plane H-force and hub rolling
    moment (body axes), the aerodynamic torque about the rotation vector (ft-lbf) and the induced velocity (ft/s).
    """
    nx, ny, nz = c[NX], c[NY], c[NZ]
    radius, sigma, slope = c[RADIUS], c[SOLIDITY], c[LIFT_SLOPE]
    th0, tw = c[THETA0], c[TWIST]
    tip = omega * radius
    tip2 = tip * tip
    v_in = vx * nx + vy * ny + vz * nz  # climb velocity through the disc
    ex, ey, ez = vx - v_in * nx, vy - v_in * ny, vz - v_in * nz  # edgewise velocity
    ve2 = ex * ex + ey * ey + ez * ez
    fade = ve2 / (c[MU_FADE] * c[MU_FADE])
    d2 = tip2 * tip2 + fade * fade + _TINY4
    g = tip2 / math.sqrt(d2)  # W / V_e: the edgewise terms fade out beyond mu ~ MU_FADE
    w2 = ve2 * g * g
    w2u = ve2 * tip * tip2 / d2  # W^2 / (Omega R)
    rho_a = rho * c[AREA]
    kl = 0.5 * rho_a * sigma * slope
    t0 = kl * (th0 * (tip2 / 3.0 + 0.5 * w2) + 0.25 * tw * (tip2 + w2))  # linear thrust at zero inflow
    kk = 0.5 * kl * tip  # -d(thrust)/d(inflow velocity)
    # blade stall: C_T/sigma at most LOADING_MAX in hover, falling with advance ratio (McHugh's boundary)
    t_max = rho_a * sigma * c[LOADING_MAX] * tip2 * tip2 / (tip2 + ve2 / (c[MU_LOADING] * c[MU_LOADING]) + _EPS2)
    t_max4 = t_max**4
    two_ra = 2.0 * rho_a
    # Glauert momentum balance 2 rho A v sqrt(V_e^2 + (V_in + v)^2) = T(v), by Newton from a momentum guess
    sat, _ = _saturation(t0 - kk * v_in, t_max4, t_max)
    t_guess = sat * (t0 - kk * v_in)
    vh = math.copysign(math.sqrt(abs(t_guess) / two_ra), t_guess)
    v = t_guess / (two_ra * math.sqrt(ve2 + (v_in + vh) ** 2 + _EPS2) + kk * sat)
    # |T| <= t_max brackets the root: f(v) = 2 rho A v S - T changes sign within +-(|V_in| + sqrt(t_max / 2 rho A))
    hi = abs(v_in) + math.sqrt(t_max / two_ra) + 1e-9
    lo = -hi
    for _ in range(_MAX_NEWTON):
        y = v_in + v
        s = math.sqrt(ve2 + y * y + _EPS2)
        t_lin = t0 - kk * y
        sat, dsat = _saturation(t_lin, t_max4, t_max)
        f = two_ra * v * s - sat * t_lin
        if f > 0.0:
            hi = min(hi, v)
        else:
            lo = max(lo, v)
        fp = two_ra * (s + v * y / s) + kk * dsat
        if fp < 0.1 * two_ra * s:  # only near the vortex-ring state, where f is not monotone
            fp = two_ra * s + kk * dsat
        v_new = v - f / fp
        if not lo < v_new < hi:  # Newton left the bracket (near the vortex-ring state): bisect
            v_new = 0.5 * (lo + hi)
        dv = v_new - v
        v = v_new
        if abs(dv) <= 1e-13 * (1.0 + abs(v)):
            break
    y = v_in + v
    t_lin = t0 - kk * y
    sat, _ = _saturation(t_lin, t_max4, t_max)
    thrust = sat * t_lin
    th_bar = th0 + 0.5 * tw
    ks = rho_a * sigma
    h_induced = 0.25 * slope * ks * th_bar * y * sat  # times W: lift tilted by the inflow
    h = (h_induced + 0.25 * ks * c[CD0] * tip) * g  # times the edgewise velocity vector, against it
    m = -c[SENSE] * kl * radius * (tip * (th0 / 3.0 + 0.25 * tw) - 0.25 * y) * g * sat  # advancing side lifts more
    t_over_tip = sat * kl * (th0 * (tip / 3.0 + 0.5 * w2u) + 0.25 * tw * (tip + w2u) - 0.5 * y)
    torque = radius * ((v_in + c[KAPPA] * v) * t_over_tip - h_induced * w2u
                       + 0.125 * ks * c[CD0] * (tip2 + PROFILE_MU2 * w2))
    return thrust, -h * ex, -h * ey, -h * ez, m * ex, m * ey, m * ez, torque, v


@njit
def surface(c, vx, vy, vz, delta, eps, rho):
    """One lifting-surface panel at local velocity ``(vx, vy, vz)``, control deflection ``delta``, downwash ``eps``.

    Returns ``(Fx, Fy, Fz, Mx, My, Mz, CL)``: force and the panel's own pitching moment (body axes), lift coefficient.
    Lift slope below stall blends smoothly into the flat plate above it (sigmoid of width 1/S_SHARP).
    """
    cx, cy, cz, lx, ly, lz = c[CX], c[CY], c[CZ], c[LX], c[LY], c[LZ]
    vc = vx * cx + vy * cy + vz * cz
    vn = vx * lx + vy * ly + vz * lz
    alpha = math.atan2(-vn, vc) + c[S_ALPHA0] + c[S_TAU] * delta - eps
    sharp, stall = c[S_SHARP], c[S_STALL]
    blend = 1.0 - 1.0 / ((1.0 + math.exp(sharp * (alpha - stall))) * (1.0 + math.exp(-sharp * (alpha + stall))))
    sa, ca = math.sin(alpha), math.cos(alpha)
    cl_lin = c[S_SLOPE] * alpha
    cd90 = c[S_CD90]
    cl = (1.0 - blend) * cl_lin + blend * cd90 * sa * ca
    cd = c[S_CD0] + (1.0 - blend) * c[S_KIND] * cl_lin * cl_lin + blend * cd90 * sa * sa
    cm = (1.0 - blend) * (c[S_CM0] + c[S_CMD] * delta) - blend * 0.25 * cd90 * sa  # stalled: normal force at mid-chord
    hq = 0.5 * rho * c[S_ETA] * c[S_AREA]
    vp2 = vc * vc + vn * vn
    k = hq * math.sqrt(vp2)
    fx = k * (cl * (vc * lx - vn * cx) - cd * (vc * cx + vn * lx))
    fy = k * (cl * (vc * ly - vn * cy) - cd * (vc * cy + vn * ly))
    fz = k * (cl * (vc * lz - vn * cz) - cd * (vc * cz + vn * lz))
    km = hq * vp2 * c[S_CHORD] * cm  # about the span axis chord x lift
    return fx, fy, fz, km * (cy * lz - cz * ly), km * (cz * lx - cx * lz), km * (cx * ly - cy * lx), cl


@njit
def forces_moments(x, rotors, surfaces, rho, a, P, out):
    """``[X, Y, Z, L, M, N]`` about the CG at ``x = [u, v, w, p, q, r]``, rotors N1..N9 rad/s, surfaces rad; returns 0."""
    prop, surf, body = P
    u, v, w, p, q, r = x[0], x[1], x[2], x[3], x[4], x[5]
    fx = fy = fz = mx = my = mz = 0.0
    for k in range(prop.shape[0]):
        c = prop[k]
        rx, ry, rz = c[PX], c[PY], c[PZ]
        vx, vy, vz = u + q * rz - r * ry, v + r * rx - p * rz, w + p * ry - q * rx
        thrust, hx, hy, hz, hmx, hmy, hmz, torque, _ = propulsor(c, vx, vy, vz, rotors[k], rho)
        drag = -0.5 * rho * c[HUB_DRAG] * math.sqrt(vx * vx + vy * vy + vz * vz)
        ax = thrust * c[NX] + hx + drag * vx
        ay = thrust * c[NY] + hy + drag * vy
        az = thrust * c[NZ] + hz + drag * vz
        react = -torque * c[SENSE]  # the airframe takes -Q about the rotation vector
        # rotor-wake interference: a pitching moment -WAKE_ARM * T while the wake washes the airframe, faded out
        # as it skews back (W^4 = (Omega R)^4 / ((Omega R)^4 + (V_e / WAKE_MU)^4): 1/2 at mu = WAKE_MU)
        tip2 = (rotors[k] * c[RADIUS]) ** 2
        v_in = vx * c[NX] + vy * c[NY] + vz * c[NZ]
        ve2 = (vx * vx + vy * vy + vz * vz - v_in * v_in) / (c[WAKE_MU] * c[WAKE_MU] + _EPS2)
        wake = -c[WAKE_ARM] * thrust * tip2 * tip2 / (tip2 * tip2 + ve2 * ve2 + _TINY4)
        fx += ax
        fy += ay
        fz += az
        mx += ry * az - rz * ay + hmx + react * c[NX]
        my += rz * ax - rx * az + hmy + react * c[NY] + wake
        mz += rx * ay - ry * ax + hmz + react * c[NZ]
    eps = 0.0
    for k in range(surf.shape[0]):
        c = surf[k]
        rx, ry, rz = c[SX], c[SY], c[SZ]
        vx, vy, vz = u + q * rz - r * ry, v + r * rx - p * rz, w + p * ry - q * rx
        ax, ay, az, smx, smy, smz, cl = surface(c, vx, vy, vz, surfaces[k], eps * c[S_DOWNWASH], rho)
        if k < 2:  # the wing panels come first: their mean lift sets the downwash behind them
            eps += 0.5 * body[DE_DCL] * cl
        fx += ax
        fy += ay
        fz += az
        mx += ry * az - rz * ay + smx
        my += rz * ax - rx * az + smy
        mz += rx * ay - ry * ax + smz
    rx, ry, rz = body[FUS_X], body[FUS_Y], body[FUS_Z]
    vx, vy, vz = u + q * rz - r * ry, v + r * rx - p * rz, w + p * ry - q * rx
    k = -0.5 * rho * math.sqrt(vx * vx + vy * vy + vz * vz)
    ax, ay, az = k * body[FUS_FX] * vx, k * body[FUS_FY] * vy, k * body[FUS_FZ] * vz
    munk = rho * body[FUS_MUNK]  # slender-body (Munk) moment -V x (M_added V): it raises alpha and beta, destabilising
    out[0] = fx + ax
    out[1] = fy + ay
    out[2] = fz + az
    out[3] = mx + ry * az - rz * ay
    out[4] = my + rz * ax - rx * az + munk * vx * vz
    out[5] = mz + rx * ay - ry * ax - munk * vx * vy
    return 0  # no branches, no domain: always valid


@njit
def forces_moments_batch(X, R, S, rho, a, P, out):
    """``forces_moments`` at each row of ``X`` (N, 6), ``R`` (N, 9), ``S`` (N, 5), ``rho`` and ``a`` (N,)."""
    for i in range(X.shape[0]):
        forces_moments(X[i], R[i], S[i], rho[i], a[i], P, out[i])


@njit
def propulsor_loads(P, k, vx, vy, vz, omega, rho, out):
    """Propulsor ``k`` alone (paper order) at hub velocity ``(vx, vy, vz)``: ``propulsor``'s 9 values into ``out``."""
    res = propulsor(P[0][k], vx, vy, vz, omega, rho)
    for j in range(9):
        out[j] = res[j]


__all__ = ["forces_moments", "forces_moments_batch", "propulsor", "propulsor_loads", "surface"]
