# A run folder of `powerfit nav -o` (its log.parquet), or that log file itself: what the robot
# measured while it drove, as training rows. The motion is the odometry's own twist (base frame,
# what the wheels did rather than what was commanded) and the power is the battery's measured
# voltage x current, as its battery topic reported them; the simulator's true power and the
# model's prediction, also in the log, are left out. Name the robot with --platform (the run's
# params.yaml says which it was): its pack gives the SoC, its geometry the wheel speeds.
name: powerfit_run
description: a powerfit nav run's log (odometry twist, measured battery power)
time: {column: t_s, unit: s}
signals:
  v: {column: odom_v_mps, unit: m/s}
  omega: {column: odom_omega_radps, unit: rad/s}
  power: {column: power_measured_w, unit: W}
  voltage: {column: voltage_v, unit: V}
