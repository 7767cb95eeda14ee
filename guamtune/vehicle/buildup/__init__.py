"""The buildup model: guamtune's own first-principles aero-propulsive model of the Lift+Cruise (SPEC.md section 2).

It ships with the project (NASA's polynomial database cannot), built from the configuration facts of GUAM's
Lift+Cruise and stated assumptions, all in ``lift_cruise.yaml``.  Interface as the polynomial model's:
``x = [u, v, w, p, q, r]`` (ft/s, rad/s), rotors N1..N9 (rad/s, paper order), surfaces ``[left_aileron,
right_aileron, left_elevator, right_elevator, rudder]`` (rad), forces and moments about the CG in body axes.

Physics (``kernels.py``).  Every component sees its local air velocity ``v + omega x r``: the rates change each
rotor's inflow and each surface's angle of attack, which is the model's damping.

* **Propulsors** (8 lift rotors, the pusher): blade-element theory of a fixed-pitch rotor with linear twist and
  uniform inflow, closed form in the climb velocity through the disc ``V_in`` and the edgewise velocity ``V_e``,
  ``T = rho A sigma a/2 [theta_0 (U^2/3 + W^2/2) + theta_tw/4 (U^2 + W^2) - U (V_in + v_i)/2]``, ``U = Omega R``;
  the induced velocity from Glauert's momentum balance ``T = 2 rho A v_i sqrt(V_e^2 + (V_in + v_i)^2)`` (bracketed
  Newton).  In hover ``T = 2 rho A v_i^2`` and ``P = kappa T v_i + rho A U^3 sigma c_d0/8``: the figure of merit of
  modified momentum theory.  ``W = V_e U^2 / sqrt(U^4 + (V_e/mu_f)^4)`` is ``V_e`` at low advance ratio and fades
  out beyond ``mu_f``.  Blade stall: ``T`` saturates smoothly at ``C_T/sigma = max_blade_loading``, a limit that
  halves at ``mu = loading_advance_ratio`` (the retreating blade stalls), so a slow rotor in fast flight carries
  little and a stopped one only its hub drag.  Also the H-force (profile drag and lift tilted by the inflow), the
  hub rolling moment of the advancing blade, and the torque
  ``Q = R [(V_in + kappa v_i) T/U - mu H_i + rho A U^2 sigma c_d0/8 (1 + 4.65 mu^2)]``, whose reaction on the
  airframe is ``-Q`` about the rotation vector ``rotation_sense * spin * axis``; the plant's rotor angular
  momentum turns the same way (``rotor_rotation_sign``).
* **Wing**: two panels (strips at +-b/4, so roll damping is the elliptic wing's ``-CL_alpha/8``), each with the
  flaperon of its side (flap and aileron commands are ganged onto ``left/right_aileron``).  **Horizontal tail**: two
  panels with their elevators, in the wing's downwash ``2 CL_w / (pi AR)``.  **Fin** with the rudder.  Each panel:
  Helmbold finite-wing lift slope, Glauert's flap effectiveness and flap moment, induced and profile drag, section
  pitching moment, and a sigmoid blend from the linear lift to the flat plate (``C_N,90 sin(alpha)``) through stall.
  Signs as GUAM's (checked against the polynomial model): positive flap and aileron surfaces trailing edge down
  (more lift; GUAM's hover flap of -25 deg is trailing edge up), positive elevator trailing edge down (nose down),
  positive rudder trailing edge right (fin pushed left, nose right).
* **Fuselage**: cross-flow drag areas along the body axes at the cabin's centroid, and the slender-body (Munk)
  moment ``rho V_munk (0, u w, -u v)``, which makes the airframe alone unstable in pitch and yaw.
* **Rotor-wake interference** (hover and low speed): the lift rotors' wakes wash the wing, fuselage and booms
  between the rows; its net effect is taken as a pitching moment ``-l_row T W^4`` per lift rotor, one calibrated
  arm ``l_row`` per row (front: nose down, rear: nose up, so each row's effective thrust line moves toward the CG),
  faded out as the wake skews back and clears the airframe, ``W^4 = U^4 / (U^4 + (V_e/mu_w)^4)`` (half at
  ``mu = mu_w = wake_advance_ratio``, 0.15).  It is what makes the hover trim's rows nearly equal, as in NASA's
  polynomial (CFD-based) model, whose pitching-moment arm of a rotor's thrust in hover is about 3.8 ft for both
  rows against the geometric 9.0 (front) and 5.1 ft (rear).  Any net download is not modelled separately (the
  lift-rotor collective, fitted to the hover speed, absorbs it).

Not modelled otherwise: the wakes' forces on the wing, tail and other rotors; ground effect; compressibility
(``a`` is part of the interface and unused).

Calibration (``calibrated`` in the YAML): six scalars fitted against NASA's polynomial model through
``guamtune.trim.equilibrium`` at sea level, each by Brent's method on its own target, repeated in turn until they no
longer changed (three passes): the lift rotors' collective (mean rotor speed of the hover trim), the wing's
zero-lift incidence (the level trims' pitch at 160 and 200 ft/s, equal and opposite errors), the fuselage's axial
drag area (the axial force of the polynomial model at its own 200 ft/s trim state with the pusher off, so the
drag), the pusher's collective (the pusher speed of the 200 ft/s trim).  Then the two wake-interference arms
(front 5.01 ft, rear -1.61 ft), each set so that this model's hover pitching-moment arm of a rotor's thrust
(``dM/dT``, one rotor perturbed at a time at the model's own hover trim), averaged over the row, equals the
polynomial model's at its hover trim (the arm is linear in ``l_row``: one correction step after the first); and the lift-rotor collective again (15.055 -> 15.279 deg).  The hover trim's rotor speeds are
then each within 5% of the polynomial model's (before, the front row was 15% slow and the rear 14% fast); the other
three scalars' targets are not moved (the lift rotors are stopped at 160 and 200 ft/s, and the wake term is
nearly gone by mu ~ 0.3).  No coefficient of NASA's models enters.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from guamtune.vehicle.base import Vehicle, VehicleKernel
from guamtune.vehicle.buildup import kernels
from guamtune.vehicle.buildup.parameters import BuildupModel, load_buildup_model


@dataclass(frozen=True)
class PropulsorState:
    """One propulsor's loads: thrust along its axis, aerodynamic torque, induced velocity, H-force and hub moment."""

    thrust_lbf: float
    torque_ftlbf: float
    induced_velocity_fps: float
    h_force_lbf: np.ndarray  # (3,) body axes
    hub_moment_ftlbf: np.ndarray  # (3,) body axes


class BuildupVehicle(Vehicle):
    """The buildup model behind the shared vehicle interface (see the module docstring)."""

    aero = "buildup"

    def __init__(self, model: BuildupModel | None = None):
        self.model = model if model is not None else load_buildup_model()
        self.config = self.model.vehicle
        self._params = self.model.as_params()
        self.fingerprint = "buildup:" + self.model.digest()

    @classmethod
    def from_yaml(cls, path: str | Path) -> "BuildupVehicle":
        """A buildup vehicle from another YAML of the layout of the packaged ``lift_cruise.yaml``."""
        return cls(load_buildup_model(path))

    @property
    def params(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The kernels' ``P = (prop, surf, body)``."""
        return self._params

    @property
    def kernel(self) -> VehicleKernel:
        return VehicleKernel(kernels.forces_moments, self._params)

    @property
    def rotor_rotation_sign(self) -> np.ndarray:
        """``rotation_sense * spin``: the sense each rotor turns in this model, that of its reaction torque."""
        return self._params[0][:, kernels.SENSE].copy()

    def forces_moments(self, x, rotors, surfaces, rho, a) -> np.ndarray:
        out = np.empty(6)
        kernels.forces_moments(np.asarray(x, dtype=float), np.asarray(rotors, dtype=float),
                               np.asarray(surfaces, dtype=float), float(rho), float(a), self._params, out)
        return out

    def forces_moments_batch(self, X, R, S, rho, a) -> np.ndarray:
        X = np.ascontiguousarray(X, dtype=float)
        n = X.shape[0]
        out = np.empty((n, 6))
        kernels.forces_moments_batch(
            X, np.ascontiguousarray(R, dtype=float), np.ascontiguousarray(S, dtype=float),
            np.broadcast_to(np.asarray(rho, dtype=float), (n,)).copy(),
            np.broadcast_to(np.asarray(a, dtype=float), (n,)).copy(), self._params, out,
        )
        return out

    def is_valid(self, x, rotors, surfaces, rho, a) -> bool:
        """The model has no branches: valid wherever its inputs and outputs are finite."""
        vals = np.r_[np.asarray(x, float), np.asarray(rotors, float), np.asarray(surfaces, float), rho, a]
        if not np.all(np.isfinite(vals)):
            return False
        return bool(np.all(np.isfinite(self.forces_moments(x, rotors, surfaces, rho, a))))

    def propulsor_state(self, k: int, velocity_fps: np.ndarray, omega_rad_s: float, rho: float) -> PropulsorState:
        """Propulsor ``k`` (0-based, paper order) alone, its hub moving through the air at ``velocity_fps`` (body)."""
        out = np.empty(9)
        vx, vy, vz = (float(c) for c in velocity_fps)
        kernels.propulsor_loads(self._params, int(k), vx, vy, vz, float(omega_rad_s), float(rho), out)
        return PropulsorState(thrust_lbf=float(out[0]), torque_ftlbf=float(out[7]), induced_velocity_fps=float(out[8]),
                              h_force_lbf=out[1:4].copy(), hub_moment_ftlbf=out[4:7].copy())

    @staticmethod
    def reference_kernels():
        """The kernels of ``kernels.py`` as pure Python functions (slow; for tests and benchmarks)."""
        from guamtune._jit import python_reference

        return python_reference(kernels)


__all__ = ["BuildupVehicle", "PropulsorState", "BuildupModel", "load_buildup_model"]
