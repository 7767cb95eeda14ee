"""``guamtune optimize`` (NSGA-II search of MPC parameters) and ``guamtune plot-pareto``."""

from __future__ import annotations

import signal
import time
from contextlib import contextmanager, nullcontext
from pathlib import Path
from typing import Annotated, Iterator, Optional

import typer
from rich.table import Table

from guamtune.cli.common import ScenarioAeroOption, ScenarioGuamDataOption, check_writable, console, progress_bar


def _make_evaluator(bounds, aero, guam_data):
    """The closed-loop evaluator (``guamtune.tuning.flight_evaluator.make_evaluator(bounds, scenarios, aero,
    guam_data)``, ``scenarios`` the loaded scenarios of ``bounds.scenarios``), prepared here (vehicle, LPV cache)
    before workers start."""
    from guamtune.scenario import load_scenario
    from guamtune.tuning.flight_evaluator import make_evaluator

    scenarios = tuple(load_scenario(s.path) for s in bounds.scenarios)
    evaluator = make_evaluator(bounds, scenarios, aero=aero, guam_data=guam_data)
    prepare = getattr(evaluator, "prepare", None)
    if callable(prepare):
        err = console(stderr=True)
        loading = "loading (the LPV model is built and cached the first time)"
        if err.is_terminal:
            with progress_bar("vehicle and LPV model") as bar:
                bar.add_task(loading, total=None, note="")
                vehicles = prepare()
        else:
            err.print(f"vehicle and LPV model: {loading}")
            vehicles = prepare()
        err.print("vehicle: " + ", ".join(f"aero model {v} on {n}" for n, v in vehicles.items()))
    return evaluator


def optimize_command(
    bounds_file: Annotated[Path, typer.Option("--bounds", help="Bounds YAML: variables, objectives, constraints, "
                                                               "search size, scenarios.")],
    out: Annotated[Path, typer.Option("--out", help="Search directory (history, front, controllers, figures).")],
    scenario: Annotated[Optional[list[Path]], typer.Option(
        "--scenario", help="Scenario YAML to fly instead of the bounds file's list (repeat for several).")] = None,
    add_scenario: Annotated[Optional[list[Path]], typer.Option(
        "--add-scenario", help="Scenario YAML to fly besides the bounds file's (repeat); constraints with "
                               "'scenario: all' apply to it.")] = None,
    resume: Annotated[bool, typer.Option("--resume", help="Continue the search in --out; finished evaluations "
                                                          "are not repeated.")] = False,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace the search in --out.")] = False,
    jobs: Annotated[int, typer.Option("--jobs", help="Parallel evaluations on this machine (joblib, loky).")] = 1,
    scheduler: Annotated[Optional[str], typer.Option(
        "--scheduler", help="Dask scheduler address (tcp://HOST:PORT): evaluate on its cluster.")] = None,
    searches: Annotated[int, typer.Option("--searches", help="Independent searches (seeds seed..seed+K-1) run "
                                                             "side by side; their fronts are merged.")] = 1,
    generations: Annotated[Optional[int], typer.Option("--generations", help="Override the bounds' generations "
                                                                             "(a resumed search may be extended).")] = None,
    population: Annotated[Optional[int], typer.Option("--population", help="Override the bounds' population.")] = None,
    seed: Annotated[Optional[int], typer.Option("--seed", help="Override the bounds' seed.")] = None,
    initial: Annotated[Optional[list[Path]], typer.Option(
        "--initial", help="Controller YAML (e.g. a search's controllers/knee.yaml) to put in the first generation "
                          "(repeat for several; a resumed search needs the same).")] = None,
    aero: ScenarioAeroOption = None,
    guam_data: ScenarioGuamDataOption = None,
    retries: Annotated[int, typer.Option(
        "--retries", help="How many times an evaluation lost to the infrastructure (a dead worker process, a lost "
                          "Dask task) is run again before the search stops as interrupted; such a loss is never "
                          "scored as infeasible.")] = 3,
    worker_timeout: Annotated[float, typer.Option(
        "--worker-timeout", metavar="SECONDS", help="How long to wait when the Dask cluster has no worker left, "
                                                    "before the search stops as interrupted.")] = 300.0,
) -> None:
    """Tune the MPC by NSGA-II: every candidate flies the scenarios; write the Pareto front and chosen controllers.

    Objectives and constraints name scenarios by their 'name'; --scenario replaces the bounds' scenarios, --add-scenario adds.
    Every finished evaluation is in OUT/history.csv at once: continue an interrupted search with the same command and --resume.
    Progress: a live bar on a terminal, one line per generation otherwise (CI, a pipe, nohup).
    """
    from guamtune.errors import GuamtuneInputError
    from guamtune.plotting.pareto import plot_run
    from guamtune.tuning import RunOptions, TuningError, load_bounds, optimize
    from guamtune.tuning.bounds import with_initial_controllers
    from guamtune.tuning.backends import InfrastructureError

    if scheduler and jobs != 1:
        raise GuamtuneInputError("--jobs and --scheduler exclude each other: the cluster's workers run the jobs.")
    check_writable(out, "--out", directory=True)
    bounds = load_bounds(bounds_file, scenarios=scenario or None, add_scenarios=add_scenario or ())
    bounds = bounds.with_search(population=population, generations=generations, seed=seed)
    if initial:
        bounds = with_initial_controllers(bounds, initial)
    evaluator = _make_evaluator(bounds, aero, guam_data)
    names = [o.name for o in bounds.objectives]
    err = console(stderr=True)
    err.print(f"search '{bounds.name}': {len(bounds.variables)} variables, objectives {', '.join(names)}; "
              f"scenarios {', '.join(bounds.scenario_names) or 'none'}"
              + "".join(f"; set {st.name} ({len(st.train)} train, {len(st.validate)} validate flights)"
                        for st in bounds.sets)
              + f"; {searches} x population {bounds.population} x "
              f"{bounds.generations} generations (seed {bounds.seed})"
              + (f"; {len(bounds.initial)} initial candidates" if bounds.initial else ""))

    total = searches * bounds.population * bounds.generations
    options = RunOptions(out, searches=searches, jobs=jobs, scheduler=scheduler, resume=resume, overwrite=overwrite,
                         figures=plot_run, retries=retries, worker_timeout_s=worker_timeout)
    resumable = f"the finished evaluations are in {out / 'history.csv'}; continue with --resume."
    live = err.is_terminal
    try:
        with _sigterm_as_ctrl_c() as signals, (progress_bar("evaluations") if live else nullcontext()) as bar:
            task = bar.add_task(f"generation 1/{bounds.generations}", total=total, note="") if live else None
            result = optimize(bounds, evaluator, options, callbacks=[_progress(bounds, err, bar, task)])
    except TuningError as exc:
        err.print(f"error: the search failed: {exc}")
        raise typer.Exit(1)
    except InfrastructureError as exc:
        err.print(f"interrupted: {exc}; {resumable}")
        raise typer.Exit(1)
    except KeyboardInterrupt:
        err.print(f"interrupted: {resumable}")
        raise typer.Exit(128 + (signals[0] if signals else signal.SIGINT))
    _report(result, bounds)
    if not result.controllers:
        err.print("error: no feasible controller was found (every run failed or violated a constraint).")
        raise typer.Exit(1)
    if any(s.validate for s in bounds.sets):
        _validate(out, bounds, evaluator, jobs, scheduler)


@contextmanager
def _sigterm_as_ctrl_c() -> Iterator[list[int]]:
    """SIGTERM (``kill``, a batch system's stop) stops the search as Ctrl-C does; yields the signals received."""
    received: list[int] = []

    def stop(signum, frame) -> None:
        received.append(signum)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield received
    finally:
        signal.signal(signal.SIGTERM, previous)


def _progress(bounds, err, bar, task):
    """The search's progress: the live ``bar`` on a terminal, showing the generation being flown; without one
    (``bar`` None: CI, a pipe, nohup) one line per generation on ``err``."""
    from guamtune.tuning import TuningCallback

    class Progress(TuningCallback):
        def __init__(self) -> None:
            self.failed, self.note, self.start = 0, "", time.monotonic()

        def evaluation_finished(self, record, replayed) -> None:
            self.failed += record.status != "ok"
            if bar is not None:
                bar.update(task, advance=1, note=f"{self.note}failed {self.failed}")

        def generation_finished(self, stats) -> None:
            best = (" ".join(f"{o.name} {o.metric_value(stats.best[o.name]):.4g}" for o in bounds.objectives)
                    if stats.best else "no feasible run yet")
            if bar is None:
                err.print(f"generation {stats.generation + 1}/{stats.generations}: {stats.evaluations_done}/"
                          f"{stats.evaluations_total} evaluations done, {self.failed} failed; best {best}; "
                          f"hypervolume {stats.hypervolume:.4g}; {time.monotonic() - self.start:.1f} s elapsed")
                return
            self.note = f"HV {stats.hypervolume:.4g} | best {best} | "
            flying = min(stats.generation + 2, stats.generations)
            bar.update(task, description=f"generation {flying}/{stats.generations}", completed=stats.evaluations_done,
                       note=f"{self.note}failed {self.failed}")

        def waiting_for_workers(self, timeout_s: float) -> None:
            (err if bar is None else bar.console).print(f"no Dask workers: waiting (timeout {timeout_s:g} s)")

    return Progress()


def _report(result, bounds) -> None:
    from guamtune.metrics import metric_label

    con = console()
    table = Table(title=f"chosen controllers ({len(result.front)} on the front)")
    table.add_column("controller")
    table.add_column("eval_id")
    for o in bounds.objectives:
        table.add_column(f"{o.name}\n{metric_label(o.metric)}\non {o.scenario}", justify="right")
    table.add_column("file")
    for label, path in result.controllers.items():
        row = result.front[result.front["eval_id"] == result.chosen[label]].iloc[0]
        values = [f"{o.metric_value(row[f'obj.{o.name}']):.4g}" for o in bounds.objectives]
        table.add_row(label, result.chosen[label], *values, str(path))
    con.print(table)
    hv = result.generations[-1].hypervolume if result.generations else 0.0
    con.print(f"{result.evaluated} evaluated, {result.replayed} from the history, {result.failed} failed; "
              f"hypervolume {hv:.4g}; {result.wall_time_s:.1f} s on {result.backend}"
              + (f"; aero model {', '.join(result.aero)}" if result.aero else ""))
    con.print(f"results: {result.out_dir}")


def plot_pareto_command(
    directory: Annotated[Path, typer.Argument(help="A search directory (finished or running).")],
    objectives: Annotated[Optional[str], typer.Option(
        "--objectives", help="Two or three objective names, comma-separated: one 2D or 3D front.")] = None,
    out: Annotated[Optional[Path], typer.Option("--out", help="The front figure's file (with --objectives).")] = None,
) -> None:
    """Pareto-front figures of a search: all evaluations faint, the front bold, the chosen controllers labelled."""
    from guamtune.errors import GuamtuneInputError
    from guamtune.plotting.pareto import plot_pareto

    names = [n.strip() for n in objectives.split(",") if n.strip()] if objectives else None
    if out is not None and not names:
        raise GuamtuneInputError("--out names the figure of --objectives: give both (without them every figure "
                                 "goes to DIR/figures).")
    if out is not None:
        check_writable(out, "--out", directory=False)
    elif directory.is_dir():
        check_writable(directory / "figures", "the figures folder", directory=True)
    for path in plot_pareto(directory, names, out):
        console().print(str(path))


def _validate(directory: Path, bounds, evaluator, jobs: int, scheduler: Optional[str], controllers=()) -> None:
    """Fly the search's chosen controllers (and ``controllers``) on the validate splits; print and write the table
    and the figure."""
    from guamtune.plotting.validation import plot_validation
    from guamtune.tuning.validate import validate_run

    err = console(stderr=True)
    n = sum(len(s.validate) for s in bounds.sets)
    err.print(f"validate: the chosen controllers fly the {n} validate flights of {directory}")
    v = validate_run(directory, bounds, evaluator, jobs=jobs, scheduler=scheduler, controllers=controllers)
    figure = plot_validation(v.table, v.csv.with_name("validation.png"))
    con = console()
    table = Table(title=f"train vs validate ({v.flights_flown} flights flown)")
    for col in v.table.columns:
        table.add_column(col, justify="right" if v.table[col].dtype.kind in "fi" else "left")
    for _, r in v.table.iterrows():
        table.add_row(*(f"{x:.4g}" if isinstance(x, float) else str(x) for x in r))
    con.print(table)
    con.print(f"validation: {v.markdown}, {v.csv}, {figure}")


def validate_command(
    directory: Annotated[Path, typer.Argument(help="A finished search directory.")],
    bounds_file: Annotated[Optional[Path], typer.Option(
        "--bounds", help="The search's bounds file (default: the one it ran with, from run.json).")] = None,
    jobs: Annotated[int, typer.Option("--jobs", help="Parallel flights on this machine (joblib, loky).")] = 1,
    scheduler: Annotated[Optional[str], typer.Option(
        "--scheduler", help="Dask scheduler address (tcp://HOST:PORT): fly on its cluster.")] = None,
    aero: ScenarioAeroOption = None,
    guam_data: ScenarioGuamDataOption = None,
    controllers: Annotated[Optional[list[str]], typer.Option(
        "--controller", help="Also fly this controller (a shipped name or a controller file, any kind) on the "
                             "validate flights, as a baseline beside the chosen ones (repeatable).")] = None,
) -> None:
    """Fly a search's chosen controllers (knee, best of each objective) on its sets' validate flights, never flown
    in the search, and any --controller beside them; write DIR/validate/validation.{md,csv,png} (train against
    validate)."""
    from guamtune.control.specs import load_controller
    from guamtune.errors import GuamtuneInputError
    from guamtune.tuning import load_bounds
    from guamtune.tuning.rundir import read_run_file

    if scheduler and jobs != 1:
        raise GuamtuneInputError("--jobs and --scheduler exclude each other: the cluster's workers run the jobs.")
    path = bounds_file or Path(read_run_file(directory)["bounds"])
    bounds = load_bounds(path)
    specs = [load_controller(c) for c in controllers or ()]
    check_writable(directory / "validate", "the validate folder", directory=True)
    _validate(directory, bounds, _make_evaluator(bounds, aero, guam_data), jobs, scheduler, specs)


def rescore_command(
    directory: Annotated[Path, typer.Argument(help="A search directory.")],
    bounds_file: Annotated[Path, typer.Option("--bounds", help="Bounds of the same variables and flights, scored "
                                                               "otherwise (e.g. another aggregate).")],
    out: Annotated[Path, typer.Option("--out", help="Where the re-scored front goes (a CSV file).")],
) -> None:
    """Re-score a search's history with other objectives or constraints, from its recorded per-flight metrics
    (nothing flies); write the new front (pareto.csv's columns) and print its chosen controllers."""
    from guamtune.tuning import load_bounds
    from guamtune.tuning.results import choose, pareto_front, rescore, write_pareto
    from guamtune.tuning.rundir import RunSpec

    check_writable(out, "--out", directory=False)
    bounds = load_bounds(bounds_file)
    spec = RunSpec.from_bounds(bounds)
    front = pareto_front(rescore(directory, bounds), spec)
    chosen = choose(front, spec)
    write_pareto(front, spec, chosen, out)
    con = console()
    for label, i in chosen.items():
        con.print(f"{label}: {front.iloc[i]['eval_id']} " + ", ".join(
            f"{o.name} {front.iloc[i][f'obj.{o.name}']:.4g}" for o in spec.objectives))
    con.print(f"front of {len(front)}: {out}")
