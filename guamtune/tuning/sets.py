"""Scenario sets of a bounds file: named lists of flights, sampled deterministically, split into train and validate.

A set (the bounds file's ``sets:`` list) is scenario files flown as they are and/or seeded variations of base
scenarios and of designed trajectories::

    - name: robust
      seed: 11                          # the variations are those of this seed, and of nothing else
      base: [../scenarios/hover_to_60.yaml, ../scenarios/all_regime.yaml]   # one drawn per variation
      designs:                          # and/or designed trajectories with ranges, drawn like a base
        - base: ../scenarios/hover_to_60.yaml   # the scenario whose trajectory is replaced
          type: hover_to_cruise                 # a type of guamtune.scenario.designs; its keys:
          cruise_speed_ft_s: [40.0, 200.0]      #   [lo, hi]: drawn uniformly (3 decimals)
          turn: [left, right]                   #   a list of its choices: one drawn
          accelerate_s: 80.0                    #   a value: fixed (absent: the type's default)
      vehicle: [polynomial, buildup]    # one drawn per variation (absent: the base's own)
      faults:      {probability, effectors: [..], kinds: [scale|prescale|stuck|effectiveness], factor: [lo, hi],
                    start_time_s: [lo, hi]}          # one fault on an effector drawn from the list
      wind:        {probability, speed_ft_s: [lo, hi], direction_deg: [lo, hi]}   # steady, horizontal, "from"
      turbulence:  {probability, intensities: [light|moderate|severe], seeds: [lo, hi]}
      initial_altitude_ft: [lo, hi]     # the whole flight moved up or down to start there (absent: the base's)
      train:    {count: 16, files: [..]}
      validate: {count: 16, files: [..]}

Each variation draws its trajectory uniformly over the union of the ``base`` files and the ``designs`` (one
index, bases first), then a design's keys in the type's order, then the vehicle, fault, wind, turbulence and
altitude: a set without ``designs`` draws exactly as before they existed.  A design's flight is its base file
with the trajectory section replaced (``guamtune.scenario.scenario.designed_scenario``: validated as that file
would be; its initial speed, climb and turn rates and its duration those of the new reference, so that a design
starting at cruise speed starts trimmed there).  At load, every end of every range combined with every choice
(at most ``MAX_DESIGN_CORNERS`` combinations) and every drawn trajectory must load (the type's limits, e.g.
``MAX_ACCEL_FT_S2``, and the scenario's envelope): else ``GuamtuneInputError`` names the bounds file and the
design's key.  The drawn keys are part of the flight's ``Variation`` (so of its fingerprint), and
``inputs/set_flights.csv`` of a run and ``validate/validate_flights.csv`` say what each flight flies.

Fault kinds: ``effectiveness`` is a rotor's fault (``guamtune.simulation.effectors.Fault``): a surface drawn
among the effectors draws among the set's other kinds (a set whose kinds are effectiveness alone may list rotors
only), and with effectiveness among the kinds the factor range must lie in [0, 1].

Each split's flights are named ``<set>/<split>/<NNN>`` (files first, then variations).  The variations of
the train split are drawn first from the seed's stream, then those of the validate split, so that changing
the validate count leaves the train flights as they were.  A variation drawn twice (in either split) is drawn
again: the splits share no flight by construction, and ``load`` asserts it (a file in both splits is an error).
A flight's ``sha256`` (its base file's content and its variation) is its fingerprint: a resumed search must
fly the same flights.

Aggregates (``aggregate``, checked by ``check_aggregate``) turn a metric's values over a split's flights into one
number: ``max``, ``min``, ``mean``, ``quantile(q)`` (numpy's linear quantile) and ``cvar(alpha)`` (the mean of the
worst ``ceil((1 - alpha) n)`` values, the largest: the metrics are minimised).
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from itertools import product
from typing import Any, Sequence

import numpy as np

from guamtune.io.strict_yaml import REQUIRED, Section, describe

SPLITS = ("train", "validate")
SET_FLIGHTS_FILE = "set_flights.csv"
VEHICLES = ("polynomial", "buildup")
#: Fault kinds a set draws (those without values to choose besides a factor).
SET_FAULT_KINDS = ("scale", "prescale", "stuck", "effectiveness")
#: The kind a set draws for rotors only (``Fault``): a surface draws among the set's other kinds.
ROTOR_ONLY_KINDS = ("effectiveness",)
MAX_DRAWS = 1000
#: The most combinations of range ends and choices of one design that ``load`` flies through the checks.
MAX_DESIGN_CORNERS = 256
SET_KEYS = ("name", "seed", "base", "designs", "vehicle", "faults", "wind", "turbulence", "initial_altitude_ft",
            "train", "validate")
DESIGN_KEYS = ("base", "type")
_AGGREGATE = re.compile(r"^(max|min|mean)$|^(quantile|cvar)\(\s*([0-9.eE+-]+)\s*\)$")


@dataclass(frozen=True)
class Variation:
    """What a flight changes in its base scenario (None: the base's own)."""

    aero: str | None = None
    fault: tuple[str, str, float, float] | None = None  # effector, kind, factor, start_time_s
    wind_ned_ft_s: tuple[float, float, float] | None = None
    turbulence: tuple[str, int] | None = None  # intensity, seed
    altitude_ft: float | None = None  # initial altitude: the reference shifted vertically with it
    design: tuple[tuple[str, Any], ...] | None = None  # (("type", kind), (key, value), ...): the trajectory drawn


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


def flight_scenario(flight: Flight, cache: dict[Any, object] | None = None):
    """The scenario a flight flies, named by the flight (``cache``: loaded base scenarios, by path, and by path and
    design for a designed trajectory)."""
    from guamtune.scenario.scenario import designed_scenario, load_scenario

    cache = {} if cache is None else cache
    design = flight.variation.design
    key = flight.path if design is None else (flight.path, design)
    if key not in cache:
        cache[key] = load_scenario(flight.path) if design is None else designed_scenario(flight.path, dict(design))
    return replace(materialise(cache[key], flight.variation), name=flight.name)


def describe_flight(flight: Flight) -> str:
    """What a flight flies, in one line: its base file, and what its variation changes."""
    v = flight.variation
    parts = [flight.path.name]
    if v.design is not None:
        kind, *values = v.design
        parts.append(f"{kind[1]}(" + ", ".join(f"{k}={x:g}" if isinstance(x, float) else f"{k}={x}"
                                               for k, x in values) + ")")
    if v.aero is not None:
        parts.append(v.aero)
    if v.fault is not None:
        effector, kind, factor, start = v.fault
        parts.append(f"{effector} {kind}" + ("" if kind == "stuck" else f" {factor:g}") + f" from {start:g} s")
    if v.wind_ned_ft_s is not None:
        n, e, _ = v.wind_ned_ft_s
        parts.append(f"wind {math.hypot(n, e):.1f} ft/s from {math.degrees(math.atan2(-e, -n)) % 360.0:.0f} deg")
    if v.turbulence is not None:
        parts.append(f"{v.turbulence[0]} turbulence (seed {v.turbulence[1]})")
    if v.altitude_ft is not None:
        parts.append(f"from {v.altitude_ft:g} ft")
    return "; ".join(parts)


def write_set_flights(path: Path, sets: Sequence[ScenarioSet]) -> None:
    """A CSV of every flight of ``sets``: ``set, split, flight, sha256, flies`` (``describe_flight``)."""
    import csv

    with path.open("w", encoding="utf-8", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(("set", "split", "flight", "sha256", "flies"))
        for st in sets:
            for split in SPLITS:
                for fl in st.split(split):
                    w.writerow((st.name, split, fl.name, fl.sha256, describe_flight(fl)))


def _fingerprint(file_sha: str, variation: Variation) -> str:
    fields_ = asdict(variation)
    if fields_["design"] is None:
        del fields_["design"]  # as before designs: the flights of older sets keep their fingerprints
    text = json.dumps([file_sha, fields_], sort_keys=True)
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


@dataclass(frozen=True)
class _Design:
    """One entry of a set's ``designs``: a base file, a designed trajectory type and how each key is drawn
    (``(key, "fixed" | "range" | "choices", value | (lo, hi) | choices)``, in the type's order)."""

    sec: Section
    path: Path
    sha: str
    kind: str
    keys: tuple[tuple[str, str, Any], ...]

    def values(self, draw) -> tuple[tuple[str, Any], ...]:
        """A trajectory section (``(("type", kind), (key, value), ...)``), ``draw(how, spec)`` giving each value."""
        return (("type", self.kind),) + tuple((k, v if how == "fixed" else draw(how, v)) for k, how, v in self.keys)

    def check(self, trajectory: tuple[tuple[str, Any], ...], what: str) -> None:
        """The base file with this trajectory loads; else ``GuamtuneInputError`` naming the bounds file and key."""
        from guamtune.errors import GuamtuneInputError
        from guamtune.scenario.scenario import designed_scenario

        try:
            designed_scenario(self.path, dict(trajectory))
        except GuamtuneInputError as exc:
            m = re.search(r"key 'trajectory\.([A-Za-z_]+)", str(exc))
            key = m.group(1) if m and m.group(1) in self.sec.mapping else "type"
            drawn = {k for k, how, _ in self.keys if how != "fixed"}
            values = ", ".join(f"{k} = {v}" for k, v in trajectory[1:] if k in drawn)
            self.sec.fail(key, f"{what} ({values or 'its fixed keys'}) does not give a flyable scenario: {exc}")


def _design(sec: Section) -> _Design:
    """A ``designs`` entry, strictly read: each key a value (fixed), ``[lo, hi]`` (drawn uniformly) or a list of
    choices, every end and choice within the type's limits; every combination of the ends and choices must
    give a scenario ``designed_scenario`` accepts (the trajectory's own checks: ramps, envelope, altitude)."""
    from dataclasses import fields

    from guamtune.scenario.designs import DESIGNS

    from guamtune.scenario.scenario import load_scenario

    base = sec.raw("base")
    path = sec.doc.resolve(base) if isinstance(base, str) else None
    if path is None or not path.is_file():
        sec.fail("base", f"must be a scenario file (relative to the bounds file), got {describe(base)}")
    load_scenario(path)  # its own errors first
    kind = sec.choice("type", tuple(DESIGNS))
    spec = {f.name: f for f in fields(DESIGNS[kind])}
    keys = []
    for key in sec.mapping:
        if key in DESIGN_KEYS:
            continue
        if key not in spec:
            sec.fail(key, f"unknown key for design type '{kind}' (keys here: {', '.join(DESIGN_KEYS + tuple(spec))})")
        m, value = spec[key].metadata, sec.raw(key, None)
        if value is None:
            if spec[key].default is not None:
                sec.fail(key, "needs a value")
            keys.append((key, "fixed", None))  # null: the type's "none" (e.g. radius_ft: null flies straight)
            continue
        if m["choices"] is not None:
            keys.append((key, "choices", _choices(sec, key, m["choices"])) if isinstance(value, list)
                        else (key, "fixed", sec.choice(key, m["choices"])))
            continue
        limits = {"lo": m["lo"], "hi": m["hi"], "lo_open": m["lo_open"]}
        if isinstance(value, list):
            if len(value) != 2:
                sec.fail(key, f"must be a number or a range [low, high], got {describe(value)}")
            lo, hi = (sec.check_number(f"{key}[{i}]", v, **limits) for i, v in enumerate(value))
            if lo > hi:
                sec.fail(key, f"low ({lo:g}) must not exceed high ({hi:g})")
            keys.append((key, "range", (lo, hi)))
        else:
            keys.append((key, "fixed", sec.check_number(key, value, **limits)))
    order = list(spec)
    sec.done()
    design = _Design(sec, path.resolve(), hashlib.sha256(path.read_bytes()).hexdigest(), kind,
                     tuple(sorted(keys, key=lambda k: order.index(k[0]))))
    ends = [[v] if how == "fixed" else sorted(set(v)) if how == "range" else list(v) for _, how, v in design.keys]
    n = math.prod(len(e) for e in ends)
    if n > MAX_DESIGN_CORNERS:
        sec.fail("type", f"its ranges and choices make {n} combinations of ends to check (at most "
                         f"{MAX_DESIGN_CORNERS}): fix some keys, or narrow them to one value")
    for combo in product(*ends):
        design.check((("type", kind),) + tuple((k, v) for (k, _, _), v in zip(design.keys, combo)),
                     "at the ends of its ranges, the trajectory")
    return design


class _Sampler:
    """The seeded draws of one set's variations (see the module docstring)."""

    def __init__(self, sec: Section) -> None:
        from guamtune.simulation.effectors import PHYSICAL_EFFECTOR_NAMES, SURFACE_NAMES
        from guamtune.simulation.weather import TURBULENCE_INTENSITIES

        self.rng = np.random.default_rng(sec.integer("seed", REQUIRED, lo=0, hi=2**32 - 1))
        self.bases = _files(sec, "base")
        self.designs = [_design(d) for d in sec.sections("designs")]
        self.vehicles = _choices(sec, "vehicle", VEHICLES, None)
        self.fault = self.wind = self.turbulence = None
        self.altitude = _range(sec, "initial_altitude_ft", 0.0, 30000.0, None)
        if sec.has("faults"):
            f = sec.section("faults")
            probability = f.number("probability", 1.0, lo=0.0, hi=1.0)
            effectors, kinds = _choices(f, "effectors", PHYSICAL_EFFECTOR_NAMES), _choices(f, "kinds", SET_FAULT_KINDS)
            factor = _range(f, "factor", 0.0, 10.0, (1.0, 1.0))
            surface_kinds = tuple(k for k in kinds if k not in ROTOR_ONLY_KINDS)
            if set(kinds) & set(ROTOR_ONLY_KINDS):
                if factor[1] > 1.0:
                    f.fail("factor", f"must be within [0, 1] with kind effectiveness (a fraction of the rotor's "
                                     f"forces), got [{factor[0]:g}, {factor[1]:g}]")
                surfaces = [e for e in effectors if e in SURFACE_NAMES]
                if surfaces and not surface_kinds:
                    f.fail("kinds", f"effectiveness is a rotor's fault ({', '.join(surfaces)} are surfaces): add a "
                                    "kind for the surfaces (scale, prescale, stuck), or list rotors only")
            # a surface draws among the kinds that are not the rotors' only: the same stream as a set without them
            self.fault_kinds = {e: surface_kinds if e in SURFACE_NAMES else kinds for e in effectors}
            self.fault = (probability, effectors, kinds, factor, _range(f, "start_time_s", 0.0, 7200.0))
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

    def _value(self, how: str, spec):
        return self._uniform(spec) if how == "range" else self._pick(spec)

    def draw(self) -> tuple[Path, str, Variation]:
        i, design = int(self.rng.integers(len(self.bases) + len(self.designs))), None
        if i < len(self.bases):
            path, sha = self.bases[i]
        else:
            d = self.designs[i - len(self.bases)]
            path, sha, design = d.path, d.sha, d.values(self._value)
            d.check(design, "the trajectory drawn")
        aero = self._pick(self.vehicles) if self.vehicles else None
        fault = wind = turbulence = None
        if self.fault is not None and self.rng.random() < self.fault[0]:
            _, effectors, _, factor, start = self.fault
            effector = self._pick(effectors)
            fault = (effector, self._pick(self.fault_kinds[effector]), self._uniform(factor), self._uniform(start))
        if self.wind is not None and self.rng.random() < self.wind[0]:
            speed, direction = self._uniform(self.wind[1]), math.radians(self._uniform(self.wind[2]))
            # a wind from ``direction`` blows towards direction + 180 deg
            wind = (round(-speed * math.cos(direction), 3), round(-speed * math.sin(direction), 3), 0.0)
        if self.turbulence is not None and self.rng.random() < self.turbulence[0]:
            lo, hi = self.turbulence[2]
            turbulence = (self._pick(self.turbulence[1]), int(self.rng.integers(lo, hi + 1)))
        altitude = self._uniform(self.altitude) if self.altitude is not None else None
        return path, sha, Variation(aero, fault, wind, turbulence, altitude, design)


def load_set(sec: Section) -> ScenarioSet:
    """One entry of a bounds file's ``sets`` (strictly read; ``GuamtuneInputError`` naming the file and key)."""
    name = sec.text("name")
    if not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", name):
        sec.fail("name", f"must be a name of letters, digits and underscores, got {describe(name)}")
    sampler = _Sampler(sec) if sec.has("base") or sec.has("designs") else None
    seen: dict[str, str] = {}  # fingerprint -> split
    splits: dict[str, tuple[Flight, ...]] = {}
    for split in SPLITS:
        s = sec.section(split, required=True)
        files = _files(s, "files")
        count = s.integer("count", 0, lo=0, hi=100000)
        s.done(("files", "count"))
        if count and sampler is None:
            s.fail("count", "draws variations of the set's base scenarios, but the set has no 'base' or 'designs'")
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
