"""The paper's figures of closed-loop flights: any number of controllers overlaid on one scenario, reference dashed,
and the path deviation over time (at flight scale the 3D view cannot show errors of a few feet); titles say what
each controller knew of faults.  The time axes are shaded by the first flight's regime (hover, transition, the
lift rotors' fade, wing-borne: ``guamtune.vehicle.regime``), with its rotor stops and restarts marked."""

from __future__ import annotations

import os
import textwrap
from pathlib import Path
from typing import Sequence

import numpy as np

from guamtune.flight.closed_loop import FlightResult
from guamtune.metrics import metric_label, path_distance
from guamtune.plotting.style import plt, save_figure
from guamtune.units import G_FT_S2, RAD_S_TO_RPM
from guamtune.vehicle.regime import REGIME, RotorRegime

#: The regimes' shading, from the slowest: (name, colour).
REGIME_SHADES = (("hover", "none"), ("transition", "tab:olive"), ("fade", "tab:orange"), ("wing-borne", "tab:cyan"))


def _heading_frame(velocity_ned: np.ndarray, psi: np.ndarray) -> np.ndarray:
    c, s = np.cos(psi), np.sin(psi)
    return np.stack([c * velocity_ned[:, 0] + s * velocity_ned[:, 1], -s * velocity_ned[:, 0] + c * velocity_ned[:, 1],
                     velocity_ned[:, 2]], axis=1)


def plot_flights(flights: Sequence[FlightResult], trajectory, out_dir: str | os.PathLike[str]) -> list[Path]:
    """Write the six figures of the paper for ``flights`` (same scenario) into ``out_dir``, the 3D trajectory with
    the path deviation beneath it, and ``path_deviation.png``; returns their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    colors = flight_colors(len(flights))
    t_end = max(f.log.time_s[-1] for f in flights)
    t_ref = np.linspace(0.0, t_end, 2000)
    ref = trajectory.evaluate(t_ref)
    title = f"{flights[0].scenario} ({knowledge_text(flights)})"
    paths = []

    # 1. 3D trajectory, with the path deviation beneath it
    fig = plt.figure(figsize=(9, 9.5))
    grid = fig.add_gridspec(2, 1, height_ratios=(3.2, 1.0))
    ax = fig.add_subplot(grid[0], projection="3d")
    p = ref.position_ned_ft
    ax.plot(p[:, 1], p[:, 0], -p[:, 2], "k--", lw=1.2, label="reference")
    for f, c in zip(flights, colors):
        q = f.log.position_ned_ft
        ax.plot(q[:, 1], q[:, 0], -q[:, 2], color=c, lw=1.1, label=f.controller)  # its deviation: the panel below
    ax.set_xlabel("east [ft]")
    ax.set_ylabel("north [ft]")
    ax.set_zlabel("altitude [ft]")
    ax.set_title(f"{title}: trajectory")
    _legend(ax, len(flights), loc="upper left")
    _deviation_panel(fig.add_subplot(grid[1]), flights, trajectory, colors)
    paths.append(save_figure(fig, out / "trajectory_3d.png"))

    # 1b. path deviation and position error over time
    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    _deviation_panel(axes[0], flights, trajectory, colors)
    axes[0].set_xlabel("")
    for f, c in zip(flights, colors):
        t, pos = _finite(f)
        err = np.linalg.norm(pos - trajectory.evaluate(t).position_ned_ft, axis=1)
        rms = f.metrics["rms_position_error_ft"]
        axes[1].plot(t, err, color=c, lw=1.0, label=f"{f.controller}: {metric_label('rms_position_error_ft')} {rms:.2f}")
    axes[1].set_ylabel(metric_label("position_error_ft"))
    axes[1].set_title("distance to the reference's position at the same time (being early or late counts)", fontsize=9)
    axes[1].set_xlabel("time [s]")
    _shade_regimes(axes, flights[0])
    _legend(axes[1], len(flights))
    fig.suptitle(f"{title}: path deviation and position error")
    paths.append(save_figure(fig, out / "path_deviation.png"))

    # 2. translational (heading frame) and rotational velocities
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharex=True)
    vh_ref = _heading_frame(ref.velocity_ned_ft_s, ref.heading_rad)
    labels = ["Vx (heading frame) [ft/s]", "Vy (heading frame) [ft/s]", "Vz (heading frame, down) [ft/s]"]
    for j in range(3):
        axes[0, j].plot(t_ref, vh_ref[:, j], "k--", lw=1.1, label="reference")
        axes[0, j].set_title(labels[j])
    rate_labels = ["roll rate p [deg/s]", "pitch rate q [deg/s]", "yaw rate r [deg/s]"]
    for f, c in zip(flights, colors):
        t = f.log.time_s
        vh = _heading_frame(f.log.velocity_ned_ft_s, f.log.euler_rad[:, 2])
        for j in range(3):
            axes[0, j].plot(t, vh[:, j], color=c, lw=1.0, label=f.controller)
            axes[1, j].plot(t, np.degrees(f.log.rates_rad_s[:, j]), color=c, lw=0.9, label=f.controller)
    axes[1, 2].plot(t_ref, np.degrees(ref.heading_rate_rad_s), "k--", lw=1.1, label="reference heading rate")
    for j in range(3):
        axes[1, j].set_title(rate_labels[j])
        axes[1, j].set_xlabel("time [s]")
    _shade_regimes(axes, flights[0])
    _legend(axes[0, 0], len(flights))
    _legend(axes[1, 2], len(flights))
    fig.suptitle(f"{title}: translational and rotational velocities")
    paths.append(save_figure(fig, out / "velocities.png"))

    # 3. roll and pitch
    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    speed = np.hypot(ref.velocity_ned_ft_s[:, 0], ref.velocity_ned_ft_s[:, 1])
    axes[0].plot(t_ref, np.degrees(np.arctan(speed * ref.heading_rate_rad_s / G_FT_S2)), "k--", lw=1.1,
                 label="coordinated-turn bank of the reference")
    for f, c in zip(flights, colors):
        axes[0].plot(f.log.time_s, np.degrees(f.log.euler_rad[:, 0]), color=c, lw=1.0, label=f.controller)
        axes[1].plot(f.log.time_s, np.degrees(f.log.euler_rad[:, 1]), color=c, lw=1.0, label=f.controller)
    for ax, name in zip(axes, ["roll phi [deg]", "pitch theta [deg]"]):
        ax.axhline(30.0, color="0.5", lw=0.8, ls=":")
        ax.axhline(-30.0, color="0.5", lw=0.8, ls=":", label="constraint +-30 deg")
        ax.set_ylabel(name)
    axes[1].set_xlabel("time [s]")
    _shade_regimes(axes, flights[0])
    _legend(axes[0], len(flights))
    fig.suptitle(f"{title}: roll and pitch")
    paths.append(save_figure(fig, out / "attitude.png"))

    # 4. control surfaces and pusher
    fig, axes = plt.subplots(5, 1, figsize=(10, 10), sharex=True)
    names = ["flap [deg]", "aileron [deg]", "elevator [deg]", "rudder [deg]", "pusher N9 [RPM]"]
    for f, c in zip(flights, colors):
        cmd = f.log.commands
        for j in range(4):
            axes[j].plot(f.log.time_s, np.degrees(cmd[:, 9 + j]), color=c, lw=0.9, label=f.controller)
        axes[4].plot(f.log.time_s, f.log.effectors[:, 8] * RAD_S_TO_RPM, color=c, lw=0.9, label=f.controller)
    for ax, name in zip(axes, names):
        ax.set_ylabel(name, fontsize=8)
    axes[-1].set_xlabel("time [s]")
    _shade_regimes(axes, flights[0])
    _legend(axes[0], len(flights))
    fig.suptitle(f"{title}: control surfaces (commands) and pusher speed")
    paths.append(save_figure(fig, out / "surfaces_pusher.png"))

    # 5-6. front and rear rotors
    for fname, rotors, row in (("rotors_front.png", (1, 3, 5, 7), "front"), ("rotors_rear.png", (2, 4, 6, 8), "rear")):
        fig, axes = plt.subplots(4, 1, figsize=(10, 9), sharex=True)
        for ax, n in zip(axes, rotors):
            for f, c in zip(flights, colors):
                ax.plot(f.log.time_s, f.log.effectors[:, n - 1] * RAD_S_TO_RPM, color=c, lw=0.9,
                        label=f"{f.controller} (actual)")
                ax.plot(f.log.time_s, f.log.commands[:, n - 1] * RAD_S_TO_RPM, color=c, lw=0.6, ls=":", alpha=0.8,
                        label=f"{f.controller} (command)")
            ax.set_ylabel(f"N{n} [RPM]")
        axes[-1].set_xlabel("time [s]")
        _shade_regimes(axes, flights[0])
        axes[0].legend(fontsize=7, ncol=2)
        fig.suptitle(f"{title}: {row} rotors")
        paths.append(save_figure(fig, out / fname))
    return paths


def regime_spans(time_s: np.ndarray, airspeed_fps: np.ndarray, regime: RotorRegime = REGIME):
    """``(spans, stops, restarts)``: the ``(regime name, start, end)`` runs over time (hover below the floor
    release, transition to the fade's start, fade to its end, wing-borne from there), and the times the lift
    rotors stop and restart (the regime's hysteresis along the flight)."""
    edges = (regime.hover_end_fps, regime.fade_start_fps, regime.fade_end_fps)
    index = np.searchsorted(edges, airspeed_fps, side="right")
    spans, start = [], 0
    for i in range(1, len(time_s) + 1):
        if i == len(time_s) or index[i] != index[start]:
            spans.append((REGIME_SHADES[index[start]][0], float(time_s[start]), float(time_s[i - 1])))
            start = i
    stops, restarts, stopped = [], [], None
    for t, v in zip(time_s, airspeed_fps):
        now = regime.stopped(float(v), stopped)
        if stopped is not None and now != stopped:
            (stops if now else restarts).append(float(t))
        stopped = now
    return spans, stops, restarts


def _shade_regimes(axes, flight: FlightResult) -> None:
    """Shade ``axes`` (time on x) by ``flight``'s regime; dashed lines where its lift rotors stop, dotted where
    they restart; the legend of the first axes says which is which."""
    log = flight.log
    air = log.velocity_ned_ft_s - (0.0 if log.wind_ned_ft_s is None else log.wind_ned_ft_s)
    ok = np.all(np.isfinite(air), axis=1)
    spans, stops, restarts = regime_spans(log.time_s[ok], np.linalg.norm(air[ok], axis=1))
    colours = dict(REGIME_SHADES)
    for k, ax in enumerate(np.ravel(axes)):
        seen = set()
        for name, t0, t1 in spans:
            if colours[name] != "none":
                ax.axvspan(t0, t1, color=colours[name], alpha=0.12, lw=0,
                           label=None if k or name in seen else f"regime: {name}")
                seen.add(name)
        for times, style, what in ((stops, "--", "lift rotors stop"), (restarts, ":", "lift rotors restart")):
            for j, t in enumerate(times):
                ax.axvline(t, color="0.3", lw=0.9, ls=style, label=what if k == 0 and j == 0 else None)


def flight_colors(n: int) -> list:
    """``n`` distinct colours: blue, red, green, purple (the first four, as ever), then the rest of tab10, then
    tab20's."""
    first = ["tab:blue", "tab:red", "tab:green", "tab:purple"]
    rest = ["tab:orange", "tab:brown", "tab:pink", "tab:gray", "tab:olive", "tab:cyan"]
    palette = first + rest + [plt.get_cmap("tab20")(i) for i in range(1, 20, 2)]  # then tab20's light shades
    return [palette[i % len(palette)] for i in range(n)]


def knowledge_text(flights: Sequence[FlightResult]) -> str:
    """What the controllers knew of faults, for a title: ``fault knowledge: measured`` when all the same, else
    the controllers of each mode (``fault knowledge: none: a, b; measured: c``; a ``_<mode>`` suffix of a name
    not repeated)."""
    by_mode: dict[str, list[str]] = {}
    for f in flights:
        mode = f.metrics.get("fault_knowledge", "?")
        by_mode.setdefault(mode, []).append(f.controller.removesuffix(f"_{mode}"))
    if len(by_mode) == 1:
        return f"fault knowledge: {next(iter(by_mode))}"
    text = "; ".join(f"{mode}: {', '.join(names)}" for mode, names in by_mode.items())
    return textwrap.fill(f"fault knowledge: {text}", 110)


def _legend(ax, entries: int, **kw) -> None:
    """A legend that stays readable with many entries (smaller, in two columns)."""
    ax.legend(fontsize=None if entries <= 4 else 7, ncol=1 if entries <= 6 else 2, **kw)


def _finite(flight: FlightResult) -> tuple[np.ndarray, np.ndarray]:
    """The times and positions of the flight's rows with a finite position (a diverged run's end is not)."""
    pos = flight.log.position_ned_ft
    ok = np.all(np.isfinite(pos), axis=1)
    return flight.log.time_s[ok], pos[ok]


def _deviation_panel(ax, flights: Sequence[FlightResult], trajectory, colors) -> None:
    """Each flight's distance to the nearest point of the reference path over time, its maximum dotted."""
    for f, c in zip(flights, colors):
        t, pos = _finite(f)
        worst = f.metrics["max_path_deviation_ft"]
        ax.plot(t, path_distance(trajectory).distance(pos), color=c, lw=1.0,
                label=f"{f.controller}: {metric_label('max_path_deviation_ft')} {worst:.2f}")
        ax.axhline(worst, color=c, lw=0.8, ls=":")
    ax.set_ylim(bottom=0.0)
    ax.set_ylabel(metric_label("path_deviation_ft"))
    ax.set_xlabel("time [s]")
    ax.set_title("distance to the nearest point of the reference path", fontsize=9)
    _legend(ax, len(flights))
