"""``powerfit simulate robot --ros1|--ros2``: the simulator as a live robot node, like ``turtlebot3_core``
(ROS 1) or ``turtlebot3_node`` (ROS 2).

Subscribes ``/cmd_vel`` (``geometry_msgs/Twist``, or ``TwistStamped`` where configured, as
Jazzy's Nav2 can send; a command older than 0.5 s is dropped, as the firmware's motor timeout
does); publishes ``/odom`` (odometry from zero at the start pose: distance from the wheel
encoders, heading from the gyro or the encoders as the platform's ``sensors.odometry_heading``
says, as the robot's firmware does), ``/joint_states``, ``/battery_state`` (voltage and the
ACS712 current, in the middleware's conventions: the ROS 2 firmware's 0–100 percentage, wheel
velocity in m/s) and ``/battery_current_raw`` at 30 Hz, ``/imu`` at 200 Hz, ``/scan`` (LDS-01,
sensor-data QoS on ROS 2) at 5 Hz, ``/tf`` (where ``tf2_msgs`` exists: not among PyPI's ROS 2
wheels) and the simulator's true pose on ``/powerfit/true_pose`` (``PoseStamped`` in the map
frame: a test or a report judges by it, never the navigator), with the physics of
:mod:`powerfit.sim`. In real time by default; with ``speed`` ≠ 1 (or ROS 1's ``/use_sim_time``
already set) it owns the clock: it publishes ``/clock`` (and sets ``/use_sim_time`` on ROS 1;
a ROS 2 node follows it with ``use_sim_time``, which ``nav --robot ros2`` sets when it sees
``/clock``) and runs ``speed`` times faster than the wall. Stamps are epoch time (on its own
clock: the wall clock at the start + simulated time). On exit it can write the truth (true
power at every physics step, energy, collisions) for tests and reports.

The node's messages are built once for both middlewares (:class:`_Core`, keyword fields only,
which rospy's and rclpy's messages both take); what differs — publishers, stamps, the clock,
shutdown — is a :class:`Link`: :class:`Ros1Link` here, ``Ros2Link`` in :mod:`powerfit.ros.ros2`.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Protocol

import numpy as np

from powerfit.core.numbers import measured
from powerfit.core.signals import StopFlag
from powerfit.ros import import_rospy, init_ros1_node
from powerfit.ros.robot import to_odom
from powerfit.sim import SimRobot, Simulator, sensors

__all__ = ["CMD_TIMEOUT_S", "TRUE_POSE_TOPIC", "Link", "Ros1Link", "SimNodeSettings", "run_sim_node"]

CMD_TIMEOUT_S = 0.5          # turtlebot3_core's CONTROL_MOTOR_TIMEOUT
TICK_S = 1.0 / 30.0
IMU_PERIOD_S = 1.0 / 200.0
TRUE_POSE_TOPIC = "/powerfit/true_pose"


@dataclass(frozen=True, slots=True)
class SimNodeSettings:
    speed: float = 1.0
    duration_s: float | None = None
    truth: Path | None = None
    node_name: str = "turtlebot3_core"
    wait_s: float = 10.0                     # for the ROS master to answer (ROS 1)
    twist_stamped: bool = False              # /cmd_vel as geometry_msgs/TwistStamped


class Link(Protocol):
    """What the node needs of a ROS client library."""

    ros2: bool
    msg: SimpleNamespace          # the message classes, by name

    def owns_clock(self, speed: float) -> bool:
        """Whether the node publishes ``/clock`` (and prepares the middleware for it)."""
        ...

    def publisher(self, topic: str, kind: Any, depth: int, *, sensor: bool = False) -> Any:
        """A publisher (``.publish(msg)``); ``sensor``: sensor-data QoS where the middleware has QoS."""
        ...

    def subscribe(self, topic: str, kind: Any, callback: Callable[[Any], None]) -> None: ...

    def stamp(self, epoch_s: float) -> Any: ...

    def ok(self) -> bool: ...

    def close(self) -> None: ...


def message_classes(ros2: bool) -> SimpleNamespace:
    """The node's message classes, from rospy's or rclpy's packages (same names in both)."""
    from geometry_msgs.msg import PoseStamped, Quaternion, TransformStamped, Twist, TwistStamped, Vector3
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import BatteryState, Imu, JointState, LaserScan
    from std_msgs.msg import UInt16
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:           # PyPI's ROS 2 wheels have no tf2_msgs: no /tf then
        TFMessage = None
    return SimpleNamespace(Quaternion=Quaternion, TransformStamped=TransformStamped, Vector3=Vector3,
                           PoseStamped=PoseStamped, Twist=Twist, TwistStamped=TwistStamped, Odometry=Odometry,
                           Clock=Clock, BatteryState=BatteryState, Imu=Imu, JointState=JointState,
                           LaserScan=LaserScan, UInt16=UInt16, TFMessage=TFMessage, ros2=ros2)


class Ros1Link:
    """rospy: a node on the ROS master; ``/use_sim_time`` is the master's parameter."""

    ros2 = False

    def __init__(self, settings: SimNodeSettings) -> None:
        self.rospy = import_rospy()
        init_ros1_node(settings.node_name, wait_s=settings.wait_s, anonymous=False)
        self.msg = message_classes(ros2=False)

    def owns_clock(self, speed: float) -> bool:
        own = speed != 1.0 or bool(self.rospy.get_param("/use_sim_time", False))
        if own:
            self.rospy.set_param("/use_sim_time", True)
        return own

    def publisher(self, topic: str, kind: Any, depth: int, *, sensor: bool = False) -> Any:
        return self.rospy.Publisher(topic, kind, queue_size=depth)

    def subscribe(self, topic: str, kind: Any, callback: Callable[[Any], None]) -> None:
        self.rospy.Subscriber(topic, kind, callback, queue_size=10)

    def stamp(self, epoch_s: float) -> Any:
        return self.rospy.Time.from_sec(epoch_s)

    def ok(self) -> bool:
        return not self.rospy.is_shutdown()

    def close(self) -> None:
        self.rospy.signal_shutdown("powerfit sim node done")


def _quat(M: SimpleNamespace, yaw: float) -> Any:
    return M.Quaternion(x=0.0, y=0.0, z=float(np.sin(yaw / 2)), w=float(np.cos(yaw / 2)))


class _Core:
    """What the robot's firmware node publishes, each message built from the simulator's state."""

    def __init__(self, link: Link, sim: Simulator, rng: np.random.Generator, t0: float, own_clock: bool) -> None:
        M = self.msg = link.msg
        self.link, self.sim, self.rng, self.t0 = link, sim, rng, t0
        self.start = sim.pose
        pubs = [("/odom", M.Odometry, 10, False), ("/joint_states", M.JointState, 10, False),
                ("/battery_state", M.BatteryState, 10, False), ("/battery_current_raw", M.UInt16, 10, False),
                ("/imu", M.Imu, 50, False), ("/scan", M.LaserScan, 2, True),
                (TRUE_POSE_TOPIC, M.PoseStamped, 10, False)]
        if M.TFMessage is not None:
            pubs.append(("/tf", M.TFMessage, 10, False))
        self.pubs = {name: link.publisher(name, kind, q, sensor=sensor) for name, kind, q, sensor in pubs}
        self.clock_pub = link.publisher("/clock", M.Clock, 10) if own_clock else None
        self.seq = 0

    def stamp(self, t_s: float) -> Any:
        return self.link.stamp(self.t0 + t_s)

    def clock(self, now: Any) -> None:
        """``/clock`` at the tick, where the node owns the clock."""
        if self.clock_pub is not None:
            self.clock_pub.publish(self.msg.Clock(clock=now))

    def imu(self, steps: np.ndarray) -> None:
        """The IMU at 200 Hz, from the physics steps ``steps`` of the last tick (the clock with it,
        as Gazebo's ticks)."""
        M, tr = self.msg, self.sim.trace
        sub = steps[::max(1, round(IMU_PERIOD_S / self.sim.dt_s))]
        if not sub.size:
            return
        im = sensors.imu(self.sim.p, tr, sub, self.rng)
        for k, i in enumerate(sub):
            m = M.Imu()
            m.header.stamp, m.header.frame_id = self.stamp(float(tr["t_s"][i])), "imu_link"
            self.clock(m.header.stamp)
            m.orientation = _quat(M, float(im["yaw"][k]))
            m.angular_velocity = M.Vector3(x=0.0, y=0.0, z=float(im["gz"][k]))
            m.linear_acceleration = M.Vector3(x=float(im["ax"][k]), y=float(im["ay"][k]), z=float(im["az"][k]))
            self.pubs["/imu"].publish(m)

    def odometry(self, ob: Any, now: Any) -> None:
        """``/odom`` and its ``/tf`` (odom starts at zero, as on the robot), ``/joint_states`` and the true pose."""
        M, p = self.msg, self.sim.p
        self.seq += 1
        ox, oy, oth = to_odom(self.start, ob.x, ob.y, ob.theta)
        od = M.Odometry()
        if not M.ros2:                    # (a ROS 2 header has no sequence number)
            od.header.seq = self.seq
        od.header.stamp, od.header.frame_id, od.child_frame_id = now, "odom", "base_footprint"
        od.pose.pose.position.x, od.pose.pose.position.y = ox, oy
        od.pose.pose.orientation = _quat(M, oth)
        od.twist.twist.linear.x, od.twist.twist.angular.z = float(ob.v_mps), float(ob.omega_radps)
        self.pubs["/odom"].publish(od)
        if M.TFMessage is not None:
            tf = M.TransformStamped()
            tf.header.stamp, tf.header.frame_id, tf.child_frame_id = now, "odom", "base_footprint"
            tf.transform.translation = M.Vector3(x=ox, y=oy, z=0.0)
            tf.transform.rotation = _quat(M, oth)
            self.pubs["/tf"].publish(M.TFMessage(transforms=[tf]))
        js = M.JointState()
        js.header.stamp, js.header.frame_id = now, "base_link"
        js.name = ["wheel_left_joint", "wheel_right_joint"]
        enc = sensors.odometry(p, self.sim.trace, np.array([len(self.sim.trace) - 1]))
        js.position = [float(enc["pos_l"][0]), float(enc["pos_r"][0])]
        vel = p.firmware.joint_velocity(np.array([enc["vel_l"][0], enc["vel_r"][0]], float),
                                        p.geometry.wheel_radius_m, ros2=M.ros2)
        js.velocity = [float(vel[0]), float(vel[1])]
        js.effort = [0.0, 0.0]
        self.pubs["/joint_states"].publish(js)
        true = M.PoseStamped()
        true.header.stamp, true.header.frame_id = now, "map"
        true.pose.position.x, true.pose.position.y = float(self.sim.x), float(self.sim.y)
        true.pose.orientation = _quat(M, float(self.sim.theta))
        self.pubs[TRUE_POSE_TOPIC].publish(true)

    def battery(self, now: Any) -> None:
        """``/battery_state`` (the firmware's conventions) and the ACS712's raw counts."""
        M, p = self.msg, self.sim.p
        bat = sensors.battery(p, self.sim.trace, self.sim.trace["t_s"][-1:], self.rng)
        bs = M.BatteryState()
        bs.header.stamp = now
        bs.voltage = float(bat["voltage"][0])
        bs.current = -float(bat["current"][0])          # ROS: negative while discharging
        bs.charge = bs.capacity = float("nan")
        bs.design_capacity = float(p.battery.capacity_ah)
        bs.percentage = float(p.firmware.battery_percentage(bs.voltage, ros2=M.ros2))
        bs.power_supply_status, bs.power_supply_health, bs.power_supply_technology = 2, 0, 3
        bs.present = True
        self.pubs["/battery_state"].publish(bs)
        self.pubs["/battery_current_raw"].publish(M.UInt16(data=int(bat["counts"][0])))

    def scan(self, ranges: np.ndarray, now: Any) -> None:
        sn = self.sim.p.sensors
        inc = 2 * np.pi / sn.lidar_beams
        sc = self.msg.LaserScan()
        sc.header.stamp, sc.header.frame_id = now, "base_scan"
        sc.angle_min, sc.angle_max, sc.angle_increment = 0.0, float(2 * np.pi - inc), float(inc)
        sc.time_increment, sc.scan_time = 1.0 / sn.lidar_rate_hz / sn.lidar_beams, 1.0 / sn.lidar_rate_hz
        sc.range_min, sc.range_max = float(sn.lidar_range_min_m), float(sn.lidar_range_max_m)
        sc.ranges = ranges.astype(np.float32).tolist()
        sc.intensities = [100.0] * sn.lidar_beams
        self.pubs["/scan"].publish(sc)


def run_sim_node(sim: Simulator, settings: SimNodeSettings, *, link: Link | None = None, seed: int = 0,
                 ready: threading.Event | None = None, stop: StopFlag | None = None) -> dict[str, Any]:
    """Run until shutdown (Ctrl-C, SIGTERM, ``rosnode kill``) or ``duration_s``; returns the truth summary.

    ``link``: the middleware (default ROS 1). With ``stop`` (from
    :func:`~powerfit.core.signals.stop_on_signals`) a signal is only recorded while a tick runs,
    and ends the loop after it: an interrupt raised inside rospy's ``publish`` leaves the
    publisher's lock half-taken, and its failing release then replaces the interrupt (no truth
    written)."""
    link = link if link is not None else Ros1Link(settings)
    own_clock = link.owns_clock(settings.speed)
    robot = SimRobot(sim, seed=seed)
    t0 = time.time()
    core = _Core(link, sim, np.random.default_rng([seed, 23]), t0, own_clock)
    cmd = {"v": 0.0, "w": 0.0, "t": -np.inf}
    lock = threading.Lock()

    def on_cmd(msg: Any) -> None:
        twist = msg.twist if settings.twist_stamped else msg
        with lock:
            cmd.update(v=float(twist.linear.x), w=float(twist.angular.z), t=sim.t_s)

    M = link.msg
    link.subscribe("/cmd_vel", M.TwistStamped if settings.twist_stamped else M.Twist, on_cmd)
    scans = 0
    wall0 = time.monotonic()
    if ready is not None:
        ready.set()
    stop = stop if stop is not None else StopFlag()
    try:
        while link.ok() and not stop.raised and (settings.duration_s is None or sim.t_s < settings.duration_s):
            with stop.deferred():        # (a signal now is recorded, and ends the loop after this tick)
                with lock:
                    fresh = sim.t_s - cmd["t"] <= CMD_TIMEOUT_S
                    v, w = (cmd["v"], cmd["w"]) if fresh else (0.0, 0.0)
                n0 = len(sim.trace)
                robot.command(v, w, TICK_S)
                ob = robot.observe()
                core.imu(np.arange(n0, len(sim.trace)))
                now = core.stamp(sim.t_s)
                core.clock(now)
                core.odometry(ob, now)
                core.battery(now)
                if robot.scans != scans:
                    scans = robot.scans
                    core.scan(robot.ranges, now)
                lag = wall0 + sim.t_s / settings.speed - time.monotonic()
                if lag > 0:
                    time.sleep(lag)
    except KeyboardInterrupt:
        pass
    finally:
        link.close()
    truth = {"t_s": float(sim.t_s), "energy_j": sim.energy_j, "collisions": len(sim.collisions),
             "pose": [sim.x, sim.y, sim.theta], "stamp0_s": t0, "radius_m": sim.p.geometry.robot_radius_m}
    if settings.truth is not None:
        _write_truth(sim, settings.truth, truth)
    return truth


def _write_truth(sim: Simulator, path: Path, summary: dict[str, Any]) -> None:
    import pandas as pd

    from powerfit.core.outputs import atomic_path

    tr = sim.trace
    frame = pd.DataFrame({"t_s": tr["t_s"], "stamp_s": summary["stamp0_s"] + tr["t_s"], "power_w": tr["power_w"],
                          "x": tr["x"], "y": tr["y"]})
    with atomic_path(Path(path), force=True) as tmp:
        frame.to_parquet(tmp, index=False)
    with atomic_path(Path(path).with_suffix(".json"), force=True) as tmp:
        tmp.write_text(json.dumps(measured(summary), indent=2) + "\n")
