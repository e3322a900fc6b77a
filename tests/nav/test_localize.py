"""Localization on the map: scans matched to the occupancy map, fused with odometry."""

from __future__ import annotations

import numpy as np
import pytest

from powerfit.core.interfaces import Observation
from powerfit.core.maps import load_map
from powerfit.nav.localize import LocalizerSettings, LostError, ScanLocalizer
from powerfit.sim import SimRobot, Simulator, default_platform, known_map, resolve_world, thesis_world
from powerfit.sim.sensors import lidar_scans


def _scan_from(world, true: np.ndarray, belief: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A lidar scan taken at the true pose, projected from the believed pose (as odometry would)."""
    r = lidar_scans(default_platform(), world, true[None], rng)[0]
    ok = np.isfinite(r)
    ang = np.arange(r.size)[ok] * 2 * np.pi / r.size + belief[2]
    return np.column_stack([belief[0] + r[ok] * np.cos(ang), belief[1] + r[ok] * np.sin(ang)])


@pytest.mark.parametrize("where", ["thesis_config1", "turtlebot3_world"])
def test_a_wrong_belief_is_pulled_onto_the_map(where: str, realdata_or_none) -> None:
    if where == "thesis_config1":
        world = thesis_world(1)
        m, true = known_map(world), np.array([0.3, 0.2, 0.4])
    else:
        if realdata_or_none is None:
            pytest.skip("../shared/realdata is absent")
        path = realdata_or_none / "turtlebot3_world_map.yaml"
        world, m, true = resolve_world(str(path)), load_map(path), np.array([-2.0, -0.5, 0.0])
    rng = np.random.default_rng(1)
    belief = true + np.array([0.08, -0.06, 0.06])                 # odometry 10 cm and 3.4 degrees off
    loc = ScanLocalizer(m, tuple(true), odom_pose=tuple(belief))  # ... which the prior trusts loosely at first
    loc.map_from_odom = np.zeros(3)
    est = None
    for _ in range(8):                                             # standing still, scan after scan
        est = loc.correct(_scan_from(world, true, belief, rng), belief)
    assert est is not None
    assert np.hypot(*(est[:2] - true[:2])) < 0.02 and abs(est[2] - true[2]) < 0.01
    assert loc.confidence > 0.9 and np.median(loc.ms) < 20


def test_scans_of_another_place_lose_the_robot() -> None:
    world, other = thesis_world(1), resolve_world("open_room")
    loc = ScanLocalizer(known_map(world), (0.0, 0.0, 0.0), odom_pose=(0.0, 0.0, 0.0),
                        settings=LocalizerSettings(lost_scans=3))
    rng = np.random.default_rng(0)
    pose = np.array([0.4, -0.3, 0.0])
    with pytest.raises(LostError, match="localization lost: 3 scans in a row"):
        for _ in range(3):
            loc.correct(_scan_from(other, pose, pose, rng), pose)


class _DriftingOdometry(SimRobot):
    """The simulated robot, with odometry that believes it is 0.2 m further along x than it is."""

    def observe(self) -> Observation:
        ob = super().observe()
        shift = np.array([0.2, 0.0])
        return Observation(ob.t_s, ob.x + 0.2, ob.y, ob.theta, ob.v_mps, ob.omega_radps,
                           ob.scan_xy + shift if ob.scan_xy.size else ob.scan_xy, ob.voltage_v, ob.current_a, ob.soc,
                           (ob.scan_pose[0] + 0.2, ob.scan_pose[1], ob.scan_pose[2]) if ob.scan_pose else None,
                           ob.scan_seq)


def test_success_is_the_true_pose() -> None:
    """Odometry 0.2 m off: driving by it, the robot believes it arrived and truly missed; matching
    scans to the map, it truly arrives. The summary says which judged, and by how much."""
    from powerfit.nav.nmpc import NMPC, profile
    from powerfit.nav.run import Replanner, run_navigation

    world = resolve_world("open_room")
    m = known_map(world)
    path = np.column_stack([np.linspace(0.0, 1.2, 61), np.zeros(61)])
    out = {}
    for name, loc in (("odom", None), ("scan", ScanLocalizer(m, (0.0, 0.0, 0.0)))):
        robot = _DriftingOdometry(Simulator(default_platform(), world, seed=0), seed=0)
        res = run_navigation(robot, path, (1.2, 0.0), NMPC(profile("fast")), replanner=Replanner(m, default_platform()),
                             localizer=loc)
        out[name] = res
    s = out["odom"].summary
    assert s["status"] == "missed" and not s["success"] and s["judged_by"] == "simulator truth"
    assert s["true_goal_error_m"] == pytest.approx(0.2, abs=0.06) and s["odometry_drift_m"] == pytest.approx(0.2, abs=0.03)
    s = out["scan"].summary
    assert s["status"] == "reached" and s["success"] and s["true_goal_error_m"] < 0.1
    assert s["localization_error_max_m"] < 0.1 and s["localization_error_median_m"] < 0.03
    log = out["scan"].log
    assert {"true_x", "true_y", "true_theta", "odom_x", "odom_y", "loc_confidence"} <= set(log.columns)
    assert np.abs(log["odom_x"] - log["true_x"]).median() == pytest.approx(0.2, abs=0.03)


def test_a_lost_robot_stops_and_keeps_its_run() -> None:
    """Scans the map explains nothing of (here: a map without the room's walls): the run ends
    'lost' within three seconds, the robot stopped, the log and the reason kept. (A view the map
    explains only in part — an unmapped obstacle in front — is not lost.)"""
    from powerfit.core.maps import OccupancyMap
    from powerfit.nav.nmpc import NMPC, profile
    from powerfit.nav.run import Replanner, run_navigation

    world = resolve_world("open_room")
    known = known_map(world)
    blank = OccupancyMap(np.zeros(known.shape), known.resolution_m, known.origin)
    path = np.column_stack([np.linspace(0.0, 1.2, 61), np.zeros(61)])
    robot = _CountingStops(Simulator(default_platform(), world, seed=0), seed=0)
    res = run_navigation(robot, path, (1.2, 0.0), NMPC(profile("fast")), replanner=Replanner(known, default_platform()),
                         localizer=ScanLocalizer(blank, (0.0, 0.0, 0.0)))
    s = res.summary
    assert s["status"] == "lost" and not s["success"] and "localization lost" in s["error"]
    assert "map explained less than 20%" in s["error"]
    assert 0 < len(res.log) <= 20 and res.log["t_s"].iloc[-1] < 4.0          # 15 scans at 5 Hz, then stop
    assert robot.stops >= 1


class _CountingStops(SimRobot):
    stops = 0

    def stop(self) -> None:
        self.stops += 1
        super().stop()


def test_the_rotation_shim_turns_only_a_standstill_facing_away() -> None:
    """The NMPC's cost sees the heading only through later moves: at a standstill with the local
    goal behind, turn toward it (the shorter way); a moving solve or a goal ahead is left alone."""
    from powerfit.nav.behaviours import RotateToPath
    from powerfit.nav.run import NavSettings

    _rotate_shim = RotateToPath.turn

    s = NavSettings()
    pose = np.array([0.0, 0.0, 0.0])
    assert _rotate_shim((0.0, 0.0), pose, np.array([-0.5, 0.1]), 1.0, s) == (0.0, 1.0)     # behind, to the left
    assert _rotate_shim((0.0, 0.0), pose, np.array([-0.5, -0.1]), 1.0, s) == (0.0, -1.0)   # behind, to the right
    assert _rotate_shim((0.0, 0.0), pose, np.array([0.5, 0.1]), 1.0, s) is None            # ahead: the NMPC drives
    assert _rotate_shim((0.1, 0.0), pose, np.array([-0.5, 0.1]), 1.0, s) is None           # it is moving
    assert _rotate_shim((0.0, 0.0), pose, np.array([0.01, 0.0]), 1.0, s) is None           # at the goal already


def test_a_robot_facing_away_turns_in_place_and_the_summary_counts_it() -> None:
    """Started facing away from the goal, the fast profile's NMPC would reverse or crawl round: the
    shim turns the robot in place toward the local goal first, the log names those periods and the
    summary counts the turn; the true pose then ends at the goal."""
    from powerfit.nav.nmpc import NMPC, profile
    from powerfit.nav.run import Replanner, run_navigation

    world = resolve_world("open_room")
    known = known_map(world)
    path = np.column_stack([np.linspace(0.0, 1.0, 51), np.zeros(51)])
    robot = SimRobot(Simulator(default_platform(), world, start=(0.0, 0.0, np.pi), seed=0), seed=0)
    res = run_navigation(robot, path, (1.0, 0.0), NMPC(profile("fast")), replanner=Replanner(known, default_platform()),
                         localizer=ScanLocalizer(known, (0.0, 0.0, np.pi)))
    spun = res.log["step"] == "rotate"
    assert res.summary["success"] and res.summary["rotations"] >= 1 and spun.any()
    assert spun.sum() >= res.summary["rotations"] and (res.log.loc[spun, "v_mps"] == 0.0).all()
    first = res.log.index[spun][0]
    assert first < 3 and abs(res.log.loc[spun, "omega_radps"]).min() > 0.5     # at once, at a real turn rate


def test_a_local_goal_round_a_corner_is_not_in_sight() -> None:
    """An L-shaped corridor: the chord from the first leg to a point on the second cuts the wall's
    corner, and is not in sight; a chord along a leg is (the local goal is pulled back to it)."""
    from powerfit.core.maps import OccupancyMap
    from powerfit.nav.run import Replanner

    occ = np.ones((60, 60))
    occ[5:15, 5:55] = 0.0            # first leg, along x at y = 0.25..0.75
    occ[5:55, 45:55] = 0.0           # second leg, along y at x = 2.25..2.75
    m = OccupancyMap(occ, 0.05, (0.0, 0.0))
    r = Replanner(m, default_platform())
    a = np.array([0.6, 0.5])
    assert r.in_sight(a, np.array([2.0, 0.5]))                  # along the first leg
    assert not r.in_sight(a, np.array([2.5, 2.0]))              # round the corner: through the wall
    assert r.in_sight(np.array([2.5, 0.5]), np.array([2.5, 2.0]))   # from the corner up the second leg


def test_the_obstacle_term_sees_only_what_the_map_does_not_explain() -> None:
    """Returns on the mapped walls are explained (the path already keeps off them); a box the map
    does not hold is not, and only its returns reach the potential field."""
    world = resolve_world("open_room")
    m = known_map(world)
    loc = ScanLocalizer(m, (0.0, 0.0, 0.0))
    wall = np.column_stack([np.linspace(-1.0, 1.0, 40), np.full(40, float(m.extent[3]) - 0.05)])
    assert loc.distance(wall).max() < loc.s.outlier_m                  # (these do lie on the map's wall)
    box = np.column_stack([np.full(10, 0.6), np.linspace(-0.1, 0.1, 10)])
    out = loc.unexplained(np.vstack([wall, box]))
    assert len(out) == len(box) and np.allclose(out, box)


def test_a_skid_steers_odometry_keeps_its_heading_with_the_gyro() -> None:
    """A Husky driving straight at 1 m/s for 12 s, six seeds: its tracks' slip turns it by
    degrees that the encoders do not see (median worst error over 0.03 rad); with the gyro fused
    in (its description's ``sensors.odometry_heading: imu``) the odometry's heading stays within
    the gyro's drift (0.001 rad/s bias: 0.012 rad)."""
    from dataclasses import replace

    from powerfit.core.robot import load_platform

    husky = load_platform("husky_a200")
    assert husky.sensors.odometry_heading == "imu"
    worst = {}
    for heading in ("encoders", "imu"):
        robot_desc = replace(husky, sensors=replace(husky.sensors, odometry_heading=heading))
        worst[heading] = []
        for seed in range(6):
            robot = SimRobot(Simulator(robot_desc, resolve_world("open_field"), start=(-6.0, 0.0, 0.0), seed=seed),
                             seed=seed)
            errors = []
            for _ in range(60):
                robot.command(1.0, 0.0, 0.2)
                errors.append(abs(robot.observe().theta - robot.truth().theta))
            worst[heading].append(max(errors))
    assert np.median(worst["encoders"]) > 0.03, worst
    assert max(worst["imu"]) < 0.02, worst


@pytest.mark.slow
def test_open_ground_beyond_the_lidars_range_is_no_mismatch(tmp_path) -> None:
    """A Husky across the 40 x 40 m yard: for most of the way its 10 m lidar sees no wall, then
    the walls come back into range off by what odometry drifted meanwhile. Those returns are the
    same walls (the gate grows with the drift since the map last confirmed the pose): the run is
    not declared lost, and ends within 0.5 m of the goal on the true pose."""
    from powerfit.core.robot import load_platform
    from powerfit.mission import NavRequest, navigate

    out = navigate(NavRequest(world="open_field", start=(-15.0, -15.0, 0.785), goal=(15.0, 15.0),
                              platform=load_platform("husky_a200"), profile="fast", power_term=False))
    s = out.summary
    assert s["status"] != "lost" and "localization lost" not in str(s.get("error"))
    assert s["true_goal_error_m"] < 0.5
