"""What a controller knows of faults: one parameter, ``fault_knowledge``, of every controller kind.

- ``none``: told nothing (the paper's baseline RSLQR; the MPC keeps its nominal model);
- ``measured``: what the vehicle's sensors show: each rotor's effectiveness is its measured speed over its last
  command, filtered (``RotorMonitor``); the RSLQR divides its rotor commands by it, the MPC scales its model's
  columns of B (and maps the bounds) as for a declared fault, at a model refresh;
- ``estimated``: an estimator of each rotor's effectiveness from the vehicle's motion alone, with detection and
  isolation of a failed rotor (``EffectivenessEstimator``); consumed exactly as ``measured`` is;
- ``declared``: the scenario's faults as an oracle (which effector, the exact factor, start and stop times).

A rotor's ``effectiveness`` fault (at its commanded speed, a fraction of its forces) is invisible to ``measured``:
the speed is what the sensors show; ``estimated`` sees it in the motion; ``declared`` knows it as the speed gain
``sqrt(factor)`` that delivers the same forces, consumed as the estimator's is.  Surfaces are neither monitored nor estimated: near zero deflection their output over command is
ill-conditioned, and the models' surface inputs are ganged (the five physical surfaces drive four inputs).

Both monitors have ``effectiveness`` (per rotor, what the commands are divided by / B's columns scaled by: a speed
gain), ``faulted()``, ``reset()`` and ``observe(t_s, measurement, last_command, regime)``, so that a controller
consumes either the same way (``rotor_monitor``).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from guamtune.control.parameters import Parameter
from guamtune.control.tracking import lpv_state, tracked_outputs
from guamtune.errors import GuamtuneInputError
from guamtune.trim.linearize import discretize
from guamtune.trim.lpv import LPVModel
from guamtune.vehicle.config import ActuatorConfig
from guamtune.vehicle.numbering import GANG_MATRIX, PAPER_ROTOR_NAMES

FAULT_KNOWLEDGE_MODES = ("none", "measured", "estimated", "declared")
DEFAULT_FAULT_KNOWLEDGE = "measured"

#: The shared key of every controller kind's mapping.
FAULT_KNOWLEDGE = Parameter(
    "fault_knowledge", "choice", default=DEFAULT_FAULT_KNOWLEDGE, choices=FAULT_KNOWLEDGE_MODES,
    doc="what it knows of faults: none, measured (rotor speeds over commands), estimated (from the motion), "
        "declared (the scenario's, an oracle)")


def check_fault_knowledge(mode: str, where: str) -> str:
    """``mode`` when it is a fault-knowledge mode, else bad input naming ``where`` (an option or a key)."""
    if mode not in FAULT_KNOWLEDGE_MODES:
        raise GuamtuneInputError(f"{where}: must be one of {', '.join(FAULT_KNOWLEDGE_MODES)}, got '{mode}'.")
    return mode


class RotorMonitor:
    """Each rotor's effectiveness as the sensors show it: measured speed over the last command (rotors commanded
    above ``MIN_COMMAND_RAD_S`` only; the ratio clipped to [``FLOOR``, 1]), filtered by
    ``e <- (1 - GAIN) e + GAIN ratio`` (a time constant of about three samples)."""

    MIN_COMMAND_RAD_S = 10.0
    FLOOR = 0.05
    GAIN = 0.3
    #: An effectiveness within this of 1 is nominal (``faulted``): a nominal flight keeps the nominal model.
    TOLERANCE = 0.05

    def __init__(self, n_rotors: int = 9):
        self.effectiveness = np.ones(n_rotors)

    def reset(self) -> None:
        self.effectiveness[:] = 1.0

    def update(self, last_command: np.ndarray | None, measured: np.ndarray, unseen: slice | None = None) -> None:
        """Take one sample: ``last_command`` (the rotor commands of the previous sample, None at the first) and
        the measured rotor speeds now; rotors in ``unseen`` (stopped or spinning up) count as nominal."""
        if last_command is None:
            return
        n = len(self.effectiveness)
        cmd = np.asarray(last_command)[:n]
        seen = cmd > self.MIN_COMMAND_RAD_S
        if unseen is not None:
            self.effectiveness[unseen] = 1.0
            seen[unseen] = False
        ratio = np.clip(np.asarray(measured)[:n] / np.where(seen, cmd, 1.0), self.FLOOR, 1.0)
        self.effectiveness[seen] = (1.0 - self.GAIN) * self.effectiveness[seen] + self.GAIN * ratio[seen]

    def observe(self, t_s: float, measurement, last_command: np.ndarray | None, regime) -> None:
        """``update`` at a controller sample; the lift rotors are unseen while ``regime`` (a ``RotorRegimeTracker``)
        has them resting."""
        self.update(last_command, measurement.effectors, unseen=slice(0, 8) if regime.resting(t_s) else None)

    def faulted(self) -> dict[int, float]:
        """The rotors whose effectiveness is below 1 by more than ``TOLERANCE``, with it, by index."""
        low = self.effectiveness < 1.0 - self.TOLERANCE
        if not low.any():  # the usual case: every step asks
            return {}
        return {int(i): float(self.effectiveness[i]) for i in np.flatnonzero(low)}


#: The LPV state's dynamic rows (u, w, q, v, p, r): theta and phi are kinematic, rotors do not act on them.
_DYNAMIC_ROWS = np.array([0, 1, 2, 4, 5, 6])
#: The four surface inputs of the five physical surfaces' positions (least squares: exact when they are ganged).
_UNGANG = np.linalg.pinv(GANG_MATRIX)


class EffectivenessEstimator(RotorMonitor):
    """Each rotor's effectiveness (the fraction of its forces and moments it makes) from the vehicle's motion, with
    detection and isolation of one failed rotor: the ``estimated`` knowledge.

    The residual: at every sample, the measured LPV state (air-relative, as the controllers take it) against the
    one-step prediction of the controller's own model, the LPV model at the measured heading-frame velocity,
    discretised at the sample time, driven by the commands (the rotors' through the nominal acceleration limit, the
    only actuator dynamics of ideal propulsors) and the measured surface positions.  A rotor's force goes as its
    speed squared, so the model's column of B at the trim speed ``N*`` gives the rotor's whole contribution
    ``g_i = B_i N_i^2 / (2 N*_i)`` (and predicts with ``B_i (N_i^2 - N*_i^2) / (2 N*_i)`` rather than the tangent,
    which misses a sixth of a rotor's trim thrust at 1.4 times its trim speed).  A rotor making a fraction ``eta_i`` of
    its forces leaves the residual ``r = -(1 - eta_i) g_i``: linear in the loss ``theta_i = 1 - eta_i``.

    Identifiability: at hover the 8 lift rotors act on 4 axes (heave, roll, pitch, yaw), so the 8 losses cannot all
    be told apart at once; one fault at a time can (its moment signature).  Each rotor is one hypothesis, a
    least-squares fit with exponential forgetting (time constant ``MEMORY_S``) of ``r = -theta_i g_i - beta g_all``,
    ``g_all`` the lift rotors together (a common loss of lift: the model's density at sea level, a vertical gust),
    with the residual's axes weighted by ``RESIDUAL_SIGMA``.  The excitation is the manoeuvre's and the
    controller's.  A hypothesis is updated only at samples where its rotor acts (its regressor is not negligible):
    a stopped rotor's estimate and its information are frozen, not forgotten; nothing is updated while the lift
    rotors spin up (``RotorRegimeTracker.resting`` and turning: their speed lags their command).  An estimate is
    used only once its information exceeds ``MIN_INFORMATION`` (otherwise the previous one is kept: at hover the
    pusher's).

    Detection and isolation: the rotor whose hypothesis explains the largest share ``fit`` of the residual left by
    the common loss, with a loss of at least ``DETECT_LOSS`` and a ``fit`` of at least ``DETECT_FIT``, for
    ``PERSISTENCE_S`` in a row, is declared failed (latched: one failed rotor); from then on its estimate, clipped to
    [0, 1], is its effectiveness.  Consumed as the measured one is, as a speed gain: a rotor making a fraction
    ``eta`` of its forces at a speed delivers what the nominal rotor does at ``sqrt(eta)`` of it
    (``effectiveness``, no lower than ``FLOOR``); a rotor turning at ``s`` times its command makes ``s^2`` of its
    forces (``true_force_fraction``), so a scale fault reads as the measured speed ratio.
    """

    MEMORY_S = 2.0
    #: Standard deviations of the residual (ft/s^2 on u, w, v; rad/s^2 on q, p, r) in moderate Dryden turbulence at
    #: hover (the first 20 s of hover_to_60, the RSLQR): the weights of the fits.
    RESIDUAL_SIGMA = np.array([0.1, 0.4, 0.02, 0.3, 0.12, 0.02])  # u, w, q, v, p, r
    #: A rotor acts at a sample when its weighted regressor's norm exceeds this.
    MIN_EXCITATION = 0.5
    #: Information (s, weighted) of a fit before its estimate is used: on white residuals of the weights' spread, a
    #: standard error of sqrt(sample time / this) on the loss (0.03 at 0.05 s).
    MIN_INFORMATION = 50.0
    DETECT_LOSS = 0.2
    DETECT_FIT = 0.8
    PERSISTENCE_S = 1.0
    MIN_TRIM_RAD_S = 10.0  # a trim speed below this: the rotor is at rest in the model, its contribution linear

    def __init__(self, lpv: LPVModel, sample_time_s: float, n_rotors: int = 9,
                 rotor_accel_limit_rad_s2: float = ActuatorConfig().rotor_accel_limit_rad_s2):
        super().__init__(n_rotors)
        self.lpv, self.ts = lpv, float(sample_time_s)
        self.forget = 1.0 - self.ts / self.MEMORY_S
        self.max_step_rad_s = rotor_accel_limit_rad_s2 * self.ts
        self.force_fraction = np.ones(n_rotors)  # every hypothesis' estimate, frozen while not observable
        self.reset()

    def reset(self) -> None:
        n = len(self.effectiveness)
        super().reset()
        self.force_fraction[:] = 1.0
        self.info = np.zeros((n, 2, 2))  # per hypothesis [theta_i, beta]
        self.moment = np.zeros((n, 2))
        self.energy = np.zeros(n)
        self.fit = np.zeros(n)
        self.detected: int | None = None
        self.detection_time_s = math.nan
        self._candidate: tuple[int, float] | None = None
        self._prediction: tuple | None = None
        self._rotor_speed: np.ndarray | None = None
        self.history_t_s: list[float] = []
        self.history: list[np.ndarray] = []  # the applied force fractions, per sample

    def observe(self, t_s: float, measurement, last_command: np.ndarray | None, regime) -> None:
        """Take one sample: the residual of the previous sample's prediction, the fits, detection; then this
        sample's prediction (from ``last_command``: the commands applied since the previous sample)."""
        x8 = lpv_state(measurement.state, measurement.euler_rad, measurement.air_velocity_body_ft_s)
        surfaces13 = _UNGANG @ np.asarray(measurement.effectors)[9:14]
        spinning_up = regime.resting(t_s) and not regime.stopped
        if self._prediction is not None and last_command is not None and not spinning_up:
            self._learn(x8, surfaces13, np.asarray(last_command, dtype=float))
            self._detect(t_s)
        self.history_t_s.append(t_s)
        self.history.append(self.applied_force_fraction())
        vx, vz = tracked_outputs(x8)[:2]  # the model at the measured velocity, wing-borne while the rotors rest
        schedule = (regime.scheduling_speed(vx), vz, 0.0, float(measurement.altitude_ft))  # u, w, turn rate, altitude
        self._prediction = None if spinning_up else (x8, surfaces13, schedule)
        if spinning_up:
            self._rotor_speed = None

    def applied_force_fraction(self) -> np.ndarray:
        """Each rotor's effectiveness as the controller uses it: the failed rotor's estimate, 1 for the others."""
        out = np.ones(len(self.effectiveness))
        if self.detected is not None:
            out[self.detected] = self.force_fraction[self.detected]
        return out

    def on_grid(self, time_s: np.ndarray) -> np.ndarray:
        """(len(time_s), n) the applied force fractions at the times ``time_s``, each the last sample's."""
        k = np.searchsorted(np.asarray(self.history_t_s), time_s + 1e-9, side="right") - 1
        return np.asarray(self.history)[np.maximum(k, 0)]

    def _model(self, schedule: tuple[float, ...]):
        at = self.lpv.weights(*schedule)
        Ad, Bd = discretize(at.interpolate(self.lpv.A), at.interpolate(self.lpv.B), self.ts)
        return Ad, Bd, at.interpolate(self.lpv.x_trim), at.interpolate(self.lpv.u_trim)

    def residual(self, x0: np.ndarray, surfaces0: np.ndarray, schedule: tuple[float, ...], command: np.ndarray,
                 x1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The weighted residual (6,) of ``x1`` against the prediction from ``x0`` over one sample (the LPV model at
        ``schedule``: heading-frame u, w[, turn rate, altitude]), and each rotor's weighted contribution (6, 9), in accelerations (per
        second of the sample)."""
        Ad, Bd, x_trim, u_trim = self._model(schedule)
        n = len(self.effectiveness)
        speed = np.clip(command[:n], self._rotor_speed - self.max_step_rad_s, self._rotor_speed + self.max_step_rad_s) \
            if self._rotor_speed is not None else command[:n]
        self._rotor_speed = speed
        pred = x_trim + Ad @ (x0 - x_trim) + Bd[:, n:] @ (surfaces0 - u_trim[n:])
        turning = u_trim[:n] > self.MIN_TRIM_RAD_S
        k = Bd[:, :n] / np.where(turning, 2.0 * u_trim[:n], 1.0)
        pred += np.where(turning, k * (speed**2 - u_trim[:n]**2), Bd[:, :n] * (speed - u_trim[:n])).sum(axis=1)
        contribution = np.where(turning, k * speed**2, 0.0)
        scale = self.RESIDUAL_SIGMA * self.ts
        return (x1 - pred)[_DYNAMIC_ROWS] / scale, contribution[_DYNAMIC_ROWS] / scale[:, None]

    def _learn(self, x1: np.ndarray, surfaces1: np.ndarray, command: np.ndarray) -> None:
        x0, surfaces0, schedule = self._prediction
        r, g = self.residual(x0, 0.5 * (surfaces0 + surfaces1), schedule, command, x1)
        g_all = g[:, :8].sum(axis=1)
        acts = np.linalg.norm(g, axis=0) > self.MIN_EXCITATION
        cross = g.T @ g_all
        sample = np.empty((len(cross), 2, 2))
        sample[:, 0, 0], sample[:, 1, 1] = (g * g).sum(axis=0), g_all @ g_all
        sample[:, 0, 1] = sample[:, 1, 0] = cross
        f, ts = self.forget, self.ts
        self.info[acts] = f * self.info[acts] + ts * sample[acts]
        self.moment[acts] = f * self.moment[acts] - ts * np.c_[g.T @ r, np.full(len(cross), g_all @ r)][acts]
        self.energy[acts] = f * self.energy[acts] + ts * (r @ r)
        theta, information, self.fit[:] = self.solve(self.info, self.moment, self.energy)
        used = information >= self.MIN_INFORMATION
        self.force_fraction[used] = np.clip(1.0 - theta[used], 0.0, 1.0)

    @staticmethod
    def solve(info: np.ndarray, moment: np.ndarray, energy: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The hypotheses' fits (``info`` (..., 2, 2), ``moment`` (..., 2), ``energy`` (...)): the loss ``theta``, its
        information (that of theta with the common loss eliminated), and the share of the residual energy left by
        the common loss alone that the rotor explains."""
        ridge = 1e-9 * np.maximum(info[..., 0, 0] + info[..., 1, 1], 1e-12)
        s00, s01, s11 = info[..., 0, 0] + ridge, info[..., 0, 1], info[..., 1, 1] + ridge
        m0, m1 = moment[..., 0], moment[..., 1]
        det = s00 * s11 - s01**2
        theta, beta = (m0 * s11 - s01 * m1) / det, (s00 * m1 - s01 * m0) / det
        common = m1**2 / s11
        left = energy - common
        fit = np.where(left > 0.0, (m0 * theta + m1 * beta - common) / np.where(left > 0.0, left, 1.0), 0.0)
        return theta, det / s11, fit

    def _detect(self, t_s: float) -> None:
        if self.detected is None:
            loss = 1.0 - self.force_fraction
            ok = (loss >= self.DETECT_LOSS) & (self.fit >= self.DETECT_FIT)
            if not ok.any():
                self._candidate = None
            else:
                best = int(np.argmax(np.where(ok, self.fit, -np.inf)))
                if self._candidate is None or self._candidate[0] != best:
                    self._candidate = (best, t_s)
                elif t_s - self._candidate[1] >= self.PERSISTENCE_S - 1e-9:
                    self.detected, self.detection_time_s = best, t_s
        eta = self.applied_force_fraction()
        self.effectiveness[:] = np.maximum(np.sqrt(eta), self.FLOOR)

    def metrics(self, faults: Sequence[Any]) -> dict[str, Any]:
        """The estimator's record of a flight against the scenario's ``faults`` (``Fault``): the isolated rotor
        ("" none), the detection time and delay after the first rotor fault's start (-1: none), each rotor's final
        effectiveness as used, and the error of that against the truth (``true_force_fraction``) at the end and RMS
        from the detection on (over every rotor: a false isolation counts)."""
        truth = true_force_fraction(faults, len(self.effectiveness))
        starts = [f.start_time_s for f in faults if f.effector in PAPER_ROTOR_NAMES]
        detected = self.detected is not None
        out: dict[str, Any] = {
            "estimator_isolated_rotor": PAPER_ROTOR_NAMES[self.detected] if detected else "",
            "estimator_detection_time_s": float(self.detection_time_s) if detected else -1.0,
            "estimator_detection_delay_s": (float(self.detection_time_s - min(starts)) if detected and starts
                                            else -1.0),
        }
        final = self.applied_force_fraction()
        for name, value in zip(PAPER_ROTOR_NAMES, final):
            out[f"estimator_effectiveness_{name}"] = float(value)
        out["estimator_final_error"] = float(np.max(np.abs(final - truth)))
        t = np.asarray(self.history_t_s)
        after = t >= self.detection_time_s if detected else np.zeros(len(t), dtype=bool)
        err = np.abs(np.asarray(self.history)[after] - truth).max(axis=1) if after.any() else np.zeros(0)
        out["estimator_rms_error_after_detection"] = float(np.sqrt(np.mean(err**2))) if err.size else -1.0
        return out


def true_force_fraction(faults: Sequence[Any], n_rotors: int = 9) -> np.ndarray:
    """Each rotor's fraction of its forces under the scenario's ``faults`` at their end (for the estimator's error):
    ``effectiveness`` its factor, ``scale`` and ``prescale`` its factor squared (force goes as speed squared),
    other kinds and healthy rotors 1."""
    out = np.ones(n_rotors)
    for f in faults:
        if f.effector in PAPER_ROTOR_NAMES[:n_rotors]:
            i = PAPER_ROTOR_NAMES.index(f.effector)
            if f.kind == "effectiveness":
                out[i] *= f.factor
            elif f.kind in ("scale", "prescale"):
                out[i] *= min(f.factor, 1.0) ** 2
    return out


def rotor_monitor(mode: str, lpv: LPVModel, sample_time_s: float) -> RotorMonitor | None:
    """What watches the rotors for fault knowledge ``mode``: the sensors (``measured``), the estimator
    (``estimated``), nothing otherwise."""
    if mode == "measured":
        return RotorMonitor()
    if mode == "estimated":
        return EffectivenessEstimator(lpv, sample_time_s)
    return None
