# The adaptive MPC tuned by NSGA-II over the whole envelope: member s0-g002-i026 of the search of
# configs/bounds/mpc_full_envelope.yaml (seed 1, 40 x 25; run on commit 5a85ab5 with the polynomial model, one core,
# interrupted after generations 0-2: 120 evaluations, 74 failed, 426 flights flown, 311 skipped by racing, 2,129 s;
# history.csv, flights.csv and summary.json in results/mpc_full_envelope, to be resumed). Chosen by the rule the
# issue states: the one member whose four train flights all stay under 10 ft (max 8.88 ft) with the all-regime
# pair under 0.5 ft (0.322, 0.337 ft); started from mpc_tuned_all_regime.yaml (the search's first candidate), it
# differs in w_q, w_v, w_phi, k_a, k_ra, k_r, k_rr, kx and a 62x wing-borne flap penalty (k_flap_wing_borne 127,
# the paper's proposal).
#
# Flown with the polynomial model, max path deviation (ft), all completed, no attitude or command-limit violation:
# train: accel_200 3.40, transition_descent 5.69, transition_climb_12 8.88, full_envelope 6.22; validate (never
# flown in the search): transition_climb 5.19, cruise_climb_turn 6.16, flight_plan_long 8.66; all_regime 0.322,
# all_regime_n7_50 0.337 (measured knowledge), against the RSLQR's 1.084 and 1.091.
# tests/test_tuned_controller.py flies it against the RSLQR.
name: mpc_tuned
description: Adaptive LPV MPC tuned by NSGA-II over the whole envelope (eval_id s0-g002-i026 of mpc_full_envelope.yaml).
origin:
  search_dir: results/mpc_full_envelope
  bounds: configs/bounds/mpc_full_envelope.yaml
  seed: 1
  size: 40 x 25 (generations 0-2 run, 120 evaluations)
  commit: 5a85ab5
  eval_id: s0-g002-i026
  search: 0
  generation: 2
  objectives:
    tracking_envelope: 0.1614087115426486
    tracking: 0.005862411315117892
    tracking_n7: 0.006119995616860601
    effort: 1.0375537619571098
    comfort: 1.6895416005606374
mpc:
  sample_time_s: 0.05
  hp: 50
  hc: 10
  w_u: 90.07070000000002
  w_w: 5.33224
  w_q: 0.02970962731045971
  w_theta: 8.785460000000002
  w_v: 5.560278376675015
  w_p: 1.14059
  w_r: 141.77700000000004
  w_phi: 0.011868194851818137
  k_a: 2.0281309456788748
  k_ra: 11.547096539846583
  k_r: 0.08452705270814807
  k_rr: 0.36615342025783193
  w_u_wing_borne: 90.07070000000002
  w_w_wing_borne: 5.33224
  w_theta_wing_borne: 439.2729999999998
  k_flap_wing_borne: 126.95427457897958
  kx: 0.7029517857533509
  kp: 0.252498
  ki: 0.137883
  fault_knowledge: measured
