# A descending transition through the rotor restart, 75 s, nominal vehicle, from 1000 ft:
#   level at 180 ft/s (wing-borne: the lift rotors are stopped) -> into a 10 ft/s descent (5-10 s) -> decelerate
#   180 -> 120 ft/s in 40 s descending (peak 2.25 ft/s^2; the lift rotors restart below 160 ft/s) -> 10 s
#   descending at 120 ft/s -> level off (60-65 s) -> level.
# A GUAM waypoint plan (type 'waypoints') with its own times per axis, as GUAM's time_wpts: north changes at
# 10 and 50 s, down at 5, 10, 60 and 65 s. One [position, velocity, acceleration] row per time.
# Units are in the key names (ft, s, deg); NED positions (down positive: -1000 ft is 1000 ft up).
name: transition_descent
description: Decelerate from 180 to 120 ft/s descending at 10 ft/s, through the lift rotors' restart, 75 s.

vehicle:
  aero: auto               # polynomial (NASA database) when found, else the built-in buildup model
  propulsor_model: ideal   # ideal | first_order | second_order (GUAM's 4*pi rad/s, zeta 0.7)

initial:                   # a level wing-borne trim at 180 ft/s where the plan starts
  heading_deg: 0.0

trajectory:
  type: waypoints
  time_s:
    north: [0.0, 10.0, 50.0, 75.0]
    east: [0.0, 75.0]
    down: [0.0, 5.0, 10.0, 60.0, 65.0, 75.0]
  north_ft: [[0.0, 180.0, 0.0], [1800.0, 180.0, 0.0], [7800.0, 120.0, 0.0], [10800.0, 120.0, 0.0]]
  east_ft: [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
  down_ft:                 # descending is positive down
    - [-1000.0, 0.0, 0.0]
    - [-1000.0, 0.0, 0.0]    # into the descent
    - [-975.0, 10.0, 0.0]    # descending 10 ft/s
    - [-475.0, 10.0, 0.0]    # level off
    - [-450.0, 0.0, 0.0]
    - [-450.0, 0.0, 0.0]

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
