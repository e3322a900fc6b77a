"""The map the robot knows, grown by what its lidar shows, and the planner run again on it.

The thesis's replanning baseline (``avoid="replan"``, table 4.2) stops and plans again whenever an
obstacle the planner did not know lies on the path ahead; the potential field's stall recovery
plans again from where the robot stands. Both plan on the known map with every lidar return
within ``reach_m`` added, each replan with its own seed drawn from (seed, replan number), and the
time planning really took is kept (``plan_s``): the robot waits, idle, for as long.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from scipy.spatial.distance import cdist

from powerfit.core.errors import PlanningError
from powerfit.core.maps import OccupancyMap
from powerfit.core.robot import RobotDescription
from powerfit.nav.planning import (
    CHECK_INFLATION_M,
    REFERENCE_ITERATIONS,
    Grid,
    Planner,
    inflate,
    plan_path,
    reference_inflation_m,
    segment_free,
)

__all__ = ["Replanner"]


class Replanner:
    """The map the robot knows, grown by what its lidar shows, and RRT* on it."""

    def __init__(self, known: OccupancyMap, platform: RobotDescription, *, inflation_m: float | None = None,
                 iterations: int = REFERENCE_ITERATIONS, seed: int = 0, planner: Planner | str = Planner.rrtstar,
                 reach_m: float = 1.0) -> None:
        self.known, self.iterations, self.seed, self.planner = known, iterations, seed, planner
        self.inflation_m = inflation_m if inflation_m is not None else reference_inflation_m(platform)
        self.check_m = platform.geometry.robot_radius_m + CHECK_INFLATION_M
        self.corridor_m = platform.geometry.robot_radius_m
        self.sight_m = max(self.check_m, self.inflation_m - 0.015)
        self._sight_grids: tuple[Grid, ...] | None = None
        self.reach_m = reach_m
        self.seen = np.zeros(known.shape, bool)
        self._known_occupied = known.occupied
        self._check_grid: Grid | None = Grid(inflate(known, self.check_m), known)
        self._cell_grid = self._check_grid              # cell lookup: the same geometry throughout
        self.count = 0
        self.plan_s = 0.0

    def _cells(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rr, cc = self._cell_grid.cell(pts)
        ok = (rr >= 0) & (rr < self.seen.shape[0]) & (cc >= 0) & (cc < self.seen.shape[1])
        return rr[ok], cc[ok]

    def update(self, scan_xy: np.ndarray, xy: np.ndarray, path_ahead: np.ndarray, *, activation_range_m: float,
               corridor_margin_m: float, check: bool = True) -> bool:
        """Add what the lidar shows within ``reach_m`` to the map; does an obstacle the planner did not
        know lie within ``activation_range_m`` and within the robot's radius plus ``corridor_margin_m``
        of the path ahead? (``check=False``: only grow the map — the potential field's stall recovery
        needs the map, not the answer.)"""
        if scan_xy.size:
            rr, cc = self._cells(scan_xy[np.linalg.norm(scan_xy - xy, axis=1) <= self.reach_m])
            fresh = ~self._known_occupied[rr, cc] & ~self.seen[rr, cc]
            if fresh.any():
                self.seen[rr[fresh], cc[fresh]] = True
                self._check_grid = None                 # inflated again when a check needs it
        if not check or path_ahead.size == 0 or not self.seen.any():
            return False
        rows, cols = np.nonzero(self.seen)
        m = self.known
        pts = np.column_stack([m.origin[0] + (cols + 0.5) * m.resolution_m, m.origin[1] + (rows + 0.5) * m.resolution_m])
        pts = pts[np.linalg.norm(pts - xy, axis=1) <= activation_range_m]
        if not len(pts):
            return False
        return bool((cdist(pts, path_ahead, "sqeuclidean") <= (self.corridor_m + corridor_margin_m) ** 2).any())

    def map(self) -> OccupancyMap:
        prob = np.where(self.seen, 1.0, self.known.prob)
        return dataclasses.replace(self.known, prob=prob)

    def replan(self, xy: np.ndarray, goal: tuple[float, float], *, wider_m: tuple[float, ...] = ()) -> np.ndarray:
        """Plan from ``xy`` on the map with what was seen; from inside the new margin, plan with the
        check margin. ``wider_m``: first try the exact grid search with the margin widened by each
        of these in turn (a path that keeps further from the walls, where the corridor allows)."""
        m = self.map()
        self.count += 1
        # each replan its own samples, the same ones whichever process or run came before
        seed = int(np.random.SeedSequence([self.seed % 2**32, self.count]).generate_state(1)[0])
        start = (float(xy[0]), float(xy[1]))
        t = time.perf_counter()
        try:
            for extra in wider_m:
                try:
                    return plan_path(m, start, goal, planner=Planner.grid, inflation_m=self.inflation_m + extra,
                                     free_start_m=self.check_m).path
                except PlanningError:
                    continue
            try:
                res = plan_path(m, start, goal, planner=self.planner, iterations=self.iterations,
                                seed=seed, inflation_m=self.inflation_m, free_start_m=self.check_m)
            except PlanningError:
                res = plan_path(m, start, goal, planner=self.planner, iterations=self.iterations,
                                seed=seed, inflation_m=self.check_m, free_start_m=self.check_m)
        finally:
            self.plan_s += time.perf_counter() - t
        return res.path

    @property
    def _check(self) -> Grid:
        """The map with what was seen, inflated by the check margin (rebuilt after new cells)."""
        if self._check_grid is None:
            m = self.map()
            self._check_grid = Grid(inflate(m, self.check_m), m)
        return self._check_grid

    def chord_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        return segment_free(self._check, a, b)

    def in_sight(self, a: np.ndarray, b: np.ndarray) -> bool:
        """The chord a→b keeps ``sight_m`` from the *map's* obstacles (a little inside the reference
        path's margin), so a local goal round a wall's corner is not aimed through it. What only
        the lidar has shown is left to the obstacle term, which steers round it toward a goal
        beyond it."""
        if self._sight_grids is None:
            self._sight_grids = tuple(Grid(inflate(self.known, r, unknown_is_occupied=False), self.known)
                                      for r in (self.sight_m, self.check_m))
        for grid in self._sight_grids:                       # a robot inside the margin: the thinner one
            if grid.free(np.asarray(a, float))[()]:
                return segment_free(grid, a, b)
        return True                                          # against a wall: the monitor has the say
