"""Navigation over ROS 2 (DDS) against the same drive in-process, judged by the simulator's truth.

Cases: the five thesis configurations (thesis profile, power mode) and the first BARN worlds of
``../shared/barn`` (fast profile). Each case is driven twice on the simulated TurtleBot3:

* the baseline, in-process: :func:`powerfit.mission.navigate` with the embedded simulator;
* over ROS 2: ``powerfit simulate robot --ros2 --speed S`` and ``powerfit nav --robot ros2``,
  two processes on a DDS domain of their own, the true pose from the node's truth file.

Per case it prints success and the true goal error of both and their difference (target: the
same success, errors within 0.05 m), and whether the ROS 2 drive kept up with the node's clock
(``sensor_holds``: periods held for stale sensors; the sim node runs ``S`` times real time,
so keeping up at S >= 1 is keeping up with real time). An observer node on the same domain
times each ``/cmd_vel`` from the ``/scan`` before it (what the command could have seen at the
earliest), printed as median and p95 against the control period: the loop runs at its period,
not on scans, so the figure spans solve time up to one period when transport adds nothing.

Run: ``python benchmarks/ros2_nav.py [--barn 5] [--speed 2]`` (needs the ros2 extra).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"


def cases(barn: int) -> list[dict[str, Any]]:
    from powerfit.sim import thesis_world

    out = []
    for c in range(1, 6):
        w = thesis_world(c)
        out.append({"name": f"thesis_config{c}", "world": f"thesis_config{c}", "profile": "thesis",
                    "start": tuple(float(v) for v in w.start), "goal": tuple(float(v) for v in w.goals[0])})
    table = SHARED / "barn" / "cases.csv"
    if barn and table.exists():
        with table.open() as f:
            for r in list(csv.DictReader(f))[:barn]:
                out.append({"name": r["world"], "world": str(table.parent / r["yaml"]), "profile": "fast",
                            "start": (float(r["start_x"]), float(r["start_y"]), float(r["start_theta"])),
                            "goal": (float(r["goal_x"]), float(r["goal_y"]))})
    elif barn:
        print(f"skipping BARN: {table} is absent")
    return out


def in_process(case: dict[str, Any]) -> dict[str, Any]:
    from powerfit.mission import NavRequest, navigate

    t = time.perf_counter()
    s = navigate(NavRequest(world=case["world"], start=case["start"], goal=case["goal"], profile=case["profile"])).summary
    return {"success": bool(s["success"]), "error_m": float(s["true_goal_error_m"]), "time_s": float(s["time_s"]),
            "wall_s": time.perf_counter() - t}


class Observer:
    """Arrival times of /scan and /cmd_vel on the domain (wall clock)."""

    def __init__(self) -> None:
        from geometry_msgs.msg import Twist
        from rclpy.qos import qos_profile_sensor_data
        from sensor_msgs.msg import LaserScan

        from powerfit.ros.ros2 import Ros2Node

        self.ros = Ros2Node.start("powerfit_bench_observer")
        self.scans: list[float] = []
        self.cmds: list[float] = []
        self.lock = threading.Lock()
        self.ros.node.create_subscription(LaserScan, "/scan", lambda _m: self._at(self.scans), qos_profile_sensor_data)
        self.ros.node.create_subscription(Twist, "/cmd_vel", lambda _m: self._at(self.cmds), 50)

    def _at(self, into: list[float]) -> None:
        with self.lock:
            into.append(time.monotonic())

    def latencies(self) -> np.ndarray:
        with self.lock:
            scans, cmds = np.array(self.scans), np.array(self.cmds)
        if not scans.size or not cmds.size:
            return np.zeros(0)
        i = np.searchsorted(scans, cmds, side="right") - 1
        ok = i >= 0
        return cmds[ok] - scans[i[ok]]

    def close(self) -> None:
        self.ros.close()


def over_ros2(case: dict[str, Any], speed: float, domain: int, folder: Path) -> dict[str, Any]:
    os.environ["ROS_DOMAIN_ID"] = str(domain)          # the observer's domain (read when its context starts)
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    start = ",".join(f"{v:g}" for v in case["start"])
    goal = ",".join(f"{v:g}" for v in case["goal"])
    py = [sys.executable, "-m", "powerfit"]
    with open(folder / "node.log", "w") as log:
        node = subprocess.Popen([*py, "simulate", "robot", "--ros2", "--world", case["world"], "--start", start,
                                 "--speed", f"{speed:g}", "--truth", "truth.parquet"], cwd=folder, env=env,
                                stdout=log, stderr=log)
    observer = Observer()
    try:
        time.sleep(2.0)
        t = time.perf_counter()
        nav = subprocess.run([*py, "nav", "--robot", "ros2", "--world", case["world"], "--start", start, "--goal", goal,
                              "--profile", case["profile"], "-o", "run"], cwd=folder, env=env, capture_output=True,
                             text=True, timeout=900)
        wall = time.perf_counter() - t
        lat = observer.latencies()
    finally:
        observer.close()
        node.send_signal(signal.SIGINT)
        node.wait(60)
    truth = json.loads((folder / "truth.json").read_text())
    s = json.loads((folder / "run" / "summary.json").read_text()) if (folder / "run" / "summary.json").exists() else {}
    error = float(np.hypot(truth["pose"][0] - case["goal"][0], truth["pose"][1] - case["goal"][1]))
    return {"success": nav.returncode == 0 and error <= 0.10 and truth["collisions"] == 0, "error_m": error,
            "time_s": float(s.get("time_s", float("nan"))), "wall_s": wall, "holds": int(s.get("sensor_holds", -1)),
            "period_s": float(s.get("control_period_s", float("nan"))), "latency_s": lat,
            "status": s.get("status", nav.stderr.strip().splitlines()[-1:] or "?")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--barn", type=int, default=5, help="BARN worlds (the first N of cases.csv)")
    ap.add_argument("--speed", type=float, default=2.0, help="the sim node's speed over real time")
    args = ap.parse_args()
    from powerfit.ros.ros2 import ros2_available

    if not ros2_available():
        sys.exit("ROS 2 (rclpy) is not installed: pip install '.[ros2]'")
    rows, lats, periods = [], [], set()
    print(f"{'case':16s} {'in-process':>18s} {'over ROS 2':>18s} {'|Δ error|':>9s}  holds  wall (ROS 2 / in-process)")
    for k, case in enumerate(cases(args.barn)):
        base = in_process(case)
        with tempfile.TemporaryDirectory(prefix="pf_ros2_") as d:
            r2 = over_ros2(case, args.speed, 60 + k % 40, Path(d))
        lats.append(r2["latency_s"])
        periods.add(r2["period_s"])
        diff = abs(r2["error_m"] - base["error_m"])
        rows.append((case["name"], base, r2, diff))
        print(f"{case['name']:16s} {('ok' if base['success'] else 'FAIL'):>4s} {base['error_m']:.3f} m {base['time_s']:5.1f} s"
              f" {('ok' if r2['success'] else 'FAIL'):>4s} {r2['error_m']:.3f} m {r2['time_s']:5.1f} s {diff:9.3f}"
              f"  {r2['holds']:5d}  {r2['wall_s']:.0f} s / {base['wall_s']:.0f} s", flush=True)
    same = sum(b["success"] == r["success"] for _, b, r, _ in rows)
    close = sum(d <= 0.05 for *_, d in rows)
    lat = np.concatenate([x for x in lats if x.size]) if any(x.size for x in lats) else np.zeros(0)
    print(f"same success on {same}/{len(rows)} (ROS 2 {sum(r['success'] for _, _, r, _ in rows)}, in-process "
          f"{sum(b['success'] for _, b, _, _ in rows)}); true goal error within 0.05 m of in-process on {close}/{len(rows)}; "
          f"sim node at {args.speed:g}x real time, sensor holds {sum(max(r['holds'], 0) for _, _, r, _ in rows)}")
    if lat.size:
        print(f"scan -> /cmd_vel over DDS: median {np.median(lat) * 1e3:.1f} ms, p95 {np.percentile(lat, 95) * 1e3:.1f} ms "
              f"over {lat.size} commands; control period {', '.join(f'{p * 1e3:.0f} ms' for p in sorted(periods))} "
              f"(wall: the node runs {args.speed:g}x, so a period is {min(periods) / args.speed * 1e3:.0f} ms of wall)")


if __name__ == "__main__":
    main()
