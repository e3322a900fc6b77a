"""Ingest throughput on a one-hour TurtleBot3-like log, against rosbags in the same run.

Writes one simulated hour (battery with current 30 Hz, odom 30 Hz, joint_states 30 Hz,
imu 200 Hz, cmd_vel 10 Hz: ≈1.1 M messages) in every format, then for each format times

* the baseline: rosbags' ``AnyReader`` iterating and ``deserialize``-ing the same messages
  (for CSV, the bag's baseline: rosbags does not read CSV);
* powerfit: ``ingest`` to the finished table (read, decode, resample, derive), in a child
  process whose peak RSS is reported.

Targets: the ROS 1 bag and MCAP (ROS 2's default storage) ≥ 3× their baselines (the columnar
readers, :mod:`powerfit.ingest._rosbag1` and :mod:`powerfit.ingest._mcap`), every other format
≥ 1.5×; peak memory ≤ 1 GB.  Run: ``python benchmarks/ingest.py [MINUTES] [FORMAT ...]``
(formats: bag mcap db3 csv; CSV is timed against the bag's baseline, so it needs bag).
"""

from __future__ import annotations

import multiprocessing as mp
import resource
import sys
import tempfile
import time
from pathlib import Path

TOPICS = ("/battery_state", "/odom", "/joint_states", "/imu", "/cmd_vel")


def baseline(path: Path, fmt: str) -> tuple[int, float]:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if fmt == "bag" else Stores.ROS2_HUMBLE)
    t = time.perf_counter()
    n = 0
    with AnyReader([path], default_typestore=store) as reader:
        conns = [c for c in reader.connections if c.topic in TOPICS]
        for conn, _, raw in reader.messages(connections=conns):
            reader.deserialize(raw, conn.msgtype)
            n += 1
    return n, time.perf_counter() - t


def _ours(path: str, q: mp.Queue) -> None:
    from powerfit.ingest import ingest

    t = time.perf_counter()
    table = ingest([path])
    dt = time.perf_counter() - t
    q.put((dt, len(table.frame), resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024))


def ours(path: Path) -> tuple[float, int, float]:
    ctx = mp.get_context("fork")
    q: mp.Queue = ctx.Queue()
    p = ctx.Process(target=_ours, args=(str(path), q))
    p.start()
    out = q.get()
    p.join()
    return out


def main() -> None:
    minutes = float(sys.argv[1]) if len(sys.argv) > 1 else 60.0
    formats = sys.argv[2:] or ["bag", "mcap", "db3", "csv"]
    from powerfit.sim import simulate_teleop, write_log

    print(f"simulating {minutes:g} min of teleop ...", flush=True)
    run = simulate_teleop(minutes=minutes, seed=5)
    rows = []
    base_bag = None
    with tempfile.TemporaryDirectory() as tmp:
        for fmt in formats:
            path = Path(tmp) / (f"h.{fmt}" if fmt == "bag" else f"h_{fmt}")
            n = write_log(run, path, fmt, topics=TOPICS)
            if fmt == "csv":
                nb, tb = base_bag  # type: ignore[misc]
            else:
                nb, tb = baseline(path, fmt)
                if fmt == "bag":
                    base_bag = (nb, tb)
            dt, table_rows, peak = ours(path)
            rows.append((fmt, n, nb / tb, n / dt, tb / dt * (n / nb), peak, table_rows))
            print(f"{fmt:5s} {n:>9d} msgs  rosbags AnyReader+deserialize {nb / tb:>9.0f} msg/s   "
                  f"powerfit ingest {n / dt:>9.0f} msg/s   ratio {rows[-1][4]:4.2f}x   "
                  f"peak {peak:6.0f} MB   ({table_rows} rows)", flush=True)
    ratio = {r[0]: r[4] for r in rows}
    fast = {f: ratio[f] for f in ("bag", "mcap") if f in ratio}
    rest = [v for f, v in ratio.items() if f not in fast]
    peak = max(r[5] for r in rows)
    ok = all(v >= 3.0 for v in fast.values()) and all(v >= 1.5 for v in rest) and peak <= 1024
    print("target bag and mcap >= 3x, others >= 1.5x, peak <= 1024 MB: "
          + ", ".join(f"{f} {v:.2f}x" for f, v in ratio.items()) + f", peak {peak:.0f} MB -> {'met' if ok else 'MISSED'}")


if __name__ == "__main__":
    main()
