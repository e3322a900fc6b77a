"""The navigation loop's settings: tolerances, the local goal, recoveries, the collision monitor.

The ``navigation`` section of a parameter file (:mod:`powerfit.nav.params`); the NMPC's own are
:class:`~powerfit.nav.nmpc.NMPCSettings`.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["NavSettings"]


@dataclass(frozen=True, slots=True)
class NavSettings:
    control_period_s: float = 0.2
    lookahead_points: int = 29
    activation_range_m: float = 0.45
    corridor_margin_m: float = 0.01  # an obstacle meets the path within the robot's radius plus this
    goal_tolerance_m: float = 0.05          # the robot stops when its pose estimate is this close
    success_tolerance_m: float = 0.10       # simulation: success when the true pose ends this close
    line_of_sight: bool = True              # true: the local goal pulled back until the chord to it clears the map; false: lookahead_points ahead (the thesis's)
    back_off_m: float = 0.15                # stall recovery: reverse this far (if clear) before replanning
    held_s: float = 2.0                     # the monitor holding the robot still this long is a stall too
    shim_rad: float = 1.0                   # a standstill with the local goal this far off the heading: turn to it
    time_limit_s: float = 300.0
    stall_s: float = 10.0          # potential field: no progress along the path this long -> replan (0: never)
    progress_points: int = 5       # what counts as progress: this many path points further on (0.1 m)
    energy_ease_s: float = 4.0     # energy mode: no progress this long (or the monitor holding the robot) -> the energy term set aside until there is (0: never)
    energy_yield: bool = True      # energy mode: a return within the stopping distance + the guard's margin -> the energy term set aside there
    monitor_margin_m: float | None = 0.01   # collision monitor's margin beyond the robot's radius (None: off)
