# A small search for quick work: three parameters, two objectives, the 45 s hover_to_60 scenario only.
# 16 x 10 = 160 evaluations: a few minutes with --jobs 2 (well under 10 at 5 s per evaluation).
#
#   guamtune optimize --bounds configs/bounds/quick.yaml --out results/quick --jobs 2
#
# Objectives are metric / reference: the references are the paper-default MPC's values on this scenario.
# Every run that diverges or fails is infeasible (the built-in constraint no_divergence); the search goes on.
name: quick
description: Outer-loop gain and velocity weights on hover_to_60; tracking against comfort.

scenarios:
  - ../scenarios/hover_to_60.yaml

variables:
  kx:  {lower: 0.02, upper: 1.0}                # position error -> velocity command (1/s); paper 0.1
  w_u: {lower: 1.0,  upper: 100.0, scale: log}  # forward-velocity weight; paper 10
  w_w: {lower: 0.5,  upper: 100.0, scale: log}  # vertical-velocity weight; paper 5

fixed: {}                       # every other MPC parameter keeps the paper's default

objectives:
  - name: tracking
    metric: max_path_deviation_ft
    scenario: hover_to_60
    reference: 10.9
  - name: comfort
    metric: rms_jerk_g_s
    scenario: hover_to_60
    reference: 0.0103

constraints:
  - name: attitude_limits
    metric: attitude_violation_time_s
    max: 0.0
  - name: command_limits
    metric: command_limit_violation_time_s
    max: 0.0

population: 16
generations: 10
seed: 1
