"""Put streams of different rates onto one even time grid.

* Continuous signals denser than the grid are **bin-averaged**: the running integral of the
  (piecewise-linear) signal is differenced over each grid cell, so ∫y dt is preserved
  exactly over the covered span — the energy integral survives resampling. Signals sparser
  than the grid are linearly interpolated.
* Commands are held (zero-order hold): a command stays in force until the next one.
* No value is interpolated across a gap longer than ``max_gap_s``: the run is split into
  segments there.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from powerfit.core.errors import IngestError

__all__ = ["Series", "clean", "find_segments", "grid_for", "resample_hold", "resample_mean"]


@dataclass(frozen=True, slots=True)
class Series:
    """Samples of one signal: times (s, float64, increasing) and values (N,) or (N, k)."""

    t: np.ndarray
    y: np.ndarray

    @property
    def period_s(self) -> float:
        return float(np.median(np.diff(self.t))) if self.t.size > 1 else np.inf


#: Stamps a little out of order are sorted; a jump back by more than this is a second recording.
BACKWARD_JUMP_S = 1.0


def clean(t: np.ndarray, y: np.ndarray, name: str, warnings: list[str]) -> Series:
    """Drop non-finite rows (counted), sort stamps a little out of order (warned), refuse a clock
    that jumps back (two recordings in one stream), average duplicates."""
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    finite = np.isfinite(t) & (np.isfinite(y) if y.ndim == 1 else np.isfinite(y).all(axis=1))
    bad = int((~finite).sum())
    if bad:
        warnings.append(f"{name}: dropped {bad} of {t.size} samples with NaN/inf values")
        t, y = t[finite], y[finite]
    if t.size > 1 and np.any(np.diff(t) < 0):
        steps = np.diff(t)
        k = int(np.argmin(steps))
        if -steps[k] > BACKWARD_JUMP_S:
            raise IngestError(f"{name}: the clock jumps back {-steps[k]:.3g} s (from {t[k]:.3f} to {t[k + 1]:.3f} s): "
                              "two recordings in one stream — split it into one file per recording")
        back = int((steps < 0).sum())
        warnings.append(f"{name}: {back} time stamps went backwards; samples were sorted by time")
        order = np.argsort(t, kind="stable")
        t, y = t[order], y[order]
    if t.size > 1 and np.any(np.diff(t) == 0):
        uniq, inv, counts = np.unique(t, return_inverse=True, return_counts=True)
        dup = int(t.size - uniq.size)
        warnings.append(f"{name}: {dup} duplicate time stamps collapsed (values averaged)")
        sums = np.zeros((uniq.size, *y.shape[1:]))
        np.add.at(sums, inv, y)
        y = sums / counts.reshape(-1, *([1] * (y.ndim - 1)))
        t = uniq
    return Series(t, y)


def find_segments(streams: Sequence[Series], start: float, end: float,
                  max_gap_s: float) -> list[tuple[float, float]]:
    """Intervals within [start, end] where no stream has a gap longer than ``max_gap_s``."""
    cuts: list[tuple[float, float]] = []
    for s in streams:
        t = s.t[(s.t >= start - max_gap_s) & (s.t <= end + max_gap_s)]
        if t.size == 0:
            return []
        edges = np.concatenate([[start], t, [end]]) if t[0] > start or t[-1] < end else t
        gaps = np.flatnonzero(np.diff(edges) > max_gap_s)
        cuts.extend((float(edges[g]), float(edges[g + 1])) for g in gaps)
    cuts.sort()
    segs, cur = [], start
    for a, b in cuts:
        if a > cur:
            segs.append((cur, a))
        cur = max(cur, b)
    if end > cur:
        segs.append((cur, end))
    return segs


def grid_for(a: float, b: float, rate_hz: float) -> np.ndarray:
    """Grid instants k/rate inside [a + dt/2, b − dt/2], so each cell lies inside [a, b]."""
    dt = 1.0 / rate_hz
    k0 = int(np.ceil((a + dt / 2) * rate_hz - 1e-9))
    k1 = int(np.floor((b - dt / 2) * rate_hz + 1e-9))
    return np.arange(k0, k1 + 1) / rate_hz if k1 >= k0 else np.zeros(0)


def _cumint(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    inc = 0.5 * (y[1:] + y[:-1]) * np.diff(t).reshape(-1, *([1] * (y.ndim - 1)))
    return np.concatenate([np.zeros((1, *y.shape[1:])), np.cumsum(inc, axis=0)])


def _interp(x: np.ndarray, t: np.ndarray, y: np.ndarray) -> np.ndarray:
    if y.ndim == 1:
        return np.interp(x, t, y)
    return np.column_stack([np.interp(x, t, y[:, k]) for k in range(y.shape[1])])


def resample_mean(s: Series, grid: np.ndarray, rate_hz: float) -> np.ndarray:
    """Value of ``s`` on ``grid``: cell means when ``s`` is denser than the grid, else interpolation."""
    if grid.size == 0:
        return np.zeros((0, *s.y.shape[1:]))
    dt = 1.0 / rate_hz
    if s.t.size < 2 or s.period_s > dt:
        return _interp(grid, s.t, s.y)
    c = _cumint(s.t, s.y)
    lo = np.clip(grid - dt / 2, s.t[0], s.t[-1])
    hi = np.clip(grid + dt / 2, s.t[0], s.t[-1])
    width = (hi - lo).reshape(-1, *([1] * (s.y.ndim - 1)))
    mean = (_interp(hi, s.t, c) - _interp(lo, s.t, c)) / np.where(width > 0, width, 1.0)
    return np.where(width > 0, mean, _interp(grid, s.t, s.y))


def resample_hold(s: Series, grid: np.ndarray, before: float = 0.0) -> np.ndarray:
    """Zero-order hold: the last sample at or before each grid instant (``before`` if none)."""
    i = np.searchsorted(s.t, grid, side="right") - 1
    out = s.y[np.clip(i, 0, max(s.t.size - 1, 0))] if s.t.size else np.full(grid.shape, before)
    return np.where((i >= 0).reshape(-1, *([1] * (out.ndim - 1))), out, before)
