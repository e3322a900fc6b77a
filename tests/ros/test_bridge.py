"""Without ROS: one clear line, and the rest of powerfit never imports ROS."""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

import powerfit.ros as ros
from powerfit.core.errors import ConfigError


def test_missing_rospy_says_what_to_install(monkeypatch) -> None:
    real = importlib.import_module

    def no_rospy(name: str, *a, **k):
        if name == "rospy":
            raise ImportError("no rospy")
        return real(name, *a, **k)

    monkeypatch.setattr(ros.importlib, "import_module", no_rospy)
    monkeypatch.setattr(ros, "ros1_dist_packages", lambda: [])
    with pytest.raises(ConfigError, match="python3-rospy"):
        ros.import_rospy()
    assert not ros.ros1_available()


def test_powerfit_does_not_import_ros() -> None:
    code = ("import sys, powerfit.cli as c; c.register(); import powerfit.nav.run, powerfit.experiment; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('rospy', 'rclpy', 'rosbag')))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "[]"


def test_ros2_robot_without_rclpy_is_one_line(tmp_path: Path) -> None:
    """rclpy hidden (a module of that name that fails to import, first on the path): nav and the
    sim node each say in one line how to get ROS 2."""
    (tmp_path / "shadow").mkdir()
    (tmp_path / "shadow" / "rclpy.py").write_text("raise ImportError('no rclpy here')\n")
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "shadow")}
    for cmd in (["nav", "--robot", "ros2", "-o", "run"], ["simulate", "robot", "--ros2"]):
        r = subprocess.run([sys.executable, "-m", "powerfit", *cmd], cwd=tmp_path, env=env, capture_output=True,
                           text=True, timeout=120)
        assert r.returncode == 1 and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert "pip install 'powerfit[ros2]'" in r.stderr and "/opt/ros/jazzy" in r.stderr
    assert not (tmp_path / "run").exists()


def test_ci_installs_the_packages_the_bridge_names() -> None:
    ci = (Path(__file__).resolve().parents[2] / ".ci" / "run").read_text()
    line = next(x for x in ci.splitlines() if x.startswith("ROS1_PACKAGES="))
    assert line.split("=", 1)[1].strip('"').split() == list(ros.ROS1_DEBIAN_PACKAGES)


def test_a_scan_is_placed_with_the_pose_at_its_stamp() -> None:
    """Odometry rows (stamp, x, y, yaw): the pose between two rows is interpolated, across the ±π
    seam the short way round; before the first or after the last row it is the nearest row; rows
    before a clock that went backwards are not used."""
    import numpy as np

    from powerfit.ros.robot import pose_at

    h = np.array([[10.0, 0.0, 0.0, 3.0], [10.1, 0.02, 0.0, -3.0], [10.2, 0.04, 0.01, -2.9]])
    x, y, yaw = pose_at(h, 10.05)
    assert np.isclose(x, 0.01) and np.isclose(y, 0.0)
    assert np.isclose(np.cos(yaw), np.cos(np.pi)) and abs(np.sin(yaw)) < 0.01     # via π, not via 0
    assert pose_at(h, 9.0) == (0.0, 0.0, 3.0)
    assert np.allclose(pose_at(h, 11.0), (0.04, 0.01, -2.9 + 2 * np.pi))
    restarted = np.vstack([h, [[0.0, 5.0, 5.0, 0.0], [0.1, 5.1, 5.0, 0.0]]])
    assert np.allclose(pose_at(restarted, 0.05), (5.05, 5.0, 0.0))


def _offline_core(description, now_s: float, origin: tuple[float, float, float]):
    """A ROS robot core with no ROS: a fixed clock, commands dropped, stamps read as seconds;
    tests hand it messages through its ``_keep`` callbacks."""
    from powerfit.ros.robot import RosRobotCore, RosTopics

    class Core(RosRobotCore):
        def _now(self) -> float:
            return now_s

        def _publish(self, v: float, w: float) -> None:
            pass

        def _stamp_s(self, msg) -> float:
            return float(msg.header.stamp)

    return Core(description, RosTopics(), wait_s=1.0, stale_s=10.0, origin=origin)


def test_the_robot_core_places_a_scan_with_the_pose_it_was_taken_from() -> None:
    """The robot turns at 1 rad/s; a scan stamped 0.2 s before the latest odometry sees a wall
    0.4 m straight ahead of the pose it was taken from. Placed with the latest pose it would lie
    0.2 rad off (8 cm); placed with the pose at its stamp it lies where the wall is."""
    import math
    from types import SimpleNamespace as NS

    import numpy as np

    from powerfit.sim import default_platform

    def stamped(t: float) -> NS:
        return NS(header=NS(stamp=t))

    def odom(t: float, yaw: float) -> NS:
        q = NS(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))
        return NS(header=NS(stamp=t), pose=NS(pose=NS(position=NS(x=0.0, y=0.0), orientation=q)),
                  twist=NS(twist=NS(linear=NS(x=0.0), angular=NS(z=1.0))))

    core = _offline_core(default_platform(), now_s=10.3, origin=(1.0, 2.0, 0.0))
    for k in range(11):                                   # 10.0 ... 10.3 s, yaw = t - 10
        core._keep("odom")(odom(10.0 + 0.03 * k, 0.03 * k))
    ranges = np.full(360, np.inf)
    ranges[0] = 0.4                                       # beam 0: straight ahead of the scanning pose
    core._keep("scan")(NS(header=NS(stamp=10.1), ranges=list(ranges), angle_min=0.0,
                          angle_increment=2 * math.pi / 360, range_min=0.12, range_max=3.5))
    core._keep("battery")(NS(header=NS(stamp=10.3), voltage=12.0, current=-0.5))
    ob = core.observe()
    assert math.isclose(ob.theta, 0.3, abs_tol=1e-9)
    assert np.allclose(ob.scan_xy, [[1.0 + 0.4 * math.cos(0.1), 2.0 + 0.4 * math.sin(0.1)]], atol=1e-9)


def test_the_robot_cores_soc_reads_the_open_circuit_behind_the_sag() -> None:
    """A Husky drawing 15 A at SoC 0.9 reports a terminal voltage I·R below its open circuit;
    the SoC the core observes is 0.9, where the terminal voltage alone would read far lower."""
    import math
    from types import SimpleNamespace as NS

    import numpy as np

    from powerfit.core.robot import load_platform

    husky = load_platform("husky_a200")
    pack = husky.battery
    core = _offline_core(husky, now_s=1.0, origin=(0.0, 0.0, 0.0))
    q = NS(x=0.0, y=0.0, z=0.0, w=1.0)
    core._keep("odom")(NS(header=NS(stamp=1.0), pose=NS(pose=NS(position=NS(x=0.0, y=0.0), orientation=q)),
                          twist=NS(twist=NS(linear=NS(x=1.0), angular=NS(z=0.0)))))
    core._keep("scan")(NS(header=NS(stamp=1.0), ranges=[np.inf] * 8, angle_min=0.0,
                          angle_increment=2 * math.pi / 8, range_min=0.1, range_max=30.0))
    terminal = float(pack.ocv(0.9)) - 15.0 * pack.internal_resistance_ohm
    core._keep("battery")(NS(header=NS(stamp=1.0), voltage=terminal, current=-15.0))   # ROS: discharge negative
    ob = core.observe()
    assert ob.current_a == 15.0
    assert math.isclose(ob.soc, 0.9, abs_tol=1e-6)
    assert pack.soc_at_ocv(terminal) < 0.8                      # what the sag alone would have read
