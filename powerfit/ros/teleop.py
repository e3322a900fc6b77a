"""``powerfit simulate teleop --ros1``: the thesis's teleop programs, driving a robot over ``/cmd_vel``.

The operator of :class:`powerfit.sim.teleop.TeleopDriver` — keyboard steps, manoeuvres, turning
back before walls — sees the robot only through ROS: walls ahead come from the lidar scan.
Commands go out at 10 Hz on the ROS clock (``/use_sim_time`` respected); a zero command is sent
at the end, on Ctrl-C or SIGTERM.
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

__all__ = ["drive_teleop_ros1"]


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


def drive_teleop_ros1(params: RobotDescription, minutes: float, *, seed: int = 0, cmd_topic: str = "/cmd_vel",
                      scan_topic: str = "/scan", wait_s: float = 10.0, progress: Any = None,
                      stop: StopFlag | None = None) -> TeleopDriver:
    """Drive a robot over ROS 1 with the teleop programs for ``minutes`` (its ROS clock); a stop is
    sent at the end, on an error and on a signal. With ``stop`` (from
    :func:`~powerfit.core.signals.stop_on_signals`) a signal is only recorded inside the loop, which
    then ends: an interrupt raised inside rospy's ``publish`` would break its lock."""
    rospy = import_rospy()
    from geometry_msgs.msg import Twist
    from sensor_msgs.msg import LaserScan

    init_ros1_node("powerfit_teleop", wait_s=wait_s)
    view = _RobotView(params)
    pub = rospy.Publisher(cmd_topic, Twist, queue_size=1)
    rospy.Subscriber(scan_topic, LaserScan, view.on_scan, queue_size=1)
    deadline = time.monotonic() + wait_s
    while view.scan is None or pub.get_num_connections() == 0:
        if time.monotonic() > deadline:
            what = f"no scan on {scan_topic}" if view.scan is None else f"nobody subscribes {cmd_topic}"
            raise ControlError(f"{what} within {wait_s:g} s: is `powerfit simulate robot --ros1` (or the robot) running?")
        time.sleep(0.02)
    driver = TeleopDriver(seed)

    def send(v: float, w: float) -> None:
        msg = Twist()
        msg.linear.x, msg.angular.z = float(v), float(w)
        pub.publish(msg)

    stop = stop if stop is not None else StopFlag()
    t0 = rospy.get_time()
    next_t = t0
    try:
        while not stop.raised and (now := rospy.get_time()) - t0 < minutes * 60:
            with stop.deferred():
                if now < next_t:
                    time.sleep(0.002)
                    continue
                next_t += CONTROL_PERIOD_S
                view.t_s = now - t0
                send(*driver.command(view))
                if progress is not None:
                    progress(view.t_s)
    finally:
        for _ in range(3):
            send(0.0, 0.0)
            time.sleep(0.02)
        rospy.signal_shutdown("teleop done")
    return driver
