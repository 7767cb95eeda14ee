# The RSLQR tuned by the same tool as the MPC: member s0-g020-i033 of the search of configs/bounds/rslqr.yaml
# (NSGA-II over its Bryson weights and outer-loop gains kx, kp, ki; seed 1, 40 x 25, 25 generations run,
# 1000 evaluations; run from the start on session 5's RSLQR, commits 70726b6 (generation 0) and cd32989 (the
# rest; the RSLQR's commands bit for bit the same on both), --jobs 1 then 2, on this project's 2-core machine;
# history.csv, flights.csv and summary.json in results/rslqr).  Chosen by the rule: the front's member with the
# smallest worst of its two tracking objectives (all_regime and all_regime_n7_50, measured knowledge), every
# constraint met.  Flown: all_regime 0.156 ft, all_regime_n7_50 0.164 ft, against the untuned RSLQR's
# 1.084 and 1.091 ft.
name: rslqr_tuned
description: RSLQR tuned by NSGA-II on the all-regime pair (eval_id s0-g020-i033 of
  rslqr.yaml).
origin:
  search_dir: results/rslqr
  bounds: configs/bounds/rslqr.yaml
  seed: 1
  size: 40 x 25 (25 generations run, 1000 evaluations)
  commit: cd32989
  eval_id: s0-g020-i033
  search: 0
  generation: 20
  objectives:
    tracking: 0.002844204891904684
    tracking_n7: 0.002976119597035882
    effort: 1.000068561044765
    comfort: 0.7627935250879166
    coupling: 0.0015326772307102609
rslqr:
  sample_time_s: 0.05
  wi_vx: 36.64481422698705
  wi_vz: 3.3443285364530877
  wi_vy: 2.8097503753090876
  wi_psi_dot: 27.288338034642088
  w_u: 2.0484685953618462
  w_w: 0.28193647374921366
  w_q: 0.20177760537149564
  w_theta: 5.9664834835684255
  w_v: 8.450029056259268
  w_p: 0.8058215926528514
  w_r: 3.5771257199100215
  w_phi: 0.7728278402979047
  r_lift: 1.0
  r_pusher: 8.995804277664202
  r_surfaces: 0.15108047446492978
  kx: 0.7234221412932034
  kp: 0.279230849493944
  ki: 0.000888675596730296
  fault_knowledge: measured
