"""The navigation loop's settings: tolerances, the local goal, recoveries, the collision monitor.

The ``navigation`` section of a parameter file (:mod:`powerfit.nav.params`); the NMPC's own are
:class:`~powerfit.nav.nmpc.NMPCSettings`.
"""

from __future__ import annotations

from dataclasses import dataclass

from powerfit.core.bounds import bounded, check_bounds
from powerfit.core.errors import ConfigError
from powerfit.core.numbers import brief

__all__ = ["NavSettings"]

#: a control period a robot's loop can hold (s): from a 100 Hz loop to one move every 10 s
CONTROL_PERIOD_RANGE_S = (0.01, 10.0)
#: the longest distance (m) and time (s) a setting of the loop is stated in, and its most path points
MAX_DISTANCE_M = 100.0
MAX_TIME_S = 1e6
MAX_PATH_POINTS = 100_000


@dataclass(frozen=True, slots=True)
class NavSettings:
    control_period_s: float = bounded(0.2, *CONTROL_PERIOD_RANGE_S, "s")    # a robot's control period: from a 100 Hz loop to one move every 10 s
    lookahead_points: int = bounded(29, 1, MAX_PATH_POINTS, whole=True)
    activation_range_m: float = bounded(0.45, 0.0, MAX_DISTANCE_M, "m")
    corridor_margin_m: float = bounded(0.01, 0.0, MAX_DISTANCE_M, "m")  # an obstacle meets the path within the robot's radius plus this
    goal_tolerance_m: float = bounded(0.05, 0.0, MAX_DISTANCE_M, "m", lo_open=True)   # the robot stops when its pose estimate is this close
    success_tolerance_m: float = bounded(0.10, 0.0, MAX_DISTANCE_M, "m", lo_open=True)   # simulation: success when the true pose ends this close
    line_of_sight: bool = True              # true: the local goal pulled back until the chord to it clears the map; false: lookahead_points ahead (the thesis's)
    back_off_m: float = bounded(0.15, 0.0, MAX_DISTANCE_M, "m")   # stall recovery: reverse this far (if clear) before replanning
    held_s: float = bounded(2.0, 0.0, MAX_TIME_S, "s")   # the monitor holding the robot still this long is a stall too
    shim_rad: float = bounded(1.0, 0.0, 3.15, "rad")   # a standstill with the local goal this far off the heading: turn to it
    time_limit_s: float = bounded(300.0, 0.0, MAX_TIME_S, "s", lo_open=True)
    stall_s: float = bounded(10.0, 0.0, MAX_TIME_S, "s")   # potential field: no progress along the path this long -> replan (0: never)
    progress_points: int = bounded(5, 0, MAX_PATH_POINTS, whole=True)   # what counts as progress: this many path points further on (0.1 m)
    energy_ease_s: float = bounded(4.0, 0.0, MAX_TIME_S, "s")   # energy mode: no progress this long (or the monitor holding the robot) -> the energy term set aside until there is (0: never)
    energy_yield: bool = True      # energy mode: a return within the stopping distance + the guard's margin -> the energy term set aside there
    monitor_margin_m: float | None = bounded(0.01, 0.0, MAX_DISTANCE_M, "m", nullable=True)   # collision monitor's margin beyond the robot's radius (None: off)
    learn_terrain: bool = True     # on a terrain map with a model that prices the ground: learn the terrain from the measured power
    terrain_trust: float = bounded(0.7, 0.0, 1.0, lo_open=True, hi_open=True)   # the prior probability that the terrain map's class of a cell is right
    terrain_replan_share: float | None = bounded(0.1, 0.0, 10.0, lo_open=True, nullable=True)   # --objective energy: replan when the learnt terrain changes the rest of the route's energy by more than this share (None: never)

    def __post_init__(self) -> None:
        check_bounds(self)
        for name in ("line_of_sight", "energy_yield", "learn_terrain"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"{name} = {brief(getattr(self, name))}: true or false")

