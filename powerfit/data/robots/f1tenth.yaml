# F1TENTH-class car: a 1/10-scale Ackermann-steered car (Traxxas chassis, one brushless motor
# through a VESC and a differential to the wheels).
#
# Sources: wheelbase 0.3302 m (lf 0.15875 + lr 0.17145), steering limit 0.4189 rad, mass 3.74 kg,
# 0.31 x 0.58 m body, from the F1TENTH gym's vehicle parameters (f1tenth/f1tenth_gym); a 3S LiPo of
# 5000 mAh as the F1TENTH build guide gives it; a Hokuyo UST-10LX lidar (10 m). Its tightest turn
# has a radius of 0.3302 / tan(0.4189) = 0.741 m; the top speed is held to 3 m/s (indoor racing
# speeds; the gym's 20 m/s is the model's, not a safe indoor limit).
#
# The power physics are ASSUMED: no public log of an F1TENTH car's motor current with its speeds
# was found here. The drive is one motor at the rear axle: torque constant at the wheel from the
# no-load speed (11.1 V over 60 rad/s), a small standby and no-load draw, and the on-board
# computer and lidar as loads (a Jetson-class computer 15 W, the lidar 8 W, the VESC 1 W).
name: f1tenth
geometry:
  wheel_radius_m: 0.05
  wheel_separation_m: 0.25      # the rear axle's track
  drive: ackermann
  wheelbase_m: 0.3302
  steer_max_rad: 0.4189
  robot_radius_m: 0.33          # the disc around the 0.31 x 0.58 m body
  planning_margin_m: 0.15
  mass_kg: 3.74
  yaw_inertia_kgm2: 0.047
limits:
  v_max_mps: 3.0
  omega_max_radps: 4.0          # 3 m/s on the tightest turn
  wheel_accel_max_radps2: 60.0  # 3 m/s^2
  wheel_limit_voltage_v: [10.5, 11.1, 12.6]
  wheel_limit_radps: [57.0, 60.0, 68.0]
motor:                        # the one drive motor, referred to each rear wheel
  torque_constant_nm_per_a: 0.18
  winding_resistance_ohm: 0.08
  coulomb_friction_nm: 0.0
  viscous_friction_nms: 0.0
  gear_efficiency: 0.85
  wheel_inertia_kgm2: 0.0004
  idle_current_a: 0.05
  driver_efficiency: 0.95
  no_load_current_a: 0.6
drivetrain:
  rolling_resistance: 0.02
  scrub_torque_nm: 0.0
  scrub_viscous_nms: 0.0
  smoothing_radps: 0.05
electronics:
  loads_w: {computer: 15.0, lidar: 8.0, vesc: 1.0}
  regulator_efficiency: 0.9
battery:
  chemistry: lipo
  cells_series: 3
  capacity_ah: 5.0
  internal_resistance_ohm: 0.02
  cutoff_v: 10.5
sensors:
  lidar_range_max_m: 10.0
  lidar_range_min_m: 0.06
provenance:
  geometry: {basis: published, source: "the F1TENTH gym's vehicle parameters (f1tenth/f1tenth_gym)"}
  limits: {basis: assumed, source: "3 m/s held for indoor driving; the wheel limit from it"}
  motor: {basis: assumed, source: "one brushless motor at the rear axle: torque constant from the no-load speed"}
  drivetrain: {basis: assumed, source: "rolling resistance as a small tyre's; no scrub (the front wheels steer)"}
  electronics: {basis: assumed, source: "a Jetson-class computer, a UST-10LX lidar and a VESC"}
  battery: {basis: published, source: "the F1TENTH build guide's 3S LiPo 5000 mAh"}
  sensors: {basis: published, source: "the Hokuyo UST-10LX's range"}
