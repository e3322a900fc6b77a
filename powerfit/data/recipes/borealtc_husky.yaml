# BorealTC (Norlab, Université Laval; CC0): a Clearpath Husky A200 on six terrains, one CSV per
# drive under a folder named after the terrain (ASPHALT/pro_00.csv ...), at 6.5 Hz.
# Columns: time (s from the file's start), curL/curR (left/right motor-driver currents, A,
# >= 0: the drive only, not the computer), velL/velR (wheel ground speeds, m/s).
# No voltage was logged: the pack's 24 V nominal stands in (flagged in the table), so power
# is uncertain by about +-10 % (a lead-acid pack runs 23-28 V).
# The terrain is a number (its folder's index) and, one-hot, a 0/1 column per terrain
# (terrain_asphalt ...): a formula weighs levels from indicators, not from an arbitrary order.
# Fit with the onset terms too (--features ...,moving,turning): the drivers' current steps on
# as the wheels turn (25 W at rest, 100-230 W straight) and as the base turns in place
# (400-570 W), almost whatever the speed, and a search does not build those steps from the speeds.
name: borealtc_husky
description: Clearpath Husky A200 motor-driver currents and wheel speeds on six terrains (BorealTC)
platform: husky_a200
file: {delimiter: comma, header: true}
time: {column: time, unit: s}
signals:
  wheel_left: {column: velL, unit: m/s}
  wheel_right: {column: velR, unit: m/s}
  current: {sum: [curL, curR], unit: A}
  voltage: {nominal: 24.0, unit: V}
features:
  terrain: {folder: [ASPHALT, FLOORING, ICE, MIXED, SANDY_LOAM, SNOW], one_hot: true}
