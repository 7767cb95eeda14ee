# The extended tuning problem over the whole envelope: mpc_extended.yaml's variables (the paper's plus ki) and the
# MPC's regime-dependent weights (guamtune.control.regime_weights: a weight's wing-borne value, from 160 ft/s,
# blended from its hover value across the rotors' fade band), scored on the whole-envelope flights, hand-overs
# both ways, as well as the all-regime pair.  The paper's remark: its MPC kept about -27 deg of flap in cruise, and it proposes a
# regime-dependent flap penalty: k_flap_wing_borne.
#
#   guamtune optimize --bounds configs/bounds/mpc_full_envelope.yaml --out results/mpc_full_envelope --jobs 2
#
# The envelope set's train flights are the rotor stop and restart (accel_200: 100 -> 200 -> 100 ft/s), a descending
# restart, a 12 ft/s climbing stop and the 11.5-minute whole-envelope flight; its validate flights are the others the issue names.  Racing flies the
# hardest flight first and stops a candidate at its first failed flight.
# Objectives are metric / reference, as in mpc_extended.yaml (see there for the references); effort and comfort
# references measured on full_envelope (guamtune evaluate mpc_tuned_all_regime --baseline rslqr --scenario
# configs/scenarios/full_envelope.yaml).
name: mpc_full_envelope
description: The paper's MPC variables, ki and the wing-borne weights, over the whole envelope.

sets:
  - name: envelope
    train:
      files: [../scenarios/accel_200.yaml, ../scenarios/transition_descent.yaml, ../scenarios/transition_climb_12.yaml,
              ../scenarios/full_envelope.yaml]
    validate:
      files: [../scenarios/transition_climb.yaml, ../scenarios/cruise_climb_turn.yaml,
              ../scenarios/flight_plan_long.yaml]

scenarios:                      # relative to this file; objectives and constraints use the scenarios' names
  - ../scenarios/all_regime.yaml
  - ../scenarios/all_regime_n7_50.yaml

variables:
  w_u:     {lower: 1.0,    upper: 100.0,  scale: log}   # paper 10
  w_w:     {lower: 0.5,    upper: 50.0,   scale: log}   # paper 5
  w_q:     {lower: 0.01,   upper: 1.0,    scale: log}   # paper 0.1
  w_theta: {lower: 0.5,    upper: 50.0,   scale: log}   # paper 5
  w_v:     {lower: 0.1,    upper: 10.0,   scale: log}   # paper 1
  w_p:     {lower: 1.0,    upper: 100.0,  scale: log}   # paper 10
  w_r:     {lower: 5.0,    upper: 500.0,  scale: log}   # paper 50
  w_phi:   {lower: 0.0001, upper: 1.0,    scale: log}   # paper 0.001
  k_a:     {lower: 0.05,   upper: 5.0,    scale: log}   # surfaces, magnitude; paper 0.5
  k_ra:    {lower: 1.0,    upper: 100.0,  scale: log}   # surfaces, rate; paper 10
  k_r:     {lower: 0.05,   upper: 5.0,    scale: log}   # propellers, magnitude; paper 0.5
  k_rr:    {lower: 0.1,    upper: 10.0,   scale: log}   # propellers, rate; paper 1
  kx:      {lower: 0.02,   upper: 1.0}                  # position error -> velocity; paper 0.1
  kp:      {lower: 0.02,   upper: 0.4}                  # heading error -> heading rate; paper 0.1
  ki:      {lower: 0.0,    upper: 0.3}                  # extension: integral of the position error (1/s^2)
  # wing-borne values (from 160 ft/s; hover value below 145 ft/s, a half cosine across the fade band)
  w_theta_wing_borne: {lower: 10.0,  upper: 2000.0, scale: log}  # unset: 50 x w_theta (439 with mpc_tuned_all_regime)
  w_u_wing_borne:     {lower: 1.0,   upper: 1000.0, scale: log}  # unset: w_u (90 with mpc_tuned_all_regime)
  w_w_wing_borne:     {lower: 0.5,   upper: 500.0,  scale: log}  # unset: w_w (5.3 with mpc_tuned_all_regime)
  k_flap_wing_borne:  {lower: 0.05,  upper: 500.0,  scale: log}  # the paper's flap penalty; unset: k_a (2.06)

fixed:                          # passed to every candidate as they are
  sample_time_s: 0.05
  hp: 50
  hc: 10
  fault_knowledge: measured     # as mpc_tuned_all_regime.yaml flies

objectives:                     # of the envelope set's train flights: aggregate max | mean | quantile(q) | cvar(alpha)
  - name: tracking_envelope
    metric: max_path_deviation_ft
    set: envelope
    aggregate: max              # the worst of its flights
    reference: 55.0             # the paper's RSLQR on all_regime, as the others
  - name: tracking
    metric: max_path_deviation_ft
    scenario: all_regime
    reference: 55.0
  - name: tracking_n7
    metric: max_path_deviation_ft
    scenario: all_regime_n7_50
    reference: 55.0
  - name: effort
    metric: control_effort_rms
    set: envelope
    aggregate: mean
    reference: 0.26             # the RSLQR on full_envelope: 0.2558 (mpc_tuned_all_regime 0.2557); all_regime's 0.41 is not this flight's
  - name: comfort
    metric: rms_jerk_g_s
    set: envelope
    aggregate: mean
    reference: 0.1              # the RSLQR on full_envelope: 0.105 g/s (mpc_tuned 0.074); 0.01 put every point outside the
                                # hypervolume box (2 x the references)

constraints:
  - name: completes             # every envelope flight completes
    set: envelope
    all_complete: true
  - name: attitude_limits       # |theta|, |phi| <= 30 deg, on every flight of the set and of the pair
    metric: attitude_violation_time_s
    set: envelope
    aggregate: max
    max: 0.0
  - name: command_limits        # every command within its effector's range
    metric: command_limit_violation_time_s
    set: envelope
    aggregate: max
    max: 0.0
  - name: attitude_limits_pair
    metric: attitude_violation_time_s
    max: 0.0
  - name: command_limits_pair
    metric: command_limit_violation_time_s
    max: 0.0

racing: true
initial:                        # flown in the first generation: configs/controllers/mpc_tuned_all_regime.yaml, its wing-borne
                                # weights at their unset values (so it flies as shipped)
  - {w_u: 90.0707, w_w: 5.33224, w_q: 0.0314148, w_theta: 8.78546, w_v: 3.57094, w_p: 1.14059, w_r: 141.777,
     w_phi: 0.00067891, k_a: 2.0552, k_ra: 11.4243, k_r: 0.0842294, k_rr: 0.369821, kx: 0.995057, kp: 0.252498,
     ki: 0.137883, w_theta_wing_borne: 439.273, w_u_wing_borne: 90.0707, w_w_wing_borne: 5.33224,
     k_flap_wing_borne: 2.0552}

population: 40
generations: 25
seed: 1
hypervolume_reference: 2.0
