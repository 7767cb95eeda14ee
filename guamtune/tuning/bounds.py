"""The bounds file of a search (YAML, strictly validated): what is tuned, within what, scored how.

Keys (see ``configs/bounds/*.yaml`` for commented examples)::

    name, description
    controller:  the kind of controller tuned: mpc (default) or rslqr
    scenarios:   [paths, relative to the file]; objectives and constraints name them by their ``name`` key
    sets:        [{name, seed, base, designs, vehicle, faults, wind, turbulence, initial_altitude_ft, train,
                   validate}]:
                 scenario sets, each with a train split (flown by the search) and a validate split
                 (``guamtune validate``); see
                 ``guamtune.tuning.sets``.  ``scenarios`` may be left out when there are sets.
    variables:   {param: {lower, upper, scale: linear|log (default linear), integer: bool (default false)}}
    fixed:       {param: value}   (each checked as a controller file's value of that parameter)
    objectives:  [{name, metric, scenario, reference (> 0), sense: minimise|maximise (default minimise)}], two or more
    constraints: [{name, metric, scenario (a name or "all", default all), max | min, scale (> 0, default 1)}]
    initial:     [{param: value, ...}]   candidates of the first generation (each names every variable; the rest
                 of the first generation is random; duplicates are flown once), e.g. the paper's defaults
    population, generations, seed, hypervolume_reference (default 2.0)
    racing:      true (default) | false: stop flying a candidate once its flights so far make it fail, or once
                 it is certainly dominated (``guamtune.tuning.flights``: rank-safe, it never changes the search)

An objective or constraint may be of a set instead of a scenario: ``set: NAME`` and ``aggregate: max | min |
mean | quantile(q) | cvar(alpha)`` (default max) of the metric over the set's train flights (those with a
finite value; a flight that failed counts with the metric of its partial run).  A constraint
``{name, set, max_failures: k}`` (or ``all_complete: true``, which is ``max_failures: 0``, the default of every
set) lets k train flights fail (not complete, or an error): a candidate with more fails, like one with a failed
flight of a scenario, whatever its other flights (so racing can stop flying it and lose nothing).

An objective is ``metric / reference`` (negated when maximised): objectives of different units become
comparable numbers near 1 at the reference.  A constraint ``metric <= max`` is satisfied when
``(metric - max) / scale <= 0`` (``min`` likewise); ``scenario: all`` makes one constraint per scenario.
The built-in constraint ``no_divergence`` makes every run that diverged or failed infeasible.

Parameter names are those the kind declares (``guamtune.control.registry.CONTROLLER_KINDS``; the MPC's: the
paper's w_u..w_phi, k_a, k_ra, k_r, k_rr, kx, kp, hp, hc, and the others): a name the kind does not have, a fixed
value or a bound outside the parameter's valid range is an error of the file, found before anything flies.  The
engine does not interpret them further.
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Mapping, Sequence

from guamtune.control.parameters import Parameter
from guamtune.control.registry import CONTROLLER_KINDS
from guamtune.control.specs import controller_from_document
from guamtune.errors import GuamtuneInputError
from guamtune.io.strict_yaml import REQUIRED, Document, Section, describe
from guamtune.tuning.sets import ScenarioSet, check_aggregate, load_set

SCALES = ("linear", "log")
SENSES = {"minimise": 1.0, "minimize": 1.0, "maximise": -1.0, "maximize": -1.0}
ALL_SCENARIOS = "all"
#: The constraint every search has: a run that diverged or failed is infeasible.
NO_DIVERGENCE = "no_divergence"
NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
TOP_KEYS = ("name", "description", "controller", "scenarios", "sets", "variables", "fixed", "objectives",
            "constraints", "initial", "population", "generations", "seed", "hypervolume_reference", "racing")

#: The numeric metrics of ``guamtune.metrics.compute_metrics`` a search may use (booleans count 0/1);
#: ``solver_*`` statistics are accepted too (their keys depend on the controller).
METRIC_NAMES = frozenset({
    "max_path_deviation_ft", "rms_path_deviation_ft", "max_position_error_ft", "rms_position_error_ft",
    "final_position_error_ft", "rms_velocity_error_ft_s", "max_velocity_error_ft_s", "rms_along_track_error_ft",
    "rms_cross_track_error_ft", "max_cross_track_error_ft", "rms_altitude_error_ft", "max_altitude_error_ft",
    "rms_heading_error_deg", "max_heading_error_deg",
    "rms_roll_error_deg", "rms_roll_rate_deg_s", "rms_pitch_rate_deg_s", "rms_heading_rate_error_deg_s",
    "max_abs_roll_deg", "max_abs_pitch_deg",
    "control_effort_rms", "rotor_effort_rms", "pusher_effort_rms", "surface_effort_rms",
    "control_rate_rms", "rotor_rate_rms", "pusher_rate_rms", "surface_rate_rms",
    "rms_specific_force_deviation_g", "max_specific_force_deviation_g", "rms_jerk_g_s", "max_jerk_g_s",
    "longitudinal_manoeuvre_time_s", "lateral_manoeuvre_time_s", "lateral_error_in_longitudinal_rms_ft",
    "lateral_error_in_longitudinal_max_ft", "roll_error_in_longitudinal_rms_deg",
    "longitudinal_error_in_lateral_rms_ft", "longitudinal_error_in_lateral_max_ft",
    "pitch_rate_in_lateral_rms_deg_s",
    "attitude_violation_time_s", "attitude_violation_count", "attitude_violation_max_deg",
    "command_limit_violation_time_s", "command_limit_violation_fraction", "constraints_satisfied",
    "command_saturation_time_fraction", "most_saturated_command_fraction",
    "output_saturation_time_fraction", "most_saturated_output_fraction",
    "wind_max_ft_s", "turbulence_rms_ft_s", "airspeed_min_fps", "airspeed_max_fps",
    "energy_estimate_kwh", "mean_power_kw",
    "diverged", "completed", "simulated_time_s", "wall_time_s", "realtime_factor", "n_samples",
    "n_nonfinite_samples", "time_outside_model_domain_s", "model_domain_exit_time_s",
})
SOLVER_PREFIX = "solver_"
#: The metrics that are never negative (distances, RMS and maximum magnitudes, times, counts, fractions, 0/1,
#: shaft power): dominance racing pads a candidate's unflown flights with 0 for a lower bound of an objective of
#: one of them (``model_domain_exit_time_s`` is -1 for a run that never left the domain).
NONNEGATIVE_METRICS = METRIC_NAMES - {"model_domain_exit_time_s"}


@dataclass(frozen=True)
class Variable:
    """A decision variable: searched in ``[lower, upper]``, as ``log10`` of the value when ``scale`` is log."""

    name: str
    lower: float
    upper: float
    scale: str = "linear"
    integer: bool = False

    def encode(self, value: float) -> float:
        """The search coordinate of a value."""
        return math.log10(value) if self.scale == "log" else float(value)

    def decode(self, x: float) -> float | int:
        """The value of a search coordinate, within the bounds (an ``int`` for an integer variable)."""
        value = min(max(10.0 ** x if self.scale == "log" else float(x), self.lower), self.upper)
        return int(round(value)) if self.integer else value

    @property
    def search_bounds(self) -> tuple[float, float]:
        return self.encode(self.lower), self.encode(self.upper)


@dataclass(frozen=True)
class Objective:
    """``sense * metric / reference`` of one scenario's run, minimised."""

    name: str
    metric: str
    scenario: str
    reference: float
    sense: str = "minimise"
    aggregate: str = ""  # of the metric over the train flights of the set ``scenario`` names ("": one scenario)

    @property
    def sign(self) -> float:
        return SENSES[self.sense]

    def value(self, metric_value: float) -> float:
        return self.sign * metric_value / self.reference

    def metric_value(self, value: float) -> float:
        """The metric of an objective value (for tables and figures in the metric's units)."""
        return self.sign * value * self.reference


@dataclass(frozen=True)
class Constraint:
    """``metric <= upper`` and/or ``metric >= lower`` on one scenario or on all of them."""

    name: str
    metric: str
    scenario: str = ALL_SCENARIOS
    upper: float | None = None
    lower: float | None = None
    scale: float = 1.0
    aggregate: str = ""  # of the metric over the train flights of the set ``scenario`` names ("": scenarios)


@dataclass(frozen=True)
class ConstraintTerm:
    """One column of the constraint vector G: ``(metric - bound) / scale`` (sign flipped for a lower bound)."""

    label: str
    metric: str
    scenario: str
    bound: float
    sign: float
    scale: float
    aggregate: str = ""

    def g(self, metric_value: float) -> float:
        return self.sign * (metric_value - self.bound) / self.scale


@dataclass(frozen=True)
class ScenarioFile:
    """A scenario the candidates fly: its name (the file's ``name`` key), file and content hash."""

    name: str
    path: Path
    sha256: str


@dataclass(frozen=True)
class TuningBounds:
    """A validated bounds file, with the scenarios it is scored on (picklable; treat ``fixed`` as read-only)."""

    path: Path
    name: str
    description: str
    variables: tuple[Variable, ...]
    fixed: Mapping[str, Any]
    objectives: tuple[Objective, ...]
    constraints: tuple[Constraint, ...]
    scenarios: tuple[ScenarioFile, ...]
    population: int
    generations: int
    seed: int
    hypervolume_reference: float = 2.0
    initial: tuple[tuple[float, ...], ...] = ()  # first-generation candidates, in the variables' order
    initial_files: tuple[Path, ...] = ()  # controller files some of them came from (``with_initial_controllers``)
    controller: str = "mpc"  # the kind tuned: a key of CONTROLLER_KINDS
    sets: tuple[ScenarioSet, ...] = ()
    racing: bool = True  # stop flying a failed or certainly dominated candidate (``guamtune.tuning.flights``)

    @property
    def scenario_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.scenarios)

    @property
    def flight_names(self) -> tuple[str, ...]:
        """What a candidate flies: the scenarios, then the train flights of every set."""
        return self.scenario_names + tuple(f.name for s in self.sets for f in s.train)

    def set_named(self, name: str) -> ScenarioSet:
        return next(s for s in self.sets if s.name == name)

    @property
    def constraint_terms(self) -> tuple[ConstraintTerm, ...]:
        """The columns of G besides ``no_divergence``: each constraint on each scenario it applies to."""
        terms = []
        for c in self.constraints:
            names = self.scenario_names if c.scenario == ALL_SCENARIOS else (c.scenario,)
            for s in names:
                label = f"{c.name}@{s}" if c.scenario == ALL_SCENARIOS else c.name
                if c.upper is not None:
                    terms.append(ConstraintTerm(label + ("" if c.lower is None else ":max"), c.metric, s, c.upper,
                                                1.0, c.scale, c.aggregate))
                if c.lower is not None:
                    terms.append(ConstraintTerm(label + ("" if c.upper is None else ":min"), c.metric, s, c.lower,
                                                -1.0, c.scale, c.aggregate))
        return tuple(terms)

    @property
    def constraint_labels(self) -> tuple[str, ...]:
        """The names of the columns of G, ``no_divergence`` last."""
        return tuple(t.label for t in self.constraint_terms) + (NO_DIVERGENCE,)

    def decode(self, x: Sequence[float]) -> dict[str, Any]:
        """The evaluator's parameters of a decision vector: the fixed ones and the decoded variables."""
        return {**self.fixed, **{v.name: v.decode(xi) for v, xi in zip(self.variables, x)}}

    def with_search(self, population: int | None = None, generations: int | None = None,
                    seed: int | None = None) -> "TuningBounds":
        """These bounds with the search's size or seed replaced (command-line overrides)."""
        for what, value, lo in (("population", population, 2), ("generations", generations, 1), ("seed", seed, 0)):
            if value is not None and value < lo:
                raise GuamtuneInputError(f"--{what} must be at least {lo}, got {value}.")
        if population is not None and population < len(self.initial):
            raise GuamtuneInputError(f"--population {population} is less than the {len(self.initial)} initial "
                                     "candidates.")
        return replace(self, population=self.population if population is None else population,
                       generations=self.generations if generations is None else generations,
                       seed=self.seed if seed is None else seed)

    def fingerprint(self) -> dict[str, Any]:
        """What makes a search what it is (all but its length): a resumed search must have the same.  The kind
        tuned is recorded when it is not the MPC (so that searches from before kinds were named resume)."""
        kind = {} if self.controller == "mpc" else {"controller": self.controller}
        sets = {"sets": {s.name: s.max_failures for s in self.sets}} if self.sets else {}
        return {
            **kind,
            **sets,
            "variables": [vars(v) for v in self.variables],
            "fixed": dict(self.fixed),
            "objectives": [_without_default_aggregate(o) for o in self.objectives],
            "constraints": [_without_default_aggregate(c) for c in self.constraints],
            "scenarios": {s.name: s.sha256 for s in self.scenarios}
            | {f.name: f.sha256 for s in self.sets for f in (*s.train, *s.validate)},
            "initial": [list(c) for c in self.initial],
            "population": self.population,
            "seed": self.seed,
        }

    def initial_search_points(self) -> list[list[float]]:
        """The ``initial`` candidates as search coordinates (log10 on a log scale)."""
        return [[v.encode(x) for v, x in zip(self.variables, c)] for c in self.initial]


def _without_default_aggregate(item: Objective | Constraint) -> dict[str, Any]:
    """An objective's or constraint's fields, ``aggregate`` left out when it is not one (so that searches from
    before sets resume)."""
    return {k: v for k, v in vars(item).items() if not (k == "aggregate" and v == "")}


def load_bounds(
    path: str | Path,
    scenarios: Sequence[str | Path] | None = None,
    add_scenarios: Sequence[str | Path] = (),
) -> TuningBounds:
    """Read and validate a bounds file; ``scenarios`` replaces its scenario list, ``add_scenarios`` extends it.

    Every mistake raises ``GuamtuneInputError`` naming the file and the key path.
    """
    doc = Document(path, "bounds")
    root = doc.root()
    name = root.text("name", Path(path).stem)
    description = root.text("description", "")
    controller = root.choice("controller", tuple(CONTROLLER_KINDS), "mpc")
    sets = _sets(root)
    files = _scenario_files(root, scenarios, add_scenarios, required=not sets)
    variables = _variables(root, controller)
    fixed = _fixed(root, {v.name for v in variables}, controller)
    known = {f.name for f in files}
    replaced = " (--scenario replaced the file's list)" if scenarios is not None else ""
    objectives = _objectives(root, known, replaced, {s.name for s in sets})
    constraints, limits = _constraints(root, known, replaced, {s.name for s in sets})
    sets = tuple(replace(s, max_failures=limits.get(s.name, 0)) for s in sets)
    racing = root.boolean("racing", True)
    population = root.integer("population", lo=2, hi=100000)
    initial = _initial(root, variables, population)
    generations = root.integer("generations", lo=1, hi=100000)
    seed = root.integer("seed", 1, lo=0, hi=2**32 - 1)
    hv_ref = root.number("hypervolume_reference", 2.0, lo=0.0, lo_open=True)
    root.done(TOP_KEYS)
    return TuningBounds(Path(path), name, description, variables, fixed, objectives, constraints, files, population,
                        generations, seed, hv_ref, initial, controller=controller, sets=sets, racing=racing)


def _sets(root: Section) -> tuple[ScenarioSet, ...]:
    out: list[ScenarioSet] = []
    for sec in root.sections("sets"):
        s = load_set(sec)
        if any(o.name == s.name for o in out):
            sec.fail("name", f"'{s.name}' is the name of another set")
        out.append(s)
    return tuple(out)


def _identifier(sec: Section, key: str, value: Any) -> str:
    if not isinstance(value, str) or not NAME.match(value):
        sec.fail(key, f"must be a name of letters, digits and underscores, got {describe(value)}")
    return value


def _scenario_files(root: Section, override: Sequence[str | Path] | None,
                    extra: Sequence[str | Path], required: bool = True) -> tuple[ScenarioFile, ...]:
    from guamtune.scenario import load_scenario

    doc = root.doc
    if override is None:
        entries = root.raw("scenarios", REQUIRED if required else [])
        if not isinstance(entries, list) or (required and not entries):
            root.fail("scenarios", f"must be a non-empty list of scenario files, got {describe(entries)}")
        paths = []
        for i, entry in enumerate(entries):
            if not isinstance(entry, str):
                root.fail(f"scenarios[{i}]", f"must be the path of a scenario file, got {describe(entry)}")
            p = doc.resolve(entry)
            if not p.is_file():
                root.fail(f"scenarios[{i}]", f"no such scenario file {p}")
            paths.append(p)
    else:
        root.raw("scenarios", None)  # replaced: not read
        paths = [Path(p) for p in override]
    paths += [Path(p) for p in extra]
    if not paths and required:
        raise GuamtuneInputError(f"{doc.file}: no scenario to fly (--scenario was given no file).")
    out: list[ScenarioFile] = []
    for p in paths:
        if not p.is_file():
            raise GuamtuneInputError(f"{p}: no such scenario file.")
        scenario = load_scenario(p)
        if any(f.name == scenario.name for f in out):
            other = next(f.path for f in out if f.name == scenario.name)
            raise GuamtuneInputError(f"{p}: scenario name '{scenario.name}' is also that of {other}: "
                                     "the scenarios of a search must have different names.")
        out.append(ScenarioFile(scenario.name, p.resolve(), hashlib.sha256(p.read_bytes()).hexdigest()))
    return tuple(out)


def _variables(root: Section, kind: str) -> tuple[Variable, ...]:
    sec = root.section("variables", required=True)
    if not sec.mapping:
        root.fail("variables", "must name at least one variable")
    out = []
    for name in list(sec.mapping):
        _identifier(sec, str(name), name)
        param = _parameter(sec, name, kind)
        if not param.numeric:
            sec.fail(name, f"is not a number (a {param.kind}): it cannot be searched, only fixed")
        v = sec.section(name, required=True)
        integer = v.boolean("integer", False)
        if param.kind == "integer" and not integer:
            sec.fail(name, "is a whole number: the variable needs 'integer: true'")
        scale = v.choice("scale", SCALES, "linear")
        lower, upper = v.number("lower"), v.number("upper")
        for key, value in (("lower", lower), ("upper", upper)):
            v.check_number(key, value, lo=param.lower, hi=param.upper, lo_open=param.lower_open)
        if integer:
            for key, value in (("lower", lower), ("upper", upper)):
                if value != int(value):
                    v.fail(key, f"must be a whole number for an integer variable, got {value:g}")
        if lower >= upper:
            v.fail("upper", f"must be above lower ({lower:g}), got {upper:g} (a constant belongs under 'fixed')")
        if scale == "log" and lower <= 0.0:
            v.fail("lower", f"must be above 0 on a log scale, got {lower:g}")
        v.done(("lower", "upper", "scale", "integer"))
        out.append(Variable(str(name), lower, upper, scale, integer))
    return tuple(out)


def _initial(root: Section, variables: Sequence[Variable], population: int) -> tuple[tuple[float, ...], ...]:
    items = root.sections("initial")
    if len(items) > population:
        root.fail("initial", f"gives {len(items)} candidates, more than the population ({population})")
    out = []
    for sec in items:
        out.append(_candidate(sec, variables))
        sec.done([v.name for v in variables], " (an initial candidate names the variables only)")
    return tuple(out)


def _candidate(sec: Section, variables: Sequence[Variable]) -> tuple[float, ...]:
    """The variables' values given in ``sec``, each within its bounds."""
    row = []
    for v in variables:
        value = sec.number(v.name, lo=v.lower, hi=v.upper)
        if v.integer and value != int(value):
            sec.fail(v.name, f"must be a whole number for an integer variable, got {value:g}")
        row.append(value)
    return tuple(row)


def with_initial_controllers(bounds: TuningBounds, paths: Sequence[str | Path]) -> TuningBounds:
    """``bounds`` with the controllers of ``paths`` (YAML with a mapping of the tuned kind, ``mpc:``, as the search
    writes them) added to the first generation: each must give every variable, within its bounds."""
    rows = []
    for path in paths:
        doc = Document(path, "controller")
        controller_from_document(doc, Path(path).stem)  # every check of `guamtune evaluate`
        rows.append(_candidate(doc.root().section(bounds.controller, required=True), bounds.variables))
    initial = bounds.initial + tuple(rows)
    if len(initial) > bounds.population:
        raise GuamtuneInputError(f"--initial: {len(initial)} initial candidates (with the bounds file's) are more "
                                 f"than the population ({bounds.population}).")
    return replace(bounds, initial=initial, initial_files=bounds.initial_files + tuple(Path(p) for p in paths))


def _fixed(root: Section, variables: set[str], kind: str) -> dict[str, Any]:
    sec = root.section("fixed")
    out: dict[str, Any] = {}
    for name in list(sec.mapping):
        _identifier(sec, str(name), name)
        if name in variables:
            sec.fail(name, "is also a variable: a parameter is either searched or fixed")
        value = _parameter(sec, name, kind).read(sec)
        out[name] = list(value) if isinstance(value, tuple) else value
    sec.done()
    return out


def _parameter(sec: Section, name: str, kind: str) -> Parameter:
    """The parameter ``name`` of the tuned kind (a key of ``sec``, the variables or the fixed values)."""
    parameters = CONTROLLER_KINDS[kind].parameters
    if name not in parameters:
        sec.fail(name, f"the {kind.upper()} has no parameter '{name}' (parameters: {', '.join(parameters)})")
    return parameters[name]


def _metric(sec: Section, key: str = "metric") -> str:
    metric = sec.text(key)
    if metric not in METRIC_NAMES and not metric.startswith(SOLVER_PREFIX):
        sec.fail(key, f"unknown metric '{metric}' (metrics: {', '.join(sorted(METRIC_NAMES))}, solver_*)")
    return metric


def _scenario_ref(sec: Section, known: set[str], replaced: str, allow_all: bool,
                  sets: set[str] = frozenset()) -> tuple[str, str]:
    """The scenario (or ``set``) an objective or constraint is of, and its aggregate ("" for a scenario)."""
    if sec.has("set"):
        if sec.has("scenario"):
            sec.fail("set", "an objective or constraint is of a scenario or of a set, not both")
        name = sec.text("set")
        if name not in sets:
            sec.fail("set", f"no set named '{name}' (sets: {', '.join(sorted(sets)) or 'none'})")
        return name, check_aggregate(sec)
    return _scenario_name(sec, known, replaced, allow_all), ""


def _scenario_name(sec: Section, known: set[str], replaced: str, allow_all: bool) -> str:
    name = sec.text("scenario", ALL_SCENARIOS if allow_all else REQUIRED)
    if name == ALL_SCENARIOS and allow_all and not known:
        sec.fail("scenario", f"is '{ALL_SCENARIOS}' (the default), but the search flies no scenario file: name a set "
                             "(set: NAME, aggregate: ...)")
    if (name == ALL_SCENARIOS and allow_all) or name in known:
        return name
    choices = ", ".join(sorted(known)) + (f", or {ALL_SCENARIOS}" if allow_all else "")
    sec.fail("scenario", f"no scenario named '{name}' is flown{replaced} (scenarios: {choices})")


def _unique_names(root: Section, key: str, items: list[Section]) -> list[str]:
    names: list[str] = []
    for item in items:
        name = _identifier(item, "name", item.text("name"))
        if name in names:
            item.fail("name", f"'{name}' is the name of another of the {key}")
        if name == NO_DIVERGENCE:
            item.fail("name", f"'{NO_DIVERGENCE}' is the built-in constraint (every failed run is infeasible)")
        names.append(name)
    return names


def _objectives(root: Section, known: set[str], replaced: str, sets: set[str]) -> tuple[Objective, ...]:
    items = root.sections("objectives")
    if len(items) < 2:
        root.fail("objectives", f"must list at least two objectives (a Pareto front, its knee and its figures "
                                f"need two), got {len(items)}")
    out = []
    for item, name in zip(items, _unique_names(root, "objectives", items)):
        metric = _metric(item)
        scenario, agg = _scenario_ref(item, known, replaced, False, sets)
        reference = item.number("reference", lo=0.0, lo_open=True)
        sense = item.choice("sense", tuple(SENSES), "minimise")
        item.done(("name", "metric", "scenario", "set", "aggregate", "reference", "sense"))
        out.append(Objective(name, metric, scenario, reference, sense.replace("ize", "ise"), agg))
    return tuple(out)


def _constraints(root: Section, known: set[str], replaced: str,
                 sets: set[str]) -> tuple[tuple[Constraint, ...], dict[str, int]]:
    """The metric constraints, and the failure limits of the sets (``all_complete`` / ``max_failures: k``)."""
    items = root.sections("constraints")
    out, limits = [], {}
    for item, name in zip(items, _unique_names(root, "constraints", items)):
        if item.has("max_failures") or item.has("all_complete"):
            set_name = item.text("set")
            if set_name not in sets:
                item.fail("set", f"no set named '{set_name}' (sets: {', '.join(sorted(sets)) or 'none'})")
            if set_name in limits:
                item.fail("set", f"set '{set_name}' has another failure limit")
            if item.has("all_complete"):
                if not item.boolean("all_complete") or item.has("max_failures"):
                    item.fail("all_complete", "must be true, and without max_failures "
                                              "(all_complete is max_failures: 0)")
                limits[set_name] = 0
            else:
                limits[set_name] = item.integer("max_failures", lo=0, hi=100000)
            item.done(("name", "set", "all_complete", "max_failures"))
            continue
        metric = _metric(item)
        scenario, agg = _scenario_ref(item, known, replaced, True, sets)
        upper, lower = item.number("max", None), item.number("min", None)
        if upper is None and lower is None:
            item.fail("max", "missing: a constraint needs max, min or both")
        if upper is not None and lower is not None and lower > upper:
            item.fail("min", f"must not exceed max ({upper:g}), got {lower:g}")
        scale = item.number("scale", 1.0, lo=0.0, lo_open=True)
        item.done(("name", "metric", "scenario", "set", "aggregate", "max", "min", "scale"))
        out.append(Constraint(name, metric, scenario, upper, lower, scale, agg))
    return tuple(out), limits
