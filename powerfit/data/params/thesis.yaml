# powerfit nav parameters: the thesis profile.
# Copy this file, change what you need (any key may be left out), and drive with
#   powerfit nav --params FILE ...
# Units are in the names: _m metres, _s seconds, _mps m/s, _radps rad/s, _rad radians.
# Options given on the command line (--mode, --solver, --time-limit, ...) override the file.

profile: thesis

controller:
  horizon: 4
  control_horizon: 1
  dt_s: 1.8
  control_period_s: null                # how long a move is driven before the next solve; None: dt_s
  w_goal: 2.0
  w_power: 0.001
  w_oa: 12.0
  alpha_obs: 8.0
  mu_obs: 15.0
  alpha_goal: 1.0
  mu_goal: 12.0
  w_rate: 0.0
  w_clear: 0.0                          # safety guard on the nearest return per sector (0: off)
  clearance_margin_m: 0.02              # the safety guard keeps the robot's radius plus this from returns
  guard_points: 6
  mode: power
  w_energy: 0.02                        # per joule, energy mode
  energy_price_jpm: null                # λ of the energy mode; None: cruise_energy_per_m(power)
  v_max_mps: 0.2
  v_min_mps: 0.0
  omega_max_radps: 1.0
  accel_max_mps2: 0.3
  alpha_max_radps2: 2.0
  rk4_steps: 4
  solver: ipopt
  transcription: single                 # or multiple: fatrop's stage-wise layout (long horizons)
  max_iter: 100
  jit: false                            # compile the NLP's functions to C with gcc (cached per machine; ~2x faster solves)
  seed_levels: [3, 5]                   # (v, ω) grid of seeds scored before each solve; None: warm start only

navigation:
  control_period_s: 0.2                 # a robot's control period: from a 100 Hz loop to one move every 10 s
  lookahead_points: 29
  activation_range_m: 0.45
  corridor_margin_m: 0.01               # an obstacle meets the path within the robot's radius plus this
  goal_tolerance_m: 0.05                # the robot stops when its pose estimate is this close
  success_tolerance_m: 0.1              # simulation: success when the true pose ends this close
  line_of_sight: false                  # true: the local goal pulled back until the chord to it clears the map; false: lookahead_points ahead (the thesis's)
  back_off_m: 0.15                      # stall recovery: reverse this far (if clear) before replanning
  held_s: 2.0                           # the monitor holding the robot still this long is a stall too
  shim_rad: 1.0                         # a standstill with the local goal this far off the heading: turn to it
  time_limit_s: 300.0
  stall_s: 10.0                         # potential field: no progress along the path this long -> replan (0: never)
  progress_points: 5                    # what counts as progress: this many path points further on (0.1 m)
  energy_ease_s: 4.0                    # energy mode: no progress this long (or the monitor holding the robot) -> the energy term set aside until there is (0: never)
  energy_yield: true                    # energy mode: a return within the stopping distance + the guard's margin -> the energy term set aside there
  monitor_margin_m: 0.01                # collision monitor's margin beyond the robot's radius (None: off)
  learn_terrain: true                   # on a terrain map with a model that prices the ground: learn the terrain from the measured power
  terrain_trust: 0.7                    # the prior probability that the terrain map's class of a cell is right
  terrain_replan_share: 0.1             # --objective energy: replan when the learnt terrain changes the rest of the route's energy by more than this share (None: never)

localization:
  range_sigma_m: 0.03                   # a return's distance to the mapped wall: lidar noise + map raster
  outlier_m: 0.15                       # farther from any mapped obstacle: not the map's, not matched
  inlier_m: 0.05                        # within this of a wall after the match: counts for the confidence
  odom_sigma_m: 0.01                    # prior between scans: 1 cm + 5 % of the distance driven
  odom_sigma_frac: 0.05
  odom_sigma_rad: 0.01                  # 0.01 rad + 5 % of the turn
  min_confidence: 0.3                   # fraction of returns that match the map
  lost_scans: 5                         # this many scans in a row below it: lost
  min_returns: 10                       # fewer usable returns: odometry alone for this scan
  min_explained: 0.2                    # fewer returns near the map than this share: not evidence either way
  iterations: 12
  max_points: 360                       # returns used per scan (evenly subsampled above this)
