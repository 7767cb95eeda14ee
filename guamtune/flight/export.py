"""Writing the results of closed-loop flights: metrics as JSON, time histories as CSV."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd

from guamtune.flight.closed_loop import FlightResult
from guamtune.vehicle.numbering import EFFECTOR_NAMES, PAPER_ROTOR_NAMES, SURFACE_NAMES


def _json_safe(value: Any) -> Any:
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, Mapping):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def write_json(path: str | os.PathLike[str], data: Any) -> None:
    """Write ``data`` as JSON atomically (non-finite numbers become null)."""
    p = Path(path)
    tmp = p.with_suffix(p.suffix + f".tmp{os.getpid()}")
    tmp.write_text(json.dumps(_json_safe(data), indent=2, sort_keys=False), encoding="utf-8")
    os.replace(tmp, p)


def history_frame(flight: FlightResult, trajectory, every: int = 10) -> pd.DataFrame:
    """The flight's time history, every ``every``-th plant step, with the reference beside it."""
    log = flight.log
    idx = np.arange(0, len(log.time_s), every)
    if idx[-1] != len(log.time_s) - 1:
        idx = np.r_[idx, len(log.time_s) - 1]
    t = log.time_s[idx]
    ref = trajectory.evaluate(t)
    cols: dict[str, np.ndarray] = {"time_s": t}
    for j, n in enumerate(("north_ft", "east_ft", "down_ft")):
        cols[n] = log.position_ned_ft[idx, j]
        cols[f"ref_{n}"] = ref.position_ned_ft[:, j]
    for j, n in enumerate(("vn_ft_s", "ve_ft_s", "vd_ft_s")):
        cols[n] = log.velocity_ned_ft_s[idx, j]
        cols[f"ref_{n}"] = ref.velocity_ned_ft_s[:, j]
    for j, n in enumerate(("u_fps", "v_fps", "w_fps")):
        cols[n] = log.velocity_body_ft_s[idx, j]
    for j, n in enumerate(("phi_deg", "theta_deg", "psi_deg")):
        cols[n] = np.degrees(log.euler_rad[idx, j])
    cols["ref_psi_deg"] = np.degrees(ref.heading_rad)
    for j, n in enumerate(("p_deg_s", "q_deg_s", "r_deg_s")):
        cols[n] = np.degrees(log.rates_rad_s[idx, j])
    for j, n in enumerate(EFFECTOR_NAMES):
        cols[f"cmd_{n}" + ("_rad_s" if j < 9 else "_rad")] = log.commands[idx, j]
    eff_names = [f"{n}_rad_s" for n in PAPER_ROTOR_NAMES] + [f"{n}_rad" for n in SURFACE_NAMES]
    for j, n in enumerate(eff_names[: log.effectors.shape[1]]):
        cols[f"actual_{n}"] = log.effectors[idx, j]
    if log.effectiveness_estimate is not None:
        for j, n in enumerate(PAPER_ROTOR_NAMES):
            cols[f"estimated_effectiveness_{n}"] = log.effectiveness_estimate[idx, j]
    return pd.DataFrame(cols)


#: The columns of a comparison of controllers (``write_comparison``): header and metric key.
COMPARISON_COLUMNS = (
    ("max path deviation [ft]", "max_path_deviation_ft"),
    ("RMS jerk [g/s]", "rms_jerk_g_s"),
    ("completed", "completed"),
    ("attitude violations", "attitude_violation_count"),
    ("command limit violation [s]", "command_limit_violation_time_s"),
    ("fault knowledge", "fault_knowledge"),
    ("stop reason", "stop_reason"),
)
#: The estimator's columns (``guamtune.control.knowledge``), when a flight of the table had knowledge ``estimated``.
ESTIMATOR_COLUMNS = (
    ("estimator isolated rotor", "estimator_isolated_rotor"),
    ("estimator detection delay [s]", "estimator_detection_delay_s"),
    ("estimator final error", "estimator_final_error"),
)


def comparison_frame(results: Mapping[str, Mapping[str, Mapping[str, Any]]], controllers: list[str]) -> pd.DataFrame:
    """One row per (controller, scenario) of ``results`` (scenario -> controller -> metrics), controllers in the
    order of ``controllers``: the columns of ``COMPARISON_COLUMNS``, and ``ESTIMATOR_COLUMNS`` when a flight has
    the estimator's record (empty in the other flights' rows)."""
    estimated = any(ESTIMATOR_COLUMNS[0][1] in m for per in results.values() for m in per.values())
    columns = COMPARISON_COLUMNS + (ESTIMATOR_COLUMNS if estimated else ())
    rows = []
    for name in controllers:
        for scenario, per in results.items():
            if name in per:
                rows.append({"controller": name, "scenario": scenario,
                             **{header: per[name].get(key) for header, key in columns}})
    return pd.DataFrame(rows, columns=["controller", "scenario", *(h for h, _ in columns)])


def write_comparison(out_dir: str | os.PathLike[str], frame: pd.DataFrame) -> tuple[Path, Path]:
    """``comparison.csv`` and ``comparison.md`` (a markdown table) of ``frame`` in ``out_dir``; their paths."""
    out = Path(out_dir)
    csv_path, md_path = out / "comparison.csv", out / "comparison.md"
    frame.to_csv(csv_path, index=False)

    def cell(value: Any) -> str:
        if isinstance(value, (float, np.floating)):
            return f"{value:.4g}" if math.isfinite(value) else "-"
        return "-" if value is None or value == "" else str(value)

    lines = ["| " + " | ".join(frame.columns) + " |", "|" + "---|" * len(frame.columns)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in frame.itertuples(index=False)]
    md_path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return csv_path, md_path
