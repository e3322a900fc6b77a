"""``python ros2_echo.py TOPIC KIND FILE``: every message on TOPIC as a CSV row, flushed (a test's
``ros2 topic echo --csv``, which PyPI's ROS 2 wheels lack). KIND: Twist, TwistStamped,
PoseStamped, Path (its pose count), Float64. Runs until killed."""

from __future__ import annotations

import signal
import sys
import time

import rclpy
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import Path
from std_msgs.msg import Float64

ROWS = {
    "Twist": (Twist, "linear_x,angular_z", lambda m: f"{m.linear.x!r},{m.angular.z!r}"),
    "TwistStamped": (TwistStamped, "linear_x,angular_z", lambda m: f"{m.twist.linear.x!r},{m.twist.angular.z!r}"),
    "PoseStamped": (PoseStamped, "x,y,frame", lambda m: f"{m.pose.position.x!r},{m.pose.position.y!r},{m.header.frame_id}"),
    "Path": (Path, "poses,frame", lambda m: f"{len(m.poses)},{m.header.frame_id}"),
    "Float64": (Float64, "value", lambda m: f"{m.data!r}"),
}


def main() -> None:
    topic, kind, path = sys.argv[1:4]
    msg_type, header, row = ROWS[kind]
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    rclpy.init()
    node = rclpy.create_node("powerfit_test_echo")
    with open(path, "w") as f:
        f.write(f"wall_s,{header}\n")
        f.flush()

        def write(m: object) -> None:
            f.write(f"{time.monotonic()!r},{row(m)}\n")
            f.flush()

        node.create_subscription(msg_type, topic, write, 50)
        try:
            rclpy.spin(node)
        except (KeyboardInterrupt, SystemExit):
            pass


if __name__ == "__main__":
    main()
