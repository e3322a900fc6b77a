"""ROS 1 for real, teleoperation: `powerfit simulate teleop --ros1` against the sim node, signals,
and `rosbag record` of it ingested within 1 % of the simulator's true power.

Skipped where Debian's ROS 1 is not installed (`.ci/run` installs it with apt-get).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.ros.ros1 import SKIP, TOPICS, cmd_log, powerfit, sim_node, spawn, stop

pytestmark = SKIP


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
    tele = powerfit("simulate", "teleop", "--ros1", "--minutes", "0.5", env=ros, cwd=tmp_path)
    _, err = tele.communicate(timeout=120)
    assert tele.returncode == 0, err
    os.killpg(rec.pid, signal.SIGINT)
    rec.wait(20)
    stop(node)
    csv = tmp_path / "csv"
    csv.mkdir()
    exports = []
    for topic in ("/odom", "/joint_states", "/battery_state", "/imu", "/cmd_vel"):   # ROS's own exporter, at once
        with open(csv / f"{topic.strip('/')}.csv", "w") as f:
            exports.append(subprocess.Popen(["rostopic", "echo", "-b", "teleop.bag", "-p", topic], env=ros,
                                            cwd=tmp_path, stdout=f))
    assert [p.wait(120) for p in exports] == [0] * len(exports)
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
        assert ok.mean() > 0.95 and t.frame["t_s"].iloc[-1] > 27          # the whole half minute is there
        measured = t.frame["power_w"].to_numpy()[ok]
        assert abs(measured.mean() / true[ok].mean() - 1) < 0.01, (src, measured.mean(), true[ok].mean())
