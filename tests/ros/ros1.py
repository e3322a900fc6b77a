"""The ROS 1 tests' parts: a real roscore on a free port (the ``ros`` fixture, in conftest.py),
the sim node, powerfit as a process, and what they leave running killed when a test ends.

Skipped where Debian's ROS 1 is not installed (`.ci/run` installs it with apt-get).
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest

from powerfit.ros import ros1_available

SKIP = pytest.mark.skipif(shutil.which("roscore") is None or not ros1_available(),
                                reason="ROS 1 is not installed (apt-get install ros-core python3-rospy ...; see .ci/run)")
TOPICS = ["/odom", "/joint_states", "/battery_state", "/imu", "/scan", "/cmd_vel", "/tf"]
_SPAWNED: list[subprocess.Popen] = []       # killed when the test ends, passed or failed


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def roscore(tmp_path: Path) -> Iterator[dict[str, str]]:
    """A real roscore on a free port; the environment that points at it (the ``ros`` fixture)."""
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


