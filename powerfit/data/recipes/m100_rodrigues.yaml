# DJI Matrice 100 delivery flights (Rodrigues et al., Carnegie Mellon, 2021): one CSV per
# flight at about 6.7 Hz, battery voltage and current "measured immediately after the
# battery". Frames, checked against the positions and the orientation: velocity_x/y/z are
# body-frame (the horizontal speed is the hypot of x and y; rotated by the orientation, z
# follows the altitude's rate with correlation 0.95, unrotated 0.73), angular_z is minus the
# yaw rate. velocity_z is kept in the body frame, as vz_body_mps: the airflow along the rotors'
# axis, the climb rate in a hover plus the tilt's share of the speed in forward flight (boosting
# predicts the held-out flights better from it than from the world's vertical speed). The
# payload each flight carried (g) comes from parameters.csv beside the flights folder.
# The model is of flight: rows with the motors idle on the ground (below 2 A, about 2 W; 18 %
# of the rows) are left out, and so are the first and last 3 s of each stretch with the
# motors running, where they spool up before lift-off and down after touchdown (1-2 s each,
# 50-500 W on the ground): 400 of the 411 rows under 10 A lay within 3 s of a stretch's ends.
name: m100_rodrigues
description: DJI Matrice 100 battery voltage and current, velocity, rates and wind over 17 flights
wheels: false
battery: {chemistry: lipo, cells_series: 6, capacity_ah: 4.5, cutoff_v: 19.0}
file: {delimiter: comma, header: true}
keep: {column: battery_current, min: 2.0, trim_s: 3.0}
time: {column: time, unit: s}
signals:
  v: {hypot: [velocity_x, velocity_y], unit: m/s}
  omega: {column: angular_z, unit: rad/s, scale: -1}
  current: {column: battery_current, unit: A}
  voltage: {column: battery_voltage, unit: V}
features:
  vz_body_mps: {column: velocity_z, unit: m/s}
  airspeed_mps: {column: wind_speed, unit: m/s}
  accel_z_mps2: {column: linear_acceleration_z, unit: m/s^2}
  payload_g: {lookup: {file: ../parameters.csv, key: flight, value: payload}, unit: g}
