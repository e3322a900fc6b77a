"""The navigator's ``Robot`` over ROS 1 (rospy): a real TurtleBot3, or ``powerfit simulate robot --ros1``.

Subscribes odometry, the lidar scan and the battery state (topic names configurable) and
publishes ``cmd_vel`` at the control rate. It waits for every topic at start and names the
missing ones; it follows ``/use_sim_time`` (the ROS clock). Safety: when odometry or scan is
older than ``stale_s`` (measured on the wall clock, so a frozen simulated clock counts too)
it publishes zero velocity and holds until both are fresh again; ``stop()`` — which the
navigator calls at the end of a run, on Ctrl-C, SIGTERM or a crash — publishes zero.
Energy is the integral of voltage × current from the battery topic. Odometry starts at zero
where the robot started; ``origin`` (the start pose) puts it in the map. A scan is placed in
the map with the odometry pose at the scan's stamp (interpolated in the last seconds of
odometry), not the latest pose: the LDS-01 scans at 5 Hz, and 0.2 s of turning at 1 rad/s
would swing a return 0.4 m away by 8 cm.
:class:`RosRobotCore` holds what ROS 1 and ROS 2 (:mod:`powerfit.ros.ros2`) share.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from powerfit.core.errors import ConfigError, ControlError
from powerfit.core.interfaces import Observation, RunTruth, TruthSample
from powerfit.core.poses import compose, invert
from powerfit.core.robot import RobotDescription
from powerfit.ros import import_rospy, init_ros1_node

__all__ = ["Ros1Robot", "RosRobotCore", "RosTopics", "pose_at", "to_map", "to_odom"]


def to_map(origin: tuple[float, ...], x: float, y: float, yaw: float) -> tuple[float, float, float]:
    """An odometry-frame pose in the map, the odometry frame starting at ``origin`` (x, y, θ)."""
    mx, my, mth = compose(origin, (x, y, yaw))
    return float(mx), float(my), float(mth)


def to_odom(origin: tuple[float, ...], x: float, y: float, yaw: float) -> tuple[float, float, float]:
    """The inverse of :func:`to_map`."""
    ox, oy, oth = compose(invert(origin), (x, y, yaw))
    return float(ox), float(oy), float(oth)


TF_STALE_S = 2.0          # a map -> odom older than this: the localizer has stopped (AMCL publishes at scan rate)
ODOM_HISTORY = 200        # odometry poses kept to place scans (TurtleBot3: 30 Hz, so about 7 s)


def _odom_pose(msg: Any) -> tuple[float, float, float]:
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    return float(p.x), float(p.y), math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def pose_at(history: np.ndarray, t_s: float) -> tuple[float, float, float]:
    """The odometry pose at ``t_s`` from rows (stamp, x, y, yaw): linear in x, y and the unwrapped
    yaw; outside the rows, the nearest row. Rows before a stamp that went backwards (a restarted
    clock, a bag played again) are dropped."""
    back = np.nonzero(np.diff(history[:, 0]) <= 0)[0]
    if len(back):
        history = history[back[-1] + 1:]
    t = history[:, 0]
    yaw = np.unwrap(history[:, 3])
    return float(np.interp(t_s, t, history[:, 1])), float(np.interp(t_s, t, history[:, 2])), float(np.interp(t_s, t, yaw))


@dataclass(frozen=True, slots=True)
class RosTopics:
    odom: str = "/odom"
    scan: str = "/scan"
    battery: str = "/battery_state"
    cmd_vel: str = "/cmd_vel"
    cmd_vel_stamped: bool = False        # geometry_msgs/TwistStamped, as Jazzy's Nav2 sends with enable_stamped_cmd_vel
    #: a battery that is no BatteryState: TOPIC.FIELD of its pack voltage and of its discharge current
    #: (positive while discharging), fields of one message of any type (a Jackal's /status)
    battery_fields: tuple[str, str] | None = None

    def __post_init__(self) -> None:
        if self.battery_fields is not None:
            topics = {f.partition(".")[0] for f in self.battery_fields}
            if len(topics) != 1 or any(not f.partition(".")[2] for f in self.battery_fields):
                raise ConfigError(f"--battery-voltage {self.battery_fields[0]} and --battery-current "
                                  f"{self.battery_fields[1]}: fields (TOPIC.FIELD) of one topic, e.g. "
                                  "/status.measured_battery and /status.total_current")
            object.__setattr__(self, "battery", topics.pop())


def field_of(msg: Any, path: str) -> float:
    """A message's field at a dotted path, as a number; ``ControlError`` names a path it lacks."""
    value = msg
    for part in path.split("."):
        if not hasattr(value, part):
            fields = ", ".join(getattr(value, "__slots__", None) or getattr(value, "__dataclass_fields__", {}) or ())
            raise ControlError(f"battery field {path!r}: the message has no {part!r} (its fields: {fields})")
        value = getattr(value, part)
    try:
        return float(value)
    except (TypeError, ValueError) as err:
        raise ControlError(f"battery field {path!r} holds {type(value).__name__}, not a number") from err


def ros1_name(msgtype: str) -> str:
    """``pkg/Type`` as rosbags names it: ``pkg/msg/Type``."""
    return msgtype.replace("/", "/msg/", 1) if "/msg/" not in msgtype else msgtype


def ros1_typestore(msgtype: str, definition: str) -> Any:
    """A rosbags typestore that knows ``msgtype`` from its full ROS 1 definition (with the
    definitions of the types it uses, as a publisher sends it)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(get_types_from_msg(definition, ros1_name(msgtype)))
    return store


class RosRobotCore:
    """The ROS-version-free part: latest messages, staleness, hold, observation, commands, energy.

    Subclasses provide ``_now()`` (the ROS clock, s), ``_publish(v, w)`` and ``_stamp_s(msg)``, and
    route each subscription through :meth:`_keep`, then call :meth:`_wait_for_topics`.
    """

    def __init__(self, params: RobotDescription, topics: RosTopics, wait_s: float, stale_s: float,
                 origin: tuple[float, ...], map_from_tf: bool = False) -> None:
        self.description = params
        self.map_from_tf = map_from_tf
        self.localization = "tf" if map_from_tf else "odom"
        self._scans = 0
        self._tf_map_odom: tuple[float, float, float] | None = None
        self.topics, self.wait_s, self.stale_s = topics, wait_s, stale_s
        self.origin = tuple(float(v) for v in origin)
        self._lock = threading.Lock()
        self._latest: dict[str, Any] = {}
        self._wall: dict[str, float] = {}
        self.energy_j = 0.0
        self.sensor_holds = 0             # periods held still for stale odometry or scan
        self._last_bat: tuple[float, float] | None = None
        self.battery_error: str | None = None    # why the battery's messages could not be read
        self._t0 = 0.0
        self._odom_history: deque[tuple[float, float, float, float]] = deque(maxlen=ODOM_HISTORY)

    def restart(self) -> None:
        """A new drive on the same connection: its clock, energy and holds count from now."""
        self._t0 = self._now()
        self.energy_j = 0.0
        self.sensor_holds = 0

    def truth(self) -> TruthSample | None:
        """A real robot knows no ground truth."""
        return None

    def run_truth(self) -> RunTruth | None:
        return None

    # -- provided by ROS 1 / ROS 2 -------------------------------------------------------
    def _now(self) -> float:
        raise NotImplementedError

    def _publish(self, v: float, w: float) -> None:
        raise NotImplementedError

    def _stamp_s(self, msg: Any) -> float:
        raise NotImplementedError

    # -- shared -------------------------------------------------------------------------
    def _battery(self, msg: Any) -> tuple[float, float]:
        """(pack voltage, discharge current) of a battery message: a BatteryState's (whose current
        is negative while discharging, as ROS has it), or the fields the topics name."""
        fields = self.topics.battery_fields
        if fields is None:
            return float(msg.voltage), -float(msg.current)
        return field_of(msg, fields[0].partition(".")[2]), field_of(msg, fields[1].partition(".")[2])

    def _keep(self, key: str) -> Any:
        def callback(msg: Any) -> None:
            with self._lock:
                if key == "tf":                        # only a map -> odom transform counts
                    self._keep_tf(msg)
                    return
                if key == "battery":
                    try:
                        volt, discharge = self._battery(msg)
                    except ControlError as err:        # (a callback's error is ROS's to swallow: kept, said when waited)
                        self.battery_error = str(err)
                        return
                    t = self._stamp_s(msg)
                    if self._last_bat is not None and t > self._last_bat[0]:
                        self.energy_j += volt * discharge * (t - self._last_bat[0])
                    self._last_bat = (t, volt * discharge)
                self._latest[key] = msg
                self._wall[key] = time.monotonic()
                if key == "odom":
                    x, y, yaw = _odom_pose(msg)
                    self._odom_history.append((self._stamp_s(msg), x, y, yaw))
                if key == "scan":
                    self._scans += 1
        return callback

    def _keep_tf(self, msg: Any) -> None:
        """The latest map -> odom transform (AMCL's, slam_toolbox's) among /tf's transforms."""
        for tf in msg.transforms:
            if tf.header.frame_id.strip("/") == "map" and tf.child_frame_id.strip("/") == self.odom_frame:
                t, q = tf.transform.translation, tf.transform.rotation
                yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
                self._tf_map_odom = (float(t.x), float(t.y), yaw)
                self._wall["tf"] = time.monotonic()

    @property
    def odom_frame(self) -> str:
        od = self._latest.get("odom")
        return od.header.frame_id.strip("/") if od is not None and od.header.frame_id else "odom"

    def _wait_for_topics(self, hint: str) -> None:
        deadline = time.monotonic() + self.wait_s
        need = ("odom", "scan", "battery") + (("tf",) if self.map_from_tf else ())
        while time.monotonic() < deadline and not all(k in self._wall for k in need):
            time.sleep(0.02)
        missing = [getattr(self.topics, k) for k in ("odom", "scan", "battery") if k not in self._wall]
        if "battery" not in self._wall and self.battery_error is not None:
            raise ControlError(f"{self.topics.battery}: {self.battery_error}")
        if missing:
            raise ControlError(f"no messages on {', '.join(missing)} within {self.wait_s:g} s: {hint}, and are the "
                               "topic names right (--odom-topic, --scan-topic, --battery-topic)?")
        if self.map_from_tf and "tf" not in self._wall:
            raise ControlError(f"no map -> {self.odom_frame} transform on /tf within {self.wait_s:g} s: is a localizer "
                               "(AMCL, slam_toolbox) running? Or use --localization scan (powerfit's own) or odom")
        self._t0 = self._now()

    def _fresh(self) -> bool:
        now = time.monotonic()
        with self._lock:
            sensors = all(now - self._wall[k] <= self.stale_s for k in ("odom", "scan"))
            # a localizer that stopped publishing leaves map -> odom frozen: hold as for a stale sensor
            located = not self.map_from_tf or now - self._wall.get("tf", -np.inf) <= TF_STALE_S
            return sensors and located

    def observe(self) -> Observation:
        if not self._fresh():                         # stale sensors: stop and hold until they are back
            self.sensor_holds += 1
            deadline = time.monotonic() + self.wait_s
            while not self._fresh():
                self._publish(0.0, 0.0)
                if time.monotonic() > deadline:
                    raise ControlError(f"odometry or scan on {self.topics.odom}, {self.topics.scan} stale for "
                                       f"{self.wait_s:g} s; the robot was stopped")
                time.sleep(0.05)
        with self._lock:
            od, sc, bat = self._latest["odom"], self._latest["scan"], self._latest["battery"]
            history = np.array(self._odom_history)
            origin = self._tf_map_odom if self.map_from_tf and self._tf_map_odom is not None else self.origin
            scans = self._scans
        x, y, yaw = to_map(origin, *_odom_pose(od))
        sx, sy, syaw = to_map(origin, *pose_at(history, self._stamp_s(sc)))
        r = np.asarray(sc.ranges, float)
        ang = sc.angle_min + np.arange(r.size) * sc.angle_increment + syaw
        ok = np.isfinite(r) & (r >= sc.range_min) & (r <= sc.range_max)
        scan_xy = np.column_stack([sx + r[ok] * np.cos(ang[ok]), sy + r[ok] * np.sin(ang[ok])])
        volt, discharge = self._battery(bat)
        pack = self.description.battery
        return Observation(self._now() - self._t0, x, y, yaw, od.twist.twist.linear.x, od.twist.twist.angular.z,
                           scan_xy, volt, discharge, pack.soc_at_ocv(float(pack.ocv_under_load(volt, discharge))),
                           (sx, sy, syaw), scans)

    def command(self, v_mps: float, omega_radps: float, duration_s: float) -> None:
        """Publish the command and wait ``duration_s`` on the ROS clock; stale sensors cut it short with a stop."""
        self._publish(v_mps, omega_radps)
        end = self._now() + duration_s
        while self._now() < end:
            if not self._fresh():
                self._publish(0.0, 0.0)
                return
            time.sleep(0.002)

    def stop(self) -> None:
        for _ in range(3):                              # more than once: a subscriber may drop one
            self._publish(0.0, 0.0)
            time.sleep(0.02)


class Ros1Robot(RosRobotCore):
    def __init__(self, params: RobotDescription, topics: RosTopics = RosTopics(), *, wait_s: float = 10.0,
                 stale_s: float = 0.5, origin: tuple[float, ...] = (0.0, 0.0, 0.0),
                 node_name: str = "powerfit_nav", map_from_tf: bool = False) -> None:
        super().__init__(params, topics, wait_s, stale_s, origin, map_from_tf)
        self.rospy = rospy = import_rospy()
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import BatteryState, LaserScan

        self._Twist = Twist
        init_ros1_node(node_name, wait_s=wait_s)
        self._pub = rospy.Publisher(topics.cmd_vel, Twist, queue_size=1)
        for key, name, kind in (("odom", topics.odom, Odometry), ("scan", topics.scan, LaserScan),
                                ("battery", topics.battery, BatteryState)):
            if key == "battery" and topics.battery_fields is not None:     # any type, decoded from its definition
                rospy.Subscriber(name, rospy.AnyMsg, self._decoded(self._keep(key)), queue_size=1)
            else:
                rospy.Subscriber(name, kind, self._keep(key), queue_size=1)
        if map_from_tf:
            from tf2_msgs.msg import TFMessage

            rospy.Subscriber("/tf", TFMessage, self._keep("tf"), queue_size=20)
        self._wait_for_topics("is the robot (or `powerfit simulate robot --ros1`) running on this ROS master")

    def _now(self) -> float:
        return float(self.rospy.get_time())

    def _stamp_s(self, msg: Any) -> float:
        stamp = getattr(getattr(msg, "header", None), "stamp", None)
        if stamp is None:                      # a message without a header: when it arrived
            return self._now()
        if hasattr(stamp, "to_sec"):
            return float(stamp.to_sec())
        return float(stamp.sec) + float(stamp.nanosec) * 1e-9       # decoded by rosbags

    def _decoded(self, keep: Any) -> Any:
        """A callback for ``rospy.AnyMsg``: the raw message decoded by rosbags from the definition its
        publisher sent in the connection header (no Python package of the type is needed)."""
        stores: dict[str, Any] = {}

        def callback(raw: Any) -> None:
            header = raw._connection_header
            msgtype = header["type"]
            store = stores.get(msgtype)
            if store is None:
                store = stores[msgtype] = ros1_typestore(msgtype, header["message_definition"])
            keep(store.deserialize_ros1(raw._buff, ros1_name(msgtype)))
        return callback

    def _publish(self, v: float, w: float) -> None:
        msg = self._Twist()
        msg.linear.x, msg.angular.z = float(v), float(w)
        self._pub.publish(msg)
