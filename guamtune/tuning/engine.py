"""The tuning engine: K independent NSGA-II searches in lockstep, every evaluation recorded as it finishes.

Each generation asks every search (seed ``seed + k`` for search k) for its candidates, evaluates all of them
in one parallel batch, and tells each search its own.  Results are put back in candidate order, never
completion order, and the algorithm's random stream is its own (pymoo's per-algorithm generator), so a
search's result depends on its seed and inputs only: not on the job count, the backend, the number of
searches beside it, or interruptions.

Resuming re-runs the searches from their seeds: a candidate whose (search, generation, index) is in the
history, with the same parameters (hash), takes its recorded result instead of being flown again; only the
missing ones are evaluated.  Since the algorithm is deterministic, it asks for the same candidates.

A search stopped by Ctrl-C (or SIGTERM, which the command line turns into one) or by the infrastructure
(``InfrastructureError``: workers that keep dying, no Dask worker within the timeout) leaves ``summary.json``
in state ``interrupted``; one that cannot go on (``TuningError``) in state ``failed``.
"""

from __future__ import annotations

import datetime as dt
import json
import platform
import shutil
import time
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import pandas as pd
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.evaluator import Evaluator as PymooEvaluator
from pymoo.core.population import Population

from guamtune.errors import GuamtuneInputError
from guamtune.tuning.backends import RETRIES, WORKER_TIMEOUT_S, Evaluator, InfrastructureError, evaluator_fingerprint, \
    make_backend
from guamtune.tuning.backends import Outcome
from guamtune.tuning.bounds import TuningBounds
from guamtune.tuning.flights import DOMINATED, FLIGHTS_FILE, SKIPPED, FlightLog, FlightRecord, combine, dominators, \
    hardest_first, over_limits, saved_by_racing
from guamtune.tuning.history import EvaluationRecord, HistoryWriter, Key, eval_id, param_hash, read_history_rows, \
    record_from_row
from guamtune.tuning.problem import RACED, IntegerRepair, Score, StartingSampling, TuningProblem, lower_bounds, score, \
    score_outcome
from guamtune.tuning.results import choose, history_frame, hypervolume, nondominated, pareto_front, write_controller, \
    write_pareto
from guamtune.tuning.rundir import HISTORY_FILE, PARETO_FILE, SUMMARY_FILE, RunSpec, open_run_dir, write_json_atomic

VERSIONED = ("guamtune", "pymoo", "numpy", "joblib", "distributed")
#: The figures of a finished search: ``figures(out_dir, spec, history, front, chosen, hypervolume_per_generation)``
#: (``history``: the evaluations, ``front``: the Pareto front, ``chosen``: label -> row of ``front``).
FigureWriter = Callable[[Path, RunSpec, pd.DataFrame, pd.DataFrame, Mapping[str, int], Sequence[float]], object]


class TuningError(RuntimeError):
    """The search cannot go on (not bad input): e.g. every evaluation of the first generation failed."""


@dataclass(frozen=True)
class RunOptions:
    """Where a search writes and how it runs: searches side by side, jobs or a Dask scheduler, resume.

    ``figures`` writes the figures of the finished search (the command line passes plotting's ``plot_run``;
    tuning does not plot); ``retries``: runs of an evaluation lost to the infrastructure before
    the search stops; ``worker_timeout_s``: how long a Dask cluster without workers is waited for.
    """

    out_dir: Path
    searches: int = 1
    jobs: int = 1
    scheduler: str | None = None
    resume: bool = False
    overwrite: bool = False
    figures: FigureWriter | None = None
    retries: int = RETRIES
    worker_timeout_s: float = WORKER_TIMEOUT_S


@dataclass(frozen=True)
class GenerationStats:
    """One generation of all searches: counts, hypervolume of the merged front so far, best objectives, time."""

    generation: int
    generations: int
    evaluations_done: int
    evaluations_total: int
    evaluated: int
    replayed: int
    failed: int
    hypervolume: float
    hypervolume_per_search: tuple[float, ...]
    best: Mapping[str, float]
    front_size: int
    wall_time_s: float
    evaluation_time_s: float

    def as_dict(self) -> dict[str, Any]:
        return {k: (dict(v) if isinstance(v, Mapping) else list(v) if isinstance(v, tuple) else v)
                for k, v in vars(self).items()}


class TuningCallback:
    """Hooks called from the search's thread (override what you need; the defaults do nothing)."""

    def evaluation_finished(self, record: EvaluationRecord, replayed: bool) -> None:
        """An evaluation finished (``replayed``: taken from the history of an earlier session)."""

    def generation_finished(self, stats: GenerationStats) -> None:
        """Every search finished a generation; the history, pareto.csv and summary.json are up to date."""

    def waiting_for_workers(self, timeout_s: float) -> None:
        """The Dask cluster has no worker: the search waits for one, up to ``timeout_s``."""


@dataclass(frozen=True)
class TuningResult:
    """A finished search: the merged front, the chosen controllers, statistics per generation."""

    out_dir: Path
    front: pd.DataFrame
    chosen: Mapping[str, str]
    controllers: Mapping[str, Path]
    generations: tuple[GenerationStats, ...]
    evaluated: int
    replayed: int
    failed: int
    wall_time_s: float
    aero: tuple[str, ...]
    backend: str


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in VERSIONED:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            pass
    return out


def _now() -> str:
    return dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")


class _Run:
    """The state of one session of a search (see the module docstring)."""

    def __init__(self, bounds: TuningBounds, evaluator: Evaluator, options: RunOptions,
                 callbacks: Sequence[TuningCallback]) -> None:
        self.bounds, self.options, self.callbacks = bounds, options, tuple(callbacks)
        self.out = Path(options.out_dir)
        self.spec = RunSpec.from_bounds(bounds)
        self.objective_names = [o.name for o in bounds.objectives]
        self.variable_names = [v.name for v in bounds.variables]
        self.backend = make_backend(evaluator, options.jobs, options.scheduler, options.retries, options.worker_timeout_s,
                                    on_wait=self._waiting)
        self.evaluator_fingerprint = evaluator_fingerprint(evaluator)
        self.started, self.clock = _now(), time.perf_counter()
        self.evaluated = self.replayed = 0
        self.feasible_F: list[list[np.ndarray]] = [[] for _ in range(options.searches)]
        self.failed_total = 0
        self.aero: set[str] = set()
        self.stats: list[GenerationStats] = []
        self.generation_records: list[EvaluationRecord] = []
        self.previous: dict[Key, EvaluationRecord] = {}
        self.writer: HistoryWriter | None = None
        self.flight_log: FlightLog | None = None
        self.flights_flown = self.flights_skipped = self.flights_replayed = 0
        self.skipped_dominated = self.raced = 0
        # per search: (param hash, objectives) of the fully evaluated feasible members of the survival pool
        # (the parents, then this generation's offspring as they finish): what dominance racing compares with
        self.pools: list[list[tuple[str, np.ndarray]]] = [[] for _ in range(options.searches)]

    # ------------------------------------------------------------------ evaluation of a batch

    def _waiting(self, timeout_s: float) -> None:
        for cb in self.callbacks:
            cb.waiting_for_workers(timeout_s)

    def _load_previous(self) -> dict[Key, EvaluationRecord]:
        rows = read_history_rows(self.out / HISTORY_FILE)
        labels = self.bounds.constraint_labels
        records = (record_from_row(r, self.bounds.variables, self.objective_names, labels) for r in rows)
        return {r.key: r for r in reversed(list(records))}  # the first of a key wins

    def _finished(self, record: EvaluationRecord, s: Score, replayed: bool) -> None:
        self.generation_records.append(record)
        if s.feasible:
            self.feasible_F[record.search].append(np.array(s.objectives))
            self.pools[record.search].append((record.param_hash, np.array(s.objectives)))
        if s.status == RACED:
            self.raced += 1
        elif s.failed:
            self.failed_total += 1
        if record.aero:
            self.aero.add(record.aero)
        for cb in self.callbacks:
            cb.evaluation_finished(record, replayed)

    def evaluate_batch(self, keys: Sequence[Key], params: Sequence[dict[str, Any]]) -> list[Score]:
        """Scores of a batch: recorded ones replayed, the others evaluated, recorded as each finishes."""
        scores: list[Score | None] = [None] * len(keys)
        todo = []
        for pos, (key, p) in enumerate(zip(keys, params)):
            variables = {name: p[name] for name in self.variable_names}
            h = param_hash(variables)
            old = self.previous.get(key)
            if old is None:
                todo.append((pos, key, variables, h, p))
                continue
            if old.param_hash != h:
                raise GuamtuneInputError(
                    f"{self.out / HISTORY_FILE}: evaluation {old.eval_id} was of other parameters than the search "
                    "replayed from its seed asks for: the inputs or the library versions changed since it ran; "
                    "start a new run.")
            s = score(self.bounds, old.status, old.error, old.metrics)
            scores[pos] = s
            self.replayed += 1
            self._finished(old, s, replayed=True)
        self._fly(todo, scores)
        return scores  # type: ignore[return-value]

    def _fly(self, todo: list[tuple[int, Key, dict[str, Any], str, dict[str, Any]]],
             scores: list[Score | None]) -> None:
        """Fly the flights of the candidates ``todo`` (one task each, hardest flights first, every candidate's
        first flight before any second one), those in the flight log taken from it; each candidate recorded once
        its last flight is in (flown, or skipped by racing: see ``guamtune.tuning.flights``)."""
        b, log = self.bounds, self.flight_log
        flights = hardest_first(b, log.records)
        positions: dict[str, list[int]] = {}
        searches: dict[str, set[int]] = {}
        for j, (_, key, _, h, _) in enumerate(todo):
            positions.setdefault(h, []).append(j)
            searches.setdefault(h, set()).add(key[0])
        outcomes: dict[str, dict[str, Outcome]] = {h: {} for h in positions}
        skipped: dict[str, list[str]] = {h: [] for h in positions}
        reasons: dict[int, str] = {}  # task -> why racing skipped it
        tasks, owners = [], []
        for f in flights:
            for h, js in positions.items():
                old = log.flown.get((h, f))
                if old is not None:
                    outcomes[h][f] = old.outcome
                    self.flights_replayed += 1
                else:
                    tasks.append((todo[js[0]][4], (f,)))
                    owners.append((h, f))
        left = {h: sum(o[0] == h for o in owners) for h in positions}

        def finish(h: str) -> None:
            outcome = combine(b, outcomes[h], skipped[h])
            s, objectives = score_outcome(b, outcome), None
            if skipped[h] and outcome.status == "ok":  # stopped as dominated (a failed one's status is not ok)
                objectives = lower_bounds(b, outcome.metrics, list(outcomes[h]))
                n = min(dominators(objectives, self.pools[k], h) for k in searches[h])
                s = Score(RACED, f"{DOMINATED}{n} evaluated members of its survival pool; {len(skipped[h])} of "
                                 f"{len(b.flight_names)} flights skipped, its objectives are lower bounds", None, None)
            for j in positions[h]:
                pos, key, variables, _, _ = todo[j]
                record = EvaluationRecord(*key, h, variables, s.status, s.error, objectives or s.objectives,
                                          s.constraints, s.feasible, outcome.metrics, outcome.wall_time_s,
                                          outcome.worker, outcome.aero, _now())
                self.writer.append(record)
                scores[pos] = s
                self.evaluated += 1
                self._finished(record, s, replayed=False)

        def raced_out(i: int) -> bool:  # asked from the backend's dispatching thread: it reads copies
            if not b.racing:
                return False
            h = owners[i][0]
            done = dict(outcomes[h])
            over = over_limits(b, done)
            if over:
                reasons[i] = "racing: " + "; ".join(f"{what}: {len(failed)} failed (limit {limit})"
                                                    for what, failed, limit in over)
                return True
            pools = [list(self.pools[k]) for k in searches[h]]
            if not all(len(pool) >= b.population for pool in pools):
                return False
            lower = lower_bounds(b, {f: o.metrics.get(f, {}) for f, o in done.items()}, list(done))
            n = min(dominators(lower, pool, h) for pool in pools)
            if n >= b.population:
                reasons[i] = f"{DOMINATED}{n} evaluated members"
                return True
            return False

        for h, n in left.items():
            if n == 0:
                finish(h)
        try:
            for i, outcome in self.backend.run(tasks, skip=raced_out):
                h, f = owners[i]
                if outcome is None:
                    log.append(FlightRecord(h, f, SKIPPED, reasons[i], {}, finished_at=_now()))
                    skipped[h].append(f)
                    self.flights_skipped += 1
                    self.skipped_dominated += reasons[i].startswith(DOMINATED)
                else:
                    log.append(FlightRecord.of(h, f, outcome, _now()))
                    outcomes[h][f] = outcome
                    self.flights_flown += 1
                left[h] -= 1
                if left[h] == 0:
                    finish(h)
        except InfrastructureError as exc:
            if exc.index is None:
                raise
            h, f = owners[exc.index]
            raise InfrastructureError(f"evaluation {eval_id(todo[positions[h][0]][1])}, flight {f}: {exc}") from None

    # ------------------------------------------------------------------ the search

    def run(self) -> TuningResult:
        b, o = self.bounds, self.options
        try:
            lock = open_run_dir(self.out, b, resume=o.resume, overwrite=o.overwrite,
                                evaluator_fingerprint=self.evaluator_fingerprint)
            try:
                self.previous = self._load_previous() if o.resume else {}
                self.writer = HistoryWriter(self.out / HISTORY_FILE, self.variable_names, self.objective_names,
                                            b.constraint_labels)
                self.flight_log = FlightLog(self.out / FLIGHTS_FILE, resume=o.resume)
                try:
                    self._generations()
                    return self._finish()
                except (KeyboardInterrupt, InfrastructureError) as exc:
                    write_json_atomic(self.out / SUMMARY_FILE, self._summary("interrupted", reason=_reason(exc)))
                    raise
                except TuningError as exc:
                    write_json_atomic(self.out / SUMMARY_FILE, self._summary("failed", reason=str(exc)))
                    raise
                finally:
                    self.writer.close()
                    self.flight_log.close()
            finally:
                lock.close()
        finally:
            self.backend.close()

    def _generations(self) -> None:
        b, K = self.bounds, self.options.searches
        problem = TuningProblem(b, self.evaluate_batch)
        algorithms = []
        for k in range(K):
            algorithm = NSGA2(pop_size=b.population, repair=IntegerRepair(b),
                              sampling=StartingSampling(b.initial_search_points()))
            algorithm.setup(problem, termination=("n_gen", b.generations), seed=b.seed + k)
            algorithms.append(algorithm)
        done = 0
        for gen in range(b.generations):
            t0, n_eval0, n_replay0 = time.perf_counter(), self.evaluated, self.replayed
            self.generation_records = []
            self.pools = [self._parents(a) for a in algorithms]
            pops = [a.ask() for a in algorithms]
            keys = [(k, gen, i) for k, pop in enumerate(pops) for i in range(len(pop))]
            merged = Population.create(*[ind for pop in pops for ind in pop])
            PymooEvaluator().eval(problem, merged, keys=keys)
            for a, pop in zip(algorithms, pops):
                a.tell(infills=pop)
            done += len(keys)
            recs = self.generation_records
            if gen == 0 and all(r.status == "error" for r in recs):
                first = min(recs, key=lambda r: r.key)
                raise TuningError(f"every evaluation of the first generation failed; {first.eval_id}: {first.error}")
            self.stats.append(self._stats(gen, done, self.evaluated - n_eval0, self.replayed - n_replay0,
                                          time.perf_counter() - t0))
            self._write_progress(gen)
            for cb in self.callbacks:
                cb.generation_finished(self.stats[-1])

    def _parents(self, algorithm: NSGA2) -> list[tuple[str, np.ndarray]]:
        """(param hash, objectives) of the feasible members of a search's population (none before generation 0)."""
        pop = algorithm.pop
        if pop is None or len(pop) == 0:
            return []
        return [(param_hash({n: p[n] for n in self.variable_names}), np.array(F, dtype=float))
                for X, F, ok in zip(pop.get("X"), pop.get("F"), pop.get("FEAS"))
                if bool(np.all(ok)) for p in (self.bounds.decode(X),)]

    def _stats(self, gen: int, done: int, evaluated: int, replayed: int, wall: float) -> GenerationStats:
        b, recs = self.bounds, self.generation_records
        per_search = [np.array(F) for F in self.feasible_F]
        everything = np.array([f for F in self.feasible_F for f in F]).reshape(-1, len(b.objectives))
        front = everything[nondominated(everything)]
        best = {name: float(front[:, j].min()) for j, name in enumerate(self.objective_names)} if len(front) else {}
        return GenerationStats(
            generation=gen, generations=b.generations, evaluations_done=done,
            evaluations_total=self.options.searches * b.population * b.generations, evaluated=evaluated,
            replayed=replayed, failed=sum(r.status not in ("ok", RACED) for r in recs),
            hypervolume=hypervolume(front, b.hypervolume_reference),
            hypervolume_per_search=tuple(hypervolume(F[nondominated(F)], b.hypervolume_reference) if len(F) else 0.0
                                         for F in per_search),
            best=best, front_size=len(front), wall_time_s=wall,
            evaluation_time_s=float(sum(r.wall_time_s for r in recs)))

    # ------------------------------------------------------------------ outputs

    def _history(self, last_generation: int) -> pd.DataFrame:
        df = history_frame(self.out, self.spec)
        return df[(df["search"] < self.options.searches) & (df["generation"] <= last_generation)]

    def _summary(self, state: str, chosen: Mapping[str, Any] | None = None, reason: str = "") -> dict[str, Any]:
        b, o = self.bounds, self.options
        old = {}
        if (self.out / SUMMARY_FILE).is_file():
            try:
                old = json.loads((self.out / SUMMARY_FILE).read_text(encoding="utf-8"))
            except ValueError:
                old = {}
        sessions = [s for s in old.get("sessions", []) if s.get("started") != self.started]
        sessions.append({"started": self.started, "updated": _now(), "state": state, "backend": self.backend.description,
                         "evaluated": self.evaluated, "replayed": self.replayed,
                         "wall_time_s": time.perf_counter() - self.clock, "reason": reason})
        return {
            "name": b.name,
            "state": state,
            "versions": _versions(),
            "aero": sorted(self.aero),
            **self.evaluator_fingerprint,
            "backend": self.backend.description,
            "searches": o.searches,
            "seeds": [b.seed + k for k in range(o.searches)],
            "population": b.population,
            "generations": b.generations,
            "scenarios": list(b.scenario_names),
            "sets": {st.name: {"train": len(st.train), "validate": len(st.validate), "max_failures": st.max_failures}
                     for st in b.sets},
            "objectives": [vars(x) for x in b.objectives],
            "constraints": list(b.constraint_labels),
            "hypervolume_reference": b.hypervolume_reference,
            "evaluations": {"finished": sum(s.evaluated + s.replayed for s in self.stats),
                            "evaluated_this_session": self.evaluated, "replayed": self.replayed,
                            "failed": self.failed_total, "lost_to_infrastructure": self.backend.lost},
            "flights": {"flown_this_session": self.flights_flown, "skipped_this_session": self.flights_skipped,
                        "skipped_dominated_this_session": self.skipped_dominated,
                        "from_the_flight_log": self.flights_replayed, "racing": b.racing,
                        "racing_saved": saved_by_racing(self.flight_log.records) if self.flight_log else {},
                        "raced_candidates_this_session": self.raced},
            "per_generation": [s.as_dict() for s in self.stats],
            "chosen": dict(chosen or {}),
            "sessions": sessions,
        }

    def _write_progress(self, gen: int) -> None:
        front = pareto_front(self._history(gen), self.spec)
        write_pareto(front, self.spec, choose(front, self.spec), self.out / PARETO_FILE)
        write_json_atomic(self.out / SUMMARY_FILE, self._summary("running"))

    def _finish(self) -> TuningResult:
        history = self._history(self.bounds.generations - 1)
        front = pareto_front(history, self.spec)
        chosen = choose(front, self.spec)
        write_pareto(front, self.spec, chosen, self.out / PARETO_FILE)
        controllers_dir = self.out / "controllers"
        shutil.rmtree(controllers_dir, ignore_errors=True)
        controllers, described = {}, {}
        for label, i in chosen.items():
            row = front.iloc[i]
            path = controllers_dir / f"{label}.yaml"
            write_controller(path, label, row, self.spec, self.out)
            controllers[label] = path
            described[label] = {"eval_id": row["eval_id"], "file": str(path.relative_to(self.out)),
                                "objectives": {n: float(row[f"obj.{n}"]) for n in self.objective_names}}
        if self.options.figures is not None:
            self.options.figures(self.out, self.spec, history, front, chosen, [s.hypervolume for s in self.stats])
        write_json_atomic(self.out / SUMMARY_FILE, self._summary("finished", described))
        return TuningResult(self.out, front, {k: v["eval_id"] for k, v in described.items()}, controllers,
                            tuple(self.stats), self.evaluated, self.replayed, self.failed_total,
                            time.perf_counter() - self.clock, tuple(sorted(self.aero)), self.backend.description)


def _reason(exc: BaseException) -> str:
    return str(exc) if isinstance(exc, InfrastructureError) else "interrupted (Ctrl-C or SIGTERM)"


def optimize(bounds: TuningBounds, evaluator: Evaluator, options: RunOptions,
             callbacks: Sequence[TuningCallback] = ()) -> TuningResult:
    """Run (or resume) the search of ``bounds`` with ``evaluator``; every output goes to ``options.out_dir``.

    Raises ``GuamtuneInputError`` for bad input (an existing directory without resume/overwrite, a resume
    whose inputs changed, an unreachable scheduler), ``TuningError`` when the search cannot go on, and
    ``InfrastructureError`` when its evaluations cannot run (resumable).
    """
    if options.searches < 1:
        raise GuamtuneInputError(f"--searches must be at least 1, got {options.searches}.")
    return _Run(bounds, evaluator, options, callbacks).run()
