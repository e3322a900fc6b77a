"""Reference paths on an inflated occupancy grid: an exact grid search, or OMPL's RRT* (or
Informed RRT*, BIT*).

The grid search is scikit-image's minimum-cost-path search (``skimage.graph.MCP_Geometric``, a
Dijkstra over the 8-connected grid with √2 diagonals, in C) — the 8-connected optimum in tens of
milliseconds, and it says for certain when no path exists. Its staircase is then pulled taut
(each kept vertex joined to the farthest vertex it sees), so the path is never longer than the
grid optimum. RRT* stays for the thesis's chapter 4; when it finds no path in its budget the grid
search answers, and the result says so.

OMPL's default motion check samples at a coarse resolution, which lets paths cut the
corners of inflated cells; powerfit checks every motion exactly on the grid instead: the
segment's crossings of grid lines split it into pieces that each lie in one cell, and every
such cell must be free. Solutions are shortcut greedily (with the same exact check) and
resampled to even spacing (0.02 m by default) for the controller's local goal.
"""

from __future__ import annotations

import gc
import itertools
import threading
import time
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np

from powerfit.core.errors import ConfigError, PlanningError
from powerfit.core.maps import OccupancyMap
from powerfit.core.robot import RobotDescription

__all__ = [
    "CHECK_INFLATION_M",
    "REFERENCE_INFLATION_M",
    "Grid",
    "PlanResult",
    "Planner",
    "inflate",
    "path_length",
    "plan_path",
    "pull_taut",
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

#: one OMPL plan at a time in a process: its seed generator is shared, and a plan's sampler is made
#: inside ``solve``, so two threads planning at once (a multi-threaded Dask worker) could swap seeds
_OMPL_LOCK = threading.Lock()


class Planner(StrEnum):
    grid = "grid"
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
    return np.asarray(dist <= radius_m + 1e-9, bool)


class Grid:
    """An occupancy grid as the planner checks it: a point's cell, and whether points are free
    (outside the grid is not free)."""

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


def segment_free(grid: Grid, a: np.ndarray, b: np.ndarray) -> bool:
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


def _shortcut(grid: Grid, p: np.ndarray) -> np.ndarray:
    """Greedy: from each kept vertex jump to the farthest vertex in exact line of sight."""
    out, i = [p[0]], 0
    while i < len(p) - 1:
        j = len(p) - 1
        while j > i + 1 and not segment_free(grid, p[i], p[j]):
            j -= 1
        out.append(p[j])
        i = j
    return np.asarray(out)


def _corners(cells: np.ndarray) -> np.ndarray:
    """Indices where an 8-connected cell path turns (and both ends)."""
    if len(cells) < 3:
        return np.arange(len(cells))
    d = np.diff(cells, axis=0)
    turn = np.flatnonzero(np.any(d[1:] != d[:-1], axis=1)) + 1
    return np.asarray(np.r_[0, turn, len(cells) - 1], int)


def _pull_taut(grid: Grid, p: np.ndarray) -> np.ndarray:
    """From each kept vertex, the farthest later vertex in exact line of sight (binary search on
    the vertices, then a check of the next ones: visibility along a grid path is nearly monotone)."""
    out, i = [p[0]], 0
    n = len(p)
    while i < n - 1:
        j = i + 1
        step = 1
        while j + step < n and segment_free(grid, p[i], p[j + step]):      # gallop forward
            j += step
            step *= 2
        while step > 1:                                                     # and back in
            step //= 2
            if j + step < n and segment_free(grid, p[i], p[j + step]):
                j += step
        out.append(p[j])
        i = j
    return np.asarray(out)


def _no_corner_cutting(rc: np.ndarray, occ: np.ndarray) -> np.ndarray:
    """An 8-connected cell path whose diagonal steps squeeze past an occupied cell's corner get
    the free side cell inserted (an L instead of the squeeze), so that every step is exactly free."""
    if len(rc) < 2:
        return rc
    d = np.diff(rc, axis=0)
    diag = np.flatnonzero((d[:, 0] != 0) & (d[:, 1] != 0))
    a = rc[diag]
    side1 = np.column_stack([a[:, 0] + d[diag, 0], a[:, 1]])
    side2 = np.column_stack([a[:, 0], a[:, 1] + d[diag, 1]])
    f1, f2 = ~occ[side1[:, 0], side1[:, 1]], ~occ[side2[:, 0], side2[:, 1]]
    cut = f1 != f2                                   # exactly one side blocked: go round it
    if not cut.any():
        return rc
    out = []
    ins = dict(zip(diag[cut].tolist(), np.where(f1[cut, None], side1[cut], side2[cut]).tolist(), strict=True))
    for i, cell in enumerate(rc):
        out.append(cell)
        if i in ins:
            out.append(ins[i])
    return np.asarray(out, int)


def _squeezes(rc: np.ndarray, occ: np.ndarray) -> np.ndarray:
    """Cells entered by a diagonal step whose both side cells are occupied (a gap of zero width)."""
    d = np.diff(rc, axis=0)
    i = np.flatnonzero((d[:, 0] != 0) & (d[:, 1] != 0))
    a = rc[i]
    both = occ[a[:, 0] + d[i, 0], a[:, 1]] & occ[a[:, 0], a[:, 1] + d[i, 1]]
    ends = rc[i[both] + 1]
    return np.asarray(ends[(ends != rc[-1]).any(axis=1)] if len(ends) else ends)      # the goal cell itself stays


def _grid_search(grid: Grid, start: tuple[float, float], goal: tuple[float, float], inflation_m: float) -> np.ndarray:
    from skimage.graph import MCP_Geometric

    costs = np.where(grid.occ, -1.0, 1.0)                 # negative: impassable
    (r0,), (c0,) = (np.atleast_1d(v) for v in grid.cell(np.array([start])))
    (r1,), (c1,) = (np.atleast_1d(v) for v in grid.cell(np.array([goal])))
    for _ in range(20):
        mcp = MCP_Geometric(costs, fully_connected=True)
        cum, _ = mcp.find_costs([(int(r0), int(c0))], [(int(r1), int(c1))], find_all_ends=False)
        if not np.isfinite(cum[r1, c1]):
            raise PlanningError(f"no path from ({start[0]:.3f}, {start[1]:.3f}) to ({goal[0]:.3f}, {goal[1]:.3f}): the "
                                f"map's free space (obstacles inflated by {inflation_m:.3f} m) does not connect them; "
                                "choose another start or goal, or check the map")
        rc = np.asarray(mcp.traceback((int(r1), int(c1))), int)
        squeeze = _squeezes(rc, grid.occ)
        if not len(squeeze):
            break
        costs = costs.copy()          # a diagonal step between two occupied cells has no width: forbid it
        costs[squeeze[:, 0], squeeze[:, 1]] = -1.0
    cells = _no_corner_cutting(rc, grid.occ)[:, ::-1].astype(float)                 # (col, row)
    cells = cells[_corners(cells)]
    pts = grid.origin + (cells + 0.5) * grid.res
    return np.vstack([start, pts, goal])          # each end joins its own cell's centre, inside that cell


def _seed_ompl(seed: int) -> None:
    """Restart OMPL's seed generator from ``seed``, so that the planner and sampler built next draw
    the same numbers whatever ran before. Every OMPL ``RNG`` takes its seed from one process-wide
    generator; ``RNG.setSeed`` reseeds that generator even after seeds were drawn (it then logs
    that sampling may not be deterministic — it is, for objects created after the call — and keeps
    the first seed for ``getSeed``: ``ompl/util/src/RandomNumbers.cpp``), so its message is muted."""
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed) % (2**32 - 1) + 1)       # (0 is refused: "seed cannot be 0")
    finally:
        ou.setLogLevel(ou.LOG_ERROR)


def _map_bounds(m: OccupancyMap) -> Any:
    """OMPL's bounds of the map's x and y."""
    from ompl import base as ob

    x0, x1, y0, y1 = m.extent
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, x0)
    bounds.setHigh(0, x1)
    bounds.setLow(1, y0)
    bounds.setHigh(1, y1)
    return bounds


def _solve_within(pl: Any, time_s: float, iterations: int | None) -> Any:
    """Run an OMPL planner for ``time_s`` seconds, or for ``iterations`` iterations when given."""
    from ompl import base as ob

    if iterations is None:
        return pl.solve(float(time_s))
    asked = [0]

    def done() -> bool:                   # OMPL asks once per planner iteration: stop after `iterations`
        asked[0] += 1
        return asked[0] > iterations

    return pl.solve(ob.PlannerTerminationCondition(done))


def _ompl_solve(m: OccupancyMap, grid: Grid, start: tuple[float, float], goal: tuple[float, float],
                planner: Planner, time_s: float, iterations: int | None,
                seed: int) -> tuple[np.ndarray | None, Any, float]:
    """One OMPL solve on the grid's free cells, with exact motion checks: the raw path (None where
    the planner found no exact solution), OMPL's status and the solve's seconds."""
    from ompl import base as ob
    from ompl import geometric as og

    _seed_ompl(seed)
    space = ob.RealVectorStateSpace(2)
    space.setBounds(_map_bounds(m))
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: bool(grid.free(np.array([s[0], s[1]]))[()]))

    class ExactMotion(ob.MotionValidator):  # type: ignore[misc]  # (OMPL's bindings carry no types)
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
    status = _solve_within(pl, time_s, iterations)
    solve_s = time.perf_counter() - t0
    raw = None
    try:
        if pdef.hasExactSolution():
            sol = pdef.getSolutionPath()
            raw = np.array([[sol.getState(i)[0], sol.getState(i)[1]] for i in range(sol.getStateCount())])
    finally:
        pl.clear()
        del pl, pdef, mv, si, space, a, b
        gc.collect()
    return raw, status, solve_s


def _ompl_car(m: OccupancyMap, grid: Grid, start: tuple[float, float, float], goal: tuple[float, float, float],
              radius_m: float, time_s: float, iterations: int | None, seed: int) -> np.ndarray | None:
    """A car's path: OMPL's RRT* in the Reeds-Shepp space of its turning radius (arcs no tighter,
    forward and in reverse), the curves checked on the grid every half cell (the inflation's margin
    covers between); the path as points 2 cm apart along the curves, None where no exact solution
    was found in the budget."""
    from ompl import base as ob
    from ompl import geometric as og

    _seed_ompl(seed)
    x0, x1, y0, y1 = m.extent
    space = ob.ReedsSheppStateSpace(float(radius_m))
    space.setBounds(_map_bounds(m))
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda st: bool(grid.free(np.array([st.getX(), st.getY()]))[()]))
    si.setStateValidityCheckingResolution(max(1e-4, 0.5 * m.resolution_m / max(x1 - x0, y1 - y0)))
    si.setup()
    a, b = space.allocState(), space.allocState()
    a.setXY(float(start[0]), float(start[1]))
    a.setYaw(float(start[2]))
    b.setXY(float(goal[0]), float(goal[1]))
    b.setYaw(float(goal[2]))
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(a, b, 0.05)
    pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    pl = og.RRTstar(si)
    pl.setProblemDefinition(pdef)
    pl.setup()
    _solve_within(pl, time_s, iterations)
    out = None
    try:
        if pdef.hasExactSolution():
            sol = pdef.getSolutionPath()
            sol.interpolate(max(2, int(sol.length() / 0.02)))
            out = np.array([[sol.getState(i).getX(), sol.getState(i).getY()] for i in range(sol.getStateCount())])
    finally:
        pl.clear()
        del pl, pdef, si, space, a, b
        gc.collect()
    return out


def plan_path(m: OccupancyMap, start: tuple[float, float], goal: tuple[float, float], *,
              planner: Planner | str = Planner.rrtstar, time_s: float = 0.5, seed: int = 0,
              inflation_m: float = REFERENCE_INFLATION_M, spacing_m: float = 0.02,
              free_start_m: float = 0.0, iterations: int | None = None, turn_radius_m: float = 0.0,
              heading: float | None = None) -> PlanResult:
    """Plan a collision-free reference path from ``start`` to ``goal`` (metres).

    The planner runs for ``time_s`` seconds, or — reproducibly, whatever the machine's load —
    for ``iterations`` iterations when given (then ``time_s`` is not used). OMPL's generator is
    seeded from ``seed`` on every call, so a call gives the same path whatever was planned before
    it in the process.

    ``free_start_m`` > 0 clears the *inflation* (never an occupied cell) within that radius of
    the start: a robot that stands inside a margin drawn around an obstacle it has just seen
    can still plan its way out.

    ``turn_radius_m`` > 0 is a car's tightest turn: its path is planned in OMPL's Reeds-Shepp space
    from its ``heading``, arriving along the exact grid path's last leg, with arcs no tighter
    (the grid path where the sampler finds none in the budget, saying so).
    """
    planner = Planner(planner)
    if not time_s > 0:
        raise ConfigError(f"--budget {time_s}: the planning budget must be > 0 s")
    if iterations is not None and iterations < 1:
        raise ConfigError(f"--iterations {iterations}: must be >= 1")
    occ = inflate(m, inflation_m)
    if free_start_m > 0:
        rows, cols = np.indices(occ.shape)
        cx = m.origin[0] + (cols + 0.5) * m.resolution_m
        cy = m.origin[1] + (rows + 0.5) * m.resolution_m
        occ &= ~((np.hypot(cx - start[0], cy - start[1]) <= free_start_m) & ~inflate(m, 0.0))
    grid = Grid(occ, m)
    for name, p in (("start", start), ("goal", goal)):
        if not grid.free(np.array(p))[()]:
            r, c = grid.cell(np.array(p))
            where = "outside the map" if not (0 <= r < grid.rows and 0 <= c < grid.cols) else \
                f"in an obstacle (inflated by {inflation_m} m)"
            raise PlanningError(f"{name} ({p[0]:.3f}, {p[1]:.3f}) is {where}; choose a free {name}")
    if turn_radius_m > 0:
        return _car_path(m, grid, start, goal, inflation_m, turn_radius_m, heading, time_s, iterations, seed,
                         spacing_m)
    if planner is Planner.grid:
        t0 = time.perf_counter()
        raw = _grid_search(grid, start, goal, inflation_m)
        short = _pull_taut(grid, raw)
        return PlanResult(resample_path(short, spacing_m), raw, path_length(short), planner.value,
                          time.perf_counter() - t0)
    with _OMPL_LOCK:
        sampled, status, solve_s = _ompl_solve(m, grid, start, goal, planner, time_s, iterations, seed)
    used = planner.value
    if sampled is None:      # the sampler ran out of budget (a maze, a narrow door): the exact search decides
        budget = f"{time_s} s" if iterations is None else f"{iterations} iterations"
        t1 = time.perf_counter()
        raw = _grid_search(grid, start, goal, inflation_m)
        short = _pull_taut(grid, raw)
        used = f"grid (no {planner.value} path in {budget}: {status})"
        solve_s += time.perf_counter() - t1
    else:
        raw = sampled
        short = _shortcut(grid, raw)
    path = resample_path(short, spacing_m)
    return PlanResult(path, raw, path_length(short), used, solve_s)


def _car_path(m: OccupancyMap, grid: Grid, start: tuple[float, float], goal: tuple[float, float], inflation_m: float,
              radius_m: float, heading: float | None, time_s: float, iterations: int | None, seed: int,
              spacing_m: float) -> PlanResult:
    t0 = time.perf_counter()
    raw = _grid_search(grid, start, goal, inflation_m)
    short = _pull_taut(grid, raw)
    last = short[-1] - short[-2] if len(short) > 1 else np.array([1.0, 0.0])
    first = short[1] - short[0] if len(short) > 1 else last
    th0 = float(np.arctan2(first[1], first[0])) if heading is None else float(heading)
    with _OMPL_LOCK:
        car = _ompl_car(m, grid, (start[0], start[1], th0), (goal[0], goal[1], float(np.arctan2(last[1], last[0]))),
                        radius_m, time_s, iterations, seed)
    if car is None:
        budget = f"{time_s} s" if iterations is None else f"{iterations} iterations"
        return PlanResult(resample_path(short, spacing_m), raw, path_length(short),
                          f"grid (no Reeds-Shepp path of radius {radius_m:.3g} m in {budget}: the car may not "
                          "follow its corners)", time.perf_counter() - t0)
    return PlanResult(resample_path(car, spacing_m), car, path_length(car), f"reeds_shepp (radius {radius_m:.3g} m)",
                      time.perf_counter() - t0)


def grid_optimum_m(m: OccupancyMap, inflated: np.ndarray, start: tuple[float, float],
                   goal: tuple[float, float]) -> float:
    """The shortest 8-connected path on an inflated grid from ``start`` to ``goal`` through their
    cells' centres (scikit-image's ``MCP_Geometric``, as the grid search): the length a reference
    path on that grid must not exceed; inf where the free space does not connect them."""
    from skimage.graph import MCP_Geometric

    grid = Grid(inflated, m)                      # the planner's own cell of a point

    def cell(p: tuple[float, float]) -> tuple[int, int]:
        r, c = grid.cell(np.asarray(p, float))
        return int(r), int(c)

    def off_centre(p: tuple[float, float]) -> float:
        r, c = cell(p)
        return float(np.hypot(m.origin[0] + (c + 0.5) * m.resolution_m - p[0],
                              m.origin[1] + (r + 0.5) * m.resolution_m - p[1]))

    costs, _ = MCP_Geometric(np.where(inflated, np.inf, 1.0)).find_costs([cell(start)], [cell(goal)])
    return float(costs[cell(goal)]) * m.resolution_m + off_centre(start) + off_centre(goal)


def reference_inflation_m(platform: RobotDescription) -> float:
    """How far a reference path keeps from obstacles: the robot's radius plus its planning margin
    (the thesis's 0.055 m for a TurtleBot3; more for a faster robot, from its description)."""
    return platform.geometry.robot_radius_m + platform.geometry.planning_margin_m


def pull_taut(m: OccupancyMap, inflated: np.ndarray, path: np.ndarray) -> np.ndarray:
    """``path`` pulled taut on the inflated map: each kept vertex joined to the farthest later one
    in exact line of sight. The route keeps its way round every obstacle; a staircase of lattice
    moves becomes the few straight legs a robot can follow without steering all the way. On a
    terrain map each stretch on one terrain is pulled taut over that terrain's cells alone, so a
    leg never cuts across the dearer ground the route went round."""
    path = np.asarray(path, float)
    layer = m.terrain
    if layer is None or len(path) < 3:
        return _pull_taut(Grid(inflated, m), path)
    ground = layer.at(path)
    on_map = layer.on_grid(m.origin, m.resolution_m, m.shape)
    cuts = np.flatnonzero(np.diff(ground)) + 1
    legs = [_pull_taut(Grid(inflated | (on_map != ground[run[0]]), m), path[run])
            for run in np.split(np.arange(len(path)), cuts)]
    return np.vstack(legs)


def reference_path(known: OccupancyMap, start: tuple[float, float], goal: tuple[float, float],
                   platform: RobotDescription, *, planner: Planner | str = Planner.rrtstar,
                   seed: int = 0, heading: float | None = None) -> PlanResult:
    """The reference path every command drives: ``planner`` on the map the robot knows, inflated by
    :func:`reference_inflation_m`, with the iteration budget :data:`REFERENCE_ITERATIONS` (so the
    same call gives the same path under any load); a car's, from its ``heading``, with arcs no
    tighter than its turning radius."""
    return plan_path(known, start, goal, planner=planner, seed=seed, inflation_m=reference_inflation_m(platform),
                     iterations=REFERENCE_ITERATIONS, turn_radius_m=platform.geometry.min_turn_radius_m,
                     heading=heading)
