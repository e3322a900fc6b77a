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

__all__ = ["OVER_LIMIT", "TIME_UNITS_S", "check_clock", "check_power", "max_power_w", "robot_warnings"]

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


#: a log whose rows share their stamps this many to one has a clock coarser than its rows
REPEATS_PER_STAMP = 1.5
#: time units a wrong one is told from, and their seconds
TIME_UNITS_S = (("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9), ("s", 1.0), ("min", 60.0))


def check_clock(t_s: np.ndarray, where: str, unit: str, seconds_per_unit: float, max_gap_s: float,
                warnings: list[str]) -> None:
    """Diagnose a clock that would leave nothing to resample, and warn of one that loses rows.

    Rows that share their stamps (a time column rounded to whole seconds: 19 rows a stamp) are
    averaged into one sample each; and a median step longer than the gap that splits a run says the
    time's unit is wrong (milliseconds read as seconds). Either is named with its figures and the
    way out, instead of the resampler's "no segment longer than two grid steps"."""
    from powerfit.core.errors import IngestError

    t = np.asarray(t_s, float)
    t = t[np.isfinite(t)]
    if t.size < 3:
        return
    stamps = np.unique(t)
    per_stamp = t.size / stamps.size
    step = float(np.median(np.diff(stamps))) if stamps.size > 1 else float("inf")
    if per_stamp >= REPEATS_PER_STAMP:
        say = (f"{where}: {t.size - stamps.size} of {t.size} rows repeat a time stamp ({per_stamp:.3g} rows a stamp, "
               f"a stamp every {step:.3g} s): the time column is coarser than the rows (rounded to "
               f"{'whole seconds' if np.allclose(stamps, np.round(stamps)) else 'a coarse step'}?)")
        if step > max_gap_s:
            raise IngestError(f"{say}; rows a stamp are averaged, which leaves gaps longer than {max_gap_s:g} s "
                              "everywhere: give a finer time column")
        warnings.append(f"{say}; rows sharing a stamp were averaged into one")
    elif step > max_gap_s:
        here = seconds_per_unit if seconds_per_unit > 0 else 1.0
        fits = [(name, step * f / here) for name, f in TIME_UNITS_S
                if name != unit and 1e-4 <= step * f / here <= max_gap_s]
        hint = (f"; is it in {fits[0][0]}? (time: {{unit: {fits[0][0]}}} makes the step {fits[0][1]:.3g} s)" if fits
                else "; check the time column and its unit")
        raise IngestError(f"{where}: the rows are {step:.3g} s apart (median, time unit {unit}), more than the "
                          f"{max_gap_s:g} s gap that splits a run{hint}")


def max_power_w(robot: RobotDescription) -> float:
    """The most power the description's pack can deliver: a full pack's open-circuit voltage into a
    load matched to its internal resistance, V²/4R (infinite for an ideal pack)."""
    r = robot.battery.internal_resistance_ohm
    v = float(robot.battery.ocv(1.0))
    return v * v / (4 * r) if r > 0 else float("inf")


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
        top = max_power_w(robot)
        if p.size and (high := float(np.percentile(p, 99.5))) > top:
            out.append(f"{where}: power reaches {high:.4g} W, beyond the {top:.4g} W the {robot.name}'s pack can "
                       f"deliver (V^2/4R: {float(robot.battery.ocv(1.0)):.3g} V full, "
                       f"{robot.battery.internal_resistance_ohm:g} ohm): is it another robot's log, or the current "
                       "in another unit (mA)? check --platform and the recipe's units")
    return out
