"""``python ros2_goal.py X Y [FRAME [TOPIC [--keep]]]``: send one goal on /goal_pose as RViz2's
"2D Goal Pose" does (a test's ``ros2 topic pub --once``, which PyPI's ROS 2 wheels lack), once a
subscriber is there; with ``--keep``, a PoseStamped on TOPIC at 10 Hz until killed, subscriber or
not (a topic of the wrong type)."""

from __future__ import annotations

import sys
import time

import rclpy
from geometry_msgs.msg import PoseStamped


def main() -> None:
    x, y = float(sys.argv[1]), float(sys.argv[2])
    frame = sys.argv[3] if len(sys.argv) > 3 else "map"
    topic = sys.argv[4] if len(sys.argv) > 4 else "/goal_pose"
    keep = "--keep" in sys.argv[5:]
    rclpy.init()
    node = rclpy.create_node("powerfit_test_goal")
    pub = node.create_publisher(PoseStamped, topic, 10)
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.y, msg.pose.orientation.w = x, y, 1.0
    if keep:
        while True:
            msg.header.stamp = node.get_clock().now().to_msg()
            pub.publish(msg)
            rclpy.spin_once(node, timeout_sec=0.1)
    deadline = time.monotonic() + 30
    while pub.get_subscription_count() == 0:
        if time.monotonic() > deadline:
            sys.exit(f"no subscriber on {topic} within 30 s")
        rclpy.spin_once(node, timeout_sec=0.05)
    msg.header.stamp = node.get_clock().now().to_msg()
    pub.publish(msg)
    end = time.monotonic() + 0.5                # let a reliable delivery finish before leaving the graph
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
