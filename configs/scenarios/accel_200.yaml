# Straight and level acceleration from 100 to 200 ft/s and back, 140 s, nominal vehicle, at 500 ft:
#   100 ft/s (lift rotors turning) -> 200 ft/s in 50 s (peak 3 ft/s^2; the lift rotors stop at 160 ft/s) ->
#   20 s at 200 ft/s -> back to 100 ft/s in 50 s (the lift rotors restart) -> 10 s at 100 ft/s.
# A GUAM waypoint plan (type 'waypoints'): times shared by the axes, one [position, velocity, acceleration] row
# per time and axis; each segment is the quintic matching both rows. A speed change between rows at rest
# acceleration whose distance is the mean of the two speeds times the duration is a smoothstep in speed.
# Units are in the key names (ft, s, deg); NED positions (down positive: -500 ft is 500 ft up).
name: accel_200
description: Straight and level from 100 to 200 ft/s and back (the lift rotors stop and restart), 140 s.

vehicle:
  aero: auto               # polynomial (NASA database) when found, else the built-in buildup model
  propulsor_model: ideal   # ideal | first_order | second_order (GUAM's 4*pi rad/s, zeta 0.7)

initial:                   # a trim at 100 ft/s where the plan starts; u_fps etc. default to the plan's
  heading_deg: 0.0

trajectory:
  type: waypoints
  time_s: [0.0, 10.0, 60.0, 80.0, 130.0, 140.0]
  north_ft:                # [position ft, velocity ft/s, acceleration ft/s^2]
    - [0.0, 100.0, 0.0]
    - [1000.0, 100.0, 0.0]       # accelerate
    - [8500.0, 200.0, 0.0]       # 200 ft/s
    - [12500.0, 200.0, 0.0]      # decelerate
    - [20000.0, 100.0, 0.0]      # 100 ft/s
    - [21000.0, 100.0, 0.0]
  east_ft: [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
  down_ft:
    [[-500.0, 0.0, 0.0], [-500.0, 0.0, 0.0], [-500.0, 0.0, 0.0], [-500.0, 0.0, 0.0], [-500.0, 0.0, 0.0],
     [-500.0, 0.0, 0.0]]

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
