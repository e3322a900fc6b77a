"""``powerfit map build BAG``: a drive through the open room maps the room it drove in."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

from powerfit.core.maps import load_map
from powerfit.sim import bundled_world, render_map, simulate_teleop, write_log


def test_map_from_a_simulated_drive(tmp_path: Path) -> None:
    run = simulate_teleop(minutes=2, seed=4)
    write_log(run, tmp_path / "drive.bag", "bag", topics=("/odom", "/scan"))
    r = subprocess.run([sys.executable, "-m", "powerfit", "map", "build", "drive.bag", "-o", "room.yaml"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    _is_the_room(load_map(tmp_path / "room.yaml"))


def test_scan_matching_keeps_the_walls_where_drifting_odometry_smears_them(tmp_path: Path) -> None:
    """Four minutes of teleop drift the odometry by decimetres: placed by odometry alone the room's
    walls smear (benchmarks/mapping.py: occupied-cell IoU 0.55); each scan matched to the map so far
    keeps them where they are (IoU 1.00)."""
    from powerfit.ingest.mapping import build_map, occupied_iou
    from powerfit.nav.localize import ScanLocalizer

    write_log(simulate_teleop(minutes=4, seed=1), tmp_path / "drive.bag", "bag", topics=("/odom", "/scan"))
    truth = render_map(bundled_world("open_room"), 0.05)
    drifted = occupied_iou(build_map([tmp_path / "drive.bag"]), truth)[0]
    matched = build_map([tmp_path / "drive.bag"], matcher=ScanLocalizer)
    assert drifted < 0.7 and occupied_iou(matched, truth)[0] > 0.95


def _is_the_room(built) -> None:
    """The built map agrees with the room: its walls within a cell of the true ones and the true
    ones found, over what the drive saw (most of the room)."""
    from powerfit.ingest.mapping import occupied_iou

    truth = render_map(bundled_world("open_room"), 0.05)
    iou, found, _ = occupied_iou(built, truth)
    assert iou > 0.9 and found > 0.9, (iou, found)
    assert np.isfinite(built.prob).mean() > 0.3 and built.prob[np.isfinite(built.prob)].min() < 0.2   # free space seen


def test_map_build_needs_scans(tmp_path: Path) -> None:
    run = simulate_teleop(minutes=0.2, seed=4)
    write_log(run, tmp_path / "noscan.bag", "bag", topics=("/odom",))
    r = subprocess.run([sys.executable, "-m", "powerfit", "map", "build", "noscan.bag", "-o", "m.yaml"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "LaserScan" in r.stderr and "/odom" in r.stderr and not (tmp_path / "m.yaml").exists()
