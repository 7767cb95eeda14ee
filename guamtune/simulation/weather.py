"""The weather the vehicle flies through: steady wind, discrete 1-cosine gusts and Dryden turbulence.

Turbulence follows the Dryden form of MIL-F-8785C (section 3.7; the same model is in MIL-HDBK-1797 and MATLAB's
Dryden blocks), the only specification here (``SPECIFICATIONS``):

* Low altitude, h < 1,000 ft (h above ground, floored at ``MIN_ALTITUDE_FT`` = 10 ft, where the spec's
  low-altitude region starts): scale lengths ``L_w = h``, ``L_u = L_v = h / (0.177 + 0.000823 h)^1.2``;
  intensities ``sigma_w = 0.1 W20``, ``sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4``, with W20 the
  wind speed at 20 ft of the intensity: light 15, moderate 30, severe 45 kt (``TURBULENCE_W20_KT``).
* Medium/high altitude, h >= 2,000 ft: ``L_u = L_v = L_w = 1,750 ft`` and ``sigma_u = sigma_v = sigma_w`` from
  the probability-of-exceedance curves of MIL-F-8785C figure 7 (the same curves are MIL-HDBK-1797's; the
  table, ``HIGH_ALTITUDE_SIGMA_FPS``, is the one MATLAB's and JSBSim's implementations carry), linear in h
  between the tabulated altitudes: light is the 1e-2 curve, moderate 1e-3, severe 1e-5 (``EXCEEDANCE_PROBABILITY``).
* Between 1,000 and 2,000 ft the scale lengths and intensities are linear in h between the two.

The filters are the spec's (MIL-F-8785C form, wingspan b)::

    H_u = sigma_u sqrt(2 L_u / (pi V)) / (1 + L_u/V s)
    H_v = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) L_v/V s) / (1 + L_v/V s)^2        (H_w likewise with L_w)
    H_p = sigma_w sqrt(0.8 / V) (pi / (4 b))^(1/6) / (L_w^(1/3) (1 + 4b/(pi V) s))
    H_q =  (s/V) / (1 + 4b/(pi V) s) H_w        (q_g from the w_g stream)
    H_r = -(s/V) / (1 + 3b/(pi V) s) H_v        (r_g from the v_g stream)

They are normalised so that ``|H(j w)|^2`` is the spec's one-sided spectrum in w (rad/s): driven by a white
noise of one-sided density 1 (autocorrelation ``pi delta(tau)``) the outputs have the spec's variances.  Four
independent channels drive them (u, v, w, p; q and r come from w and v, as GUAM's setupTurbulence.m seeds them).
Each filter is discretised exactly (zero-order hold, the matrix exponential of its state space) at the plant
step dt and driven by a noise held over each step, of variance ``pi / dt``: the band-limited white noise of a
Simulink model.  The samples then have the spec's variance to about ``(V dt / L)^2 / 12`` and its
autocorrelation at every lag.

Signs: q_g and r_g are the gust gradients over the vehicle, ``dw_g/dx`` and ``-dv_g/dx`` (frozen field: d/dx =
(1/V) d/dt), lagged over the span; they are perturbations of the air-relative rates, so the aerodynamics see
``omega_body + (p, q, r)_g`` (a downdraft growing toward the nose meets the nose like a nose-up pitch rate),
while the linear gusts, the air's velocity, enter as ``v_body - (u, v, w)_g``.

Axes: the gusts are in **body axes** (u_g along body x, w_g down body z), the spec's axes at medium/high altitude
and the axes of its angular gusts; at low altitude the spec aligns u_g with the mean wind instead, which for a
vehicle flying into or with the wind (or in no mean wind) is the same.  V is the airspeed: the filters need
V > 0 and are Taylor's frozen-turbulence picture (the vehicle flies through a fixed field at V), which does not
hold at hover, where the time constants L/V grow without bound.  Below ``MIN_AIRSPEED_FPS`` (10 ft/s) they use
10 ft/s: the field then drifts past a hovering vehicle as it would in a 6 kt breeze, keeping the spec's
intensity, its gusts changing over L/V (u: 73 s, w: 20 s at 200 ft).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm, solve_discrete_lyapunov

from guamtune._jit import njit
from guamtune.errors import GuamtuneInputError
from guamtune.units import KNOT_FT_S

SPECIFICATIONS = ("mil-f-8785c",)
TURBULENCE_INTENSITIES = ("light", "moderate", "severe")
#: MIL-F-8785C low altitude: the wind speed at 20 ft (kt) of each intensity (sigma_w = 0.1 W20).
TURBULENCE_W20_KT = {"light": 15.0, "moderate": 30.0, "severe": 45.0}
#: MIL-F-8785C medium/high altitude: the probability-of-exceedance curve of each intensity.
EXCEEDANCE_PROBABILITY = {"light": 1.0e-2, "moderate": 1.0e-3, "severe": 1.0e-5}
#: MIL-F-8785C figure 7: sigma (ft/s) of those curves at these altitudes (ft); held beyond the ends.
HIGH_ALTITUDE_GRID_FT = (500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0, 55000.0, 65000.0,
                         75000.0, 80000.0)
HIGH_ALTITUDE_SIGMA_FPS = {
    "light": (6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0),
    "moderate": (8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0),
    "severe": (15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1),
}
LOW_ALTITUDE_MAX_FT = 1000.0
HIGH_ALTITUDE_MIN_FT = 2000.0
HIGH_ALTITUDE_SCALE_FT = 1750.0
#: The low-altitude formulas' floor (L_w = h must stay positive): the bottom of the spec's low-altitude region.
MIN_ALTITUDE_FT = 10.0
#: The filters' airspeed floor (the frozen-field picture needs the air to move past the vehicle; see above).
MIN_AIRSPEED_FPS = 10.0

_SQRT3 = math.sqrt(3.0)
#: Filter states: u; v (two); the r lag of v; w (two); the q lag of w; p.  Noise channels: u, v, w, p.
_N_STATES, _N_NOISE = 8, 4
_U, _V1, _V2, _R, _W1, _W2, _Q, _P = range(_N_STATES)


@dataclass(frozen=True)
class DrydenSpec:
    """A Dryden turbulence intensity of a specification: its scale lengths and intensities at an altitude."""

    intensity: str = "light"
    specification: str = "mil-f-8785c"

    def __post_init__(self) -> None:
        if self.specification not in SPECIFICATIONS:
            raise GuamtuneInputError(f"turbulence specification '{self.specification}' is not one of "
                                     f"{', '.join(SPECIFICATIONS)}.")
        if self.intensity not in TURBULENCE_INTENSITIES:
            raise GuamtuneInputError(f"turbulence intensity '{self.intensity}' is not one of "
                                     f"{', '.join(TURBULENCE_INTENSITIES)}.")

    def parameters(self, altitude_ft: float) -> tuple[np.ndarray, np.ndarray]:
        """``(L_u, L_v, L_w)`` (ft) and ``(sigma_u, sigma_v, sigma_w)`` (ft/s) at ``altitude_ft`` above ground."""
        h = float(altitude_ft)
        if h <= LOW_ALTITUDE_MAX_FT:
            return self._low_altitude(h)
        if h >= HIGH_ALTITUDE_MIN_FT:
            return self._high_altitude(h)
        f = (h - LOW_ALTITUDE_MAX_FT) / (HIGH_ALTITUDE_MIN_FT - LOW_ALTITUDE_MAX_FT)
        (l_lo, s_lo), (l_hi, s_hi) = self._low_altitude(LOW_ALTITUDE_MAX_FT), self._high_altitude(HIGH_ALTITUDE_MIN_FT)
        return (1.0 - f) * l_lo + f * l_hi, (1.0 - f) * s_lo + f * s_hi

    def _low_altitude(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        h = max(h, MIN_ALTITUDE_FT)
        d = 0.177 + 0.000823 * h
        l_uv = h / d**1.2
        sigma_w = 0.1 * TURBULENCE_W20_KT[self.intensity] * KNOT_FT_S
        sigma_uv = sigma_w / d**0.4
        return np.array([l_uv, l_uv, h]), np.array([sigma_uv, sigma_uv, sigma_w])

    def _high_altitude(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        sigma = float(np.interp(h, HIGH_ALTITUDE_GRID_FT, HIGH_ALTITUDE_SIGMA_FPS[self.intensity]))
        return np.full(3, HIGH_ALTITUDE_SCALE_FT), np.full(3, sigma)


@dataclass(frozen=True)
class _Filters:
    """The eight-state filter bank discretised at one airspeed and altitude (lower triangular: a cascade)."""

    phi: np.ndarray  # (8, 8) state transition over dt
    gamma: np.ndarray  # (8, 4) zero-order-hold input matrix (noise of variance 1/dt per channel)
    dt_s: float

    def covariance(self) -> np.ndarray:
        """The stationary state covariance of the discrete recursion."""
        p = solve_discrete_lyapunov(self.phi, self.gamma @ self.gamma.T / self.dt_s)
        return 0.5 * (p + p.T)


class TurbulenceGenerator:
    """Dryden turbulence, one row per plant step, reproducible from ``seed`` and independent of how it is chunked.

    ``advance(n, V, h)`` returns the next n steps' body-axis gusts (linear ft/s, angular rad/s), the filters
    discretised at that airspeed and altitude for the call; the filter states carry over between calls.  The
    noise is ``Generator(PCG64(seed))`` drawn step by step (four channels a row), so the same seed and plant step
    give the same noise whatever the controller's sample time, and at a fixed V and h the same gusts however the
    steps are chunked (bit for bit); when V and h change, each call holds its own.  The filters start in their stationary
    distribution at the first call's V and h (eight normals drawn first): the air is already turbulent at t = 0,
    rather than calm for the first L/V (a minute at hover).  ``span_ft`` is the wingspan b of the angular gusts
    (the vehicle's ``VehicleConfig.span_ft``: 47.5 ft for the Lift+Cruise, GUAM's ``SimIn.Model.b``).
    """

    def __init__(self, spec: DrydenSpec, seed: int, dt_s: float, span_ft: float) -> None:
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise GuamtuneInputError(f"turbulence seed must be a whole number >= 0, got {seed!r}.")
        for name, value in (("dt_s", dt_s), ("span_ft", span_ft)):
            if not (math.isfinite(value) and value > 0.0):
                raise GuamtuneInputError(f"turbulence {name} must be finite and > 0, got {value}.")
        self.spec, self.seed, self.dt_s, self.span_ft = spec, int(seed), float(dt_s), float(span_ft)
        b = self.span_ft
        c = np.zeros((6, _N_STATES))
        c[0, _U] = 1.0
        c[1, [_V1, _V2]] = _SQRT3, 1.0 - _SQRT3
        c[2, [_W1, _W2]] = _SQRT3, 1.0 - _SQRT3
        c[3, _P] = 1.0
        c[4] = math.pi / (4.0 * b) * (c[2] - np.eye(_N_STATES)[_Q])  # q_g = (w_g - lag) pi / (4 b)
        c[5] = -math.pi / (3.0 * b) * (c[1] - np.eye(_N_STATES)[_R])  # r_g = -(v_g - lag) pi / (3 b)
        self._output = c
        self._cache: tuple[tuple[float, float], _Filters] | None = None
        self.reset()

    def reset(self) -> None:
        """Back to the start of the stream: the same seed gives the same gusts again."""
        self._rng = np.random.Generator(np.random.PCG64(self.seed))
        self._state: np.ndarray | None = None

    def advance(self, n_steps: int, airspeed_fps: float, altitude_ft: float) -> tuple[np.ndarray, np.ndarray]:
        """The next ``n_steps`` gusts: linear ``(n, 3)`` body ft/s (u, v, w) and angular ``(n, 3)`` rad/s (p, q, r).

        ``airspeed_fps`` is the speed through the air (floored at ``MIN_AIRSPEED_FPS``), ``altitude_ft`` the height
        above ground; both are held over the call.  Row k is the gust over plant step k (the filter output at its
        start).  The linear gusts are the air's velocity: the aerodynamics see ``v_body - (u, v, w)_g``.  The
        angular gusts are perturbations of the air-relative rates, as the spec's signs make them: the aerodynamics
        see ``omega_body + (p, q, r)_g`` (see the module docstring).
        """
        if n_steps < 0:
            raise ValueError(f"n_steps must be >= 0, got {n_steps}")
        filters = self._filters(airspeed_fps, altitude_ft)
        if self._state is None:
            self._state = _stationary_draw(filters.covariance(), self._rng)
        noise = self._rng.standard_normal((int(n_steps), _N_NOISE)) / math.sqrt(self.dt_s)
        out = _propagate(filters.phi, filters.gamma, self._output, noise, self._state)
        return out[:, :3], out[:, 3:]

    def stationary_std(self, airspeed_fps: float, altitude_ft: float) -> tuple[np.ndarray, np.ndarray]:
        """The stream's standard deviations at a fixed V and h: linear (u, v, w) ft/s and angular (p, q, r) rad/s."""
        p = self._filters(airspeed_fps, altitude_ft).covariance()
        std = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", self._output, p, self._output), 0.0))
        return std[:3], std[3:]

    def _filters(self, airspeed_fps: float, altitude_ft: float) -> _Filters:
        if not (math.isfinite(airspeed_fps) and math.isfinite(altitude_ft)):
            raise ValueError(f"airspeed and altitude must be finite, got {airspeed_fps}, {altitude_ft}")
        key = (max(float(airspeed_fps), MIN_AIRSPEED_FPS), float(altitude_ft))
        if self._cache is None or self._cache[0] != key:
            self._cache = key, _discretise(self.spec, *key, self.span_ft, self.dt_s)
        return self._cache[1]


def _discretise(spec: DrydenSpec, v: float, h: float, b: float, dt: float) -> _Filters:
    """The filter bank's continuous state space at (V, h), held over dt (zero-order hold).

    The gains carry sqrt(pi) so that unit-intensity noise gives the spec's spectra (see the module docstring).
    States of v and w: ``x1 = k/(s+a) n``, ``x2 = a/(s+a) x1``, output ``sqrt(3) x1 + (1 - sqrt(3)) x2``
    = ``k (a + sqrt(3) s)/(s+a)^2 n``; the q and r states are first-order lags of w_g and v_g.
    """
    (l_u, l_v, l_w), (s_u, s_v, s_w) = spec.parameters(h)
    a_u, a_v, a_w = v / l_u, v / l_v, v / l_w
    a_p, a_q, a_r = math.pi * v / (4.0 * b), math.pi * v / (4.0 * b), math.pi * v / (3.0 * b)
    k_p = s_w * math.sqrt(0.8 * math.pi / v) * (math.pi / (4.0 * b)) ** (1.0 / 6.0) / l_w ** (1.0 / 3.0)
    a = np.zeros((_N_STATES, _N_STATES))
    g = np.zeros((_N_STATES, _N_NOISE))
    a[_U, _U], g[_U, 0] = -a_u, s_u * math.sqrt(2.0 * a_u)
    for first, second, lag, rate, pole, sigma, channel in ((_V1, _V2, _R, a_r, a_v, s_v, 1),
                                                          (_W1, _W2, _Q, a_q, a_w, s_w, 2)):
        a[first, first], g[first, channel] = -pole, sigma * math.sqrt(pole)
        a[second, first], a[second, second] = pole, -pole
        a[lag, first], a[lag, second], a[lag, lag] = rate * _SQRT3, rate * (1.0 - _SQRT3), -rate
    a[_P, _P], g[_P, 3] = -a_p, a_p * k_p
    m = np.zeros((_N_STATES + _N_NOISE,) * 2)
    m[:_N_STATES, :_N_STATES], m[:_N_STATES, _N_STATES:] = a, g
    e = expm(m * dt)
    phi, gamma = np.tril(e[:_N_STATES, :_N_STATES]), np.ascontiguousarray(e[:_N_STATES, _N_STATES:])
    return _Filters(phi, gamma, dt)


def _stationary_draw(covariance: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One state from N(0, covariance) (eigen-factored: the cascade's covariance is nearly singular)."""
    lam, vec = np.linalg.eigh(covariance)
    return vec @ (np.sqrt(np.maximum(lam, 0.0)) * rng.standard_normal(_N_STATES))


@njit
def _propagate(phi: np.ndarray, gamma: np.ndarray, output: np.ndarray, noise: np.ndarray,
               x: np.ndarray) -> np.ndarray:
    """``y[k] = output x[k]``, ``x[k+1] = phi x[k] + gamma n[k]`` over the rows of ``noise``; ``x`` ends as the
    final state.  One step at a time in a fixed order, so a stream computed in chunks is the same to the bit."""
    n_out, n_x = output.shape
    y = np.empty((noise.shape[0], n_out))
    nxt = np.empty(n_x)
    for k in range(noise.shape[0]):
        for i in range(n_out):
            acc = 0.0
            for j in range(n_x):
                acc += output[i, j] * x[j]
            y[k, i] = acc
        for i in range(n_x):
            acc = 0.0
            for j in range(i + 1):  # phi is lower triangular
                acc += phi[i, j] * x[j]
            for m in range(noise.shape[1]):
                acc += gamma[i, m] * noise[k, m]
            nxt[i] = acc
        x[:] = nxt
    return y


# ------------------------------------------------------------------------------------------------ wind and gusts


@dataclass(frozen=True)
class DiscreteGust:
    """A 1-cosine gust of the air mass, in NED (a property of the air, not of the vehicle's attitude).

    ``A/2 (1 - cos(2 pi (t - t0) / T))`` per axis for ``t0 <= t <= t0 + T``, zero outside: it rises from 0 to
    the amplitude A at mid-duration and back, with no step in the wind or in its rate.
    """

    start_time_s: float
    duration_s: float
    amplitude_ned_ft_s: tuple[float, float, float]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.start_time_s) and self.start_time_s >= 0.0):
            raise GuamtuneInputError(f"gust start_time_s must be a finite time >= 0, got {self.start_time_s}.")
        if not (math.isfinite(self.duration_s) and self.duration_s > 0.0):
            raise GuamtuneInputError(f"gust duration_s must be finite and > 0, got {self.duration_s}.")
        if len(self.amplitude_ned_ft_s) != 3 or not all(math.isfinite(x) for x in self.amplitude_ned_ft_s):
            raise GuamtuneInputError(f"gust amplitude_ned_ft_s must be 3 finite numbers, got "
                                     f"{self.amplitude_ned_ft_s}.")

    def ned_at(self, t_s: np.ndarray) -> np.ndarray:
        """The gust's wind (n, 3) NED ft/s at the times ``t_s`` (n,)."""
        tau = (np.atleast_1d(np.asarray(t_s, dtype=float)) - self.start_time_s) / self.duration_s
        shape = np.where((tau >= 0.0) & (tau <= 1.0), 0.5 * (1.0 - np.cos(2.0 * math.pi * tau)), 0.0)
        return shape[:, None] * np.asarray(self.amplitude_ned_ft_s)


@dataclass(frozen=True)
class WindField:
    """The deterministic wind: a steady wind plus discrete gusts, the air's velocity in NED ft/s."""

    steady_ned_ft_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gusts: tuple[DiscreteGust, ...] = ()

    def ned_at(self, t_s: np.ndarray) -> np.ndarray:
        """The wind (n, 3) NED ft/s at the times ``t_s`` (n,)."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        wind = np.tile(np.asarray(self.steady_ned_ft_s, dtype=float), (len(t), 1))
        for gust in self.gusts:
            wind += gust.ned_at(t)
        return wind
