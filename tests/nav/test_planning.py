"""Reference paths: exact grid motion checks, near the grid optimum, clear refusals."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from powerfit.core.errors import PlanningError
from powerfit.core.maps import OccupancyMap
from powerfit.nav.planning import Grid, grid_optimum_m, inflate, path_length, plan_path, segment_free
from powerfit.sim import known_map, render_map, thesis_world


@pytest.fixture(scope="module")
def grid() -> tuple[Grid, np.ndarray]:
    rng = np.random.default_rng(3)
    occ = rng.random((40, 40)) < 0.15
    m = OccupancyMap(occ.astype(float), 0.05, (0.0, 0.0))
    return Grid(occ, m), occ


@settings(max_examples=300, deadline=None)
@given(st.tuples(*[st.floats(0.01, 1.99)] * 4))
def test_segment_check_is_exact(grid, pts) -> None:
    """Against an independent oracle: clip the segment to every occupied cell (Liang–Barsky).
    Dense sampling is not one — a segment that clips a cell's corner for a few micrometres
    passes between samples."""
    g, occ = grid
    a, b = (np.array(pts[:2]) - g.origin) / g.res, (np.array(pts[2:]) - g.origin) / g.res   # in cells, as g.cell
    d = b - a
    rows, cols = np.nonzero(occ)
    lo = np.column_stack([cols, rows]).astype(float)                   # (n, 2) cell corners (x, y)
    hi = lo + 1.0
    t0, t1 = np.zeros(len(lo)), np.ones(len(lo))
    for k in range(2):
        if abs(d[k]) < 1e-15:
            outside = (a[k] < lo[:, k]) | (a[k] >= hi[:, k])
            t1[outside] = -1.0
            continue
        ta, tb = (lo[:, k] - a[k]) / d[k], (hi[:, k] - a[k]) / d[k]
        t0, t1 = np.maximum(t0, np.minimum(ta, tb)), np.minimum(t1, np.maximum(ta, tb))
    clip = t1 - t0                                                     # the length (in t) inside each cell
    assume(not np.any(np.abs(clip) <= 1e-9))      # grazing a cell's corner or edge: either answer is right
    hit = bool(np.any(clip > 0))
    assert segment_free(g, np.array(pts[:2]), np.array(pts[2:])) == (not hit)


@pytest.mark.parametrize("config", [1, 3, 4])
def test_path_is_free_and_near_the_grid_optimum(config: int) -> None:
    w = thesis_world(config)
    m = render_map(w.without(hidden=True), 0.05)
    r = plan_path(m, (0.0, 0.0), w.goals[0], time_s=0.5, seed=2)
    occ = inflate(m, 0.055)
    g = Grid(occ, m)
    assert all(segment_free(g, p, q) for p, q in zip(r.path[:-1], r.path[1:], strict=False))
    assert np.allclose(r.path[0], (0, 0)) and np.allclose(r.path[-1], w.goals[0])
    steps = np.linalg.norm(np.diff(r.path, axis=0), axis=1)
    assert steps.max() <= 0.02 + 1e-9 and steps.min() > 0 and np.median(steps) > 0.018
    assert r.length_m <= 1.05 * grid_optimum_m(m, occ, (0, 0), w.goals[0])
    assert path_length(r.path) == pytest.approx(r.length_m, rel=1e-6)


def test_refusals() -> None:
    w = thesis_world(1)
    m = render_map(w)
    with pytest.raises(PlanningError, match=r"start .* in an obstacle"):
        plan_path(m, (0.75, 0.75), (1.8, 1.8), time_s=0.1)
    with pytest.raises(PlanningError, match=r"goal .* outside the map"):
        plan_path(m, (0.0, 0.0), (9.0, 9.0), time_s=0.1)
    boxed = m.prob.copy()
    r0, c0 = int((1.8 - m.origin[1]) / 0.05), int((1.8 - m.origin[0]) / 0.05)
    boxed[r0 - 4:r0 + 5, c0 - 4] = boxed[r0 - 4:r0 + 5, c0 + 4] = 1.0
    boxed[r0 - 4, c0 - 4:c0 + 5] = boxed[r0 + 4, c0 - 4:c0 + 5] = 1.0
    with pytest.raises(PlanningError, match="no path"):
        plan_path(OccupancyMap(boxed, 0.05, m.origin), (0.0, 0.0), (1.8, 1.8), time_s=0.2)


def test_plan_cli(tmp_path: Path) -> None:
    r = subprocess.run([sys.executable, "-m", "powerfit", "plan", "thesis_config2", "--start", "0,0,0.5", "--goal", "1.8,1.8",
                        "-o", "p.csv", "--planner", "informed", "--budget", "0.3"], cwd=tmp_path, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    xy = np.loadtxt(tmp_path / "p.csv", delimiter=",", skiprows=1)
    assert xy.shape[1] == 2 and np.allclose(xy[0], (0, 0)) and np.allclose(xy[-1], (1.8, 1.8))
    assert (tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG"
    assert "leaked" not in r.stderr
    r = subprocess.run([sys.executable, "-m", "powerfit", "plan", "thesis_config2", "--start", "0,0", "--goal", "0.6,0.6",
                        "-o", "q.csv"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "goal (0.600, 0.600) is in an obstacle" in r.stderr and not (tmp_path / "q.csv").exists()


def test_an_iteration_budget_gives_the_same_path_in_every_process(tmp_path: Path) -> None:
    for name in ("a.csv", "b.csv"):
        r = subprocess.run([sys.executable, "-m", "powerfit", "plan", "thesis_config1", "--start", "0,0", "--goal", "1.8,1.8",
                            "--iterations", "800", "--inflate", "0.16", "-o", name], cwd=tmp_path, capture_output=True,
                           text=True)
        assert r.returncode == 0, r.stderr
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()


def test_a_seed_gives_the_same_path_whatever_was_planned_before_in_the_process() -> None:
    w = thesis_world(1)
    m = known_map(w)

    def rrt(seed: int) -> np.ndarray:
        return plan_path(m, (0.0, 0.0), (1.8, 1.8), planner="rrtstar", iterations=400, inflation_m=0.16, seed=seed).path

    first = rrt(0)
    other = rrt(3)                           # another seed's draws in between
    again = rrt(0)
    assert first.shape == again.shape and np.array_equal(first, again)
    assert first.shape != other.shape or not np.allclose(first, other)


def test_grid_search_is_exact_fast_and_no_longer_than_the_8_connected_optimum() -> None:
    """A maze with 0.7 m corridors, where RRT* ran out of iterations: the grid search finds the
    path, pulled taut it is never longer than the grid optimum, and it stays free."""
    from powerfit.sim.mapgen import generate

    g = generate("maze", 0)
    m = g.occupancy()
    occ = inflate(m, 0.16)
    r = plan_path(m, g.start[:2], g.goal, planner="grid", inflation_m=0.16)
    assert r.planner == "grid"
    free = Grid(occ, m)
    assert all(segment_free(free, p, q) for p, q in zip(r.path[:-1], r.path[1:], strict=False))
    assert r.length_m <= grid_optimum_m(m, occ, g.start[:2], g.goal) + 1e-9
    rrt = plan_path(m, g.start[:2], g.goal, planner="rrtstar", inflation_m=0.16, iterations=50)
    assert rrt.planner.startswith("grid (no rrtstar path in 50 iterations")          # says it fell back
    assert rrt.length_m == pytest.approx(r.length_m)


def test_grid_search_says_when_the_free_space_does_not_connect() -> None:
    occ = np.zeros((40, 60), bool)
    occ[:, 30] = True                                    # a wall across the map
    m = OccupancyMap(occ.astype(float), 0.05, (0.0, 0.0))
    with pytest.raises(PlanningError, match="does not connect them"):
        plan_path(m, (0.5, 1.0), (2.5, 1.0), planner="grid", inflation_m=0.1)


def test_grid_search_never_squeezes_between_two_cells_that_touch_at_a_corner() -> None:
    occ = np.zeros((20, 20), bool)
    for k in range(20):
        occ[k, 19 - k] = True                          # a wall of single cells meeting only at their corners
    m = OccupancyMap(occ.astype(float), 0.05, (0.0, 0.0))
    with pytest.raises(PlanningError, match="does not connect them"):
        plan_path(m, (0.1, 0.1), (0.9, 0.9), planner="grid", inflation_m=0.0)
