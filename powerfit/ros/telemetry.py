"""What a ROS 2 drive shows while it drives, in Nav2's conventions: a navigator behaviour.

- ``/plan`` (``nav_msgs/Path``, frame ``map``): the reference path, again after each replan —
  what Nav2's planner server publishes and RViz2 draws;
- ``/powerfit/horizon`` (``nav_msgs/Path``): the NMPC's predicted states over its horizon, each
  period (Nav2's controllers publish their local plan likewise);
- ``/powerfit/energy_measured_j`` and ``/powerfit/energy_predicted_j`` (``std_msgs/Float64``):
  the energy so far from the battery topic, and the power model's for the moves sent so far;
- ``/powerfit/soc`` (the state of charge now, from the voltage) and ``/powerfit/end_soc_predicted``
  (the model's end SoC of the reference path, before driving; latched, as a late subscriber
  still wants it).

It runs after each solve and never takes the period over.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from powerfit.nav.behaviours import Period, Phase

if TYPE_CHECKING:
    from powerfit.nav.navigator import Navigator
    from powerfit.ros.ros2 import Ros2Node

__all__ = ["TOPICS", "Telemetry"]

TOPICS = {"plan": "/plan", "horizon": "/powerfit/horizon", "measured": "/powerfit/energy_measured_j",
          "predicted": "/powerfit/energy_predicted_j", "soc": "/powerfit/soc",
          "end_soc": "/powerfit/end_soc_predicted"}


class Telemetry:
    """Publishes a drive's plan, horizon, energy and SoC on ``ros``'s node (see the module docstring)."""

    phase = Phase.after_solve

    def __init__(self, ros: Ros2Node) -> None:
        from nav_msgs.msg import Path
        from rclpy.qos import DurabilityPolicy, QoSProfile
        from std_msgs.msg import Float64

        self.ros, self._Float64, self._Path = ros, Float64, Path
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        node = ros.node
        self.pubs = {k: node.create_publisher(Path if k in ("plan", "horizon") else Float64, topic,
                                              latched if k in ("plan", "end_soc") else 10)
                     for k, topic in TOPICS.items()}
        self._plan: np.ndarray | None = None
        self._steps = 0
        self.predicted_j = 0.0

    def begin(self, end_soc_predicted: float | None) -> Telemetry:
        """A new drive (the robot serves one goal after another on one node)."""
        self._plan, self._steps, self.predicted_j = None, 0, 0.0
        if end_soc_predicted is not None and math.isfinite(end_soc_predicted):
            self._number("end_soc", end_soc_predicted)
        return self

    def act(self, nav: Navigator, period: Period) -> bool:
        if nav.state.path is not self._plan:           # a new reference path (the start, a replan)
            self._plan = nav.state.path
            self.pubs["plan"].publish(self._path(self._plan))
        sol = period.sol
        if sol is not None and sol.predicted is not None:
            self.pubs["horizon"].publish(self._path(np.asarray(sol.predicted)[:, :3]))
        steps = nav.recorder.steps                     # the moves sent since the last period, as the log prices them
        for st in steps[self._steps:]:
            if math.isfinite(st.power_predicted_w):
                self.predicted_j += st.power_predicted_w * nav.settings.control_period_s
        self._steps = len(steps)
        self._number("measured", float(getattr(nav.robot, "energy_j", float("nan"))))
        self._number("predicted", self.predicted_j)
        self._number("soc", float(period.ob.soc))
        return False

    def _number(self, key: str, value: float) -> None:
        self.pubs[key].publish(self._Float64(data=float(value)))

    def _path(self, xy: np.ndarray) -> Any:
        from geometry_msgs.msg import PoseStamped

        msg = self._Path()
        msg.header.frame_id = "map"
        msg.header.stamp = self.ros.node.get_clock().now().to_msg()
        poses = []
        for row in np.asarray(xy, float):
            p = PoseStamped()
            p.header = msg.header
            p.pose.position.x, p.pose.position.y = float(row[0]), float(row[1])
            if row.size > 2:
                p.pose.orientation.z, p.pose.orientation.w = math.sin(row[2] / 2), math.cos(row[2] / 2)
            else:
                p.pose.orientation.w = 1.0
            poses.append(p)
        msg.poses = poses
        return msg
