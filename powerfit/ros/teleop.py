"""``powerfit simulate teleop --ros1|--ros2``: the thesis's teleop programs, driving a robot over ``/cmd_vel``.

The operator of :class:`powerfit.sim.teleop.TeleopDriver` — keyboard steps, manoeuvres, turning
back before walls — sees the robot only through ROS: walls ahead come from the lidar scan.
Commands go out at 10 Hz on the ROS clock (ROS 1's ``/use_sim_time`` respected; on ROS 2 the
robot's ``/clock`` followed where it publishes one); a zero command is sent at the end, on
Ctrl-C or SIGTERM. The middleware is a small link (:class:`_Ros1Link`, :class:`_Ros2Link`).
"""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np

from powerfit.core.errors import ControlError
from powerfit.core.robot import RobotDescription
from powerfit.core.signals import StopFlag
from powerfit.ros import import_rospy, init_ros1_node
from powerfit.sim.teleop import CONTROL_PERIOD_S, TeleopDriver

__all__ = ["drive_teleop"]


class _RobotView:
    """What the teleop operator needs to know of the robot, from its scan: ``t_s``, ``clearance_ahead``, ``p``."""

    def __init__(self, params: RobotDescription) -> None:
        self.p = params
        self.t_s = 0.0
        self.scan: Any = None
        self.lock = threading.Lock()

    def on_scan(self, msg: Any) -> None:
        with self.lock:
            self.scan = msg

    def clearance_ahead(self, distance_m: float) -> float:
        with self.lock:
            sc = self.scan
        r = np.asarray(sc.ranges, float)
        a = sc.angle_min + np.arange(r.size) * sc.angle_increment
        ok = np.isfinite(r) & (r >= sc.range_min) & (r <= sc.range_max)
        if not ok.any():
            return float("inf")
        return float(np.min(np.hypot(r[ok] * np.cos(a[ok]) - distance_m, r[ok] * np.sin(a[ok]))))


class _Ros1Link:
    def __init__(self, view: _RobotView, cmd_topic: str, scan_topic: str, wait_s: float) -> None:
        self.rospy = rospy = import_rospy()
        from geometry_msgs.msg import Twist
        from sensor_msgs.msg import LaserScan

        init_ros1_node("powerfit_teleop", wait_s=wait_s)
        self._Twist = Twist
        self.pub = rospy.Publisher(cmd_topic, Twist, queue_size=1)
        rospy.Subscriber(scan_topic, LaserScan, view.on_scan, queue_size=1)

    def connected(self) -> bool:
        return bool(self.pub.get_num_connections() > 0)

    def clock_ready(self) -> None:
        """(ROS 1's clock is the master's /use_sim_time: nothing to do.)"""

    def now(self) -> float:
        return float(self.rospy.get_time())

    def send(self, v: float, w: float) -> None:
        msg = self._Twist()
        msg.linear.x, msg.angular.z = float(v), float(w)
        self.pub.publish(msg)

    def close(self) -> None:
        self.rospy.signal_shutdown("teleop done")


class _Ros2Link:
    def __init__(self, view: _RobotView, cmd_topic: str, scan_topic: str, wait_s: float) -> None:
        from geometry_msgs.msg import Twist
        from rclpy.qos import qos_profile_sensor_data
        from sensor_msgs.msg import LaserScan

        from powerfit.ros.ros2 import Ros2Node

        self.ros = Ros2Node.start("powerfit_teleop")
        self._Twist = Twist
        self.pub = self.ros.node.create_publisher(Twist, cmd_topic, 10)
        self.ros.node.create_subscription(LaserScan, scan_topic, view.on_scan, qos_profile_sensor_data)

    def connected(self) -> bool:
        return bool(self.pub.get_subscription_count() > 0)

    def clock_ready(self) -> None:
        """Follow the robot's /clock where it publishes one (a simulated robot)."""
        if self.ros.publishers_of("/clock") > 0:
            self.ros.use_sim_time()
            deadline = time.monotonic() + 5.0
            while self.now() <= 0.0:
                if time.monotonic() > deadline:
                    raise ControlError("/clock has a publisher but no message came within 5 s")
                time.sleep(0.01)

    def now(self) -> float:
        return float(self.ros.node.get_clock().now().nanoseconds) / 1e9

    def send(self, v: float, w: float) -> None:
        if self.ros.context.ok():
            msg = self._Twist()
            msg.linear.x, msg.angular.z = float(v), float(w)
            self.pub.publish(msg)

    def close(self) -> None:
        self.ros.close()


def drive_teleop(params: RobotDescription, minutes: float, *, ros2: bool = False, seed: int = 0,
                 cmd_topic: str = "/cmd_vel", scan_topic: str = "/scan", wait_s: float = 10.0, progress: Any = None,
                 stop: StopFlag | None = None) -> TeleopDriver:
    """Drive a robot over ROS 1 (or ROS 2) with the teleop programs for ``minutes`` (its ROS
    clock); a stop is sent at the end, on an error and on a signal. With ``stop`` (from
    :func:`~powerfit.core.signals.stop_on_signals`) a signal is only recorded inside the loop, which
    then ends: an interrupt raised inside rospy's ``publish`` would break its lock."""
    view = _RobotView(params)
    link = (_Ros2Link if ros2 else _Ros1Link)(view, cmd_topic, scan_topic, wait_s)
    try:
        deadline = time.monotonic() + wait_s
        while view.scan is None or not link.connected():
            if time.monotonic() > deadline:
                what = f"no scan on {scan_topic}" if view.scan is None else f"nobody subscribes {cmd_topic}"
                node = "--ros2" if ros2 else "--ros1"
                raise ControlError(f"{what} within {wait_s:g} s: is `powerfit simulate robot {node}` (or the robot) "
                                   "running" + (" on this ROS_DOMAIN_ID?" if ros2 else "?"))
            time.sleep(0.02)
        link.clock_ready()
    except BaseException:
        link.close()
        raise
    driver = TeleopDriver(seed)
    stop = stop if stop is not None else StopFlag()
    t0 = link.now()
    next_t = t0
    try:
        while not stop.raised and (now := link.now()) - t0 < minutes * 60:
            with stop.deferred():
                if now < next_t:
                    time.sleep(0.002)
                    continue
                next_t += CONTROL_PERIOD_S
                view.t_s = now - t0
                link.send(*driver.command(view))
                if progress is not None:
                    progress(view.t_s)
    finally:
        for _ in range(3):
            link.send(0.0, 0.0)
            time.sleep(0.02)
        link.close()
    return driver
