"""Which operating regimes a fit's training rows and its held-out rows cover.

A model learns each regime (standing, driving straight, turning while driving, turning in
place) from the training rows only. Where the held-out runs spend a real share of their rows in
a regime the training runs barely show, the held-out score measures how the model extrapolates
into that regime more than how well it fits. In BorealTC's Husky drives, as ingest splits them,
the training rows stand for 698 of 58 147 rows (1.2 %) and the held-out rows for 3 777 of 24 976
(15 %, nearly all one drive parked): symbolic regression's formulas read a low speed as turning
in place (390 W, 17 % of the training rows) and predict that for a robot at rest (26 W), where
boosting's trees split on the wheel speeds. The fit reports each regime's shares, and a warning
names the regime and the way out.

The regimes come from the table's onset columns (:data:`~powerfit.core.columns.MOVING`,
:data:`~powerfit.core.columns.TURNING`; ingest derives them for every wheeled robot) and the
speed; a table without them (a drone's) gets no report.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from powerfit.core import columns as C

__all__ = ["REGIMES", "coverage", "coverage_warnings", "regime_of", "regimes"]

REGIMES = C.REGIMES

#: A regime is short on training rows where it holds at least this share of the held-out rows
#: and under a quarter of that share of the training rows.
VAL_SHARE = 0.05
TRAIN_RATIO = 0.25


def regimes(frame: pd.DataFrame) -> np.ndarray | None:
    """Each row's regime as an index into :data:`REGIMES`, -1 where a column is not finite; None
    without numeric onset columns and speed.

    The onset columns are 0..1 and reach 0.76 at a wheel's onset speed (0.02 m/s) and the onset
    yaw rate (0.05 rad/s), below the bundled robots' slowest deliberate motion and above their
    odometry's noise at rest: a half splits motion from standing. In place: the body's speed below
    a wheel's onset speed while it yaws."""
    cols = (C.MOVING, C.TURNING, C.V)
    if not all(c in frame and pd.api.types.is_numeric_dtype(frame[c]) for c in cols):
        return None
    moving, turning, v = (frame[c].to_numpy(float) for c in cols)
    return regime_of(moving, turning, v)


def regime_of(moving: Any, turning: Any, v: Any) -> np.ndarray:
    """The regime index (into :data:`REGIMES`) of motions given by their onset values and speed
    (numbers or arrays), -1 where one is not finite (see :func:`regimes`)."""
    moving, turning, v = (np.asarray(x, float) for x in (moving, turning, v))
    labels = np.select([moving < 0.5, turning < 0.5, np.abs(v) >= C.ONSET_SPEED_MPS], [0, 1, 2], default=3)
    out: np.ndarray = np.where(np.isfinite(moving) & np.isfinite(turning) & np.isfinite(v), labels, -1)
    return out


def coverage(labels: np.ndarray, train: np.ndarray) -> list[dict[str, Any]]:
    """Rows and shares of every regime in the training and the held-out rows (of those labelled)."""
    known = labels >= 0
    n_tr, n_va = max(1, int(np.sum(known & train))), max(1, int(np.sum(known & ~train)))
    out = []
    for k, name in enumerate(REGIMES):
        tr, va = int(np.sum((labels == k) & train)), int(np.sum((labels == k) & ~train))
        out.append({"regime": name, "train_rows": tr, "train_share": tr / n_tr, "val_rows": va, "val_share": va / n_va})
    return out


def coverage_warnings(cov: list[dict[str, Any]]) -> list[str]:
    """One line for each regime the held-out rows hold and the training rows barely show."""
    return [f"the held-out rows spend {r['val_share']:.1%} of their rows {r['regime']} ({r['val_rows']} rows), the "
            f"training rows {r['train_share']:.1%} ({r['train_rows']} rows): there the held-out scores measure how a "
            f"model extrapolates; hold out other runs (ingest --seed N) or add a training run that spends time "
            f"{r['regime']}"
            for r in cov if r["val_share"] >= VAL_SHARE and r["train_share"] < TRAIN_RATIO * r["val_share"]]
