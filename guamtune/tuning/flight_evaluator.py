"""The closed-loop evaluator of a search: a candidate's MPC parameters fly every scenario, and are scored.

``FlightEvaluator`` is picklable and light: it carries scenario files and the vehicle each flies, not flights.
The vehicle (aero model and GUAM data directory) is decided once, in the main process (:func:`make_evaluator`),
so that every worker, joblib process or Dask worker, flies the same one whatever its environment.  In each
worker process it loads the scenarios, the vehicle and the LPV model once (a ``guamtune.flight.FlightSetup``;
the LPV model from the disk cache, which ``prepare`` fills in the main process before any worker starts) and keeps
them for the next candidates.
Parameters are the paper's names (``w_u``..``w_phi``, ``k_a``, ``k_ra``, ``k_r``, ``k_rr``, ``kx``, ``kp``,
``hp``, ``hc``, ``sample_time_s``, ...; see ``guamtune.control.mpc.MPC_PARAMETERS``; another kind's: its
declarations in ``guamtune.control.registry``), checked as a controller file's are: a value the controller does
not accept is an error of that candidate.
"""

from __future__ import annotations

import os
import traceback
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

from guamtune.control.registry import CONTROLLER_KINDS
from guamtune.control.specs import ControllerSpec
from guamtune.errors import GuamtuneInputError
from guamtune.flight.setup import FlightSetup, vehicle_request
from guamtune.scenario.scenario import load_scenario
from guamtune.tuning.sets import flight_scenario
from guamtune.vehicle import choose_model

_WORKER: dict[Any, Any] = {}


@dataclass(frozen=True)
class FlightEvaluator:
    """Fly candidates' MPC parameters on scenarios: ``scenarios`` holds ``(name, path, aero, guam_data)``, and a
    fifth item for the flight of a set: its ``guamtune.tuning.sets.Flight`` (materialised in each worker).

    ``aero`` is "polynomial" or "buildup" (never "auto"), ``guam_data`` the absolute database directory of the
    polynomial model (``None`` for buildup); ``controller`` the kind of controller the parameters are of.
    """

    scenarios: tuple[tuple[Any, ...], ...]
    controller: str = "mpc"

    def _setup(self) -> FlightSetup:
        """The scenarios, vehicles and LPV models of this process, loaded on first use."""
        setup = _WORKER.get(self)
        if setup is None:
            bases: dict[Any, Any] = {}
            scenarios = [load_scenario(e[1]) if len(e) == 4 else flight_scenario(e[4], bases) for e in self.scenarios]
            setup = _WORKER[self] = FlightSetup.load(scenarios, [(e[2], e[3]) for e in self.scenarios])
        return setup

    def fingerprint(self) -> dict[str, Any]:
        """The vehicle each scenario flies: recorded with the search, and a resumed search must fly the same."""
        return {"vehicles": {e[0]: {"aero": e[2], "guam_data": e[3]} for e in self.scenarios}}

    def prepare(self) -> dict[str, str]:
        """Load everything here (building and caching the LPV models), so that workers only read caches; returns
        the vehicle of each scenario: its aero model, and the database directory of the polynomial one."""
        vehicles = self._setup().vehicles
        return {e[0]: vehicles[e[0]].aero + (f" ({e[3]})" if e[3] else "") for e in self.scenarios}

    def __call__(self, params: Mapping[str, Any] | ControllerSpec, scenario_names: Sequence[str]) -> dict[str, Any]:
        """Fly ``params`` (a candidate's parameters of the evaluator's kind, or a whole controller of any kind,
        as ``guamtune validate --controller`` flies) on the scenarios named."""
        if isinstance(params, ControllerSpec):
            spec = params
        else:
            try:
                config = CONTROLLER_KINDS[self.controller].config_from_mapping(params, "candidate parameters")
            except GuamtuneInputError as exc:
                return {"metrics": {}, "status": "error", "error": str(exc)}
            spec = ControllerSpec(kind=self.controller, name="candidate", config=config, source="search")
        setup = self._setup()
        metrics, status, errors, aero = {}, "ok", [], ""
        for name in scenario_names:
            aero = setup.vehicles[name].aero
            try:
                m = setup.fly(spec, name).metrics
            except Exception as exc:  # a candidate that breaks the simulation is infeasible; the search goes on
                return {"metrics": metrics, "status": "error", "aero": aero,
                        "error": f"{name}: {type(exc).__name__}: {exc} | {traceback.format_exc(limit=3)}"}
            metrics[name] = m
            if not m.get("completed", False):
                status = "diverged"
                errors.append(f"{name}: {m.get('stop_reason', 'stopped')} at t={m.get('simulated_time_s', 0):.1f} s")
        return {"metrics": metrics, "status": status, "error": "; ".join(errors), "aero": aero}


def make_evaluator(bounds, scenarios: Sequence[Any], aero: str | None = None,
                   guam_data: str | os.PathLike[str] | None = None) -> FlightEvaluator:
    """The evaluator of a bounds file (its scenarios, by name and path, and ``scenarios`` loaded).

    ``aero`` and ``guam_data`` override the scenarios' ``vehicle.aero`` and ``vehicle.guam_data`` (the
    ``--aero`` and ``--guam-data`` options); ``$GUAMTUNE_GUAM_DATA`` is read here, in the main process, last.
    """
    entries, chosen = [], {}

    def vehicle(sc) -> tuple[str, str | None]:
        request = vehicle_request(sc, aero, guam_data)
        if request not in chosen:
            name, database = choose_model(*request)
            chosen[request] = (name, str(database.path.absolute()) if database is not None else None)
        return chosen[request]

    for s, sc in zip(bounds.scenarios, scenarios, strict=True):
        entries.append((s.name, str(s.path), *vehicle(sc)))
    bases: dict[Any, Any] = {}
    for flight in (f for s in bounds.sets for f in (*s.train, *s.validate)):
        entries.append((flight.name, str(flight.path), *vehicle(flight_scenario(flight, bases)), flight))
    return FlightEvaluator(scenarios=tuple(entries), controller=bounds.controller)
