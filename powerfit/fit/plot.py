"""Fit figures: the Pareto front, predicted vs measured power (thesis fig. 3.9–3.11), residuals."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from powerfit.core import columns as C
from powerfit.core.plotting import figure, save_png
from powerfit.core.table import Table
from powerfit.model.modelfile import model_from_dict

__all__ = ["plot_fit"]


def plot_fit(doc: dict[str, Any], table: Table, path: Path | str, *, force: bool = False) -> None:
    model = model_from_dict(doc)
    f = table.frame
    fig, axes = figure(3, 1, figsize=(11, 10), gridspec_kw={"height_ratios": [1.1, 1.3, 0.8]}, layout="constrained")
    ax = axes[0]
    comp = np.array([m["complexity"] for m in doc["front"]])
    mse = np.array([m["val"]["mse"] for m in doc["front"]])
    safe = np.array([m["safety"]["safe"] for m in doc["front"]])
    ax.semilogy(comp[safe], mse[safe], "o-", color="tab:blue", label="front (safe)")
    if (~safe).any():
        ax.semilogy(comp[~safe], mse[~safe], "x", color="tab:red", ms=9, label="unsafe for a controller")
    if doc.get("selected") is not None:
        k = doc["selected"]
        ax.semilogy([comp[k]], [mse[k]], "*", color="gold", ms=18, mec="k", label=f"selected (complexity {comp[k]})")
    for b, ls in zip(doc.get("baselines", []), ["--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1))], strict=False):
        ax.axhline(b["val"]["mse"], ls=ls, lw=0.9, color="grey", label=f"{b['name']}")
    ax.set_xlabel("complexity")
    ax.set_ylabel("validation MSE [W²]")
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(f"Pareto front ({doc['engine']['name']} {doc['engine']['version']}, {doc['search']['seconds']:.0f} s)",
                 fontsize=9)
    val = f[f[C.SPLIT] == "val"] if C.SPLIT in f else f
    cols = {c: val[c].to_numpy(float) for c in model.inputs}
    ok = np.isfinite(np.column_stack(list(cols.values()))).all(axis=1) if cols else np.ones(len(val), bool)
    y = val[doc["target"]["name"]].to_numpy(float)
    t = val[C.T].to_numpy(float) if C.T in val else np.arange(len(val), dtype=float)
    ax = axes[1]
    if doc.get("selected") is not None and ok.any():
        pred = model.predict({c: v[ok] for c, v in cols.items()})
        seg = val[C.SEGMENT].to_numpy()[ok] if C.SEGMENT in val else np.zeros(ok.sum())
        tt, yy = t[ok], y[ok]
        brk = np.flatnonzero((np.diff(tt) > 1.5 * np.median(np.diff(tt))) | (np.diff(seg) != 0)) + 1
        x = np.arange(tt.size)
        ax.plot(np.insert(x, brk, -1).astype(float), np.insert(yy, brk, np.nan), lw=0.6, color="grey", label="measured")
        ax.plot(np.insert(x, brk, -1).astype(float), np.insert(pred, brk, np.nan), lw=0.9, color="tab:blue", label="predicted")
        ax.set_xlim(0, x.size)
        ax.set_xlabel("validation samples (blocks joined)")
        ax.set_ylabel(f"{doc['target']['name']} [{doc['target']['unit']}]")
        m = doc["front"][doc["selected"]]["val"]
        ax.set_title(f"validation: R² {m['r2']:.3f}, MAPE {m['mape']:.2f} %, max error {m['max_error']:.2f}", fontsize=9)
        ax.legend(fontsize=8)
        axes[2].hist(pred - yy, bins=60, color="tab:blue", alpha=0.8)
        axes[2].set_xlabel(f"residual (predicted − measured) [{doc['target']['unit']}]")
        axes[2].set_ylabel("rows")
    else:
        ax.text(0.5, 0.5, "no expression selected", ha="center", transform=ax.transAxes)
    save_png(fig, path, force=force)
