"""Energy-aware reference paths: the route and manoeuvres a power model says cost least.

A state lattice over (cell, heading) on the inflated occupancy grid, searched with scipy's
sparse-graph Dijkstra (``scipy.sparse.csgraph``: a well-kept, compiled shortest-path routine;
the lattice is built with numpy in one pass). From each of 8 headings a state can

* drive one cell straight on (8-connected), at the model's least-energy cruise speed;
* drive one cell while turning 45° (an arc, the turn rate the move allows within the limit);
* turn in place to any other heading, which costs the turn, a stop and a start: the energy of
  decelerating to rest and accelerating back to cruise (at the profile's acceleration, under
  the model, against covering the same distance at cruise).

Each move's cost is the model's energy for it, so a robot whose turning is dear (a skid-steer
base) goes round with fewer turns, and one whose idle load dominates (a TurtleBot3) takes the
quickest way. On a map with a terrain layer every move is priced on its ground — the model fed
that terrain's indicators (or, for the simulator's physics, that terrain's description), at
that ground's least-energy cruise — a move between cells half on each cell's, a turn in place
on its own: the route goes round the snow where the road is cheaper. The same lattice with time as the cost gives the quickest route, whose energy
under the model is printed beside. Cells are at least 0.1 m (coarser than the map's if need
be; a cell is blocked when any map cell under it is), which keeps a 10 × 10 m map to about
80,000 states.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from powerfit.core.errors import ControlError, PlanningError
from powerfit.core.maps import OccupancyMap
from powerfit.core.robot import RobotDescription
from powerfit.model.power import PowerCallable
from powerfit.nav.powerterm import evaluate_power

__all__ = ["EnergyPlan", "energy_aware_path"]

_DIRS = np.array([(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)])   # (dx, dy) per heading
_CELL_M = 0.1


@dataclass(frozen=True)
class EnergyPlan:
    path: np.ndarray                 # (n, 2) metres
    energy_j: float                  # the model's energy of the route (moves, turns, stops)
    time_s: float
    turns_in_place: int
    quickest_path: np.ndarray        # (0, 2) and NaN figures where the quickest route was not searched
    quickest_energy_j: float
    quickest_time_s: float
    solve_s: float
    cruise_mps: float


def _p(power: PowerCallable, robot: RobotDescription, v: Any, w: Any, a: Any = 0.0,
       terrain: str | None = None) -> np.ndarray:
    return evaluate_power(power, robot.geometry, v, w, a, 0.0, 0.9, robot.battery.nominal_v, terrain)


def _costs(power: PowerCallable, robot: RobotDescription, v_max: float, omega_max: float, accel: float,
           cell: float, terrain: str | None = None) -> dict[str, Any]:
    """Each move's (energy J, time s) on ``terrain`` (None: the one floor), and the cruise speed ``v``."""
    vv, ww = np.meshgrid(np.linspace(-v_max, v_max, 21), np.linspace(-omega_max, omega_max, 21))
    grid = _p(power, robot, vv.ravel(), ww.ravel(), terrain=terrain)
    if not np.isfinite(grid).all() or grid.min() < 0:
        bad = int(np.argmin(np.where(np.isfinite(grid), grid, -np.inf)))
        on = f" on {terrain}" if terrain else ""
        raise ControlError(f"the power model predicts {grid[bad]:.3g} W at v {vv.ravel()[bad]:.2f} m/s, omega "
                           f"{ww.ravel()[bad]:.2f} rad/s{on}, inside the robot's envelope: energy-aware planning needs "
                           "power >= 0 everywhere; refit, or export with --clamp")
    n = 64
    speeds, rates = np.linspace(v_max / n, v_max, n), np.linspace(omega_max / n, omega_max, n)
    v = float(speeds[np.argmin(_p(power, robot, speeds, 0.0 * speeds, terrain=terrain) / speeds)])
    w_best = float(rates[np.argmin(_p(power, robot, 0.0 * rates, rates, terrain=terrain) / rates)])
    out: dict[str, Any] = {"v": v}
    for name, length in (("straight", cell), ("diagonal", cell * np.sqrt(2))):
        t = length / v
        out[name] = (float(_p(power, robot, v, 0.0, terrain=terrain)[0] * t), t)
    for name, length in (("arc", cell), ("arc_diagonal", cell * np.sqrt(2))):
        t = max(length / v, (np.pi / 4) / omega_max)
        out[name] = (float(_p(power, robot, length / t, (np.pi / 4) / t, terrain=terrain)[0] * t), t)
    t_a = v / accel                              # stop and go: decelerate and accelerate at `accel`
    ts = np.linspace(0, t_a, 50)
    dt = ts[1] - ts[0]
    e_acc = float(np.sum(_p(power, robot, accel * ts, 0.0 * ts, accel, terrain)) * dt)
    e_dec = float(np.sum(_p(power, robot, v - accel * ts, 0.0 * ts, -accel, terrain)) * dt)
    d = v * t_a                                    # both phases together cover v·t_a
    per_m = float(_p(power, robot, v, 0.0, terrain=terrain)[0]) / v
    stopgo = max(0.0, e_acc + e_dec - per_m * d)
    stopgo_t = 2 * t_a - d / v
    for k in range(1, 5):                        # turning in place by k × 45°
        ang = k * np.pi / 4
        t = ang / w_best
        out[f"turn{k}"] = (float(_p(power, robot, 0.0, w_best, terrain=terrain)[0] * t) + stopgo, t + stopgo_t)
    return out


def _blocked(m: OccupancyMap, inflated: np.ndarray, cell: float) -> tuple[np.ndarray, int]:
    k = max(1, int(np.ceil(cell / m.resolution_m - 1e-9)))
    rows, cols = inflated.shape
    pad = np.pad(inflated, ((0, (-rows) % k), (0, (-cols) % k)), constant_values=True)
    return np.asarray(pad.reshape(pad.shape[0] // k, k, pad.shape[1] // k, k).any(axis=(1, 3)), bool), k


def energy_aware_path(m: OccupancyMap, inflated: np.ndarray, start: tuple[float, float, float],
                      goal: tuple[float, float], power: PowerCallable, robot: RobotDescription, *, v_max_mps: float,
                      omega_max_radps: float, accel_mps2: float = 0.3, cell_m: float = _CELL_M,
                      quickest: bool = True) -> EnergyPlan:
    """The least-energy route from ``start`` (x, y, heading) to ``goal`` (see the module docstring),
    and with ``quickest`` the quickest route too (a second search); where the coarse cells close a
    narrow passage, the search runs again on the map's own cells."""
    try:
        return _search(m, inflated, start, goal, power, robot, v_max_mps, omega_max_radps, accel_mps2, cell_m, quickest)
    except PlanningError:
        if cell_m <= m.resolution_m:
            raise
        return _search(m, inflated, start, goal, power, robot, v_max_mps, omega_max_radps, accel_mps2, m.resolution_m,
                       quickest)


def _edges(free: np.ndarray, costs: list[dict[str, Any]],
           ground: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The lattice's edges over the free cells (source node, target node, energy, time): from each
    cell and heading straight on, or arcing to the next heading either way, to the neighbour it
    faces, and in place to any other heading. A node is (row · nx + column) · 8 + heading. A move
    between cells pays half its cost on each cell's terrain (``ground``: the index into ``costs``
    per cell), a turn in place its own cell's."""
    ny, nx = free.shape
    energy = {kind: np.array([c[kind][0] for c in costs]) for kind in costs[0] if kind != "v"}
    dur = {kind: np.array([c[kind][1] for c in costs]) for kind in costs[0] if kind != "v"}
    H = len(_DIRS)
    R, Cc = np.nonzero(free)
    def node(r: np.ndarray, c: np.ndarray, h: int) -> np.ndarray:
        return np.asarray((r * nx + c) * H + h, np.int64)

    src, dst, e, t = [], [], [], []
    for h in range(H):
        dx, dy = _DIRS[h]
        r2, c2 = R + dy, Cc + dx
        ok = (r2 >= 0) & (r2 < ny) & (c2 >= 0) & (c2 < nx)
        ok[ok] &= free[r2[ok], c2[ok]]
        if dx and dy:                                   # a diagonal move may not cut a blocked corner
            ok[ok] &= free[R[ok], c2[ok]] & free[r2[ok], Cc[ok]]
        diag = bool(dx and dy)
        for dh, kind in ((0, "diagonal" if diag else "straight"), (1, "arc_diagonal" if diag else "arc"),
                         (-1, "arc_diagonal" if diag else "arc")):
            src.append(node(R[ok], Cc[ok], h))
            dst.append(node(r2[ok], c2[ok], (h + dh) % H))
            here, there = ground[R[ok], Cc[ok]], ground[r2[ok], c2[ok]]
            e.append(0.5 * (energy[kind][here] + energy[kind][there]))
            t.append(0.5 * (dur[kind][here] + dur[kind][there]))
        for dh in range(1, H):                           # in place to any other heading
            turn = f"turn{min(dh, H - dh)}"
            src.append(node(R, Cc, h))
            dst.append(node(R, Cc, (h + dh) % H))
            e.append(energy[turn][ground[R, Cc]])
            t.append(dur[turn][ground[R, Cc]])
    src_a, dst_a = np.concatenate(src), np.concatenate(dst)
    e_a, t_a = np.concatenate(e), np.concatenate(t)
    return src_a, dst_a, e_a, t_a


def _tally(chain: list[int], costs: list[dict[str, Any]], ground: np.ndarray, grid: tuple[float, float, float, int],
           start: tuple[float, float, float], goal: tuple[float, float]) -> tuple[np.ndarray, float, float, int]:
    """A route's points (cell centres, from the start to the goal), energy, time and turns in place."""
    ox, oy, cell, nx = grid
    H = len(_DIRS)
    cells = np.array([divmod(c // H, nx) for c in chain])
    heads = np.array([c % H for c in chain])
    energy = dur = 0.0
    turns = 0
    for a, b, ha, hb in zip(cells[:-1], cells[1:], heads[:-1], heads[1:], strict=True):
        here, there = costs[ground[a[0], a[1]]], costs[ground[b[0], b[1]]]
        if (a == b).all():
            dh = (hb - ha) % H
            ce, ct = here[f"turn{min(dh, H - dh)}"]
            turns += 1
        else:
            diag = bool((a != b).all())
            kind = ("arc_diagonal" if diag else "arc") if ha != hb else ("diagonal" if diag else "straight")
            ce, ct = 0.5 * (here[kind][0] + there[kind][0]), 0.5 * (here[kind][1] + there[kind][1])
        energy += ce
        dur += ct
    xy = np.column_stack([ox + (cells[:, 1] + 0.5) * cell, oy + (cells[:, 0] + 0.5) * cell])
    keep = np.r_[True, np.any(np.diff(xy, axis=0) != 0, axis=1)]
    xy = xy[keep]
    xy[0], xy[-1] = start[:2], goal
    return xy, energy, dur, turns



def _search(m: OccupancyMap, inflated: np.ndarray, start: tuple[float, float, float], goal: tuple[float, float],
            power: PowerCallable, robot: RobotDescription, v_max_mps: float, omega_max_radps: float, accel_mps2: float,
            cell_m: float, quickest: bool) -> EnergyPlan:
    from scipy.sparse import coo_matrix, csr_matrix
    from scipy.sparse.csgraph import dijkstra

    t0 = time.perf_counter()
    blocked, k = _blocked(m, inflated, cell_m)
    cell = k * m.resolution_m
    ny, nx = blocked.shape
    ox, oy = m.origin

    def index(x: float, y: float, what: str) -> tuple[int, int]:
        c, r = int((x - ox) / cell), int((y - oy) / cell)
        if not (0 <= r < ny and 0 <= c < nx):
            raise PlanningError(f"{what} ({x:.2f}, {y:.2f}) is outside the map")
        if blocked[r, c]:
            raise PlanningError(f"{what} ({x:.2f}, {y:.2f}) is in an inflated obstacle: no energy-aware path")
        return r, c

    rs, cs = index(start[0], start[1], "start")
    rg, cg = index(goal[0], goal[1], "goal")
    layer = m.terrain
    if layer is None:
        costs = [_costs(power, robot, v_max_mps, omega_max_radps, accel_mps2, cell)]
        ground = np.zeros(blocked.shape, int)
    else:
        costs = [_costs(power, robot, v_max_mps, omega_max_radps, accel_mps2, cell, name) for name in layer.classes]
        ground = layer.on_grid(m.origin, cell, blocked.shape)
    src_a, dst_a, e_a, t_a = _edges(~blocked, costs, ground)
    H = len(_DIRS)

    def node(r: int, c: int, h: int) -> int:
        return int((r * nx + c) * H + h)

    n = ny * nx * H
    h0 = round(start[2] / (np.pi / 4)) % H
    s_node = node(rs, cs, h0)
    goals = np.array([node(rg, cg, h) for h in range(H)])
    routes = {}
    # one sparse structure for both searches: its data are the edges' ids, so each search's weights
    # are the edges' costs in the matrix's own order (scipy's COO -> CSR conversion runs once)
    ids = coo_matrix((np.arange(1, len(src_a) + 1, dtype=float), (src_a, dst_a)), shape=(n, n)).tocsr()
    order = ids.data.astype(np.int64) - 1
    grid = (ox, oy, cell, nx)
    limit = np.inf
    searches = (("energy", e_a + 1e-9 * t_a), ("time", t_a + 1e-9 * e_a))[:2 if quickest else 1]
    for name, weight in searches:
        graph = csr_matrix((weight[order], ids.indices, ids.indptr), shape=(n, n))
        dist, pred = dijkstra(graph, indices=s_node, return_predecessors=True, limit=limit)
        g = goals[np.argmin(dist[goals])]
        if not np.isfinite(dist[g]):
            raise PlanningError(f"no path from ({start[0]:.2f}, {start[1]:.2f}) to ({goal[0]:.2f}, {goal[1]:.2f}) "
                                "on the inflated map")
        chain = [int(g)]
        while chain[-1] != s_node:
            chain.append(int(pred[chain[-1]]))
        routes[name] = chain[::-1]
        if name == "energy":          # the quickest route takes no longer than this one: search no further
            _, e_e, t_e, _ = _tally(routes[name], costs, ground, grid, start, goal)
            limit = (t_e + 1e-9 * e_e) * (1 + 1e-9) + 1e-6

    grid = (ox, oy, cell, nx)
    pe, ee, te, turns = _tally(routes["energy"], costs, ground, grid, start, goal)
    pq, eq, tq = _tally(routes["time"], costs, ground, grid, start, goal)[:3] if quickest else \
        (np.zeros((0, 2)), float("nan"), float("nan"))
    cruise = costs[ground[rs, cs]]["v"]               # the least-energy cruise on the start's ground
    return EnergyPlan(pe, ee, te, turns, pq, eq, tq, time.perf_counter() - t0, float(cruise))
