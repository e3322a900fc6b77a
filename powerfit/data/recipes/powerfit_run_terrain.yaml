# A run folder of `powerfit nav -o` on a terrain world (its log.parquet): the powerfit_run recipe
# (odometry twist, measured battery power) with the terrain under the robot's pose estimate, row by
# row, as a 0/1 column per terrain (terrain_asphalt ...), which `powerfit fit` takes as inputs and
# the NMPC feeds along its horizon. The classes are the Husky A200's terrains (its description's
# terrain: section); a log that names another is refused, naming it.
name: powerfit_run_terrain
description: a powerfit nav run's log on a terrain world (odometry twist, measured battery power, terrain)
time: {column: t_s, unit: s}
signals:
  v: {column: odom_v_mps, unit: m/s}
  omega: {column: odom_omega_radps, unit: rad/s}
  power: {column: power_measured_w, unit: W}
  voltage: {column: voltage_v, unit: V}
features:
  terrain: {labels: terrain, classes: [asphalt, flooring, ice, sandy_loam, snow], one_hot: true}
