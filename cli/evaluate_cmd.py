"""``guamtune evaluate``: closed-loop flights of one controller (and a baseline) on scenarios."""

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
    ("realtime_factor", "{:.1f}"),
]


def evaluate_command(
    controller: Annotated[str, typer.Argument(help="rslqr, mpc (the paper's defaults), or a controller YAML file.")],
    scenario: Annotated[list[Path], typer.Option("--scenario", help="Scenario YAML (repeat for several).")],
    out: Annotated[Path, typer.Option("--out", help="Results directory.")],
    baseline: Annotated[Optional[str], typer.Option("--baseline", help="A second controller on the same flights, e.g. rslqr.")] = None,
    aero: ScenarioAeroOption = None,
    guam_data: ScenarioGuamDataOption = None,
    figures: Annotated[bool, typer.Option("--figures/--no-figures", help="Write the paper's figures.")] = True,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace the results of an existing directory.")] = False,
) -> None:
    """Fly CONTROLLER (and --baseline) on every scenario; write metrics.json, histories and figures; print a table."""
    from guamtune.control.specs import load_controller
    from guamtune.errors import GuamtuneInputError
    from guamtune.io.results import history_frame, write_json
    from guamtune.scenario.scenario import load_scenario
    from guamtune.simulation.closed_loop import fly
    from guamtune.trim.lpv import load_or_build_lpv
    from guamtune.vehicle import load_vehicle

    check_writable(out, "--out", directory=True)
    if out.exists() and any(out.iterdir()) and not overwrite:
        raise GuamtuneInputError(f"{out}: the results directory exists and is not empty (use --overwrite to replace it).")
    specs = [load_controller(controller)] + ([load_controller(baseline)] if baseline else [])
    scenarios = [load_scenario(p) for p in scenario]
    for i, sc in enumerate(scenarios):  # results, histories and figures are filed by scenario name
        first = next(j for j, other in enumerate(scenarios) if other.name == sc.name)
        if first != i:
            raise GuamtuneInputError(f"{scenario[i]}: key 'name': scenario name '{sc.name}' is also that of the "
                                     f"--scenario before it ({scenario[first]}); the results are filed by name, so "
                                     "give each scenario its own.")
    err = console(stderr=True)
    vehicles, lpvs = {}, {}
    results: dict[str, dict[str, dict]] = {}
    for sc in scenarios:
        key = (aero or sc.vehicle.aero, str(guam_data or sc.vehicle.guam_data or ""), sc.vehicle.rotor_spin,
               sc.vehicle.slow_rotor_blending)
        if key not in vehicles:
            vehicles[key] = load_vehicle(aero=key[0], guam_data=guam_data or sc.vehicle.guam_data,
                                         rotor_spin=sc.vehicle.rotor_spin,
                                         slow_rotor_blending=sc.vehicle.slow_rotor_blending)
            err.print(f"vehicle: aero model '{vehicles[key].aero}' (requested '{key[0]}')")
        vehicle = vehicles[key]
        if vehicle.fingerprint not in lpvs:
            with progress_bar("LPV model") as bar:
                task = bar.add_task("trimming and linearising (cached after the first time)", total=None, note="")

                def lpv_progress(done, total, result):
                    bar.update(task, completed=done, total=total, note=f"u={result.u_fps:g} w={result.w_fps:g}")

                lpvs[vehicle.fingerprint], path, cached = load_or_build_lpv(vehicle, progress=lpv_progress)
            err.print(f"LPV model: {path}{' (cache)' if cached else ' (built)'}")
        lpv = lpvs[vehicle.fingerprint]
        flights = []
        for spec in specs:
            with progress_bar(f"{sc.name} / {spec.name}") as bar:
                task = bar.add_task("flying", total=sc.duration_s, note="")
                flight = fly(sc, spec, vehicle, lpv,
                             progress=lambda t, T: bar.update(task, completed=t, note=f"t = {t:.0f} s"))
            flights.append(flight)
            results.setdefault(sc.name, {})[spec.name] = flight.metrics
            folder = out / sc.name
            folder.mkdir(parents=True, exist_ok=True)
            history_frame(flight, sc.trajectory).to_csv(folder / f"history_{spec.name}.csv", index=False)
            write_json(out / "metrics.json", {"controllers": [s.name for s in specs], "aero": vehicle.aero,
                                              "scenarios": results})
        if figures:
            from guamtune.plotting.flight_plots import plot_flights

            plot_flights(flights, sc.trajectory, out / sc.name)
    _print_table(results, specs)
    console().print(f"wrote {out / 'metrics.json'}, histories and {'figures' if figures else 'no figures'} under {out}")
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
