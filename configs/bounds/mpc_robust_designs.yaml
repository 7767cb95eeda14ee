# A robust search over designed trajectories: besides the all-regime flight, every variation may draw a
# hover-to-cruise flight (cruise speed 40-200 ft/s, climbing or descending) or a wing-borne climbing turn
# (80-200 ft/s, 3000-6000 ft radius) with its keys drawn from ranges, each with rotor or surface faults
# (scale, stuck, or a rotor's hidden loss of effectiveness), steady wind, turbulence and both vehicle models.
# At load every end of every range (and every drawn flight) must give a flyable scenario: a range that asks
# for more than MAX_ACCEL_FT_S2 or a bank over 30 deg is an error naming its key here.
#
#   guamtune optimize --bounds configs/bounds/mpc_robust_designs.yaml --out results/mpc_robust_designs --jobs N
#
# What each flight flies: inputs/set_flights.csv of the run directory.
name: mpc_robust_designs
description: Paper's MPC variables; worst tracking, mean effort and comfort over 16 designed, faulted, windy flights.

sets:
  - name: robust
    seed: 2027
    base: [../scenarios/all_regime.yaml]   # one of the three drawn per variation: this file, or a design
    designs:
      - base: ../scenarios/hover_to_60.yaml      # its vehicle, initial position and heading, abort limits
        type: hover_to_cruise
        cruise_speed_ft_s: [40.0, 200.0]         # accelerate_s 40 s (the type's default): at most 7.5 ft/s^2
        climb_rate_ft_s: [-2.0, 4.0]             # positive up, from the start of the acceleration
        radius_ft: null                          # straight
      - base: ../scenarios/cruise_climb_turn.yaml   # starts trimmed at the drawn speed (u from the reference)
        type: cruise_climbing_turn
        speed_ft_s: [80.0, 200.0]
        radius_ft: [3000.0, 6000.0]              # bank at most 22.5 deg at 200 ft/s
        turn: [left, right]
        climb_rate_ft_s: [-4.0, 4.0]
    vehicle: [polynomial, buildup]
    faults:
      probability: 0.75
      effectors: [N1, N2, N3, N4, N5, N6, N7, N8, left_aileron, right_aileron, left_elevator, right_elevator,
                  rudder]
      kinds: [scale, stuck, effectiveness]   # effectiveness: rotors only (a surface draws scale or stuck)
      factor: [0.3, 0.8]
      start_time_s: [5.0, 40.0]
    wind:
      probability: 0.67
      speed_ft_s: [0.0, 8.0]
      direction_deg: [0.0, 360.0]
    turbulence:
      probability: 0.5
      intensities: [light, moderate]
      seeds: [1, 1000]
    initial_altitude_ft: [300.0, 800.0]
    train:
      count: 16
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
