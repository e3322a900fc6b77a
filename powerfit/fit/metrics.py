"""Goodness of fit, as Eureqa reported it plus MAPE, in physical units."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

__all__ = ["BENCH_POINTS", "metrics", "ns_per_point"]

#: Points an evaluation-cost figure is timed on: enough to amortise call overhead, few enough that
#: timing a slow baseline (gradient boosting: ~10 µs a point) does not eat the fit's time budget.
BENCH_POINTS = 20_000


def metrics(y: np.ndarray, pred: np.ndarray) -> dict[str, float]:
    """R², MSE, MAE, max abs error and MAPE (%) of ``pred`` against ``y``."""
    y, pred = np.asarray(y, float), np.asarray(pred, float)
    err = pred - y
    if not np.isfinite(err).all():
        return {"r2": float("-inf"), "mse": float("inf"), "mae": float("inf"), "max_error": float("inf"),
                "mape": float("inf")}
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    mse = float(np.mean(err**2))
    nz = np.abs(y) > 1e-12
    return {"r2": 1.0 - float(np.sum(err**2)) / ss_tot if ss_tot > 0 else float("nan"),
            "mse": mse, "mae": float(np.mean(np.abs(err))), "max_error": float(np.max(np.abs(err))),
            "mape": float(np.mean(np.abs(err[nz] / y[nz])) * 100) if nz.any() else float("nan")}


def ns_per_point(fn: Callable[[], object], n_points: int, repeat: int = 3) -> float:
    """Best-of-``repeat`` wall time of ``fn`` per point, in ns."""
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best / n_points * 1e9
