"""Collision monitor: the last check between the controller and the wheels.

The NMPC's obstacle terms are costs, not constraints. The thesis's potential field is
evaluated at predicted states 1.8 s apart, which can straddle the one lidar return it is
built on, and a local minimum of the field can leave the optimiser driving at full speed
into a wall it sees. On the simulator a collision ends the run; a real robot, or the ROS
sim node, would push against the obstacle until the time limit.

So, like Nav2's ``collision_monitor`` in its "approach" mode, every command is checked
before it is sent: follow the commanded arc for one control period, then a stop at
``decel_mps2`` with the turn rate held, and measure how close the robot's disc comes to any
lidar return. An arc that comes closer than ``radius_m + margin_m`` — and closer than the
robot is now, so that a robot already close may still move away — is refused, and the
forward speed is cut to the largest fraction in ``scales`` whose arc is clear (0 at worst).
The turn rate is kept: a round robot turning on the spot cannot hit anything.

The LDS-01 sees nothing nearer than 0.12 m, 15 mm beyond the TurtleBot3's radius: an obstacle
the robot has come that close to drops out of the scan. So :class:`CollisionMonitor` keeps
the returns of the last ``memory_s`` seconds near the robot, and beyond that those still
inside the blind zone (``blind_m``), where no scan can confirm or clear them — as a
costmap's obstacle layer remembers what it saw. The margin (1 cm by default) sits inside
the fast profile's safety guard (2 cm), so that the two do not fight: the guard keeps the
planned moves clear, the monitor catches what the costs let through. The check costs a few
microseconds of numpy while the way ahead is clear and about 0.1 ms when something is near.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.distance import cdist

from powerfit.core.errors import ConfigError

__all__ = ["CollisionMonitor", "MonitorSettings", "limit_speed"]


@dataclass(frozen=True, slots=True)
class MonitorSettings:
    radius_m: float                        # the robot's footprint (a disc)
    margin_m: float = 0.01                 # kept free around it
    decel_mps2: float = 0.3                # braking assumed after the period (the NMPC's limit)
    samples: int = 10                      # points along each arc
    scales: tuple[float, ...] = (1.0, 0.8, 0.6, 0.4, 0.2, 0.0)
    memory_s: float = 2.0                  # returns remembered this long (0: the latest scan only)
    memory_reach_m: float = 0.6            # ... within this distance of the robot
    blind_m: float = 0.0                   # the lidar's minimum range: returns nearer are kept until left behind

    def __post_init__(self) -> None:
        if not (self.radius_m > 0 and self.margin_m >= 0 and self.decel_mps2 > 0 and self.samples >= 2
                and self.memory_s >= 0 and self.memory_reach_m > 0 and self.blind_m >= 0):
            raise ConfigError("collision monitor: need radius > 0, margin >= 0, deceleration > 0, samples >= 2, "
                              "memory >= 0 s, memory reach > 0, blind zone >= 0")
        if not self.scales or self.scales[0] != 1.0 or self.scales[-1] != 0.0:
            raise ConfigError("collision monitor: scales must run from 1.0 down to 0.0")


def _arcs(pose: np.ndarray, v: np.ndarray, omega: float, period_s: float, m: MonitorSettings) -> np.ndarray:
    """(len(v), samples, 2): positions along each arc — speed v[i] for the period, then braking."""
    t_end = period_s + v / m.decel_mps2                                    # (S,)
    t = np.linspace(0.0, 1.0, m.samples + 1)[None, :] * t_end[:, None]    # (S, n+1)
    coast = np.clip(t - period_s, 0.0, None)
    dist = v[:, None] * t - 0.5 * m.decel_mps2 * coast ** 2
    heading = pose[2] + omega * 0.5 * (t[:, 1:] + t[:, :-1])               # midpoint heading of each piece
    ds = np.diff(dist, axis=1)
    xy = np.cumsum(np.stack([ds * np.cos(heading), ds * np.sin(heading)], axis=-1), axis=1)
    return np.asarray(pose[:2] + xy, float)


def limit_speed(scan_xy: np.ndarray, pose: np.ndarray, v_mps: float, omega_radps: float, period_s: float,
                m: MonitorSettings) -> tuple[float, bool]:
    """(forward speed to send, whether it was cut). ``scan_xy``: lidar returns in the pose's frame."""
    if v_mps <= 0.0 or scan_xy.size == 0:
        return v_mps, False
    pose = np.asarray(pose, float)
    keep = m.radius_m + m.margin_m
    reach = v_mps * (period_s + v_mps / (2 * m.decel_mps2)) + keep        # the longest arc, plus the body
    d2 = np.sum((scan_xy - pose[:2]) ** 2, axis=1)
    near = scan_xy[d2 <= reach ** 2]
    if not len(near):
        return v_mps, False
    floor = min(keep, float(np.sqrt(d2.min()))) ** 2                       # closer than now is never allowed
    moving = np.array([s for s in m.scales if s > 0.0]) * v_mps
    pts = _arcs(pose, moving, omega_radps, period_s, m)
    closest = cdist(pts.reshape(-1, 2), near, "sqeuclidean").min(axis=1).reshape(len(moving), -1).min(axis=1)
    clear = np.nonzero(closest >= floor - 1e-12)[0]
    if not len(clear):
        return 0.0, True
    k = int(clear[0])
    return float(moving[k]), k > 0


class CollisionMonitor:
    """:func:`limit_speed` against the latest scan and the returns of the last ``memory_s`` seconds."""

    def __init__(self, settings: MonitorSettings) -> None:
        self.s = settings
        self._memory: list[tuple[float, np.ndarray]] = []
        self._last: np.ndarray | None = None
        self.limited = 0                                   # periods whose command was cut

    def observe(self, t_s: float, scan_xy: np.ndarray, xy: np.ndarray) -> None:
        if scan_xy is not self._last:                      # a robot may hand the same scan out twice
            self._last = scan_xy
            near = scan_xy[np.sum((scan_xy - xy) ** 2, axis=1) <= self.s.memory_reach_m ** 2] if scan_xy.size else scan_xy
            self._memory.append((t_s, near))
        kept = []
        for t, pts in self._memory:
            if t_s - t > self.s.memory_s:                  # old: only what the lidar cannot see now
                pts = pts[np.sum((pts - xy) ** 2, axis=1) < self.s.blind_m ** 2] if len(pts) else pts
            if t_s - t <= self.s.memory_s or len(pts):
                kept.append((t, pts))
        self._memory = kept

    def points(self) -> np.ndarray:
        pts = [p for _, p in self._memory if len(p)]
        return np.vstack(pts) if pts else np.zeros((0, 2))

    def limit(self, pose: np.ndarray, v_mps: float, omega_radps: float, period_s: float) -> tuple[float, bool]:
        v, cut = limit_speed(self.points(), pose, v_mps, omega_radps, period_s, self.s)
        self.limited += cut
        return v, cut
