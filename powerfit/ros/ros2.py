"""powerfit over ROS 2 (rclpy): the navigator's ``Robot`` and the sim node's link.

rclpy comes from ``pip install "powerfit[ros2]"`` (ROS 2 Jazzy's wheels on PyPI, over Fast DDS)
or from a sourced ROS 2 (``source /opt/ros/jazzy/setup.bash``), which wins where both exist: a
sourced setup puts its packages on ``PYTHONPATH``, ahead of the environment's.

Each ``Robot`` or node owns its rclpy context and executor (spun in a background thread), so two
in one process do not share a global one, and installs no signal handlers: the navigator's stop
flag (:mod:`powerfit.core.signals`) handles SIGINT and SIGTERM, and the robot is sent a stop.

:class:`Ros2Robot` keeps the contract of :class:`powerfit.ros.robot.Ros1Robot` (shared in
:class:`~powerfit.ros.robot.RosRobotCore`): wait for topics, hold on stale odometry or scan,
zero velocity on stop. It follows a simulated clock where one is published: a ROS 2 node's
``use_sim_time`` is its own parameter, not the graph's, so it is set when ``/clock`` has a
publisher. Mind the ROS 2 TurtleBot3 node's conventions: ``joint_states`` velocity is in m/s at
the wheel and ``battery_state.percentage`` is 0–100 (neither is used for control here; the SoC
comes from the voltage).
"""

from __future__ import annotations

import atexit
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

from powerfit.core.errors import ConfigError, ControlError
from powerfit.core.robot import RobotDescription
from powerfit.ros.robot import RosRobotCore, RosTopics

if TYPE_CHECKING:
    from powerfit.ros.telemetry import Telemetry

__all__ = ["ROS2_INSTALL_HINT", "Ros2Link", "Ros2Node", "Ros2Robot", "import_rclpy", "ros2_available"]

ROS2_INSTALL_HINT = ("pip install 'powerfit[ros2]' (ROS 2 Jazzy's wheels from PyPI) or source your ROS 2 "
                     "(`source /opt/ros/jazzy/setup.bash`)")
SIM_CLOCK_WAIT_S = 5.0        # for the first /clock message once use_sim_time is set


def import_rclpy() -> Any:
    try:
        import rclpy
    except ImportError as err:
        raise ConfigError(f"ROS 2 is not available here (no rclpy): {ROS2_INSTALL_HINT}; "
                          "or use --robot ros1 / sim") from err
    return rclpy


def ros2_available() -> bool:
    """Whether rclpy is installed here, found without importing it: a process that chose ROS 1
    looks up ``*_msgs`` in ROS 1's folder (:class:`powerfit.ros.Ros1MessagesFirst`), and rclpy
    imported there would take ROS 1's ``rosgraph_msgs``."""
    import importlib.util

    return importlib.util.find_spec("rclpy") is not None     # (a submodule's spec would import rclpy)


@dataclass
class Ros2Node:
    """One rclpy node in a context of its own, its executor spinning in a daemon thread."""

    rclpy: Any
    context: Any
    node: Any
    executor: Any
    thread: threading.Thread

    @classmethod
    def start(cls, name: str) -> Ros2Node:
        rclpy = import_rclpy()
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        ctx = rclpy.Context()
        try:
            rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
            node = rclpy.create_node(name, context=ctx)
        except Exception as err:        # rclpy's RCLError: no RMW implementation, a bad ROS_DOMAIN_ID, …
            raise ConfigError(f"ROS 2 did not start ({type(err).__name__}: {str(err).splitlines()[0]}); "
                              f"check ROS_DOMAIN_ID and RMW_IMPLEMENTATION, or {ROS2_INSTALL_HINT}") from err
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        spinner = threading.Thread(target=cls._spin, args=(ex, ctx), daemon=True, name=f"rclpy-{name}")
        spinner.start()
        out = cls(rclpy, ctx, node, ex, spinner)
        atexit.register(out.close)       # however the process ends: a live DDS participant at exit aborts it
        return out

    @staticmethod
    def _spin(ex: Any, ctx: Any) -> None:
        from rclpy.executors import ExternalShutdownException

        try:
            while ctx.ok():
                ex.spin_once(timeout_sec=0.05)
        except (ExternalShutdownException, RuntimeError):       # the context shut down under it
            pass

    def publishers_of(self, topic: str) -> int:
        return int(self.node.count_publishers(topic))

    def use_sim_time(self) -> None:
        from rclpy.parameter import Parameter

        self.node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])

    def close(self) -> None:
        if not self.context.ok():
            return
        self.context.try_shutdown()          # the spinner sees it within its 50 ms wait and ends
        self.thread.join(timeout=2.0)
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()


def _qos(depth: int, sensor: bool) -> Any:
    from rclpy.qos import qos_profile_sensor_data

    return qos_profile_sensor_data if sensor else depth


class Ros2Link:
    """The sim node over rclpy (:class:`powerfit.ros.node.Link`): ``turtlebot3_node``'s QoS (the
    lidar's sensor-data QoS, reliable depth 10 for the rest)."""

    ros2 = True

    def __init__(self, node_name: str = "turtlebot3_node") -> None:
        from powerfit.ros.node import message_classes

        self.ros = Ros2Node.start(node_name)
        self.msg = message_classes(ros2=True)

    def owns_clock(self, speed: float) -> bool:
        return speed != 1.0

    def publisher(self, topic: str, kind: Any, depth: int, *, sensor: bool = False) -> Any:
        return self.ros.node.create_publisher(kind, topic, _qos(depth, sensor))

    def subscribe(self, topic: str, kind: Any, callback: Callable[[Any], None]) -> None:
        self.ros.node.create_subscription(kind, topic, callback, 10)

    def stamp(self, epoch_s: float) -> Any:
        from builtin_interfaces.msg import Time

        sec = int(epoch_s // 1)
        return Time(sec=sec, nanosec=min(999_999_999, round((epoch_s - sec) * 1e9)))

    def ok(self) -> bool:
        return bool(self.ros.context.ok())

    def close(self) -> None:
        self.ros.close()


class Ros2Robot(RosRobotCore):
    def __init__(self, params: RobotDescription, topics: RosTopics = RosTopics(), *, wait_s: float = 10.0,
                 stale_s: float = 0.5, origin: tuple[float, ...] = (0.0, 0.0, 0.0),
                 map_from_tf: bool = False, node_name: str = "powerfit_nav") -> None:
        super().__init__(params, topics, wait_s, stale_s, origin, map_from_tf)
        import_rclpy()
        from geometry_msgs.msg import Twist, TwistStamped
        from nav_msgs.msg import Odometry
        from rclpy.qos import qos_profile_sensor_data
        from sensor_msgs.msg import BatteryState, LaserScan

        tf_kind: Any = None
        if map_from_tf:
            try:
                from tf2_msgs.msg import TFMessage
                tf_kind = TFMessage
            except ImportError as err:
                raise ConfigError("--localization tf needs tf2_msgs, which PyPI's ROS 2 wheels lack: source your "
                                  "ROS 2 (`source /opt/ros/jazzy/setup.bash`), or use --localization scan") from err
        self._Twist, self._TwistStamped = Twist, TwistStamped
        self.ros = Ros2Node.start(node_name)
        node = self.node = self.ros.node
        self._pub = node.create_publisher(TwistStamped if topics.cmd_vel_stamped else Twist, topics.cmd_vel, 10)
        battery_kind = BatteryState if topics.battery_fields is None else self._published_type(topics.battery)
        for key, name, kind in (("odom", topics.odom, Odometry), ("scan", topics.scan, LaserScan),
                                ("battery", topics.battery, battery_kind)):
            node.create_subscription(kind, name, self._keep(key), qos_profile_sensor_data)
        if tf_kind is not None:
            node.create_subscription(tf_kind, "/tf", self._keep("tf"), 20)
        try:
            try:
                self._wait_for_topics("is the robot (or `powerfit simulate robot --ros2`) running on this ROS_DOMAIN_ID")
            except ControlError:
                self._wrong_types({topics.odom: "nav_msgs/msg/Odometry", topics.scan: "sensor_msgs/msg/LaserScan",
                                   topics.battery: "sensor_msgs/msg/BatteryState"})
                raise
            self.sim_time = self.ros.publishers_of("/clock") > 0
            if self.sim_time:          # the robot is simulated and owns the clock: follow it, as use_sim_time:=true would
                self.ros.use_sim_time()
                deadline = time.monotonic() + SIM_CLOCK_WAIT_S
                while self._now() <= 0.0:
                    if time.monotonic() > deadline:
                        raise ControlError(f"/clock has a publisher but no message came within {SIM_CLOCK_WAIT_S:g} s")
                    time.sleep(0.01)
                self._t0 = self._now()
        except BaseException:
            self.ros.close()
            raise

    def _wrong_types(self, expected: dict[str, str]) -> None:
        """A topic that is there but carries another type (DDS delivers nothing then): say so."""
        for topic, want in expected.items():     # (the graph's own list holds this node's subscription's type)
            have = sorted({info.topic_type for info in self.node.get_publishers_info_by_topic(topic)})
            if have and want not in have:
                raise ControlError(f"{topic} carries {', '.join(have)}, not {want}: name the right topic "
                                   "(--odom-topic, --scan-topic, --battery-topic)")

    @cached_property
    def telemetry(self) -> Telemetry:
        """The drive's plan, horizon, energy and SoC on topics (:mod:`powerfit.ros.telemetry`)."""
        from powerfit.ros.telemetry import Telemetry

        return Telemetry(self.ros)

    def _published_type(self, topic: str) -> Any:
        """The message class of what ``topic`` carries, for a battery read by its fields: the type its
        publishers advertise, imported from its Python package (ROS 2 decodes only types it has)."""
        import importlib

        deadline = time.monotonic() + self.wait_s
        while time.monotonic() < deadline:
            types = dict(self.node.get_topic_names_and_types()).get(topic)
            if types:
                pkg, _, name = types[0].partition("/msg/")
                try:
                    return getattr(importlib.import_module(f"{pkg}.msg"), name)
                except (ImportError, AttributeError) as err:
                    raise ConfigError(f"{topic} carries {types[0]}, whose Python package ({pkg}) is not installed "
                                      "here: install it or source its workspace to read its fields over ROS 2") from err
            time.sleep(0.05)
        raise ControlError(f"no publisher of {topic} within {self.wait_s:g} s: is the robot running on this "
                           "ROS_DOMAIN_ID?")

    def _now(self) -> float:
        return float(self.node.get_clock().now().nanoseconds) / 1e9

    def _stamp_s(self, msg: Any) -> float:
        stamp = getattr(getattr(msg, "header", None), "stamp", None)
        if stamp is None:                      # a message without a header: when it arrived
            return self._now()
        return float(stamp.sec + stamp.nanosec / 1e9)

    def _publish(self, v: float, w: float) -> None:
        if not self.ros.context.ok():
            return
        twist = self._Twist()
        twist.linear.x, twist.angular.z = float(v), float(w)
        if self.topics.cmd_vel_stamped:
            msg = self._TwistStamped()
            msg.header.stamp, msg.header.frame_id = self.node.get_clock().now().to_msg(), "base_link"
            msg.twist = twist
            self._pub.publish(msg)
        else:
            self._pub.publish(twist)
