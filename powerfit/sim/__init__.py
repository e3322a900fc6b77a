"""The simulated TurtleBot3: robot parameters, worlds, true power physics, sensors, logs.

The simulator's true power model (:mod:`powerfit.sim.power`) is the ground truth every
energy figure comes from; it is never fitted and never seen by :mod:`powerfit.fit`.
"""

from __future__ import annotations

from powerfit.sim.api import FULL_DISCHARGE_V, render_map, resolve_robot, resolve_world, simulate_teleop
from powerfit.sim.logs import LogFormat, SimRun, write_log
from powerfit.sim.params import RobotParams, default_robot, load_robot
from powerfit.sim.power import idle_power_w, true_power_w
from powerfit.sim.robot import Simulator, wheel_targets
from powerfit.sim.teleop import TeleopDriver, drive_teleop
from powerfit.sim.world import (BUNDLED_WORLDS, GridWorld, VectorWorld, World, bundled_world, load_world,
                                thesis_world)

__all__ = [
    "BUNDLED_WORLDS", "FULL_DISCHARGE_V", "GridWorld", "LogFormat", "RobotParams", "SimRun", "Simulator",
    "TeleopDriver", "VectorWorld", "World", "bundled_world", "default_robot", "drive_teleop",
    "idle_power_w", "load_robot", "load_world", "render_map", "resolve_robot", "resolve_world",
    "simulate_teleop", "thesis_world", "true_power_w", "wheel_targets", "write_log",
]
