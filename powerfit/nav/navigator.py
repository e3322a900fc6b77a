"""The navigator: one loop state, a controller, and behaviours composed around it.

Each control period :class:`Navigator` observes the robot; with a
:class:`~powerfit.nav.localize.ScanLocalizer` it matches a new scan to the map and takes the pose
on the map (else the robot's own); it ends the run at the goal, on a collision or at the time
limit; it takes the local goal (:func:`local_goal_index`), switches the potential field on where
a return meets the path ahead (:func:`obstacle_activation`) and grows the replanner's map; then
its behaviours (:mod:`powerfit.nav.behaviours`) may take the period over (a recovery) or shape
the solve, the NMPC solves, the behaviours after the solve may replace the move, the collision
monitor may slow it, and the robot is commanded. The :class:`~powerfit.nav.recorder.Recorder`
keeps one step a period and makes the log and the summary.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pandas as pd
from scipy.spatial.distance import cdist

from powerfit.core.errors import ConfigError
from powerfit.core.interfaces import Observation, Robot
from powerfit.core.robot import RobotDescription
from powerfit.core.signals import StopFlag
from powerfit.nav.behaviours import Behaviour, Period, Phase, Stuck, default_behaviours
from powerfit.nav.localize import LostError, ScanLocalizer
from powerfit.nav.monitor import CollisionMonitor, MonitorSettings
from powerfit.nav.nmpc import Mode, NMPCSettings, guard_points
from powerfit.nav.recorder import Recorder, RunSummary, Step, StepKind
from powerfit.nav.replan import Replanner
from powerfit.nav.settings import NavSettings
from powerfit.nav.shooting import Solution

__all__ = ["Controller", "LoopState", "Navigator", "Progress", "collision_monitor", "local_goal_index", "obstacle_activation"]


class Controller(Protocol):
    """What the navigator needs of its controller (:class:`~powerfit.nav.nmpc.NMPC`)."""

    s: NMPCSettings
    uses_power: bool

    def solve(self, state: np.ndarray, goal: np.ndarray, *, voltage_v: float, wheel_limit_radps: float | None = None,
              obstacle: np.ndarray | None = None, active: bool = False, u_prev: tuple[float, float] = (0.0, 0.0),
              guard: np.ndarray | None = None, energy_scale: float = 1.0) -> Solution: ...

    def predicted_power(self, u: tuple[float, float], before: tuple[float, float], soc: float,
                        voltage_v: float) -> float: ...


@dataclass
class LoopState:
    """What the loop carries from one period to the next."""

    path: np.ndarray                      # the reference path being tracked
    last: int = 0                         # the nearest path point so far (never goes back)
    best: int = 0                         # the furthest path point reached, for progress
    t_progress: float = 0.0               # when the robot last progressed
    held_s: float = 0.0                   # how long the monitor has held the robot at a standstill
    u: tuple[float, float] = (0.0, 0.0)   # the last command
    scan_seq: int = -2                    # the last scan matched
    scan: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))    # its returns on the map
    react: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))   # the returns the field reacts to
    loc_ms: float = float("nan")          # the last scan match's time, until a step logs it
    field_off_until: int = -1             # the potential field is set aside until this path point
    status: str = "timeout"
    error: str | None = None

    def restart(self, path: np.ndarray, t_s: float) -> None:
        """A new path, tracked from its start, from standing still at ``t_s``."""
        self.path, self.u, self.last, self.best, self.t_progress, self.held_s = path, (0.0, 0.0), 0, 0, t_s, 0.0
        self.field_off_until = -1


def local_goal_index(path: np.ndarray, xy: np.ndarray, last: int, lookahead: int) -> tuple[int, int]:
    """(nearest index at or after ``last``, local-goal index ``lookahead`` points further)."""
    window = path[last:]
    near = last + int(np.argmin(np.linalg.norm(window - xy, axis=1)))
    return near, min(near + lookahead, len(path) - 1)


def obstacle_activation(scan_xy: np.ndarray, xy: np.ndarray, path_ahead: np.ndarray, s: NavSettings,
                        corridor_m: float) -> tuple[bool, np.ndarray | None, float]:
    """(active, nearest return, its distance): on when a return lies within ``corridor_m`` of the
    path ahead and is close."""
    if scan_xy.size == 0:
        return False, None, float("inf")
    d = np.linalg.norm(scan_xy - xy, axis=1)
    k = int(np.argmin(d))
    if d[k] > s.activation_range_m or path_ahead.size == 0:
        return False, scan_xy[k], float(d[k])
    near = scan_xy[d <= 1.0]
    ahead = path_ahead[np.linalg.norm(path_ahead - xy, axis=1) <= 1.0 + corridor_m]   # the rest cannot meet them
    if not len(near) or not len(ahead):
        return False, scan_xy[k], float(d[k])
    meets = bool((cdist(near, ahead, "sqeuclidean") <= corridor_m ** 2).any())
    return meets, scan_xy[k], float(d[k])


def collision_monitor(platform: RobotDescription, ctrl: NMPCSettings, s: NavSettings) -> CollisionMonitor | None:
    """The collision monitor for this robot description and controller (None when
    ``monitor_margin_m`` is None). It remembers the returns as far as its longest check reaches: a
    period at top speed, the stop after it and the body (0.6 m at the least, the TurtleBot3's; a
    Husky at 1 m/s needs 1.3 m)."""
    if s.monitor_margin_m is None:
        return None
    geo, sensors = platform.geometry, platform.sensors
    v, a = ctrl.v_max_mps, ctrl.accel_max_mps2
    reach = geo.robot_radius_m + s.monitor_margin_m + v * (s.control_period_s + v / (2 * a))
    return CollisionMonitor(MonitorSettings(radius_m=geo.robot_radius_m, margin_m=s.monitor_margin_m,
                                            decel_mps2=a, blind_m=sensors.lidar_range_min_m,
                                            memory_reach_m=max(0.6, reach)))


#: what a navigator reports each period: the robot's clock (s), its distance to the goal (m) and the
#: energy its battery sensor measured so far (J)
Progress = Callable[[float, float, float], None]


class Navigator:
    """Drives a robot along a reference path to a goal (see the module docstring).

    ``localizer``: the robot's pose on the map, each scan matched against it (None: the robot's
    own pose). With a localizer and ``unmapped_only`` the obstacle term reacts only to returns
    the map does not explain; by default it does so when the controller has its own clearance
    guard for the mapped walls (the fast profile). ``stop``: the flag of
    :func:`powerfit.core.signals.stop_on_signals`; a signal ends the run within the period.
    ``behaviours``: default :func:`~powerfit.nav.behaviours.default_behaviours`.
    """

    def __init__(self, robot: Robot, ctrl: Controller, *, settings: NavSettings | None = None,
                 avoid: str = "potential", replanner: Replanner | None = None, stop: StopFlag | None = None,
                 localizer: ScanLocalizer | None = None, unmapped_only: bool | None = None,
                 behaviours: list[Behaviour] | None = None, progress: Progress | None = None) -> None:
        s = self.settings = settings or NavSettings()
        if not (s.held_s > 0 and s.back_off_m >= 0 and s.success_tolerance_m > 0):
            raise ConfigError("nav settings: held_s and success_tolerance_m must be > 0, back_off_m >= 0")
        if avoid == "replan" and replanner is None:
            raise ConfigError("avoid='replan' needs a Replanner (the map the robot knows)")
        if ctrl.s.control_period_s is not None and abs(ctrl.s.control_period_s - s.control_period_s) > 1e-9:
            raise ConfigError(f"the controller assumes a {ctrl.s.control_period_s} s control period; the loop runs at "
                              f"{s.control_period_s} s")
        self.robot, self.ctrl, self.avoid, self.replanner, self.stop_flag = robot, ctrl, avoid, replanner, stop
        self.localizer, self.progress = localizer, progress
        self.unmapped_only = ctrl.s.w_clear > 0 if unmapped_only is None else unmapped_only
        energy_mode = bool(ctrl.uses_power and ctrl.s.mode is Mode.energy)
        self.behaviours = behaviours if behaviours is not None else \
            default_behaviours(avoid, replanner=replanner, energy_mode=energy_mode)
        platform = robot.description
        self.corridor_m = platform.geometry.robot_radius_m + s.corridor_margin_m
        self.monitor = collision_monitor(platform, ctrl.s, s)
        self.recorder = Recorder(s.control_period_s)
        self.replanned: list[np.ndarray] = []
        self.state = LoopState(np.zeros((1, 2)))
        self.goal_xy = np.zeros(2)

    def pose_of(self, ob: Observation) -> np.ndarray:
        """The pose the loop uses: on the map, or the robot's own (odometry) without a localizer."""
        loc = self.localizer
        return loc.pose((ob.x, ob.y, ob.theta)) if loc is not None else np.array([ob.x, ob.y, ob.theta])

    def run(self, path: np.ndarray, goal: tuple[float, float]) -> tuple[pd.DataFrame, RunSummary]:
        """Drive to ``goal`` along ``path``; the run log and summary. The robot is always stopped
        at the end."""
        st = self.state = LoopState(path)
        self.goal_xy = np.asarray(goal, float)
        self.recorder = Recorder(self.settings.control_period_s)
        self.replanned = []
        stop = self.stop_flag
        energy_j = 0.0                    # what the robot's own battery sensor measured so far
        try:
            while True:
                if stop is not None and stop.raised:
                    st.status = "interrupted"
                    break
                period = self._observe()
                if period is None or not self._act(period):
                    break
                if self.progress is not None:
                    ob = period.ob
                    energy_j += ob.voltage_v * ob.current_a * self.settings.control_period_s
                    self.progress(ob.t_s, float(np.hypot(*(period.xy - self.goal_xy))), energy_j)
        except LostError as err:          # stop, keep the log, say why
            st.status, st.error = "lost", str(err)
        except Stuck as err:              # the recoveries ran out at one place
            st.status, st.error = "stuck", str(err)
        except KeyboardInterrupt:
            if stop is None:              # no one asked for the run so far: the caller's Ctrl-C, as usual
                raise
            st.status = "interrupted"
        except Exception:
            if stop is None or not stop.raised:
                raise
            st.status = "interrupted"     # the signal surfaced through a library as another error (CasADi, numpy)
        finally:
            self.robot.stop()
        log = self.recorder.log()
        summary = self.recorder.summary(
            log, self.robot, st.status, st.error, self.goal_xy, success_tolerance_m=self.settings.success_tolerance_m,
            localization="scan" if self.localizer is not None else self.robot.localization,
            localization_ms=self.localizer.ms if self.localizer is not None else [])
        rp = self.replanner
        summary["replans"] = rp.count if rp is not None else 0
        summary["replan_s"] = rp.plan_s if rp is not None else 0.0
        summary["monitor_limited"] = self.monitor.limited if self.monitor is not None else 0
        return log, summary

    def _localize(self, ob: Observation) -> None:
        """Match a new scan to the map, once, and keep its returns on the map."""
        st, loc = self.state, self.localizer
        if loc is None:
            st.scan = st.react = ob.scan_xy
            return
        if not loc.anchored:                  # the start pose is where odometry stands now
            loc.anchor((ob.x, ob.y, ob.theta))
        if ob.scan_seq != st.scan_seq or ob.scan_seq < 0:   # a new scan: matched and placed once
            t_loc = time.perf_counter()
            loc.correct(ob.scan_xy, ob.scan_pose or (ob.x, ob.y, ob.theta))
            st.loc_ms = (time.perf_counter() - t_loc) * 1e3
            st.scan_seq = ob.scan_seq
            st.scan = loc.to_map(ob.scan_xy) if ob.scan_xy.size else ob.scan_xy
            st.react = loc.unexplained(st.scan) if self.unmapped_only else st.scan

    def _observe(self) -> Period | None:
        """This period's observation, pose, local goal and obstacle; None when the run ends here."""
        s, st, robot = self.settings, self.state, self.robot
        ob = robot.observe()
        self._localize(ob)
        pose = self.pose_of(ob)
        xy = pose[:2]
        if self.monitor is not None:
            self.monitor.observe(ob.t_s, st.scan, xy)
        if np.linalg.norm(xy - self.goal_xy) <= s.goal_tolerance_m:
            st.status = "reached"
            return None
        truth = robot.truth()
        if truth is not None and truth.collided:
            st.status = "collision"
            return None
        if ob.t_s >= s.time_limit_s:
            return None
        path = st.path
        st.last, gi = local_goal_index(path, xy, st.last, s.lookahead_points)
        # the path still ahead, plus the chord the NMPC will actually drive toward the local goal
        chord = xy + np.linspace(0.0, 1.0, 15)[:, None] * (path[gi] - xy)
        active, obs, d_obs = obstacle_activation(st.react, xy, np.vstack([path[st.last:], chord]), s, self.corridor_m)
        if st.last >= st.best + s.progress_points:
            st.best, st.t_progress = st.last, ob.t_s
        blocked = False
        if self.replanner is not None:
            blocked = self.replanner.update(st.react, xy, path[st.last:], activation_range_m=s.activation_range_m,
                                            corridor_margin_m=s.corridor_margin_m, check=self.avoid == "replan")
        return Period(ob, truth, pose, st.scan, gi, active, obs, d_obs, blocked)

    def _aim(self, period: Period) -> None:
        """Pull the local goal back until the chord to it keeps clear: of what is known (replanning,
        without the field), or of the map's walls (never aimed across a corner)."""
        st, rp, xy = self.state, self.replanner, period.xy
        if rp is None:
            return
        if self.avoid == "replan" or st.last < st.field_off_until:    # no field: a chord clear of what is known
            while period.goal_index > st.last + 1 and not rp.chord_free(xy, st.path[period.goal_index]):
                period.goal_index -= 1
            period.active = False
        elif self.settings.line_of_sight:
            while period.goal_index > st.last + 1 and not rp.in_sight(xy, st.path[period.goal_index]):
                period.goal_index -= 1

    def _act(self, period: Period) -> bool:
        """Run the behaviours, solve, command; False when the run ends (a signal during the solve)."""
        s, st, ctrl, ob = self.settings, self.state, self.ctrl, period.ob
        for b in self.behaviours:
            if b.phase is Phase.before_solve and b.act(self, period):
                return True
        self._aim(period)
        limit = float(self.robot.description.limits.wheel_limit(ob.voltage_v))
        pose, xy = period.pose, period.xy
        with self.stop_flag.deferred() if self.stop_flag is not None else contextlib.nullcontext():
            sol = ctrl.solve(np.array([pose[0], pose[1], pose[2], ob.soc]), st.path[period.goal_index],
                             obstacle=period.obstacle, active=period.active, wheel_limit_radps=limit,
                             voltage_v=ob.voltage_v, u_prev=st.u,
                             guard=guard_points(period.scan, xy, ctrl.s.guard_points) if ctrl.s.w_clear > 0 else None,
                             energy_scale=period.energy_scale)
        if self.stop_flag is not None and self.stop_flag.raised:   # a signal during the solve: stop, do not move
            st.status = "interrupted"
            return False
        prev = st.u
        period.sol, period.u = sol, (sol.v_mps, sol.omega_radps)
        for b in self.behaviours:
            if b.phase is Phase.after_solve:
                b.act(self, period)
        limited = False
        if self.monitor is not None:
            v_safe, limited = self.monitor.limit(pose, period.u[0], period.u[1], s.control_period_s)
            st.held_s = st.held_s + s.control_period_s if limited and v_safe == 0.0 and period.u[0] > 0 else 0.0
            period.u = (v_safe, period.u[1])
        u = st.u = period.u
        self.robot.command(*u, s.control_period_s)
        after = self.robot.truth()
        # the solve already evaluated the power model on the move it returns; a stop, a cut move or
        # another behaviour's move is evaluated here
        predicted = (sol.first_aux if sol.success and ctrl.uses_power and not limited and period.kind is StepKind.drive
                     else ctrl.predicted_power(u, prev, ob.soc, ob.voltage_v))
        loc = self.localizer
        self.recorder.add(Step(period.kind, ob, pose, u, st.path[period.goal_index], period.truth, sol, sol.solve_ms,
                               sol.success, period.active, period.nearest_m,
                               after.step_power_w if after is not None else float("nan"), predicted, limited,
                               loc.confidence if loc is not None else float("nan"), st.loc_ms))
        st.loc_ms = float("nan")
        return True
