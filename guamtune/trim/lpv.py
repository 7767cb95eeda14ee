"""The LPV model of the vehicle: trims and linear models on a grid of scheduling parameters, interpolated.

The scheduling parameter ``p = (u_fps, w_fps, turn_rate_rps, altitude_ft)`` is the heading-frame velocity of the
trim through the air (GUAM's trim-table grid), the turn rate and the altitude (the trim's density and speed of
sound are the standard atmosphere's there).  ``LPVModel.weights(p)`` gives the grid points around ``p`` and
their multilinear weights, with which the controllers schedule the model and their gains; ``LPVModel.at(p)``
interpolates with them ``A, B, C, D``, the trim state and the trim effectors.  The default grid resolves the
rotor regime (``guamtune.vehicle.regime``): points every 2.5 ft/s across the fade band and on both sides of its
edges, and one exactly at the rotor stop, so that a scheduling point above the band only uses grid points with
the rotors stopped.  Its climb rates reach 13 ft/s up and down (NASA's long flights climb and descend at up to
13 ft/s).  Its altitudes are sea level and 5,000 ft (measured on the polynomial model, ``A`` and ``B`` in the paper's
normalised variables): from sea level to 2,500 ft the models change by 3% (``A``, the damping) and, wing-borne, 8%
(``B``, the dynamic pressure; NASA's rotor-borne schedules are forces, not coefficients, and barely see the
density), and the midpoint of the sea-level and 5,000 ft models is within 0.6% of a linearisation at 2,500 ft
(density is nearly linear in altitude), except from 140 to 162.5 ft/s: there, at altitude, the wing nears its lift
limit before the rotor stop and the trims change branch with altitude (rotors recruited, flap) in steps that a
finer altitude spacing would not follow either.  So a third altitude (half as many trims again) would buy little.
Above 5,000 ft the models are those of 5,000 ft.  A built model is cached on disk under a key that changes with
the vehicle, the grid, the trim schedule, the linearisation method and the code that makes the model
(``MODEL_MODULES``).
"""

from __future__ import annotations

import bisect
import hashlib
import importlib
import inspect
import json
import math
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable, Mapping

import numpy as np

from guamtune.simulation.plant import Plant
from guamtune.trim.linearize import LinearModel, linearize
from guamtune.trim.equilibrium import TrimResult, TrimSchedule, trim
from guamtune.vehicle.base import Vehicle

LPV_FORMAT_VERSION = "2"  # 2: the altitude axis
#: The modules whose code makes an LPV model besides the vehicle's own (whose fingerprint covers its kernels and
#: data): the trim problem and its cost, the linearisation, the build here, the scale factors of the finite
#: differences (the envelope) and the unit conversions, and the plant's facade and equations of motion (its kernels).
MODEL_MODULES = (
    "guamtune.trim.equilibrium",
    "guamtune.trim.linearize",
    "guamtune.trim.lpv",
    "guamtune.units",
    "guamtune.vehicle.envelope",
    "guamtune.vehicle.regime",
    "guamtune.simulation.plant",
    "guamtune.simulation.plant_kernels",
)


def default_airspeeds(schedule: TrimSchedule = TrimSchedule()) -> tuple[float, ...]:
    """0 to 220 ft/s every 5 ft/s, every 2.5 ft/s from 2.5 ft/s below the rotors' fade band to 2.5 ft/s above
    its end (the rotor stop), and the hover's end and the restart speed.

    5 ft/s (not 10) because the polynomial model's branches (the pusher's 750 RPM edge, the surfaces'
    authority growing with dynamic pressure near hover) make the linear models vary fast with speed; 2.5 ft/s
    in the band, where the trims leave the rotors for the wing.
    """
    regime = schedule.regime
    speeds = set(np.arange(0.0, 220.0 + 1e-9, 5.0).tolist())
    speeds.update(np.arange(regime.fade_start_fps - 2.5, regime.fade_end_fps + 2.5 + 1e-9, 2.5).tolist())
    speeds.update((regime.hover_end_fps, regime.restart_fps, regime.fade_end_fps))
    return tuple(sorted(speeds))


@dataclass(frozen=True)
class LPVGrid:
    """Grid of the scheduling parameters; heading-frame ``w`` positive down (GUAM's -7.5 climbs, 11.7 descends)."""

    u_fps: tuple[float, ...] = field(default_factory=default_airspeeds)
    w_fps: tuple[float, ...] = (-13.0, -7.5, -3.75, 0.0, 5.85, 11.7, 13.0)
    turn_rate_rps: tuple[float, ...] = (0.0,)
    altitude_ft: tuple[float, ...] = (0.0, 5000.0)

    @property
    def shape(self) -> tuple[int, int, int, int]:
        return (len(self.u_fps), len(self.w_fps), len(self.turn_rate_rps), len(self.altitude_ft))

    @property
    def size(self) -> int:
        """The number of grid points (trims)."""
        return math.prod(self.shape)


def _axis_weights(axis: tuple[float, ...], value: float) -> list[tuple[int, float]]:
    """Linear interpolation weights on one axis; outside it, the nearest edge."""
    if len(axis) == 1 or value <= axis[0]:
        return [(0, 1.0)]
    if value >= axis[-1]:
        return [(len(axis) - 1, 1.0)]
    i = bisect.bisect_right(axis, value) - 1
    t = (value - axis[i]) / (axis[i + 1] - axis[i])
    return [(i, 1.0 - t), (i + 1, t)]


@dataclass(frozen=True)
class ScheduleWeights:
    """Multilinear interpolation on an ``LPVGrid``: the grid points around a scheduling point (``indices``,
    ``(i_u, i_w, i_turn, i_alt)``) and their weights, which sum to 1 (zero weights left out)."""

    indices: tuple[tuple[int, int, int, int], ...]
    weights: tuple[float, ...]

    @classmethod
    def on(cls, grid: LPVGrid, u_fps: float, w_fps: float, turn_rate_rps: float,
           altitude_ft: float = 0.0) -> "ScheduleWeights":
        on_w = _axis_weights(grid.w_fps, w_fps)  # each axis once (every step asks: the controllers schedule on it)
        on_turn = _axis_weights(grid.turn_rate_rps, turn_rate_rps)
        on_alt = _axis_weights(grid.altitude_ft, altitude_ft)
        cells = [((iu, iw, it, ia), wu * ww * wt * wa) for iu, wu in _axis_weights(grid.u_fps, u_fps)
                 for iw, ww in on_w for it, wt in on_turn for ia, wa in on_alt]
        kept = [cell for cell in cells if cell[1] > 0.0]
        return cls(tuple(index for index, _ in kept), tuple(weight for _, weight in kept))

    def interpolate(self, arr: np.ndarray) -> np.ndarray:
        """``sum weight * arr[index]``: the scheduled value of ``arr``, an array indexed like the grid
        (``[i_u, i_w, i_turn, i_alt, ...]``)."""
        out = self.weights[0] * arr[self.indices[0]]
        for idx, wt in zip(self.indices[1:], self.weights[1:]):
            out += wt * arr[idx]
        return out


@dataclass(frozen=True)
class LPVModel:
    """Linear models on a grid; arrays indexed ``[i_u, i_w, i_turn, i_alt, ...]``."""

    grid: LPVGrid
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    x_trim: np.ndarray
    u_trim: np.ndarray
    residual: np.ndarray
    success: np.ndarray
    key: str

    def weights(self, u_fps: float, w_fps: float = 0.0, turn_rate_rps: float = 0.0,
                altitude_ft: float = 0.0) -> ScheduleWeights:
        """The grid points around ``p`` and their multilinear weights; outside the grid the nearest edge.

        ``.interpolate(arr)`` schedules any array indexed like the grid (the model's, or gains designed on it).
        """
        return ScheduleWeights.on(self.grid, u_fps, w_fps, turn_rate_rps, altitude_ft)

    def turning_speed_limit_fps(self, min_rotor_rad_s: float = 1.0) -> float:
        """The highest grid speed up to which every trim has its lift rotors turning (every ``w``, turn rate and
        altitude): scheduled no faster while the rotors turn, a controller never interpolates across the stop."""
        turning = np.max(self.u_trim[..., :8], axis=-1) > min_rotor_rad_s
        turning = turning.reshape(turning.shape[0], -1).all(axis=1)
        n = len(turning) if turning.all() else int(np.argmin(turning))
        return float(self.grid.u_fps[max(n - 1, 0)])

    def at(self, u_fps: float, w_fps: float = 0.0, turn_rate_rps: float = 0.0, altitude_ft: float = 0.0) -> LinearModel:
        """The model interpolated at ``p``; outside the grid the nearest edge is used."""
        wts = self.weights(u_fps, w_fps, turn_rate_rps, altitude_ft)
        return LinearModel(A=wts.interpolate(self.A), B=wts.interpolate(self.B), C=wts.interpolate(self.C),
                           D=wts.interpolate(self.D), x_trim=wts.interpolate(self.x_trim),
                           u_trim=wts.interpolate(self.u_trim))

    def save(self, path: str | os.PathLike[str]) -> None:
        np.savez_compressed(
            path, A=self.A, B=self.B, C=self.C, D=self.D, x_trim=self.x_trim, u_trim=self.u_trim,
            residual=self.residual, success=self.success, key=np.array(self.key),
            grid=np.array(json.dumps(asdict(self.grid))),
        )

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> "LPVModel":
        with np.load(path) as data:
            g = json.loads(str(data["grid"]))
            grid = LPVGrid(**{k: tuple(v) for k, v in g.items()})
            return cls(grid=grid, A=data["A"], B=data["B"], C=data["C"], D=data["D"], x_trim=data["x_trim"],
                       u_trim=data["u_trim"], residual=data["residual"], success=data["success"], key=str(data["key"]))


def model_sources() -> dict[str, str]:
    """The source text of each of ``MODEL_MODULES``, by module name."""
    return {name: inspect.getsource(importlib.import_module(name)) for name in MODEL_MODULES}


def lpv_key(
    vehicle: Vehicle, grid: LPVGrid, schedule: TrimSchedule, method: str, sources: Mapping[str, str] | None = None
) -> str:
    """Cache key: changes with the vehicle, the grid, the trim schedule, the linearisation method or the code.

    ``sources`` (module name to source text) defaults to ``model_sources()``; given, it lets a test see the key
    of changed code without building a model.
    """
    texts = model_sources() if sources is None else sources
    h = hashlib.sha256()
    h.update(vehicle.fingerprint.encode())
    h.update(json.dumps(asdict(grid), sort_keys=True).encode())
    h.update(json.dumps(asdict(schedule), sort_keys=True).encode())
    h.update(method.encode())
    h.update(json.dumps(texts, sort_keys=True).encode())
    h.update(LPV_FORMAT_VERSION.encode())
    return h.hexdigest()[:16]


def build_lpv(
    vehicle: Vehicle,
    grid: LPVGrid = LPVGrid(),
    schedule: TrimSchedule = TrimSchedule(),
    method: str = "central",
    progress: Callable[[int, int, TrimResult], None] | None = None,
) -> LPVModel:
    """Trim (at the standard atmosphere of each altitude) and linearise at every grid point, marching in speed so
    each trim seeds the next.

    A grid point without an equilibrium keeps ``success=False`` and its residual, and takes the linear
    model of its nearest converged neighbour in speed, so that interpolation stays defined.
    """
    plant = Plant(vehicle)
    shape = grid.shape
    A = np.zeros(shape + (8, 8))
    B = np.zeros(shape + (8, 13))
    C = np.zeros(shape + (8, 8))
    D = np.zeros(shape + (8, 13))
    X = np.zeros(shape + (8,))
    U = np.zeros(shape + (13,))
    res = np.zeros(shape)
    ok = np.zeros(shape, dtype=bool)
    done = 0
    for ia, alt in enumerate(grid.altitude_ft):
        for iw, w in enumerate(grid.w_fps):
            for it, turn in enumerate(grid.turn_rate_rps):
                seed = None
                for iu, u in enumerate(grid.u_fps):
                    result = trim(vehicle, u, w, turn, altitude_ft=alt, schedule=schedule, initial=seed, plant=plant)
                    idx = (iu, iw, it, ia)
                    res[idx] = result.residual
                    ok[idx] = result.success
                    if result.success:
                        seed = result
                        lm = linearize(plant, result, method)
                        A[idx], B[idx], C[idx], D[idx], X[idx], U[idx] = lm.A, lm.B, lm.C, lm.D, lm.x_trim, lm.u_trim
                    done += 1
                    if progress is not None:
                        progress(done, grid.size, result)
                line = (slice(None), iw, it, ia)
                _fill_failed(ok[line], (A[line], B[line], C[line], D[line], X[line], U[line]))
    return LPVModel(grid=grid, A=A, B=B, C=C, D=D, x_trim=X, u_trim=U, residual=res, success=ok,
                    key=lpv_key(vehicle, grid, schedule, method))


def _fill_failed(ok: np.ndarray, arrays: tuple[np.ndarray, ...]) -> None:
    good = np.flatnonzero(ok)
    if good.size == 0:
        return
    for i in np.flatnonzero(~ok):
        j = good[np.argmin(np.abs(good - i))]
        for arr in arrays:
            arr[i] = arr[j]


def default_cache_dir() -> Path:
    from guamtune._jit import cache_dir

    return cache_dir() / "lpv"


def load_or_build_lpv(
    vehicle: Vehicle,
    grid: LPVGrid = LPVGrid(),
    schedule: TrimSchedule = TrimSchedule(),
    method: str = "central",
    cache_dir: str | os.PathLike[str] | None = None,
    progress: Callable[[int, int, TrimResult], None] | None = None,
) -> tuple[LPVModel, Path, bool]:
    """The cached model for this key if there is one, else build and cache it: ``(model, path, from_cache)``."""
    folder = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    key = lpv_key(vehicle, grid, schedule, method)
    path = folder / f"lpv_{vehicle.aero}_{key}.npz"
    if path.is_file():
        return LPVModel.load(path), path, True
    model = build_lpv(vehicle, grid, schedule, method, progress)
    folder.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.stem + f".tmp{os.getpid()}.npz")
    model.save(tmp)
    os.replace(tmp, path)
    return model, path, False
