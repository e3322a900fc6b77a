"""Small synthetic logs with known signals, written with rosbags' real writers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rosbags.typesys import Stores, get_typestore

T0_NS = 1_700_000_000 * 10**9


def signals(t: np.ndarray) -> dict[str, np.ndarray]:
    """Smooth known signals: speed, turn rate, voltage, current (A, discharge positive)."""
    return {"v": 0.1 + 0.05 * np.sin(0.5 * t), "w": 0.3 * np.cos(0.3 * t),
            "volt": 12.2 - 0.001 * t, "cur": 0.6 + 0.1 * np.sin(0.7 * t) ** 2}


def write_bag(path: Path, *, duration_s: float = 60.0, fmt: str = "bag", current: str = "ros",
              header_offset_s: float = 0.0, gap: tuple[float, float] | None = None,
              shuffle: int = 0, duplicates: int = 0, nan_rows: int = 0, odom: bool = True,
              raw_current_topic: bool = False, t0_ns: int = T0_NS,
              odom_header_offset_s: float | None = None, battery: bool = True) -> dict[str, np.ndarray]:
    """Write battery + odom (30 Hz) [+ raw current] and return the true signals at 30 Hz.

    ``current``: 'ros' (negative while discharging), 'positive', 'nan' (stock firmware).
    """
    ros2 = fmt in ("mcap", "db3")
    ts = get_typestore(Stores.ROS2_HUMBLE if ros2 else Stores.ROS1_NOETIC)
    T = ts.types
    t = np.arange(0, duration_s, 1 / 30)
    if gap is not None:
        t = t[(t < gap[0]) | (t > gap[1])]
    s = signals(t)
    log_ns = t0_ns + np.round(t * 1e9).astype(np.int64) + 2_000_000
    stamp_ns = t0_ns + np.round(t * 1e9).astype(np.int64) - int(header_offset_s * 1e9)
    order = np.arange(t.size)
    if shuffle:                                   # header stamps that go backwards now and then
        rng = np.random.default_rng(0)
        idx = rng.choice(np.arange(0, t.size - 1, 3), shuffle, replace=False)
        stamp_ns[idx], stamp_ns[idx + 1] = stamp_ns[idx + 1].copy(), stamp_ns[idx].copy()

    odom_stamp_ns = stamp_ns if odom_header_offset_s is None else \
        t0_ns + np.round(t * 1e9).astype(np.int64) - int(odom_header_offset_s * 1e9)

    def header(i: int, frame: str):
        ns = odom_stamp_ns[i] if frame == "odom" else stamp_ns[i]
        st = T["builtin_interfaces/msg/Time"](int(ns // 10**9), int(ns % 10**9))
        return T["std_msgs/msg/Header"](st, frame) if ros2 else T["std_msgs/msg/Header"](i, st, frame)

    if ros2:
        from rosbags.rosbag2 import StoragePlugin, Writer

        writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP if fmt == "mcap" else StoragePlugin.SQLITE3)
        ser = ts.serialize_cdr
    else:
        from rosbags.rosbag1 import Writer

        writer = Writer(path)
        ser = ts.serialize_ros1
    V3, Q, Pt = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"], T["geometry_msgs/msg/Point"]
    cov = np.zeros(36)
    with writer:
        cb = writer.add_connection("/battery_state", "sensor_msgs/msg/BatteryState", typestore=ts) if battery else None
        co = writer.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=ts) if odom else None
        craw = writer.add_connection("/current_adc", "std_msgs/msg/UInt16", typestore=ts) if raw_current_topic else None
        nan_idx = set(range(5, 5 + nan_rows))
        for k in order:
            cur = {"ros": -s["cur"][k], "positive": s["cur"][k], "nan": float("nan")}[current]
            volt = float("nan") if k in nan_idx else s["volt"][k]
            msg = T["sensor_msgs/msg/BatteryState"](header(k, ""), volt, float("nan"), cur, float("nan"),
                                                    float("nan"), 1.8, volt / 11.1, 2, 0, 3, True,
                                                    np.zeros(0, np.float32), np.zeros(0, np.float32), "", "")
            reps = 2 if k < duplicates else 1
            for _ in range(reps if cb is not None else 0):
                writer.write(cb, int(log_ns[k]), ser(msg, "sensor_msgs/msg/BatteryState"))
            if craw is not None:
                counts = round((2.5 + 0.1 * s["cur"][k]) * 1023 / 5)
                writer.write(craw, int(log_ns[k]) + 1000, ser(T["std_msgs/msg/UInt16"](counts), "std_msgs/msg/UInt16"))
            if co is not None:
                pose = T["geometry_msgs/msg/Pose"](Pt(0.0, 0.0, 0.0), Q(0.0, 0.0, 0.0, 1.0))
                tw = T["geometry_msgs/msg/Twist"](V3(s["v"][k], 0.0, 0.0), V3(0.0, 0.0, s["w"][k]))
                om = T["nav_msgs/msg/Odometry"](header(k, "odom"), "base_footprint",
                                                T["geometry_msgs/msg/PoseWithCovariance"](pose, cov),
                                                T["geometry_msgs/msg/TwistWithCovariance"](tw, cov))
                writer.write(co, int(log_ns[k]) + 500_000, ser(om, "nav_msgs/msg/Odometry"))
    return {"t": t, **s}
