# TurtleBot3 Burger — powerfit's default robot.
#
# Geometry, limits and sensors come from ROBOTIS sources and the thesis (table 3.7).
# The power-related values (motor friction, scrub, loads) are CALIBRATED DESIGN TARGETS, not
# measurements: they were solved so that, at 11.7 V with no acceleration,
#   standing still ≈ 6.0 W, straight 0.1 m/s ≈ 6.8 W, 0.2 m/s ≈ 7.8 W, spinning 1 rad/s ≈ 7.2 W
# (tests/sim/test_power.py checks these), which makes a thesis-like 70 s run use ≈ 490 J.
name: turtlebot3_burger
geometry:
  wheel_radius_m: 0.033
  wheel_separation_m: 0.160
  robot_radius_m: 0.105
  mass_kg: 1.1
  yaw_inertia_kgm2: 0.0075
limits:
  v_max_mps: 0.2108          # OpenCR firmware clamp
  omega_max_radps: 2.635
  wheel_accel_max_radps2: 12.0
  wheel_limit_voltage_v: [9.0, 11.1, 12.0]   # thesis table 3.7
  wheel_limit_radps: [4.92, 5.97, 6.39]
motor:                       # XL430-W250 referred to the wheel shaft
  torque_constant_nm_per_a: 1.0
  winding_resistance_ohm: 9.0
  coulomb_friction_nm: 0.0678   # calibrated
  viscous_friction_nms: 0.00724 # calibrated
  gear_efficiency: 0.8
  wheel_inertia_kgm2: 0.0002
  idle_current_a: 0.048
  driver_efficiency: 0.92
drivetrain:
  rolling_resistance: 0.02
  scrub_torque_nm: 0.2106       # calibrated (caster and tyre scrub when turning)
  scrub_viscous_nms: 0.01
  smoothing_radps: 0.05
electronics:
  loads_w: {sbc: 2.6, lidar: 1.0, opencr: 0.55}
  regulator_efficiency: 0.85
battery:                     # 3S LiPo 11.1 V 1800 mAh (19.98 Wh)
  cells_series: 3
  capacity_ah: 1.8
  internal_resistance_ohm: 0.12
  cutoff_v: 10.5
  # Open-circuit voltage of one LiPo cell against SoC: the widely used resting-voltage table
  # for LiPo cells (4.20 V full, 3.27 V empty).
  ocv_soc:    [0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
  ocv_cell_v: [3.27, 3.61, 3.69, 3.73, 3.77, 3.80, 3.84, 3.87, 3.95, 4.02, 4.11, 4.20]
sensors:
  encoder_ticks_per_rev: 4096
  # Odometry as the TurtleBot3's OpenCR firmware computes it: distance from the encoders, heading
  # from the IMU's orientation (ROBOTIS-GIT/OpenCR, turtlebot3_core.ino, calcOdometry: the
  # encoders' heading is commented out there), with the gyro calibrated at start-up.
  # Wheel slip: a slowly varying per-wheel ground-speed error (0.4 %, ~10 s correlation) that
  # the encoders cannot see. benchmarks/odometry.py measures what it does (median / p90 of 20
  # seeds): a 3 m straight 2.3 / 2.4 cm and 0.9 deg off (the gyro's bias), an in-place 360 deg
  # turn 0.4 deg, a 0.5 m-radius circle 1.0 / 1.2 cm, a mixed 11 m drive 27 / 28 cm (2.5 %);
  # with the heading from the encoders instead, 5.7 / 14.6 cm, 2.6 / 6.3 deg and 53 / 141 cm.
  # No published odometry benchmark of the TurtleBot3 was found to calibrate the slip against
  # (ROBOTIS points users to AMCL for the true pose: ROBOTIS-GIT/turtlebot3 issue #520), so the
  # slip model is kept and its figures stated; nav's scan matcher corrects the drift either way.
  odometry_heading: imu
  slip_std: 0.004
  imu_accel_noise_std: 0.02
  imu_gyro_noise_std: 0.002
  imu_accel_bias: 0.01
  imu_gyro_bias: 0.001
  lidar_beams: 360
  lidar_range_min_m: 0.12
  lidar_range_max_m: 3.5
  lidar_noise_std_m: 0.005    # ±15 mm ≈ 3σ
  lidar_rate_hz: 5.0
  current_vcc_v: 5.0          # ACS712 (thesis eq. 2.1-2.3)
  current_adc_bits: 10
  current_sensitivity_v_per_a: 0.1
  current_noise_std_a: 0.03
  voltage_noise_std_v: 0.005
# Where each section's values come from (powerfit/core/provenance.py): the power sections are
# tuned to the thesis's measured run energies (a thesis-like 70 s run uses about 490 J); how that
# power splits between standing, driving and turning is a design target, not a measurement.
provenance:
  geometry: {basis: published, source: "ROBOTIS turtlebot3_description and e-Manual"}
  limits: {basis: published, source: "OpenCR firmware clamps; thesis table 3.7 (wheel limit vs voltage)"}
  motor: {basis: figures, source: "XL430-W250 datasheet (torque constant, resistance); friction tuned to the thesis's run energies"}
  drivetrain: {basis: figures, source: "scrub and rolling drag tuned to the thesis's run energies"}
  electronics: {basis: figures, source: "Raspberry Pi 3, LDS-01 and OpenCR loads tuned to the thesis's run energies"}
  battery: {basis: published, source: "ROBOTIS 3S LiPo 11.1 V 1800 mAh; a common LiPo resting-voltage table"}
  sensors: {basis: published, source: "XL430 4096-tick encoders, LDS-01 datasheet; slip and IMU noise assumed"}
  firmware: {basis: published, source: "ROBOTIS OpenCR firmware and turtlebot3_node"}
