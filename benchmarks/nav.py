"""NMPC solve time and whole-scenario speed on the five thesis configurations.

For each configuration: plan the reference path, drive the simulated TurtleBot3 with the
thesis profile (N 4, Nc 1, dt 1.8 s, Ipopt) and the sample power model; report the solve
time (median, p95) and simulated seconds per wall-clock second. Baseline in the same run:
real time (1×). Targets: solve median ≤ 2 ms (thesis profile), scenario ≥ 50× real time.

Run: ``python benchmarks/nav.py``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from powerfit.export import load_power_function
from powerfit.nav.nmpc import CONTROLLER_SMOOTH_ABS, NMPC, THESIS
from powerfit.nav.planning import plan_path
from powerfit.nav.robot import SimRobot
from powerfit.nav.run import run_navigation
from powerfit.sim import Simulator, default_robot, render_map, thesis_world

MODEL = Path(__file__).resolve().parents[1] / "models" / "burger_power.json"


def main() -> None:
    power = load_power_function(MODEL, clamp=True, smooth_abs=CONTROLLER_SMOOTH_ABS)
    medians, speedups = [], []
    for c in range(1, 6):
        w = thesis_world(c)
        ref = plan_path(render_map(w.without(hidden=True), 0.05), (0.0, 0.0), w.goals[0], time_s=0.5, seed=0,
                        inflation_m=0.16)
        sim = Simulator(default_robot(), w, seed=c)
        t = time.perf_counter()
        res = run_navigation(SimRobot(sim, seed=c), ref.path, w.goals[0], NMPC(THESIS, power=power))
        wall = time.perf_counter() - t
        s = res.summary
        medians.append(s["solve_ms_median"])
        speedups.append(s["time_s"] / wall)
        print(f"config {c}: {s['status']:<8s} {s['time_s']:5.1f} s, {s['energy_j']:5.0f} J, clearance {s['min_clearance_m']:.3f} m; "
              f"solve median {s['solve_ms_median']:.2f} ms, p95 {s['solve_ms_p95']:.2f} ms; {s['time_s'] / wall:5.0f}x real time")
    print(f"targets: solve median <= 2 ms -> {np.median(medians):.2f} ms ({'met' if np.median(medians) <= 2 else 'MISSED'}); "
          f">= 50x real time -> {min(speedups):.0f}x ({'met' if min(speedups) >= 50 else 'MISSED'})")


if __name__ == "__main__":
    main()
