"""Write a simulated run as real log files, with TurtleBot3 topic names, types and rates.

Formats (:class:`LogFormat`): ROS 1 ``bag``; ROS 2 bags in ``db3`` (sqlite3) or ``mcap``
storage, written with rosbags' writers; and ``csv`` — one ``rostopic echo -p`` style file
per topic (``%time`` in ns, ``field.*`` columns, array items ``field.velocity0``).

Topics: ``/odom``, ``/joint_states`` and ``/tf`` at 30 Hz, ``/imu`` at 200 Hz, ``/scan`` at
5 Hz, ``/cmd_vel`` on each key press and at 10 Hz, and ``/battery_state`` with
``/battery_current_raw`` (ACS712 ADC counts, ``std_msgs/UInt16``) on the battery monitor's own
clock (30 Hz unless the description's ``sensors.battery_rate_hz`` says otherwise).

The ROS 1 logs follow the ROS 1 firmware (``joint_states`` velocity in rad/s, battery
``percentage`` = voltage / 11.1); the ROS 2 logs follow the ROS 2 node (velocity in m/s at
the wheel, ``percentage`` 0–100 over 10.5–12.3 V). ``BatteryState.current`` follows the ROS
sign convention: negative while discharging. Header stamps are sensor time (epoch); the
log (receive) time trails each stamp by a few milliseconds of transport latency.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from powerfit.core.choices import LogFormat
from powerfit.core.errors import ConfigError
from powerfit.core.outputs import atomic_path
from powerfit.core.robot import Drive, RobotDescription
from powerfit.sim import sensors
from powerfit.sim.robot import Simulator
from powerfit.sim.world import World

__all__ = ["TOPICS", "LogFormat", "SimRun", "message_streams", "write_log"]

TOPICS = {
    "/odom": "nav_msgs/msg/Odometry",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/battery_state": "sensor_msgs/msg/BatteryState",
    "/battery_current_raw": "std_msgs/msg/UInt16",
    "/imu": "sensor_msgs/msg/Imu",
    "/scan": "sensor_msgs/msg/LaserScan",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/tf": "tf2_msgs/msg/TFMessage",
}

_TF_MSG = "geometry_msgs/TransformStamped[] transforms\n"


@dataclass(frozen=True, slots=True)
class SimRun:
    """A finished simulation: what was simulated and how, for writing logs."""

    sim: Simulator
    seed: int
    start: tuple[float, float, float]
    #: The session's start (epoch ns): logs carry epoch time, and two sessions never share a clock.
    epoch_ns: int

    @property
    def params(self) -> RobotDescription:
        return self.sim.p

    @property
    def world(self) -> World:
        return self.sim.world


@dataclass(frozen=True, slots=True)
class Stream:
    """One topic's samples: header stamps and log times (ns), and the sampled values by name."""

    topic: str
    msgtype: str
    stamp_ns: np.ndarray
    log_ns: np.ndarray
    columns: dict[str, np.ndarray]


def _quat_z(yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.sin(yaw / 2), np.cos(yaw / 2)


def message_streams(run: SimRun) -> list[Stream]:
    """Sample every sensor from the run's trace; values are plain arrays (format-agnostic)."""
    p, tr = run.params, run.sim.trace
    rng = np.random.default_rng([run.seed, 7])
    t_ns = run.epoch_ns + np.round(tr["t_s"] * 1e9).astype(np.int64)

    def lat(n: int, lo_ms: float, hi_ms: float) -> np.ndarray:
        return np.round(rng.uniform(lo_ms, hi_ms, n) * 1e6).astype(np.int64)

    streams: list[Stream] = []
    i30 = sensors.sample_times(tr, 30.0)
    od = sensors.odometry(p, tr, i30)
    qz, qw = _quat_z(od["theta"])
    st = t_ns[i30]
    lg = st + lat(st.size, 1, 6)
    streams.append(Stream("/odom", TOPICS["/odom"], st, lg,
                          {"x": od["x"], "y": od["y"], "qz": qz, "qw": qw, "v": od["v"], "omega": od["omega"]}))
    streams.append(Stream("/tf", TOPICS["/tf"], st, lg, {"x": od["x"], "y": od["y"], "qz": qz, "qw": qw}))
    joints = Stream("/joint_states", TOPICS["/joint_states"], st, st + lat(st.size, 1, 6),
                    {"pos_l": od["pos_l"], "pos_r": od["pos_r"], "vel_l": od["vel_l"], "vel_r": od["vel_r"]})
    if p.geometry.drive is not Drive.ackermann:      # a car's one drive motor: no wheel encoders to publish
        streams.append(joints)
    bt = sensors.battery_times(p, tr, rng)
    bat = sensors.battery(p, tr, bt, rng)
    st = run.epoch_ns + np.round(bt * 1e9).astype(np.int64)
    blg = st + lat(st.size, 1, 6)
    streams.append(Stream("/battery_state", TOPICS["/battery_state"], st, blg,
                          {"voltage": bat["voltage"], "current": bat["current"], "soc": bat["soc"]}))
    streams.append(Stream("/battery_current_raw", TOPICS["/battery_current_raw"], st, blg + 1000,
                          {"counts": bat["counts"]}))
    i200 = sensors.sample_times(tr, sensors.IMU_RATE_HZ)
    im = sensors.imu(p, tr, i200, rng)
    qz, qw = _quat_z(im["yaw"])
    st = t_ns[i200]
    streams.append(Stream("/imu", TOPICS["/imu"], st, st + lat(st.size, 0.5, 3),
                          {"ax": im["ax"], "ay": im["ay"], "az": im["az"], "gz": im["gz"], "qz": qz, "qw": qw}))
    isc = sensors.sample_times(tr, p.sensors.lidar_rate_hz)
    poses = np.column_stack([tr["x"][isc], tr["y"][isc], tr["theta"][isc]])
    ranges = sensors.lidar_scans(p, run.world, poses, rng)
    st = t_ns[isc]
    streams.append(Stream("/scan", TOPICS["/scan"], st, st + lat(st.size, 5, 15), {"ranges": ranges}))
    # cmd_vel: every key press (a change) and the teleop node's 10 Hz repeat
    i10 = sensors.sample_times(tr, 10.0)
    cv, cw = tr["cmd_v"], tr["cmd_omega"]
    change = np.flatnonzero((np.diff(cv, prepend=np.nan) != 0) | (np.diff(cw, prepend=np.nan) != 0))
    ic = np.unique(np.concatenate([i10, change]))
    st = t_ns[ic] - np.round(run.sim.dt_s * 1e9).astype(np.int64)
    streams.append(Stream("/cmd_vel", TOPICS["/cmd_vel"], st, st + lat(st.size, 0.2, 2),
                          {"v": cv[ic], "omega": cw[ic]}))
    return streams


# -- message construction -----------------------------------------------------------------

class _Builder:
    """Builds typed messages from stream columns, for ROS 1 or ROS 2 conventions."""

    def __init__(self, run: SimRun, ros2: bool) -> None:
        from rosbags.typesys import Stores, get_types_from_msg, get_typestore

        self.ros2 = ros2
        self.ts = get_typestore(Stores.ROS2_HUMBLE if ros2 else Stores.ROS1_NOETIC)
        if "tf2_msgs/msg/TFMessage" not in self.ts.types:
            self.ts.register(get_types_from_msg(_TF_MSG, "tf2_msgs/msg/TFMessage"))
        self.T = self.ts.types
        self.p = run.params
        self.zeros9 = np.zeros(9)
        self.cov36 = np.zeros(36)
        self.cov36[[0, 7, 35]] = 1e-3

    def header(self, seq: int, stamp_ns: int, frame: str) -> Any:
        stamp = self.T["builtin_interfaces/msg/Time"](int(stamp_ns // 10**9), int(stamp_ns % 10**9))
        if self.ros2:
            return self.T["std_msgs/msg/Header"](stamp, frame)
        return self.T["std_msgs/msg/Header"](seq, stamp, frame)

    def make(self, s: Stream) -> Callable[[int], Any]:
        T, c, p = self.T, s.columns, self.p
        V3, Q, Pt = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"], T["geometry_msgs/msg/Point"]
        if s.topic == "/odom":
            def odom(i: int) -> Any:
                pose = T["geometry_msgs/msg/Pose"](Pt(c["x"][i], c["y"][i], 0.0), Q(0.0, 0.0, c["qz"][i], c["qw"][i]))
                tw = T["geometry_msgs/msg/Twist"](V3(c["v"][i], 0.0, 0.0), V3(0.0, 0.0, c["omega"][i]))
                return T["nav_msgs/msg/Odometry"](
                    self.header(i, s.stamp_ns[i], "odom"), "base_footprint",
                    T["geometry_msgs/msg/PoseWithCovariance"](pose, self.cov36),
                    T["geometry_msgs/msg/TwistWithCovariance"](tw, self.cov36))
            return odom
        if s.topic == "/tf":
            def tf(i: int) -> Any:
                tr = T["geometry_msgs/msg/Transform"](V3(c["x"][i], c["y"][i], 0.0), Q(0.0, 0.0, c["qz"][i], c["qw"][i]))
                ts = T["geometry_msgs/msg/TransformStamped"](self.header(i, s.stamp_ns[i], "odom"), "base_footprint", tr)
                return T["tf2_msgs/msg/TFMessage"]([ts])
            return tf
        if s.topic == "/joint_states":
            r, fw, ros2 = p.geometry.wheel_radius_m, p.firmware, self.ros2
            def js(i: int) -> Any:
                return T["sensor_msgs/msg/JointState"](
                    self.header(i, s.stamp_ns[i], "base_link"), ["wheel_left_joint", "wheel_right_joint"],
                    np.array([c["pos_l"][i], c["pos_r"][i]]),
                    fw.joint_velocity(np.array([c["vel_l"][i], c["vel_r"][i]]), r, ros2=ros2), np.zeros(2))
            return js
        if s.topic == "/battery_state":
            def bs(i: int) -> Any:
                volt = float(c["voltage"][i])
                pct = float(p.firmware.battery_percentage(volt, ros2=self.ros2))
                return T["sensor_msgs/msg/BatteryState"](
                    self.header(i, s.stamp_ns[i], ""), volt, float("nan"), -float(c["current"][i]),
                    float("nan"), float("nan"), p.battery.capacity_ah, pct, 2, 0, 3, True,
                    np.zeros(0, np.float32), np.zeros(0, np.float32), "", "")
            return bs
        if s.topic == "/battery_current_raw":
            return lambda i: T["std_msgs/msg/UInt16"](int(c["counts"][i]))
        if s.topic == "/imu":
            def imu(i: int) -> Any:
                return T["sensor_msgs/msg/Imu"](
                    self.header(i, s.stamp_ns[i], "imu_link"), Q(0.0, 0.0, c["qz"][i], c["qw"][i]), self.zeros9,
                    V3(0.0, 0.0, c["gz"][i]), self.zeros9, V3(c["ax"][i], c["ay"][i], c["az"][i]), self.zeros9)
            return imu
        if s.topic == "/scan":
            sn = p.sensors
            inc = 2 * np.pi / sn.lidar_beams
            def scan(i: int) -> Any:
                return T["sensor_msgs/msg/LaserScan"](
                    self.header(i, s.stamp_ns[i], "base_scan"), 0.0, 2 * np.pi - inc, inc,
                    1.0 / sn.lidar_rate_hz / sn.lidar_beams, 1.0 / sn.lidar_rate_hz,
                    sn.lidar_range_min_m, sn.lidar_range_max_m,
                    c["ranges"][i].astype(np.float32), np.full(sn.lidar_beams, 100.0, np.float32))
            return scan
        if s.topic == "/cmd_vel":
            return lambda i: T["geometry_msgs/msg/Twist"](V3(c["v"][i], 0.0, 0.0), V3(0.0, 0.0, c["omega"][i]))
        raise AssertionError(s.topic)


def _in_log_order(streams: list[Stream]) -> Iterator[tuple[int, int]]:
    """(stream index, message index) pairs in log-time order."""
    which = np.concatenate([np.full(s.log_ns.size, k) for k, s in enumerate(streams)])
    index = np.concatenate([np.arange(s.log_ns.size) for s in streams])
    order = np.argsort(np.concatenate([s.log_ns for s in streams]), kind="stable")
    return zip(which[order].tolist(), index[order].tolist(), strict=False)


def _write_bag(run: SimRun, streams: list[Stream], path: Path, fmt: LogFormat) -> int:
    b = _Builder(run, fmt.ros2)
    makers = [b.make(s) for s in streams]
    if fmt.ros2:
        from rosbags.rosbag2 import StoragePlugin
        from rosbags.rosbag2 import Writer as W2

        plugin = StoragePlugin.MCAP if fmt is LogFormat.mcap else StoragePlugin.SQLITE3
        writer: Any = W2(path, version=9, storage_plugin=plugin)
        serialize: Callable[[Any, str], Any] = b.ts.serialize_cdr
    else:
        from rosbags.rosbag1 import Writer as W1

        writer = W1(path)
        serialize = b.ts.serialize_ros1
    n = 0
    with writer:
        conns = [writer.add_connection(s.topic, s.msgtype, typestore=b.ts) for s in streams]
        for k, i in _in_log_order(streams):
            s = streams[k]
            writer.write(conns[k], int(s.log_ns[i]), serialize(makers[k](i), s.msgtype))
            n += 1
    return n


def _csv_columns(run: SimRun, s: Stream) -> dict[str, Any]:
    """``rostopic echo -p`` columns for one stream (ROS 1 conventions)."""
    c, n = s.columns, s.log_ns.size
    seq = np.arange(n)
    out: dict[str, Any] = {"%time": s.log_ns}

    def header(frame: str) -> None:
        out.update({"field.header.seq": seq, "field.header.stamp": s.stamp_ns, "field.header.frame_id": [frame] * n})

    z = np.zeros(n)
    if s.topic == "/odom":
        header("odom")
        out["field.child_frame_id"] = ["base_footprint"] * n
        out.update({"field.pose.pose.position.x": c["x"], "field.pose.pose.position.y": c["y"],
                    "field.pose.pose.position.z": z, "field.pose.pose.orientation.x": z,
                    "field.pose.pose.orientation.y": z, "field.pose.pose.orientation.z": c["qz"],
                    "field.pose.pose.orientation.w": c["qw"]})
        out.update({f"field.pose.covariance{j}": z for j in range(36)})
        out.update({"field.twist.twist.linear.x": c["v"], "field.twist.twist.linear.y": z,
                    "field.twist.twist.linear.z": z, "field.twist.twist.angular.x": z,
                    "field.twist.twist.angular.y": z, "field.twist.twist.angular.z": c["omega"]})
        out.update({f"field.twist.covariance{j}": z for j in range(36)})
    elif s.topic == "/joint_states":
        header("base_link")
        out.update({"field.name0": ["wheel_left_joint"] * n, "field.name1": ["wheel_right_joint"] * n,
                    "field.position0": c["pos_l"], "field.position1": c["pos_r"],
                    "field.velocity0": c["vel_l"], "field.velocity1": c["vel_r"],
                    "field.effort0": z, "field.effort1": z})
    elif s.topic == "/battery_state":
        header("")
        out.update({"field.voltage": c["voltage"], "field.temperature": np.full(n, np.nan),
                    "field.current": -c["current"], "field.charge": np.full(n, np.nan),
                    "field.capacity": np.full(n, np.nan), "field.design_capacity": np.full(n, run.params.battery.capacity_ah),
                    "field.percentage": run.params.firmware.battery_percentage(c["voltage"], ros2=False), "field.power_supply_status": np.full(n, 2),
                    "field.power_supply_health": z.astype(int), "field.power_supply_technology": np.full(n, 3),
                    "field.present": ["True"] * n, "field.location": [""] * n, "field.serial_number": [""] * n})
    elif s.topic == "/battery_current_raw":
        out["field.data"] = c["counts"]
    elif s.topic == "/imu":
        header("imu_link")
        out.update({"field.orientation.x": z, "field.orientation.y": z, "field.orientation.z": c["qz"],
                    "field.orientation.w": c["qw"], "field.angular_velocity.x": z,
                    "field.angular_velocity.y": z, "field.angular_velocity.z": c["gz"],
                    "field.linear_acceleration.x": c["ax"], "field.linear_acceleration.y": c["ay"],
                    "field.linear_acceleration.z": c["az"]})
    elif s.topic == "/scan":
        header("base_scan")
        sn = run.params.sensors
        inc = 2 * np.pi / sn.lidar_beams
        out.update({"field.angle_min": z, "field.angle_max": np.full(n, 2 * np.pi - inc),
                    "field.angle_increment": np.full(n, inc), "field.range_min": np.full(n, sn.lidar_range_min_m),
                    "field.range_max": np.full(n, sn.lidar_range_max_m)})
        out.update({f"field.ranges{j}": c["ranges"][:, j] for j in range(sn.lidar_beams)})
    elif s.topic == "/cmd_vel":
        out.update({"field.linear.x": c["v"], "field.linear.y": z, "field.linear.z": z,
                    "field.angular.x": z, "field.angular.y": z, "field.angular.z": c["omega"]})
    elif s.topic == "/tf":
        return {}
    return out


def _write_csv(run: SimRun, streams: list[Stream], folder: Path) -> int:
    """One ``rostopic echo -p`` CSV per topic, written by Arrow, which formats the numbers in C++
    (a formatter called per value in Python takes most of a long log's time). Nothing is quoted,
    as ``rostopic`` writes it (no frame id holds a comma); numbers in shortest round-trip precision,
    as ``rostopic``'s ``repr`` of a float."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    folder.mkdir(parents=True)
    n = 0
    for s in streams:
        cols = _csv_columns(run, s)
        if not cols:
            continue
        with open(folder / f"{s.topic.strip('/')}.csv", "wb") as out:
            out.write((",".join(cols) + "\n").encode())
            pacsv.write_csv(pa.table(cols), out, pacsv.WriteOptions(include_header=False, quoting_style="none"))
        n += s.log_ns.size
    return n


def write_log(run: SimRun, path: Path | str, fmt: LogFormat | str, *, force: bool = False,
              topics: Collection[str] | None = None) -> int:
    """Write ``run`` as a log at ``path`` (a file for ``bag``, a folder otherwise).

    ``topics`` restricts the log to some of :data:`TOPICS`. Returns the number of messages
    written. The output appears atomically.
    """
    try:
        fmt = LogFormat(fmt)
    except ValueError as err:
        raise ConfigError(f"--format {fmt!r}: choose one of {', '.join(f.value for f in LogFormat)}") from err
    streams = message_streams(run)
    if topics is not None:
        unknown = set(topics) - set(TOPICS)
        if unknown:
            raise ConfigError(f"unknown topics {sorted(unknown)}; the simulator writes {', '.join(TOPICS)}")
        streams = [s for s in streams if s.topic in topics]
    path = Path(path)
    with atomic_path(path, force=force) as tmp:
        if fmt is LogFormat.csv:
            return _write_csv(run, streams, tmp)
        return _write_bag(run, streams, tmp, fmt)

