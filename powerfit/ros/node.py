"""``powerfit simulate robot --ros1``: the simulator as a ROS 1 node that behaves like ``turtlebot3_core``.

Subscribes ``/cmd_vel`` (a command older than 0.5 s is dropped, as the firmware's motor
timeout does); publishes ``/odom`` (odometry from zero at the start pose: distance from the wheel
encoders, heading from the gyro or the encoders as the platform's ``sensors.odometry_heading``
says, as the robot's firmware does), ``/joint_states``,
``/battery_state`` (voltage and the ACS712 current, ROS 1 conventions) and
``/battery_current_raw`` at 30 Hz, ``/imu`` at 200 Hz, ``/scan`` (LDS-01) at 5 Hz and ``/tf``,
with the physics of :mod:`powerfit.sim`. In real time by default; with ``speed`` ≠ 1 (or
``/use_sim_time`` already set) it owns the clock: it sets ``/use_sim_time``, publishes
``/clock`` and runs ``speed`` times faster than the wall. Stamps are epoch time (on its own
clock: the wall clock at the start + simulated time). On exit it can write
the truth (true power at every physics step, energy, collisions) for tests and reports.
"""

from __future__ import annotations

import json
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from powerfit.core.signals import StopFlag
from powerfit.ros import import_rospy, init_ros1_node
from powerfit.ros.robot import to_odom
from powerfit.sim import SimRobot, Simulator, sensors

__all__ = ["CMD_TIMEOUT_S", "SimNodeSettings", "run_sim_node"]

CMD_TIMEOUT_S = 0.5          # turtlebot3_core's CONTROL_MOTOR_TIMEOUT
TICK_S = 1.0 / 30.0
IMU_PERIOD_S = 1.0 / 200.0


@dataclass(frozen=True, slots=True)
class SimNodeSettings:
    speed: float = 1.0
    duration_s: float | None = None
    truth: Path | None = None
    node_name: str = "turtlebot3_core"
    wait_s: float = 10.0                     # for the ROS master to answer


def _quat(yaw: float) -> tuple[float, float]:
    return float(np.sin(yaw / 2)), float(np.cos(yaw / 2))


class _Core:
    """What ``turtlebot3_core`` publishes, each message built from the simulator's state."""

    def __init__(self, sim: Simulator, rng: np.random.Generator, t0: float, own_clock: bool) -> None:
        rospy = import_rospy()
        from geometry_msgs.msg import Quaternion, TransformStamped, Vector3
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import BatteryState, Imu, JointState, LaserScan
        from std_msgs.msg import UInt16
        from tf2_msgs.msg import TFMessage

        self.msg = SimpleNamespace(Quaternion=Quaternion, TransformStamped=TransformStamped, Vector3=Vector3,
                                   Odometry=Odometry, Clock=Clock, BatteryState=BatteryState, Imu=Imu,
                                   JointState=JointState, LaserScan=LaserScan, UInt16=UInt16, TFMessage=TFMessage)
        self.rospy, self.sim, self.rng, self.t0 = rospy, sim, rng, t0
        self.start = sim.pose
        self.pubs = {name: rospy.Publisher(name, kind, queue_size=q) for name, kind, q in (
            ("/odom", Odometry, 10), ("/joint_states", JointState, 10), ("/battery_state", BatteryState, 10),
            ("/battery_current_raw", UInt16, 10), ("/imu", Imu, 50), ("/scan", LaserScan, 2), ("/tf", TFMessage, 10))}
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=10) if own_clock else None
        self.seq = 0

    def stamp(self, t_s: float) -> Any:
        return self.rospy.Time.from_sec(self.t0 + t_s)

    def clock(self, now: Any) -> None:
        """``/clock`` at the tick, where the node owns the clock."""
        if self.clock_pub is not None:
            self.clock_pub.publish(self.msg.Clock(now))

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
            iz, iw = _quat(float(im["yaw"][k]))
            m.orientation = M.Quaternion(0.0, 0.0, iz, iw)
            m.angular_velocity = M.Vector3(0.0, 0.0, float(im["gz"][k]))
            m.linear_acceleration = M.Vector3(float(im["ax"][k]), float(im["ay"][k]), float(im["az"][k]))
            self.pubs["/imu"].publish(m)

    def odometry(self, ob: Any, now: Any) -> None:
        """``/odom`` and its ``/tf`` (odom starts at zero, as on the robot) and ``/joint_states``."""
        M, p = self.msg, self.sim.p
        self.seq += 1
        ox, oy, oth = to_odom(self.start, ob.x, ob.y, ob.theta)
        qz, qw = _quat(oth)
        od = M.Odometry()
        od.header.seq, od.header.stamp = self.seq, now
        od.header.frame_id, od.child_frame_id = "odom", "base_footprint"
        od.pose.pose.position.x, od.pose.pose.position.y = ox, oy
        od.pose.pose.orientation = M.Quaternion(0.0, 0.0, qz, qw)
        od.twist.twist.linear.x, od.twist.twist.angular.z = ob.v_mps, ob.omega_radps
        self.pubs["/odom"].publish(od)
        tf = M.TransformStamped()
        tf.header.stamp, tf.header.frame_id, tf.child_frame_id = now, "odom", "base_footprint"
        tf.transform.translation = M.Vector3(ox, oy, 0.0)
        tf.transform.rotation = M.Quaternion(0.0, 0.0, qz, qw)
        self.pubs["/tf"].publish(M.TFMessage([tf]))
        js = M.JointState()
        js.header.stamp, js.header.frame_id = now, "base_link"
        js.name = ["wheel_left_joint", "wheel_right_joint"]
        enc = sensors.odometry(p, self.sim.trace, np.array([len(self.sim.trace) - 1]))
        js.position = [float(enc["pos_l"][0]), float(enc["pos_r"][0])]
        js.velocity = [float(enc["vel_l"][0]), float(enc["vel_r"][0])]      # rad/s (ROS 1 node)
        js.effort = [0.0, 0.0]
        self.pubs["/joint_states"].publish(js)

    def battery(self, now: Any) -> None:
        """``/battery_state`` (ROS 1 conventions, the firmware's percentage) and the ACS712's raw counts."""
        M, p = self.msg, self.sim.p
        bat = sensors.battery(p, self.sim.trace, np.array([len(self.sim.trace) - 1]), self.rng)
        bs = M.BatteryState()
        bs.header.stamp = now
        bs.voltage = float(bat["voltage"][0])
        bs.current = -float(bat["current"][0])          # ROS: negative while discharging
        bs.charge = bs.capacity = float("nan")
        bs.design_capacity = p.battery.capacity_ah
        bs.percentage = float(p.firmware.battery_percentage(bs.voltage, ros2=False))   # turtlebot3_core
        bs.power_supply_status, bs.power_supply_health, bs.power_supply_technology = 2, 0, 3
        bs.present = True
        self.pubs["/battery_state"].publish(bs)
        self.pubs["/battery_current_raw"].publish(M.UInt16(int(bat["counts"][0])))

    def scan(self, ranges: np.ndarray, now: Any) -> None:
        sn = self.sim.p.sensors
        inc = 2 * np.pi / sn.lidar_beams
        sc = self.msg.LaserScan()
        sc.header.stamp, sc.header.frame_id = now, "base_scan"
        sc.angle_min, sc.angle_max, sc.angle_increment = 0.0, 2 * np.pi - inc, inc
        sc.time_increment, sc.scan_time = 1.0 / sn.lidar_rate_hz / sn.lidar_beams, 1.0 / sn.lidar_rate_hz
        sc.range_min, sc.range_max = sn.lidar_range_min_m, sn.lidar_range_max_m
        sc.ranges = ranges.astype(np.float32).tolist()
        sc.intensities = [100.0] * sn.lidar_beams
        self.pubs["/scan"].publish(sc)


def run_sim_node(sim: Simulator, settings: SimNodeSettings, *, seed: int = 0,
                 ready: threading.Event | None = None, stop: StopFlag | None = None) -> dict[str, Any]:
    """Run until shutdown (Ctrl-C, SIGTERM, ``rosnode kill``) or ``duration_s``; returns the truth summary.

    With ``stop`` (from :func:`~powerfit.core.signals.stop_on_signals`) a signal is only recorded
    while a tick runs, and ends the loop after it: an interrupt raised inside rospy's ``publish``
    leaves the publisher's lock half-taken, and its failing release then replaces the interrupt
    (no truth written)."""
    rospy = import_rospy()
    from geometry_msgs.msg import Twist

    init_ros1_node(settings.node_name, wait_s=settings.wait_s, anonymous=False)
    own_clock = settings.speed != 1.0 or bool(rospy.get_param("/use_sim_time", False))
    if own_clock:
        rospy.set_param("/use_sim_time", True)
    robot = SimRobot(sim, seed=seed)
    t0 = time.time()
    core = _Core(sim, np.random.default_rng([seed, 23]), t0, own_clock)
    cmd = {"v": 0.0, "w": 0.0, "t": -np.inf}
    lock = threading.Lock()

    def on_cmd(msg: Any) -> None:
        with lock:
            cmd.update(v=float(msg.linear.x), w=float(msg.angular.z), t=sim.t_s)

    rospy.Subscriber("/cmd_vel", Twist, on_cmd, queue_size=10)
    scans = 0
    wall0 = time.monotonic()
    if ready is not None:
        ready.set()
    stop = stop if stop is not None else StopFlag()
    try:
        while (not rospy.is_shutdown() and not stop.raised
               and (settings.duration_s is None or sim.t_s < settings.duration_s)):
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
        rospy.signal_shutdown("powerfit sim node done")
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
        tmp.write_text(json.dumps(summary, indent=2) + "\n")
