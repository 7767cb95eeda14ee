# The paper's adaptive MPC, with the defaults of its Table "Example of MPC tuning parameters".
#
# How the paper's named gains enter the cost V(k) (guamtune/control/mpc.py):
#   output tracking   sum_i sum_j  w_j  * ((y_j - r_j) / s_j)^2   over the prediction horizon, y = [u, w, q, theta, v, p, r, phi]
#                     with w = [w_u, w_w, w_q, w_theta, w_v, w_p, w_r, w_phi] and s the paper's output scale factors
#                     (u 200 ft/s, w 20 ft/s, q 30 deg/s, theta 90 deg, v 20 ft/s, p 100 deg/s, r 30 deg/s, phi 90 deg);
#   input magnitude   k_r  on ((u - u_trim) / s)^2 of the propulsors N1..N9, k_a on the four surfaces
#                     (s: rotors 1600 RPM, pusher 2000 RPM, surfaces 60 deg, the spans of the paper's ranges);
#   input rate        k_rr on (du / s)^2 of the propulsors, k_ra on the surfaces, over the control horizon;
#   outer loop        kx: position error -> velocity command (1/s); kp: heading error -> heading-rate command (1/s).
name: mpc
description: Adaptive LPV MPC, paper defaults (Ts 0.05 s, Hp 50, Hc 10).
mpc:
  sample_time_s: 0.05
  hp: 50
  hc: 10
  w_u: 10.0
  w_w: 5.0
  w_q: 0.1
  w_theta: 5.0
  w_v: 1.0
  w_p: 10.0
  w_r: 50.0
  w_phi: 0.001
  k_a: 0.5        # control surfaces: magnitude
  k_ra: 10.0      # control surfaces: rate
  k_r: 0.5        # propellers: magnitude
  k_rr: 1.0       # propellers: rate
  kx: 0.1
  kp: 0.1
  fault_knowledge: measured   # none | measured | estimated | declared (the scenario's faults, an oracle): guamtune controllers mpc
  solver: daqp    # daqp (dense active set, faster here) or osqp (set up once, updated in place)
