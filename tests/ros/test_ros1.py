"""ROS 1 for real, navigation: `powerfit nav --robot ros1` against the sim node on a real roscore.

Skipped where Debian's ROS 1 is not installed (`.ci/run` installs it with apt-get).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.ros.ros1 import SKIP, _free_port, cmd_log, powerfit, sim_node, spawn, stop

pytestmark = SKIP


@pytest.mark.slow
def test_nav_over_ros1_reaches_the_goal_of_configuration_1(ros, tmp_path: Path) -> None:
    node = sim_node(ros, tmp_path, "--world", "thesis_config1", "--speed", "4")
    nav = powerfit("nav", "--robot", "ros1", "-o", "run", env=ros, cwd=tmp_path)
    out, err = nav.communicate(timeout=240)
    assert nav.returncode == 0, out + err
    code, _, err = stop(node)
    assert code == 0, err
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    truth = json.loads((tmp_path / "truth.json").read_text())
    assert s["success"] and s["robot"] == "ros1" and truth["collisions"] == 0
    # the true robot is at the goal, up to the odometry's drift (wheel slip) over ~3 m
    assert np.hypot(truth["pose"][0] - 1.8, truth["pose"][1] - 1.8) < 0.15
    assert 0.8 < s["energy_j"] / truth["energy_j"] * truth["t_s"] / s["time_s"] < 1.2   # battery-topic energy, per second
    assert (tmp_path / "run" / "path.png").exists() and (tmp_path / "run" / "log.parquet").exists()


@pytest.mark.slow
def test_stale_sensors_hold_and_a_killed_nav_leaves_zero(ros, tmp_path: Path) -> None:
    node = sim_node(ros, tmp_path)                      # real time: no /clock, the wall clock rules
    with open(tmp_path / "cmd.csv", "w") as f:
        echo = spawn(["rostopic", "echo", "-p", "/cmd_vel"], env=ros, stdout=f, stderr=subprocess.DEVNULL)
        nav = powerfit("nav", "--robot", "ros1", "--world", "open_room", "--goal", "1.2,0.0", "--no-power", "-o", "run",
                       env=ros, cwd=tmp_path)
        deadline = time.monotonic() + 60
        while not (cmd_log(tmp_path / "cmd.csv")["field.linear.x"] > 0.05).any():
            assert nav.poll() is None, nav.communicate()
            assert time.monotonic() < deadline, "nav never drove"
            time.sleep(0.2)
        node.send_signal(signal.SIGSTOP)               # the sensor stream stops
        time.sleep(0.8)
        n_before = len(cmd_log(tmp_path / "cmd.csv"))
        time.sleep(1.2)
        held = cmd_log(tmp_path / "cmd.csv").iloc[n_before:]
        node.send_signal(signal.SIGCONT)
        assert len(held) >= 5 and (held["field.linear.x"] == 0).all() and (held["field.angular.z"] == 0).all()
        deadline = time.monotonic() + 20
        while not (cmd_log(tmp_path / "cmd.csv").iloc[n_before + len(held):]["field.linear.x"] > 0.05).any():
            assert nav.poll() is None, nav.communicate()
            assert time.monotonic() < deadline, "nav did not resume after the sensors came back"
            time.sleep(0.2)
        code, _, err = stop(nav, signal.SIGTERM)        # `kill`
        time.sleep(1.0)
        echo.send_signal(signal.SIGINT)
        echo.wait(10)
    assert code == 143 and "interrupted" in err          # 128 + SIGTERM
    last = cmd_log(tmp_path / "cmd.csv").iloc[-1]
    assert last["field.linear.x"] == 0 and last["field.angular.z"] == 0
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())   # what was driven is kept
    assert summary["status"] == "interrupted" and (tmp_path / "run" / "log.parquet").stat().st_size > 0
    stop(node)


def test_nav_names_the_missing_topics(ros, tmp_path: Path) -> None:
    nav = powerfit("nav", "--robot", "ros1", "--wait", "1", "-o", "run", env=ros, cwd=tmp_path)
    _, err = nav.communicate(timeout=60)
    assert nav.returncode == 1 and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "/odom" in err and "/scan" in err and "/battery_state" in err and not (tmp_path / "run").exists()


@pytest.mark.parametrize("cmd", [["nav", "--robot", "ros1", "--wait", "1", "-o", "run"],
                                 ["simulate", "teleop", "--ros1", "--minutes", "0.1", "--wait", "1"]])
def test_no_ros_master_is_one_line_within_the_wait(tmp_path: Path, cmd: list[str]) -> None:
    env = {**os.environ, "ROS_MASTER_URI": f"http://127.0.0.1:{_free_port()}"}     # nothing listens there
    r = subprocess.run([sys.executable, "-m", "powerfit", *cmd], cwd=tmp_path, env=env, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 1 and "no ROS master answers" in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "run").exists()


@pytest.mark.slow
@pytest.mark.parametrize("localization", ["scan", "tf"])
def test_nav_over_ros1_localizes_on_the_map(ros, tmp_path: Path, localization: str, realdata_or_none) -> None:
    """The TurtleBot3 world map, the robot at (-2, -0.5) with odometry that starts at (0, 0): nav
    puts it on the map (its own scan matcher from --start, or a map -> odom transform on /tf as
    AMCL would publish, with no --start) and the true robot ends at the goal."""
    if realdata_or_none is None:
        pytest.skip("../shared/realdata is absent")
    world = str(realdata_or_none / "turtlebot3_world_map.yaml")
    node = sim_node(ros, tmp_path, "--world", world, "--start", "-2,-0.5,0", "--speed", "4")
    if localization == "tf":        # a stand-in localizer: map -> odom where the odometry frame started
        spawn(["rostopic", "pub", "-r", "20", "/tf", "tf2_msgs/TFMessage",
               "transforms: [{header: {frame_id: map}, child_frame_id: odom, transform: {translation: {x: -2.0, "
               "y: -0.5, z: 0.0}, rotation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}}}]"], env=ros,
              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    if localization == "tf":        # a --start far from where /tf puts the robot is refused before it moves
        bad = powerfit("nav", "--robot", "ros1", "--world", world, "--start", "0,0", "--goal", "2,0.5",
                       "--localization", "tf", "-o", "bad", env=ros, cwd=tmp_path)
        _, err = bad.communicate(timeout=120)
        assert bad.returncode == 1 and "from where /tf's map -> odom puts the robot (-2.00, -0.50)" in err, err
        assert not (tmp_path / "bad").exists()
    # with tf the path starts where map -> odom puts the robot: no --start
    where = ["--start", "-2,-0.5,0"] if localization == "scan" else []
    nav = powerfit("nav", "--robot", "ros1", "--world", world, *where, "--goal", "2,0.5",
                   "--profile", "fast", "--localization", localization, "-o", "run", env=ros, cwd=tmp_path)
    out, err = nav.communicate(timeout=300)
    assert nav.returncode == 0, out + err
    code, _, err = stop(node)
    assert code == 0, err
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    truth = json.loads((tmp_path / "truth.json").read_text())
    assert s["success"] and s["localization"] == localization and s["judged_by"].startswith("robot's estimate")
    assert truth["collisions"] == 0
    miss = np.hypot(truth["pose"][0] - 2.0, truth["pose"][1] - 0.5)
    if localization == "scan":          # the scan matcher corrects the odometry's drift
        assert miss < 0.10
    else:                               # the static stand-in corrects none: the true robot misses by the drift
        end = pd.read_parquet(tmp_path / "run" / "log.parquet").iloc[-1]
        drift = np.hypot(truth["pose"][0] - end["x"], truth["pose"][1] - end["y"])
        assert drift < 0.1 * s["path_length_m"] and miss < drift + 0.15, (miss, drift, s["path_length_m"])
