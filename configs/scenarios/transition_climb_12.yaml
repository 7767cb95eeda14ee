# A climbing transition through the rotor stop at 12 ft/s, 75 s, nominal vehicle, from 500 ft:
#   level at 120 ft/s -> into a 12 ft/s climb (5-10 s) -> accelerate 120 -> 180 ft/s in 40 s climbing (peak
#   2.25 ft/s^2; the lift rotors stop at 160 ft/s, at about 37 s) -> 10 s climbing at 180 ft/s -> level off
#   (60-65 s) -> level, 660 ft higher.
# NASA's long flights climb at up to 13 ft/s; the LPV grid covers 13 ft/s up and down, and the vehicle trims a
# 12 ft/s climb at every speed of this plan (the slowest wing-borne trims, at 155-160 ft/s, pitch about 14 deg).
# transition_climb.yaml is the same plan at 7.4 ft/s.
# A GUAM waypoint plan (type 'waypoints') with its own times per axis, as GUAM's time_wpts: north changes at
# 10 and 50 s, down at 5, 10, 60 and 65 s. One [position, velocity, acceleration] row per time.
# Units are in the key names (ft, s, deg); NED positions (down positive: -500 ft is 500 ft up).
name: transition_climb_12
description: Accelerate from 120 to 180 ft/s climbing at 12 ft/s, through the lift rotors' stop, 75 s.

vehicle:
  aero: auto               # polynomial (NASA database) when found, else the built-in buildup model
  propulsor_model: ideal   # ideal | first_order | second_order (GUAM's 4*pi rad/s, zeta 0.7)

initial:                   # a level trim at 120 ft/s where the plan starts
  heading_deg: 0.0

trajectory:
  type: waypoints
  time_s:
    north: [0.0, 10.0, 50.0, 75.0]
    east: [0.0, 75.0]
    down: [0.0, 5.0, 10.0, 60.0, 65.0, 75.0]
  north_ft: [[0.0, 120.0, 0.0], [1200.0, 120.0, 0.0], [7200.0, 180.0, 0.0], [11700.0, 180.0, 0.0]]
  east_ft: [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
  down_ft:                 # climbing is negative down
    - [-500.0, 0.0, 0.0]
    - [-500.0, 0.0, 0.0]     # into the climb
    - [-530.0, -12.0, 0.0]   # climbing 12 ft/s
    - [-1130.0, -12.0, 0.0]  # level off
    - [-1160.0, 0.0, 0.0]
    - [-1160.0, 0.0, 0.0]

faults: []

wind:
  steady_ned_ft_s: [0.0, 0.0, 0.0]   # the air's velocity, NED

# duration_s defaults to the trajectory's
dt_s: 0.005                # plant step, GUAM's

abort:                     # the run stops as failed beyond any of these
  max_abs_roll_deg: 60.0
  max_abs_pitch_deg: 60.0
  max_body_rate_deg_s: 120.0
  max_path_deviation_ft: 500.0
  min_altitude_ft: 20.0
