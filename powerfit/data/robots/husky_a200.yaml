# Clearpath Husky A200: a skid-steer base.
#
# Sources: wheel radius 0.1651 m, geometric track (wheel separation) 0.5708 m from
# husky_description's URDF; the effective track 0.555 m of its kinematics
# (v = (vr + vl)/2, w = (vr - vl)/0.555) and the sealed 24 V, 20 Ah lead-acid (VRLA) pack from
# the Husky A200 user manual; about 50 kg and 1.0 m/s from Clearpath's spec sheet (the
# URDF's base link is 46 kg); 2.0 rad/s from husky_control's control.yaml. The footprint
# (990 x 670 mm) gives the circumscribed radius.
#
# The drive's power physics are CALIBRATED against the real Husky's motor-driver currents in
# BorealTC (../shared/realpower/borealtc_husky; benchmarks/husky_calibration.py solves them,
# tests/sim/test_husky.py checks them). The motors' torque constant, resistance and gear
# efficiency are the manufacturer's as BorealTC's model states them; the standby current, a
# no-load current while a wheel turns, the Coulomb friction, the skid-steer scrub moment and
# its onset with speed are solved by least squares over 34 operating points (every bin of
# speed and yaw rate with at least 20 rows, 17.5 k rows of ASPHALT and FLOORING at 24 V):
#   at rest 2 x 0.435 A x 24 V ~ 21 W (data: 25.5 and 16.3 W with both wheels still),
#   straight 95.7 W at 0.24 m/s (data 97.2 W), 104 W at 0.79 m/s (data 94 W),
#   turning in place 415 W at 0.28 rad/s (data 449 W), 469 W at 0.54 rad/s (data 416 W),
#   turning while driving at 0.46 m/s: 123, 142, 195 W at 0.06, 0.09, 0.17 rad/s (data 155, 165, 209 W);
# weighted RMS error 12.9 % (flooring 8.3 %, asphalt 23.2 %: its straight rows draw 172 W at
# 0.24 m/s against flooring's 97 W; a scrub saturated within 0.05 rad/s at any speed, refitted: 25 %).
# Turning in place costs about four times driving straight and barely depends on the rate
# (a Coulomb-like scrub); while driving, the scrub builds with the tyres' lateral slip angle,
# so a gentle correction at speed costs a fraction of a turn (the data: 128 W at 0.01 rad/s,
# 209 W at 0.17 rad/s, at 0.46 m/s). The drivers' currents leave out the computer: the
# electronics load below (the MCU and a small onboard PC, 30 W) is an assumption, not data.
name: husky_a200
geometry:
  wheel_radius_m: 0.1651
  wheel_separation_m: 0.5708
  effective_track_m: 0.555
  drive: skid_steer
  robot_radius_m: 0.60
  planning_margin_m: 0.25      # the TurtleBot3's 0.055 m times the speed ratio (1.0 / 0.22 m/s): room to track corners at speed
  mass_kg: 50.0
  yaw_inertia_kgm2: 4.0
limits:
  v_max_mps: 1.0
  omega_max_radps: 2.0
  wheel_accel_max_radps2: 6.0     # 1 m/s^2
  wheel_limit_voltage_v: [22.0, 24.0, 26.0]
  wheel_limit_radps: [6.1, 6.6, 7.2]
motor:                        # per side; k_t 0.044 N*m/A x gear 78.71, R 0.46 ohm, gear 0.7 (BorealTC)
  torque_constant_nm_per_a: 3.463
  winding_resistance_ohm: 0.46
  coulomb_friction_nm: 0.0       # calibrated (the no-load current takes it up)
  viscous_friction_nms: 0.0
  gear_efficiency: 0.7
  wheel_inertia_kgm2: 0.05
  idle_current_a: 0.4351
  driver_efficiency: 0.92
  no_load_current_a: 1.4812     # calibrated (BorealTC's own model: 1.35 A)
drivetrain:
  rolling_resistance: 0.02
  scrub_torque_nm: 133.745     # calibrated: the tracks' lateral friction moment when turning
  scrub_viscous_nms: 0.0
  smoothing_radps: 0.05
  scrub_onset_rad_per_m: 0.7553  # calibrated: saturates by 0.05 + 0.755 |v| rad/s (slip angle ~11 deg at 0.26 m)
electronics:
  loads_w: {mcu: 5.0, computer: 25.0}
  regulator_efficiency: 0.9
battery:
  chemistry: lead_acid
  cells_series: 12
  capacity_ah: 20.0
  internal_resistance_ohm: 0.05
  cutoff_v: 22.0
sensors:                        # a Hokuyo UST-10LX class lidar, as Husky integrations carry
  lidar_range_max_m: 10.0
  lidar_range_min_m: 0.06
  odometry_heading: imu           # husky_control's EKF (robot_localization) fuses the UM6/UM7 gyro's yaw rate
  imu_gyro_bias: 0.001            # rad/s: a MEMS gyro after its start-up calibration
firmware:                       # what a simulated Husky's battery topic carries (as the TurtleBot3's)
  percentage_ros1_nominal_v: 24.0
  percentage_ros2_v: [22.0, 25.6]
# Per terrain, the drive parameters the ground changes, CALIBRATED on BorealTC's drives of each
# terrain alone (benchmarks/husky_calibration.py; tests/sim/test_husky.py checks them): a turning
# motor's no-load current, the rolling resistance, the scrub moment and its onset with speed; the
# motors' own values are held. Weighted RMS error over each terrain's (speed, yaw rate) bins, against
# the joint calibration above on the same bins and the drive-to-drive floor (each drive's bins
# against the terrain's pooled ones: no function of speed and yaw rate alone does better):
#   asphalt     19.6 % (joint 23.2 %, floor 7.7 %; 23 bins, 3.6 k rows)
#   flooring     7.4 % (joint  8.3 %, floor 8.2 %; 11 bins, 13.9 k rows)
#   ice         11.7 % (joint 205 %,  floor 4.0 %; 41 bins, 14.8 k rows): the tracks slide, a weak scrub
#   sandy_loam   5.8 % (joint 34.9 %, floor 3.3 %;  8 bins, 4.4 k rows)
#   snow        24.7 % (joint 49.1 %, floor 22.2 %; 29 bins, 9.6 k rows): snow's depth differs between
#                drives (turning in place draws 112 W on one drive, 674 W on another)
# The solver puts the speed-independent part of the rolling drag into the no-load current (the rows
# span 0.2-0.6 m/s, where the two are hard to tell apart): its rolling resistance is 0 but on flooring.
# BorealTC's MIXED drives change ground within a drive and are not a terrain; no other terrain is
# covered by data, so none is given.
terrain:
  asphalt:    {no_load_current_a: 1.6840, rolling_resistance: 0.0,    scrub_torque_nm: 131.610, scrub_onset_rad_per_m: 0.4401}
  flooring:   {no_load_current_a: 1.1558, rolling_resistance: 0.1084, scrub_torque_nm: 128.881, scrub_onset_rad_per_m: 0.8259}
  ice:        {no_load_current_a: 1.9147, rolling_resistance: 0.0,    scrub_torque_nm: 40.695,  scrub_onset_rad_per_m: 13.2114}
  sandy_loam: {no_load_current_a: 3.4164, rolling_resistance: 0.0,    scrub_torque_nm: 140.631, scrub_onset_rad_per_m: 5.8251}
  snow:       {no_load_current_a: 4.7836, rolling_resistance: 0.0,    scrub_torque_nm: 58.429,  scrub_onset_rad_per_m: 7.7969}
# Where each section's values come from (powerfit/core/provenance.py).
provenance:
  geometry: {basis: published, source: "husky_description's URDF; the A200 user manual's effective track"}
  limits: {basis: published, source: "Clearpath spec sheet (1.0 m/s); husky_control's control.yaml (2.0 rad/s)"}
  motor: {basis: calibrated, source: "BorealTC's motor-driver currents (benchmarks/husky_calibration.py); torque constant, resistance and gear from BorealTC's model"}
  drivetrain: {basis: calibrated, source: "BorealTC ASPHALT and FLOORING (benchmarks/husky_calibration.py)"}
  electronics: {basis: assumed, source: "an MCU and a small onboard PC, 30 W: the drivers' currents leave the computer out"}
  terrain: {basis: calibrated, source: "BorealTC's drives of each terrain (benchmarks/husky_calibration.py)"}
  battery: {basis: published, source: "Husky A200 user manual: sealed 24 V 20 Ah lead-acid"}
  sensors: {basis: published, source: "a Hokuyo UST-10LX class lidar and the UM6/UM7 gyro of Husky integrations"}
  firmware: {basis: assumed, source: "as the TurtleBot3's battery topic"}
