"""The navigator's behaviours: what it does besides tracking the path, as a navigation stack's
behaviour tree composes them (Nav2's rotation shim, BackUp and replanning recoveries).

Each behaviour is one small object behind :class:`Behaviour`: in its :class:`Phase` of every
period it looks at the period (:class:`Period`, what the navigator knows now) and may act —
before the solve it may take the period over (a recovery: it commands the robot itself) or
shape the solve (the energy term's scale); after the solve it may replace the move. The
navigator runs them in order; a behaviour that took the period over ends it.

- :class:`Replan` (``avoid="replan"``, the thesis's baseline, table 4.2): an obstacle the
  planner did not know on the path ahead stops the robot, which plans again on the map it has
  grown from its lidar, waiting, idle, for as long as planning really took.
- :class:`StallRecovery` (the potential field): no progress along the path for ``stall_s``, or
  the collision monitor holding the robot still for ``held_s``, backs the robot off
  ``back_off_m`` (when nothing is behind) and replans from where it stands. It escalates where
  stalls repeat instead of repeating itself: the second stall within ``place_m`` of an earlier
  one replans with wider clearance (the exact grid search, its margin widened by 10 cm, else
  5 cm, where the corridor allows: the potential field then sees the walls further off), the
  third also sets the field aside until the robot is past that place (tracking as the
  replanning baseline does, the local goal pulled back to a clear chord, the collision monitor
  on guard), and the ``give_up_after``-th ends the run as ``stuck``, saying where and what was tried.
- :class:`EnergyEasing` (the NMPC's energy mode): ``energy_ease_s`` without progress, or the
  monitor holding the robot for half of ``held_s``, sets the energy term aside — plain tracking —
  until the robot progresses again: a corner whose turn the term prices above the progress it
  buys must not become a stall. So does a lidar return within the robot's stopping distance plus
  the safety guard's margin, in any direction (``energy_yield``): the term never buys energy with
  clearance.
- :class:`RotateToPath` (Nav2's RotationShimController): a standstill facing away from the local
  goal turns in place toward it.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from scipy.spatial.distance import cdist

from powerfit.core.errors import PlanningError
from powerfit.core.interfaces import Observation, TruthSample
from powerfit.nav.recorder import Step, StepKind
from powerfit.nav.settings import NavSettings
from powerfit.nav.shooting import Solution

if TYPE_CHECKING:
    from powerfit.nav.navigator import Navigator

__all__ = ["BACK_OFF_MPS", "Behaviour", "EnergyEasing", "Period", "Phase", "Replan", "RotateToPath", "StallRecovery",
           "Stuck", "within_stopping"]

BACK_OFF_MPS = 0.05                 # the stall recovery's reversing speed


class Stuck(PlanningError):
    """The stall recovery has tried everything it has at one place: the run ends, saying so."""


class Phase(Enum):
    before_solve = "before solve"   # may take the period over, or shape the solve
    after_solve = "after solve"     # may replace the solved move


@dataclass
class Period:
    """What the navigator knows in one control period, and what its behaviours decide."""

    ob: Observation
    truth: TruthSample | None
    pose: np.ndarray                 # (x, y, θ) on the map, or odometry
    scan: np.ndarray                 # the latest scan's returns on the map
    goal_index: int                  # the local goal's index on the path
    active: bool                     # the potential field is on
    obstacle: np.ndarray | None      # the nearest return
    nearest_m: float
    blocked: bool = False            # avoid=replan: an obstacle the planner did not know lies on the path ahead
    energy_scale: float = 1.0        # the energy term's scale in this solve (0: set aside)
    u: tuple[float, float] = (0.0, 0.0)   # the move to send
    kind: StepKind = StepKind.drive
    sol: Solution | None = None       # the period's solve

    @property
    def xy(self) -> np.ndarray:
        return self.pose[:2]


class Behaviour(Protocol):
    """One behaviour of the navigator (see the module docstring)."""

    phase: Phase

    def act(self, nav: Navigator, period: Period) -> bool:
        """Look at the period and act on it; True when the behaviour took the period over."""
        ...


def within_stopping(scan: np.ndarray, xy: np.ndarray, v_mps: float, radius_m: float, accel_max_mps2: float,
                    margin_m: float) -> bool:
    """Whether a lidar return lies within the robot's stopping distance at ``v_mps`` (at the
    controller's acceleration limit) plus its safety guard's margin, from the robot's edge, in any
    direction: a robot turning a corner sweeps its side into what lies beside it (a forward strip
    alone let a Husky turning in a maze clip a wall's end)."""
    if not len(scan):
        return False
    reach = radius_m + v_mps**2 / (2.0 * max(accel_max_mps2, 1e-6)) + margin_m
    return bool(np.min(np.sum((scan - xy) ** 2, axis=1)) < reach**2)


def _replan_here(nav: Navigator, period: Period, kind: StepKind, *, wider_m: tuple[float, ...] = ()) -> None:
    """Plan again from where the robot stands and wait, stopped, as long as planning took
    (:class:`~powerfit.core.errors.PlanningError` when there is no path from here); ``wider_m``:
    first with the margin widened by these (:meth:`~powerfit.nav.replan.Replanner.replan`)."""
    replanner = nav.replanner
    if replanner is None:
        raise PlanningError("replanning needs a Replanner (the map the robot knows)")
    st, goal = nav.state, nav.goal_xy
    t_plan = replanner.plan_s
    path = replanner.replan(period.xy, (float(goal[0]), float(goal[1])), wider_m=wider_m)
    nav.replanned.append(path)
    waited = replanner.plan_s - t_plan
    nav.robot.command(0.0, 0.0, waited)          # the robot waits while the planner runs
    st.restart(path, period.ob.t_s + waited)
    nav.recorder.add(Step(kind, period.ob, period.pose, (0.0, 0.0), path[0], period.truth, ms=waited * 1e3,
                          nearest_obstacle_m=period.nearest_m))


class Replan:
    """avoid=replan: an obstacle the planner did not know on the path ahead -> stop and plan again."""

    phase = Phase.before_solve

    def act(self, nav: Navigator, period: Period) -> bool:
        if not period.blocked:
            return False
        nav.robot.stop()
        _replan_here(nav, period, StepKind.replan)       # no way round: the run ends with the planner's error
        return True


#: the stall recovery's replans where stalls repeat: the margin widened by these (m), widest first
WIDER_M = (0.10, 0.05)
#: how far past a stall's place the field stays set aside, in path points (0.02 m each)
FIELD_OFF_POINTS = 25


class StallRecovery:
    """No progress for ``stall_s`` (or held by the monitor for ``held_s``): back off, replan —
    escalating where stalls repeat (see the module docstring)."""

    phase = Phase.before_solve

    def __init__(self, place_m: float = 0.3, give_up_after: int = 5) -> None:
        self.place_m, self.give_up_after = place_m, give_up_after
        self.places: list[np.ndarray] = []            # where each stall happened

    def act(self, nav: Navigator, period: Period) -> bool:
        s, st = nav.settings, nav.state
        if not (s.stall_s > 0 and (period.ob.t_s - st.t_progress > s.stall_s or st.held_s >= s.held_s)):
            return False
        here = period.xy.copy()
        before = sum(bool(np.hypot(*(p - here)) <= self.place_m) for p in self.places)   # earlier stalls here
        self.places.append(here)
        if before + 1 >= self.give_up_after:
            raise Stuck(f"stalled {before + 1} times within {self.place_m:g} m of ({here[0]:.2f}, {here[1]:.2f}): "
                        "backing off and replanning, a replan with wider clearance and setting the potential field "
                        "aside there did not get the robot past; the passage is too tight for this profile's field "
                        "— try --profile fast, or --avoid replan")
        nav.robot.stop()
        if self._back_off(nav, period):           # logged like any command: its energy counts in the prediction
            nav.recorder.add(Step(StepKind.back_off, period.ob, period.pose, (-BACK_OFF_MPS, 0.0),
                                  nav.state.path[period.goal_index], period.truth, ms=0.0,
                                  nearest_obstacle_m=period.nearest_m))
            ob = nav.robot.observe()
            period.ob, period.truth, period.pose = ob, nav.robot.truth(), nav.pose_of(ob)
        how = "replan" if before == 0 else "wider replan" if before == 1 else "field set aside"
        try:
            _replan_here(nav, period, StepKind.recovery, wider_m=WIDER_M if before else ())
        except PlanningError:
            pass
        else:
            nav.recorder.recovery_kinds[how] = nav.recorder.recovery_kinds.get(how, 0) + 1
            if before >= 2:                           # past this place the field is set aside
                near = int(np.argmin(np.hypot(*(st.path - here).T)))
                st.field_off_until = near + FIELD_OFF_POINTS
            return True
        st.t_progress, st.held_s = period.ob.t_s, 0.0           # no way round from here: keep trying the field
        nav.robot.command(0.0, 0.0, s.control_period_s)
        nav.recorder.add(Step(StepKind.wait, period.ob, period.pose, (0.0, 0.0), st.path[period.goal_index],
                              period.truth, ms=0.0, nearest_obstacle_m=period.nearest_m))
        return True

    @staticmethod
    def _back_off(nav: Navigator, period: Period) -> bool:
        """Reverse ``back_off_m`` slowly when nothing is behind (the lidar sees all round); True if it did."""
        s, pose, scan = nav.settings, period.pose, period.scan
        if s.back_off_m <= 0:
            return False
        back = -np.array([np.cos(pose[2]), np.sin(pose[2])])
        along = np.linspace(0.0, s.back_off_m, 7)[:, None] * back + pose[:2]
        if scan.size:
            d = cdist(along, scan).min(axis=1)
            radius_m = nav.robot.description.geometry.robot_radius_m
            if d[1:].min() < min(d[0], radius_m + 0.02) - 1e-3:       # never closer than now, nor than 2 cm
                return False
        nav.robot.command(-BACK_OFF_MPS, 0.0, s.back_off_m / BACK_OFF_MPS)
        nav.robot.command(0.0, 0.0, s.control_period_s)
        return True


class EnergyEasing:
    """Energy mode: the term set aside without progress, or near a return (see the module docstring)."""

    phase = Phase.before_solve

    def __init__(self, energy_mode: bool) -> None:
        self.energy_mode = energy_mode

    def act(self, nav: Navigator, period: Period) -> bool:
        s, st, ctrl = nav.settings, nav.state, nav.ctrl.s
        eased = s.energy_ease_s > 0 and (period.ob.t_s - st.t_progress > s.energy_ease_s or st.held_s >= s.held_s / 2)
        # nor may it buy its saving with clearance: a return within the robot's stopping distance
        # leaves the turn to plain tracking (a skid-steer's energy term prices a 0.05 rad/s
        # correction at 11 % of its power, so it would rather turn late)
        if s.energy_yield and not eased and self.energy_mode:
            eased = within_stopping(period.scan, period.xy, max(abs(st.u[0]), abs(period.ob.v_mps)),
                                    nav.robot.description.geometry.robot_radius_m, ctrl.accel_max_mps2,
                                    ctrl.clearance_margin_m)
        period.energy_scale = 0.0 if eased else 1.0
        if eased and self.energy_mode:
            nav.recorder.eased_s += s.control_period_s
        return False


class RotateToPath:
    """The NMPC's cost sees the heading only through the moves that follow, so facing away from
    the local goal at a standstill is a stationary point it cannot leave (any turn alone costs
    nothing more or less). There, as Nav2's RotationShimController does, turn in place toward
    the goal for one period. A car cannot: it creeps forward at a quarter of its top speed on full
    lock toward the goal instead (its tightest circle)."""

    phase = Phase.after_solve

    def act(self, nav: Navigator, period: Period) -> bool:
        ok = period.sol is not None and period.sol.success
        if period.kind is StepKind.drive and ok:
            spun = self.turn(period.u, period.pose, nav.state.path[period.goal_index], nav.ctrl.s.omega_max_radps,
                             nav.settings)
            if spun is not None:
                radius = nav.robot.description.geometry.min_turn_radius_m
                if radius > 0:
                    creep = 0.25 * nav.ctrl.s.v_max_mps
                    spun = (creep, float(np.sign(spun[1]) * min(creep / radius, nav.ctrl.s.omega_max_radps)))
                period.u, period.kind = spun, StepKind.rotate
        return False

    @staticmethod
    def turn(u: tuple[float, float], pose: np.ndarray, local_goal: np.ndarray, omega_max: float,
             s: NavSettings) -> tuple[float, float] | None:
        """The turn in place toward ``local_goal``; None when the move ``u`` moves or the goal is ahead."""
        if abs(u[0]) > 1e-3 or abs(u[1]) > 0.05:
            return None
        d = local_goal - pose[:2]
        if np.hypot(d[0], d[1]) <= s.goal_tolerance_m:
            return None
        err = (np.arctan2(d[1], d[0]) - pose[2] + np.pi) % (2 * np.pi) - np.pi
        if abs(err) < s.shim_rad:
            return None
        return 0.0, float(np.sign(err) * min(omega_max, max(0.3, abs(err))))


def default_behaviours(avoid: str, *, replanner: Any, energy_mode: bool) -> list[Behaviour]:
    """The behaviours of ``powerfit nav``: replanning or the stall recovery (with a replanner),
    energy easing, and the rotation shim."""
    out: list[Behaviour] = []
    if replanner is not None:
        out.append(Replan() if avoid == "replan" else StallRecovery())
    out += [EnergyEasing(energy_mode), RotateToPath()]
    return out
