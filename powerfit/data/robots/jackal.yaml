# Clearpath Jackal: a four-wheel skid-steer base.
#
# Sources: wheel radius 0.098 m, track 0.37559 m, chassis 16.5 kg from jackal_description's
# jackal.urdf.xacro; 2.0 m/s and 4.0 rad/s and the odometry's separation multiplier 1.5
# (effective track 1.5 x 0.37559 m) from jackal_control's control.yaml; a lithium-ion pack of
# about 270 Wh (a 7S pack, 25.2 V full: about 10 Ah) as Clearpath's spec sheet gives it
# (commonly quoted; not re-read here). The footprint (508 x 430 mm) gives the radius.
#
# The power physics are DERIVED, not calibrated: no public log of a Jackal's currents was found.
# They are the Husky A200's calibration (husky_a200.yaml, solved on BorealTC) scaled to the
# Jackal, each by the quantity it grows with:
#   torque constant at the wheel by the no-load wheel speed (3.463 x 6.6 / 20.4 x 25 / 24 V):
#     1.167 N*m/A;
#   winding resistance for the same share of copper loss at the same share of load torque
#     (0.46 ohm x (k ratio)^2 / (m*r ratio 0.202) x speed ratio 3.09): 0.80 ohm;
#   friction torque at the wheel (the no-load current) and standby current by weight times
#     wheel radius and by weight: 0.887 A and 0.148 A;
#   the skid-steer scrub moment by weight times track (133.7 x 0.34 x 0.658): 29.9 N*m, its onset
#     and the rolling resistance as the Husky's (properties of tyre and ground);
#   wheel inertia by weight times radius squared: 0.006 kg*m^2.
# What it gives at 28 V: 41 W standing (the 30 W electronics assumed, as the Husky's), 93-101 W
# driving straight at 0.5-2 m/s, 330-400 W turning in place at 1-2 rad/s (the Husky's ratio of
# turning to driving, about 3.5); Clearpath quotes 4 hours of "basic usage" on 270 Wh (67 W mean).
name: jackal
geometry:
  wheel_radius_m: 0.098
  wheel_separation_m: 0.37559
  effective_track_m: 0.5634
  drive: skid_steer
  robot_radius_m: 0.34
  mass_kg: 17.0
  yaw_inertia_kgm2: 0.6
limits:
  v_max_mps: 2.0
  omega_max_radps: 4.0
  wheel_accel_max_radps2: 40.0
  wheel_limit_voltage_v: [22.0, 25.0, 29.0]
  wheel_limit_radps: [18.0, 20.4, 23.0]
motor:                        # per side; derived from the Husky's (see above)
  torque_constant_nm_per_a: 1.167
  winding_resistance_ohm: 0.80
  coulomb_friction_nm: 0.0
  viscous_friction_nms: 0.0
  gear_efficiency: 0.7
  wheel_inertia_kgm2: 0.006
  idle_current_a: 0.148
  driver_efficiency: 0.92
  no_load_current_a: 0.887
drivetrain:
  rolling_resistance: 0.02
  scrub_torque_nm: 29.92
  scrub_viscous_nms: 0.0
  smoothing_radps: 0.05
  scrub_onset_rad_per_m: 0.7553
electronics:
  loads_w: {mcu: 5.0, computer: 25.0}
  regulator_efficiency: 0.9
battery:
  chemistry: liion
  cells_series: 7
  capacity_ah: 10.0
  internal_resistance_ohm: 0.05
  cutoff_v: 21.0
provenance:
  geometry: {basis: published, source: "jackal_description's jackal.urdf.xacro; jackal_control's control.yaml"}
  limits: {basis: published, source: "jackal_control's control.yaml"}
  motor: {basis: derived, source: "the husky_a200's calibration scaled by no-load speed, weight and wheel radius"}
  drivetrain: {basis: derived, source: "the husky_a200's scrub scaled by weight and track; its onset and rolling resistance"}
  electronics: {basis: assumed, source: "an MCU and a small PC, 30 W, as the husky_a200's"}
  battery: {basis: published, source: "Clearpath's spec sheet: about 270 Wh lithium-ion"}
  sensors: {basis: borrowed, source: "the Burger's"}
