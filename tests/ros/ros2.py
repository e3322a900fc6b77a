"""The ROS 2 tests' parts: a DDS domain of each test's own, the ROS 2 sim node, powerfit as a
process, a topic recorder (there is no ``ros2 topic echo`` among PyPI's wheels), and what they
leave running killed when a test ends.

Skipped where rclpy is not installed (``make setup`` installs the ``ros2`` extra, ROS 2 Jazzy's
wheels from PyPI).
"""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest

from powerfit.ros.ros2 import ros2_available

SKIP = pytest.mark.skipif(not ros2_available(), reason="ROS 2 (rclpy) is not installed: pip install '.[ros2]' "
                                                       "(make setup installs it)")
ECHO = Path(__file__).with_name("ros2_echo.py")
GOAL = Path(__file__).with_name("ros2_goal.py")
_SPAWNED: list[subprocess.Popen] = []
_COUNT = itertools.count()


def domain_env(tmp_path: Path) -> Iterator[dict[str, str]]:
    """The environment of one test's DDS domain (the ``ros2`` fixture): a ROS_DOMAIN_ID no other
    test running beside it uses (each pytest-xdist worker has its own range), discovery kept on
    this host; every process spawned into it is killed at the end."""
    worker = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw") or 0)
    domain = 1 + (worker % 2) * 50 + (os.getpid() + next(_COUNT)) % 50
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
           "ROS_HOME": str(tmp_path / "ros_home"), "ROS_LOG_DIR": str(tmp_path / "ros_log"), "PYTHONUNBUFFERED": "1"}
    try:
        yield env
    finally:
        while _SPAWNED:
            p = _SPAWNED.pop()
            if p.poll() is None:
                p.kill()
            p.communicate()


def powerfit(*args: str, env: dict[str, str], cwd: Path, **kw) -> subprocess.Popen:
    kw = {"stdout": subprocess.PIPE, "stderr": subprocess.PIPE, **kw}
    p = subprocess.Popen([sys.executable, "-m", "powerfit", *args], env=env, cwd=cwd, text=True, **kw)
    _SPAWNED.append(p)
    return p


def echo(env: dict[str, str], cwd: Path, topic: str, kind: str, name: str) -> subprocess.Popen:
    """Record ``topic`` (``kind``: Twist, PoseStamped, Float64, …) to ``cwd/name`` as CSV rows, flushed."""
    p = subprocess.Popen([sys.executable, str(ECHO), topic, kind, str(cwd / name)], env=env, cwd=cwd,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _SPAWNED.append(p)
    deadline = time.monotonic() + 20
    while not (cwd / name).exists():
        assert p.poll() is None, p.communicate()[1]
        assert time.monotonic() < deadline, "the topic recorder did not start"
        time.sleep(0.1)
    return p


def powerfit_goal(env: dict[str, str], cwd: Path, x: str, y: str, frame: str = "map", *more: str) -> subprocess.Popen:
    """Send one goal on /goal_pose, as RViz2's 2D Goal Pose does, once nav subscribes (``more``:
    TOPIC --keep publishes poses on TOPIC until killed)."""
    p = subprocess.Popen([sys.executable, str(GOAL), x, y, frame, *more], env=env, cwd=cwd, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    _SPAWNED.append(p)
    return p


def sim_node(env: dict[str, str], cwd: Path, *args: str) -> subprocess.Popen:
    """The ROS 2 sim node, its output in files, once its true pose is seen on the domain."""
    with open(cwd / "node.out", "w") as out, open(cwd / "node.err", "w") as err:
        p = powerfit("simulate", "robot", "--ros2", "--truth", "truth.parquet", *args, env=env, cwd=cwd,
                     stdout=out, stderr=err)
    p.log_dir = cwd  # type: ignore[attr-defined]
    probe = echo(env, cwd, "/powerfit/true_pose", "PoseStamped", "true_pose.csv")
    deadline = time.monotonic() + 30
    while len(read(cwd / "true_pose.csv")) == 0:
        assert p.poll() is None, (cwd / "node.err").read_text()
        assert time.monotonic() < deadline, "sim node did not come up"
        time.sleep(0.2)
    probe.kill()
    return p


def read(path: Path) -> pd.DataFrame:
    lines = path.read_text().splitlines() if path.exists() else []
    if len(lines) < 2:
        return pd.DataFrame()
    return pd.read_csv(path)


def stop(p: subprocess.Popen, sig: int, timeout: float = 30) -> tuple[int, str, str]:
    """Signal, wait: (exit code, stdout, stderr); a sim node's from its files."""
    p.send_signal(sig)
    out, err = p.communicate(timeout=timeout)
    if hasattr(p, "log_dir"):
        out, err = (p.log_dir / "node.out").read_text(), (p.log_dir / "node.err").read_text()
    return p.returncode, out, err
