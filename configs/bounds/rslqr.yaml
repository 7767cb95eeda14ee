# The RSLQR baseline tuned by the same tool: NSGA-II over its LQR weights and outer-loop gains, with the
# objectives, constraints and budget of the MPC's search (configs/bounds/mpc_extended.yaml), so that the tuned
# MPC is compared with a tuned RSLQR, not an untuned one.
#
#   guamtune optimize --bounds configs/bounds/rslqr.yaml --out results/rslqr --jobs 2
#
# Objectives are metric / reference (so ~1 at the reference); the hypervolume is taken against
# hypervolume_reference x each reference.  References as mpc_extended.yaml's (the same numbers, so that the two
# searches' objectives read alike).  Every run that diverges or fails is infeasible (the built-in constraint
# no_divergence); the search goes on.
name: rslqr
description: The RSLQR's Bryson weights (integral, state, pusher and surface inputs) and outer-loop gains kx, kp, ki.
controller: rslqr               # the kind tuned (guamtune controllers rslqr: its parameters)

scenarios:                      # relative to this file; objectives and constraints use the scenarios' names
  - ../scenarios/all_regime.yaml
  - ../scenarios/all_regime_n7_50.yaml

# Relative weights on variables normalised by the paper's scale factors (Bryson's rule), each a scalar entry (or
# group) of the controller's weight vectors (integral_weights, state_weights, input_weights), on a log scale a
# decade or more either side of the shipped 1; outer-loop gains linear (1/s), as the MPC's search.  The lift
# rotors' input weight stays 1: scaling every weight by one factor gives the same LQR gains, so searching all
# of them would be redundant.
variables:
  wi_vx:      {lower: 0.1,  upper: 100.0, scale: log}   # integral of the Vx error (scale 10 ft)
  wi_vz:      {lower: 0.1,  upper: 100.0, scale: log}   # integral of the Vz error (scale 5 ft)
  wi_vy:      {lower: 0.1,  upper: 100.0, scale: log}   # integral of the Vy error (scale 10 ft)
  wi_psi_dot: {lower: 0.1,  upper: 100.0, scale: log}   # integral of the heading-rate error (scale 10 deg)
  w_u:        {lower: 0.1,  upper: 10.0,  scale: log}   # states u, w, q, theta, v, p, r, phi (the paper's scales)
  w_w:        {lower: 0.1,  upper: 10.0,  scale: log}
  w_q:        {lower: 0.1,  upper: 10.0,  scale: log}
  w_theta:    {lower: 0.1,  upper: 10.0,  scale: log}
  w_v:        {lower: 0.1,  upper: 10.0,  scale: log}
  w_p:        {lower: 0.1,  upper: 10.0,  scale: log}
  w_r:        {lower: 0.1,  upper: 10.0,  scale: log}
  w_phi:      {lower: 0.1,  upper: 10.0,  scale: log}
  r_pusher:   {lower: 0.1,  upper: 10.0,  scale: log}   # input N9, relative to the lift rotors'
  r_surfaces: {lower: 0.1,  upper: 10.0,  scale: log}   # flap, aileron, elevator, rudder
  kx:         {lower: 0.02, upper: 1.0}                 # position error -> velocity; shipped 0.1
  kp:         {lower: 0.02, upper: 0.4}                 # heading error -> heading rate; shipped 0.1
  ki:         {lower: 0.0,  upper: 0.3}                 # integral of the position error -> velocity (1/s^2); shipped 0

fixed:                          # passed to every candidate as they are
  sample_time_s: 0.05
  r_lift: 1.0
  fault_knowledge: measured     # the shipped rslqr.yaml's (the MPC's search flies its default, measured, too)

objectives:
  - name: tracking
    metric: max_path_deviation_ft
    scenario: all_regime
    reference: 55.0             # the paper's RSLQR, nominal
  - name: tracking_n7
    metric: max_path_deviation_ft
    scenario: all_regime_n7_50
    reference: 55.0
  - name: effort
    metric: control_effort_rms  # normalised commands (rotors 1600 RPM, pusher 2000 RPM, surfaces 60 deg)
    scenario: all_regime
    reference: 0.41             # as mpc_extended.yaml (the paper-default MPC here)
  - name: comfort
    metric: rms_jerk_g_s        # rate of change of the felt acceleration
    scenario: all_regime
    reference: 0.01             # g/s
  - name: coupling
    metric: lateral_error_in_longitudinal_rms_ft   # cross-track error while accelerating, climbing, decelerating
    scenario: all_regime
    reference: 5.0

constraints:                    # scenario: all (the default) imposes it on every scenario flown
  - name: attitude_limits       # |theta|, |phi| <= 30 deg
    metric: attitude_violation_time_s
    max: 0.0
  - name: command_limits        # every command within its effector's range
    metric: command_limit_violation_time_s
    max: 0.0

initial:                        # flown in the first generation (the rest is random): configs/controllers/rslqr.yaml
  - {wi_vx: 1.0, wi_vz: 1.0, wi_vy: 1.0, wi_psi_dot: 1.0, w_u: 1.0, w_w: 1.0, w_q: 1.0, w_theta: 1.0, w_v: 1.0,
     w_p: 1.0, w_r: 1.0, w_phi: 1.0, r_pusher: 1.0, r_surfaces: 1.0, kx: 0.1, kp: 0.1, ki: 0.0}

population: 40
generations: 25
seed: 1
hypervolume_reference: 2.0
