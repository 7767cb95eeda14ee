"""The expensive things of a set of flights, set up once: each scenario's vehicle and LPV model.

A vehicle is loaded once per (aero model, GUAM data directory, rotor spin) and its LPV model once per vehicle
(from the disk cache, else built and cached); then any controller flies any of the scenarios on them.  The
command line's ``evaluate``, the search's evaluator (once per worker process) and the benchmarks use it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

from guamtune.control.specs import ControllerSpec
from guamtune.flight.closed_loop import FlightResult, fly, initial_trim
from guamtune.scenario.scenario import Scenario
from guamtune.trim import TrimResult
from guamtune.trim.lpv import LPVModel, load_or_build_lpv
from guamtune.vehicle import load_vehicle
from guamtune.vehicle.base import Vehicle

#: A vehicle request: the aero model ("polynomial", "buildup" or "auto") and the GUAM data directory (or None).
VehicleRequest = tuple[str, str | os.PathLike[str] | None]


def vehicle_request(scenario: Scenario, aero: str | None = None,
                    guam_data: str | os.PathLike[str] | None = None) -> VehicleRequest:
    """The vehicle ``scenario`` flies: ``aero`` and ``guam_data`` (the ``--aero`` and ``--guam-data`` options)
    when given, else its ``vehicle.aero`` and ``vehicle.guam_data`` (``None``: ``$GUAMTUNE_GUAM_DATA``)."""
    return aero or scenario.vehicle.aero, guam_data or scenario.vehicle.guam_data


def _cached_lpv(vehicle: Vehicle) -> LPVModel:
    return load_or_build_lpv(vehicle)[0]


@dataclass(frozen=True, eq=False)
class FlightSetup:
    """Scenarios by name, with the vehicle and the LPV model each flies: ``fly(spec, scenario_name)``.

    Each scenario's initial trim is computed at its first flight and kept (``trims``): it depends on the scenario
    and the vehicle only, and is a flight's largest fixed cost."""

    scenarios: Mapping[str, Scenario]
    vehicles: Mapping[str, Vehicle]
    lpv_models: Mapping[str, LPVModel]
    trims: dict[str, TrimResult] = field(default_factory=dict, repr=False)

    @classmethod
    def load(
        cls,
        scenarios: Sequence[Scenario],
        requests: Sequence[VehicleRequest] | None = None,
        load_lpv: Callable[[Vehicle], LPVModel] = _cached_lpv,
        on_vehicle: Callable[[str, Vehicle], None] | None = None,
    ) -> FlightSetup:
        """Load the vehicle of each scenario (``requests[i]`` that of ``scenarios[i]``; default: each scenario's
        own, :func:`vehicle_request`) and its LPV model (``load_lpv``, default the disk cache of
        ``load_or_build_lpv``), each once; ``on_vehicle(requested_aero, vehicle)`` is told of each vehicle loaded.
        """
        if requests is None:
            requests = [vehicle_request(sc) for sc in scenarios]
        names = [sc.name for sc in scenarios]
        if len(set(names)) != len(names):
            raise ValueError(f"scenario names must differ: {names}")
        loaded: dict[tuple[str, str | None, str, bool, float], Vehicle] = {}
        models: dict[str, LPVModel] = {}
        vehicles, lpv_models = {}, {}
        for sc, (aero, guam_data) in zip(scenarios, requests, strict=True):
            key = (aero, None if guam_data is None else str(guam_data), sc.vehicle.rotor_spin,
                   sc.vehicle.slow_rotor_blending, sc.vehicle.rearward_hold_kt)
            if key not in loaded:
                loaded[key] = load_vehicle(aero=aero, guam_data=guam_data, rotor_spin=sc.vehicle.rotor_spin,
                                           slow_rotor_blending=sc.vehicle.slow_rotor_blending,
                                           rearward_hold_kt=sc.vehicle.rearward_hold_kt)
                if on_vehicle is not None:
                    on_vehicle(aero, loaded[key])
            vehicle = loaded[key]
            if vehicle.fingerprint not in models:
                models[vehicle.fingerprint] = load_lpv(vehicle)
            vehicles[sc.name], lpv_models[sc.name] = vehicle, models[vehicle.fingerprint]
        return cls({sc.name: sc for sc in scenarios}, vehicles, lpv_models)

    def fly(self, spec: ControllerSpec, scenario_name: str,
            progress: Callable[[float, float], None] | None = None) -> FlightResult:
        """Fly scenario ``scenario_name`` with the controller of ``spec`` (``progress(t_s, duration_s)``)."""
        scenario, vehicle = self.scenarios[scenario_name], self.vehicles[scenario_name]
        start = self.trims.get(scenario_name)
        if start is None:
            start = self.trims[scenario_name] = initial_trim(scenario, vehicle)
        return fly(scenario, spec, vehicle, self.lpv_models[scenario_name], progress=progress, start=start)
