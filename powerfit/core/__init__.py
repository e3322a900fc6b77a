"""What every stage shares, importing nothing else of powerfit.

:mod:`.robot` the robot description (``--platform``: geometry and drive, limits, footprint,
battery and OCV, sensors, firmware conventions; kinematics and sensor conversions), :mod:`.interfaces`
the ``Robot`` seam, :mod:`.errors` the error tree, :mod:`.columns` column names with units,
:mod:`.maps` occupancy maps, :mod:`.table` the training table's schema, :mod:`.outputs` atomic
no-clobber outputs, :mod:`.plotting`, :mod:`.signals` stopping on SIGINT/SIGTERM,
:mod:`.ccompile` gcc for generated C, and :mod:`.choices` the commands' named choices (enums).
"""

from __future__ import annotations

from powerfit.core.errors import PowerfitError
from powerfit.core.interfaces import Observation, Robot, RunTruth, TruthSample
from powerfit.core.robot import DEFAULT_PLATFORM, RobotDescription, bundled_platforms, default_platform, load_platform

__all__ = ["DEFAULT_PLATFORM", "Observation", "PowerfitError", "Robot", "RobotDescription", "RunTruth", "TruthSample",
           "bundled_platforms", "default_platform", "load_platform"]
