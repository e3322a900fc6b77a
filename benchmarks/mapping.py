"""``powerfit map build`` from a recorded drive against the world it drove in.

Simulated teleop sessions through the open room (its odometry drifts as the TurtleBot3's does:
slip, encoder and IMU noise), recorded as a bag of /odom and /scan, mapped twice in the same
process: with odometry alone (each scan placed at the odometry pose, the baseline) and with each
scan matched to the map built so far (the localizer's likelihood-field matcher). Printed per
session and as medians: the IoU of the occupied cells against the world's true map (over the
cells the drive saw, each built wall cell counted where it lies within one cell of a true wall
cell, and the reverse; and cell by cell), the share of true wall cells mapped, and the time each
took. Measured (4 min sessions, 3 seeds): IoU 0.548 with odometry alone, 1.000 scan matched
(cell by cell 0.353 -> 0.525: the room's 5 cm walls render two cells thick, and a matched scan's
returns mark the inner one only); 1.8 s -> 3.8 s.

Run: ``python benchmarks/mapping.py [--minutes 4] [--sessions 3]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from powerfit.ingest.mapping import build_map, occupied_iou
from powerfit.nav.localize import ScanLocalizer
from powerfit.sim import bundled_world, render_map, simulate_teleop, write_log


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=4.0)
    ap.add_argument("--sessions", type=int, default=3)
    args = ap.parse_args()
    truth = render_map(bundled_world("open_room"), 0.05)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.sessions):
            bag = Path(tmp) / f"drive_{seed}.bag"
            write_log(simulate_teleop(minutes=args.minutes, seed=seed), bag, "bag", topics=("/odom", "/scan"))
            got = {}
            for name, match in (("odometry alone", False), ("scan matched", True)):
                t = time.perf_counter()
                m = build_map([bag], matcher=ScanLocalizer if match else None)
                got[name] = (*occupied_iou(m, truth), time.perf_counter() - t)
            rows.append(got)
            print(f"session {seed} ({args.minutes:g} min): " + "; ".join(
                f"{k}: IoU {v[0]:.3f} (cell by cell {v[2]:.3f}), walls found {v[1] * 100:.0f} %, {v[3]:.1f} s"
                for k, v in got.items()))
    for name in rows[0]:
        print(f"median IoU, {name}: {np.median([r[name][0] for r in rows]):.3f} (cell by cell "
              f"{np.median([r[name][2] for r in rows]):.3f}), {np.median([r[name][3] for r in rows]):.1f} s")
    before, after = (np.median([r[k][0] for r in rows]) for k in ("odometry alone", "scan matched"))
    print(f"scan matching / odometry alone: IoU {after:.3f} / {before:.3f} = {after / before:.2f}x "
          f"(target >= 0.8 after)")


if __name__ == "__main__":
    main()
