"""ROS 1 for real: a roscore on a free port, the sim node, `powerfit nav --robot ros1`, `rosbag record`.

Skipped where Debian's ROS 1 is not installed (`.ci/run` installs it with apt-get).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from powerfit.ros import ros1_available

pytestmark = pytest.mark.skipif(shutil.which("roscore") is None or not ros1_available(),
                                reason="ROS 1 is not installed (apt-get install ros-core python3-rospy ...; see .ci/run)")
TOPICS = ["/odom", "/joint_states", "/battery_state", "/imu", "/scan", "/cmd_vel", "/tf"]
_SPAWNED: list[subprocess.Popen] = []       # killed when the test ends, passed or failed


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture()
def ros(tmp_path: Path) -> Iterator[dict[str, str]]:
    """A real roscore on a free port; the environment that points at it."""
    port = _free_port()
    env = {**os.environ, "ROS_MASTER_URI": f"http://127.0.0.1:{port}", "ROS_IP": "127.0.0.1",
           "ROS_HOME": str(tmp_path / "ros_home"), "PYTHONUNBUFFERED": "1"}
    core = subprocess.Popen(["roscore", "-p", str(port)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.monotonic() + 30
    while subprocess.run(["rostopic", "list"], env=env, capture_output=True).returncode != 0:
        assert time.monotonic() < deadline, "roscore did not come up"
        time.sleep(0.3)
    try:
        yield env
    finally:
        while _SPAWNED:                              # a failed test leaves no node running into the next
            p = _SPAWNED.pop()
            if p.poll() is None:
                if os.getpgid(p.pid) == p.pid:           # its own session (rosbag record): the whole group
                    os.killpg(p.pid, signal.SIGKILL)
                else:
                    p.kill()
            p.communicate()
        os.killpg(core.pid, signal.SIGINT)
        try:
            core.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(core.pid, signal.SIGKILL)


def spawn(cmd: list[str], **kw) -> subprocess.Popen:
    p = subprocess.Popen(cmd, **kw)
    _SPAWNED.append(p)
    return p


def powerfit(*args: str, env: dict[str, str], cwd: Path, **kw) -> subprocess.Popen:
    kw = {"stdout": subprocess.PIPE, "stderr": subprocess.PIPE, **kw}
    return spawn([sys.executable, "-m", "powerfit", *args], env=env, cwd=cwd, text=True, **kw)


def sim_node(env: dict[str, str], cwd: Path, *args: str) -> subprocess.Popen:
    """The sim node, its output in files (a pipe nobody reads would block it once full)."""
    with open(cwd / "node.out", "w") as out, open(cwd / "node.err", "w") as err:
        p = powerfit("simulate", "robot", "--ros1", "--truth", "truth.parquet", *args, env=env, cwd=cwd,
                     stdout=out, stderr=err)
    p.log_dir = cwd  # type: ignore[attr-defined]
    deadline = time.monotonic() + 30
    while "/scan" not in subprocess.run(["rostopic", "list"], env=env, capture_output=True, text=True).stdout:
        assert p.poll() is None, (cwd / "node.err").read_text()
        assert time.monotonic() < deadline, "sim node did not come up"
        time.sleep(0.3)
    return p


def stop(p: subprocess.Popen, sig: int = signal.SIGINT, timeout: float = 30) -> tuple[int, str, str]:
    """Signal, wait: (exit code, stdout, stderr); a sim node's from its files."""
    p.send_signal(sig)
    out, err = p.communicate(timeout=timeout)
    if hasattr(p, "log_dir"):
        out, err = (p.log_dir / "node.out").read_text(), (p.log_dir / "node.err").read_text()
    return p.returncode, out, err


def cmd_log(path: Path) -> pd.DataFrame:
    text = path.read_text().strip().splitlines()
    if len(text) < 2:
        return pd.DataFrame(columns=["field.linear.x", "field.angular.z"])
    return pd.read_csv(path)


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


def test_a_killed_teleop_leaves_zero_and_a_stopped_node_writes_its_truth(ros, tmp_path: Path) -> None:
    """A signal is recorded, not raised, while either publishes (an interrupt inside rospy's
    ``publish`` breaks its lock): the teleop stops the robot and says so; the node ends its tick
    and writes the truth."""
    node = sim_node(ros, tmp_path, "--speed", "2")
    with open(tmp_path / "cmd.csv", "w") as f:
        echo = spawn(["rostopic", "echo", "-p", "/cmd_vel"], env=ros, stdout=f, stderr=subprocess.DEVNULL)
        tele = powerfit("simulate", "teleop", "--ros1", "--minutes", "5", env=ros, cwd=tmp_path)
        deadline = time.monotonic() + 60
        while not (cmd_log(tmp_path / "cmd.csv")["field.linear.x"].abs() > 0.05).any():
            assert tele.poll() is None, tele.communicate()
            assert time.monotonic() < deadline, "teleop never drove"
            time.sleep(0.2)
        code, _, err = stop(tele, signal.SIGTERM)
        time.sleep(1.0)
        echo.send_signal(signal.SIGINT)
        echo.wait(10)
    assert code == 143 and "interrupted by SIGTERM" in err and "Traceback" not in err, err
    last = cmd_log(tmp_path / "cmd.csv").iloc[-1]
    assert last["field.linear.x"] == 0 and last["field.angular.z"] == 0
    code, out, err = stop(node)
    assert code == 0 and "Traceback" not in err and "sim node stopped" in out, err
    assert len(pd.read_parquet(tmp_path / "truth.parquet")) > 100


@pytest.mark.slow
def test_rosbag_record_of_teleop_ingests_within_1_percent_of_truth(ros, tmp_path: Path) -> None:
    node = sim_node(ros, tmp_path, "--speed", "4")
    rec = spawn(["rosbag", "record", "-O", "teleop.bag", *TOPICS], env=ros, cwd=tmp_path,
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 20
    while "/record" not in subprocess.run(["rosnode", "list"], env=ros, capture_output=True, text=True).stdout:
        assert time.monotonic() < deadline, "rosbag record did not start"
        time.sleep(0.2)
    tele = powerfit("simulate", "teleop", "--ros1", "--minutes", "1", env=ros, cwd=tmp_path)
    _, err = tele.communicate(timeout=120)
    assert tele.returncode == 0, err
    os.killpg(rec.pid, signal.SIGINT)
    rec.wait(20)
    stop(node)
    csv = tmp_path / "csv"
    csv.mkdir()
    for topic in ("/odom", "/joint_states", "/battery_state", "/imu", "/cmd_vel"):   # ROS's own exporter
        with open(csv / f"{topic.strip('/')}.csv", "w") as f:
            subprocess.run(["rostopic", "echo", "-b", "teleop.bag", "-p", topic], env=ros, cwd=tmp_path, stdout=f,
                           check=True)
    truth = pd.read_parquet(tmp_path / "truth.parquet")
    from powerfit.core.table import read_table
    from powerfit.ingest.resample import Series, resample_mean

    for src, table in (("teleop.bag", "bag.parquet"), ("csv", "csv.parquet")):
        r = subprocess.run([sys.executable, "-m", "powerfit", "ingest", src, "-o", table], env=ros, cwd=tmp_path,
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        t = read_table(tmp_path / table)
        seg = t.meta["segments"][0]
        grid = t.frame["t_s"].to_numpy() + seg["epoch_start_s"] - seg["start_s"]
        true = resample_mean(Series(truth["stamp_s"].to_numpy(), truth["power_w"].to_numpy()), grid, t.meta["rate_hz"])
        ok = np.isfinite(true)
        assert ok.mean() > 0.95 and t.frame["t_s"].iloc[-1] > 55          # the whole minute is there
        measured = t.frame["power_w"].to_numpy()[ok]
        assert abs(measured.mean() / true[ok].mean() - 1) < 0.01, (src, measured.mean(), true[ok].mean())


def test_nav_names_the_missing_topics(ros, tmp_path: Path) -> None:
    nav = powerfit("nav", "--robot", "ros1", "--wait", "1", "-o", "run", env=ros, cwd=tmp_path)
    _, err = nav.communicate(timeout=60)
    assert nav.returncode == 1 and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "/odom" in err and "/scan" in err and "/battery_state" in err and not (tmp_path / "run").exists()


@pytest.mark.parametrize("cmd", [["nav", "--robot", "ros1", "--wait", "1", "-o", "run"],
                                 ["simulate", "teleop", "--ros1", "--minutes", "0.1"]])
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
    # the static stand-in corrects no drift (odometry over ~5 m); the scan matcher does
    tolerance = 0.10 if localization == "scan" else 0.3
    assert truth["collisions"] == 0 and np.hypot(truth["pose"][0] - 2.0, truth["pose"][1] - 0.5) < tolerance
