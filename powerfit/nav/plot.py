"""Map, reference path and (later) driven paths as a PNG a person can open."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from powerfit._plot import figure, save_png
from powerfit.maps import OccupancyMap

__all__ = ["plot_plan"]


def plot_plan(m: OccupancyMap, inflated: np.ndarray, path: np.ndarray, start: tuple[float, float],
              goal: tuple[float, float], out: Path | str, *, title: str = "", force: bool = False) -> None:
    fig, ax = figure(figsize=(7, 7))
    img = np.where(m.occupied, 0.0, np.where(inflated, 0.55, 1.0))
    img = np.where(np.isnan(m.prob), 0.8, img)
    x0, x1, y0, y1 = m.extent
    ax.imshow(img, origin="lower", extent=(x0, x1, y0, y1), cmap="gray", vmin=0, vmax=1, interpolation="nearest")
    ax.plot(path[:, 0], path[:, 1], "-", color="tab:blue", lw=2, label="reference path")
    ax.plot(*start, "o", color="tab:green", ms=9, label="start")
    ax.plot(*goal, "*", color="tab:red", ms=14, label="goal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title or "reference path (grey: inflated obstacles)", fontsize=9)
    save_png(fig, out, force=force)
