"""Worlds: exact ray casting, clearance, the thesis arena's hidden obstacles, grid maps."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from powerfit.core.errors import ConfigError
from powerfit.core.maps import load_map, save_map
from powerfit.sim import GridWorld, bundled_world, default_platform, load_world, render_map, thesis_world
from powerfit.sim.sensors import lidar_scans
from powerfit.sim.world import world_from_dict

P = default_platform()


def test_ranges_match_geometry() -> None:
    w = world_from_dict({"obstacles": [
        {"type": "wall", "points": [[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]], "thickness": 0.02},
        {"type": "circle", "center": [0.5, 0.0], "radius": 0.1}]})
    ang = np.array([0.0, np.pi / 2, np.pi, np.pi / 4])
    r = w.raycast(np.array([0.0, 0.0]), ang, 3.5)
    assert r == pytest.approx([0.4, 0.99, 0.99, np.hypot(0.99, 0.99)], abs=1e-9)


def test_lidar_noise_is_within_spec() -> None:
    w = bundled_world("open_room")
    rng = np.random.default_rng(0)
    scans = lidar_scans(P, w, np.zeros((50, 3)), rng)
    exact = w.raycast(np.zeros(2), np.arange(360) * np.pi / 180, 3.5)
    err = scans - exact
    assert np.abs(err).max() < 0.015 * 2          # ±15 mm (3σ) with margin for 18 000 draws
    assert np.std(err) == pytest.approx(P.sensors.lidar_noise_std_m, rel=0.1)


def test_out_of_range_is_inf() -> None:
    w = world_from_dict({"obstacles": [{"type": "circle", "center": [5.0, 0.0], "radius": 0.5}]})
    assert np.isinf(w.raycast(np.zeros(2), np.array([0.0]), 3.5)[0])


def test_clearance_is_signed() -> None:
    w = world_from_dict({"obstacles": [{"type": "rect", "center": [0.0, 0.0], "size": [1.0, 1.0]}], "start": [2, 0, 0]})
    assert w.clearance(np.array([[1.0, 0.0], [0.0, 0.0]])) == pytest.approx([0.5, -0.5])


@pytest.mark.parametrize("config", [1, 2, 3, 4, 5])
def test_hidden_obstacle_invisible_from_start_visible_later(config: int) -> None:
    w = thesis_world(config)
    hidden = {i for i, o in enumerate(w.obstacles) if o.hidden}
    assert hidden, "every thesis configuration hides an obstacle"
    ang = np.arange(720) * np.pi / 360
    _, ids = w.raycast_ids(np.array(w.start[:2]), ang, 3.5)
    assert not hidden & set(ids.tolist())
    _, ids = w.raycast_ids(np.array(w.goals[0]), ang, 3.5)
    assert hidden & set(ids.tolist())


def test_map_render_and_grid_world(tmp_path) -> None:
    w = thesis_world(1)
    m = render_map(w)
    save_map(m, tmp_path / "m.yaml")
    back = load_map(tmp_path / "m.yaml")
    assert np.array_equal(back.occupied, m.occupied)
    grid = load_world(tmp_path / "m.yaml")
    assert isinstance(grid, GridWorld)
    ang = np.linspace(0, 2 * np.pi, 90, endpoint=False)
    exact = w.raycast(np.zeros(2), ang, 3.5)
    approx = grid.raycast(np.zeros(2), ang, 3.5)
    assert np.median(np.abs(exact - approx)) < 0.05          # within a cell
    with pytest.raises(FileExistsError):
        save_map(m, tmp_path / "m.yaml")


def test_realdata_map_loads(realdata) -> None:
    w = load_world(realdata / "turtlebot3_world_map.yaml")
    assert isinstance(w, GridWorld)
    assert w.occupied.shape == (384, 384)
    assert w.occupied.sum() > 500


@pytest.mark.parametrize(("raw", "needle"), [
    ({"obstacles": [{"type": "circel", "center": [0, 0], "radius": 1}]}, "did you mean 'circle'"),
    ({"obstacles": [{"type": "circle", "center": [0, 0], "radius": -1}]}, "radius"),
    ({"obstacles": [{"type": "rect", "center": [3, 3], "size": [1, 1]}], "start": [3, 3, 0]}, "inside an obstacle"),
    ({"obstacels": []}, "unknown keys"),
    ({"obstacles": [{"type": "rect", "center": [1, 1], "size": [0.3, 0.3], "yaw": "east"}]},
     "obstacles[0].yaw = 'east': expected a finite number"),
    ({"obstacles": [{"type": "circle", "center": [1, 1], "radius": 10**400}]},     # YAML's integers have no limit
     "obstacles[0].radius = 10000000000000000000… (401 characters): expected a finite number"),
    ({"obstacles": [{"type": "rect", "center": [1, 1], "size": [10**400, 0.3]}]}, "obstacles[0].size = [100000"),
    ({"obstacles": [{"type": "wall", "points": [[0, 0], [1, 0]], "thickness": None}]}, "thickness = None: expected"),
    ({"obstacles": 5}, "obstacles = 5: expected a list"),
    ({"goals": [[1, 1]], "obstacles": [{"type": [1], "center": [0, 0], "radius": 1}]}, "type = [1] is unknown"),
    ({"obstacles": [{"type": "polygon", "points": 5}]}, "points = 5: expected a list"),
    ({"goals": [[1e300, 0]]}, "goals[0] = [1e+300, 0]: expected 2 finite numbers within ±1e+06"),
    ({"goals": [["1", "1"]]}, "goals[0] = ['1', '1']: expected 2 finite numbers"),
    ({"start": [0, 0, True]}, "start = [0, 0, True]: expected 3 finite numbers"),
])
def test_bad_worlds(raw: dict, needle: str) -> None:
    with pytest.raises(ConfigError, match=re.escape(needle)) as err:
        world_from_dict(raw, "w.yaml")
    assert "\n" not in str(err.value) and len(str(err.value)) < 200


def test_a_map_whose_resolution_no_float_holds_is_refused(tmp_path: Path) -> None:
    (tmp_path / "m.pgm").write_bytes(b"P5 2 2 255\n" + bytes([255] * 4))
    (tmp_path / "m.yaml").write_text(f"image: m.pgm\nresolution: {10**400}\norigin: [0, 0, 0]\n")
    with pytest.raises(ConfigError, match=r"not a map_server map .*OverflowError"):
        load_world(tmp_path / "m.yaml")


def test_grid_clearance_is_measured_from_the_point() -> None:
    """One occupied 1 m cell at [2, 3) x [0, 1): from (0.9, 0.5) the face is 1.1 m away, from
    (0.1, 0.5) 1.9 m — both in the same 1 m cell, which a cell-centre distance would make equal."""
    occ = np.zeros((3, 5), bool)
    occ[0, 2] = True
    g = GridWorld("one", occ, 1.0, (0.0, 0.0))
    got = g.clearance(np.array([[0.9, 0.5], [0.1, 0.5], [1.5, 1.5], [2.5, 0.5], [9.0, 0.5]]))
    assert got[:3] == pytest.approx([1.1, 1.9, np.hypot(0.5, 0.5)])
    assert got[3] < 0 and got[4] == np.inf                                # inside the cell; off the map
    assert np.all(GridWorld("empty", np.zeros((2, 2), bool), 1.0, (0.0, 0.0)).clearance(np.array([[0.5, 0.5]])) == np.inf)
