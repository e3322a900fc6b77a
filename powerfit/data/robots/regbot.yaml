# DTU REGBOT (robot 60, "Birte"): a small differential-drive (balancing) robot.
#
# Sources: wheel radius 0.0297 m and wheel base 0.155 m from zachasme/regbot's
# qtgui/regbot.ini [robot60] (the logged heading agrees with w = (vr - vl)/0.155); a 3-cell
# LiPo of 11.1 V nominal and 0.5-1 Ah that shuts down below 10 V, and about 100 mA at rest,
# from DTU's rsewiki (Regbot maintenance); JGA25-370 6 V motors with a 9.6:1 gear (rsewiki,
# Regbot hardware board). Speeds up to 0.63 m/s and 4.6 rad/s appear in the public logs.
# Motor, drivetrain and electronics: the Burger's values (not calibrated for a REGBOT).
name: regbot
geometry:
  wheel_radius_m: 0.0297
  wheel_separation_m: 0.155
  robot_radius_m: 0.12
  mass_kg: 1.0
  yaw_inertia_kgm2: 0.004
limits:
  v_max_mps: 0.8
  omega_max_radps: 5.0
  wheel_accel_max_radps2: 60.0
  wheel_limit_voltage_v: [10.0, 11.1, 12.6]
  wheel_limit_radps: [27.0, 30.0, 34.0]
battery:
  chemistry: lipo
  cells_series: 3
  capacity_ah: 0.8
  cutoff_v: 10.0
provenance:
  geometry: {basis: published, source: "zachasme/regbot qtgui/regbot.ini [robot60]"}
  limits: {basis: measured, source: "the speeds the public logs reach"}
  motor: {basis: borrowed, source: "the Burger's; the REGBOT's JGA25-370 motors are not calibrated (the public logs hold their currents and voltages)"}
  drivetrain: {basis: borrowed, source: "the Burger's"}
  electronics: {basis: borrowed, source: "the Burger's loads; DTU's rsewiki gives about 100 mA at rest"}
  battery: {basis: published, source: "DTU rsewiki (Regbot maintenance)"}
  sensors: {basis: borrowed, source: "the Burger's"}
