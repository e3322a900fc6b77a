"""powerfit over ROS: the simulator as a TurtleBot3 node, the ``Robot`` seam over rospy / rclpy.

Nothing here is imported by the rest of powerfit; ROS is loaded only when a ROS command runs.
ROS 1 comes from Debian's packages (``ros-core python3-rospy python3-rosbag python3-rostopic
python3-sensor-msgs python3-nav-msgs python3-geometry-msgs python3-tf2-msgs``, which ``.ci/run``
installs), built for the system Python 3.11 in ``/usr/lib/python3/dist-packages``; or from a
sourced ``/opt/ros/<distro>`` (on ``PYTHONPATH``). :func:`import_rospy` makes it reachable from
the project's virtual environment by *appending* that folder to ``sys.path`` — the
environment's own packages (numpy, yaml, …) always win, except the message packages: ROS 2's
wheels (the ``ros2`` extra) install packages of the same names (``geometry_msgs``,
``std_msgs``, ``rosgraph_msgs``, …) into the environment, and rospy needs ROS 1's, so once ROS 1
is chosen every top-level ``*_msgs`` / ``*_srvs`` package is looked up in its folder first
(:class:`Ros1MessagesFirst`). A process speaks one ROS, never both.
"""

from __future__ import annotations

import glob
import importlib
import importlib.abc
import importlib.machinery
import os
import socket
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

from powerfit.core.errors import ConfigError, RobotError

__all__ = ["ROS1_DEBIAN_PACKAGES", "Ros1MessagesFirst", "import_rospy", "init_ros1_node", "ros1_available", "ros1_dist_packages"]

ROS1_DEBIAN_PACKAGES = ("ros-core", "python3-rospy", "python3-rosbag", "python3-rostopic", "python3-sensor-msgs",
                        "python3-nav-msgs", "python3-geometry-msgs", "python3-tf2-msgs")


def ros1_dist_packages() -> list[Path]:
    """Folders that may hold rospy: Debian's, then any /opt/ros distribution."""
    found = [Path("/usr/lib/python3/dist-packages"), *map(Path, sorted(glob.glob("/opt/ros/*/lib/python3/dist-packages")))]
    return [d for d in found if (d / "rospy" / "__init__.py").exists()]


class Ros1MessagesFirst(importlib.abc.MetaPathFinder):
    """Finds top-level message packages (``*_msgs``, ``*_srvs``) in ROS 1's folder before the
    environment, where ROS 2's packages of the same names may be installed."""

    def __init__(self, folder: Path) -> None:
        self.folder = str(folder)

    def find_spec(self, fullname: str, path: Sequence[str] | None = None, target: Any = None) -> Any:
        if path is not None or not fullname.endswith(("_msgs", "_srvs")):
            return None
        return importlib.machinery.PathFinder.find_spec(fullname, [self.folder])


def import_rospy() -> ModuleType:
    """rospy, reaching Debian's (or /opt/ros's) packages if the environment lacks them."""
    try:
        return importlib.import_module("rospy")
    except ImportError:
        pass
    for d in ros1_dist_packages():
        if str(d) not in sys.path:
            sys.path.append(str(d))
        if not any(isinstance(f, Ros1MessagesFirst) for f in sys.meta_path):
            sys.meta_path.insert(0, Ros1MessagesFirst(d))
        try:
            return importlib.import_module("rospy")
        except ImportError:
            continue
    raise ConfigError("ROS 1 is not installed here (no rospy in this environment, /usr/lib/python3/dist-packages or "
                      "/opt/ros/*): install Debian's " + " ".join(ROS1_DEBIAN_PACKAGES) +
                      " (as .ci/run does), or source your ROS setup.bash")


def ros1_available() -> bool:
    try:
        import_rospy()
    except ConfigError:
        return False
    return True


def init_ros1_node(name: str, *, wait_s: float, anonymous: bool = True) -> ModuleType:
    """rospy with this process registered as node ``name`` — once the ROS master answers, within
    ``wait_s`` seconds (``rospy.init_node`` alone waits for a master forever)."""
    rospy = import_rospy()
    import rosgraph

    uri = os.environ.get("ROS_MASTER_URI", "http://localhost:11311")
    deadline = time.monotonic() + wait_s
    previous = socket.getdefaulttimeout()
    socket.setdefaulttimeout(max(0.2, min(2.0, wait_s)))
    try:
        while True:
            try:
                rosgraph.Master(f"/{name}").getPid()
                break
            except Exception as err:         # refused, timed out, unresolvable: the master is not there (yet)
                if time.monotonic() >= deadline:
                    raise RobotError(f"no ROS master answers at {uri} within {wait_s:g} s ({type(err).__name__}); "
                                     "start roscore or set ROS_MASTER_URI (nav waits --wait seconds for it)") from err
                time.sleep(0.2)
    finally:
        socket.setdefaulttimeout(previous)
    rospy.init_node(name, anonymous=anonymous, disable_signals=True)
    return rospy
