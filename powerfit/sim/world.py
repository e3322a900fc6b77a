"""Worlds the simulated robot drives in: vector geometry from YAML, or an occupancy grid.

A world answers three questions, vectorised: where does each lidar ray hit
(:meth:`raycast`), how far is a point from the nearest obstacle (:meth:`clearance`), and
what is its extent (:attr:`bounds`). Two implementations share that surface:

* :class:`VectorWorld` — walls, rectangles, circles and polygons (exact ray casting);
* :class:`GridWorld` — a map_server occupancy map (YAML + PGM) used directly.

World YAML::

    name: thesis_config1
    start: [0.0, 0.0, 0.0]          # x, y, theta
    goals: [[1.8, 1.8]]
    obstacles:
      - {type: wall, points: [[-0.6, -0.6], [2.6, -0.6]], thickness: 0.05}
      - {type: rect, center: [0.7, 0.7], size: [0.3, 0.3], yaw: 0.0}
      - {type: circle, center: [1.3, 1.25], radius: 0.1, hidden: true}
      - {type: polygon, points: [[...], ...]}

``hidden: true`` documents that an obstacle is occluded from the start pose (the thesis hid
obstacles this way); a test checks the claim by ray casting, the flag changes nothing.
"""

from __future__ import annotations

import difflib
import itertools
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import yaml
from matplotlib.path import Path as MplPath

from powerfit.core.errors import ConfigError
from powerfit.core.maps import MAX_COORDINATE_M
from powerfit.core.numbers import brief, finite_number
from powerfit.core.terrain import TerrainLayer, terrain_from_spec
from powerfit.core.yamlio import load_yaml, read_text

__all__ = [
    "BUNDLED_WORLDS",
    "GridWorld",
    "Obstacle",
    "VectorWorld",
    "World",
    "bundled_world",
    "load_world",
    "thesis_world",
]


class World(Protocol):
    name: str
    start: tuple[float, float, float]
    goals: tuple[tuple[float, float], ...]
    terrain: TerrainLayer | None           # the ground's classes; None: one kind of floor

    @property
    def bounds(self) -> tuple[float, float, float, float]: ...

    def raycast(self, origin: np.ndarray, angles: np.ndarray, max_range: float) -> np.ndarray: ...

    def clearance(self, points: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True, slots=True)
class Obstacle:
    """One solid obstacle: a polygon (``vertices``, (n, 2)) or a circle (``center``, ``radius``)."""

    kind: str
    vertices: np.ndarray | None = None
    center: tuple[float, float] | None = None
    radius: float = 0.0
    hidden: bool = False
    label: str = ""


def _rect(center: tuple[float, float], size: tuple[float, float], yaw: float) -> np.ndarray:
    hx, hy = size[0] / 2, size[1] / 2
    c, s = np.cos(yaw), np.sin(yaw)
    corners = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return corners @ np.array([[c, s], [-s, c]]) + np.asarray(center)


def _thick_polyline(points: np.ndarray, thickness: float) -> list[np.ndarray]:
    out = []
    for p, q in itertools.pairwise(points):
        d = q - p
        length = float(np.hypot(*d))
        if length == 0:
            continue
        yaw = float(np.arctan2(d[1], d[0]))
        out.append(_rect(tuple((p + q) / 2), (length + thickness, thickness), yaw))
    return out


@dataclass
class VectorWorld:
    """A world of solid polygons and circles, with exact, vectorised ray casting."""

    name: str
    obstacles: list[Obstacle]
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    goals: tuple[tuple[float, float], ...] = ()
    source: str = ""
    terrain: TerrainLayer | None = None
    _seg: np.ndarray = field(init=False, repr=False)
    _seg_owner: np.ndarray = field(init=False, repr=False)
    _circles: np.ndarray = field(init=False, repr=False)
    _circle_owner: np.ndarray = field(init=False, repr=False)
    _paths: list[tuple[int, MplPath]] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        segs, owners, circles, cowners, paths = [], [], [], [], []
        for i, ob in enumerate(self.obstacles):
            if ob.kind == "circle":
                assert ob.center is not None
                circles.append((*ob.center, ob.radius))
                cowners.append(i)
            else:
                v = np.asarray(ob.vertices, float)
                segs.append(np.hstack([v, np.roll(v, -1, axis=0)]))
                owners.extend([i] * len(v))
                paths.append((i, MplPath(v)))
        self._seg = np.vstack(segs) if segs else np.zeros((0, 4))
        self._seg_owner = np.asarray(owners, dtype=int)
        self._circles = np.asarray(circles, float).reshape(-1, 3)
        self._circle_owner = np.asarray(cowners, dtype=int)
        self._paths = paths

    @property
    def n_segments(self) -> int:
        return len(self._seg)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        pts = [self._seg[:, :2]] if len(self._seg) else []
        if len(self._circles):
            c, r = self._circles[:, :2], self._circles[:, 2:3]
            pts += [c - r, c + r]
        pts.append(np.array([self.start[:2], *self.goals]).reshape(-1, 2))
        allp = np.vstack(pts)
        return (float(allp[:, 0].min()), float(allp[:, 1].min()),
                float(allp[:, 0].max()), float(allp[:, 1].max()))

    def raycast_ids(self, origin: np.ndarray, angles: np.ndarray,
                    max_range: float) -> tuple[np.ndarray, np.ndarray]:
        """Ranges and the index of the obstacle each ray hits (−1: nothing within range).

        Args:
            origin: (2,) or (K, 2) ray origins.
            angles: (B,) or (K, B) world-frame ray angles (rad).
        Returns:
            ranges (K, B) or (B,), ids of the same shape.
        """
        o = np.atleast_2d(np.asarray(origin, float))
        ang = np.asarray(angles, float)
        single = ang.ndim == 1 and np.ndim(origin) == 1
        ang = np.broadcast_to(np.atleast_2d(ang), (o.shape[0], np.atleast_2d(ang).shape[-1]))
        dx, dy = np.cos(ang)[..., None], np.sin(ang)[..., None]        # (K, B, 1)
        ox, oy = o[:, 0, None, None], o[:, 1, None, None]
        best = np.full(ang.shape, np.inf)
        ids = np.full(ang.shape, -1, dtype=int)
        if len(self._seg):
            px, py, qx, qy = (self._seg[:, k] for k in range(4))
            ex, ey = qx - px, qy - py
            wx, wy = px - ox, py - oy                                   # (K, 1, S)
            denom = dx * ey - dy * ex
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (wx * ey - wy * ex) / denom
                u = (wx * dy - wy * dx) / denom
            t = np.where((denom != 0) & (t > 0) & (u >= 0) & (u <= 1), t, np.inf)
            k = np.argmin(t, axis=-1)
            best = np.take_along_axis(t, k[..., None], axis=-1)[..., 0]
            ids = np.where(np.isfinite(best), self._seg_owner[k], -1)
        if len(self._circles):
            cx, cy, r = self._circles[:, 0], self._circles[:, 1], self._circles[:, 2]
            fx, fy = ox - cx, oy - cy
            b = dx * fx + dy * fy
            cc = fx * fx + fy * fy - r * r
            disc = b * b - cc
            with np.errstate(invalid="ignore"):
                root = np.sqrt(disc)
            t = np.where(cc > 0, -b - root, -b + root)
            t = np.where((disc >= 0) & (t > 0), t, np.inf)
            k = np.argmin(t, axis=-1)
            tc = np.take_along_axis(t, k[..., None], axis=-1)[..., 0]
            closer = tc < best
            best = np.where(closer, tc, best)
            ids = np.where(closer, self._circle_owner[k], ids)
        out_of_range = best > max_range
        best = np.where(out_of_range, np.inf, best)
        ids = np.where(out_of_range, -1, ids)
        return (best[0], ids[0]) if single else (best, ids)

    def raycast(self, origin: np.ndarray, angles: np.ndarray, max_range: float) -> np.ndarray:
        return self.raycast_ids(origin, angles, max_range)[0]

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """Distance (m) from each point (…, 2) to the nearest obstacle; negative inside one."""
        pts = np.asarray(points, float)
        flat = pts.reshape(-1, 2)
        dist = np.full(len(flat), np.inf)
        if len(self._seg):
            p, q = self._seg[:, :2], self._seg[:, 2:]
            e = q - p
            ee = np.einsum("ij,ij->i", e, e)
            w = flat[:, None, :] - p[None]
            u = np.clip(np.einsum("kij,ij->ki", w, e) / ee, 0, 1)
            closest = p[None] + u[..., None] * e[None]
            dist = np.min(np.linalg.norm(flat[:, None, :] - closest, axis=-1), axis=1)
            inside = np.zeros(len(flat), bool)
            for _, path in self._paths:
                inside |= path.contains_points(flat)
            dist = np.where(inside, -dist, dist)
        if len(self._circles):
            dc = np.linalg.norm(flat[:, None, :] - self._circles[None, :, :2], axis=-1) - self._circles[:, 2]
            dist = np.minimum(dist, dc.min(axis=1))
        return dist.reshape(pts.shape[:-1])

    def touched(self, xs: np.ndarray, ys: np.ndarray, within_m: float) -> np.ndarray:
        """(len(ys), len(xs)) whether each grid point lies inside an obstacle or within
        ``within_m`` of one: ``clearance(points) < within_m`` for the grid of ``xs`` × ``ys``,
        computed only near each edge and circle (their bounding boxes widened by ``within_m``)
        instead of every point against every edge — the same distances, a map in a fraction of
        the time."""
        gx, gy = np.meshgrid(xs, ys)
        out = np.zeros(gx.shape, bool)
        for _, path in self._paths:               # inside a solid: matplotlib's compiled point-in-polygon
            verts = np.asarray(path.vertices, float)
            lo, hi = verts.min(axis=0), verts.max(axis=0)
            c0, c1 = np.searchsorted(xs, lo[0]), np.searchsorted(xs, hi[0], side="right")
            r0, r1 = np.searchsorted(ys, lo[1]), np.searchsorted(ys, hi[1], side="right")
            if c1 > c0 and r1 > r0:
                block = np.stack([gx[r0:r1, c0:c1], gy[r0:r1, c0:c1]], -1).reshape(-1, 2)
                out[r0:r1, c0:c1] |= path.contains_points(block).reshape(r1 - r0, c1 - c0)

        def window(lo: np.ndarray, hi: np.ndarray) -> tuple[slice, slice]:
            c0, c1 = np.searchsorted(xs, lo[0] - within_m), np.searchsorted(xs, hi[0] + within_m, side="right")
            r0, r1 = np.searchsorted(ys, lo[1] - within_m), np.searchsorted(ys, hi[1] + within_m, side="right")
            return slice(r0, r1), slice(c0, c1)

        for seg in self._seg:                     # near an edge: the clearance's own point-to-segment distance
            p, q = seg[:2], seg[2:]
            rs, cs = window(np.minimum(p, q), np.maximum(p, q))
            pts = np.stack([gx[rs, cs], gy[rs, cs]], -1)
            if not pts.size:
                continue
            e = q - p
            u = np.clip(np.einsum("...j,j->...", pts - p, e) / np.dot(e, e), 0, 1)
            d = np.linalg.norm(pts - (p + u[..., None] * e), axis=-1)
            out[rs, cs] |= d < within_m
        for cx, cy, rad in self._circles:
            rs, cs = window(np.array([cx - rad, cy - rad]), np.array([cx + rad, cy + rad]))
            d = np.hypot(gx[rs, cs] - cx, gy[rs, cs] - cy) - rad
            out[rs, cs] |= d < within_m
        return out

    def without(self, hidden: bool = False) -> VectorWorld:
        """A copy without the obstacles flagged hidden (for what is known before driving)."""
        keep = [o for o in self.obstacles if not (hidden and o.hidden)]
        return VectorWorld(self.name, keep, self.start, self.goals, self.source, self.terrain)


@dataclass
class GridWorld:
    """A map_server occupancy grid used directly as the world (occupied cells are solid)."""

    name: str
    occupied: np.ndarray            # (rows, cols) bool, row 0 at the *bottom* (y = origin_y)
    resolution_m: float
    origin: tuple[float, float]
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    goals: tuple[tuple[float, float], ...] = ()
    source: str = ""
    terrain: TerrainLayer | None = None
    _nearest: np.ndarray = field(init=False, repr=False)
    _free_m: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        from scipy.ndimage import distance_transform_edt

        # per cell: the index of the nearest occupied cell and the distance to it, centre to centre
        # (scipy's exact Euclidean distance transform); a point in the cell lies at least that less
        # two half-diagonals from any occupied cell (the rays' sphere tracing skips that far)
        dist, self._nearest = distance_transform_edt(~self.occupied, return_distances=True, return_indices=True)
        self._free_m = ((dist - np.sqrt(2.0)) * self.resolution_m).astype(np.float32)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        rows, cols = self.occupied.shape
        x0, y0 = self.origin
        return (x0, y0, x0 + cols * self.resolution_m, y0 + rows * self.resolution_m)

    def _cells(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        c = np.floor((pts[..., 0] - self.origin[0]) / self.resolution_m).astype(int)
        r = np.floor((pts[..., 1] - self.origin[1]) / self.resolution_m).astype(int)
        rows, cols = self.occupied.shape
        inside = (r >= 0) & (r < rows) & (c >= 0) & (c < cols)
        return np.clip(r, 0, rows - 1), np.clip(c, 0, cols - 1), inside

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """Distance from each point to the square of the occupied cell nearest its cell (≤ 0 in one).

        Measured from the point itself, not from its cell's centre: on a coarse grid (a map scaled
        up for a large robot) the cell-centre distance is off by up to half a cell's diagonal."""
        pts = np.asarray(points, float)
        r, c, inside = self._cells(pts)
        if not self.occupied.any():
            return np.full(r.shape, np.inf)
        res, (x0, y0) = self.resolution_m, self.origin
        nr, nc = self._nearest[0][r, c], self._nearest[1][r, c]
        lo_x, lo_y = x0 + nc * res, y0 + nr * res
        dx = np.maximum.reduce([lo_x - pts[..., 0], np.zeros_like(lo_x), pts[..., 0] - (lo_x + res)])
        dy = np.maximum.reduce([lo_y - pts[..., 1], np.zeros_like(lo_y), pts[..., 1] - (lo_y + res)])
        d = np.where(self.occupied[r, c], -0.5 * res, np.hypot(dx, dy))
        return np.where(inside, d, np.inf)

    def raycast(self, origin: np.ndarray, angles: np.ndarray, max_range: float) -> np.ndarray:
        """Each ray's range: the first of its samples a quarter cell apart that falls in an
        occupied cell (inf: none within ``max_range``).

        The samples are not all tested: from a free sample the ray skips every sample closer than
        its cell's free distance (the distance transform's, centre to centre, less a cell
        diagonal), which no occupied cell can reach — sphere tracing, exact to the sample, in
        tens of steps instead of hundreds (5x faster on the nav suite's maps). A ray that leaves
        the grid meets nothing more (it cannot come back into a rectangle); one from outside the
        grid is marched sample by sample until it enters."""
        o = np.asarray(origin, float)
        ang = np.asarray(angles, float)
        step = self.resolution_m / 4
        ts = np.arange(step, max_range + step, step)
        if not self.occupied.any():
            return np.full(ang.shape, np.inf)
        # each ray's origin (an origin per row of angles, or one for all)
        oxy = np.broadcast_to(o.reshape(o.shape[:-1] + (1,) * (ang.ndim - o.ndim + 1) + (2,)), (*ang.shape, 2))
        ox, oy = oxy[..., 0].ravel(), oxy[..., 1].ravel()
        dx, dy = np.cos(ang).ravel(), np.sin(ang).ravel()
        rows, cols = self.occupied.shape
        x0, y0, res = self.origin[0], self.origin[1], self.resolution_m

        def cells(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            c = np.floor((x - x0) / res).astype(np.int64)
            r = np.floor((y - y0) / res).astype(np.int64)
            return r, c, (r >= 0) & (r < rows) & (c >= 0) & (c < cols)

        from_inside = cells(ox, oy)[2]       # a ray from outside the grid may yet enter it: no drop
        k = np.zeros(dx.size, np.int64)      # the next sample to test, per ray
        out = np.full(dx.size, np.inf)
        active = np.arange(dx.size)
        while active.size:
            t = ts[k[active]]
            r, c, inside = cells(ox[active] + t * dx[active], oy[active] + t * dy[active])
            rc, cc = np.where(inside, r, 0), np.where(inside, c, 0)
            hit = inside & self.occupied[rc, cc]
            out[active[hit]] = ts[k[active[hit]]]
            # every sample nearer than the cell's free distance is free: skip them
            jump = np.where(inside, np.floor(np.maximum(self._free_m[rc, cc], 0.0) / step), 0.0).astype(np.int64)
            k[active] += np.maximum(jump, 1)
            keep = ~hit & (k[active] < len(ts)) & (inside | ~from_inside[active])
            active = active[keep]
        return out.reshape(ang.shape)


_OB_KEYS = {"wall": {"points", "thickness"}, "rect": {"center", "size", "yaw"},
            "circle": {"center", "radius"}, "polygon": {"points"}}


def _pair(source: str, what: str, value: Any, n: int = 2) -> tuple[float, ...]:
    if not (isinstance(value, list | tuple) and len(value) == n
            and all(finite_number(x) and abs(x) <= MAX_COORDINATE_M for x in value)):
        raise ConfigError(f"{source}: {what} = {brief(value)}: expected {n} finite numbers within "
                          f"±{MAX_COORDINATE_M:g}")
    return tuple(float(x) for x in value)


def _scalar(source: str, what: str, value: Any) -> float:
    if not (finite_number(value) and abs(value) <= MAX_COORDINATE_M):
        raise ConfigError(f"{source}: {what} = {brief(value)}: expected a finite number within ±{MAX_COORDINATE_M:g}")
    return float(value)


def _items(source: str, what: str, value: Any) -> list[Any]:
    if value is None:
        return []
    if not isinstance(value, list):
        raise ConfigError(f"{source}: {what} = {brief(value)}: expected a list")
    return value


def _obstacle(source: str, i: int, raw: Any) -> list[Obstacle]:
    where = f"obstacles[{i}]"
    if not isinstance(raw, dict) or "type" not in raw:
        raise ConfigError(f"{source}: {where} must be a mapping with a 'type' "
                          f"({', '.join(_OB_KEYS)})")
    kind = raw["type"]
    if not isinstance(kind, str) or kind not in _OB_KEYS:
        hint = difflib.get_close_matches(str(kind), list(_OB_KEYS), n=1)
        more = f"; did you mean '{hint[0]}'?" if hint else f"; known: {', '.join(_OB_KEYS)}"
        raise ConfigError(f"{source}: {where}.type = {brief(kind)} is unknown{more}")
    extra = set(raw) - _OB_KEYS[kind] - {"type", "hidden", "label"}
    if extra:
        raise ConfigError(f"{source}: {where} ({kind}) has unknown keys {sorted(extra)}; "
                          f"allowed: {sorted(_OB_KEYS[kind])}")
    hidden, label = bool(raw.get("hidden", False)), str(raw.get("label", ""))
    if kind == "circle":
        r = _scalar(source, f"{where}.radius", raw.get("radius", 0))
        if not r > 0:
            raise ConfigError(f"{source}: {where}.radius = {raw.get('radius')!r}: must be > 0")
        return [Obstacle("circle", center=_pair(source, f"{where}.center", raw.get("center")),  # type: ignore[arg-type]
                         radius=r, hidden=hidden, label=label)]
    if kind == "rect":
        size = _pair(source, f"{where}.size", raw.get("size"))
        if min(size) <= 0:
            raise ConfigError(f"{source}: {where}.size = {list(size)}: both sides must be > 0")
        v = _rect(_pair(source, f"{where}.center", raw.get("center")), size,  # type: ignore[arg-type]
                  _scalar(source, f"{where}.yaw", raw.get("yaw", 0.0)))
        return [Obstacle("polygon", vertices=v, hidden=hidden, label=label)]
    pts = np.array([_pair(source, f"{where}.points[{j}]", p)
                    for j, p in enumerate(_items(source, f"{where}.points", raw.get("points")))])
    if kind == "wall":
        if len(pts) < 2:
            raise ConfigError(f"{source}: {where} (wall) needs at least 2 points")
        thickness = _scalar(source, f"{where}.thickness", raw.get("thickness", 0.05))
        if not thickness > 0:
            raise ConfigError(f"{source}: {where}.thickness = {thickness}: must be > 0")
        return [Obstacle("polygon", vertices=v, hidden=hidden, label=label)
                for v in _thick_polyline(pts, thickness)]
    if len(pts) < 3:
        raise ConfigError(f"{source}: {where} (polygon) needs at least 3 points")
    return [Obstacle("polygon", vertices=pts, hidden=hidden, label=label)]


def world_from_dict(raw: Any, source: str = "<world>") -> VectorWorld:
    if not isinstance(raw, dict):
        raise ConfigError(f"{source}: a world file is a mapping with 'obstacles', 'start', 'goals'")
    unknown = set(raw) - {"name", "start", "goals", "obstacles", "description", "terrain"}
    if unknown:
        raise ConfigError(f"{source}: unknown keys {sorted(unknown)}; allowed: name, start, goals, "
                          "obstacles, description, terrain")
    obstacles: list[Obstacle] = []
    for i, ob in enumerate(_items(source, "obstacles", raw.get("obstacles"))):
        obstacles.extend(_obstacle(source, i, ob))
    start = _pair(source, "start", raw.get("start", [0, 0, 0]), 3)
    goals = tuple(_pair(source, f"goals[{j}]", g) for j, g in enumerate(_items(source, "goals", raw.get("goals"))))
    world = VectorWorld(str(raw.get("name", Path(source).stem)), obstacles, start, goals, source)  # type: ignore[arg-type]
    if obstacles and world.clearance(np.array(start[:2])) < 0:
        raise ConfigError(f"{source}: start {list(start[:2])} lies inside an obstacle")
    if raw.get("terrain") is not None:
        world.terrain = terrain_from_spec(raw["terrain"], source, world.bounds)
    return world


def load_map_world(path: Path) -> GridWorld:
    """A map_server map (YAML + PGM) as a world: its occupied cells are solid."""
    from powerfit.core.maps import load_map

    m = load_map(path)
    return GridWorld(path.stem, m.occupied, m.resolution_m, m.origin, source=str(path), terrain=m.terrain)


def load_world(path: Path | str) -> VectorWorld | GridWorld:
    """Load a world YAML, or a map_server map YAML (it has an ``image`` key)."""
    path = Path(path)
    try:
        raw = load_yaml(read_text(path), str(path))
    except FileNotFoundError as err:
        raise ConfigError(f"{path}: world file not found") from err
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: not valid YAML ({str(err).splitlines()[0]})") from err
    if isinstance(raw, dict) and "image" in raw:
        return load_map_world(path)
    return world_from_dict(raw, str(path))


BUNDLED_WORLDS = ("open_room", "open_field", "terrain_yard", "thesis_config1", "thesis_config2", "thesis_config3",
                  "thesis_config4", "thesis_config5")


def bundled_world(name: str) -> VectorWorld:
    """A world shipped with powerfit (``open_room``, ``open_field``, ``terrain_yard`` or ``thesis_config1`` … ``5``)."""
    if name not in BUNDLED_WORLDS:
        hint = difflib.get_close_matches(name, BUNDLED_WORLDS, n=1)
        more = f"; did you mean '{hint[0]}'?" if hint else f"; known: {', '.join(BUNDLED_WORLDS)}"
        raise ConfigError(f"world '{name}' is not bundled{more}")
    text = resources.files("powerfit").joinpath("data", "worlds", f"{name}.yaml").read_text()
    return world_from_dict(load_yaml(text, f"{name}.yaml"), f"{name}.yaml")


def thesis_world(config: int) -> VectorWorld:
    """Thesis arena with obstacle configuration 1–5 (table 4.1 goals, start (0, 0, 0))."""
    if config not in range(1, 6):
        raise ConfigError(f"thesis configuration {config}: must be 1..5")
    return bundled_world(f"thesis_config{config}")
