"""A plan, a run's path and its time series as PNGs a person can open; on a terrain map the
ground's classes are drawn under the paths, with a legend."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from powerfit.core.maps import OccupancyMap
from powerfit.core.plotting import figure, save_png

__all__ = ["TERRAIN_COLOURS", "draw_map", "plot_plan"]

#: How each terrain is drawn (others take matplotlib's colour cycle).
TERRAIN_COLOURS = {"asphalt": "#9a9a9a", "flooring": "#dcc9a2", "ice": "#a8dff5", "sandy_loam": "#d9b26a",
                   "snow": "#f3f7ff", "grass": "#9cc86c", "gravel": "#b4ab9c", "mud": "#8b6b47"}


#: what the band around each obstacle is: where the robot's centre may not go
INFLATION_LABEL = "inflation: the robot's radius + margin"


def draw_map(ax: Any, m: OccupancyMap, inflated: np.ndarray, *, inflated_grey: float = 0.55) -> list[Any]:
    """The map on ``ax``: obstacles black, the robot's inflation grey, unknown cells light grey,
    and, where the map has a terrain layer, each free cell in its terrain's colour; returns the
    legend handles of the terrains drawn."""
    from matplotlib.colors import to_rgb
    from matplotlib.patches import Patch

    x0, x1, y0, y1 = m.extent
    layer = m.terrain
    if layer is None:
        img = np.where(m.occupied, 0.0, np.where(inflated, inflated_grey, 1.0))
        img = np.where(np.isnan(m.prob), 0.8, img)
        ax.imshow(img, origin="lower", extent=(x0, x1, y0, y1), cmap="gray", vmin=0, vmax=1, interpolation="nearest")
        return [Patch(facecolor="black", label="obstacles"),
                Patch(facecolor=str(inflated_grey), label=INFLATION_LABEL)]
    idx = layer.on_grid(m.origin, m.resolution_m, m.shape)
    colours = np.array([to_rgb(TERRAIN_COLOURS.get(name, f"C{i}")) for i, name in enumerate(layer.classes)])
    ax.imshow(colours[idx], origin="lower", extent=(x0, x1, y0, y1), interpolation="nearest")
    over = np.zeros((*m.shape, 4))
    over[np.isnan(m.prob)] = (0.8, 0.8, 0.8, 1.0)
    over[m.occupied] = (0.0, 0.0, 0.0, 1.0)
    ax.imshow(over, origin="lower", extent=(x0, x1, y0, y1), interpolation="nearest")
    rows, cols = m.shape                    # the inflation hatched, so that the ground shows through it
    xs = x0 + (np.arange(cols) + 0.5) * m.resolution_m
    ys = y0 + (np.arange(rows) + 0.5) * m.resolution_m
    ax.contourf(xs, ys, (inflated & ~m.occupied).astype(float), levels=[0.5, 1.5], colors="none", hatches=["////"])
    shown = set(np.unique(idx).tolist())
    return [Patch(facecolor="black", label="obstacles"),
            Patch(facecolor="none", hatch="////", edgecolor="0.3", lw=0.5, label=INFLATION_LABEL),
            *(Patch(facecolor=colours[i], edgecolor="0.3", lw=0.5, label=f"terrain: {name}")
              for i, name in enumerate(layer.classes) if i in shown)]


def plot_plan(m: OccupancyMap, inflated: np.ndarray, path: np.ndarray, start: tuple[float, float],
              goal: tuple[float, float], out: Path | str, *, title: str = "", force: bool = False) -> None:
    fig, ax = figure(figsize=(7, 7))
    ground = draw_map(ax, m, inflated)
    ax.plot(path[:, 0], path[:, 1], "-", color="tab:blue", lw=2, label="reference path")
    ax.plot(*start, "o", color="tab:green", ms=9, label="start")
    ax.plot(*goal, "*", color="tab:red", ms=14, label="goal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.legend(handles=ax.get_legend_handles_labels()[0] + ground, loc="upper left", bbox_to_anchor=(1.01, 1.0),
              fontsize=8)                       # beside the map, off the paths
    ax.set_title(title or "reference path", fontsize=9)
    save_png(fig, out, force=force)


def plot_run(world_map: OccupancyMap, inflated: np.ndarray, path: np.ndarray, log: pd.DataFrame,
             goal: Sequence[float] | np.ndarray, out_dir: Path, *,
             true_xy: np.ndarray | None = None, hidden: np.ndarray | None = None, title: str = "",
             replanned: list[np.ndarray] | None = None, force: bool = False, subtitle: str = "",
             planner: str = "", estimate: str = "pose estimate") -> list[Path]:
    """Map + reference + driven path (thesis fig. 4.15–4.16) and the run over time (fig. 4.17, with
    power, energy, SoC and the pose's error)."""
    out_dir = Path(out_dir)
    fig, ax = figure(figsize=(7, 7))
    ground = draw_map(ax, world_map, inflated, inflated_grey=0.6)
    x0, x1, y0, y1 = world_map.extent
    if hidden is not None and hidden.shape == world_map.shape and hidden.any():
        ax.imshow(np.ma.masked_where(~hidden, np.zeros(hidden.shape)), origin="lower", extent=(x0, x1, y0, y1),
                  cmap="autumn", vmin=0, vmax=1, alpha=0.8, interpolation="nearest")    # autumn(0) is red
        ax.plot([], [], "s", color="red", label="obstacle hidden at the start")
    how = f" ({planner.split(' ')[0]})" if planner else ""
    ax.plot(path[:, 0], path[:, 1], "--", color="tab:blue", lw=1.5, label=f"reference path{how}")
    for i, q in enumerate(replanned or []):
        ax.plot(q[:, 0], q[:, 1], "-.", color="tab:purple", lw=1.2, label="replanned path" if i == 0 else None)
    ax.plot(log["x"], log["y"], "-", color="tab:orange", lw=2, label=f"driven ({estimate})")
    if true_xy is not None:
        ax.plot(true_xy[:, 0], true_xy[:, 1], ":", color="k", lw=1, label="driven (true)")
    act = log["oa_active"].to_numpy(bool)
    ax.plot(log["x"][act], log["y"][act], ".", color="tab:red", ms=4, label="potential field active")
    start = true_xy[0] if true_xy is not None and len(true_xy) else log[["x", "y"]].to_numpy()[0] if len(log) else None
    if start is not None:
        ax.plot(*start[:2], "o", color="tab:green", ms=9, label="start")
    ax.plot(*goal, "*", color="tab:red", ms=14, label="goal")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(handles=ax.get_legend_handles_labels()[0] + ground, fontsize=8, loc="upper left",
              bbox_to_anchor=(1.01, 1.0))      # beside the map, off the paths
    ax.set_title(title + (f"\n{subtitle}" if subtitle else ""), fontsize=9)
    p1 = out_dir / "path.png"
    save_png(fig, p1, force=force)
    p2 = out_dir / "timeseries.png"
    _timeseries(log, p2, title=subtitle or title, force=force)
    return [p1, p2]


def _timeseries(log: pd.DataFrame, out: Path, *, title: str, force: bool) -> None:
    """Speed and turn rate; measured, true and predicted power; cumulative energy and SoC; how far
    the pose estimate and the odometry were from the truth (simulation) — against time."""
    has_truth = "true_x" in log and np.isfinite(log["true_x"]).any()
    rows = 4 if has_truth else 3
    fig, axes = figure(rows, 1, figsize=(10, 2.4 * rows + 0.6), sharex=True, layout="constrained")
    t = log["t_s"].to_numpy()
    dt = np.diff(t, append=t[-1] + (t[-1] - t[-2] if len(t) > 1 else 0.2))
    ax = axes[0]
    ax.plot(t, log["v_mps"], color="tab:blue", label="forward speed v [m/s]")
    ax.set_ylabel("speed [m/s]")
    ax.set_ylim(min(0.0, ax.get_ylim()[0]), max(0.0, ax.get_ylim()[1]))    # zero in view: 4 mm/s is no oscillation
    tw = ax.twinx()
    tw.plot(t, log["omega_radps"], color="tab:orange", lw=0.9, label="turn rate ω [rad/s]")
    tw.set_ylabel("turn rate [rad/s]")
    ax.legend(handles=ax.get_lines() + tw.get_lines(), fontsize=8, loc="upper right")
    ax.set_title(title, fontsize=9)
    ax = axes[1]
    for col, label, style in (("power_measured_w", "measured (battery sensor)", "-"), ("power_true_w", "true (simulator)", "-"),
                              ("power_predicted_w", "predicted by the power model", "--")):
        if col in log and np.isfinite(log[col]).any():
            ax.plot(t, log[col], style, lw=0.9, label=label)
    ax.set_ylabel("power [W]")
    ax.set_ylim(bottom=min(0.0, ax.get_ylim()[0]))          # from zero: a 0.5 W ripple is not a swing
    ax.legend(fontsize=8, loc="lower right")
    ax = axes[2]
    for col, label in (("power_true_w", "true energy"), ("power_measured_w", "measured energy")):
        if col in log and np.isfinite(log[col]).any():
            ax.plot(t, np.cumsum(np.nan_to_num(log[col].to_numpy()) * dt), label=label)
    ax.set_ylabel("energy since the start [J]")
    sw = ax.twinx()
    sw.plot(t, log["soc"], color="tab:gray", lw=0.9, label="state of charge")
    sw.set_ylabel("state of charge [0-1]")
    ax.legend(handles=ax.get_lines() + sw.get_lines(), fontsize=8, loc="upper left")
    if has_truth:
        ax = axes[3]
        ax.plot(t, 100 * np.hypot(log["x"] - log["true_x"], log["y"] - log["true_y"]), label="pose estimate used")
        if "odom_x" in log:
            ax.plot(t, 100 * np.hypot(log["odom_x"] - log["true_x"], log["odom_y"] - log["true_y"]), lw=0.9,
                    label="odometry alone")
        ax.set_ylabel("distance from the true pose [cm]")
        ax.legend(fontsize=8, loc="upper left")
    axes[-1].set_xlabel("time [s]")
    save_png(fig, out, force=force)
