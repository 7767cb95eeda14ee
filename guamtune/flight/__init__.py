"""Flights: one scenario flown by one controller (trim, reference, controller, simulation, score) and its export.

``FlightSetup`` loads the scenarios' vehicles and LPV models once and flies any controller on them;
``fly`` is one flight on a given vehicle and LPV model; ``export`` writes a flight's metrics and time history.
"""

from guamtune.flight.closed_loop import FlightResult, fly
from guamtune.flight.setup import FlightSetup, VehicleRequest, vehicle_request

__all__ = ["FlightResult", "FlightSetup", "VehicleRequest", "fly", "vehicle_request"]
