# A short scenario (45 s) for quick work: hover, then accelerate to 60 ft/s on a gentle right turn while
# climbing slowly. Hover and the first part of the transition, with lateral and vertical motion.
name: hover_to_60
description: Hover, accelerate to 60 ft/s on a 1500 ft radius turn climbing at 2 ft/s, 45 s.

vehicle:
  aero: auto               # polynomial (NASA database) when found, else the built-in buildup model
  propulsor_model: ideal   # ideal | first_order | second_order
  # slow_rotor_blending: false   # true: the polynomial model's optional extension for lift rotors below
  #                               # 550 RPM under 49 kt (NASA's model has no answer there; see README)

# A trimmed hover here; u_fps, w_fps and turn_rate_deg_s default to the reference's at t = 0.
initial:
  altitude_ft: 200.0
  position_ne_ft: [0.0, 0.0]
  heading_deg: 0.0

trajectory:
  type: hover_to_cruise
  hover_s: 5.0
  cruise_speed_ft_s: 60.0
  accelerate_s: 30.0         # peak 3 ft/s^2 (smoothstep)
  cruise_s: 10.0
  climb_rate_ft_s: 2.0       # up, from the start of the acceleration
  radius_ft: 1500.0          # bank 4.3 deg at 60 ft/s; null flies straight
  turn: right
  blend_s: 5.0

faults: []

wind:
  steady_ned_ft_s: [0.0, 0.0, 0.0]   # the air's velocity, NED

# duration_s defaults to the trajectory's (45 s)
dt_s: 0.005                # plant step, GUAM's

abort:                     # the run stops as failed beyond any of these
  max_abs_roll_deg: 60.0
  max_abs_pitch_deg: 60.0
  max_body_rate_deg_s: 120.0
  max_path_deviation_ft: 300.0
  min_altitude_ft: 20.0
  # outside_model_domain: stop   # stop (GUAM's choice) | record: fly on outside the aero model's domain
