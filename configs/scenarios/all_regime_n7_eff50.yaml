# The all-regime flight of all_regime.yaml with a fault no sensor shows: rotor N7 turns at its commanded speed but
# makes 50% of its forces and moments (a damaged blade), from t = 0. About 250 s:
#   hover -> constant-radius helical ascent through the hover speeds and the transition -> level-off and
#   turn exit -> acceleration to 100 ft/s and a short straight cruise -> constant-radius helical descent
#   decelerating back to hover -> hover.
# Units are in the key names (ft, s, deg); NED positions, altitude positive up.
name: all_regime_n7_eff50
description: The all-regime flight with rotor N7 (front right outer) making 50% of its forces and moments from the start.

vehicle:
  aero: auto               # polynomial (NASA database) when found, else the built-in buildup model
  # guam_data: ../../../shared/guam   # database directory, relative to this file (or set GUAMTUNE_GUAM_DATA)
  propulsor_model: ideal   # ideal | first_order | second_order (GUAM's 4*pi rad/s, zeta 0.7)
  # The polynomial model's optional extension for lift rotors below 550 RPM under 49 kt (see README): NASA's
  # model sees N7 at sqrt(0.5) x its speed, under 550 RPM when the controller slows N7 (below ~780 RPM).
  slow_rotor_blending: true

initial:                   # trimmed hover here; u_fps, w_fps, turn_rate_deg_s default to the reference's
  altitude_ft: 200.0
  position_ne_ft: [0.0, 0.0]
  heading_deg: 0.0         # the helix starts on this heading

trajectory:
  type: all_regime
  radius_ft: 1200.0            # both helices; bank 9 deg at 80 ft/s, 15 deg at 100 ft/s
  turn: right
  hover_start_s: 10.0          # stationary hover
  low_speed_ft_s: 30.0         # helical ascent, hover speeds: 0 -> 30 ft/s in ascent_low_s
  ascent_low_s: 30.0
  transition_speed_ft_s: 80.0  # helical ascent through the transition: 30 -> 80 ft/s
  ascent_transition_s: 30.0
  climb_rate_ft_s: 6.3         # up (GUAM's trim grid goes to 7.5 ft/s up)
  blend_s: 6.0                 # turn entry/exit and climb-rate changes (smoothstep)
  cruise_speed_ft_s: 100.0
  accelerate_s: 10.0           # straight, 80 -> 100 ft/s
  cruise_s: 60.0               # straight and level
  descent_rate_ft_s: 4.5       # helical descent (GUAM's grid goes to 11.67 ft/s down); 378 ft, as climbed
  descent_s: 90.0              # 100 ft/s -> hover along the descending helix
  hover_end_s: 14.0

faults:
  # Rotor N7 (paper numbering: front row right outer, GUAM engine 4) makes half its forces and moments at the
  # speed it is commanded: its speed sensor reads the command, so only the motion shows the fault (fault
  # knowledge `estimated`; `measured` sees nothing, `declared` is told the factor).
  - effector: N7
    kind: effectiveness        # scale | prescale (factor) | stuck (value_rpm / value_deg) | bias (offset_*)
    factor: 0.5                #   | limits (lower_*, upper_*, rate_limit_*) | effectiveness (factor); see Fault
    start_time_s: 0.0
    # stop_time_s: 70.0        # the failure ends here (default: never)

wind:
  steady_ned_ft_s: [0.0, 0.0, 0.0]   # the air's velocity, NED
  # turbulence: {model: dryden, intensity: light, seed: 1}   # light | moderate | severe (MIL-F-8785C)

# duration_s defaults to the trajectory's (250 s)
dt_s: 0.005                    # plant step, GUAM's

abort:                         # the run stops as failed beyond any of these
  max_abs_roll_deg: 60.0       # (the 30 deg constraint is scored by the metrics, not aborted on)
  max_abs_pitch_deg: 60.0
  max_body_rate_deg_s: 120.0
  max_path_deviation_ft: 500.0
  min_altitude_ft: 20.0
  # outside_model_domain: stop   # stop (GUAM's choice) | record: fly on outside the aero model's domain
