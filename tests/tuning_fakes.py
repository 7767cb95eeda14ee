"""A cheap analytic evaluator for the tuning engine's tests, and a script that runs a search with it.

The metrics are ZDT1 of the decision variables (each scaled to [0, 1] in its search coordinates): the
tracking metric grows with the first variable, the effort metric is ZDT1's second objective, so the true
front is known.  Options make it sleep, raise, diverge or kill its own process above a parameter value, or
kill its process once (a worker lost to the infrastructure, not to the candidate).

    python tests/tuning_fakes.py BOUNDS OUT [--sleep S] [--jobs N] [--resume] [--flown-log FILE]
    python tests/tuning_fakes.py guamtune optimize ...   # the CLI, flying this evaluator ($FAKE_SLEEP_S per run)
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

from guamtune.tuning.history import param_hash

Threshold = tuple[str, float] | None
HOVER = Path(__file__).resolve().parents[1] / "configs" / "scenarios" / "hover_to_60.yaml"

#: A small search on hover_to_60: three variables (log, linear, integer), two objectives, one constraint.
BOUNDS = f"""
name: small
scenarios: [{HOVER}]
variables:
  w_u: {{lower: 1.0, upper: 100.0, scale: log}}
  kx: {{lower: 0.02, upper: 0.5}}
  hp: {{lower: 20, upper: 80, integer: true}}
fixed: {{hc: 10, solver: daqp}}
objectives:
  - {{name: tracking, metric: max_path_deviation_ft, scenario: hover_to_60, reference: 50.0}}
  - {{name: effort, metric: control_effort_rms, scenario: hover_to_60, reference: 1.0}}
constraints:
  - {{name: attitude, metric: attitude_violation_time_s, max: 0.0}}
population: 8
generations: 4
seed: 7
"""


def write_bounds(folder: Path, text: str = BOUNDS, name: str = "small.yaml") -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


class AnalyticEvaluator:
    """ZDT1-shaped fake metrics per scenario; picklable (plain attributes only)."""

    def __init__(self, variables: Sequence[tuple[str, float, float, str]], sleep_s: float = 0.0,
                 raise_above: Threshold = None, diverge_above: Threshold = None, crash_above: Threshold = None,
                 aero: str = "analytic", crash_once: str | None = None,
                 fail_flights: Sequence[tuple[str, str, float]] = (), flown_log: str | None = None) -> None:
        self.variables = [tuple(v) for v in variables]
        self.sleep_s = sleep_s
        self.raise_above, self.diverge_above, self.crash_above = raise_above, diverge_above, crash_above
        self.aero = aero
        self.crash_once = crash_once  # a file: the first run that creates it kills its process
        # (flight name part, param, threshold): such a flight diverges when param > threshold
        self.fail_flights = [tuple(f) for f in fail_flights]
        self.flown_log = flown_log  # a file: one line "param hash|flight" appended per flight begun

    @classmethod
    def for_bounds(cls, bounds, **kw) -> "AnalyticEvaluator":
        return cls([(v.name, v.lower, v.upper, v.scale) for v in bounds.variables], **kw)

    def _unit(self, params: Mapping[str, Any]) -> list[float]:
        out = []
        for name, lo, hi, scale in self.variables:
            f = math.log10 if scale == "log" else float
            out.append((f(params[name]) - f(lo)) / (f(hi) - f(lo)))
        return out

    @staticmethod
    def _above(params: Mapping[str, Any], threshold: Threshold) -> bool:
        return threshold is not None and params[threshold[0]] > threshold[1]

    def __call__(self, params: Mapping[str, Any], scenario_names: Sequence[str]) -> dict[str, Any]:
        if self.sleep_s:
            time.sleep(self.sleep_s)
        if self._above(params, self.crash_above):
            os._exit(3)
        if self.crash_once:
            try:
                os.close(os.open(self.crash_once, os.O_CREAT | os.O_EXCL))
            except FileExistsError:
                pass
            else:
                os._exit(3)
        if self._above(params, self.raise_above):
            raise ValueError(f"analytic evaluator refuses {self.raise_above[0]} = {params[self.raise_above[0]]}")
        if self.flown_log:
            with open(self.flown_log, "a") as f:
                f.write(f"{param_hash({v[0]: params[v[0]] for v in self.variables})}|{','.join(scenario_names)}\n")
        u = self._unit(params)
        f1 = u[0]
        g = 1.0 + 9.0 * (sum(u[1:]) / max(len(u) - 1, 1))
        f2 = g * (1.0 - math.sqrt(f1 / g))
        metrics = {}
        for k, name in enumerate(scenario_names):
            offset = sum(map(ord, name)) % 10 if "/" in name else 2.0 * k  # a set's flights differ by name
            metrics[name] = {
                "max_path_deviation_ft": 10.0 + 40.0 * f1 + offset,
                "control_effort_rms": f2,
                "rms_jerk_g_s": 0.1 * (1.0 + f1 * f2),
                "max_position_error_ft": 5.0 * g + 0.5 * offset,  # ZDT1's g alone: no trade-off with tracking
                "attitude_violation_time_s": max(0.0, u[-1] - 0.95) * 10.0,
                "diverged": False,
            }
        failing = [n for n in scenario_names for part, p, t in self.fail_flights if part in n and params[p] > t]
        if failing:
            return {"metrics": metrics, "status": "diverged", "error": f"{failing[0]} left the envelope"}
        if self._above(params, self.diverge_above):
            return {"metrics": metrics, "status": "diverged", "error": "left the envelope at t = 3.2 s"}
        return {"metrics": metrics, "status": "ok", "error": "", "aero": self.aero}


def main(argv: Sequence[str]) -> None:
    import argparse

    from guamtune.tuning import RunOptions, load_bounds, optimize
    from tuning_fakes import AnalyticEvaluator as Importable  # pickled by module name, not as __main__'s

    ap = argparse.ArgumentParser()
    ap.add_argument("bounds")
    ap.add_argument("out")
    ap.add_argument("--sleep", type=float, default=0.0)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--searches", type=int, default=1)
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--flown-log")
    a = ap.parse_args(argv)
    bounds = load_bounds(a.bounds)
    optimize(bounds, Importable.for_bounds(bounds, sleep_s=a.sleep, flown_log=a.flown_log),
             RunOptions(Path(a.out), searches=a.searches, jobs=a.jobs, resume=a.resume))


def cli(argv: Sequence[str]) -> None:
    """``guamtune ARGS`` with ``guamtune.tuning.flight_evaluator.make_evaluator`` giving this evaluator."""
    import types

    from tuning_fakes import AnalyticEvaluator as Importable

    def make_evaluator(bounds, scenarios, **_):
        assert [s.name for s in scenarios] == list(bounds.scenario_names)
        return Importable.for_bounds(bounds, sleep_s=float(os.environ.get("FAKE_SLEEP_S", "0")))

    module = types.ModuleType("guamtune.tuning.flight_evaluator")
    module.make_evaluator = make_evaluator
    sys.modules[module.__name__] = module
    sys.argv = ["guamtune", *argv]
    from guamtune.cli.main import main as guamtune

    guamtune()


if __name__ == "__main__":
    cli(sys.argv[2:]) if sys.argv[1:2] == ["guamtune"] else main(sys.argv[1:])
