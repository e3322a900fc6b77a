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
(each a run of periods the log names "rotate to path"), and ``energy_eased_s``.
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass, field
from typing import Any, TypedDict

import numpy as np
import pandas as pd
from scipy.spatial.distance import cdist

from powerfit.core import columns as C
from powerfit.core.choices import Avoid
from powerfit.core.errors import ConfigError, PlanningError
from powerfit.core.interfaces import Observation, Robot, TruthSample
from powerfit.core.maps import OccupancyMap
from powerfit.core.robot import RobotDescription
from powerfit.core.signals import StopFlag
from powerfit.nav.localize import LostError, ScanLocalizer
from powerfit.nav.monitor import CollisionMonitor, MonitorSettings
from powerfit.nav.nmpc import NMPC, guard_points
from powerfit.nav.planning import (
    CHECK_INFLATION_M,
    REFERENCE_ITERATIONS,
    Grid,
    Planner,
    inflate,
    plan_path,
    reference_inflation_m,
    segment_free,
)

__all__ = ["Avoid", "NavSettings", "Replanner", "RunResult", "RunSummary", "local_goal_index", "obstacle_activation", "run_navigation"]

BACK_OFF_MPS = 0.05                 # the stall recovery's reversing speed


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


def _within_stopping(scan: np.ndarray, xy: np.ndarray, v_mps: float, radius_m: float, ctrl: Any) -> bool:
    """Whether a lidar return lies within the robot's stopping distance at ``v_mps`` (at the
    controller's acceleration limit) plus its safety guard's margin, from the robot's edge, in any
    direction: a robot turning a corner sweeps its side into what lies beside it (a forward strip
    alone let a Husky turning in a maze clip a wall's end)."""
    if not len(scan):
        return False
    reach = radius_m + v_mps**2 / (2.0 * max(ctrl.accel_max_mps2, 1e-6)) + ctrl.clearance_margin_m
    return bool(np.min(np.sum((scan - xy) ** 2, axis=1)) < reach**2)


def collision_monitor(params: RobotDescription, ctrl: Any, s: NavSettings) -> CollisionMonitor | None:
    """The collision monitor for this robot and controller (None when ``monitor_margin_m`` is None).
    It remembers the returns as far as its longest check reaches: a period at top speed, the stop
    after it and the body (0.6 m at the least, the TurtleBot3's; a Husky at 1 m/s needs 1.3 m)."""
    if s.monitor_margin_m is None:
        return None
    v, a = ctrl.v_max_mps, ctrl.accel_max_mps2
    reach = params.geometry.robot_radius_m + s.monitor_margin_m + v * (s.control_period_s + v / (2 * a))
    return CollisionMonitor(MonitorSettings(radius_m=params.geometry.robot_radius_m, margin_m=s.monitor_margin_m,
                                            decel_mps2=a, blind_m=params.sensors.lidar_range_min_m,
                                            memory_reach_m=max(0.6, reach)))


class Replanner:
    """The map the robot knows, grown by what its lidar shows, and RRT* on it."""

    def __init__(self, known: OccupancyMap, platform: RobotDescription, *, inflation_m: float | None = None,
                 iterations: int = REFERENCE_ITERATIONS, seed: int = 0, planner: Planner | str = Planner.rrtstar,
                 reach_m: float = 1.0) -> None:
        self.known, self.iterations, self.seed, self.planner = known, iterations, seed, planner
        self.inflation_m = inflation_m if inflation_m is not None else reference_inflation_m(platform)
        self.check_m = platform.geometry.robot_radius_m + CHECK_INFLATION_M
        self.corridor_m = platform.geometry.robot_radius_m
        self.sight_m = max(self.check_m, self.inflation_m - 0.015)
        self._sight_grids: tuple[Grid, ...] | None = None
        self.reach_m = reach_m
        self.seen = np.zeros(known.shape, bool)
        self._known_occupied = known.occupied
        self._check_grid: Grid | None = Grid(inflate(known, self.check_m), known)
        self._cell_grid = self._check_grid              # cell lookup: the same geometry throughout
        self.count = 0
        self.plan_s = 0.0

    def _cells(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rr, cc = self._cell_grid.cell(pts)
        ok = (rr >= 0) & (rr < self.seen.shape[0]) & (cc >= 0) & (cc < self.seen.shape[1])
        return rr[ok], cc[ok]

    def update(self, scan_xy: np.ndarray, xy: np.ndarray, path_ahead: np.ndarray, s: NavSettings, *,
               check: bool = True) -> bool:
        """Add what the lidar shows within ``reach_m`` to the map; does an obstacle the planner did not
        know lie in the corridor of the path ahead and within the activation range? (``check=False``:
        only grow the map — the potential field's stall recovery needs the map, not the answer.)"""
        if scan_xy.size:
            rr, cc = self._cells(scan_xy[np.linalg.norm(scan_xy - xy, axis=1) <= self.reach_m])
            fresh = ~self._known_occupied[rr, cc] & ~self.seen[rr, cc]
            if fresh.any():
                self.seen[rr[fresh], cc[fresh]] = True
                self._check_grid = None                 # inflated again when a check needs it
        if not check or path_ahead.size == 0 or not self.seen.any():
            return False
        rows, cols = np.nonzero(self.seen)
        m = self.known
        pts = np.column_stack([m.origin[0] + (cols + 0.5) * m.resolution_m, m.origin[1] + (rows + 0.5) * m.resolution_m])
        pts = pts[np.linalg.norm(pts - xy, axis=1) <= s.activation_range_m]
        if not len(pts):
            return False
        return bool((cdist(pts, path_ahead, "sqeuclidean") <= (self.corridor_m + s.corridor_margin_m) ** 2).any())

    def map(self) -> OccupancyMap:
        prob = np.where(self.seen, 1.0, self.known.prob)
        return OccupancyMap(prob, self.known.resolution_m, self.known.origin, self.known.occupied_thresh,
                            self.known.free_thresh)

    def replan(self, xy: np.ndarray, goal: tuple[float, float]) -> np.ndarray:
        """Plan from ``xy`` on the map with what was seen; from inside the new margin, plan with the check margin."""
        m = self.map()
        self.count += 1
        # each replan its own samples, the same ones whichever process or run came before
        seed = int(np.random.SeedSequence([self.seed % 2**32, self.count]).generate_state(1)[0])
        t = time.perf_counter()
        try:
            try:
                res = plan_path(m, (float(xy[0]), float(xy[1])), goal, planner=self.planner, iterations=self.iterations,
                                seed=seed, inflation_m=self.inflation_m, free_start_m=self.check_m)
            except PlanningError:
                res = plan_path(m, (float(xy[0]), float(xy[1])), goal, planner=self.planner, iterations=self.iterations,
                                seed=seed, inflation_m=self.check_m, free_start_m=self.check_m)
        finally:
            self.plan_s += time.perf_counter() - t
        return res.path

    @property
    def _check(self) -> Grid:
        """The map with what was seen, inflated by the check margin (rebuilt after new cells)."""
        if self._check_grid is None:
            m = self.map()
            self._check_grid = Grid(inflate(m, self.check_m), m)
        return self._check_grid

    def chord_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        return segment_free(self._check, a, b)

    def in_sight(self, a: np.ndarray, b: np.ndarray) -> bool:
        """The chord a→b keeps ``sight_m`` from the *map's* obstacles (a little inside the reference
        path's margin), so a local goal round a wall's corner is not aimed through it. What only
        the lidar has shown is left to the obstacle term, which steers round it toward a goal
        beyond it."""
        if self._sight_grids is None:
            self._sight_grids = tuple(Grid(inflate(self.known, r, unknown_is_occupied=False), self.known)
                                      for r in (self.sight_m, self.check_m))
        for grid in self._sight_grids:                       # a robot inside the margin: the thinner one
            if grid.free(np.asarray(a, float))[()]:
                return segment_free(grid, a, b)
        return True                                          # against a wall: the monitor has the say


class RunSummary(TypedDict, total=False):
    """What one drive did (``summary.json``). In simulation the energy, path and clearance are the
    simulator's truth; on a real robot what its odometry and battery topic report."""

    success: bool                     # simulation: judged on the true pose (see judged_by)
    status: str                       # reached, missed (believed reached, truly not), collision, timeout, lost, interrupted
    error: str                        # why the run ended early (lost)
    judged_by: str                    # "simulator truth" or the robot's estimate that decided success
    localization: str                 # scan (matched to the map), tf (a localizer's map->odom), odom
    localization_ms_median: float
    true_goal_error_m: float          # simulation: the true pose's final distance to the goal
    odometry_drift_m: float           # simulation: odometry's final distance from the true pose
    localization_error_median_m: float
    localization_error_max_m: float
    collisions: int
    time_s: float                     # robot time
    wall_s: float
    energy_j: float
    path_length_m: float
    min_clearance_m: float
    sensor_holds: int                 # real robots: periods held for stale sensors
    solve_ms_median: float
    solve_ms_p95: float
    failed_solves: int
    oa_active_fraction: float
    compute_s: float
    replans: int
    replan_s: float
    recoveries: int                   # stalls: backed off and replanned
    rotations: int                    # standstills facing away from the local goal: turned in place toward it
    energy_eased_s: float             # energy mode: seconds its term was set aside for want of progress
    monitor_limited: int


@dataclass(frozen=True)
class RunResult:
    log: pd.DataFrame
    summary: RunSummary
    replanned: list[np.ndarray] = field(default_factory=list)      # paths from each replan, in order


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


def run_navigation(robot: Robot, path: np.ndarray, goal: tuple[float, float], ctrl: NMPC, *,
                   settings: NavSettings | None = None, avoid: str = "potential",
                   replanner: Replanner | None = None, stop: StopFlag | None = None,
                   localizer: ScanLocalizer | None = None, unmapped_only: bool | None = None) -> RunResult:
    """Drive ``robot`` along ``path`` to ``goal``; the run's log and summary.

    ``localizer``: the robot's pose on the map, each scan matched against it (None: the robot's
    own pose, i.e. its odometry). With a localizer and ``unmapped_only`` the obstacle term
    reacts only to returns the map does not explain; by default it does so when the controller
    has its own clearance guard for the mapped walls (the fast profile), and reacts to every
    return otherwise (the thesis profile keeps the thesis's rule). A simulated run succeeds only when the
    simulator's true pose ends within ``success_tolerance_m`` of the goal, without collision.

    ``stop``: the flag of :func:`powerfit.core.signals.stop_on_signals`; when a signal arrives
    (even one a solver swallowed) the run ends within the control period with status
    ``interrupted``, the robot stopped, and the log and summary of what was driven.
    """
    s = settings or NavSettings()
    if not (s.held_s > 0 and s.back_off_m >= 0 and s.success_tolerance_m > 0):
        raise ConfigError("nav settings: held_s and success_tolerance_m must be > 0, back_off_m >= 0")
    if unmapped_only is None:
        unmapped_only = ctrl.s.w_clear > 0
    if avoid not in tuple(Avoid):
        raise ConfigError(f"--avoid {avoid!r}: choose {', '.join(Avoid)}")
    if avoid == "replan" and replanner is None:
        raise ConfigError("avoid='replan' needs a Replanner (the map the robot knows)")
    if ctrl.s.control_period_s is not None and abs(ctrl.s.control_period_s - s.control_period_s) > 1e-9:
        raise ConfigError(f"the controller assumes a {ctrl.s.control_period_s} s control period; the loop runs at "
                          f"{s.control_period_s} s")
    rows: list[dict[str, Any]] = []
    replanned: list[np.ndarray] = []
    goal_xy = np.asarray(goal, float)
    last, u = 0, (0.0, 0.0)
    best, t_progress, recoveries = 0, 0.0, 0          # progress along the path, for the stall recovery
    t_wall = time.perf_counter()
    status = "timeout"
    error: str | None = None
    scan_seq, loc_ms = -2, float("nan")
    scan = react = np.zeros((0, 2))                 # the latest scan on the map; the returns it does not explain
    held = 0.0                                      # how long the monitor has held the robot at a standstill
    eased_s = 0.0                                   # energy mode: time with its term set aside (no progress)
    energy_mode = bool(ctrl.uses_power and ctrl.s.mode == "energy")
    params = robot.description
    corridor_m = params.geometry.robot_radius_m + s.corridor_margin_m
    monitor = collision_monitor(params, ctrl.s, s)
    try:
        while True:
            if stop is not None and stop.raised:
                status = "interrupted"
                break
            ob = robot.observe()
            if localizer is not None:
                if not localizer.anchored:                  # the start pose is where odometry stands now
                    localizer.anchor((ob.x, ob.y, ob.theta))
                if ob.scan_seq != scan_seq or ob.scan_seq < 0:   # a new scan: matched and placed once
                    t_loc = time.perf_counter()
                    localizer.correct(ob.scan_xy, ob.scan_pose or (ob.x, ob.y, ob.theta))
                    loc_ms = (time.perf_counter() - t_loc) * 1e3
                    scan_seq = ob.scan_seq
                    scan = localizer.to_map(ob.scan_xy) if ob.scan_xy.size else ob.scan_xy
                    react = localizer.unexplained(scan) if unmapped_only else scan
            else:
                scan = react = ob.scan_xy
            pose = _pose(ob, localizer)
            xy = pose[:2]
            if monitor is not None:
                monitor.observe(ob.t_s, scan, xy)
            if np.linalg.norm(xy - goal_xy) <= s.goal_tolerance_m:
                status = "reached"
                break
            truth = robot.truth()
            if truth is not None and truth.collided:
                status = "collision"
                break
            if ob.t_s >= s.time_limit_s:
                break
            last, gi = local_goal_index(path, xy, last, s.lookahead_points)
            # the path still ahead, plus the chord the NMPC will actually drive toward the local goal
            chord = xy + np.linspace(0.0, 1.0, 15)[:, None] * (path[gi] - xy)
            active, obs, d_obs = obstacle_activation(react, xy, np.vstack([path[last:], chord]), s, corridor_m)
            if last >= best + s.progress_points:
                best, t_progress = last, ob.t_s
            blocked = (replanner.update(react, xy, path[last:], s, check=avoid == "replan")
                       if replanner is not None else False)
            stalled = (avoid == "potential" and replanner is not None and s.stall_s > 0
                       and (ob.t_s - t_progress > s.stall_s or held >= s.held_s))
            if replanner is not None and ((avoid == "replan" and blocked) or stalled):
                robot.stop()
                if stalled:                 # back off first (Nav2's BackUp), then plan from where it stands
                    backed = _back_off(robot, scan, pose, params.geometry.robot_radius_m, s)
                    if backed:              # logged like any command: its energy counts in the run's prediction
                        rows.append(_row(ob, pose, (-BACK_OFF_MPS, 0.0), None, False, d_obs, path[gi], 0.0,
                                         "back off", True, truth=truth))
                        ob, truth = robot.observe(), robot.truth()
                        pose = _pose(ob, localizer)
                        xy = pose[:2]
                t_plan = replanner.plan_s
                try:
                    path = replanner.replan(xy, (float(goal_xy[0]), float(goal_xy[1])))
                except PlanningError:
                    if not stalled:
                        raise
                    t_progress, held = ob.t_s, 0.0           # no way round from here: keep trying the field
                    robot.command(0.0, 0.0, s.control_period_s)
                    continue
                replanned.append(path)
                recoveries += stalled
                waited = replanner.plan_s - t_plan
                robot.command(0.0, 0.0, waited)          # the robot waits while RRT* runs
                u, last, best, t_progress, held = (0.0, 0.0), 0, 0, ob.t_s + waited, 0.0
                rows.append(_row(ob, pose, (0.0, 0.0), None, False, d_obs, path[0], waited * 1e3,
                                 "recovery replan" if stalled else "replanned", True, truth=truth))
                continue
            if replanner is not None and avoid == "replan":
                while gi > last + 1 and not replanner.chord_free(xy, path[gi]):
                    gi -= 1
            elif replanner is not None and s.line_of_sight:
                while gi > last + 1 and not replanner.in_sight(xy, path[gi]):     # never across a corner
                    gi -= 1
            if avoid == "replan":
                active = False
            limit = float(params.limits.wheel_limit(ob.voltage_v))
            # a corner the energy term will not turn (its price of a turn against the progress it buys)
            # must not end in a stall: without progress it gives way to plain tracking until there is
            eased = s.energy_ease_s > 0 and (ob.t_s - t_progress > s.energy_ease_s or held >= s.held_s / 2)
            # nor may it buy its saving with clearance: a return within the robot's stopping distance
            # leaves the turn to plain tracking (a skid-steer's energy term prices a 0.05 rad/s
            # correction at 11 % of its power, so it would rather turn late)
            if s.energy_yield and not eased and energy_mode:
                eased = _within_stopping(scan, xy, max(abs(u[0]), abs(ob.v_mps)), params.geometry.robot_radius_m,
                                         ctrl.s)
            with stop.deferred() if stop is not None else contextlib.nullcontext():
                sol = ctrl.solve(np.array([pose[0], pose[1], pose[2], ob.soc]), path[gi], obstacle=obs, active=active,
                                 wheel_limit_radps=limit, voltage_v=ob.voltage_v, u_prev=u,
                                 guard=guard_points(scan, xy, ctrl.s.guard_points) if ctrl.s.w_clear > 0 else None,
                                 energy_scale=0.0 if eased else 1.0)
            eased_s += s.control_period_s if eased and energy_mode else 0.0
            if stop is not None and stop.raised:         # a signal during the solve: stop, do not move
                status = "interrupted"
                break
            prev, u = u, (sol.v_mps, sol.omega_radps)
            spun = _rotate_shim(u, pose, path[gi], ctrl.s.omega_max_radps, s) if sol.success else None
            if spun is not None:        # a standstill facing away from the local goal: turn toward it
                u = spun
            limited = False
            if monitor is not None:
                v_safe, limited = monitor.limit(pose, u[0], u[1], s.control_period_s)
                held = held + s.control_period_s if limited and v_safe == 0.0 and u[0] > 0 else 0.0
                u = (v_safe, u[1])
            robot.command(*u, s.control_period_s)
            after = robot.truth()
            true_p = after.step_power_w if after is not None else float("nan")
            # the solve already evaluated the power model on the move it returns; a stop or a cut move is
            # evaluated here
            predicted = (sol.first_aux if sol.success and ctrl.uses_power and not limited and spun is None
                         else ctrl.predicted_power(u, prev, ob.soc, ob.voltage_v))
            rows.append(_row(ob, pose, u, sol, active, d_obs, path[gi], sol.solve_ms,
                             sol.status if spun is None else "rotate to path", sol.success, true_p,
                             predicted, limited, truth=truth, confidence=localizer.confidence if localizer else np.nan,
                             loc_ms=loc_ms))
            loc_ms = float("nan")
    except LostError as err:          # stop, keep the log, say why
        status, error = "lost", str(err)
    except KeyboardInterrupt:
        if stop is None:              # no one asked for the run so far: the caller's Ctrl-C, as usual
            raise
        status = "interrupted"
    except Exception:
        if stop is None or not stop.raised:
            raise
        status = "interrupted"     # the signal surfaced through a library as another error (CasADi, numpy)
    finally:
        robot.stop()
    log = pd.DataFrame(rows)
    run_truth = robot.run_truth()
    summary: RunSummary = {"success": False, "status": status,
                           "collisions": run_truth.collisions if run_truth is not None else 0,
                           "time_s": float(log["t_s"].iloc[-1] + s.control_period_s) if len(log) else 0.0,
                           "wall_s": time.perf_counter() - t_wall,
                           "localization": "scan" if localizer is not None else getattr(robot, "localization", "odom")}
    if error is not None:
        summary["error"] = error
    _judge(summary, robot, log, goal_xy, s, localizer)
    if run_truth is not None:
        summary["energy_j"] = run_truth.energy_j
        summary["path_length_m"] = run_truth.path_length_m
        summary["min_clearance_m"] = run_truth.min_clearance_m
    elif len(log):                 # a real robot: what its odometry and battery topic tell
        summary["energy_j"] = float(robot.energy_j)
        xy = log[["x", "y"]].to_numpy()
        summary["path_length_m"] = float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
        summary["min_clearance_m"] = float("nan")
        summary["sensor_holds"] = int(getattr(robot, "holds", 0))
    if len(log):
        solves = log[~log["solver_status"].isin(["replanned", "recovery replan", "back off"])]
        summary["solve_ms_median"] = float(solves["solve_ms"].median())
        summary["solve_ms_p95"] = float(solves["solve_ms"].quantile(0.95))
        summary["failed_solves"] = int((~solves["solver_ok"]).sum())
        summary["oa_active_fraction"] = float(log["oa_active"].mean())
        summary["compute_s"] = float(log["solve_ms"].sum() / 1e3)
    summary["replans"] = replanner.count if replanner is not None else 0
    summary["replan_s"] = replanner.plan_s if replanner is not None else 0.0
    summary["recoveries"] = recoveries
    summary["energy_eased_s"] = eased_s
    turning = (log["solver_status"] == "rotate to path").to_numpy(int) if len(log) else np.zeros(0, int)
    summary["rotations"] = int(np.count_nonzero(np.diff(np.r_[0, turning]) == 1))
    summary["monitor_limited"] = monitor.limited if monitor is not None else 0
    return RunResult(log, summary, replanned)


def _pose(ob: Any, localizer: ScanLocalizer | None) -> np.ndarray:
    """The pose the loop uses: on the map, or the robot's own (odometry) without a localizer."""
    return localizer.pose((ob.x, ob.y, ob.theta)) if localizer is not None else np.array([ob.x, ob.y, ob.theta])


def _rotate_shim(u: tuple[float, float], pose: np.ndarray, local_goal: np.ndarray, omega_max: float,
                 s: NavSettings) -> tuple[float, float] | None:
    """The NMPC's cost sees the heading only through the moves that follow, so facing away from
    the local goal at a standstill is a stationary point it cannot leave (any turn alone costs
    nothing more or less). There, as Nav2's RotationShimController does, turn in place toward
    the goal for one period; None when the solve moved or the goal is ahead."""
    if abs(u[0]) > 1e-3 or abs(u[1]) > 0.05:
        return None
    d = local_goal - pose[:2]
    if np.hypot(d[0], d[1]) <= s.goal_tolerance_m:
        return None
    err = (np.arctan2(d[1], d[0]) - pose[2] + np.pi) % (2 * np.pi) - np.pi
    if abs(err) < s.shim_rad:
        return None
    return 0.0, float(np.sign(err) * min(omega_max, max(0.3, abs(err))))


def _back_off(robot: Robot, scan: np.ndarray, pose: np.ndarray, radius_m: float, s: NavSettings) -> bool:
    """Reverse ``back_off_m`` slowly when nothing is behind (the lidar sees all round); True if it did."""
    if s.back_off_m <= 0:
        return False
    back = -np.array([np.cos(pose[2]), np.sin(pose[2])])
    along = np.linspace(0.0, s.back_off_m, 7)[:, None] * back + pose[:2]
    if scan.size:
        d = cdist(along, scan).min(axis=1)
        if d[1:].min() < min(d[0], radius_m + 0.02) - 1e-3:       # never closer than now, nor than 2 cm
            return False
    robot.command(-BACK_OFF_MPS, 0.0, s.back_off_m / BACK_OFF_MPS)
    robot.command(0.0, 0.0, s.control_period_s)
    return True


def _judge(summary: RunSummary, robot: Robot, log: pd.DataFrame, goal_xy: np.ndarray, s: NavSettings,
           localizer: ScanLocalizer | None) -> None:
    """Success, and how far the robot's beliefs were from the truth. In simulation the true pose
    decides; on a real robot the pose estimate the run used, and the summary says which."""
    truth = robot.truth()
    believed = summary["status"] == "reached"
    if localizer is not None and localizer.ms:
        summary["localization_ms_median"] = float(np.median(localizer.ms))
    if truth is None or not len(log):
        summary["judged_by"] = f"robot's estimate ({summary['localization']})"
        summary["success"] = believed
        return
    summary["judged_by"] = "simulator truth"
    err = float(np.hypot(truth.x - goal_xy[0], truth.y - goal_xy[1]))
    summary["true_goal_error_m"] = err
    odom = robot.observe()
    summary["odometry_drift_m"] = float(np.hypot(odom.x - truth.x, odom.y - truth.y))
    e = np.hypot(log["x"] - log["true_x"], log["y"] - log["true_y"]).to_numpy()
    e = e[np.isfinite(e)]
    if e.size:
        summary["localization_error_median_m"] = float(np.median(e))
        summary["localization_error_max_m"] = float(np.max(e))
    summary["success"] = bool(believed and err <= s.success_tolerance_m and not truth.collided)
    if truth.collided:
        summary["status"] = "collision"
    elif believed and not summary["success"]:
        summary["status"] = "missed"          # it believed it arrived; the truth says otherwise


def empty_log() -> pd.DataFrame:
    """A run log with no rows and every column a drive logs (the run folder of a refused goal)."""
    nan = float("nan")
    blank = Observation(nan, nan, nan, nan, nan, nan, np.empty((0, 2)), nan, nan, nan)
    row = _row(blank, np.full(3, nan), (nan, nan), None, False, nan, np.full(2, nan), nan, "", False)
    return pd.DataFrame([row]).iloc[:0]               # (from a row, so each column keeps its type)


def _row(ob: Any, pose: np.ndarray, u: tuple[float, float], sol: Any, active: bool, d_obs: float,
         local_goal: np.ndarray, ms: float, status: str, ok: bool, true_p: float = float("nan"),
         predicted_p: float = float("nan"), limited: bool = False, *, truth: TruthSample | None = None,
         confidence: float = float("nan"), loc_ms: float = float("nan")) -> dict[str, Any]:
    terms = sol.terms if sol is not None else {}
    nan = float("nan")
    return {"t_s": ob.t_s, "x": float(pose[0]), "y": float(pose[1]), "theta": float(pose[2]),
            "odom_x": ob.x, "odom_y": ob.y, "odom_theta": ob.theta,
            "odom_v_mps": ob.v_mps, "odom_omega_radps": ob.omega_radps,      # the odometry's own twist
            "true_x": truth.x if truth is not None else nan, "true_y": truth.y if truth is not None else nan,
            "true_theta": truth.theta if truth is not None else nan, "loc_confidence": confidence, "loc_ms": loc_ms,
            C.V: u[0], C.OMEGA: u[1],
            "power_true_w": true_p, "power_predicted_w": predicted_p, "power_measured_w": ob.voltage_v * ob.current_a,
            C.SOC: ob.soc, C.VOLTAGE: ob.voltage_v, "cost": sol.cost if sol is not None else float("nan"),
            **{f"cost_{k}": float(terms.get(k, np.nan)) for k in ("goal", "power", "energy", "obstacle", "rate", "guard")},
            "oa_active": active, "nearest_obstacle_m": d_obs, "local_goal_x": float(local_goal[0]),
            "local_goal_y": float(local_goal[1]), "solve_ms": ms, "solver_status": status, "solver_ok": ok,
            "monitor_limited": limited}
