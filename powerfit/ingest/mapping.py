"""Occupancy-grid mapping from a recorded drive (thesis section 4.3: the map of the empty room).

Log-odds mapping with known poses: each scan is placed at the odometry pose interpolated at
its time; cells along each beam before the return get ``l_free``, the cell of the return gets
``l_occ`` (beams with no return clear up to ``range_max``); log-odds are clamped to ±4 and turned
into p(occupied). Cells never observed stay unknown.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from powerfit.core.errors import ConfigError, RoleError
from powerfit.core.maps import MAP_RESOLUTION_M, MAX_CELLS, OccupancyMap
from powerfit.ingest import open_log

__all__ = ["L_FREE", "L_OCC", "build_map"]

L_OCC, L_FREE, L_MAX = 0.85, -0.4, 4.0


def _yaw(qz: np.ndarray, qw: np.ndarray) -> np.ndarray:
    return 2.0 * np.arctan2(qz, qw)


def build_map(paths: list[Path], *, resolution_m: float = MAP_RESOLUTION_M, margin_m: float = 0.3, stride: int = 1) -> OccupancyMap:
    """Map from the ``LaserScan`` and ``Odometry`` topics of one or more logs."""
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
            scans.append((s.log_ns, s.fields(["ranges", "angle_min", "angle_increment", "range_max"])))
            odoms.append((o.log_ns, o.fields(["pose.pose.position.x", "pose.pose.position.y",
                                               "pose.pose.orientation.z", "pose.pose.orientation.w"])))
    ot = np.concatenate([t for t, _ in odoms]).astype(float) / 1e9
    order = np.argsort(ot)
    ox = np.concatenate([f["pose.pose.position.x"] for _, f in odoms])[order]
    oy = np.concatenate([f["pose.pose.position.y"] for _, f in odoms])[order]
    oth = np.unwrap(_yaw(np.concatenate([f["pose.pose.orientation.z"] for _, f in odoms]),
                         np.concatenate([f["pose.pose.orientation.w"] for _, f in odoms]))[order])
    ot = ot[order]
    st = np.concatenate([t for t, _ in scans]).astype(float) / 1e9
    ranges = np.vstack([f["ranges"] for _, f in scans]).astype(float)
    a0 = np.concatenate([f["angle_min"] for _, f in scans])
    da = np.concatenate([f["angle_increment"] for _, f in scans])
    rmax = np.concatenate([f["range_max"] for _, f in scans])
    idx = np.flatnonzero((st >= ot[0]) & (st <= ot[-1]))[::stride]
    if idx.size == 0:
        raise RoleError(f"{', '.join(map(str, paths))}: no scan falls within the odometry's time span")
    px, py, pth = np.interp(st[idx], ot, ox), np.interp(st[idx], ot, oy), np.interp(st[idx], ot, oth)
    beams = ranges.shape[1]
    ang = pth[:, None] + a0[idx, None] + da[idx, None] * np.arange(beams)[None, :]
    r = ranges[idx]
    hit = np.isfinite(r) & (r > 0) & (r < rmax[idx, None])
    reach = np.where(hit, r, rmax[idx, None])
    hx, hy = px[:, None] + reach * np.cos(ang), py[:, None] + reach * np.sin(ang)
    x0 = np.floor((min(hx.min(), px.min()) - margin_m) / resolution_m) * resolution_m
    y0 = np.floor((min(hy.min(), py.min()) - margin_m) / resolution_m) * resolution_m
    cols = int(np.ceil((max(hx.max(), px.max()) + margin_m - x0) / resolution_m))
    rows = int(np.ceil((max(hy.max(), py.max()) + margin_m - y0) / resolution_m))
    if rows * cols > MAX_CELLS:
        raise ConfigError(f"resolution {resolution_m} m: the map would have {rows}x{cols} cells; at most {MAX_CELLS} "
                          "— choose a coarser --resolution")
    logodds = np.zeros(rows * cols)
    seen = np.zeros(rows * cols, bool)

    def cells(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        c = np.clip(((x - x0) / resolution_m).astype(int), 0, cols - 1)
        rr = np.clip(((y - y0) / resolution_m).astype(int), 0, rows - 1)
        return rr * cols + c

    step = resolution_m / 2
    for k in range(len(idx)):                       # one scan at a time: all of its beams at once
        n = np.maximum(0, np.floor((reach[k] - resolution_m) / step).astype(int))
        t = np.arange(int(n.max()) + 1) * step
        valid = t[None, :] < (reach[k] - resolution_m)[:, None]
        fx = px[k] + t[None, :] * np.cos(ang[k])[:, None]
        fy = py[k] + t[None, :] * np.sin(ang[k])[:, None]
        free = np.unique(cells(fx[valid], fy[valid]))
        occ = np.unique(cells(hx[k][hit[k]], hy[k][hit[k]]))
        free = np.setdiff1d(free, occ, assume_unique=True)
        logodds[free] += L_FREE
        logodds[occ] += L_OCC
        seen[free] = True
        seen[occ] = True
        np.clip(logodds, -L_MAX, L_MAX, out=logodds)
    prob = 1.0 - 1.0 / (1.0 + np.exp(logodds))
    prob[~seen] = np.nan
    return OccupancyMap(prob.reshape(rows, cols), resolution_m, (float(x0), float(y0)))
