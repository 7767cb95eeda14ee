# A robust search: every candidate flies 16 train flights, seeded variations of the all-regime flight and of the
# hover_to_60 transition with rotor and surface faults, steady wind, Dryden turbulence and both vehicle models;
# 16 other flights
# (the validate split, drawn from the same ranges, sharing no flight with train) are flown only by
#   guamtune validate RUN_DIR            (and at the end of optimize)
# so that the chosen controllers are judged on conditions the search never saw.
#
#   guamtune optimize --bounds configs/bounds/mpc_robust.yaml --out results/mpc_robust --jobs N
#
# 32 x 20 candidates x 16 flights: a cluster's job (--scheduler), not a laptop's; racing (on by default) stops
# flying a candidate as soon as one of its flights fails (all_complete), or once it is certainly dominated
# (rank-safe: it never changes the search), hardest flights first. Designed trajectories with ranges
# (designs:) and effectiveness faults: configs/bounds/mpc_robust_designs.yaml.
# Faults that take a lift rotor below 550 RPM at low speed leave NASA's model's domain (the flight stops with that
# reason) unless the base scenario sets vehicle.slow_rotor_blending.
name: mpc_robust
description: Paper's MPC variables; worst-case tracking, mean effort and comfort over 16 faulted, windy flights.

sets:
  - name: robust
    seed: 2026
    base:                                  # one drawn per variation
      - ../scenarios/all_regime.yaml
      - ../scenarios/hover_to_60.yaml
    vehicle: [polynomial, buildup]         # one drawn per variation
    faults:                                # one fault, on 3 flights of 4
      probability: 0.75
      effectors: [N1, N2, N3, N4, N5, N6, N7, N8, left_aileron, right_aileron, left_elevator, right_elevator,
                  rudder]
      kinds: [scale, stuck]                # scale: factor x the output; stuck: frozen where it is at the start
      factor: [0.3, 0.8]
      start_time_s: [5.0, 40.0]
    wind:                                  # steady, horizontal, from a direction; on 2 flights of 3
      probability: 0.67
      speed_ft_s: [0.0, 8.0]               # 10 ft/s from t = 0 already brings the polynomial model down at hover
      direction_deg: [0.0, 360.0]
    turbulence:                            # Dryden (MIL-F-8785C), on 1 flight of 2
      probability: 0.5
      intensities: [light, moderate]
      seeds: [1, 1000]
    initial_altitude_ft: [150.0, 500.0]    # the whole flight moved to start there (the bases start at 200 ft)
    train:
      files: [../scenarios/all_regime.yaml, ../scenarios/all_regime_n7_50.yaml]   # the shipped tuning's two flights
      count: 14
    validate:
      count: 16

variables:
  w_u:     {lower: 1.0,    upper: 100.0,  scale: log}   # paper 10
  w_w:     {lower: 0.5,    upper: 50.0,   scale: log}   # paper 5
  w_q:     {lower: 0.01,   upper: 1.0,    scale: log}   # paper 0.1
  w_theta: {lower: 0.5,    upper: 50.0,   scale: log}   # paper 5
  w_v:     {lower: 0.1,    upper: 10.0,   scale: log}   # paper 1
  w_p:     {lower: 1.0,    upper: 100.0,  scale: log}   # paper 10
  w_r:     {lower: 5.0,    upper: 500.0,  scale: log}   # paper 50
  w_phi:   {lower: 0.0001, upper: 1.0,    scale: log}   # paper 0.001
  k_a:     {lower: 0.05,   upper: 5.0,    scale: log}   # paper 0.5
  k_ra:    {lower: 1.0,    upper: 100.0,  scale: log}   # paper 10
  k_r:     {lower: 0.05,   upper: 5.0,    scale: log}   # paper 0.5
  k_rr:    {lower: 0.1,    upper: 10.0,   scale: log}   # paper 1
  kx:      {lower: 0.02,   upper: 1.0}                  # paper 0.1
  kp:      {lower: 0.02,   upper: 0.4}                  # paper 0.1

fixed:
  sample_time_s: 0.05
  hp: 50
  hc: 10

objectives:                    # of the train flights: aggregate max | min | mean | quantile(q) | cvar(alpha)
  - name: tracking
    metric: max_path_deviation_ft
    set: robust
    aggregate: max             # the worst flight
    reference: 55.0
  - name: effort
    metric: control_effort_rms
    set: robust
    aggregate: mean
    reference: 0.41
  - name: comfort
    metric: rms_jerk_g_s
    set: robust
    aggregate: mean
    reference: 0.01

constraints:
  - name: completes            # every train flight completes (max_failures: k would let k fail)
    set: robust
    all_complete: true
  - name: attitude_limits      # |theta|, |phi| <= 30 deg on every flight
    metric: attitude_violation_time_s
    set: robust
    aggregate: max
    max: 0.0
  - name: command_limits
    metric: command_limit_violation_time_s
    set: robust
    aggregate: max
    max: 0.0

racing: true
population: 32
generations: 20
seed: 1
