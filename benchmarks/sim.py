"""Simulator speed: simulated seconds per wall-clock second, all sensors written.

Times ``simulate_teleop`` (physics at 200 Hz, the teleop operator at 10 Hz) plus writing the
ROS 1 bag with every topic (odom, joint_states, battery, raw current, tf at 30 Hz, imu at
200 Hz, scan at 5 Hz by exact ray casting, cmd_vel). Baseline in the same run: real time.
Also times lidar ray casting alone on the thesis arena (target ≥ 2,000 scans/s).

Target: one hour of teleop in ≤ 60 s.  Run: ``python benchmarks/sim.py [MINUTES]``.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def main() -> None:
    minutes = float(sys.argv[1]) if len(sys.argv) > 1 else 60.0
    from powerfit.sim import default_platform, simulate_teleop, thesis_world, write_log
    from powerfit.sim.sensors import lidar_scans
    from powerfit.sim.world import world_from_dict

    t0 = time.perf_counter()
    run = simulate_teleop(minutes=minutes, seed=5)
    t1 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        n = write_log(run, Path(tmp) / "h.bag", "bag")
    t2 = time.perf_counter()
    sim_s = run.sim.t_s
    total = t2 - t0
    print(f"teleop {sim_s:.0f} s simulated: physics {t1 - t0:.1f} s, logs ({n} msgs) {t2 - t1:.1f} s; "
          f"{sim_s / total:.0f}x real time")
    per_hour = total * 3600 / sim_s
    print(f"target: one hour in <= 60 s -> {per_hour:.1f} s per simulated hour -> {'met' if per_hour <= 60 else 'MISSED'}")

    p = default_platform()
    rng = np.random.default_rng(0)
    base = thesis_world(5)
    # ~50 segments: the arena plus a ring of small boxes
    extra = [{"type": "rect", "center": [float(1.1 + 0.9 * np.cos(a)), float(1.1 + 0.9 * np.sin(a))],
              "size": [0.08, 0.08]} for a in np.linspace(0, 2 * np.pi, 7, endpoint=False)]
    raw = {"obstacles": [{"type": "polygon", "points": o.vertices.tolist()} for o in base.obstacles if o.kind != "circle"]
           + [{"type": "circle", "center": list(o.center), "radius": o.radius} for o in base.obstacles if o.kind == "circle"]
           + extra, "start": [0.0, 0.0, 0.0]}
    world = world_from_dict(raw, "bench")
    poses = np.column_stack([rng.uniform(-0.3, 0.4, 4000), rng.uniform(-0.3, 0.4, 4000), rng.uniform(0, 6.28, 4000)])
    t = time.perf_counter()
    lidar_scans(p, world, poses, rng)
    dt = time.perf_counter() - t
    print(f"lidar: {world.n_segments} segments + {len(world._circles)} circles, {4000 / dt:.0f} scans/s "
          f"-> {'met' if 4000 / dt >= 2000 else 'MISSED'} (target >= 2000)")


if __name__ == "__main__":
    main()
