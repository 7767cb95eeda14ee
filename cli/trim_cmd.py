"""``guamtune trim`` and ``guamtune lpv build``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.table import Table

from guamtune.cli.common import AeroOption, GuamDataOption, check_writable, console, load_vehicle_announced, progress_bar
from guamtune.units import RAD_S_TO_RPM

lpv_app = typer.Typer(name="lpv", help="The LPV model: trims and linear models on a grid, cached.", no_args_is_help=True,
                      add_completion=False, pretty_exceptions_enable=False)


def trim_command(
    u: Annotated[float, typer.Option("--u", help="Heading-frame forward speed \\[ft/s].")],
    w: Annotated[float, typer.Option("--w", help="Heading-frame vertical speed \\[ft/s], positive down (-7.5 climbs).")] = 0.0,
    turn_rate: Annotated[float, typer.Option("--turn-rate", help="Heading rate \\[deg/s], positive right.")] = 0.0,
    altitude: Annotated[float, typer.Option("--altitude", help="Altitude \\[ft] (US 1976 atmosphere).")] = 0.0,
    aero: AeroOption = "auto",
    guam_data: GuamDataOption = None,
) -> None:
    """Trim the vehicle and print the state and the 13 effectors as a table."""
    from guamtune.trim import trim

    _check_trim_request(u, w, turn_rate)
    vehicle = load_vehicle_announced(aero, guam_data)
    r = trim(vehicle, u, w, math.radians(turn_rate), altitude_ft=altitude)
    con = console()
    table = Table(title=f"trim at u = {u:g} ft/s, w = {w:g} ft/s, turn rate = {turn_rate:g} deg/s ({vehicle.aero})")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_column("unit")
    (bu, bv, bw), (p, q, rr) = r.velocity_body_ft_s, r.rates_rad_s
    rows = [("u, v, w (body)", f"{bu:.3f}, {bv:.3f}, {bw:.3f}", "ft/s"),
            ("p, q, r", f"{math.degrees(p):.4f}, {math.degrees(q):.4f}, {math.degrees(rr):.4f}", "deg/s"),
            ("phi", f"{math.degrees(r.phi_rad):.4f}", "deg"), ("theta", f"{math.degrees(r.theta_rad):.4f}", "deg")]
    names = [f"N{k}" for k in range(1, 9)] + ["N9 (pusher)"]
    rows += [(n, f"{r.effectors[k] * RAD_S_TO_RPM:.1f}  ({r.effectors[k]:.3f} rad/s)", "RPM")
             for k, n in enumerate(names)]
    rows += [(n, f"{math.degrees(r.effectors[9 + k]):.4f}", "deg") for k, n in enumerate(["flap", "aileron", "elevator", "rudder"])]
    rows += [("residual (max |acceleration|)", f"{r.residual:.2e}", "ft/s^2, rad/s^2"),
             ("effectors at a limit", ", ".join(r.at_limit) or "none", ""), ("status", r.message, "")]
    for row in rows:
        table.add_row(*row)
    con.print(table)
    if not r.success:
        console(stderr=True).print(f"error: trim failed: {r.message}; residual reached {r.residual:.3e}")
        raise typer.Exit(1)


def _check_trim_request(u_fps: float, w_fps: float, turn_rate_deg_s: float) -> None:
    """The trim envelope in the options' own units, so that a request outside it is reported as it was given."""
    from guamtune.errors import GuamtuneInputError
    from guamtune.trim.equilibrium import MAX_AIRSPEED_FPS, MAX_TURN_RATE_RPS, MAX_VERTICAL_SPEED_FPS

    w_max, turn_max = MAX_VERTICAL_SPEED_FPS, math.degrees(MAX_TURN_RATE_RPS)
    bad = [text for ok, text in (
        (0.0 <= u_fps <= MAX_AIRSPEED_FPS, f"--u {u_fps:g} ft/s (0 to {MAX_AIRSPEED_FPS:.1f} ft/s)"),
        (abs(w_fps) <= w_max, f"--w {w_fps:g} ft/s (-{w_max:g} to {w_max:g} ft/s)"),
        (abs(turn_rate_deg_s) <= turn_max, f"--turn-rate {turn_rate_deg_s:g} deg/s (-{turn_max:.1f} to {turn_max:.1f} deg/s)"),
    ) if not ok]
    if bad:
        raise GuamtuneInputError(f"guamtune trim: outside the trim envelope: {'; '.join(bad)}.")


@lpv_app.command("build")
def lpv_build(
    out: Annotated[Optional[Path], typer.Option("--out", help="Also write the model to this .npz file.")] = None,
    figures: Annotated[Optional[Path], typer.Option("--figures", help="Write the trim-schedule and eigenvalue figures here.")] = None,
    aero: AeroOption = "auto",
    guam_data: GuamDataOption = None,
    rebuild: Annotated[bool, typer.Option("--rebuild", help="Ignore the cache.")] = False,
) -> None:
    """Trim and linearise over the default grid (0-220 ft/s, seven climb rates, sea level and 5,000 ft); cached by key."""
    import shutil

    from guamtune.trim.lpv import LPVGrid, build_lpv, load_or_build_lpv

    if out is not None:
        check_writable(out, "--out", directory=False)
    if figures is not None:
        check_writable(figures, "--figures", directory=True)
    vehicle = load_vehicle_announced(aero, guam_data)
    grid = LPVGrid()
    n = grid.size
    with progress_bar("LPV grid") as bar:
        task = bar.add_task("trimming and linearising", total=n, note="")

        def progress(done, total, result):
            bar.update(task, completed=done, note=f"u={result.u_fps:g} w={result.w_fps:g} res={result.residual:.0e}")

        if rebuild:
            model = build_lpv(vehicle, grid, progress=progress)
            path, cached = None, False
        else:
            model, path, cached = load_or_build_lpv(vehicle, grid, progress=progress)
            bar.update(task, completed=n)
    con = console()
    failed = int((~model.success).sum())
    con.print(f"LPV model: {n} grid points, {n - failed} trimmed, worst residual {model.residual[model.success].max():.1e}"
              f"{' (loaded from cache)' if cached else ''}")
    if path is not None:
        con.print(f"cache: {path}")
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        if path is not None:
            shutil.copyfile(path, out)
        else:
            model.save(out)
        con.print(f"wrote {out}")
    if figures is not None:
        from guamtune.plotting.trim_plots import plot_lpv_eigenvalues, plot_trim_schedule

        figures.mkdir(parents=True, exist_ok=True)
        table = None
        if vehicle.aero == "polynomial":
            import pandas as pd

            table = pd.read_csv(vehicle.database.path / "trim_table_poly.csv") if (vehicle.database.path / "trim_table_poly.csv").is_file() else None
        plot_trim_schedule(model, figures / "trim_schedule.png", table, f"Trim schedule ({vehicle.aero} model)"
                           + (" against GUAM's trim table (markers)" if table is not None else ""))
        plot_lpv_eigenvalues(model, figures / "lpv_eigenvalues.png")
        con.print(f"wrote {figures / 'trim_schedule.png'} and {figures / 'lpv_eigenvalues.png'}")
    if failed:
        raise typer.Exit(1)
