# A climbing turn entered in wing-borne flight, about 1.5 minutes (92 s), nominal vehicle:
#   straight and level at 168 ft/s (above the 160 ft/s rotor stop: the lift rotors are stopped, the start is a
#   wing-borne trim) -> a right turn of 3300 ft radius (bank 14.9 deg at 168 ft/s) climbing at 7.4 ft/s for
#   60 s (175 deg of turn; 488 ft up with the blends) -> roll out and level off -> straight and level.
# The designed type 'cruise_climbing_turn' (speed, turn and climb change by smoothstep ramps over blend_s).
# Climb 7.4 ft/s (written when the check allowed 7.5 ft/s; it now allows 13 ft/s, the LPV grid's range).
# Units are in the key names (ft, s, deg); NED positions, altitude positive up.
name: cruise_climb_turn
description: A climbing right turn (3300 ft radius, 7.4 ft/s up) entered in wing-borne flight at 168 ft/s.

vehicle:
  aero: auto               # polynomial (NASA database) when found, else the built-in buildup model
  propulsor_model: ideal   # ideal | first_order | second_order (GUAM's 4*pi rad/s, zeta 0.7)

initial:                   # a wing-borne trim at 168 ft/s, level, here; u_fps etc. default to the reference's
  altitude_ft: 1000.0
  position_ne_ft: [0.0, 0.0]
  heading_deg: 0.0

trajectory:
  type: cruise_climbing_turn
  speed_ft_s: 168.0          # constant, horizontal
  radius_ft: 3300.0          # bank 14.9 deg at 168 ft/s
  turn: right
  climb_rate_ft_s: 7.4       # up, during the turn
  straight_s: 10.0           # straight and level before the turn
  turn_s: 60.0               # in the steady climbing turn
  blend_s: 6.0               # turn entry and exit (smoothstep)
  final_s: 10.0              # straight and level after it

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
