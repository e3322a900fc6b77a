"""Occupancy-grid mapping from a recorded drive (thesis section 4.3: the map of the empty room).

Log-odds mapping: each scan is placed at the odometry pose interpolated at its stamp; cells along
each beam before the return get ``l_free``, the cell of the return gets ``l_occ`` (beams with no
return clear up to ``range_max``); log-odds are clamped to ±4 and turned into p(occupied). Cells
never observed stay unknown.

Odometry drifts (a TurtleBot3's slips a few per cent of the distance), and a map built on it
smears its walls. With a ``matcher`` (the navigation's scan matcher,
:class:`powerfit.nav.localize.ScanLocalizer`, passed in by the command: mapping is ingest's, the
matcher navigation's) each scan is first matched to the map built so far, as a scan-matching
SLAM front end does (Hector SLAM, Kohlbrecher et al. 2011: the same likelihood-field matcher),
and placed where it fits; the matcher is rebuilt on the map each time the part seen has grown by a
tenth (rebuilt every few scans, a match's error stays in the map and the next scan meets it
again: the map slides along a wall while the robot spins).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from powerfit.core.errors import ConfigError, ControlError, RoleError
from powerfit.core.maps import MAP_RESOLUTION_M, MAX_CELLS, OccupancyMap
from powerfit.core.poses import compose
from powerfit.ingest import open_log

__all__ = ["L_FREE", "L_OCC", "MatcherFactory", "ScanMatcher", "build_map", "occupied_iou"]

L_OCC, L_FREE, L_MAX = 0.85, -0.4, 4.0


def _yaw(qz: np.ndarray, qw: np.ndarray) -> np.ndarray:
    return 2.0 * np.arctan2(qz, qw)


class ScanMatcher(Protocol):
    """What mapping needs of a scan matcher: the ``map ← odom`` correction it keeps, and a match."""

    map_from_odom: np.ndarray

    def correct(self, scan_odom_xy: np.ndarray, scan_odom_pose: tuple[float, float, float] | np.ndarray) -> np.ndarray:
        ...


#: a matcher on a map, anchored where the robot stands (map pose, odometry pose)
MatcherFactory = Callable[[OccupancyMap, tuple[float, float, float], tuple[float, float, float]], ScanMatcher]
#: scans placed by odometry alone before the first match (the map must hold walls to match to),
#: and how much the seen part of the map grows before the matcher is rebuilt on it
WARM_UP_SCANS, GROWTH = 5, 1.1
#: room the grid leaves around the odometry's extent for the corrections (m)
CORRECTION_ROOM_M = 1.0


def build_map(paths: list[Path], *, resolution_m: float = MAP_RESOLUTION_M, margin_m: float = 0.3, stride: int = 1,
              matcher: MatcherFactory | None = None,
              progress: Callable[[float], None] | None = None) -> OccupancyMap:
    """Map from the ``LaserScan`` and ``Odometry`` topics of one or more logs; with ``matcher``,
    each scan matched to the map so far (see the module docstring). ``progress`` is told the
    share of scans mapped."""
    st, ranges, a0, da, rmax, (ot, ox, oy, oth) = _read_drive(paths)
    idx = np.flatnonzero((st >= ot[0]) & (st <= ot[-1]))[::stride]
    if idx.size == 0:
        raise RoleError(f"{', '.join(map(str, paths))}: no scan falls within the odometry's time span")
    px, py, pth = np.interp(st[idx], ot, ox), np.interp(st[idx], ot, oy), np.interp(st[idx], ot, oth)
    beams = ranges.shape[1]
    rel = a0[idx, None] + da[idx, None] * np.arange(beams)[None, :]        # beam angles in the robot's frame
    r = ranges[idx]
    hit = np.isfinite(r) & (r > 0) & (r < rmax[idx, None])
    reach = np.where(hit, r, rmax[idx, None])
    ang = pth[:, None] + rel
    hx, hy = px[:, None] + reach * np.cos(ang), py[:, None] + reach * np.sin(ang)
    room = margin_m + (CORRECTION_ROOM_M if matcher is not None else 0.0)
    x0 = np.floor((min(hx.min(), px.min()) - room) / resolution_m) * resolution_m
    y0 = np.floor((min(hy.min(), py.min()) - room) / resolution_m) * resolution_m
    cols = int(np.ceil((max(hx.max(), px.max()) + room - x0) / resolution_m))
    rows = int(np.ceil((max(hy.max(), py.max()) + room - y0) / resolution_m))
    if rows * cols > MAX_CELLS:
        raise ConfigError(f"resolution {resolution_m} m: the map would have {rows}x{cols} cells; at most {MAX_CELLS} "
                          "— choose a coarser --resolution")
    logodds = np.zeros(rows * cols)
    seen = np.zeros(rows * cols, bool)

    def cells(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        c = np.clip(((x - x0) / resolution_m).astype(int), 0, cols - 1)
        rr = np.clip(((y - y0) / resolution_m).astype(int), 0, rows - 1)
        return rr * cols + c

    def grid() -> OccupancyMap:
        prob = 1.0 - 1.0 / (1.0 + np.exp(logodds))
        prob[~seen] = np.nan
        return OccupancyMap(prob.reshape(rows, cols), resolution_m, (float(x0), float(y0)))

    step = resolution_m / 2
    match: ScanMatcher | None = None
    built_on = 0                                    # the cells seen when the matcher's map was taken
    for k in range(len(idx)):                       # one scan at a time: all of its beams at once
        odom = (float(px[k]), float(py[k]), float(pth[k]))
        x, y, th = odom
        if matcher is not None and k >= WARM_UP_SCANS:
            if match is None or int(seen.sum()) > GROWTH * built_on:
                correction = match.map_from_odom if match is not None else np.zeros(3)
                here = compose(correction, odom)
                match = matcher(grid(), (float(here[0]), float(here[1]), float(here[2])), odom)
                built_on = int(seen.sum())
            try:
                match.correct(np.column_stack([hx[k][hit[k]], hy[k][hit[k]]]), odom)
            except ControlError:                     # no longer matching: odometry, with the last correction
                pass
            x, y, th = (float(v) for v in compose(match.map_from_odom, odom))
        a = th + rel[k]
        ex, ey = x + reach[k] * np.cos(a), y + reach[k] * np.sin(a)
        n = np.maximum(0, np.floor((reach[k] - resolution_m) / step).astype(int))
        t = np.arange(int(n.max()) + 1) * step
        valid = t[None, :] < (reach[k] - resolution_m)[:, None]
        fx = x + t[None, :] * np.cos(a)[:, None]
        fy = y + t[None, :] * np.sin(a)[:, None]
        free = np.unique(cells(fx[valid], fy[valid]))
        occ = np.unique(cells(ex[hit[k]], ey[hit[k]]))
        free = np.setdiff1d(free, occ, assume_unique=True)
        logodds[free] += L_FREE
        logodds[occ] += L_OCC
        seen[free] = True
        seen[occ] = True
        np.clip(logodds, -L_MAX, L_MAX, out=logodds)
        if progress is not None and k % 20 == 0:
            progress((k + 1) / len(idx))
    return grid()


def occupied_iou(built: OccupancyMap, truth: OccupancyMap) -> tuple[float, float, float]:
    """(IoU, recall, strict IoU) of occupied cells on the truth's grid, over the cells the built map
    saw; a cell matches where the other map has a wall within one cell (a wall's raster is one cell
    wide, and which of two cells a surface falls in is the ray's chance), the strict IoU cell by cell."""
    from scipy.ndimage import binary_dilation  # (scipy's morphology: the one-cell tolerance)

    rows, cols = truth.shape
    xs = truth.origin[0] + (np.arange(cols) + 0.5) * truth.resolution_m
    ys = truth.origin[1] + (np.arange(rows) + 0.5) * truth.resolution_m
    c = np.broadcast_to(np.floor((xs[None, :] - built.origin[0]) / built.resolution_m).astype(int), truth.shape)
    r = np.broadcast_to(np.floor((ys[:, None] - built.origin[1]) / built.resolution_m).astype(int), truth.shape)
    inside = (r >= 0) & (r < built.shape[0]) & (c >= 0) & (c < built.shape[1])
    p = np.full(truth.shape, np.nan)
    p[inside] = built.prob[r[inside], c[inside]]
    seen = np.isfinite(p)
    wall, mapped = truth.occupied & seen, (p > 0.65) & seen
    near_wall, near_mapped = binary_dilation(wall, np.ones((3, 3))), binary_dilation(mapped, np.ones((3, 3)))
    hits = int((mapped & near_wall).sum())                 # built wall cells a true wall explains
    found = int((wall & near_mapped).sum())                # true wall cells the built map has
    false, missed = int((mapped & ~near_wall).sum()), int((wall & ~near_mapped).sum())
    strict = int((mapped & wall).sum()) / max(int((mapped | wall).sum()), 1)
    return (hits + found) / 2 / max((hits + found) / 2 + false + missed, 1), found / max(int(wall.sum()), 1), strict


def _read_drive(paths: list[Path]) -> tuple[Any, ...]:
    """The scans (stamps, ranges, angle_min, angle_increment, range_max) and the odometry (stamps,
    x, y, unwrapped yaw, in time order) of the logs."""
    scans, odoms = [], []
    for p in paths:
        with open_log(p) as lf:
            scan_t = [n for n, t in lf.topics.items() if t.msgtype.endswith("LaserScan")]
            odom_t = [n for n, t in lf.topics.items() if t.msgtype.endswith("Odometry")]
            if not scan_t or not odom_t:
                have = ", ".join(f"{n} ({t.msgtype})" for n, t in sorted(lf.topics.items()))
                raise RoleError(f"{p}: mapping needs a LaserScan and an Odometry topic; topics present: {have}")
            data = lf.read([scan_t[0], odom_t[0]])
            s, o = data[scan_t[0]], data[odom_t[0]]
            # a scan is placed at the odometry of its own stamp: the recorder's clock lags the robot's
            # by the transport, and at 1 rad/s 50 ms is 3° of a scan turned against the map (matched to
            # the map so far, that would slide the map while the robot spins in place)
            hs, ho = s.header_ns(), o.header_ns()
            stamped = hs is not None and ho is not None and bool(hs.all() and ho.all())
            scans.append((hs if stamped else s.log_ns, s.fields(["ranges", "angle_min", "angle_increment", "range_max"])))
            odoms.append((ho if stamped else o.log_ns, o.fields(["pose.pose.position.x", "pose.pose.position.y",
                                                                 "pose.pose.orientation.z", "pose.pose.orientation.w"])))
    ot = np.concatenate([t for t, _ in odoms]).astype(float) / 1e9
    order = np.argsort(ot)
    ox = np.concatenate([f["pose.pose.position.x"] for _, f in odoms])[order]
    oy = np.concatenate([f["pose.pose.position.y"] for _, f in odoms])[order]
    oth = np.unwrap(_yaw(np.concatenate([f["pose.pose.orientation.z"] for _, f in odoms]),
                         np.concatenate([f["pose.pose.orientation.w"] for _, f in odoms]))[order])
    st = np.concatenate([t for t, _ in scans]).astype(float) / 1e9
    ranges = np.vstack([f["ranges"] for _, f in scans]).astype(float)
    a0 = np.concatenate([f["angle_min"] for _, f in scans])
    da = np.concatenate([f["angle_increment"] for _, f in scans])
    rmax = np.concatenate([f["range_max"] for _, f in scans])
    return st, ranges, a0, da, rmax, (ot[order], ox, oy, oth)
