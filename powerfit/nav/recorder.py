"""What a drive did: one :class:`Step` a period, the run log they make, and the summary.

Every period the navigator records one :class:`Step` — what it saw, what it commanded and why
(its :class:`StepKind`) — and the :class:`Recorder` turns the steps into the run log (one row a
step, ``log.parquet``) and, at the end, the :class:`RunSummary`. The summary counts what the
steps' kinds say (solves, recoveries, rotations); the log's text columns are for people and are
never read back as control data. In simulation the summary's energy, path and clearance are the
simulator's truth and success is judged on the true pose (:func:`judge`); on a real robot what
its odometry and battery topic report, and the summary says which judged.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, TypedDict

import numpy as np
import pandas as pd

from powerfit.core import columns as C
from powerfit.core.interfaces import Observation, Robot, TruthSample
from powerfit.nav.shooting import Solution

__all__ = ["Recorder", "RunSummary", "Step", "StepKind", "empty_log", "judge"]

NAN = float("nan")


class StepKind(StrEnum):
    """Why a period's command was sent."""

    drive = "drive"            # the NMPC's move (or a stop after a failed solve)
    rotate = "rotate"          # the rotation shim: a turn in place toward the local goal
    back_off = "back_off"      # the stall recovery reversing before it replans
    replan = "replan"          # avoid=replan: stopped for an obstacle on the path and planned again
    recovery = "recovery"      # a stall: stopped and planned again from where it stands
    wait = "wait"              # a recovery found no way round from here: one period standing


#: the kinds that ran the NMPC (their solve times and failures are the controller's)
SOLVED = frozenset({StepKind.drive, StepKind.rotate})


class RunSummary(TypedDict, total=False):
    """What one drive did (``summary.json``). In simulation the energy, path and clearance are the
    simulator's truth; on a real robot what its odometry and battery topic report."""

    success: bool                     # simulation: judged on the true pose (see judged_by)
    status: str                       # reached, missed (believed reached, truly not), collision, timeout, lost, stuck, interrupted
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
    recovery_kinds: dict[str, int]    # how: replan, wider replan (a stall's second time at a place), field set aside
    terrain: dict[str, dict[str, float]]   # simulation on a terrain world: each terrain's share of distance and energy
    rotations: int                    # standstills facing away from the local goal: turned in place toward it
    energy_eased_s: float             # energy mode: seconds its term was set aside for want of progress
    monitor_limited: int


@dataclass(frozen=True, slots=True)
class Step:
    """One period: what the robot reported, the pose the loop used, and what it was sent."""

    kind: StepKind
    ob: Observation
    pose: np.ndarray                  # (x, y, θ) the loop used: on the map, or odometry
    u: tuple[float, float]            # the command sent (v m/s, ω rad/s)
    local_goal: np.ndarray
    truth: TruthSample | None = None  # the simulator's truth before the command
    sol: Solution | None = None
    ms: float = NAN                   # the solve's (or the replan's) time
    ok: bool = True
    active: bool = False              # the potential field was on
    nearest_obstacle_m: float = NAN
    power_true_w: float = NAN         # simulation: the true mean power over the command
    power_predicted_w: float = NAN
    limited: bool = False             # the collision monitor cut the command
    confidence: float = NAN           # the scan matcher's
    loc_ms: float = NAN               # the scan match's time, on a period with a new scan

    def row(self) -> dict[str, Any]:
        ob, pose, truth, sol = self.ob, self.pose, self.truth, self.sol
        terms = sol.terms if sol is not None else {}
        return {"t_s": ob.t_s, "x": float(pose[0]), "y": float(pose[1]), "theta": float(pose[2]),
                "odom_x": ob.x, "odom_y": ob.y, "odom_theta": ob.theta,
                "odom_v_mps": ob.v_mps, "odom_omega_radps": ob.omega_radps,      # the odometry's own twist
                "true_x": truth.x if truth is not None else NAN, "true_y": truth.y if truth is not None else NAN,
                "true_theta": truth.theta if truth is not None else NAN, "loc_confidence": self.confidence,
                "loc_ms": self.loc_ms, C.V: self.u[0], C.OMEGA: self.u[1],
                "power_true_w": self.power_true_w, "power_predicted_w": self.power_predicted_w,
                "power_measured_w": ob.voltage_v * ob.current_a,
                C.SOC: ob.soc, C.VOLTAGE: ob.voltage_v, "cost": sol.cost if sol is not None else NAN,
                **{f"cost_{k}": float(terms.get(k, np.nan)) for k in ("goal", "power", "energy", "obstacle", "rate",
                                                                       "guard")},
                "oa_active": self.active, "nearest_obstacle_m": self.nearest_obstacle_m,
                "local_goal_x": float(self.local_goal[0]), "local_goal_y": float(self.local_goal[1]),
                "solve_ms": self.ms, "step": self.kind.value, "solver_status": sol.status if sol is not None else "",
                "solver_ok": self.ok, "monitor_limited": self.limited}


def empty_log() -> pd.DataFrame:
    """A run log with no rows and every column a drive logs (the run folder of a refused goal)."""
    blank = Observation(NAN, NAN, NAN, NAN, NAN, NAN, np.empty((0, 2)), NAN, NAN, NAN)
    row = Step(StepKind.drive, blank, np.full(3, NAN), (NAN, NAN), np.full(2, NAN), ok=False).row()
    return pd.DataFrame([row]).iloc[:0]               # (from a row, so each column keeps its type)


class Recorder:
    """The steps of one drive, and the counts a summary needs that no step shows alone."""

    def __init__(self, control_period_s: float) -> None:
        self.period_s = control_period_s
        self.steps: list[Step] = []
        self.recovery_kinds: dict[str, int] = {}   # how each stall was recovered (replan, wider replan, field set aside)
        self.eased_s = 0.0                # energy mode: time with its term set aside
        self.t_wall = time.perf_counter()

    @property
    def recoveries(self) -> int:
        """Stalls backed off and replanned."""
        return sum(self.recovery_kinds.values())

    def add(self, step: Step) -> None:
        self.steps.append(step)

    def log(self) -> pd.DataFrame:
        """The steps as the run log. A behaviour's step (a back-off, a replan's wait) may span several
        commands: its true power is the mean from the simulator's energy to the next step's, so
        that the true energy integrates over recoveries too."""
        if not self.steps:
            return pd.DataFrame()
        log = pd.DataFrame([s.row() for s in self.steps])
        energy = np.array([s.truth.energy_j if s.truth is not None else NAN for s in self.steps])
        dt = np.diff(log["t_s"].to_numpy())
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(dt > 0, np.diff(energy) / dt, NAN)
        fill = np.flatnonzero(np.isnan(log["power_true_w"].to_numpy()[:-1]) & np.isfinite(mean))
        log.loc[fill, "power_true_w"] = mean[fill]
        return log

    def summary(self, log: pd.DataFrame, robot: Robot, status: str, error: str | None, goal_xy: np.ndarray, *,
                success_tolerance_m: float, localization: str, localization_ms: list[float]) -> RunSummary:
        """The summary of the drive that ``log`` records (the robot already stopped)."""
        run_truth = robot.run_truth()
        summary: RunSummary = {"success": False, "status": status,
                               "collisions": run_truth.collisions if run_truth is not None else 0,
                               "time_s": float(log["t_s"].iloc[-1] + self.period_s) if len(log) else 0.0,
                               "wall_s": time.perf_counter() - self.t_wall, "localization": localization}
        if error is not None:
            summary["error"] = error
        if localization_ms:
            summary["localization_ms_median"] = float(np.median(localization_ms))
        judge(summary, robot, log, goal_xy, success_tolerance_m)
        if run_truth is not None:
            summary["energy_j"] = run_truth.energy_j
            summary["path_length_m"] = run_truth.path_length_m
            summary["min_clearance_m"] = run_truth.min_clearance_m
            if run_truth.terrain:
                summary["terrain"] = run_truth.terrain
        elif len(log):                 # a real robot: what its odometry and battery topic tell
            summary["energy_j"] = float(robot.energy_j)
            xy = log[["x", "y"]].to_numpy()
            summary["path_length_m"] = float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
            summary["min_clearance_m"] = float("nan")
            summary["sensor_holds"] = int(robot.sensor_holds)
        kinds = [s.kind for s in self.steps]
        if len(log):
            solved = np.array([k in SOLVED for k in kinds])
            summary["solve_ms_median"] = float(log["solve_ms"][solved].median())
            summary["solve_ms_p95"] = float(log["solve_ms"][solved].quantile(0.95))
            summary["failed_solves"] = int((~log["solver_ok"][solved]).sum())
            summary["oa_active_fraction"] = float(log["oa_active"].mean())
            summary["compute_s"] = float(log["solve_ms"].sum() / 1e3)
        summary["recoveries"] = self.recoveries
        summary["recovery_kinds"] = dict(self.recovery_kinds)
        summary["energy_eased_s"] = self.eased_s
        turning = np.array([k is StepKind.rotate for k in kinds], int)
        summary["rotations"] = int(np.count_nonzero(np.diff(np.r_[0, turning]) == 1))
        return summary


def judge(summary: RunSummary, robot: Robot, log: pd.DataFrame, goal_xy: np.ndarray, success_tolerance_m: float) -> None:
    """Success, and how far the robot's beliefs were from the truth. In simulation the true pose
    decides; on a real robot the pose estimate the run used, and the summary says which."""
    truth = robot.truth()
    believed = summary["status"] == "reached"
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
    summary["success"] = bool(believed and err <= success_tolerance_m and not truth.collided)
    if truth.collided:
        summary["status"] = "collision"
    elif believed and not summary["success"]:
        summary["status"] = "missed"          # it believed it arrived; the truth says otherwise
