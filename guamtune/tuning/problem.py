"""The search as a pymoo problem: decision vectors -> parameters -> evaluations -> objectives F and constraints G.

The problem knows nothing of the algorithm.  Its decision vector is in search coordinates (``log10`` of the
value for a log-scaled variable); ``IntegerRepair`` keeps integer variables on whole values, so that a vector
and the parameters it decodes to are one and the same candidate.  A candidate that failed (diverged, raised,
or gave a non-finite objective) is infeasible: every objective ``FAIL_F``, every constraint
``FAIL_G``; pymoo's constraint domination ranks it below every run that finished.  So is a candidate racing
stopped as certainly dominated (status ``raced``, see ``guamtune.tuning.flights``): the search sees it as
failed, its history row keeps the lower bounds of its objectives (``lower_bounds``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from pymoo.core.problem import Problem
from pymoo.core.repair import Repair
from pymoo.operators.sampling.rnd import FloatRandomSampling

from guamtune.tuning.bounds import NONNEGATIVE_METRICS, TuningBounds
from guamtune.tuning.backends import Outcome
from guamtune.tuning.history import Key
from guamtune.tuning.sets import aggregate

FAIL_F = 1.0e6
FAIL_G = 1.0e6
#: The status of a candidate racing stopped as certainly dominated: its flights incomplete, its objectives bounds.
RACED = "raced"


@dataclass(frozen=True)
class Score:
    """What the search sees of one evaluation: F and G (None for a failed run), status and error text."""

    status: str
    error: str
    objectives: tuple[float, ...] | None
    constraints: tuple[float, ...] | None

    @property
    def failed(self) -> bool:
        return self.objectives is None

    @property
    def feasible(self) -> bool:
        return not self.failed and all(g <= 0.0 for g in self.constraints)

    def F(self, n_obj: int) -> np.ndarray:
        return np.full(n_obj, FAIL_F) if self.failed else np.array(self.objectives)

    def G(self, n_constr: int) -> np.ndarray:
        return np.full(n_constr, FAIL_G) if self.failed else np.array(self.constraints)


def _number(value: Any) -> float | None:
    """A metric as a finite float (true/false as 1/0), or None."""
    if isinstance(value, bool):
        return float(value)
    if isinstance(value, (int, float)) and math.isfinite(value):
        return float(value)
    return None


def score(bounds: TuningBounds, status: str, error: str, metrics: Mapping[str, Mapping[str, Any]]) -> Score:
    """The objectives and constraints of an evaluation's metrics; a run without a finite needed metric fails."""
    if status != "ok":
        return Score(status, error or f"the run {status}", None, None)
    values: dict[tuple[str, str, str], float] = {}
    needed = [(o.scenario, o.metric, o.aggregate) for o in bounds.objectives] + [
        (t.scenario, t.metric, t.aggregate) for t in bounds.constraint_terms]
    for scenario, metric, agg in needed:
        if agg:
            flights = [f.name for f in bounds.set_named(scenario).train]
            finite = [v for v in (_number(metrics.get(f, {}).get(metric)) for f in flights) if v is not None]
            if not finite:
                return Score("error", f"metric '{metric}' is a finite number on no flight of set '{scenario}'",
                             None, None)
            values[scenario, metric, agg] = aggregate(agg, finite)
            continue
        value = _number(metrics.get(scenario, {}).get(metric))
        if value is None:
            got = metrics.get(scenario, {}).get(metric, "nothing")
            return Score("error", f"metric '{metric}' of scenario '{scenario}' is not a finite number (got {got})",
                         None, None)
        values[scenario, metric, agg] = value
    F = tuple(o.value(values[o.scenario, o.metric, o.aggregate]) for o in bounds.objectives)
    G = tuple(t.g(values[t.scenario, t.metric, t.aggregate]) for t in bounds.constraint_terms) + (0.0,)
    return Score("ok", "", F, G)


def lower_bounds(bounds: TuningBounds, metrics: Mapping[str, Mapping[str, Any]],
                 flown: Sequence[str]) -> tuple[float, ...]:
    """Lower bounds of a candidate's objectives from the flights ``flown`` so far (``metrics``: theirs): what
    ``score`` would give once every flight is in, whatever the others give (-inf: no bound).

    An objective whose flights are all flown is exact.  Otherwise it is bounded when minimised, of a metric of
    ``NONNEGATIVE_METRICS``, with every value so far >= 0: its aggregate over the known values and a 0 for each
    unflown flight.  Every aggregate is monotone (none falls when a value rises) and no smaller on a subset
    holding the known values than on those values with zeros added (``score`` aggregates the finite values
    only; a flight may fail within a set's ``max_failures``), so the bound holds.
    """
    done = set(flown)
    out = []
    for o in bounds.objectives:
        names = [f.name for f in bounds.set_named(o.scenario).train] if o.aggregate else [o.scenario]
        known = [v for v in (_number(metrics.get(n, {}).get(o.metric)) for n in names if n in done) if v is not None]
        unflown = sum(n not in done for n in names)
        if unflown == 0:
            exact = (aggregate(o.aggregate, known) if o.aggregate else known[0]) if known else None
            out.append(-math.inf if exact is None else o.value(exact))
        elif o.sign > 0 and o.metric in NONNEGATIVE_METRICS and all(v >= 0.0 for v in known):
            padded = known + [0.0] * unflown
            out.append(o.value(aggregate(o.aggregate, padded) if o.aggregate else padded[0]))
        else:
            out.append(-math.inf)
    return tuple(out)


def score_outcome(bounds: TuningBounds, outcome: Outcome) -> Score:
    return score(bounds, outcome.status, outcome.error, outcome.metrics)


class IntegerRepair(Repair):
    """Rounds the integer variables of decision vectors to whole values (in search coordinates)."""

    def __init__(self, bounds: TuningBounds) -> None:
        super().__init__()
        self.integers = [(j, v) for j, v in enumerate(bounds.variables) if v.integer]

    def _do(self, problem, X, **kwargs):
        X = np.array(X, dtype=float)
        for j, v in self.integers:
            X[:, j] = [v.encode(v.decode(x)) for x in X[:, j]]
        return X


class StartingSampling(FloatRandomSampling):
    """The first generation: uniform random search points, the first of them replaced by given candidates."""

    def __init__(self, points: Sequence[Sequence[float]] = ()) -> None:
        super().__init__()
        self.points = np.asarray(points, dtype=float)

    def _do(self, problem, n_samples, *args, random_state=None, **kwargs):
        X = super()._do(problem, n_samples, *args, random_state=random_state, **kwargs)
        k = min(len(self.points), n_samples)
        if k:
            X[:k] = self.points[:k]
        return X


BatchEvaluator = Callable[[Sequence[Key], Sequence[dict[str, Any]]], Sequence[Score]]


class TuningProblem(Problem):
    """``n_var`` search coordinates, one objective per bounds objective, G = constraint terms + no_divergence.

    ``evaluate_batch(keys, params)`` scores a batch of candidates; ``keys`` (search, generation, index)
    are passed to ``evaluate`` as a keyword and only label the candidates.
    """

    def __init__(self, bounds: TuningBounds, evaluate_batch: BatchEvaluator) -> None:
        lower, upper = np.array([v.search_bounds for v in bounds.variables]).T
        super().__init__(n_var=len(bounds.variables), n_obj=len(bounds.objectives),
                         n_ieq_constr=len(bounds.constraint_labels), xl=lower, xu=upper, requires_kwargs=True)
        self.tuning = bounds  # not 'bounds': pymoo's Problem.bounds() is a method
        self.evaluate_batch = evaluate_batch

    def _evaluate(self, X, out, *args, keys: Sequence[Key], **kwargs):
        scores = self.evaluate_batch(keys, [self.tuning.decode(x) for x in X])
        out["F"] = np.array([s.F(self.n_obj) for s in scores])
        out["G"] = np.array([s.G(self.n_ieq_constr) for s in scores])
