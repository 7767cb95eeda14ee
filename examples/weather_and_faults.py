"""Fly issue 14's cases (weather, the model's domain, NASA's failures) on the polynomial model and tabulate them.

Every case is a variant of a shipped scenario (``configs/scenarios``), written to ``OUT/scenarios/CASE.yaml`` so
that each row can be flown again on its own::

    guamtune evaluate rslqr --baseline mpc_tuned --scenario OUT/scenarios/CASE.yaml --out OUT/CASE

Usage (the NASA database through ``$GUAMTUNE_GUAM_DATA``)::

    python examples/weather_and_faults.py --out results/weather_and_faults            # every case, both controllers
    python examples/weather_and_faults.py --out /tmp/w --case moderate_seed1 --case tailwind_15kt_hold

The table (``OUT/table.md``, also printed): scenario, controller, completed, max path deviation (ft), violations
(the attitude and command-limit constraints of the metrics), stop reason.  A case whose scenario is refused at load
(a hover in a 15 kt tailwind without ``vehicle.rearward_hold_kt``: the start is outside the model) is listed with
the loader's message.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any, Callable

import yaml

from guamtune.control.specs import load_controller
from guamtune.errors import GuamtuneInputError
from guamtune.flight.setup import FlightSetup
from guamtune.scenario.scenario import load_scenario
from guamtune.units import KNOT_FT_S

REPO = Path(__file__).resolve().parents[1]
ALL_REGIME = REPO / "configs" / "scenarios" / "all_regime.yaml"
KT15 = round(15.0 * KNOT_FT_S, 3)  # 25.317 ft/s
HOLD_KT = 20.0
CONTROLLERS = ("rslqr", "mpc_tuned")

Edit = Callable[[dict[str, Any]], None]


def turbulence(intensity: str, seed: int) -> Edit:
    return lambda d: d["wind"].update(turbulence={"model": "dryden", "intensity": intensity, "seed": seed})


def steady(north: float, east: float) -> Edit:
    return lambda d: d["wind"].update(steady_ned_ft_s=[north, east, 0.0])


def end_hover_tailwind_gust(d: dict[str, Any]) -> None:
    """A 1-cosine gust of 15 kt from behind the end hover (its heading: the reference's at 240 s), 230 to 250 s."""
    psi = float(load_scenario(ALL_REGIME).trajectory.heading_rad(240.0))
    d["wind"]["gusts"] = [{"start_time_s": 230.0, "duration_s": 20.0,
                           "amplitude_ned_ft_s": [round(KT15 * math.cos(psi), 3), round(KT15 * math.sin(psi), 3), 0.0]}]


def hold(d: dict[str, Any]) -> None:
    d["vehicle"]["rearward_hold_kt"] = HOLD_KT


def blending(on: bool) -> Edit:
    return lambda d: d["vehicle"].update(slow_rotor_blending=on)


def short_hover(d: dict[str, Any]) -> None:
    """The all-regime flight's first 30 s, all of it hover."""
    d["trajectory"]["hover_start_s"] = 30.0
    d["duration_s"] = 30.0


def fault(**kw: Any) -> Edit:
    return lambda d: d["faults"].append(kw)


def n7(factor: float) -> Edit:
    return fault(effector="N7", kind="scale", factor=factor, start_time_s=0.0)


#: name: edits of all_regime.yaml, in order.
CASES: dict[str, tuple[Edit, ...]] = {
    "light_seed1": (turbulence("light", 1),),
    "light_seed2": (turbulence("light", 2),),
    "moderate_seed1": (turbulence("moderate", 1),),
    "moderate_seed2": (turbulence("moderate", 2),),
    "light_seed1_hold": (turbulence("light", 1), hold),
    "light_seed2_hold": (turbulence("light", 2), hold),
    "moderate_seed1_hold": (turbulence("moderate", 1), hold),
    "moderate_seed2_hold": (turbulence("moderate", 2), hold),
    # the air's velocity, NED: the flight starts heading north
    "crosswind_15kt": (steady(0.0, KT15),),
    "headwind_15kt": (steady(-KT15, 0.0),),
    "tailwind_15kt": (steady(KT15, 0.0),),
    "crosswind_15kt_hold": (steady(0.0, KT15), hold),
    "headwind_15kt_hold": (steady(-KT15, 0.0), hold),
    "tailwind_15kt_hold": (steady(KT15, 0.0), hold),
    "end_hover_tailwind_gust_15kt": (end_hover_tailwind_gust,),
    "end_hover_tailwind_gust_15kt_hold": (end_hover_tailwind_gust, hold),
    **{f"hover_n7_{int(100 * f)}_blending_{'on' if on else 'off'}": (short_hover, n7(f), blending(on))
       for f in (0.0, 0.25, 0.5) for on in (True, False)},
    **{f"n7_{int(100 * f)}_blending_{'on' if on else 'off'}": (n7(f), blending(on))
       for f in (0.0, 0.25, 0.5) for on in (True, False)},
    # issue 14's failures, from t = 5 s (GUAM's names: post-scale -1, pre-scale, rate limit, a failure that ends)
    "left_elevator_reversed": (fault(effector="left_elevator", kind="scale", factor=-1.0, start_time_s=5.0),),
    "n9_prescale_78": (fault(effector="N9", kind="prescale", factor=0.78, start_time_s=5.0),),
    "rudder_rate_limit": (fault(effector="rudder", kind="limits", rate_limit_deg_s=0.17, start_time_s=5.0),),
    "n7_half_for_20_s": (fault(effector="N7", kind="scale", factor=0.5, start_time_s=10.0, stop_time_s=30.0),
                         blending(True)),
}


def write_case(name: str, out_dir: Path) -> Path:
    """``all_regime.yaml`` with the case's edits, as ``out_dir/CASE.yaml`` (on the polynomial model)."""
    doc = yaml.safe_load(ALL_REGIME.read_text())
    doc["name"] = name
    doc["description"] = f"all_regime.yaml, issue 14 case {name} (examples/weather_and_faults.py)"
    doc["vehicle"]["aero"] = "polynomial"
    doc["faults"] = list(doc.get("faults") or [])
    for edit in CASES[name]:
        edit(doc)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def violations(m: dict[str, Any]) -> str:
    if m["constraints_satisfied"]:
        return "none"
    parts = []
    if m["attitude_violation_time_s"] > 0.0:
        parts.append(f"attitude {m['attitude_violation_time_s']:.2f} s (max {m['attitude_violation_max_deg']:.1f} deg)")
    if m["command_limit_violation_time_s"] > 0.0:
        parts.append(f"commands {m['command_limit_violation_time_s']:.2f} s")
    return ", ".join(parts) or "constraints not satisfied"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="results directory")
    parser.add_argument("--case", action="append", choices=list(CASES), help="a case (repeat); default every case")
    parser.add_argument("--controller", action="append", help=f"a controller (repeat); default {', '.join(CONTROLLERS)}")
    args = parser.parse_args()
    names = args.case or list(CASES)
    specs = [load_controller(c) for c in (args.controller or CONTROLLERS)]
    rows = ["| scenario | controller | completed | max path deviation (ft) | violations | stop reason |",
            "|---|---|---|---|---|---|"]
    for name in names:
        path = write_case(name, args.out / "scenarios")
        try:
            scenario = load_scenario(path)
        except GuamtuneInputError as exc:
            for spec in specs:
                rows.append(f"| {name} | {spec.name} | refused at load | - | - | {str(exc).replace('|', '/')} |")
                print(rows[-1], flush=True)
            continue
        setup = FlightSetup.load([scenario])
        for spec in specs:
            m = setup.fly(spec, name).metrics
            rows.append(f"| {name} | {spec.name} | {'yes' if m['completed'] else 'no'} | "
                        f"{m['max_path_deviation_ft']:.2f} | {violations(m)} | {m['stop_reason']} |")
            print(rows[-1], flush=True)
    (args.out / "table.md").write_text("\n".join(rows) + "\n")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
