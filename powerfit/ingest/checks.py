"""A training table checked against the robot it is said to be of.

A table's motion beyond the robot's limits, or its power below zero or far beyond what the
description's pack can give, is a table of another robot, or a column in another unit: the fit
would learn it without a word. :func:`robot_warnings` names each such value, the limit it breaks
and the way out; ingest puts them among the table's warnings (and prints them).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from powerfit.core import columns as C
from powerfit.core.robot import RobotDescription

__all__ = ["OVER_LIMIT", "check_power", "robot_warnings"]

#: how far past a limit a table's motion may go (odometry noise, a limit set a little low)
OVER_LIMIT = 1.2


def check_power(frame: pd.DataFrame, where: str) -> None:
    """Refuse a table no battery-powered robot wrote: a pack voltage at or below zero, or a power
    whose median is (a reversed current would make a table of negative energy)."""
    from powerfit.core.errors import IngestError

    for col, what, fix in ((C.VOLTAGE, "pack voltage", "check the voltage column and its unit"),
                           (C.POWER, "power", "is the current's sign reversed (scale: -1 in the recipe) or its "
                                              "column another's?")):
        if col in frame:
            x = frame[col].to_numpy(float)
            x = x[np.isfinite(x)]
            if x.size and (mid := float(np.median(x))) <= 0:
                raise IngestError(f"{where}: the {what} is {mid:.4g} {'V' if col == C.VOLTAGE else 'W'} "
                                  f"(median); a robot's battery discharges as it drives: {fix}")


def robot_warnings(frame: pd.DataFrame, robot: RobotDescription, where: str) -> list[str]:
    """What in ``frame`` the ``robot`` cannot have done (robust highs: the 99.5th percentile)."""
    out = []
    lim = robot.limits
    for col, top, unit, what in ((C.V, lim.v_max_mps, "m/s", "speed"), (C.OMEGA, lim.omega_max_radps, "rad/s",
                                                                           "turn rate")):
        if col not in frame:
            continue
        x = np.abs(frame[col].to_numpy(float))
        x = x[np.isfinite(x)]
        if x.size and (high := float(np.percentile(x, 99.5))) > OVER_LIMIT * top:
            out.append(f"{where}: {what} reaches {high:.3g} {unit}, {high / top:.1f}x the {robot.name}'s limit "
                       f"{top:g} {unit}: is it another robot's log, or a column in another unit? check --platform "
                       "and the recipe's units")
    if C.POWER in frame:
        p = frame[C.POWER].to_numpy(float)
        p = p[np.isfinite(p)]
        if p.size and (low := float(np.percentile(p, 0.5))) < 0:
            out.append(f"{where}: power falls to {low:.3g} W; a battery that drives a robot discharges — is the "
                       "current's sign reversed in the recipe?")
    return out
