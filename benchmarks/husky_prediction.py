"""Whole-run energy prediction on the Husky's navigation drives, over odometry against commands.

Drives the energy experiment's start-goal pairs 20-39 (its report uses 0-19: these are held out
from it) on the simulator, shortest path without power and energy-aware path in energy mode,
on a Dask LocalCluster, and prices each finished drive four ways against the simulator's true
energy: the bundled Husky model over the motion the odometry measured (what `nav` and
`powerfit predict` do) and over the commands (the baseline), and the simulator's own physics
(:class:`powerfit.experiment.bound.TruePower`) over each: the floor a 5 Hz log leaves.

Target (the energy issue): the model within 3 % on every drive. Prints median and worst |error|.

Run: ``python benchmarks/husky_prediction.py [--pairs N] [--model MODEL.json]`` (pairs 20 .. 20+N-1,
default 20; ``--model`` prices the bundled model's drives with a candidate model instead).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

FIRST_PAIR = 20
COMMAND_ONLY = ["odom_v_mps", "odom_omega_radps"]


def drive(route: str, planner: str, mode: str) -> tuple[str, float, Any]:
    """One drive of the energy experiment's setup: its true energy and its log."""
    from powerfit.core.maps import save_map
    from powerfit.core.robot import load_platform
    from powerfit.experiment import energy as E
    from powerfit.mission import NavRequest, navigate
    from powerfit.model.modelfile import bundled_model

    robot = load_platform("husky_a200")
    model = str(bundled_model(robot.name))
    m, start, goal = E.pair_map(route, robot)
    with tempfile.TemporaryDirectory() as tmp:
        world = Path(tmp) / f"{route}.yaml"
        save_map(m, world)
        out = navigate(NavRequest(world=str(world), start=start, goal=goal, platform=robot, model=model,
                                  power_term=mode == "energy", params=E.nav_params(robot), mode="energy",
                                  power_weight=E.energy_weight(robot.name, model) if mode == "energy" else None,
                                  objective=planner, time_limit_s=300, seed=0))
    return f"{route} {planner}/{mode}", float(out.summary["energy_j"]), out.result.log


def main() -> int:
    from dask.distributed import Client, LocalCluster

    from powerfit.core.robot import load_platform
    from powerfit.experiment import energy as E
    from powerfit.experiment.bound import TruePower
    from powerfit.export import load_power_function
    from powerfit.model.modelfile import bundled_model
    from powerfit.nav.predict import predict_drive

    n = int(sys.argv[sys.argv.index("--pairs") + 1]) if "--pairs" in sys.argv else 20
    robot = load_platform("husky_a200")
    model = Path(sys.argv[sys.argv.index("--model") + 1]) if "--model" in sys.argv else bundled_model(robot.name)
    pricings = {"model": load_power_function(model, clamp=True), "physics": TruePower(robot)}
    routes = [p.route for p in E.pairs(FIRST_PAIR + n)[FIRST_PAIR:]]
    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        futures = [client.submit(drive, r, pl, md, pure=False)
                   for r in routes for pl, md in (("shortest", "no_power"), ("energy", "energy"))]
        drives = [f.result() for f in futures]
    err: dict[str, list[float]] = {}
    for _, truth, log in drives:
        for name, fn in pricings.items():
            for over, frame in (("odometry", log), ("commands", log.drop(columns=COMMAND_ONLY))):
                e = predict_drive(fn, robot, frame, period_s=0.2).energy_j
                err.setdefault(f"{name} over {over}", []).append(abs(e / truth - 1) * 100)
    print(f"{len(drives)} Husky drives, pairs {FIRST_PAIR}-{FIRST_PAIR + n - 1}; |whole-run energy error| against the truth")
    print("| pricing | median % | worst % |\n|---|---|---|")
    for name, e in err.items():
        print(f"| {name} | {np.median(e):.2f} | {np.max(e):.2f} |")
    worst = max(err["model over odometry"])
    print(f"model over odometry, worst {worst:.2f} %: target <= 3 % on every drive -> {'met' if worst <= 3 else 'MISSED'}")
    return 0 if worst <= 3 else 1


if __name__ == "__main__":
    raise SystemExit(main())
