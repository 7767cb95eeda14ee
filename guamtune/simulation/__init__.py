"""The closed-loop plant: standard atmosphere, 6-DOF rigid body with rotor gyroscopics, actuators, faults."""

from guamtune.simulation.atmosphere import AtmosphereState, atmosphere, standard_atmosphere, standard_atmosphere_nb
from guamtune.simulation.effectors import PHYSICAL_EFFECTOR_NAMES, Fault
from guamtune.simulation.kinematics import dcm_body_to_ned, euler_from_quaternion, quaternion_from_euler
from guamtune.simulation.plant import DEFAULT_DT_S, N_RIGID_BODY, N_STATES, Plant, PlantOptions, StopLimits
from guamtune.simulation.simulate import Controller, Measurement, SimulationResult, simulate

__all__ = [
    "AtmosphereState",
    "atmosphere",
    "standard_atmosphere",
    "standard_atmosphere_nb",
    "PHYSICAL_EFFECTOR_NAMES",
    "Fault",
    "dcm_body_to_ned",
    "euler_from_quaternion",
    "quaternion_from_euler",
    "DEFAULT_DT_S",
    "N_RIGID_BODY",
    "N_STATES",
    "Plant",
    "PlantOptions",
    "StopLimits",
    "Controller",
    "Measurement",
    "SimulationResult",
    "simulate",
]
