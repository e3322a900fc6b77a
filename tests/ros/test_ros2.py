"""ROS 2 for real: the sim node over DDS, driven by `powerfit nav --robot ros2`, judged by its true pose.

Each test runs in a DDS domain of its own (the ``ros2`` fixture); skipped where rclpy is not
installed (``make setup`` installs the ``ros2`` extra).
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.ros.ros2 import SKIP, echo, powerfit, powerfit_goal, read, sim_node, stop

pytestmark = SKIP


@pytest.mark.slow
def test_nav_over_ros2_reaches_the_goal_of_configuration_1(ros2, tmp_path: Path) -> None:
    """Commands as TwistStamped, as Jazzy's Nav2 can send them, to a node configured for them (a
    Twist would not reach it: DDS matches types), judged by the true pose; the other tests
    drive with Twist."""
    node = sim_node(ros2, tmp_path, "--world", "thesis_config1", "--speed", "4", "--twist-stamped")
    nav = powerfit("nav", "--robot", "ros2", "--twist-stamped", "-o", "run", env=ros2, cwd=tmp_path)
    out, err = nav.communicate(timeout=240)
    assert nav.returncode == 0, out + err
    code, _, err = stop(node, signal.SIGINT)
    assert code == 0, err
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    truth = json.loads((tmp_path / "truth.json").read_text())
    assert s["success"] and s["robot"] == "ros2" and truth["collisions"] == 0
    # the true robot is at the goal, up to the odometry's drift (wheel slip) over ~3 m
    assert np.hypot(truth["pose"][0] - 1.8, truth["pose"][1] - 1.8) < 0.15
    # the run followed the node's /clock (4x the wall): its time is simulated time, not wall time
    assert 0.8 < s["energy_j"] / truth["energy_j"] * truth["t_s"] / s["time_s"] < 1.2
    assert (tmp_path / "run" / "path.png").exists() and (tmp_path / "run" / "log.parquet").exists()


@pytest.mark.slow
def test_stale_sensors_hold_and_an_interrupted_nav_leaves_zero(ros2, tmp_path: Path) -> None:
    """Real time (no /clock): the robot drives, the sensor stream stops (the node frozen), the
    navigator sends zero until it is back and then drives on; Ctrl-C leaves the last command zero
    and the run folder written."""
    node = sim_node(ros2, tmp_path)
    echo(ros2, tmp_path, "/cmd_vel", "Twist", "cmd.csv")
    nav = powerfit("nav", "--robot", "ros2", "--world", "open_room", "--goal", "1.2,0.0", "--no-power", "-o", "run",
                   env=ros2, cwd=tmp_path)
    deadline = time.monotonic() + 60
    while not (read(tmp_path / "cmd.csv").get("linear_x", np.zeros(1)) > 0.05).any():
        assert nav.poll() is None, nav.communicate()
        assert time.monotonic() < deadline, "nav never drove"
        time.sleep(0.2)
    node.send_signal(signal.SIGSTOP)               # odometry and scan stop
    time.sleep(0.8)
    n_before = len(read(tmp_path / "cmd.csv"))
    time.sleep(1.2)
    held = read(tmp_path / "cmd.csv").iloc[n_before:]
    node.send_signal(signal.SIGCONT)
    assert len(held) >= 5 and (held["linear_x"] == 0).all() and (held["angular_z"] == 0).all()
    deadline = time.monotonic() + 20
    while not (read(tmp_path / "cmd.csv").iloc[n_before + len(held):]["linear_x"] > 0.05).any():
        assert nav.poll() is None, nav.communicate()
        assert time.monotonic() < deadline, "nav did not resume after the sensors came back"
        time.sleep(0.2)
    code, _, err = stop(nav, signal.SIGINT)
    time.sleep(0.5)
    assert code == 130 and "interrupted" in err, err
    last = read(tmp_path / "cmd.csv").iloc[-1]
    assert last["linear_x"] == 0 and last["angular_z"] == 0
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())   # what was driven is kept
    assert summary["status"] == "interrupted" and (tmp_path / "run" / "log.parquet").stat().st_size > 0
    code, _, err = stop(node, signal.SIGTERM)
    assert code == 0, err


def test_nav_names_the_missing_topics(ros2, tmp_path: Path) -> None:
    nav = powerfit("nav", "--robot", "ros2", "--wait", "1", "-o", "run", env=ros2, cwd=tmp_path)
    _, err = nav.communicate(timeout=60)
    assert nav.returncode == 1 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "/odom" in err and "/scan" in err and "/battery_state" in err and "ROS_DOMAIN_ID" in err
    assert not (tmp_path / "run").exists()


def _row_count(path: Path, n: int, proc, timeout: float = 90) -> list[str]:
    deadline = time.monotonic() + timeout
    while True:
        rows = path.read_text().strip().splitlines()[1:] if path.exists() else []
        if len(rows) >= n:
            return rows
        assert proc.poll() is None, (proc.log_dir / "serve.err").read_text()
        assert time.monotonic() < deadline, f"goal {n} not done: {rows}"
        time.sleep(0.2)


@pytest.mark.slow
def test_goals_from_goal_pose_are_served_one_after_another(ros2, tmp_path: Path) -> None:
    """Nav2's convention: goals on /goal_pose. One in the odom frame and one inside a wall are
    refused with a line each and serving goes on; a goal sent while one is driven preempts it (as
    a new RViz2 goal does Nav2's) and is driven from where the robot stopped; /plan and the
    energy topics carry the drives; Ctrl-C ends serving."""
    node = sim_node(ros2, tmp_path, "--world", "open_room", "--speed", "4")
    echo(ros2, tmp_path, "/plan", "Path", "plan.csv")
    echo(ros2, tmp_path, "/powerfit/energy_measured_j", "Float64", "energy.csv")
    echo(ros2, tmp_path, "/powerfit/horizon", "Path", "horizon.csv")
    with open(tmp_path / "serve.out", "w") as out, open(tmp_path / "serve.err", "w") as err:
        nav = powerfit("nav", "--robot", "ros2", "--world", "open_room", "--serve", "-o", "serve", env=ros2,
                       cwd=tmp_path, stdout=out, stderr=err)
    nav.log_dir = tmp_path  # type: ignore[attr-defined]
    goals = tmp_path / "serve" / "goals.csv"
    for n, goal in enumerate([("1.0", "0.5", "odom"), ("2.0", "0.0", "map")], 1):
        sender = powerfit_goal(ros2, tmp_path, *goal)
        assert sender.wait(60) == 0, sender.communicate()
        _row_count(goals, n, nav)
    before = len(read(tmp_path / "energy.csv"))
    assert powerfit_goal(ros2, tmp_path, "1.0", "0.5").wait(60) == 0
    deadline = time.monotonic() + 60
    # goal 3 is being driven: preempt it at once (the sender's own start-up takes a second or two,
    # in which the robot at 4x speed covers most of the way on a busy machine)
    while len(read(tmp_path / "energy.csv")) < before + 2:
        assert time.monotonic() < deadline and nav.poll() is None, (tmp_path / "serve.err").read_text()
        time.sleep(0.05)
    assert powerfit_goal(ros2, tmp_path, "0.0", "-0.5").wait(60) == 0
    rows = _row_count(goals, 4, nav)
    code, _, _ = stop(nav, signal.SIGINT)
    said = (tmp_path / "serve.out").read_text()
    assert code == 130, said + (tmp_path / "serve.err").read_text()
    status = [r.split(",")[3] for r in rows]
    assert status == ["wrong_frame", "no_path", "preempted", "reached"], rows
    assert "goal 1 (1, 0.5) refused: its frame is 'odom', not 'map'" in said and "goal 2 (2, 0) refused" in said
    assert (tmp_path / "serve" / "goal_002" / "summary.json").exists()        # the refusal, as nav keeps one
    first = json.loads((tmp_path / "serve" / "goal_003" / "summary.json").read_text())
    second = json.loads((tmp_path / "serve" / "goal_004" / "summary.json").read_text())
    assert first["status"] == "preempted" and first["goal"] == [1.0, 0.5] and first["energy_j"] > 0
    assert second["success"] and second["goal"] == [0.0, -0.5] and second["energy_j"] > 0
    stopped = pd.read_parquet(tmp_path / "serve" / "goal_003" / "log.parquet").iloc[-1]
    assert np.hypot(second["start"][0] - stopped["x"], second["start"][1] - stopped["y"]) < 1e-6   # from there
    assert np.hypot(stopped["x"] - 1.0, stopped["y"] - 0.5) > 0.1            # short of the goal it gave up
    code, _, err = stop(node, signal.SIGINT)
    truth = json.loads((tmp_path / "truth.json").read_text())
    assert code == 0 and truth["collisions"] == 0 and np.hypot(truth["pose"][0], truth["pose"][1] + 0.5) < 0.15
    plans = read(tmp_path / "plan.csv")
    assert len(plans) >= 2 and (plans["frame"] == "map").all() and (plans["poses"] > 1).all()
    assert (read(tmp_path / "horizon.csv")["poses"] > 1).all()
    energy = read(tmp_path / "energy.csv")["value"].to_numpy()
    assert energy.max() > 1.0 and np.all(np.isfinite(energy))


@pytest.mark.slow
def test_a_recorded_ros2_teleop_ingests_within_1_percent_of_truth_and_fits(ros2, tmp_path: Path) -> None:
    """The pipeline's first step on a ROS 2 robot: teleop over DDS, `powerfit record --ros2` to an
    MCAP bag (ended by Ctrl-C, as a recording is), ingested within 1 % of the simulator's true
    power over the same half minute, and fitted."""
    from powerfit.core.table import read_table
    from powerfit.ingest.resample import Series, resample_mean

    node = sim_node(ros2, tmp_path, "--speed", "4")
    rec = powerfit("record", "--ros2", "-o", "teleop_bag", env=ros2, cwd=tmp_path)
    assert rec.stdout is not None and rec.stdout.readline().startswith("recording 6 topics to teleop_bag")
    time.sleep(0.5)                                   # (the publishers see the new subscriptions)
    tele = powerfit("simulate", "teleop", "--ros2", "--minutes", "0.5", env=ros2, cwd=tmp_path)
    out, err = tele.communicate(timeout=120)
    assert tele.returncode == 0 and "drove 0.5 min of teleop over ROS 2" in out, err
    code, out, err = stop(rec, signal.SIGINT)
    assert code == 0 and "wrote teleop_bag (ROS 2 bag, MCAP)" in out, err
    stop(node, signal.SIGINT)
    r = subprocess.run([sys.executable, "-m", "powerfit", "ingest", "teleop_bag", "-o", "t.parquet"], env=ros2,
                       cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    t = read_table(tmp_path / "t.parquet")
    seg = t.meta["segments"][0]
    grid = t.frame["t_s"].to_numpy() + seg["epoch_start_s"] - seg["start_s"]
    truth = pd.read_parquet(tmp_path / "truth.parquet")
    true = resample_mean(Series(truth["stamp_s"].to_numpy(), truth["power_w"].to_numpy()), grid, t.meta["rate_hz"])
    ok = np.isfinite(true)
    assert ok.mean() > 0.95 and t.frame["t_s"].iloc[-1] > 28          # the whole half minute is there
    measured = t.frame["power_w"].to_numpy()[ok]
    assert abs(measured.mean() / true[ok].mean() - 1) < 0.01, (measured.mean(), true[ok].mean())
    r = subprocess.run([sys.executable, "-m", "powerfit", "fit", "t.parquet", "-o", "model.json", "--budget", "5"],
                       env=ros2, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    model = json.loads((tmp_path / "model.json").read_text())
    assert r.returncode == 0, r.stderr
    best = model["front"][model["selected"]]            # the selected expression explains the held-out power
    assert "v_mps" in [i["name"] for i in model["inputs"]] and best["val"]["r2"] > 0.3, best


def test_a_topic_of_another_type_is_named(ros2, tmp_path: Path) -> None:
    """/odom carries PoseStamped: DDS delivers no Odometry, and nav says what the topic carries."""
    powerfit_goal(ros2, tmp_path, "0", "0", "odom", "/odom", "--keep")
    nav = powerfit("nav", "--robot", "ros2", "--wait", "3", "-o", "run", env=ros2, cwd=tmp_path)
    _, err = nav.communicate(timeout=60)
    assert nav.returncode == 1 and len(err.strip().splitlines()) == 1, err
    assert "/odom carries geometry_msgs/msg/PoseStamped, not nav_msgs/msg/Odometry" in err
    assert not (tmp_path / "run").exists()
