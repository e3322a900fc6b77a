"""Where the robot is on the map: each lidar scan matched against the occupancy map, fused with
odometry, as the ``map → odom`` correction that AMCL or slam_toolbox publish for Nav2.

Why a scan matcher and not a particle filter: AMCL's particles buy global localisation and a
multimodal belief. powerfit always knows the initial pose (``--start`` or the world's start)
and corrects at every scan (5 Hz), so the belief stays unimodal and near the truth; the maximum
a-posteriori pose is then found directly, in well under a millisecond, by Gauss–Newton on the
likelihood-field sensor model (Thrun, Burgard, Fox, *Probabilistic Robotics* §6.4 — AMCL's
``likelihood_field`` model; the matcher of Hector SLAM, Kohlbrecher et al. 2011) with the
odometry prediction as the prior. Degenerate geometry (a straight corridor) leaves the
unconstrained direction to odometry, as the prior's information says it should.

The field is a *signed* distance (scipy's exact Euclidean distance transform, sampled bilinearly
with ``scipy.ndimage.map_coordinates``), zero at the centres of the occupied cells on a wall's
edge and negative deeper in, so that a return pushed into a wall is pulled back out. Returns more than
``outlier_m`` from any mapped obstacle are not used for the match — they are what the map does
not explain (a hidden or moving obstacle) — and :meth:`ScanLocalizer.unexplained` hands them to
the obstacle term.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from powerfit.core.bounds import bounded, check_bounds
from powerfit.core.errors import ControlError
from powerfit.core.maps import OccupancyMap
from powerfit.core.poses import compose, invert, wrap

__all__ = ["Localization", "LocalizerSettings", "LostError", "ScanLocalizer"]


class Localization(StrEnum):
    """Which pose the planner, the NMPC and the goal check use."""

    scan = "scan"      # powerfit's scan matcher on the known map, fused with odometry
    tf = "tf"          # ROS: the map -> odom transform a localizer (AMCL, slam_toolbox) publishes on /tf
    odom = "odom"      # the robot's odometry alone (drifts)


class LostError(ControlError):
    """The scans stopped matching the map: the localizer no longer knows where the robot is."""


@dataclass(frozen=True, slots=True)
class LocalizerSettings:
    range_sigma_m: float = bounded(0.03, 0.0, 1.0, "m", lo_open=True)     # a return's distance to the mapped wall: lidar noise + map raster
    outlier_m: float = bounded(0.15, 0.0, 10.0, "m", lo_open=True)        # farther from any mapped obstacle: not the map's, not matched
    inlier_m: float = bounded(0.05, 0.0, 10.0, "m", lo_open=True)         # within this of a wall after the match: counts for the confidence
    odom_sigma_m: float = bounded(0.01, 0.0, 10.0, "m", lo_open=True)     # prior between scans: 1 cm + 5 % of the distance driven
    odom_sigma_frac: float = bounded(0.05, 0.0, 10.0)
    odom_sigma_rad: float = bounded(0.01, 0.0, 3.15, "rad", lo_open=True)  # 0.01 rad + 5 % of the turn
    min_confidence: float = bounded(0.3, 0.0, 1.0)         # fraction of returns that match the map
    lost_scans: int = bounded(5, 1, 10_000, whole=True)    # this many scans in a row below it: lost
    min_returns: int = bounded(10, 3, 100_000, whole=True)   # fewer usable returns: odometry alone for this scan
    min_explained: float = bounded(0.2, 0.0, 1.0)          # fewer returns near the map than this share: not evidence either way
    iterations: int = bounded(12, 1, 1000, whole=True)
    max_points: int = bounded(360, 3, 100_000, whole=True)   # returns used per scan (evenly subsampled above this)

    def __post_init__(self) -> None:
        check_bounds(self)


class ScanLocalizer:
    """Keeps ``map ← odom``; :meth:`correct` updates it from a scan, :meth:`pose` maps an
    odometry pose onto the map."""

    def __init__(self, known: OccupancyMap, initial_pose: tuple[float, float, float],
                 odom_pose: tuple[float, float, float] | None = None,
                 settings: LocalizerSettings | None = None) -> None:
        from scipy.ndimage import distance_transform_edt

        self.s = settings or LocalizerSettings()
        occ = known.occupied
        res = known.resolution_m
        # signed distance, zero at the centres of the occupied cells on a wall's edge (where, on
        # average, the surface that made them occupied lies), positive in free space
        out = distance_transform_edt(~occ) * res if occ.any() else np.full(occ.shape, 1e3)
        inside = distance_transform_edt(occ) * res - res
        self._field = np.where(occ, -inside, out).astype(np.float64)
        gy, gx = np.gradient(self._field, res)
        self._grad = (gx, gy)
        self._res, self._origin = res, np.asarray(known.origin[:2], float)
        self._shape = occ.shape
        self.initial_pose = np.asarray(initial_pose, float)
        self.map_from_odom = np.zeros(3)
        self.anchored = False
        if odom_pose is not None:
            self.anchor(odom_pose)
        self._last_scan_odom: np.ndarray | None = None
        self.confidence = 1.0
        self._low = self._unexplained = 0
        self._since_m = 0.0            # odometry distance since the last scan the map confirmed
        self.scans = 0
        self.ms: list[float] = []

    def anchor(self, odom_pose: tuple[float, float, float] | np.ndarray) -> None:
        """The robot stands at the initial pose, and its odometry says ``odom_pose``."""
        self.map_from_odom = compose(self.initial_pose, invert(odom_pose))
        self.anchored = True

    # -- the field -------------------------------------------------------------------------
    def _lookup(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        from scipy.ndimage import map_coordinates

        q = (pts - self._origin) / self._res - 0.5           # cell-centre coordinates (col, row)
        coords = np.vstack([q[:, 1], q[:, 0]])
        inside = ((q[:, 0] >= 0) & (q[:, 0] <= self._shape[1] - 1) & (q[:, 1] >= 0)
                  & (q[:, 1] <= self._shape[0] - 1))
        d = map_coordinates(self._field, coords, order=1, mode="nearest")
        gx = map_coordinates(self._grad[0], coords, order=1, mode="nearest")
        gy = map_coordinates(self._grad[1], coords, order=1, mode="nearest")
        return d, gx, gy, inside

    def distance(self, pts: np.ndarray) -> np.ndarray:
        """Signed distance (m) of map points to the nearest mapped obstacle's edge."""
        from scipy.ndimage import map_coordinates

        q = (np.asarray(pts, float).reshape(-1, 2) - self._origin) / self._res - 0.5
        return np.asarray(map_coordinates(self._field, np.vstack([q[:, 1], q[:, 0]]), order=1, mode="nearest"), float)

    # -- estimation ------------------------------------------------------------------------
    def pose(self, odom_pose: tuple[float, float, float] | np.ndarray) -> np.ndarray:
        """The map pose of an odometry pose."""
        return compose(self.map_from_odom, odom_pose)

    def to_map(self, odom_xy: np.ndarray) -> np.ndarray:
        """Points given in the odometry frame, on the map."""
        t = self.map_from_odom
        c, s = math.cos(t[2]), math.sin(t[2])
        return np.asarray(odom_xy @ np.array([[c, s], [-s, c]]) + t[:2], float)

    def unexplained(self, map_xy: np.ndarray) -> np.ndarray:
        """The returns (map frame) the map does not explain: farther than ``outlier_m`` from it."""
        if map_xy.size == 0:
            return map_xy
        return map_xy[self.distance(map_xy) > self.s.outlier_m]

    def correct(self, scan_odom_xy: np.ndarray, scan_odom_pose: tuple[float, float, float] | np.ndarray) -> np.ndarray:
        """Match one scan (its returns in the odometry frame, projected from ``scan_odom_pose``);
        returns the map pose at the scan. Raises :class:`LostError` when the scans have stopped
        matching the map for ``lost_scans`` scans in a row."""
        t0 = time.perf_counter()
        s = self.s
        so = np.asarray(scan_odom_pose, float)
        c, sn = math.cos(so[2]), math.sin(so[2])
        body = (scan_odom_xy - so[:2]) @ np.array([[c, -sn], [sn, c]])      # R(-θ)(p - t), row-wise
        if len(body) > s.max_points:
            body = body[np.linspace(0, len(body) - 1, s.max_points).astype(int)]
        prior = self.pose(so)
        if self._last_scan_odom is None:
            step = np.zeros(3)
        else:
            step = compose(invert(self._last_scan_odom), so)
        self._last_scan_odom = so
        # the prior's uncertainty grows with the distance driven since the map last confirmed the
        # pose (open ground, where the walls are out of the lidar's range, leaves odometry alone),
        # and so does the gate a return must fall in to be matched to a wall: returns off by the
        # drift are the same walls, not a mismatch
        self._since_m += float(np.hypot(step[0], step[1]))
        sig_xy = s.odom_sigma_m + s.odom_sigma_frac * self._since_m
        sig_th = s.odom_sigma_rad + s.odom_sigma_frac * abs(float(step[2]))
        info_prior = np.diag([1 / sig_xy**2, 1 / sig_xy**2, 1 / sig_th**2])
        gate = max(s.outlier_m, 3.0 * sig_xy)
        x = prior.copy()
        w_r = 1.0 / s.range_sigma_m**2
        used = np.zeros(len(body), bool)
        for _ in range(s.iterations):
            cth, sth = math.cos(x[2]), math.sin(x[2])
            pts = body @ np.array([[cth, sth], [-sth, cth]]) + x[:2]
            d, gx, gy, inside = self._lookup(pts)
            used = inside & (np.abs(d) < gate)
            if used.sum() < s.min_returns:
                break
            # Huber weights: a return half the outlier distance away counts less than one on the wall
            k = s.range_sigma_m
            wt = np.where(np.abs(d) <= k, 1.0, k / np.maximum(np.abs(d), 1e-12)) * used
            dth_x = -sth * body[:, 0] - cth * body[:, 1]       # ∂(R p)/∂θ
            dth_y = cth * body[:, 0] - sth * body[:, 1]
            J = np.column_stack([gx, gy, gx * dth_x + gy * dth_y])
            H = (J * (wt * w_r)[:, None]).T @ J + info_prior
            dp = x - prior
            dp[2] = wrap(dp[2])
            g = J.T @ (wt * w_r * d) + info_prior @ dp
            delta = np.linalg.solve(H, -g)
            x = x + delta
            x[2] = wrap(x[2])
            if abs(delta[0]) + abs(delta[1]) < 5e-4 and abs(delta[2]) < 5e-4:   # 0.5 mm, 0.5 mrad: well inside the lidar noise
                break
        cth, sth = math.cos(x[2]), math.sin(x[2])
        pts = body @ np.array([[cth, sth], [-sth, cth]]) + x[:2]
        d = np.abs(self.distance(pts))
        n = len(body)
        near = int((d < gate).sum())
        # confidence: of the returns near a mapped wall, the share that lies on it; returns far from
        # every wall are an unmapped obstacle (or a lost robot), told apart below by how long it lasts
        self.confidence = float((d < s.inlier_m).sum() / near) if near else 0.0
        evidence = near >= max(s.min_returns, s.min_explained * n)
        if evidence and self.confidence >= s.min_confidence:
            self._low = self._unexplained = 0
            self._since_m = 0.0
            self.map_from_odom = compose(x, invert(so))
        else:
            x = prior
            if evidence:
                self._low += 1
            elif n >= s.min_returns:        # the map explains almost nothing the lidar sees
                self._unexplained += 1
        self.scans += 1
        self.ms.append((time.perf_counter() - t0) * 1e3)
        if self._low >= s.lost_scans:
            raise LostError(f"localization lost: {self._low} scans in a row matched the map at "
                            f"{100 * self.confidence:.0f}% (at least {100 * s.min_confidence:.0f}% needed) near "
                            f"({prior[0]:.2f}, {prior[1]:.2f}) — check the map, the start pose (--start) and the lidar")
        if self._unexplained >= 3 * s.lost_scans:
            raise LostError(f"localization lost: for {self._unexplained} scans in a row the map explained less than "
                            f"{100 * s.min_explained:.0f}% of the lidar's returns near ({prior[0]:.2f}, {prior[1]:.2f}); "
                            "is this the right map, and the right start pose (--start)?")
        return x
