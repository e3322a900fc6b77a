"""Without ROS: one clear line, and the rest of powerfit never imports ROS."""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import pytest

import powerfit.ros as ros
from powerfit.errors import ConfigError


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
    code = ("import sys, powerfit.cli as c; c._register(); import powerfit.nav.run, powerfit.experiment; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('rospy', 'rclpy', 'rosbag')))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "[]"


def test_ros2_robot_without_rclpy_is_one_line(tmp_path: Path) -> None:
    try:
        import rclpy  # noqa: F401
        pytest.skip("ROS 2 is sourced here; the ROS 2 adapter needs a robot or simulator to test against")
    except ImportError:
        pass
    r = subprocess.run([sys.executable, "-m", "powerfit", "nav", "--robot", "ros2", "-o", "run"], cwd=tmp_path,
                       capture_output=True, text=True)
    assert r.returncode == 1 and "rclpy" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.skip(reason="needs a sourced ROS 2 (rclpy) and a TurtleBot3 node or simulator; neither exists on this "
                         "machine, whose Debian has ROS 1 only")
def test_ros2_robot_drives() -> None:
    raise AssertionError("unreachable")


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
