"""The named choices of the commands and the API (each an option's set of values).

They live here, apart from the stages that act on them, because this module imports nothing
heavy: the CLI builds every command's options from these, so ``powerfit --help`` and a refused
option answer in under a second, without the 1.5 s of importing pandas, scipy and matplotlib.
Each stage re-exports its own (``powerfit.nav.run.Avoid`` ...).
"""

from __future__ import annotations

from enum import StrEnum


class Split(StrEnum):
    """How a training table's rows are held out for validation."""

    run = "run"          # whole runs (files, or segments within one)
    block = "block"      # whole blocks of time
    random = "random"    # single rows


class TimeBase(StrEnum):
    """Which stamp of a ROS log places a message in time."""

    log = "log"          # when the recorder received it
    header = "header"    # the message's own header stamp


class SocMethod(StrEnum):
    """Where a table's state of charge comes from."""

    auto = "auto"
    percentage = "percentage"
    voltage = "voltage"
    coulomb = "coulomb"


class LogFormat(StrEnum):
    """The log formats the simulator writes."""

    bag = "bag"
    mcap = "mcap"
    db3 = "db3"
    csv = "csv"

    @property
    def ros2(self) -> bool:
        return self in (LogFormat.mcap, LogFormat.db3)


class EngineName(StrEnum):
    """The symbolic-regression engines."""

    operon = "operon"
    pysr = "pysr"


class Normalize(StrEnum):
    """How a fit scales its inputs."""

    minmax = "minmax"
    none = "none"


class Avoid(StrEnum):
    """How the robot gets round an obstacle its map did not show."""

    potential = "potential"    # the thesis's lidar-triggered potential field
    replan = "replan"          # stop and plan again (thesis table 4.2's baseline)


class RobotKind(StrEnum):
    """Which robot ``navigate`` drives."""

    sim = "sim"      # the simulator, in-process
    ros1 = "ros1"    # rospy: a TurtleBot3, or `powerfit simulate robot --ros1`
    ros2 = "ros2"    # rclpy over DDS: a ROS 2 robot, or `powerfit simulate robot --ros2`


class Objective(StrEnum):
    """What a reference route minimises."""

    shortest = "shortest"       # length: the planner's path (no power model needed)
    energy = "energy"           # the model's energy, route and manoeuvres, on the terrain crossed
    time = "time"               # time, at the model's least-energy cruise on each terrain
