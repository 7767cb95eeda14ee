"""The closed-loop evaluator of a search: a candidate's MPC parameters fly every scenario, and are scored.

``FlightEvaluator`` is picklable and light: it carries scenario files and the vehicle each flies, not flights.
The vehicle (aero model and GUAM data directory) is decided once, in the main process (:func:`make_evaluator`),
so that every worker, joblib process or Dask worker, flies the same one whatever its environment.  In each
worker process it loads the scenarios, the vehicle and the LPV model once (the LPV model from the disk cache,
which ``prepare`` fills in the main process before any worker starts) and keeps them for the next candidates.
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

_WORKER: dict[Any, Any] = {}


@dataclass(frozen=True)
class FlightEvaluator:
    """Fly candidates' MPC parameters on scenarios: ``scenarios`` holds ``(name, path, aero, guam_data)``.

    ``aero`` is "polynomial" or "buildup" (never "auto"), ``guam_data`` the absolute database directory of the
    polynomial model (``None`` for buildup); ``controller`` the kind of controller the parameters are of.
    """

    scenarios: tuple[tuple[str, str, str, str | None], ...]
    controller: str = "mpc"

    def _state(self) -> dict[str, Any]:
        """Scenarios, vehicles and LPV models of this process, loaded on first use."""
        state = _WORKER.get(self)
        if state is None:
            from guamtune.scenario.scenario import load_scenario
            from guamtune.trim.lpv import load_or_build_lpv
            from guamtune.vehicle import load_vehicle

            vehicles, lpvs, flights = {}, {}, {}
            for name, path, aero, data in self.scenarios:
                sc = load_scenario(path)
                key = (aero, data, sc.vehicle.rotor_spin, sc.vehicle.slow_rotor_blending)
                if key not in vehicles:
                    vehicles[key] = load_vehicle(aero=aero, guam_data=data, rotor_spin=sc.vehicle.rotor_spin,
                                                 slow_rotor_blending=sc.vehicle.slow_rotor_blending)
                veh = vehicles[key]
                if veh.fingerprint not in lpvs:
                    lpvs[veh.fingerprint] = load_or_build_lpv(veh)[0]
                flights[name] = (sc, veh, lpvs[veh.fingerprint])
            state = _WORKER[self] = {"flights": flights}
        return state

    def fingerprint(self) -> dict[str, Any]:
        """The vehicle each scenario flies: recorded with the search, and a resumed search must fly the same."""
        return {"vehicles": {name: {"aero": aero, "guam_data": data} for name, _, aero, data in self.scenarios}}

    def prepare(self) -> dict[str, str]:
        """Load everything here (building and caching the LPV models), so that workers only read caches; returns
        the vehicle of each scenario: its aero model, and the database directory of the polynomial one."""
        flights = self._state()["flights"]
        return {name: flights[name][1].aero + (f" ({data})" if data else "") for name, _, _, data in self.scenarios}

    def __call__(self, params: Mapping[str, Any], scenario_names: Sequence[str]) -> dict[str, Any]:
        from guamtune.errors import GuamtuneInputError
        from guamtune.simulation.closed_loop import fly

        try:
            config = CONTROLLER_KINDS[self.controller].config_from_mapping(params, "candidate parameters")
        except GuamtuneInputError as exc:
            return {"metrics": {}, "status": "error", "error": str(exc)}
        spec = ControllerSpec(kind=self.controller, name="candidate", config=config, source="search")
        flights = self._state()["flights"]
        metrics, status, errors, aero = {}, "ok", [], ""
        for name in scenario_names:
            sc, veh, lpv = flights[name]
            aero = veh.aero
            try:
                m = fly(sc, spec, veh, lpv).metrics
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
    from guamtune.vehicle import choose_model

    entries, chosen = [], {}
    for s, sc in zip(bounds.scenarios, scenarios, strict=True):
        request = (aero or sc.vehicle.aero, guam_data or sc.vehicle.guam_data)
        if request not in chosen:
            name, database = choose_model(*request)
            chosen[request] = (name, str(database.path.absolute()) if database is not None else None)
        entries.append((s.name, str(s.path), *chosen[request]))
    return FlightEvaluator(scenarios=tuple(entries), controller=bounds.controller)
