"""Scenario sets of a bounds file: named lists of flights, sampled deterministically, split into train and validate.

A set (the bounds file's ``sets:`` list) is scenario files flown as they are and/or seeded variations of base
scenarios::

    - name: robust
      seed: 11                          # the variations are those of this seed, and of nothing else
      base: [../scenarios/hover_to_60.yaml, ../scenarios/all_regime.yaml]   # one drawn per variation
      vehicle: [polynomial, buildup]    # one drawn per variation (absent: the base's own)
      faults:      {probability, effectors: [..], kinds: [scale|prescale|stuck], factor: [lo, hi],
                    start_time_s: [lo, hi]}          # one fault on an effector drawn from the list
      wind:        {probability, speed_ft_s: [lo, hi], direction_deg: [lo, hi]}   # steady, horizontal, "from"
      turbulence:  {probability, intensities: [light|moderate|severe], seeds: [lo, hi]}
      initial_altitude_ft: [lo, hi]     # the whole flight moved up or down to start there (absent: the base's)
      train:    {count: 16, files: [..]}
      validate: {count: 16, files: [..]}

Each split's flights are named ``<set>/<split>/<NNN>`` (files first, then variations).  The variations of
the train split are drawn first from the seed's stream, then those of the validate split, so that changing
the validate count leaves the train flights as they were.  A variation drawn twice (in either split) is drawn
again: the splits share no flight by construction, and ``load`` asserts it (a file in both splits is an error).
A flight's ``sha256`` (its base file's content and its variation) is its fingerprint: a resumed search must
fly the same flights.

Aggregates (``AGGREGATES``) turn a metric's values over a split's flights into one number: ``max``, ``min``,
``mean``, ``quantile(q)`` (numpy's linear quantile) and ``cvar(alpha)`` (the mean of the worst
``ceil((1 - alpha) n)`` values, the largest: the metrics are minimised).
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Sequence

import numpy as np

from guamtune.io.strict_yaml import REQUIRED, Section, describe

SPLITS = ("train", "validate")
VEHICLES = ("polynomial", "buildup")
#: Fault kinds a set draws (those without values to choose besides a factor).
SET_FAULT_KINDS = ("scale", "prescale", "stuck")
MAX_DRAWS = 1000
SET_KEYS = ("name", "seed", "base", "vehicle", "faults", "wind", "turbulence", "initial_altitude_ft", "train",
            "validate")
_AGGREGATE = re.compile(r"^(max|min|mean)$|^(quantile|cvar)\(\s*([0-9.eE+-]+)\s*\)$")


@dataclass(frozen=True)
class Variation:
    """What a flight changes in its base scenario (None: the base's own)."""

    aero: str | None = None
    fault: tuple[str, str, float, float] | None = None  # effector, kind, factor, start_time_s
    wind_ned_ft_s: tuple[float, float, float] | None = None
    turbulence: tuple[str, int] | None = None  # intensity, seed
    altitude_ft: float | None = None  # initial altitude: the reference shifted vertically with it


@dataclass(frozen=True)
class Flight:
    """One flight of a set: its name, base scenario file, variation and fingerprint."""

    name: str
    path: Path
    sha256: str
    variation: Variation = Variation()


@dataclass(frozen=True)
class ScenarioSet:
    """A named set: its train and validate flights, and how many train flights may fail (0: all complete)."""

    name: str
    train: tuple[Flight, ...]
    validate: tuple[Flight, ...]
    max_failures: int = 0

    def split(self, split: str) -> tuple[Flight, ...]:
        return self.train if split == "train" else self.validate


def materialise(base, variation: Variation):
    """The in-memory scenario of a variation of ``base`` (a loaded ``Scenario``)."""
    from guamtune.scenario.scenario import Turbulence
    from guamtune.simulation.effectors import Fault

    sc = base
    if variation.aero is not None:
        sc = replace(sc, vehicle=replace(sc.vehicle, aero=variation.aero))
    if variation.fault is not None:
        effector, kind, factor, start = variation.fault
        fault = Fault(effector=effector, kind=kind, start_time_s=min(start, sc.duration_s),
                      **({} if kind == "stuck" else {"factor": factor}))
        sc = replace(sc, faults=tuple(f for f in sc.faults if (f.effector, f.kind) != (effector, kind)) + (fault,))
    if variation.altitude_ft is not None:
        sc = _at_altitude(sc, variation.altitude_ft)
    wind = sc.wind
    if variation.wind_ned_ft_s is not None:
        wind = replace(wind, steady_ned_ft_s=variation.wind_ned_ft_s)
    if variation.turbulence is not None:
        wind = replace(wind, turbulence=Turbulence(intensity=variation.turbulence[0], seed=variation.turbulence[1]))
    return replace(sc, wind=wind) if wind is not sc.wind else sc


def _at_altitude(sc, altitude_ft: float):
    """``sc`` moved vertically to start at ``altitude_ft``: its initial condition and its whole reference."""
    from scipy.interpolate import PPoly

    down_ft = sc.initial.altitude_ft - altitude_ft  # NED: up is negative down
    table = sc.trajectory.table
    c = table.c.copy()
    c[-1, :, 2] += down_ft  # the constant term of the down position
    trajectory = replace(sc.trajectory, table=PPoly(c, table.x, extrapolate=table.extrapolate))
    return replace(sc, initial=replace(sc.initial, altitude_ft=altitude_ft), trajectory=trajectory)


def flight_scenario(flight: Flight, cache: dict[Path, object] | None = None):
    """The scenario a flight flies, named by the flight (``cache``: loaded base scenarios by path)."""
    from guamtune.scenario.scenario import load_scenario

    cache = {} if cache is None else cache
    if flight.path not in cache:
        cache[flight.path] = load_scenario(flight.path)
    return replace(materialise(cache[flight.path], flight.variation), name=flight.name)


def _fingerprint(file_sha: str, variation: Variation) -> str:
    text = json.dumps([file_sha, asdict(variation)], sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _range(sec: Section, key: str, lo: float, hi: float, default=REQUIRED) -> tuple[float, float]:
    value = sec.raw(key, default)
    if value is default and default is not REQUIRED:
        return value
    if not isinstance(value, list) or len(value) != 2:
        sec.fail(key, f"must be a range [low, high], got {describe(value)}")
    a, b = (sec.check_number(f"{key}[{i}]", v, lo=lo, hi=hi) for i, v in enumerate(value))
    if a > b:
        sec.fail(key, f"low ({a:g}) must not exceed high ({b:g})")
    return a, b


def _choices(sec: Section, key: str, allowed: Sequence[str], default=REQUIRED) -> tuple[str, ...]:
    value = sec.raw(key, default)
    if value is default and default is not REQUIRED:
        return value
    if not isinstance(value, list) or not value:
        sec.fail(key, f"must be a non-empty list of {', '.join(allowed)}, got {describe(value)}")
    for i, v in enumerate(value):
        if v not in allowed:
            sec.fail(f"{key}[{i}]", f"must be one of {', '.join(allowed)}, got {describe(v)}")
    return tuple(value)


def _files(sec: Section, key: str) -> list[tuple[Path, str]]:
    value = sec.raw(key, [])
    if not isinstance(value, list):
        sec.fail(key, f"must be a list of scenario files, got {describe(value)}")
    out = []
    for i, entry in enumerate(value):
        p = sec.doc.resolve(entry) if isinstance(entry, str) else None
        if p is None or not p.is_file():
            sec.fail(f"{key}[{i}]", f"must be a scenario file (relative to the bounds file), got {describe(entry)}")
        from guamtune.scenario.scenario import load_scenario

        load_scenario(p)  # its own errors, before anything flies
        out.append((p.resolve(), hashlib.sha256(p.read_bytes()).hexdigest()))
    return out


class _Sampler:
    """The seeded draws of one set's variations (see the module docstring)."""

    def __init__(self, sec: Section) -> None:
        from guamtune.simulation.effectors import PHYSICAL_EFFECTOR_NAMES
        from guamtune.simulation.weather import TURBULENCE_INTENSITIES

        self.rng = np.random.default_rng(sec.integer("seed", REQUIRED, lo=0, hi=2**32 - 1))
        self.bases = _files(sec, "base")
        self.vehicles = _choices(sec, "vehicle", VEHICLES, None)
        self.fault = self.wind = self.turbulence = None
        self.altitude = _range(sec, "initial_altitude_ft", 0.0, 30000.0, None)
        if sec.has("faults"):
            f = sec.section("faults")
            self.fault = (f.number("probability", 1.0, lo=0.0, hi=1.0),
                          _choices(f, "effectors", PHYSICAL_EFFECTOR_NAMES), _choices(f, "kinds", SET_FAULT_KINDS),
                          _range(f, "factor", 0.0, 10.0, (1.0, 1.0)), _range(f, "start_time_s", 0.0, 7200.0))
            f.done()
        if sec.has("wind"):
            w = sec.section("wind")
            self.wind = (w.number("probability", 1.0, lo=0.0, hi=1.0), _range(w, "speed_ft_s", 0.0, 150.0),
                         _range(w, "direction_deg", -360.0, 360.0, (0.0, 360.0)))
            w.done()
        if sec.has("turbulence"):
            t = sec.section("turbulence")
            seeds = _range(t, "seeds", 0, 2**31 - 1, (0, 1000))
            self.turbulence = (t.number("probability", 1.0, lo=0.0, hi=1.0),
                               _choices(t, "intensities", TURBULENCE_INTENSITIES), (int(seeds[0]), int(seeds[1])))
            t.done()

    def _pick(self, items: Sequence):
        return items[int(self.rng.integers(len(items)))]

    def _uniform(self, lo_hi: tuple[float, float]) -> float:
        return round(float(self.rng.uniform(*lo_hi)), 3)

    def draw(self) -> tuple[Path, str, Variation]:
        path, sha = self._pick(self.bases)
        aero = self._pick(self.vehicles) if self.vehicles else None
        fault = wind = turbulence = None
        if self.fault is not None and self.rng.random() < self.fault[0]:
            _, effectors, kinds, factor, start = self.fault
            fault = (self._pick(effectors), self._pick(kinds), self._uniform(factor), self._uniform(start))
        if self.wind is not None and self.rng.random() < self.wind[0]:
            speed, direction = self._uniform(self.wind[1]), math.radians(self._uniform(self.wind[2]))
            # a wind from ``direction`` blows towards direction + 180 deg
            wind = (round(-speed * math.cos(direction), 3), round(-speed * math.sin(direction), 3), 0.0)
        if self.turbulence is not None and self.rng.random() < self.turbulence[0]:
            lo, hi = self.turbulence[2]
            turbulence = (self._pick(self.turbulence[1]), int(self.rng.integers(lo, hi + 1)))
        altitude = self._uniform(self.altitude) if self.altitude is not None else None
        return path, sha, Variation(aero, fault, wind, turbulence, altitude)


def load_set(sec: Section) -> ScenarioSet:
    """One entry of a bounds file's ``sets`` (strictly read; ``GuamtuneInputError`` naming the file and key)."""
    name = sec.text("name")
    if not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", name):
        sec.fail("name", f"must be a name of letters, digits and underscores, got {describe(name)}")
    sampler = _Sampler(sec) if sec.has("base") else None
    seen: dict[str, str] = {}  # fingerprint -> split
    splits: dict[str, tuple[Flight, ...]] = {}
    for split in SPLITS:
        s = sec.section(split, required=True)
        files = _files(s, "files")
        count = s.integer("count", 0, lo=0, hi=100000)
        s.done(("files", "count"))
        if count and sampler is None:
            s.fail("count", "draws variations of the set's base scenarios, but the set has no 'base'")
        if not files and not count:
            s.fail("count", "the split has no flight: give files, or a count of variations")
        flights = []
        for p, sha in files:
            fp = _fingerprint(sha, Variation())
            if fp in seen:
                s.fail("files", f"{p} is listed twice in the set" if seen[fp] == split else
                       f"{p} is in both splits: train and validate must share no flight")
            seen[fp] = split
            flights.append(Flight(f"{name}/{split}/{len(flights):03d}", p, fp))
        for _ in range(count):
            for _attempt in range(MAX_DRAWS):
                path, sha, variation = sampler.draw()
                fp = _fingerprint(sha, variation)
                if fp not in seen:
                    break
            else:
                s.fail("count", f"the set's ranges give fewer than {count} different variations")
            seen[fp] = split
            flights.append(Flight(f"{name}/{split}/{len(flights):03d}", path, fp, variation))
        splits[split] = tuple(flights)
    if sampler is not None and sampler.altitude is not None:
        _check_altitudes(sec, splits)
    train_fp, validate_fp = ({f.sha256 for f in splits[s]} for s in SPLITS)
    assert not train_fp & validate_fp, "the splits of a set share a flight"
    sec.done(SET_KEYS)
    return ScenarioSet(name, splits["train"], splits["validate"])


def _check_altitudes(sec: Section, splits: dict[str, tuple[Flight, ...]]) -> None:
    """Every flight moved to its initial altitude keeps its reference above its abort altitude."""
    bases: dict[Path, object] = {}
    for flights in splits.values():
        for f in flights:
            if f.variation.altitude_ft is None:
                continue
            sc = flight_scenario(f, bases)
            t = np.linspace(0.0, sc.trajectory.duration_s, 200)
            lowest = float(np.min(-sc.trajectory.position_ned_ft(t)[:, 2]))
            if lowest <= sc.abort.min_altitude_ft:
                sec.fail("initial_altitude_ft", f"takes {f.name} ({f.path.name} from {f.variation.altitude_ft:g} ft) "
                         f"down to {lowest:.0f} ft, below its abort.min_altitude_ft ({sc.abort.min_altitude_ft:g})")


# ------------------------------------------------------------------------------------------------ aggregates


def check_aggregate(sec: Section, key: str = "aggregate") -> str:
    """An aggregate's text, checked: ``max``, ``min``, ``mean``, ``quantile(q)`` (0 <= q <= 1), ``cvar(alpha)``
    (0 <= alpha < 1)."""
    text = sec.text(key, "max").replace(" ", "")
    m = _AGGREGATE.match(text)
    if not m:
        sec.fail(key, f"must be max, min, mean, quantile(q) or cvar(alpha), got {describe(text)}")
    if m.group(2):
        try:
            q = float(m.group(3))
        except ValueError:
            q = -1.0
        if not 0.0 <= q <= (1.0 if m.group(2) == "quantile" else 0.999999):
            sec.fail(key, f"{m.group(2)}'s argument must be in [0, 1{']' if m.group(2) == 'quantile' else ')'}, "
                          f"got {m.group(3)}")
    return text


def aggregate(text: str, values: Sequence[float]) -> float:
    """The aggregate ``text`` (see ``check_aggregate``) of ``values`` (at least one)."""
    x = np.asarray(values, dtype=float)
    if len(x) == 0:
        raise ValueError("no value to aggregate")
    m = _AGGREGATE.match(text.replace(" ", ""))
    if m is None:
        raise ValueError(f"unknown aggregate {text!r}")
    if m.group(1):
        return float({"max": np.max, "min": np.min, "mean": np.mean}[m.group(1)](x))
    q = float(m.group(3))
    if m.group(2) == "quantile":
        return float(np.quantile(x, q))
    worst = np.sort(x)[::-1][: max(1, math.ceil((1.0 - q) * len(x) - 1e-9))]
    return float(worst.mean())
