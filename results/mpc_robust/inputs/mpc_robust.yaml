# A robust search: every candidate flies 16 train flights over the vehicle's whole envelope (hover, transitions
# both ways with the lift rotors stopping and restarting, wing-borne cruise, climbs, descents and turns), seeded
# variations of five base flights with rotor and surface faults, steady wind, Dryden turbulence,
# both vehicle models and initial altitudes of 150-2,000 ft; 16 other flights (the validate split, drawn from the
# same ranges, sharing no flight with train) are flown only by
#   guamtune validate RUN_DIR            (and at the end of optimize)
# so that the chosen controllers are judged on conditions the search never saw.
#
#   guamtune optimize --bounds configs/bounds/mpc_robust.yaml --out results/mpc_robust --jobs 2
#
# Sized for two cores in about an hour (16 x 6 candidates, each up to 16 flights of 45-250 s): it refines the
# whole-envelope tune (its first generation holds mpc_tuned.yaml, a better member of its search and the
# all-regime tune); racing (on by default) stops a candidate's flights as soon as one fails (completes), hardest
# flights first.  Rotor faults keep factors >= 0.6: below that a lift rotor at hover turns under 550 RPM, outside
# NASA's model (the flight stops with that reason) unless the scenario sets vehicle.slow_rotor_blending.
name: mpc_robust
description: The whole-envelope MPC variables; worst-case tracking, mean effort and comfort over 16 faulted, windy flights.

sets:
  - name: robust
    seed: 2027
    base:                                  # one drawn per variation
      - ../scenarios/all_regime.yaml       # hover to 100 ft/s and back, 250 s
      - ../scenarios/hover_to_60.yaml      # hover, 60 ft/s turning climb, 45 s
      - ../scenarios/accel_200.yaml        # 100 -> 200 -> 100 ft/s: the rotors stop and restart, 140 s
      - ../scenarios/transition_climb.yaml      # the transition climbing at 7.4 ft/s, 75 s
      - ../scenarios/cruise_climb_turn.yaml     # wing-borne cruise, climb and turn, 92 s
    vehicle: [polynomial, buildup]         # one drawn per variation
    faults:                                # one fault, on 3 flights of 4
      probability: 0.75
      effectors: [N1, N2, N3, N4, N5, N6, N7, N8, N9, left_aileron, right_aileron, left_elevator, right_elevator,
                  rudder]
      kinds: [scale]                       # factor x the output (a lift rotor stuck turning cannot fly above
                                           # 102 kt in NASA's model: the flight leaves its domain)
      factor: [0.6, 0.95]
      start_time_s: [5.0, 60.0]
    wind:                                  # steady, horizontal, from a direction; on 2 flights of 3
      probability: 0.67
      speed_ft_s: [0.0, 8.0]               # 10 ft/s from t = 0 already brings the polynomial model down at hover
      direction_deg: [0.0, 360.0]
    turbulence:                            # Dryden (MIL-F-8785C), on 1 flight of 2
      probability: 0.5
      intensities: [light]                 # moderate gusts carry the airspeed past 102 kt before the lift
                                           # rotors have spun down: outside NASA's model
      seeds: [1, 1000]
    initial_altitude_ft: [150.0, 2000.0]   # the whole flight moved to start there
    train:
      files: [../scenarios/all_regime.yaml]   # the paper's flight, nominal
      count: 15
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


fixed:
  sample_time_s: 0.05
  hp: 50
  hc: 10
  fault_knowledge: measured

objectives:                    # of the train flights: aggregate max | min | mean | quantile(q) | cvar(alpha)
  - name: tracking
    metric: max_path_deviation_ft
    set: robust
    aggregate: max             # the worst flight
    reference: 55.0            # the paper's RSLQR on all_regime, as the other searches
  - name: tracking_q90
    metric: max_path_deviation_ft
    set: robust
    aggregate: quantile(0.9)
    reference: 55.0
  - name: effort
    metric: control_effort_rms
    set: robust
    aggregate: mean
    reference: 0.3
  - name: comfort
    metric: rms_jerk_g_s
    set: robust
    aggregate: mean
    reference: 0.1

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
initial:                       # mpc_tuned.yaml (s0-g002-i026 of results/mpc_full_envelope), s0-g004-i023 of it,
                               # and mpc_tuned_all_regime.yaml (its first candidate)
  - {w_u: 90.07070000000002, w_w: 5.33224, w_q: 0.02970962731045971, w_theta: 8.785460000000002, w_v: 5.560278376675015, w_p: 1.14059, w_r: 141.77700000000004, w_phi: 0.011868194851818137, k_a: 2.0281309456788748, k_ra: 11.547096539846583, k_r: 0.08452705270814807, k_rr: 0.36615342025783193, kx: 0.7029517857533509, kp: 0.252498, ki: 0.137883, w_theta_wing_borne: 439.2729999999998, w_u_wing_borne: 90.07070000000002, w_w_wing_borne: 5.33224, k_flap_wing_borne: 126.95427457897958}
  - {w_u: 90.07070000000002, w_w: 5.6178361506650365, w_q: 0.20096439208836778, w_theta: 8.785460000000002, w_v: 3.5709400000000002, w_p: 1.14059, w_r: 141.72439387095469, w_phi: 0.0006837854477824668, k_a: 2.0552, k_ra: 9.375743772320854, k_r: 0.08417291705539665, k_rr: 0.36982099999999996, kx: 0.9950348194062485, kp: 0.31697535694997575, ki: 0.137883, w_theta_wing_borne: 364.0730750059625, w_u_wing_borne: 77.58230173024432, w_w_wing_borne: 0.8961767490509049, k_flap_wing_borne: 1.1343302899770786}
  - {w_u: 90.07070000000002, w_w: 5.33224, w_q: 0.03141479999999999, w_theta: 8.785460000000002, w_v: 3.5709400000000002, w_p: 1.14059, w_r: 141.77700000000004, w_phi: 0.0006789100000000003, k_a: 2.0552, k_ra: 11.424300000000002, k_r: 0.0842294, k_rr: 0.36982099999999996, kx: 0.995057, kp: 0.252498, ki: 0.137883, w_theta_wing_borne: 439.2729999999998, w_u_wing_borne: 90.07070000000002, w_w_wing_borne: 5.33224, k_flap_wing_borne: 2.0552}

population: 16
generations: 6
seed: 1
hypervolume_reference: 2.0
