"""Map, reference path and (later) driven paths as a PNG a person can open."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from powerfit.core.maps import OccupancyMap
from powerfit.core.plotting import figure, save_png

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


def plot_run(world_map: OccupancyMap, inflated: np.ndarray, path: np.ndarray, log, goal, out_dir: Path, *,
             true_xy: np.ndarray | None = None, hidden: np.ndarray | None = None, title: str = "",
             replanned: list[np.ndarray] | None = None, force: bool = False) -> list[Path]:
    """Map + reference + driven path (thesis fig. 4.15–4.16) and position/velocity/cost over time (fig. 4.17)."""
    out_dir = Path(out_dir)
    fig, ax = figure(figsize=(7, 7))
    img = np.where(world_map.occupied, 0.0, np.where(inflated, 0.6, 1.0))
    x0, x1, y0, y1 = world_map.extent
    ax.imshow(img, origin="lower", extent=(x0, x1, y0, y1), cmap="gray", vmin=0, vmax=1, interpolation="nearest")
    if hidden is not None and hidden.shape == img.shape and hidden.any():
        ax.imshow(np.ma.masked_where(~hidden, np.zeros(hidden.shape)), origin="lower", extent=(x0, x1, y0, y1),
                  cmap="autumn", vmin=0, vmax=1, alpha=0.8, interpolation="nearest")    # autumn(0) is red
        ax.plot([], [], "s", color="red", label="obstacle hidden at the start")
    ax.plot(path[:, 0], path[:, 1], "--", color="tab:blue", lw=1.5, label="reference path (RRT*)")
    for i, q in enumerate(replanned or []):
        ax.plot(q[:, 0], q[:, 1], "-.", color="tab:purple", lw=1.2, label="replanned path (RRT*)" if i == 0 else None)
    ax.plot(log["x"], log["y"], "-", color="tab:orange", lw=2, label="driven (odometry)")
    if true_xy is not None:
        ax.plot(true_xy[:, 0], true_xy[:, 1], ":", color="k", lw=1, label="driven (true)")
    act = log["oa_active"].to_numpy(bool)
    ax.plot(log["x"][act], log["y"][act], ".", color="tab:red", ms=4, label="potential field active")
    ax.plot(*goal, "*", color="tab:red", ms=14)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(title, fontsize=9)
    p1 = out_dir / "path.png"
    save_png(fig, p1, force=force)
    fig, axes = figure(3, 1, figsize=(10, 8), sharex=True, layout="constrained")
    t = log["t_s"]
    axes[0].plot(t, log["x"], label="x")
    axes[0].plot(t, log["y"], label="y")
    axes[0].set_ylabel("position [m]")
    axes[0].legend(fontsize=8)
    axes[1].plot(t, log["v_mps"], label="v [m/s]")
    axes[1].plot(t, log["omega_radps"], label="ω [rad/s]")
    axes[1].set_ylabel("command")
    axes[1].legend(fontsize=8)
    axes[2].plot(t, log["cost"], label="total cost")
    axes[2].plot(t, log["cost_obstacle"], label="obstacle term (J_OA)")
    ax2 = axes[2].twinx()
    ax2.plot(t, log["power_true_w"], color="tab:green", lw=0.8, label="true power [W]")
    ax2.set_ylabel("power [W]")
    axes[2].set_ylabel("NMPC cost")
    axes[2].set_xlabel("t [s]")
    axes[2].legend(fontsize=8, loc="upper left")
    p2 = out_dir / "timeseries.png"
    save_png(fig, p2, force=force)
    return [p1, p2]
