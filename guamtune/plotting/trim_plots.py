"""Figures of the trim schedule and of the LPV model's eigenvalues across the envelope."""

from __future__ import annotations

import os
import numpy as np

from guamtune.plotting.style import plt, save_figure
from guamtune.trim.lpv import LPVModel
from guamtune.units import RAD_S_TO_RPM


def plot_trim_schedule(model: LPVModel, path: str | os.PathLike[str], guam_table=None, title: str = "Trim schedule") -> None:
    """Rotor speeds (front N1/N3/N5/N7, rear N2/N4/N6/N8), pusher, pitch, flap and surfaces against airspeed.

    One line per climb rate of the grid (level flight, turn rate 0, the grid's lowest altitude).  ``guam_table`` (a DataFrame of
    NASA's ``trim_table_poly.csv``), when given, is drawn as markers at the same climb rates so that the
    schedule can be compared with GUAM's own.
    """
    from guamtune.vehicle.numbering import ENGINE_INDEX_OF_PAPER

    u = np.asarray(model.grid.u_fps)
    it = int(np.argmin(np.abs(np.asarray(model.grid.turn_rate_rps))))
    ia = int(np.argmin(model.grid.altitude_ft))
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), sharex=True)
    panels = [
        ("front rotors N1, N3, N5, N7 [RPM]", lambda x, e: e[:, [0, 2, 4, 6]] * RAD_S_TO_RPM),
        ("rear rotors N2, N4, N6, N8 [RPM]", lambda x, e: e[:, [1, 3, 5, 7]] * RAD_S_TO_RPM),
        ("pusher N9 [RPM]", lambda x, e: e[:, [8]] * RAD_S_TO_RPM),
        ("pitch theta [deg]", lambda x, e: np.degrees(x[:, [3]])),
        ("flap [deg]", lambda x, e: np.degrees(e[:, [9]])),
        ("elevator (solid), aileron, rudder [deg]", lambda x, e: np.degrees(e[:, [11, 10, 12]])),
    ]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    styles = ["-", "--", ":", "-."]
    for ax, (label, getter) in zip(axes.flat, panels):
        for iw, w in enumerate(model.grid.w_fps):
            ok = model.success[:, iw, it, ia]
            vals = getter(model.x_trim[:, iw, it, ia], model.u_trim[:, iw, it, ia])
            for j in range(vals.shape[1]):
                ax.plot(u[ok], vals[ok, j], color=colors[iw % len(colors)], lw=1.1, ls=styles[j % len(styles)],
                        label=f"guamtune, w = {w:g} ft/s" if j == 0 else None)
        ax.set_title(label)
        ax.set_xlabel("airspeed u [ft/s]")
    if guam_table is not None:
        for iw, w in enumerate(model.grid.w_fps):
            rows = guam_table[np.isclose(guam_table["w_cmd"], w, atol=0.05)]
            if rows.empty:
                continue
            paper = rows[[f"n{k}" for k in range(1, 10)]].to_numpy()[:, ENGINE_INDEX_OF_PAPER] * RAD_S_TO_RPM
            series = [paper[:, [0, 2, 4, 6]], paper[:, [1, 3, 5, 7]], paper[:, [8]],
                      np.degrees(rows[["theta"]].to_numpy()), np.degrees(rows[["flap"]].to_numpy()),
                      np.degrees(rows[["elevator", "aileron", "rudder"]].to_numpy())]
            for ax, vals in zip(axes.flat, series):
                ax.plot(rows["u_cmd"].to_numpy(), vals[:, 0], ls="none", marker="o", ms=3, mfc="none",
                        color=colors[iw % len(colors)], label=f"GUAM trim table, w = {w:g} ft/s")
    axes.flat[0].legend(fontsize=6.5, ncol=1)
    fig.suptitle(title)
    save_figure(fig, path)


def plot_lpv_eigenvalues(model: LPVModel, path: str | os.PathLike[str]) -> None:
    """Open-loop eigenvalues of every grid point, coloured by airspeed, and their real parts against airspeed."""
    u = np.asarray(model.grid.u_fps)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 5))
    cmap = plt.get_cmap("viridis")
    for idx in np.ndindex(*model.grid.shape):
        if not model.success[idx]:
            continue
        ev = np.linalg.eigvals(model.A[idx])
        c = cmap(u[idx[0]] / max(u.max(), 1.0))
        ax1.plot(ev.real, ev.imag, "o", ms=3, color=c, alpha=0.7)
        ax2.plot(np.full(ev.size, u[idx[0]]), ev.real, "o", ms=2.5, color=c, alpha=0.7)
    ax1.axvline(0.0, color="k", lw=0.8)
    ax1.set_xlabel("real part [1/s]")
    ax1.set_ylabel("imaginary part [rad/s]")
    ax1.set_title("eigenvalues of A(p) across the envelope (colour: airspeed)")
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0.0, float(u.max())))
    fig.colorbar(sm, ax=ax1, label="airspeed u [ft/s]")
    ax2.axhline(0.0, color="k", lw=0.8)
    ax2.set_xlabel("airspeed u [ft/s]")
    ax2.set_ylabel("real part [1/s]")
    ax2.set_title("stability: real parts against airspeed (all climb rates and altitudes)")
    save_figure(fig, path)
