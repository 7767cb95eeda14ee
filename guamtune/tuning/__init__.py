"""Multi-objective tuning of MPC parameters by NSGA-II (the paper's "Tuning of MPC Parameters").

``load_bounds`` reads what is tuned and how it is scored; ``optimize`` runs (or resumes) the searches with
an evaluator, a picklable ``evaluator(params, scenario_names) -> {"metrics", "status", "error"}`` (see
``guamtune.tuning.backends``), and writes history, front, controllers and summary to a directory (and the
figures, with the ``RunOptions.figures`` the caller passes: tuning does not plot).  The command line builds its
evaluator with ``guamtune.tuning.flight_evaluator.make_evaluator(bounds, scenarios, aero, guam_data)``
(``bounds``: the ``TuningBounds``; ``scenarios``: the loaded ``Scenario`` objects, in the bounds' order; ``aero``,
``guam_data``: the ``--aero`` and ``--guam-data`` options or ``None``).
"""

from guamtune.tuning.backends import Evaluator, Outcome, evaluate_candidate, make_backend
from guamtune.tuning.bounds import METRIC_NAMES, Constraint, Objective, TuningBounds, Variable, load_bounds
from guamtune.tuning.engine import GenerationStats, RunOptions, TuningCallback, TuningError, TuningResult, optimize
from guamtune.tuning.history import EvaluationRecord
from guamtune.tuning.problem import FAIL_F, FAIL_G, IntegerRepair, Score, TuningProblem, score
from guamtune.tuning.results import choose, history_frame, pareto_front
from guamtune.tuning.rundir import RunSpec

__all__ = [
    "METRIC_NAMES",
    "Constraint",
    "Objective",
    "TuningBounds",
    "Variable",
    "load_bounds",
    "GenerationStats",
    "RunOptions",
    "TuningCallback",
    "TuningError",
    "TuningResult",
    "optimize",
    "Evaluator",
    "Outcome",
    "evaluate_candidate",
    "make_backend",
    "EvaluationRecord",
    "FAIL_F",
    "FAIL_G",
    "IntegerRepair",
    "Score",
    "TuningProblem",
    "score",
    "choose",
    "history_frame",
    "pareto_front",
    "RunSpec",
]
