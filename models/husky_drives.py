"""Drives that show the Husky's model where a navigator drives: training rows for its fit.

A navigator drives a Husky nine tenths of its time at 1 m/s, straight or correcting its course;
teleop spends a few percent of its time there, and a fit on teleop alone draws the straight
cruise a few percent under the truth, which is most of a drive's energy. These are the energy
experiment's start-goal pairs 40-79 (its report drives 0-19, benchmarks/husky_prediction.py
20-39: none of these maps is scored), each driven once on the simulator by the shortest path
without power, as a user would drive a robot to collect its data: neither the planner nor the
controller uses the model, so the rows do not depend on it. Each drive is a run folder of
``powerfit nav``; ``powerfit ingest OUT/* --recipe powerfit_run`` makes them a training table of
what the robot measured (its odometry's twist and its battery's voltage x current).

With ``--yards`` the drives are the terrain experiment's mixed-terrain yards instead
(:mod:`powerfit.sim.yards`, seeds 40-79; its report drives 0-19): each run's log then carries the
terrain under the robot's pose estimate, and ``--recipe powerfit_run_terrain`` makes them a table
with a 0/1 column per terrain, the training rows of the Husky's terrain model. The yard drives
cycle their top speed through 1.0, 0.8, 0.6 and 0.4 m/s, so that the rows tell the speed's cost on
each ground apart from the ground's own, and every other drive starts facing away from its goal,
so that it turns in place on the lane before it sets off (a navigator's drives seldom turn in
place otherwise, and a model that never saw it underprices it).

Run: ``python models/husky_drives.py OUT [--first 40] [--pairs 40] [--yards]`` (about 4 minutes on 2 cores).
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

FIRST_PAIR, PAIRS = 40, 40


def drive(route: str, folder: str) -> str:
    """Drive one pair (shortest path, no power term) and write its run folder."""
    from powerfit.core.maps import save_map
    from powerfit.core.robot import load_platform
    from powerfit.experiment import energy as E
    from powerfit.mission import NavRequest, navigate, write_run
    from powerfit.model.modelfile import bundled_model

    robot = load_platform("husky_a200")
    m, start, goal = E.pair_map(route, robot)
    with tempfile.TemporaryDirectory() as tmp:
        world = Path(tmp) / f"{route}.yaml"
        save_map(m, world)
        out = navigate(NavRequest(world=str(world), start=start, goal=goal, platform=robot,
                                  model=str(bundled_model(robot.name)), power_term=False, mode="energy",
                                  params=E.nav_params(robot), objective="shortest", time_limit_s=300, seed=0))
        write_run(out, Path(folder))
    return f"{folder}: {out.summary['status']} in {out.summary['time_s']:.1f} s"


#: the top speeds the yard drives cycle through (m/s): a navigator's cruise alone would leave a fit
#: no way to tell what the speed costs on each ground
YARD_SPEEDS = (1.0, 0.8, 0.6, 0.4)


def drive_yard(seed: int, folder: str) -> str:
    """Drive yard ``seed`` (shortest path, no power term, at one of :data:`YARD_SPEEDS`) and write
    its run folder."""
    from dataclasses import replace

    from powerfit.core.robot import load_platform
    from powerfit.experiment import energy as E
    from powerfit.mission import NavRequest, navigate, write_run
    from powerfit.model.modelfile import bundled_model
    from powerfit.sim.yards import write_yard, yard

    robot = load_platform("husky_a200")
    with tempfile.TemporaryDirectory() as tmp:
        world = write_yard(seed, Path(tmp))
        params = E.nav_params(robot)
        params = replace(params, controller=replace(params.controller, v_max_mps=YARD_SPEEDS[seed % len(YARD_SPEEDS)]))
        x, y, heading = yard(seed)["start"]
        if seed % 2:                       # half the drives start facing away: a turn in place on the lane
            heading += math.pi
        out = navigate(NavRequest(world=str(world), start=(x, y, heading), platform=robot,
                                  model=str(bundled_model(robot.name)), power_term=False, params=params,
                                  time_limit_s=300, seed=0))
        write_run(out, Path(folder))
    return f"{folder}: {out.summary['status']} in {out.summary['time_s']:.1f} s"


def main() -> int:
    import argparse

    from dask.distributed import Client, LocalCluster

    from powerfit.experiment import energy as E

    ap = argparse.ArgumentParser(description="Drive the energy experiment's pairs once each, shortest path "
                                             "without power, into run folders.")
    ap.add_argument("out", type=Path, help="a new folder for the run folders")
    ap.add_argument("--first", type=int, default=FIRST_PAIR, help="the first pair (default %(default)s)")
    ap.add_argument("--pairs", type=int, default=PAIRS, help="how many pairs (default %(default)s)")
    ap.add_argument("--yards", action="store_true", help="drive the mixed-terrain yards (seeds) instead")
    a = ap.parse_args()
    if a.first < 0 or a.pairs < 1:
        ap.error(f"--first {a.first} --pairs {a.pairs}: give a first pair >= 0 and at least one pair")
    if a.out.exists():
        ap.error(f"{a.out}: exists; give a new folder")
    a.out.mkdir(parents=True)
    routes = [p.route for p in E.pairs(a.first + a.pairs)[a.first:]]
    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        if a.yards:
            futures = [client.submit(drive_yard, a.first + k, str(a.out / f"yard_{a.first + k:02d}"), pure=False)
                       for k in range(a.pairs)]
        else:
            futures = [client.submit(drive, r, str(a.out / f"{a.first + k:02d}_{r}"), pure=False)
                       for k, r in enumerate(routes)]
        for f in futures:
            print(f.result(), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
