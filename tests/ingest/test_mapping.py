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
    built, truth = load_map(tmp_path / "room.yaml"), render_map(bundled_world("open_room"), 0.05)
    rows, cols = truth.shape
    X, Y = np.meshgrid(truth.origin[0] + (np.arange(cols) + 0.5) * 0.05, truth.origin[1] + (np.arange(rows) + 0.5) * 0.05)
    c, rr = ((X - built.origin[0]) / 0.05).astype(int), ((Y - built.origin[1]) / 0.05).astype(int)
    inside = (rr >= 0) & (rr < built.shape[0]) & (c >= 0) & (c < built.shape[1])
    p = np.full(truth.shape, np.nan)
    p[inside] = built.prob[rr[inside], c[inside]]
    seen = np.isfinite(p)
    assert seen.mean() > 0.8                                    # the drive saw most of the room
    assert np.mean(p[truth.occupied & seen] > 0.65) > 0.8      # walls are mapped as walls
    assert np.mean(p[~truth.occupied & seen] < 0.65) > 0.97    # and free space as free


def test_map_build_needs_scans(tmp_path: Path) -> None:
    run = simulate_teleop(minutes=0.2, seed=4)
    write_log(run, tmp_path / "noscan.bag", "bag", topics=("/odom",))
    r = subprocess.run([sys.executable, "-m", "powerfit", "map", "build", "noscan.bag", "-o", "m.yaml"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "LaserScan" in r.stderr and "/odom" in r.stderr and not (tmp_path / "m.yaml").exists()
