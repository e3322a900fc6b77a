"""The simulated robot: worlds, true power physics, sensors, logs, and the simulator as a ``Robot``.

The simulator's true power model (:mod:`powerfit.sim.power`) is the ground truth every
energy figure comes from; it is never fitted and never seen by :mod:`powerfit.fit`.
"""

from __future__ import annotations

from powerfit.core.robot import RobotDescription, default_platform, load_platform
from powerfit.sim.adapter import SimRobot
from powerfit.sim.api import FULL_DISCHARGE_V, known_map, render_map, resolve_world, simulate_teleop
from powerfit.sim.logs import LogFormat, SimRun, write_log
from powerfit.sim.power import idle_power_w, true_power_w
from powerfit.sim.robot import Simulator, wheel_targets
from powerfit.sim.teleop import TeleopDriver, drive_teleop
from powerfit.sim.world import BUNDLED_WORLDS, GridWorld, VectorWorld, World, bundled_world, load_world, thesis_world

__all__ = [
    "BUNDLED_WORLDS", "FULL_DISCHARGE_V", "GridWorld", "LogFormat", "RobotDescription", "SimRobot", "SimRun", "Simulator",
    "TeleopDriver", "VectorWorld", "World", "bundled_world", "default_platform", "drive_teleop",
    "idle_power_w", "known_map", "load_platform", "load_world", "render_map", "resolve_world",
    "simulate_teleop", "thesis_world", "true_power_w", "wheel_targets", "write_log",
]
