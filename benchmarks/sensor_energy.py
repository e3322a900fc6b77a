"""Ingest's energy from a simulated log against the simulator's true energy, on every bundled robot.

For each bundled description, simulates teleop (``MINUTES``, default 3, seeds 1-3), writes the
ROS 1 bag, ingests it and prints the ingested energy over the true energy, twice: with the
battery monitor reading at the instant (``sensors.battery_average_s: 0``, the baseline) and with
its default reading, the mean over one period of its own clock; and a robot whose current spikes
at each key press (the Jackal on the Burger's 9-ohm servos: 470 W for 25 ms), where reading at the
instant misses most. Target: every ratio within 1 % of 1 for the default.  Run: ``python benchmarks/sensor_energy.py [MINUTES]``.
"""

from __future__ import annotations

import dataclasses
import sys
import tempfile
from pathlib import Path

import numpy as np


def ratio(robot, minutes: float, seed: int, folder: Path) -> float:
    from powerfit.ingest.pipeline import ingest_logs
    from powerfit.sim import simulate_teleop, write_log

    run = simulate_teleop(robot=robot, minutes=minutes, seed=seed, epoch_s=1.7e9)
    path = folder / f"{robot.name}_{seed}_{robot.sensors.battery_window_s:g}.bag"
    write_log(run, path, "bag")
    frame = ingest_logs([path], platform=robot).frame
    return float(frame["power_w"].sum() * np.median(np.diff(frame["t_s"])) / run.sim.energy_j)


def main() -> None:
    from powerfit.core.robot import Drivetrain, Motor, bundled_platforms, load_platform

    minutes = float(sys.argv[1]) if len(sys.argv) > 1 else 3.0
    worst = 0.0
    print(f"{'robot':24s} {'at the instant':>26s} {'averaged (default)':>26s}")
    with tempfile.TemporaryDirectory() as tmp:
        jackal = load_platform("jackal")
        spiky = dataclasses.replace(jackal, name="jackal_on_burger_servos", motor=Motor(), drivetrain=Drivetrain())
        for name, robot in [*((n, load_platform(n)) for n in bundled_platforms()), (spiky.name, spiky)]:
            instant = dataclasses.replace(robot, sensors=dataclasses.replace(robot.sensors, battery_average_s=0.0))
            base = [ratio(instant, minutes, s, Path(tmp)) for s in (1, 2, 3)]
            ours = [ratio(robot, minutes, s, Path(tmp)) for s in (1, 2, 3)]
            worst = max(worst, *(abs(r - 1) for r in ours))
            print(f"{name:24s} {' '.join(f'{r:8.4f}' for r in base)} {' '.join(f'{r:8.4f}' for r in ours)}")
    print(f"worst averaged miss {100 * worst:.2f} % (target <= 1 %): {'MET' if worst <= 0.01 else 'MISSED'}")


if __name__ == "__main__":
    main()
