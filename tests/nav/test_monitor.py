"""The collision monitor (commands that would bring the robot's disc into a lidar return are cut)
and the loop's other guard: energy mode set aside while the robot makes no progress."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from powerfit.core.errors import ConfigError
from powerfit.nav.monitor import CollisionMonitor, MonitorSettings, _arcs, limit_speed
from powerfit.nav.nmpc import FAST, THESIS, Solution
from powerfit.nav.run import NavSettings, run_navigation
from powerfit.sim import SimRobot, Simulator, bundled_world, default_platform

M = MonitorSettings(radius_m=0.105, margin_m=0.02, blind_m=0.12)   # the Burger + 0.02 m, braking at 0.3 m/s²
PERIOD = 0.2


def wall(x: float, half_width: float = 0.5) -> np.ndarray:
    """Lidar returns along a wall x = const, every 5 mm."""
    y = np.arange(-half_width, half_width + 1e-9, 0.005)
    return np.column_stack([np.full_like(y, x), y])


def closest_on_arc(scan: np.ndarray, pose, v: float, w: float) -> float:
    pts = _arcs(np.asarray(pose, float), np.array([v]), w, PERIOD, M)[0]
    return float(np.min(np.linalg.norm(pts[:, None, :] - scan[None], axis=-1)))


def test_a_clear_way_ahead_is_left_alone() -> None:
    for scan in (wall(1.0), wall(-0.2), np.zeros((0, 2))):     # far ahead, just behind, nothing
        assert limit_speed(scan, np.zeros(3), 0.2, 0.3, PERIOD, M) == (0.2, False)
    assert limit_speed(wall(0.15), np.zeros(3), 0.0, 1.0, PERIOD, M) == (0.0, False)   # turning on the spot


@pytest.mark.parametrize("x_wall", [0.13, 0.18, 0.22])
def test_speed_is_cut_so_that_the_arc_and_the_stop_after_it_stay_clear(x_wall: float) -> None:
    """Full speed would reach within 0.125 m of the wall (0.04 m in the period + 0.067 m braking);
    the speed sent keeps the whole arc, stop included, at least 0.125 m away."""
    scan = wall(x_wall)
    assert closest_on_arc(scan, (0, 0, 0), 0.2, 0.0) < 0.125
    v, cut = limit_speed(scan, np.zeros(3), 0.2, 0.0, PERIOD, M)
    assert cut and 0.0 <= v < 0.2
    if v > 0:
        assert closest_on_arc(scan, (0, 0, 0), v, 0.0) >= 0.125 - 1e-9
    assert (v == 0.0) == (x_wall == 0.13)            # right at the margin: only a stop is clear


def test_turning_away_is_judged_on_the_arc_not_the_heading() -> None:
    """Heading at the wall but turning hard: the arc bends away, so more speed is allowed than straight on."""
    scan = wall(0.3)
    straight, _ = limit_speed(scan, np.zeros(3), 0.2, 0.0, PERIOD, M)
    turning, _ = limit_speed(scan, np.zeros(3), 0.2, 1.0, PERIOD, M)
    assert turning >= straight


def test_a_robot_already_too_close_may_move_away_but_not_closer() -> None:
    scan = wall(0.12)                                  # 5 mm inside the margin
    assert limit_speed(scan, np.array([0, 0, np.pi]), 0.2, 0.0, PERIOD, M) == (0.2, False)   # backing off: heading away
    assert limit_speed(scan, np.zeros(3), 0.2, 0.0, PERIOD, M) == (0.0, True)


def test_returns_that_fall_into_the_lidars_blind_zone_are_remembered_for_a_while() -> None:
    """Seen at 0.2 m, then gone from the scan (nearer than the LDS-01's 0.12 m minimum): the
    monitor still stops the robot; after memory_s without a sighting it lets it go."""
    mon = CollisionMonitor(M)
    mon.observe(0.0, wall(0.13), np.zeros(2))
    empty = np.zeros((0, 2))
    mon.observe(1.0, empty, np.zeros(2))
    assert mon.limit(np.zeros(3), 0.2, 0.0, PERIOD) == (0.0, True)
    mon.observe(2.5, np.zeros((0, 2)), np.zeros(2))
    assert mon.limit(np.zeros(3), 0.2, 0.0, PERIOD) == (0.2, False)
    assert mon.limited == 1
    blind = CollisionMonitor(M)                                  # nearer than 0.12 m: kept until left behind
    blind.observe(0.0, np.array([[0.118, 0.0], [0.3, 0.0]]), np.zeros(2))
    blind.observe(5.0, empty, np.zeros(2))
    assert np.allclose(blind.points(), [[0.118, 0.0]])
    assert blind.limit(np.zeros(3), 0.2, 0.0, PERIOD) == (0.0, True)
    blind.observe(6.0, empty, np.array([-0.1, 0.0]))             # backed off: now 0.218 m away, visible again
    assert len(blind.points()) == 0
    far = CollisionMonitor(M)
    far.observe(0.0, wall(1.0), np.zeros(2))                    # beyond memory_reach_m: not kept
    assert len(far.points()) == 0


def test_settings_are_checked() -> None:
    with pytest.raises(ConfigError):
        MonitorSettings(radius_m=0.105, margin_m=-0.01)
    with pytest.raises(ConfigError):
        MonitorSettings(radius_m=0.105, scales=(1.0, 0.5))


class _Headlong:
    """A controller that always drives straight on at full speed (it ignores every obstacle)."""

    s = THESIS
    uses_power = False

    def solve(self, *args, **kwargs) -> Solution:
        return Solution(0.2, 0.0, "Solve_Succeeded", True, 0.0, 0.0)

    def predicted_power(self, *args) -> float:
        return float("nan")


@pytest.mark.parametrize("margin, collides", [(0.01, False), (None, True)])
def test_in_the_loop_the_monitor_stops_a_headlong_controller_short_of_the_wall(margin, collides) -> None:
    """A goal beyond the room's wall, a controller that does not look: with the monitor the robot
    stops within a few centimetres of the margin and never touches; without it, it hits the wall."""
    sim = Simulator(default_platform(), bundled_world("open_room"), seed=0)
    path = np.column_stack([np.linspace(0.0, 3.0, 151), np.zeros(151)])
    res = run_navigation(SimRobot(sim, seed=0), path, (3.0, 0.0), _Headlong(),
                         settings=NavSettings(time_limit_s=20.0, monitor_margin_m=margin))
    s = res.summary
    assert (s["status"] == "collision") == collides and (s["collisions"] > 0) == collides, s
    if not collides:
        assert s["status"] == "timeout" and s["monitor_limited"] > 0 and res.log["monitor_limited"].any()
        gap = 2.0 - 0.025 - sim.x - 0.105                  # inner face of the wall, minus the body
        assert 0.0 < gap < 0.05, gap


def test_a_fast_large_robot_remembers_as_far_as_it_checks() -> None:
    """A Husky at 1 m/s: a period, a 0.5 m stop and its 0.6 m body reach 1.3 m; a wall 1.2 m ahead
    must slow it (with the TurtleBot3's 0.6 m memory it saw nothing until inside its body)."""
    from powerfit.core.robot import load_platform
    from powerfit.nav.run import collision_monitor

    husky = load_platform("husky_a200")
    mon = collision_monitor(husky, replace(THESIS, v_max_mps=1.0, accel_max_mps2=1.0), NavSettings())
    assert mon is not None and mon.s.memory_reach_m == pytest.approx(0.6 + 0.01 + 1.0 * (0.2 + 0.5))
    mon.observe(0.0, wall(1.2), np.zeros(2))
    v, cut = mon.limit(np.zeros(3), 1.0, 0.0, 0.2)
    assert cut and v < 1.0
    burger = collision_monitor(default_platform(), THESIS, NavSettings())
    assert burger is not None and burger.s.memory_reach_m == 0.6              # the TurtleBot3's, as before


class _Recorder:
    """An energy-mode controller that never moves (its energy term, say, will not pay for the
    turn) and records the energy scale the navigator gives each solve."""

    s = replace(FAST, mode="energy")
    uses_power = True

    def __init__(self) -> None:
        self.scales: list[float] = []

    def solve(self, *args, energy_scale: float = 1.0, **kwargs) -> Solution:
        self.scales.append(energy_scale)
        return Solution(0.0, 0.0, "Solve_Succeeded", True, 0.0, 0.0)

    def predicted_power(self, *args) -> float:
        return float("nan")


def test_without_progress_the_energy_term_is_set_aside() -> None:
    """No progress for energy_ease_s (4 s): every later solve has the energy term at scale 0, and
    the summary counts the time."""
    sim = Simulator(default_platform(), bundled_world("open_room"), seed=0)
    path = np.column_stack([np.linspace(0.0, 1.0, 51), np.zeros(51)])
    ctrl = _Recorder()
    res = run_navigation(SimRobot(sim, seed=0), path, (1.0, 0.0), ctrl,
                         settings=NavSettings(time_limit_s=8.0, stall_s=0.0))
    period = NavSettings().control_period_s
    first_eased = ctrl.scales.index(0.0)
    assert set(ctrl.scales[:first_eased]) == {1.0} and set(ctrl.scales[first_eased:]) == {0.0}
    assert first_eased * period == pytest.approx(4.0, abs=2 * period)
    assert res.summary["energy_eased_s"] == pytest.approx(len(ctrl.scales[first_eased:]) * period)


def test_within_its_stopping_distance_of_a_return_the_energy_term_yields() -> None:
    """Energy mode never buys its saving with clearance: a return within the stopping distance
    (v^2 / 2a) plus the safety guard's margin of the robot's edge, in any direction (a turn
    sweeps the robot's side into what lies beside it), sets the term aside."""
    from powerfit.nav.run import within_stopping

    ctrl = replace(FAST, accel_max_mps2=1.0, clearance_margin_m=0.1)
    wall = np.array([[1.0, 0.0], [5.0, 5.0]])
    assert within_stopping(wall, np.zeros(2), 1.0, 0.5, ctrl.accel_max_mps2, ctrl.clearance_margin_m)                 # 0.5 + 0.5 + 0.1 = 1.1 m reach
    assert within_stopping(np.array([[0.0, -1.05]]), np.zeros(2), 1.0, 0.5, ctrl.accel_max_mps2, ctrl.clearance_margin_m)   # beside it, as well
    assert not within_stopping(wall, np.zeros(2), 0.5, 0.5, ctrl.accel_max_mps2, ctrl.clearance_margin_m)             # 0.5 + 0.125 + 0.1 m
    assert not within_stopping(np.empty((0, 2)), np.zeros(2), 1.0, 0.5, ctrl.accel_max_mps2, ctrl.clearance_margin_m)
    path = np.column_stack([np.linspace(1.86, 1.0, 44), np.zeros(44)])
    for yields in (True, False):          # the Burger's edge 1 cm from open_room's wall (its face at 1.975 m)
        sim = Simulator(default_platform(), bundled_world("open_room"), start=(1.86, 0.0, np.pi), seed=0)
        rec = _Recorder()
        run_navigation(SimRobot(sim, seed=0), path, (1.0, 0.0), rec,
                       settings=NavSettings(time_limit_s=1.0, stall_s=0.0, energy_yield=yields))
        assert set(rec.scales) == ({0.0} if yields else {1.0})
