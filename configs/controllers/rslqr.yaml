# The gain-scheduled RSLQR baseline (guamtune/control/rslqr.py): discrete LQR of the LPV model augmented with the
# integrals of the errors of [Vx, Vz, Vy] (heading frame) and the heading rate, at every grid point; gains
# interpolated in flight.  Weights are relative, on variables normalised by the paper's scale factors
# (Bryson's rule); integral scales 10 ft, 5 ft, 10 ft and 10 deg.
# Fault knowledge `measured`: each rotor command divided by that rotor's measured effectiveness (speed over command);
# configs/controllers/rslqr_paper.yaml is the paper's baseline, told nothing (`none`).
name: rslqr
description: Gain-scheduled robust servomechanism LQR (baseline).
rslqr:
  sample_time_s: 0.05         # the MPC's sample time too
  fault_knowledge: measured   # none | measured | estimated | declared (guamtune controllers rslqr)
  wing_borne_turns: coordinated   # coordinated (turn the course, no sideslip) | sideslip (heading held by sideslip)
  integral_weights: [1.0, 1.0, 1.0, 1.0]            # Vx, Vz, Vy, psi_dot integrals
  state_weights: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]   # u, w, q, theta, v, p, r, phi
  input_weights: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]   # N1..N9, flap, aileron, elevator, rudder
  outer_loop:
    kx: 0.1
    kp: 0.1
