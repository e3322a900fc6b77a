# DJI Matrice 100 delivery flights (Rodrigues et al., Carnegie Mellon, 2021): one CSV per
# flight at about 6.7 Hz, battery voltage and current "measured immediately after the
# battery". Frames, checked against the positions: velocity_x/y are body-frame (so the
# horizontal speed is their hypot), velocity_z is up-positive, angular_z is minus the yaw
# rate. The payload each flight carried (g) comes from parameters.csv beside the flights folder.
# The model is of flight: rows with the motors idle on the ground (below 2 A, about 2 W; 18 %
# of the rows) are left out, so they neither teach a step from ground to air nor score it.
name: m100_rodrigues
description: DJI Matrice 100 battery voltage and current, velocity, rates and wind over 17 flights
wheels: false
battery: {chemistry: lipo, cells_series: 6, capacity_ah: 4.5, cutoff_v: 19.0}
file: {delimiter: comma, header: true}
keep: {column: battery_current, min: 2.0}
time: {column: time, unit: s}
signals:
  v: {hypot: [velocity_x, velocity_y], unit: m/s}
  omega: {column: angular_z, unit: rad/s, scale: -1}
  current: {column: battery_current, unit: A}
  voltage: {column: battery_voltage, unit: V}
features:
  climb_mps: {column: velocity_z, unit: m/s}
  airspeed_mps: {column: wind_speed, unit: m/s}
  accel_z_mps2: {column: linear_acceleration_z, unit: m/s^2}
  payload_g: {lookup: {file: ../parameters.csv, key: flight, value: payload}, unit: g}
