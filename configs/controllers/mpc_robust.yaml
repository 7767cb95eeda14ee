# The adaptive MPC tuned by NSGA-II for robustness: the knee of the Pareto front of the search of
# configs/bounds/mpc_robust.yaml (seed 1, population 16 x 6 generations, run to the end on commit e65099b with
# --jobs 2 on this project's 2-core machine, shared with other work: 96 evaluations, 28 failed, 1,166 flights flown and
# 370 skipped by racing, 4,094 s; history.csv, flights.csv, summary.json and validate/ in results/mpc_robust).
# Every candidate flew 16 train flights over the whole envelope (all_regime nominal, and seeded variations of
# all_regime, hover_to_60, accel_200, transition_climb and cruise_climb_turn with rotor and surface faults, steady
# wind, light Dryden turbulence, both vehicle models and initial altitudes of 150-2,000 ft); its objectives are the
# worst and the 90% quantile of the max path deviation, the mean effort and the mean RMS jerk; every train flight
# completes with no attitude or command-limit violation.  Started from mpc_tuned.yaml and two other tunes.
#
# Train (16 flights): worst 46.7 ft, 90% quantile 41.6 ft.  Validate (16 flights the search never flew, drawn from
# the same ranges): every flight completed, no violation, worst 115.3 ft (cruise_climb_turn, buildup model, N5 at
# 65%, 7 ft/s wind, turbulence), 90% quantile 41.0 ft; on the same flights mpc_tuned.yaml fails one (501.6 ft) with
# a 90% quantile of 48.7 ft, and the untuned RSLQR completes all with a worst of 24.1 ft and a 90% quantile of 15.6 ft
# (guamtune validate results/mpc_robust --controller rslqr --controller mpc_tuned).
name: mpc_robust
description: Adaptive LPV MPC tuned by NSGA-II over 16 faulted, windy flights of the whole envelope (knee, eval_id s0-g005-i002 of mpc_robust.yaml).
origin:
  search_dir: results/mpc_robust
  bounds: configs/bounds/mpc_robust.yaml
  seed: 1
  size: 16 x 6 (run to the end, 96 evaluations)
  commit: e65099b
  eval_id: s0-g005-i002
  search: 0
  generation: 5
  objectives:
    tracking: 0.8495336841701107
    tracking_q90: 0.7566712379373461
    effort: 0.9825548172917886
    comfort: 1.3504605935878045
mpc:
  sample_time_s: 0.05
  hp: 50
  hc: 10
  w_u: 89.7962926258103
  w_w: 5.078148989805345
  w_q: 0.05948700823697074
  w_theta: 8.78458287370226
  w_v: 3.4388710781887335
  w_p: 8.188688279848359
  w_r: 141.8278963998506
  w_phi: 0.1803020941948723
  k_a: 2.0571371848650863
  k_ra: 9.375618413502048
  k_r: 2.0423435657469753
  k_rr: 0.26819915974081127
  w_u_wing_borne: 87.8355610620777
  w_w_wing_borne: 0.8961767490509049
  w_theta_wing_borne: 1858.524369475046
  k_flap_wing_borne: 1.5513355115419227
  kx: 0.998833485231437
  kp: 0.32971325563093956
  ki: 0.13338636613392665
  fault_knowledge: measured
