"""``guamtune evaluate``: closed-loop flights of one controller (and baselines) on scenarios, compared."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.table import Table

from guamtune.cli.common import ScenarioAeroOption, ScenarioGuamDataOption, check_writable, console, progress_bar

#: The metrics of the table and their formats; their labels are ``guamtune.metrics.METRIC_LABELS``.
TABLE_METRICS = [
    ("max_path_deviation_ft", "{:.2f}"),
    ("rms_position_error_ft", "{:.2f}"),
    ("max_position_error_ft", "{:.2f}"),
    ("rms_velocity_error_ft_s", "{:.3f}"),
    ("max_abs_roll_deg", "{:.2f}"),
    ("max_abs_pitch_deg", "{:.2f}"),
    ("rms_roll_rate_deg_s", "{:.3f}"),
    ("rms_pitch_rate_deg_s", "{:.3f}"),
    ("control_effort_rms", "{:.4f}"),
    ("control_rate_rms", "{:.4f}"),
    ("rms_specific_force_deviation_g", "{:.4f}"),
    ("rms_jerk_g_s", "{:.4f}"),
    ("lateral_error_in_longitudinal_rms_ft", "{:.2f}"),
    ("longitudinal_error_in_lateral_rms_ft", "{:.2f}"),
    ("constraints_satisfied", "{}"),
    ("command_saturation_time_fraction", "{:.3f}"),
    ("most_saturated_command", "{}"),
    ("output_saturation_time_fraction", "{:.3f}"),
    ("energy_estimate_kwh", "{:.2f}"),
    ("solver_fallbacks", "{}"),
    ("solver_mean_solve_ms", "{:.3f}"),
    ("completed", "{}"),
    ("stop_reason", "{}"),
    ("fault_knowledge", "{}"),
    ("realtime_factor", "{:.1f}"),
]


def evaluate_command(
    controller: Annotated[str, typer.Argument(help="rslqr, mpc (the paper's defaults), or a controller YAML file.")],
    scenario: Annotated[list[Path], typer.Option("--scenario", help="Scenario YAML (repeat for several).")],
    out: Annotated[Path, typer.Option("--out", help="Results directory.")],
    baseline: Annotated[Optional[list[str]], typer.Option(
        "--baseline", help="Another controller on the same flights, e.g. rslqr (repeat for several).")] = None,
    fault_knowledge: Annotated[Optional[list[str]], typer.Option(
        "--fault-knowledge", help="Fly every controller with this fault knowledge (none, measured, estimated, "
                                  "declared), named <controller>_<mode>; repeat to fly each with several.",
        show_default=False)] = None,
    aero: ScenarioAeroOption = None,
    guam_data: ScenarioGuamDataOption = None,
    figures: Annotated[bool, typer.Option("--figures/--no-figures", help="Write the paper's figures.")] = True,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace the results of an existing directory.")] = False,
) -> None:
    """Fly CONTROLLER (and each --baseline) on every scenario; write metrics.json, comparison.md and .csv,
    histories and figures of all of them overlaid; print a table."""
    from guamtune.control.specs import load_controller, with_fault_knowledge
    from guamtune.errors import GuamtuneInputError
    from guamtune.flight import FlightSetup, vehicle_request
    from guamtune.flight.export import comparison_frame, history_frame, write_comparison, write_json
    from guamtune.scenario.scenario import load_scenario
    from guamtune.trim.lpv import load_or_build_lpv

    check_writable(out, "--out", directory=True)
    if out.exists() and any(out.iterdir()) and not overwrite:
        raise GuamtuneInputError(f"{out}: the results directory exists and is not empty (use --overwrite to replace it).")
    specs = [load_controller(c) for c in [controller, *(baseline or [])]]
    if fault_knowledge:
        specs = [with_fault_knowledge(spec, mode) for spec in specs for mode in fault_knowledge]
    names = [spec.name for spec in specs]
    if len(set(names)) != len(names):  # results, histories and figures are filed by controller name too
        twice = sorted({n for n in names if names.count(n) > 1})
        raise GuamtuneInputError(f"controller and --baseline: the controller name(s) {', '.join(twice)} are given "
                                 "more than once (a controller file's 'name' labels its results; give each its own).")
    scenarios = [load_scenario(p) for p in scenario]
    for i, sc in enumerate(scenarios):  # results, histories and figures are filed by scenario name
        first = next(j for j, other in enumerate(scenarios) if other.name == sc.name)
        if first != i:
            raise GuamtuneInputError(f"{scenario[i]}: key 'name': scenario name '{sc.name}' is also that of the "
                                     f"--scenario before it ({scenario[first]}); the results are filed by name, so "
                                     "give each scenario its own.")
    err = console(stderr=True)

    def on_vehicle(requested, vehicle) -> None:
        err.print(f"vehicle: aero model '{vehicle.aero}' (requested '{requested}')")

    def load_lpv(vehicle):
        with progress_bar("LPV model") as bar:
            task = bar.add_task("trimming and linearising (cached after the first time)", total=None, note="")

            def lpv_progress(done, total, result):
                bar.update(task, completed=done, total=total, note=f"u={result.u_fps:g} w={result.w_fps:g}")

            lpv, path, cached = load_or_build_lpv(vehicle, progress=lpv_progress)
        err.print(f"LPV model: {path}{' (cache)' if cached else ' (built)'}")
        return lpv

    setup = FlightSetup.load(scenarios, [vehicle_request(sc, aero, guam_data) for sc in scenarios], load_lpv=load_lpv,
                             on_vehicle=on_vehicle)
    results: dict[str, dict[str, dict]] = {}
    for sc in scenarios:
        flights = []
        for spec in specs:
            with progress_bar(f"{sc.name} / {spec.name}") as bar:
                task = bar.add_task("flying", total=sc.duration_s, note="")
                flight = setup.fly(spec, sc.name,
                                   progress=lambda t, T: bar.update(task, completed=t, note=f"t = {t:.0f} s"))
            flights.append(flight)
            results.setdefault(sc.name, {})[spec.name] = flight.metrics
            folder = out / sc.name
            folder.mkdir(parents=True, exist_ok=True)
            history_frame(flight, sc.trajectory).to_csv(folder / f"history_{spec.name}.csv", index=False)
            write_json(out / "metrics.json", {"controllers": [s.name for s in specs],
                                              "aero": setup.vehicles[sc.name].aero, "scenarios": results})
        if figures:
            from guamtune.plotting.flight_plots import plot_flights

            plot_flights(flights, sc.trajectory, out / sc.name)
    _print_table(results, specs)
    csv_path, md_path = write_comparison(out, comparison_frame(results, names))
    console().print(f"wrote {out / 'metrics.json'}, {md_path.name}, {csv_path.name}, histories and "
                    f"{'figures' if figures else 'no figures'} under {out}")
    if any(not m.get("completed", False) for per in results.values() for m in per.values()):
        raise typer.Exit(1)


def _print_table(results: dict, specs) -> None:
    from guamtune.metrics import metric_label

    table = Table(title="closed-loop metrics")
    table.add_column("metric")
    cols = [(sc, s.name) for sc in results for s in specs if s.name in results[sc]]
    for sc, name in cols:
        table.add_column(f"{sc}\n{name}", justify="right")
    for key, fmt in TABLE_METRICS:
        row = []
        for sc, name in cols:
            v = results[sc][name].get(key)
            row.append("-" if v is None or v == "" else (fmt.format(v) if not isinstance(v, str) else v))
        table.add_row(metric_label(key), *row)
    console().print(table)
