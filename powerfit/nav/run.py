"""The navigation loop: reference path in, robot driven to the goal, run log and summary out.

Each control period (0.2 s by default): observe; take the local goal 29 path points ahead of
the path point nearest the robot (thesis section 3.6); switch the potential field on when a
lidar return lies within the robot's radius plus 0.01 m of the path still ahead — or of the
straight chord to the local goal, which is what the NMPC drives — *and* the nearest return
is within 0.45 m (thesis section 4.4); solve the NMPC; command the robot.
A failed solve sends a stop for that period and is logged; reaching the goal (5 cm), a
collision, or the time limit ends the run; the robot is always stopped at the end.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from powerfit import columns as C
from powerfit.nav.nmpc import NMPC
from powerfit.nav.robot import Robot, SimRobot

__all__ = ["NavSettings", "RunResult", "run_navigation", "local_goal_index", "obstacle_activation"]


@dataclass(frozen=True, slots=True)
class NavSettings:
    control_period_s: float = 0.2
    lookahead_points: int = 29
    activation_range_m: float = 0.45
    corridor_m: float = 0.105 + 0.01
    goal_tolerance_m: float = 0.05
    time_limit_s: float = 300.0


@dataclass(frozen=True)
class RunResult:
    log: pd.DataFrame
    summary: dict[str, Any]


def local_goal_index(path: np.ndarray, xy: np.ndarray, last: int, lookahead: int) -> tuple[int, int]:
    """(nearest index at or after ``last``, local-goal index ``lookahead`` points further)."""
    window = path[last:]
    near = last + int(np.argmin(np.linalg.norm(window - xy, axis=1)))
    return near, min(near + lookahead, len(path) - 1)


def obstacle_activation(scan_xy: np.ndarray, xy: np.ndarray, path_ahead: np.ndarray, s: NavSettings) -> tuple[bool, np.ndarray | None, float]:
    """(active, nearest return, its distance): on when a return meets the path ahead and is close."""
    if scan_xy.size == 0:
        return False, None, float("inf")
    d = np.linalg.norm(scan_xy - xy, axis=1)
    k = int(np.argmin(d))
    if d[k] > s.activation_range_m or path_ahead.size == 0:
        return False, scan_xy[k], float(d[k])
    near = scan_xy[d <= 1.0]
    dist_to_path = np.min(np.linalg.norm(near[:, None, :] - path_ahead[None, :, :], axis=-1), axis=1)
    return bool(np.any(dist_to_path <= s.corridor_m)), scan_xy[k], float(d[k])


def run_navigation(robot: Robot, path: np.ndarray, goal: tuple[float, float], ctrl: NMPC, *,
                   settings: NavSettings | None = None, power: Any | None = None) -> RunResult:
    s = settings or NavSettings()
    rows: list[dict[str, Any]] = []
    goal_xy = np.asarray(goal, float)
    last, u = 0, (0.0, 0.0)
    t_wall = time.perf_counter()
    status = "timeout"
    sim = robot.sim if isinstance(robot, SimRobot) else None
    try:
        while True:
            ob = robot.observe()
            xy = np.array([ob.x, ob.y])
            if np.linalg.norm(xy - goal_xy) <= s.goal_tolerance_m:
                status = "reached"
                break
            if sim is not None and sim.collisions:
                status = "collision"
                break
            if ob.t_s >= s.time_limit_s:
                break
            last, gi = local_goal_index(path, xy, last, s.lookahead_points)
            # the path still ahead, plus the chord the NMPC will actually drive toward the local goal
            chord = xy + np.linspace(0.0, 1.0, 15)[:, None] * (path[gi] - xy)
            active, obs, d_obs = obstacle_activation(ob.scan_xy, xy, np.vstack([path[last:], chord]), s)
            limit = float(sim.p.limits.wheel_limit(ob.voltage_v)) if sim is not None else 5.97
            sol = ctrl.solve(np.array([ob.x, ob.y, ob.theta, ob.soc]), path[gi], obstacle=obs, active=active,
                             wheel_limit_radps=limit, voltage_v=ob.voltage_v, u_prev=u)
            u = (sol.v_mps, sol.omega_radps)
            n0 = len(sim.trace) if sim is not None else 0
            robot.command(*u, s.control_period_s)
            true_p = float(np.mean(sim.trace["power_w"][n0:])) if sim is not None else float("nan")
            rows.append({"t_s": ob.t_s, "x": ob.x, "y": ob.y, "theta": ob.theta, C.V: u[0], C.OMEGA: u[1],
                         "power_true_w": true_p, "power_measured_w": ob.voltage_v * ob.current_a, C.SOC: ob.soc,
                         C.VOLTAGE: ob.voltage_v, "cost": sol.cost, "cost_goal": sol.terms.get("goal", np.nan),
                         "cost_power": sol.terms.get("power", np.nan), "cost_obstacle": sol.terms.get("obstacle", np.nan),
                         "oa_active": active, "nearest_obstacle_m": d_obs, "local_goal_x": path[gi][0],
                         "local_goal_y": path[gi][1], "solve_ms": sol.solve_ms, "solver_status": sol.status,
                         "solver_ok": sol.success})
    finally:
        robot.stop()
    log = pd.DataFrame(rows)
    summary: dict[str, Any] = {"success": status == "reached", "status": status,
                               "collisions": len(sim.collisions) if sim is not None else 0,
                               "time_s": float(log["t_s"].iloc[-1] + s.control_period_s) if len(log) else 0.0,
                               "wall_s": time.perf_counter() - t_wall}
    if sim is not None:
        tr = sim.trace
        summary["energy_j"] = sim.energy_j
        xy = np.column_stack([tr["x"], tr["y"]])
        summary["path_length_m"] = float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
        summary["min_clearance_m"] = float(np.min(sim.world.clearance(xy[::10])) - sim.p.geometry.robot_radius_m)
    if len(log):
        summary["solve_ms_median"] = float(log["solve_ms"].median())
        summary["solve_ms_p95"] = float(log["solve_ms"].quantile(0.95))
        summary["failed_solves"] = int((~log["solver_ok"]).sum())
        summary["oa_active_fraction"] = float(log["oa_active"].mean())
    return RunResult(log, summary)
