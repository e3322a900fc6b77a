"""The navigation loop: reference path in, robot driven to the goal, run log and summary out.

Each control period (0.2 s by default): observe; with a :class:`~powerfit.nav.localize.ScanLocalizer`,
match a new scan to the map and take the pose on the map (else the robot's odometry); take the
local goal 29 path points ahead of the path point nearest the robot (thesis section 3.6), pulled
back until the chord to it keeps clear of the map's walls (never aimed across a corner); switch
the potential field on when a lidar return lies within the robot's radius plus 0.01 m of the
path still ahead — or of the chord to the local goal — *and* the nearest return is within 0.45 m
(thesis section 4.4); with a localizer and a controller that guards the mapped walls itself
(the fast profile), only returns the map does not explain count; solve the NMPC; let the
collision monitor (:mod:`powerfit.nav.monitor`) slow the move if its arc would come within
``monitor_margin_m`` of a return seen in the last two seconds (or still in the lidar's blind
zone); command the robot. A failed solve sends a stop for that period and is logged; the pose
estimate reaching the goal (5 cm), a collision, a lost localizer or the time limit ends the
run; the robot is always stopped at the end. A simulated run succeeds only on the simulator's
true pose (``success_tolerance_m``); the summary says what judged.

``avoid="replan"`` is the thesis's baseline (table 4.2): no potential field; whenever the
activation conditions hold for an obstacle the planner did not know (every lidar return within
1 m is added to the robot's map as it drives), the robot stops and plans again on that map from
where it stands — waiting, idle, for as long as planning really took. Tracking a replanned path
the local goal is pulled back until the chord to it clears the known obstacles (robot radius +
0.01 m), so that the field-free controller does not cut a corner into what it replanned round.

Recoveries, as a navigation stack's behaviour tree has them: a standstill facing away from the
local goal turns in place toward it (Nav2's rotation shim); no progress along the path for
``stall_s`` seconds, or the collision monitor holding the robot still for ``held_s``, backs the
robot off ``back_off_m`` (when nothing is behind) and replans from where it stands with what the
lidar has seen. Before that, in the NMPC's energy mode, ``energy_ease_s`` without progress (or
the monitor holding the robot for half of ``held_s``) sets the energy term aside — plain
tracking — until the robot progresses again: a corner whose turn the term prices above the
progress it buys must not become a stall. So does a lidar return within the robot's stopping
distance plus the safety guard's margin, in any direction (``energy_yield``): the term never buys
energy with clearance (near walls, as in a narrow corridor, the robot tracks plainly). The summary
counts the stalls' back-off-and-replan ``recoveries``, the shim's turns in place, ``rotations``
(each a run of periods whose step is ``rotate``), and ``energy_eased_s``.

The loop is :class:`~powerfit.nav.navigator.Navigator`, its behaviours are
:mod:`powerfit.nav.behaviours`, its log rows and summary :mod:`powerfit.nav.recorder`, the
replanner's map :mod:`powerfit.nav.replan`; this module is the entry point that composes them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from powerfit.core.choices import Avoid
from powerfit.core.errors import ConfigError
from powerfit.core.interfaces import Robot
from powerfit.core.signals import StopFlag
from powerfit.nav.behaviours import Behaviour, default_behaviours, within_stopping
from powerfit.nav.localize import ScanLocalizer
from powerfit.nav.navigator import (
    Controller,
    Navigator,
    Progress,
    collision_monitor,
    local_goal_index,
    obstacle_activation,
)
from powerfit.nav.nmpc import Mode
from powerfit.nav.recorder import RunSummary, StepKind, empty_log
from powerfit.nav.replan import Replanner
from powerfit.nav.settings import NavSettings

__all__ = ["Avoid", "NavSettings", "Progress", "Replanner", "RunResult", "RunSummary", "StepKind", "collision_monitor",
           "empty_log", "local_goal_index", "obstacle_activation", "run_navigation", "within_stopping"]


@dataclass(frozen=True)
class RunResult:
    log: pd.DataFrame
    summary: RunSummary
    replanned: list[np.ndarray] = field(default_factory=list)      # paths from each replan, in order


def run_navigation(robot: Robot, path: np.ndarray, goal: tuple[float, float], ctrl: Controller, *,
                   settings: NavSettings | None = None, avoid: Avoid | str = Avoid.potential,
                   replanner: Replanner | None = None, stop: StopFlag | None = None,
                   localizer: ScanLocalizer | None = None, unmapped_only: bool | None = None,
                   more_behaviours: Sequence[Behaviour] = (), progress: Progress | None = None) -> RunResult:
    """Drive ``robot`` along ``path`` to ``goal``; the run's log and summary.

    ``localizer``: the robot's pose on the map, each scan matched against it (None: the robot's
    own pose, i.e. its odometry). With a localizer and ``unmapped_only`` the obstacle term
    reacts only to returns the map does not explain; by default it does so when the controller
    has its own clearance guard for the mapped walls (the fast profile), and reacts to every
    return otherwise (the thesis profile keeps the thesis's rule). A simulated run succeeds only when the
    simulator's true pose ends within ``success_tolerance_m`` of the goal, without collision.

    ``more_behaviours``: behaviours run before the defaults each period (the terrain learner).
    ``progress``: called each period with the robot's clock, its distance to the goal and the
    energy its battery sensor measured so far.
    ``stop``: the flag of :func:`powerfit.core.signals.stop_on_signals`; when a signal arrives
    (even one a solver swallowed) the run ends within the control period with status
    ``interrupted``, the robot stopped, and the log and summary of what was driven.
    """
    if avoid not in tuple(Avoid):
        raise ConfigError(f"--avoid {avoid!r}: choose {', '.join(Avoid)}")
    energy_mode = bool(ctrl.uses_power and ctrl.s.mode is Mode.energy)
    behaviours = [*more_behaviours, *default_behaviours(Avoid(avoid), replanner=replanner, energy_mode=energy_mode)]
    nav = Navigator(robot, ctrl, settings=settings, avoid=Avoid(avoid), replanner=replanner, stop=stop,
                    localizer=localizer, unmapped_only=unmapped_only, behaviours=behaviours, progress=progress)
    log, summary = nav.run(path, goal)
    return RunResult(log, summary, nav.replanned)
