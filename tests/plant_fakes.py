"""Fake vehicles for the plant and simulation tests: known forces, so that the plant's physics can be checked alone."""

from __future__ import annotations

import numpy as np
from numba import njit

from guamtune.vehicle.base import Vehicle, VehicleKernel
from guamtune.vehicle.config import VehicleConfig

RHO0 = 0.0023769
A0 = 1116.45


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def toy_config() -> VehicleConfig:
    """Lift+Cruise-like mass properties with a product of inertia and rotor axes that are not all parallel."""
    lift_axes = [_unit(np.array([0.05 * (k % 3 - 1), 0.04 * (k % 2) - 0.02, -1.0])) for k in range(8)]
    return VehicleConfig(
        mass_slug=181.789249,
        inertia_slugft2=np.array([[13051.7, 0.0, -812.0], [0.0, 16660.8, 0.0], [-812.0, 0.0, 24735.1]]),
        cg_ft=np.zeros(3),
        wing_area_ft2=186.0,
        chord_ft=3.18,
        span_ft=47.5,
        rotor_position_ft=np.zeros((9, 3)),
        rotor_diameter_ft=np.array([10.0] * 8 + [9.0]),
        rotor_spin=np.array([-1.0, 1.0, 1.0, -1.0, -1.0, 1.0, 1.0, -1.0, 1.0]),
        rotor_inertia_slugft2=np.array([13.486] * 8 + [17.486]),
        rotor_axis_body=np.array(lift_axes + [np.array([1.0, 0.0, 0.0])]),
    )


@njit(cache=True)
def zero_fm(x6, rotors, surfaces, rho, a, params, out):
    for i in range(6):
        out[i] = 0.0
    return 0


@njit(cache=True)
def constant_fm(x6, rotors, surfaces, rho, a, params, out):
    for i in range(6):
        out[i] = params[0][i]
    return 0


@njit(cache=True)
def probe_fm(x6, rotors, surfaces, rho, a, params, out):
    """No force or moment; records the air-relative velocity and rates of its last call in ``params[0]``."""
    for i in range(6):
        params[0][i] = x6[i]
        out[i] = 0.0
    return 0


@njit(cache=True)
def toy_fm(x6, rotors, surfaces, rho, a, params, out):
    """Linear damping in (v, omega), thrust ~ n^2 along each rotor axis, surface moments, all scaled by rho and a."""
    damping, thrust_coef, axes, surface_gain = params
    sigma = rho / RHO0
    for i in range(6):
        s = 0.0
        for j in range(6):
            s += damping[i, j] * x6[j]
        out[i] = sigma * s
    out[0] -= 1e-3 * x6[0] * abs(x6[0]) * (A0 / a)
    for k in range(9):
        t = sigma * thrust_coef[k] * rotors[k] * rotors[k]
        for i in range(3):
            out[i] += t * axes[k, i]
    for i in range(3):
        for j in range(5):
            out[3 + i] += sigma * surface_gain[i, j] * surfaces[j]
    # a rotor-speed-dependent yaw torque, as real rotors have
    for k in range(9):
        out[5] += 1e-3 * (k - 4) * rotors[k] * rotors[k]
    return 0


class FakeVehicle(Vehicle):
    """A Vehicle whose kernel is one of the fake fm functions above."""

    aero = "fake"

    def __init__(self, fm, params: tuple, config: VehicleConfig | None = None) -> None:
        self.config = toy_config() if config is None else config
        self._fm = fm
        self._params = params

    def forces_moments(self, x, rotors, surfaces, rho, a):
        out = np.empty(6)
        self._fm(np.ascontiguousarray(x, float), np.ascontiguousarray(rotors, float),
                 np.ascontiguousarray(surfaces, float), float(rho), float(a), self._params, out)
        return out

    def forces_moments_batch(self, X, R, S, rho, a):
        return np.array([self.forces_moments(X[i], R[i], S[i], rho[i], a[i]) for i in range(len(X))])

    @property
    def kernel(self) -> VehicleKernel:
        return VehicleKernel(self._fm, self._params)


def zero_vehicle(config: VehicleConfig | None = None) -> FakeVehicle:
    return FakeVehicle(zero_fm, (np.zeros(1),), config)


def probe_vehicle(config: VehicleConfig | None = None) -> FakeVehicle:
    """A vehicle with no aerodynamics whose ``_params[0]`` shows what its last fm call was given."""
    return FakeVehicle(probe_fm, (np.zeros(6),), config)


def constant_vehicle(fm6: np.ndarray, config: VehicleConfig | None = None) -> FakeVehicle:
    return FakeVehicle(constant_fm, (np.ascontiguousarray(fm6, dtype=float),), config)


def toy_vehicle(seed: int = 0, config: VehicleConfig | None = None) -> FakeVehicle:
    rng = np.random.default_rng(seed)
    cfg = toy_config() if config is None else config
    damping = -np.abs(np.diag(rng.uniform(5.0, 50.0, 6))) + rng.normal(0.0, 2.0, (6, 6))
    params = (
        np.ascontiguousarray(damping),
        rng.uniform(0.03, 0.05, 9),
        np.ascontiguousarray(cfg.rotor_axis_body, dtype=float),
        rng.normal(0.0, 3000.0, (3, 5)),
    )
    return FakeVehicle(toy_fm, params, cfg)
