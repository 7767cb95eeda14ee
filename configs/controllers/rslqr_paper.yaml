# The gain-scheduled RSLQR baseline (guamtune/control/rslqr.py): discrete LQR of the LPV model augmented with the
# integrals of the errors of [Vx, Vz, Vy] (heading frame) and the heading rate, at every grid point; gains
# interpolated in flight.  Weights are relative, on variables normalised by the paper's scale factors
# (Bryson's rule); integral scales 10 ft, 5 ft, 10 ft and 10 deg.
# The paper's baseline: the design of configs/controllers/rslqr.yaml, told nothing of faults (fault knowledge `none`:
# no division of the rotor commands by their measured effectiveness).
name: rslqr_paper
description: Gain-scheduled robust servomechanism LQR, the paper's baseline (told nothing of faults).
rslqr:
  sample_time_s: 0.05         # the MPC's sample time too
  fault_knowledge: none       # none | measured | estimated | declared (guamtune controllers rslqr)
  integral_weights: [1.0, 1.0, 1.0, 1.0]            # Vx, Vz, Vy, psi_dot integrals
  state_weights: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]   # u, w, q, theta, v, p, r, phi
  input_weights: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]   # N1..N9, flap, aileron, elevator, rudder
  outer_loop:
    kx: 0.1
    kp: 0.1
