# The paper's tuning problem ("Tuning of MPC Parameters"): NSGA-II over the MPC's output weights, input and
# rate weights and outer-loop gains, around the defaults of its Table "Example of MPC tuning parameters",
# trading tracking (nominal and with rotor N7 at 50 %) against effort, comfort and cross-axis coupling.
#
#   guamtune optimize --bounds configs/bounds/mpc_paper.yaml --out results/mpc_paper --jobs 2
#
# Objectives are metric / reference (so ~1 at the reference); the hypervolume is taken against
# hypervolume_reference x each reference.  The tracking references are the paper's RSLQR (55 ft); effort is
# the paper-default MPC's, measured (see there); comfort and coupling are order-of-magnitude values of it.
# Every run that diverges or fails is infeasible (the built-in constraint no_divergence); the search goes on.
name: mpc_paper
description: Paper's MPC variables around its defaults; tracking nominal and N7 50 %, effort, comfort, coupling.

scenarios:                      # relative to this file; objectives and constraints use the scenarios' names
  - ../scenarios/all_regime.yaml
  - ../scenarios/all_regime_n7_50.yaml

# Weights on a log scale (a decade or so either side of the paper's value), outer-loop gains linear (1/s).
# The normalisation scale factors are not searched: a weight w on (y / s)^2 is the weight w / s^2 on y^2, so
# searching both would be redundant; any other parameter the MPC takes may be added here by name.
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
  # hp:    {lower: 30, upper: 80, integer: true}        # horizons may be searched too (then drop them below)

fixed:                          # passed to every candidate as they are
  sample_time_s: 0.05
  hp: 50
  hc: 10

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
    reference: 0.41             # the paper-default MPC here, polynomial model: 0.4096 (`guamtune evaluate mpc
                                # --scenario configs/scenarios/all_regime.yaml`); the tuned MPC and the RSLQR are close
  - name: comfort
    metric: rms_jerk_g_s        # rate of change of the felt acceleration
    scenario: all_regime
    reference: 0.01            # g/s; the paper-default MPC and the RSLQR give 0.006-0.014 here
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

initial:                        # flown in the first generation (the rest is random): the paper's defaults
  - {w_u: 10.0, w_w: 5.0, w_q: 0.1, w_theta: 5.0, w_v: 1.0, w_p: 10.0, w_r: 50.0, w_phi: 0.001,
     k_a: 0.5, k_ra: 10.0, k_r: 0.5, k_rr: 1.0, kx: 0.1, kp: 0.1}

population: 40
generations: 25
seed: 1
hypervolume_reference: 2.0
