"""How fast a drive stops on SIGINT or SIGTERM, in every profile and solver (issue target: 0.5 s).

A treadmill robot (it never arrives, so only the signal ends the run) is driven by the real NMPC;
a timer thread sends the signal at a random moment — usually inside a solve, where CasADi
swallows it. Printed per variant: the worst and median wall time from the signal to
``run_navigation`` returning with the robot stopped, against one control period of solving
measured in the same process (the baseline: a stop can never beat the solve it lands in).
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from powerfit.core.signals import stop_on_signals
from powerfit.nav.nmpc import NMPC, profile
from powerfit.nav.run import NavSettings, run_navigation
from tests.nav.test_signals import _Treadmill

TRIALS = 8
TARGET_S = 0.5


def main() -> None:
    rng = np.random.default_rng(0)
    path = np.column_stack([np.linspace(0.0, 3.0, 151), np.zeros(151)])
    worst_all = 0.0
    for prof, solver in (("thesis", "ipopt"), ("thesis", "fatrop"), ("fast", "ipopt"), ("fast", "fatrop")):
        ctrl = NMPC(profile(prof, solver=solver))
        lat = []
        for k in range(TRIALS):
            robot = _Treadmill()
            sent: list[float] = []

            def fire(signum: int, sent: list[float] = sent) -> None:
                sent.append(time.perf_counter())
                os.kill(os.getpid(), signum)

            signum = signal.SIGINT if k % 2 else signal.SIGTERM
            timer = threading.Timer(float(rng.uniform(0.3, 0.8)), fire, (signum,))
            with stop_on_signals() as flag:
                robot.flag = flag
                timer.start()
                res = run_navigation(robot, path, (3.0, 0.0), ctrl,
                                     settings=NavSettings(time_limit_s=1e6, stall_s=0.0), stop=flag)
                done = time.perf_counter()
            timer.join()
            assert res.summary["status"] == "interrupted" and robot.after_signal == 0 and robot.stops >= 1
            lat.append(done - sent[0])
        solve = float(np.median(res.log["solve_ms"])) / 1e3
        worst_all = max(worst_all, max(lat))
        print(f"{prof}/{solver}: stop after the signal worst {max(lat) * 1e3:.1f} ms, median "
              f"{np.median(lat) * 1e3:.1f} ms ({TRIALS} signals); one solve {solve * 1e3:.2f} ms "
              f"(worst/solve {max(lat) / solve:.1f}x)")
    print(f"{'met' if worst_all <= TARGET_S else 'MISSED'}: every drive stopped within {TARGET_S} s of the signal "
          f"(worst {worst_all * 1e3:.1f} ms)")


if __name__ == "__main__":
    main()
