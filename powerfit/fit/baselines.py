"""Reference models on the same data and metrics: where does an expression stand?

Linear regression, polynomial ridge (degree 2 and 3), a small neural network and gradient
boosting (scikit-learn). The thesis argued an expression beats a network for control: the
report shows each one's accuracy and evaluation cost side by side.
"""

from __future__ import annotations

import contextlib
import functools
import time
from typing import Any

import numpy as np

from powerfit.core.signals import StopFlag
from powerfit.fit.metrics import BENCH_POINTS, metrics, ns_per_point

__all__ = ["MAX_TRAIN_ROWS", "fit_baselines"]

#: Baselines train on at most this many rows (a seeded sample): their cost grows with the rows,
#: and it comes out of the fit's time limit (MLP and boosting: ~2.5 s on 4,000 rows).
MAX_TRAIN_ROWS = 20_000


def fit_baselines(Xtr: np.ndarray, ytr: np.ndarray, Xva: np.ndarray, yva: np.ndarray, seed: int,
                  budget_s: float = float("inf"), stop: StopFlag | None = None,
                  groups: dict[str, np.ndarray] | None = None) -> tuple[list[dict[str, Any]], list[str]]:
    """Fit each baseline on normalised inputs; metrics in the target's units. Cheapest first (the
    linear ones, then boosting, then the MLP, which costs 10-50 times boosting's time); once
    ``budget_s`` (wall clock) is spent, or ``stop`` has recorded a signal (scikit-learn's MLP
    catches Ctrl-C and returns early), the rest are skipped: (fitted, names skipped). ``groups``:
    masks of the validation rows (a terrain's) each baseline is also scored on (``val_by``)."""
    import warnings

    with stop.deferred() if stop is not None else contextlib.nullcontext():   # an import cut half-way breaks the next
        from sklearn.ensemble import HistGradientBoostingRegressor
        from sklearn.exceptions import ConvergenceWarning
        from sklearn.linear_model import LinearRegression, Ridge
        from sklearn.neural_network import MLPRegressor
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import PolynomialFeatures, StandardScaler
        from threadpoolctl import threadpool_limits

    models = {
        "linear regression": LinearRegression(),
        "polynomial ridge (degree 2)": make_pipeline(PolynomialFeatures(2), StandardScaler(), Ridge(alpha=1e-3)),
        "polynomial ridge (degree 3)": make_pipeline(PolynomialFeatures(3), StandardScaler(), Ridge(alpha=1e-3)),
        "gradient boosting": HistGradientBoostingRegressor(max_iter=200, random_state=seed),
        "neural network (MLP 32-32)": make_pipeline(StandardScaler(), MLPRegressor(hidden_layer_sizes=(32, 32), max_iter=300, early_stopping=True,
                                                                                   random_state=seed)),
    }
    rows = Xtr.shape[0]
    if rows > MAX_TRAIN_ROWS:
        keep = np.sort(np.random.default_rng(seed).choice(rows, MAX_TRAIN_ROWS, replace=False))
        Xtr, ytr = Xtr[keep], ytr[keep]
    bench = np.tile(Xva, (max(1, BENCH_POINTS // max(1, len(Xva))), 1))[:BENCH_POINTS]
    out: list[dict[str, Any]] = []
    skipped: list[str] = []
    t0 = time.perf_counter()
    for name, model in models.items():
        t = time.perf_counter()
        if t - t0 >= budget_s or (stop is not None and stop.raised):
            skipped.append(name)
            continue
        # one thread: boosting's OpenMP threads spin against each other on a loaded machine (a 0.1 s
        # fit took 145 s at a load of 3 on 2 cores), and the baselines' rows are few
        with warnings.catch_warnings(), threadpool_limits(limits=1):
            warnings.simplefilter("ignore", ConvergenceWarning)
            warnings.filterwarnings("ignore", message="Training interrupted by user")   # the MLP, on Ctrl-C
            model.fit(Xtr, ytr)
        pred = model.predict(Xva)
        out.append({"name": name, "seconds": round(time.perf_counter() - t, 3), "train_rows": int(Xtr.shape[0]),
                    "train": metrics(ytr, model.predict(Xtr)), "val": metrics(yva, pred),
                    "eval_ns_per_point": ns_per_point(functools.partial(model.predict, bench), len(bench), repeat=2)})
        if groups:
            out[-1]["val_by"] = {k: metrics(yva[m], pred[m]) for k, m in groups.items() if m.sum() >= 3}
    return out, skipped
