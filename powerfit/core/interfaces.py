"""The ``Robot`` seam: what the navigator needs from a robot, simulated or real.

A robot gives an :class:`Observation` (the pose and twist it believes, the latest lidar scan,
battery voltage and current) and takes velocity commands; ``stop()`` must always leave it
commanded to zero. It says where its pose comes from (``localization``) and how often it held
still for stale sensors (``sensor_holds``). A simulated robot also tells the truth the robot itself cannot know
(:class:`TruthSample` each period, :class:`RunTruth` at the end); a real robot returns
``None`` for both, and the navigator then judges by what the robot reports.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from powerfit.core.robot import RobotDescription

__all__ = ["Observation", "Robot", "RunTruth", "TruthSample"]


@dataclass(frozen=True, slots=True)
class Observation:
    t_s: float
    x: float
    y: float
    theta: float
    v_mps: float
    omega_radps: float
    scan_xy: np.ndarray          # (n, 2) lidar returns in the frame of (x, y, theta) (finite ranges only)
    voltage_v: float
    current_a: float             # discharge positive
    soc: float
    #: the pose (x, y, theta) the scan's returns were projected from (odometry at the scan's
    #: stamp) and the scan's sequence number; a localizer matches each new scan once
    scan_pose: tuple[float, float, float] | None = None
    scan_seq: int = -1


@dataclass(frozen=True, slots=True)
class TruthSample:
    """The simulator's truth after the last command."""

    x: float
    y: float
    theta: float
    collided: bool               # any collision so far
    step_power_w: float          # true mean battery power over the last command
    energy_j: float = float("nan")   # true battery energy since the start


@dataclass(frozen=True, slots=True)
class RunTruth:
    """The simulator's truth over a whole run."""

    energy_j: float
    collisions: int
    path_length_m: float
    min_clearance_m: float
    xy: np.ndarray               # (n, 2) the true path, every physics step
    #: per terrain crossed: its shares of the true distance and energy (empty: one kind of floor)
    terrain: dict[str, dict[str, float]] = field(default_factory=dict)


class Robot(Protocol):
    @property
    def description(self) -> RobotDescription:
        """The robot's description (geometry, limits, battery, sensors)."""
        ...

    def observe(self) -> Observation: ...

    def command(self, v_mps: float, omega_radps: float, duration_s: float) -> None: ...

    def stop(self) -> None: ...

    def truth(self) -> TruthSample | None: ...

    def run_truth(self) -> RunTruth | None: ...

    @property
    def energy_j(self) -> float:
        """Energy the robot measured (battery topic or sensor) since the run began."""
        ...

    @property
    def localization(self) -> str:
        """Where the pose it observes comes from: ``odom`` (its odometry) or ``tf`` (a localizer's
        map -> odom, on a ROS robot)."""
        ...

    @property
    def sensor_holds(self) -> int:
        """Periods it held still for stale sensors (0 for a robot that never holds)."""
        ...
