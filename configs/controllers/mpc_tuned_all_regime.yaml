# The adaptive MPC tuned on the all-regime pair (session 2; mpc_tuned until session 4, when
# configs/controllers/mpc_tuned.yaml became the whole-envelope re-tune): the best-tracking controller of a 40 x 25 search of
# configs/bounds/mpc_extended.yaml (the paper's variables plus the outer loop's integral gain ki) with the
# polynomial model, its first generation seeded with the paper's defaults and the front of earlier, smaller
# searches (guamtune optimize --initial); 999 evaluations in 61 min on two cores.
#
# Flown with the polynomial model (session 4's code), max path deviation: all_regime 0.221 ft, all_regime_n7_50
# 0.302 ft with fault knowledge measured, against the RSLQR's 1.084 ft and 1.091 ft; over the whole envelope
# (tuned on none of it) accel_200 4.61, transition_climb 5.55, transition_climb_12 12.4, transition_descent 1.54,
# cruise_climb_turn 4.80, full_envelope 5.28, flight_plan_long 6.11 ft, no constraint violation. Its re-tune over
# the whole envelope is configs/bounds/mpc_full_envelope.yaml (results/mpc_full_envelope).
# tests/test_tuned_controller.py flies it against the RSLQR.
name: mpc_tuned_all_regime
description: Adaptive LPV MPC tuned by NSGA-II on the all-regime pair (best tracking of a 40 x 25 search of mpc_extended.yaml).
mpc:
  sample_time_s: 0.05
  hp: 50
  hc: 10
  w_u: 90.0707
  w_w: 5.33224
  w_q: 0.0314148
  w_theta: 8.78546
  w_v: 3.57094
  w_p: 1.14059
  w_r: 141.777
  w_phi: 0.00067891
  k_a: 2.0552
  k_ra: 11.4243
  k_r: 0.0842294
  k_rr: 0.369821
  kx: 0.995057
  kp: 0.252498
  ki: 0.137883
  fault_knowledge: measured   # none | measured | estimated | declared (the scenario's faults, an oracle): guamtune controllers mpc
  solver: daqp
