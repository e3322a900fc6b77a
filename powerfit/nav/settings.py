"""The navigation loop's settings: tolerances, the local goal, recoveries, the collision monitor.

The ``navigation`` section of a parameter file (:mod:`powerfit.nav.params`); the NMPC's own are
:class:`~powerfit.nav.nmpc.NMPCSettings`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from powerfit.core.errors import ConfigError
from powerfit.core.numbers import brief

__all__ = ["NavSettings"]

#: a control period a robot's loop can hold (s): from a 100 Hz loop to one move every 10 s
CONTROL_PERIOD_RANGE_S = (0.01, 10.0)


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
    learn_terrain: bool = True     # on a terrain map with a model that prices the ground: learn the terrain from the measured power
    terrain_trust: float = 0.7     # the prior probability that the terrain map's class of a cell is right
    terrain_replan_share: float | None = 0.1   # --objective energy: replan when the learnt terrain changes the rest of the route's energy by more than this share (None: never)

    def __post_init__(self) -> None:
        lo, hi = CONTROL_PERIOD_RANGE_S
        if not _number(self.control_period_s) or not lo <= self.control_period_s <= hi:
            raise ConfigError(f"control_period_s = {brief(self.control_period_s)}: a robot's control period, "
                              f"{lo:g} to {hi:g} s")
        if not _number(self.time_limit_s) or not 0 < self.time_limit_s <= 1e6:
            raise ConfigError(f"time_limit_s = {brief(self.time_limit_s)}: seconds, more than 0 and at most 1e6")
        for name in ("goal_tolerance_m", "success_tolerance_m"):
            if not _number(getattr(self, name)) or not getattr(self, name) > 0:
                raise ConfigError(f"{name} = {brief(getattr(self, name))}: must be a positive number of metres")
        for name in ("activation_range_m", "corridor_margin_m", "back_off_m", "held_s", "shim_rad", "stall_s",
                     "energy_ease_s"):
            if not _number(getattr(self, name)) or getattr(self, name) < 0:
                raise ConfigError(f"{name} = {brief(getattr(self, name))}: must be zero or a positive number")
        if self.monitor_margin_m is not None and (not _number(self.monitor_margin_m) or self.monitor_margin_m < 0):
            raise ConfigError(f"monitor_margin_m = {brief(self.monitor_margin_m)}: zero or positive metres, or null (off)")
        for name, top in (("lookahead_points", 100_000), ("progress_points", 100_000)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not (name == "progress_points" or value >= 1) \
                    or not 0 <= value <= top:
                raise ConfigError(f"{name} = {brief(value)}: a whole number of path points, up to {top}")
        if not _number(self.terrain_trust) or not 0 < self.terrain_trust < 1:
            raise ConfigError(f"terrain_trust = {brief(self.terrain_trust)}: a probability strictly between 0 and 1")
        share = self.terrain_replan_share
        if share is not None and (not _number(share) or not 0 < share <= 10):
            raise ConfigError(f"terrain_replan_share = {brief(share)}: a share of the route's energy in (0, 10], "
                              "or null (never replan on the learnt terrain)")
        for name in ("line_of_sight", "energy_yield", "learn_terrain"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"{name} = {brief(getattr(self, name))}: true or false")


def _number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
