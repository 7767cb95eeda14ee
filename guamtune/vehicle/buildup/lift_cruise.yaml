# The buildup (first-principles) aero-propulsive model of NASA's GUAM Lift+Cruise: its parameters.
#
# Three kinds of numbers, kept apart:
#   vehicle:      configuration facts, each from NASA GUAM v1.1 Lift+Cruise model parameters
#                 (SACD public Lift+Cruise reference configuration, NASA Open Source Agreement 1.3, LAR-20229-1),
#                 as GUAM states them. Units in the key names; body axes x forward, y right, z down, GUAM's
#                 reference frame (the CG is not at its origin).
#   assumptions:  physical coefficients the configuration does not give, each with the reason for its value.
#   calibrated:   six scalars fitted against trims of NASA's polynomial model (see that section).
# Nothing here comes from NASA's response-surface coefficients or trim tables.
format: guamtune-buildup/1

vehicle:
  mass_slug: 181.789249                      # GUAM: mass
  inertia_slugft2:                           # GUAM: inertia about the CG (products of inertia zero)
    - [13051.74318, 0.0, 0.0]
    - [0.0, 16660.75897, 0.0]
    - [0.0, 0.0, 24735.13582]
  cg_ft: [-13.84195923797375, -1.44320024e-07, -4.603304281304035]   # GUAM: cg_body
  wing_area_ft2: 186.0                       # GUAM: reference area
  mean_chord_ft: 3.18                        # GUAM: reference chord
  span_ft: 47.5                              # GUAM: reference span
  g_ft_s2: 32.17404855643044                 # GUAM: 9.80665 m/s^2
  # GUAM engine order: n1-n4 front row left to right, n5-n8 rear row left to right, n9 the pusher.
  # Spin +1/-1 is GUAM's label (its note: CW = +1 viewed from below, pusher viewed from the rear); which way each
  # propulsor turns in this model is set by assumptions.*.rotation_sense. Orientation is GUAM's (roll, pitch, yaw)
  # of the hub frame; pitch -90 deg points the lift rotors' thrust up, yaw +-8 deg cants the inner rotors.
  propulsors:
    - {name: n1, location_ft: [-5.07, -18.75, -6.73], diameter_ft: 10.0, spin: -1, inertia_slugft2: 13.486, orientation_roll_pitch_yaw_deg: [0, -90, 0]}
    - {name: n2, location_ft: [-4.63, -8.45, -7.04], diameter_ft: 10.0, spin: 1, inertia_slugft2: 13.486, orientation_roll_pitch_yaw_deg: [0, -90, 8]}
    - {name: n3, location_ft: [-4.63, 8.45, -7.04], diameter_ft: 10.0, spin: -1, inertia_slugft2: 13.486, orientation_roll_pitch_yaw_deg: [0, -90, -8]}
    - {name: n4, location_ft: [-5.07, 18.75, -6.73], diameter_ft: 10.0, spin: 1, inertia_slugft2: 13.486, orientation_roll_pitch_yaw_deg: [0, -90, 0]}
    - {name: n5, location_ft: [-19.2, -18.75, -9.01], diameter_ft: 10.0, spin: 1, inertia_slugft2: 13.486, orientation_roll_pitch_yaw_deg: [0, -90, 0]}
    - {name: n6, location_ft: [-18.76, -8.45, -9.3], diameter_ft: 10.0, spin: -1, inertia_slugft2: 13.486, orientation_roll_pitch_yaw_deg: [0, -90, 8]}
    - {name: n7, location_ft: [-18.76, 8.45, -9.3], diameter_ft: 10.0, spin: 1, inertia_slugft2: 13.486, orientation_roll_pitch_yaw_deg: [0, -90, -8]}
    - {name: n8, location_ft: [-19.2, 18.75, -9.01], diameter_ft: 10.0, spin: -1, inertia_slugft2: 13.486, orientation_roll_pitch_yaw_deg: [0, -90, 0]}
    - {name: n9, location_ft: [-31.94, 0.0, -7.79], diameter_ft: 9.0, spin: 1, inertia_slugft2: 17.486, orientation_roll_pitch_yaw_deg: [0, 0, 0]}
  actuators:                                 # GUAM: actuator dynamics and limits
    surfaces: {natural_frequency_rad_s: 20.0, damping: 0.7, rate_limit_rad_s: 100.0, position_limit_deg: [-30, 30]}
    propulsors: {natural_frequency_rad_s: 12.566370614359172, damping: 0.7, rate_limit_rad_s_per_s: 100.0,
                 rotor_speed_limit_rpm: [0, 1600], pusher_speed_limit_rpm: [0, 2000]}

assumptions:
  # Physical coefficients the configuration does not give. Where GUAM gives no geometry (wing position, tails,
  # fuselage) it is sized from the usual design ratios, stated with each value.
  lift_rotor:
    solidity: 0.15                 # 4 blades of about 0.6 ft chord on a 5 ft radius: typical of eVTOL lift rotors
    blade_lift_slope_per_rad: 5.73 # 0.91 x 2 pi: the usual rotor-section value (Leishman)
    twist_deg: -12.0               # moderate linear twist of a fixed-pitch lift rotor
    profile_drag: 0.011            # mean section drag at rotor Reynolds numbers; with kappa below, a hover figure of
                                   # merit of 0.78 at the hover thrust
    induced_power_factor: 1.15     # kappa of modified momentum theory (non-uniform inflow, tip loss)
    max_blade_loading: 0.20        # C_T/sigma where the blades stall in hover: thrust saturates smoothly beyond it
    loading_advance_ratio: 0.35    # ... and that limit halves at mu = 0.35: the retreating blade stalls (McHugh's
                                   # thrust boundary, much steeper for a rotor without cyclic pitch)
    fade_advance_ratio: 1.0        # edgewise (mu^2) terms of blade-element theory fade out beyond mu ~ 1, where
                                   # reverse flow covers the disc
    rotation_sense: -1             # rotation vector = -spin * thrust axis: the sense GUAM's aero data imply (a rotor
                                   # of spin +1 yaws the airframe nose left as it speeds up, and the +-8 deg cant of
                                   # the inner rotors then adds to their torque), opposite to GUAM's note and to the
                                   # rotor angular momentum GUAM's 6-DOF uses
    hub_drag_area_ft2: 0.35        # nacelle, hub, blades and a share of the booms, per rotor
    wake_advance_ratio: 0.15       # the wake-interference moment (calibrated below) halves at mu = 0.15: by then the
                                   # wake skews back (skew angle atan(mu / lambda), hover lambda ~ 0.09) and clears
                                   # the airframe, as in the usual interference models; it is gone by mu ~ 0.3
  pusher:
    solidity: 0.12                 # 5 narrow blades on a 4.5 ft radius
    blade_lift_slope_per_rad: 5.73
    twist_deg: -30.0               # a cruise propeller's large twist
    profile_drag: 0.012
    induced_power_factor: 1.15
    max_blade_loading: 0.20        # the high-pitch propeller stalls at low advance ratio
    loading_advance_ratio: 0.5     # (in near-axial flow mu stays small)
    fade_advance_ratio: 1.0
    rotation_sense: 1              # rotation vector = +spin * axis: GUAM's pusher torque rolls the airframe left
    hub_drag_area_ft2: 0.1         # spinner
  wing:                            # two panels at +-span/4 (strip theory: roll damping -CL_alpha/8)
    aero_center_ft: [-13.0, 0.0, -7.0]  # quarter chord between the rotor rows at boom height, 0.26 chord ahead of
                                        # the CG: a cruise static margin of about 7% of the chord
    airfoil_lift_slope_per_rad: 5.65    # 0.9 x 2 pi: thick airfoils at Reynolds numbers of millions
    cl_max: 1.6                    # cambered section at Reynolds numbers of millions (cl_max about 1.7), no slats;
                                   # stall near 19 deg from zero lift
    stall_width_deg: 2.0           # width of the blend from the lift slope to the flat plate
    profile_drag: 0.008
    oswald: 0.85
    normal_force_90: 1.33          # flat-plate normal force at 90 deg, Viterna-Corrigan 1.11 + 0.018 AR
    pitching_moment: -0.05         # cm about the quarter chord of a cambered section
    dynamic_pressure_ratio: 1.0
    control:                       # flaperons (flap and aileron commands ganged onto left/right_aileron);
                                   # positive = trailing edge down, as GUAM's (its flap of -25 deg in hover is up)
      chord_fraction: 0.25
      span_fraction: 0.6           # outboard 60% of each half wing
      viscous_factor: 0.8          # plain flaps reach about 80% of thin-airfoil effectiveness
  horizontal_tail:                 # GUAM gives no tail geometry: sized to a tail volume coefficient of 0.72
    aero_center_ft: [-29.5, 0.0, -8.0]  # ahead of the pusher, at the tail boom; 16.5 ft behind the wing
    area_ft2: 26.0
    span_ft: 10.2
    incidence_deg: -0.5            # symmetric section, set so that the elevator trims near zero at 200 ft/s
    airfoil_lift_slope_per_rad: 5.65
    cl_max: 1.2
    stall_width_deg: 2.0
    profile_drag: 0.009
    oswald: 0.8
    normal_force_90: 1.2
    pitching_moment: 0.0
    dynamic_pressure_ratio: 0.9    # in the wake of the wing and fuselage
    downwash: true                 # sees the wing's downwash 2 CL / (pi AR)
    control: {chord_fraction: 0.3, span_fraction: 1.0, viscous_factor: 0.8}   # elevators, + trailing edge down
  vertical_tail:                   # sized to a tail volume coefficient of 0.037
    aero_center_ft: [-29.5, 0.0, -10.5] # above the tail boom
    area_ft2: 20.0
    height_ft: 5.5
    end_plate_factor: 1.5          # the boom and horizontal tail raise its effective aspect ratio
    airfoil_lift_slope_per_rad: 5.65
    cl_max: 1.2
    stall_width_deg: 2.0
    profile_drag: 0.009
    oswald: 0.8
    normal_force_90: 1.2
    pitching_moment: 0.0
    dynamic_pressure_ratio: 0.9
    control: {chord_fraction: 0.35, span_fraction: 1.0, viscous_factor: 0.8}  # rudder, + trailing edge right
  fuselage:                        # cross-flow drag (the axial drag area is calibrated below) and Munk moment
    side_drag_area_ft2: 20.0       # side area of about 60 ft^2 at a cross-flow drag coefficient of 0.35
    vertical_drag_area_ft2: 40.0   # planform of about 100 ft^2 at 0.4
    center_ft: [-12.0, 0.0, -4.6]  # centroid of the cabin's side area, ahead of the CG
    volume_ft3: 450.0              # a six-seat cabin about 30 ft long and 5.5 ft across
    apparent_mass_k2_minus_k1: 0.88  # Lamb's factors of a prolate spheroid of fineness ratio 5.5
    munk_viscous_factor: 0.75      # separation on the afterbody keeps the moment below potential flow

calibrated:
  # Fitted against NASA's polynomial model through guamtune.trim.equilibrium (sea level, default schedule): each scalar by
  # Brent's method on its own target with the others held, in turn, until none changed (three passes; the two
  # wake-interference arms at the end were fitted afterwards, then the lift-rotor collective again). The values
  # are NASA-independent scalars of this model; no coefficient of NASA's enters it.
  lift_rotor_collective_75_deg: 15.279  # mean lift-rotor speed of the hover trim = the polynomial model's (905 RPM);
                                        # re-fitted (was 15.055) after the wake-interference arms below
  wing_zero_lift_incidence_deg: 2.283   # pitch of the level trims at 160 and 200 ft/s: equal and opposite errors
                                        # (9.03 and 4.92 deg against 9.17 and 4.77)
  fuselage_axial_drag_area_ft2: 2.785   # body-axis force X at the polynomial model's 200 ft/s trim state, pusher off
                                        # (the polynomial's glider branch there): the vehicle's drag
  pusher_collective_75_deg: 36.437      # pusher speed of the 200 ft/s trim = the polynomial model's (1200 RPM)
  # Rotor-wake interference in hover and at low speed (faded out beyond assumptions.lift_rotor.wake_advance_ratio):
  # the wakes wash the wing, fuselage and booms between the rows, a pitching moment -arm * T per lift rotor that
  # moves each row's effective thrust line toward the CG. Fitted to the polynomial model's hover pitching-moment arm
  # of each rotor's thrust (dM/dT of one rotor at a time, 5 RPM, at each model's own hover trim): each arm set so
  # that ours, averaged over the row, equals theirs (one correction step after the first). Theirs: 3.74 to 4.06 ft (front), -3.23 to -3.74 ft (rear), against the
  # geometric 8.77/9.13 and -5.36/-4.83; ours after the fit 3.76/4.07 and -3.75/-3.21. With them the hover trim's
  # rotor speeds are within 4.3% of the polynomial model's each (before: front row -15%, rear row +14%).
  wake_pitch_arm_front_ft: 5.009        # front row: nose down, the thrust line effectively 5.0 ft further aft
  wake_pitch_arm_rear_ft: -1.607        # rear row: nose up, the thrust line effectively 1.6 ft further forward
