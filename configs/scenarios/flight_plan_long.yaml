# A 27.6 min (1655 s) point-to-point flight plan in GUAM's own format, nominal vehicle, up to 3000 ft:
#   hover at 100 ft -> climb-out -> transition to 180 ft/s climbing at 7.4 ft/s (the lift rotors stop at 160 ft/s)
#   -> wing-borne cruise at 176-186 ft/s with cruise climbs (7.4 ft/s) and descents (11.5 ft/s), coordinated
#   turns at 15 deg bank (two level, one climbing, one descending) -> deceleration descending at 7.4 ft/s (the
#   lift rotors restart) -> hover at 100 ft.
# The plan is flight_plan_long.json, in the keys of GUAM's RefInput.Bezier: 'waypoints' {x, y, z} (north, east,
# down ft), each one [position, velocity, acceleration] row per waypoint, and 'time_wpts' {x, y, z} (s):
# x and y every 10 s and at every change, z only where the climb rate changes. Each segment is the quintic
# matching both rows, as GUAM builds it. Climbs at 7.4 ft/s and descents at 11.5 (written when the scenario check
# allowed 7.5 up and 11.67 down; it now allows 13 ft/s both ways, the LPV grid's range).
# Its phases (from the plan's design; the heading follows the velocity, starting north):
#       0.0 -    15.0 s  hover at 100 ft
#      15.0 -    55.0 s  climb-out: 0 -> 60 ft/s, climbing 7.4 ft/s
#      55.0 -   115.0 s  transition: 60 -> 180 ft/s climbing 7.4 ft/s; the lift rotors stop
#     115.0 -   204.0 s  climb at 180 ft/s
#     204.0 -   214.0 s  level off at 1499 ft
#     214.0 -   334.0 s  wing-borne cruise at 180 ft/s
#     334.0 -   340.0 s  enter the turn
#     340.0 -   367.0 s  right turn, 15 deg bank
#     367.0 -   373.0 s  roll out
#     373.0 -   433.0 s  cruise
#     433.0 -   636.0 s  cruise climb to 3000 ft at 7.4 ft/s
#     636.0 -   642.0 s  level off at 3001 ft
#     642.0 -   657.0 s  accelerate to 186 ft/s
#     657.0 -   757.0 s  cruise at 186 ft/s, 3000 ft
#     757.0 -   763.0 s  enter the turn
#     763.0 -   813.0 s  left turn, 15 deg bank
#     813.0 -   819.0 s  roll out
#     819.0 -   939.0 s  cruise at 186 ft/s
#     939.0 -  1026.0 s  descent to 2000 ft at 11.5 ft/s
#    1026.0 -  1032.0 s  level off at 2000 ft
#    1032.0 -  1047.0 s  slow to 176 ft/s
#    1047.0 -  1053.0 s  enter the turn
#    1053.0 -  1093.0 s  climbing right turn, 15 deg bank, 7.4 ft/s up
#    1093.0 -  1099.0 s  roll out, level off at 2341 ft
#    1099.0 -  1189.0 s  cruise at 176 ft/s
#    1189.0 -  1199.0 s  accelerate to 182 ft/s
#    1199.0 -  1205.0 s  enter the turn
#    1205.0 -  1245.0 s  descending left turn, 15 deg bank, 11.5 ft/s down
#    1245.0 -  1251.0 s  roll out, level off at 1812 ft
#    1251.0 -  1371.0 s  cruise at 182 ft/s
#    1371.0 -  1449.0 s  descent at 11.5 ft/s
#    1449.0 -  1455.0 s  level off at 915 ft
#    1455.0 -  1515.0 s  cruise at 182 ft/s
#    1515.0 -  1595.0 s  decelerate 182 -> 60 ft/s descending 7.4 ft/s: the lift rotors restart
#    1595.0 -  1635.0 s  decelerate to hover, level off
#    1635.0 -  1655.0 s  hover at 101 ft
name: flight_plan_long
description: A 27.6 min flight plan (GUAM waypoint format) - hover, transition, cruise at 176-186 ft/s with climbs, descents and turns, hover.

vehicle:
  aero: auto               # polynomial (NASA database) when found, else the built-in buildup model
  propulsor_model: ideal   # ideal | first_order | second_order (GUAM's 4*pi rad/s, zeta 0.7)

initial:                   # a trimmed hover where the plan starts (100 ft); the rest defaults to the plan's
  heading_deg: 0.0

trajectory:
  type: waypoints
  file: flight_plan_long.json   # relative to this file; .yaml, .yml or .json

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
