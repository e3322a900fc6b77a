"""``powerfit record --ros2``: a ROS 2 robot's topics to a ROS 2 bag (MCAP), as ``ros2 bag record``
would write it — PyPI's ROS 2 wheels have no ``ros2`` command line.

Each topic is subscribed raw (the CDR bytes as they came, nothing decoded and encoded again)
with the reliability its publishers offer (a best-effort lidar, reliable odometry), and written
by rosbags' ROS 2 bag writer with the message definitions of ROS 2 Jazzy. Messages are stamped
on the node's clock when they arrive, as ``ros2 bag record`` does; where ``/clock`` has a
publisher (a simulated robot) that is the simulated clock, as ``--use-sim-time`` records. The
bag appears at its path when recording ends (Ctrl-C, SIGTERM or ``--duration``) with everything
received until then; a topic with no publisher within the wait is refused, naming it — except
``/cmd_vel``, which has one only once something drives the robot, and is recorded from then.
"""

from __future__ import annotations

import importlib
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from powerfit.core.errors import ConfigError, ControlError
from powerfit.core.outputs import atomic_path
from powerfit.core.signals import StopFlag
from powerfit.ros.ros2 import Ros2Node

__all__ = ["DEFAULT_TOPICS", "LATE_TOPICS", "Recording", "record_ros2"]

#: what ``turtlebot3_node`` and its lidar publish, and the commands it is sent
DEFAULT_TOPICS = ("/odom", "/joint_states", "/battery_state", "/imu", "/scan", "/cmd_vel")
#: topics with a publisher only once someone drives (teleop, nav): recorded from when one appears
LATE_TOPICS = {"/cmd_vel": "geometry_msgs/msg/Twist"}


@dataclass
class Recording:
    """What a recording wrote: messages per topic and the time it covered."""

    path: Path
    counts: dict[str, int] = field(default_factory=dict)
    types: dict[str, str] = field(default_factory=dict)
    duration_s: float = 0.0

    @property
    def messages(self) -> int:
        return sum(self.counts.values())


def _message_class(type_name: str, topic: str) -> Any:
    """``sensor_msgs/msg/Imu`` -> the class, from the installed message packages."""
    package, _, name = type_name.partition("/msg/")
    try:
        return getattr(importlib.import_module(f"{package}.msg"), name)
    except (ImportError, AttributeError) as err:
        raise ConfigError(f"{topic}: its type {type_name} is not installed here (PyPI's ROS 2 wheels bring "
                          "geometry, nav, sensor, std and rosgraph messages); leave the topic out with --topic, or "
                          "source a ROS 2 that has it") from err


def _qos(node: Any, topic: str) -> Any:
    """Reliable where every publisher is, else best effort (a reliable reader misses best-effort writers)."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    offered = [info.qos_profile.reliability for info in node.get_publishers_info_by_topic(topic)]
    reliable = offered and all(r == ReliabilityPolicy.RELIABLE for r in offered)
    return QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT)


def _wait_for(node: Any, topics: Sequence[str], wait_s: float) -> dict[str, str]:
    """Each topic's type, once every topic but the late ones (:data:`LATE_TOPICS`) has a
    publisher; a late topic not there yet takes its usual type."""
    deadline = time.monotonic() + wait_s
    while True:
        graph = {name: types for name, types in node.get_topic_names_and_types()}
        there = {t for t in topics if t in graph and node.count_publishers(t) > 0}
        missing = [t for t in topics if t not in there and t not in LATE_TOPICS]
        if not missing:
            return {t: graph[t][0] if t in there else LATE_TOPICS[t] for t in topics}
        if time.monotonic() > deadline:
            raise ControlError(f"no publisher of {', '.join(missing)} within {wait_s:g} s: is the robot (or `powerfit "
                               "simulate robot --ros2`) running on this ROS_DOMAIN_ID, and are the names right "
                               "(--topic)?")
        time.sleep(0.1)


def record_ros2(output: Path, topics: Sequence[str] = DEFAULT_TOPICS, *, wait_s: float = 10.0,
                duration_s: float | None = None, stop: StopFlag | None = None, force: bool = False,
                progress: Any = None, started: Any = None) -> Recording:
    """Record ``topics`` to the ROS 2 bag folder ``output`` (MCAP) until ``stop`` or ``duration_s``
    (on the node's clock); ``started(types)`` is called once every topic is subscribed,
    ``progress(seconds, messages)`` about once a second."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    stop = stop if stop is not None else StopFlag()
    ros = Ros2Node.start("powerfit_record")
    try:
        types = _wait_for(ros.node, list(topics), wait_s)
        if ros.publishers_of("/clock") > 0:
            ros.use_sim_time()
        classes = {t: _message_class(types[t], t) for t in topics}
        typestore = get_typestore(Stores.ROS2_JAZZY)
        out = Recording(Path(output), {t: 0 for t in topics}, types)
        lock = threading.Lock()
        clock = ros.node.get_clock()
        with atomic_path(Path(output), force=force) as tmp:
            writer = Writer(tmp, version=9, storage_plugin=StoragePlugin.MCAP)
            writer.open()
            try:
                conns = {t: writer.add_connection(t, types[t], typestore=typestore) for t in topics}
                first: list[int] = []

                def keep(topic: str) -> Any:
                    def callback(data: bytes) -> None:
                        stamp = clock.now().nanoseconds
                        with lock:
                            writer.write(conns[topic], stamp, data)
                            out.counts[topic] += 1
                            if not first:
                                first.append(stamp)
                            out.duration_s = (stamp - first[0]) / 1e9
                    return callback

                for t in topics:
                    ros.node.create_subscription(classes[t], t, keep(t), _qos(ros.node, t), raw=True)
                if started is not None:
                    started(types)
                shown = time.monotonic()
                while not stop.raised and (duration_s is None or out.duration_s < duration_s):
                    time.sleep(0.05)
                    if progress is not None and time.monotonic() - shown >= 1.0:
                        shown = time.monotonic()
                        progress(out.duration_s, out.messages)
            except KeyboardInterrupt:          # Ctrl-C is how a recording ends: keep what came
                if not stop.raised:
                    raise
            finally:
                ros.close()                    # no callback writes after this
                writer.close()
            if out.messages == 0:
                raise ControlError(f"{output}: no message arrived on {', '.join(topics)}; nothing was recorded")
        return out
    finally:
        ros.close()
