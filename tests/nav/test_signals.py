"""SIGINT and SIGTERM end a drive within a control period, even when they land inside a solve
(CasADi swallows the KeyboardInterrupt there): the robot is stopped, what was driven is kept."""

from __future__ import annotations

import os
import signal
import threading

import numpy as np
import pytest

from powerfit.core.interfaces import Observation
from powerfit.core.robot import default_platform
from powerfit.core.signals import stop_on_signals
from powerfit.nav.nmpc import NMPC, profile
from powerfit.nav.run import NavSettings, run_navigation


class _Treadmill:
    """A robot that never gets anywhere (so the run lasts until the signal); counts its commands."""

    description = default_platform()
    energy_j = 0.0

    def __init__(self) -> None:
        self.t, self.moves, self.stops, self.after_signal = 0.0, 0, 0, 0
        self.flag = None

    localization = "odom"
    sensor_holds = 0

    def truth(self) -> None:
        return None

    def run_truth(self) -> None:
        return None

    def observe(self) -> Observation:
        wall = np.array([[1.0, y] for y in np.linspace(-0.5, 0.5, 20)])
        return Observation(self.t, 0.0, 0.0, 0.0, 0.0, 0.0, wall, 12.0, 0.5, 0.9)

    def command(self, v: float, w: float, duration: float) -> None:
        self.moves += 1
        self.after_signal += bool(self.flag is not None and self.flag.raised and v != 0.0)
        self.t += duration

    def stop(self) -> None:
        self.stops += 1


@pytest.mark.parametrize(("prof", "solver", "signum"), [
    ("thesis", "ipopt", signal.SIGINT), ("thesis", "fatrop", signal.SIGTERM),
    ("fast", "ipopt", signal.SIGTERM), ("fast", "fatrop", signal.SIGINT),
])
def test_a_signal_during_the_solves_ends_the_run(prof: str, solver: str, signum: int) -> None:
    robot = _Treadmill()
    path = np.column_stack([np.linspace(0.0, 3.0, 151), np.zeros(151)])
    ctrl = NMPC(profile(prof, solver=solver))
    timer = threading.Timer(0.6, os.kill, (os.getpid(), signum))
    with stop_on_signals() as flag:
        robot.flag = flag
        timer.start()
        res = run_navigation(robot, path, (3.0, 0.0), ctrl, settings=NavSettings(time_limit_s=1e6, stall_s=0.0),
                             stop=flag)
    timer.join()
    assert flag.signum == signum and flag.exit_code == 128 + signum
    assert res.summary["status"] == "interrupted" and not res.summary["success"]
    assert robot.moves > 3 and len(res.log) > 3          # the drive so far is in the log
    assert robot.after_signal == 0                       # no move was sent after the signal
    assert robot.stops >= 1                              # and the robot was told to stop
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler   # handlers restored
