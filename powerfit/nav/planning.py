"""Reference paths: OMPL's RRT* (or Informed RRT*, BIT*) on an inflated occupancy grid.

OMPL's default motion check samples at a coarse resolution, which lets paths cut the
corners of inflated cells; powerfit checks every motion exactly on the grid instead: the
segment's crossings of grid lines split it into pieces that each lie in one cell, and every
such cell must be free. Solutions are shortcut greedily (with the same exact check) and
resampled to even spacing (0.02 m by default) for the controller's local goal.
"""

from __future__ import annotations

import gc
import itertools
import time
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from powerfit.core.errors import ConfigError, PlanningError
from powerfit.core.maps import OccupancyMap
from powerfit.core.robot import RobotDescription

__all__ = [
    "CHECK_INFLATION_M",
    "REFERENCE_INFLATION_M",
    "PlanResult",
    "Planner",
    "inflate",
    "path_length",
    "plan_path",
    "reference_inflation_m",
    "reference_path",
    "resample_path",
    "segment_free",
]

#: Thesis section 4.3.1: obstacles inflated 0.055 m for the reference path, 0.01 m for later checks.
REFERENCE_INFLATION_M = 0.055
#: RRT* iterations of a reproducible reference path (about 0.4 s here): a time budget gives a
#: different path on a busier machine, an iteration budget the same one.
REFERENCE_ITERATIONS = 2000
CHECK_INFLATION_M = 0.01


_SEEDED: int | None = None


class Planner(StrEnum):
    rrtstar = "rrtstar"
    informed = "informed"
    bitstar = "bitstar"


@dataclass(frozen=True)
class PlanResult:
    path: np.ndarray                 # (n, 2) metres, evenly spaced
    raw_path: np.ndarray             # OMPL's solution before shortcutting
    length_m: float
    planner: str
    solve_s: float


def inflate(m: OccupancyMap, radius_m: float, *, unknown_is_occupied: bool = True) -> np.ndarray:
    """Occupied cells grown by ``radius_m``: every cell whose centre lies within the radius of an
    occupied cell's centre (thesis fig. 4.14). Returns a boolean grid (row 0 at the bottom)."""
    from scipy.ndimage import distance_transform_edt

    occ = m.occupied | (np.isnan(m.prob) if unknown_is_occupied else False)
    if radius_m <= 0:
        return occ.copy()
    dist = distance_transform_edt(~occ) * m.resolution_m
    return dist <= radius_m + 1e-9


class _Grid:
    def __init__(self, occ: np.ndarray, m: OccupancyMap) -> None:
        self.occ, self.res, self.origin = occ, m.resolution_m, np.asarray(m.origin, float)
        self.rows, self.cols = occ.shape

    def cell(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = (np.asarray(p, float) - self.origin) / self.res
        return np.floor(q[..., 1]).astype(int), np.floor(q[..., 0]).astype(int)

    def free(self, p: np.ndarray) -> np.ndarray:
        r, c = self.cell(p)
        inside = (r >= 0) & (r < self.rows) & (c >= 0) & (c < self.cols)
        out = np.zeros(np.shape(r), bool)
        out[inside] = ~self.occ[r[inside], c[inside]]
        return out


def segment_free(grid: _Grid, a: np.ndarray, b: np.ndarray) -> bool:
    """Exact: every grid cell the segment a→b passes through is free."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    ts = [np.array([0.0, 1.0])]
    for k in range(2):
        if abs(d[k]) > 1e-15:
            lo, hi = sorted(((a[k] - grid.origin[k]) / grid.res, (b[k] - grid.origin[k]) / grid.res))
            lines = np.arange(np.ceil(lo), np.floor(hi) + 1)
            ts.append((grid.origin[k] + lines * grid.res - a[k]) / d[k])
    t = np.unique(np.clip(np.concatenate(ts), 0.0, 1.0))
    mid = (t[:-1] + t[1:]) / 2 if t.size > 1 else t
    pts = a + mid[:, None] * d
    return bool(np.all(grid.free(np.vstack([pts, a, b]))))


def path_length(p: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))) if len(p) > 1 else 0.0


def resample_path(p: np.ndarray, spacing_m: float = 0.02) -> np.ndarray:
    """Points at most ``spacing_m`` apart, evenly spaced along each segment; vertices are kept,
    so the resampled path never cuts a corner the checked path did not."""
    out = [p[:1]]
    for a, b in itertools.pairwise(p):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / spacing_m - 1e-9)))
        t = np.arange(1, n + 1) / n
        out.append(a + t[:, None] * (b - a))
    return np.vstack(out)


def _shortcut(grid: _Grid, p: np.ndarray) -> np.ndarray:
    """Greedy: from each kept vertex jump to the farthest vertex in exact line of sight."""
    out, i = [p[0]], 0
    while i < len(p) - 1:
        j = len(p) - 1
        while j > i + 1 and not segment_free(grid, p[i], p[j]):
            j -= 1
        out.append(p[j])
        i = j
    return np.asarray(out)


def plan_path(m: OccupancyMap, start: tuple[float, float], goal: tuple[float, float], *,
              planner: Planner | str = Planner.rrtstar, time_s: float = 0.5, seed: int = 0,
              inflation_m: float = REFERENCE_INFLATION_M, spacing_m: float = 0.02,
              free_start_m: float = 0.0, iterations: int | None = None) -> PlanResult:
    """Plan a collision-free reference path from ``start`` to ``goal`` (metres).

    The planner runs for ``time_s`` seconds, or — reproducibly, whatever the machine's load —
    for ``iterations`` iterations when given (then ``time_s`` is not used). OMPL's generator is
    seeded once per process, so the same calls in the same order give the same paths.

    ``free_start_m`` > 0 clears the *inflation* (never an occupied cell) within that radius of
    the start: a robot that stands inside a margin drawn around an obstacle it has just seen
    can still plan its way out.
    """
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    planner = Planner(planner)
    if not time_s > 0:
        raise ConfigError(f"--time {time_s}: the planning budget must be > 0 s")
    if iterations is not None and iterations < 1:
        raise ConfigError(f"--iterations {iterations}: must be >= 1")
    occ = inflate(m, inflation_m)
    if free_start_m > 0:
        rows, cols = np.indices(occ.shape)
        cx = m.origin[0] + (cols + 0.5) * m.resolution_m
        cy = m.origin[1] + (rows + 0.5) * m.resolution_m
        occ &= ~((np.hypot(cx - start[0], cy - start[1]) <= free_start_m) & ~inflate(m, 0.0))
    grid = _Grid(occ, m)
    for name, p in (("start", start), ("goal", goal)):
        if not grid.free(np.array(p))[()]:
            r, c = grid.cell(np.array(p))
            where = "outside the map" if not (0 <= r < grid.rows and 0 <= c < grid.cols) else \
                f"in an obstacle (inflated by {inflation_m} m)"
            raise PlanningError(f"{name} ({p[0]:.3f}, {p[1]:.3f}) is {where}; choose a free {name}")
    global _SEEDED
    ou.setLogLevel(ou.LOG_NONE)
    if _SEEDED is None:                       # OMPL's generator can be seeded once per process
        ou.RNG.setSeed(int(seed) + 1)
        _SEEDED = int(seed)
    ou.setLogLevel(ou.LOG_ERROR)
    x0, x1, y0, y1 = m.extent
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, x0)
    bounds.setHigh(0, x1)
    bounds.setLow(1, y0)
    bounds.setHigh(1, y1)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: bool(grid.free(np.array([s[0], s[1]]))[()]))

    class ExactMotion(ob.MotionValidator):
        def checkMotion(self, s1, s2, *rest):  # type: ignore[no-untyped-def]
            return segment_free(grid, np.array([s1[0], s1[1]]), np.array([s2[0], s2[1]]))

    mv = ExactMotion(si)
    si.setMotionValidator(mv)
    si.setup()
    a, b = space.allocState(), space.allocState()
    a[0], a[1], b[0], b[1] = float(start[0]), float(start[1]), float(goal[0]), float(goal[1])
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(a, b, 1e-6)
    pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    pl = {Planner.rrtstar: og.RRTstar, Planner.informed: og.InformedRRTstar, Planner.bitstar: og.BITstar}[planner](si)
    pl.setProblemDefinition(pdef)
    pl.setup()
    t0 = time.perf_counter()
    if iterations is None:
        status = pl.solve(float(time_s))
    else:
        asked = [0]

        def done() -> bool:               # OMPL asks once per planner iteration: stop after `iterations`
            asked[0] += 1
            return asked[0] > iterations

        status = pl.solve(ob.PlannerTerminationCondition(done))
    solve_s = time.perf_counter() - t0
    try:
        if not pdef.hasExactSolution():
            budget = f"{time_s} s" if iterations is None else f"{iterations} iterations"
            raise PlanningError(f"no path from ({start[0]}, {start[1]}) to ({goal[0]}, {goal[1]}) found by {planner.value} "
                                f"in {budget} ({status}); give more --time/--iterations, or check the map and inflation "
                                f"({inflation_m} m)")
        sol = pdef.getSolutionPath()
        raw = np.array([[sol.getState(i)[0], sol.getState(i)[1]] for i in range(sol.getStateCount())])
    finally:
        pl.clear()
        del pl, pdef, mv, si, space, a, b
        gc.collect()
    short = _shortcut(grid, raw)
    path = resample_path(short, spacing_m)
    return PlanResult(path, raw, path_length(short), planner.value, solve_s)


def reference_inflation_m(platform: RobotDescription) -> float:
    """How far a reference path keeps from obstacles: the robot's radius plus the thesis's 0.055 m."""
    return platform.geometry.robot_radius_m + REFERENCE_INFLATION_M


def reference_path(known: OccupancyMap, start: tuple[float, float], goal: tuple[float, float],
                   platform: RobotDescription, *, planner: Planner | str = Planner.rrtstar,
                   seed: int = 0) -> PlanResult:
    """The reference path every command drives: ``planner`` on the map the robot knows, inflated by
    :func:`reference_inflation_m`, with the iteration budget :data:`REFERENCE_ITERATIONS` (so the
    same call gives the same path under any load)."""
    return plan_path(known, start, goal, planner=planner, seed=seed, inflation_m=reference_inflation_m(platform),
                     iterations=REFERENCE_ITERATIONS)
