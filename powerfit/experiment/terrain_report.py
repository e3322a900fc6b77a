"""The report of ``powerfit experiment terrain``: results.csv, tables, targets, figures, report.md."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from powerfit.core.plotting import figure, save_png
from powerfit.experiment.energy import attribution
from powerfit.experiment.energy_report import summary_table
from powerfit.experiment.report import md_table
from powerfit.sim.yards import yard_seed

__all__ = ["terrain_targets", "write_terrain_report"]


def _ok(df: pd.DataFrame) -> pd.Series:
    return df["success"].astype(bool) & (df["collisions"] == 0)


def terrain_targets(df: pd.DataFrame, attr: pd.DataFrame) -> list[tuple[str, bool, str]]:
    """The issue's numbers, each with what was measured."""
    out: list[tuple[str, bool, str]] = []
    if len(attr):
        r = attr.iloc[0]
        out.append(("energy-aware path + energy mode >= 25 % less energy than the shortest path without power "
                    "(median over the pairs)", r["total_saving_pct"] >= 25,
                    f"{r['total_saving_pct']:.1f} % (path choice {r['path_choice_pct']:.1f} %, velocity profile "
                    f"{r['velocity_profile_pct']:.1f} %; the full-knowledge bound lies {r['headroom_pct']:.1f} % below "
                    f"the shortest path without power), at {r['time_change_pct']:+.1f} % time"))
    best = df[(df["planner"] == "energy") & (df["mode"] == "energy")]
    ratio = best["energy_j"] / best["lower_bound_j"]
    out.append(("energy-aware path + energy mode within 1.05x the full-knowledge bound (median)",
                bool(ratio.median() <= 1.05), f"{ratio.median():.2f}x (worst {ratio.max():.2f}x)"))
    ok = _ok(df)
    out.append(("100 % success on the true pose, no collision", bool(ok.all()),
                f"{int(ok.sum())}/{len(df)} runs succeeded, {int(df['collisions'].sum())} collisions"))
    err = ((df["predicted_energy_j"] - df["energy_j"]) / df["energy_j"] * 100).abs()
    out.append(("whole-run energy predicted within 3 % of the true energy on every run", bool((err <= 3).all()),
                f"median {err.median():.1f} %, worst {err.max():.1f} % over {err.notna().sum()} runs"))
    lattice = df[df["planner"] != "shortest"]["plan_s"]
    out.append(("terrain-aware planning <= 2 s (these yards: up to 42 x 32 m at 0.1 m cells; timed in the runs, "
                "beside the other worker's simulation — benchmarks/terrain_plan.py times it alone)",
                bool(lattice.max() <= 2.0), f"median {lattice.median():.2f} s, worst {lattice.max():.2f} s"))
    gerr = df.loc[ok, "true_goal_error_m"]
    out.append(("true goal error <= 0.5 m without a GNSS fix (scan matching and odometry)", bool(gerr.max() <= 0.5),
                f"median {gerr.median():.3f} m, worst {gerr.max():.3f} m"))
    return out


def plot_energy(df: pd.DataFrame, path: Path) -> None:
    """Each method's true energy per yard over the shortest path without power's, with the bound."""
    fig, ax = figure(figsize=(10, 4.5))
    g = df.assign(energy_j=df["energy_j"].where(_ok(df)))
    piv = g.pivot_table(index="route", columns=["planner", "mode"], values="energy_j", aggfunc="median", dropna=False)
    routes = sorted(piv.index, key=yard_seed)
    piv = piv.reindex(routes)
    base = piv[("shortest", "no_power")]
    combos = [c for c in (("shortest", "no_power"), ("time", "no_power"), ("energy", "no_power"), ("energy", "energy"))
              if c in piv.columns]
    x, width = np.arange(len(routes)), 0.8 / max(1, len(combos))
    for i, c in enumerate(combos):
        ax.bar(x + (i - len(combos) / 2 + 0.5) * width, piv[c] / base, width, label=f"{c[0]} path, {c[1]}")
    bound = g.groupby("route")["lower_bound_j"].first().reindex(routes)
    ax.plot(x, bound / base, "k_", ms=14, mew=2, label="full-knowledge bound")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xticks(x, routes, rotation=45, ha="right", fontsize=8)
    ax.set_ylabel("true energy / shortest path without power")
    ax.set_title("Husky A200 on mixed-terrain yards")
    ax.legend(fontsize=7, ncol=3)
    save_png(fig, path)


def plot_paths(example: dict[str, Any], path: Path) -> None:
    """The first yard's true paths over its terrain: shortest, quickest and energy-aware."""
    from powerfit.nav.planning import inflate, reference_inflation_m
    from powerfit.nav.plot import draw_map

    m, robot = example["map"], example["robot"]
    fig, ax = figure(figsize=(9, 7))
    ground = draw_map(ax, m, inflate(m, reference_inflation_m(robot)))
    for key, style in ((("shortest", "no_power"), "C0-"), (("time", "no_power"), "C2-"), (("energy", "energy"), "C3-")):
        run = example["runs"].get(key)
        if run is not None and run.get("_xy") is not None:
            xy = np.asarray(run["_xy"])
            ax.plot(xy[:, 0], xy[:, 1], style, lw=1.8,
                    label=f"{key[0]} path, {key[1]}: {run['energy_j']:.0f} J, {run['time_s']:.0f} s")
    ax.plot(*example["start"][:2], "go", ms=8, label="start")
    ax.plot(*example["goal"], "r*", ms=13, label="goal")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{example['route']}: true paths over the terrain (true energy, time)")
    ax.legend(handles=ax.get_legend_handles_labels()[0] + ground, fontsize=7, loc="upper left",
              bbox_to_anchor=(1.01, 1.0))
    save_png(fig, path)


def _terrain_table(df: pd.DataFrame) -> pd.DataFrame:
    """Per method: the median share of the true energy and distance on each terrain."""
    rows = []
    for (planner, mode), g in df[_ok(df)].groupby(["planner", "mode"], sort=False):
        energy = pd.DataFrame([json.loads(s) for s in g["terrain_energy_share"] if s])
        dist = pd.DataFrame([json.loads(s) for s in g["terrain_distance_share"] if s])
        row: dict[str, Any] = {"planner": planner, "mode": mode}
        for t in sorted(set(energy.columns) | set(dist.columns)):
            row[f"{t} energy %"] = float(energy.get(t, pd.Series(dtype=float)).fillna(0).median() * 100)
            row[f"{t} distance %"] = float(dist.get(t, pd.Series(dtype=float)).fillna(0).median() * 100)
        rows.append(row)
    return pd.DataFrame(rows)


def write_terrain_report(out: Path, df: pd.DataFrame, example: dict[str, Any] | None,
                         meta: dict[str, Any]) -> list[tuple[str, bool, str]]:
    df.to_csv(out / "results.csv", index=False)
    summary, attr, ground = summary_table(df), attribution(df), _terrain_table(df)
    for name, t in (("summary", summary), ("attribution", attr), ("terrain", ground)):
        t.to_csv(out / f"{name}.csv", index=False)
        (out / f"{name}.md").write_text(md_table(t) + "\n")
    plot_energy(df, out / "energy.png")
    if example:
        plot_paths(example, out / "paths.png")
    tg = terrain_targets(df, attr)
    fails = df[~_ok(df)]
    lines = ["# powerfit experiment terrain", ""]
    lines += [f"- **{'met' if ok else 'MISSED'}**: {what} — {got}" for what, ok, got in tg]
    lines += ["", f"{len(df)} runs: {meta['pairs']} yards × 4 methods (shortest path without power, the quickest "
              f"path, the energy-aware path without power and in energy mode) × {meta['runs']} seed(s); "
              f"{meta['workers']} workers ({meta['scheduler'] or 'LocalCluster'}), {meta['wall_s']:.0f} s wall; "
              f"model `{meta['model']}`.", ""]
    if meta.get("note"):
        lines += [f"**Model:** {meta['note']}", ""]
    lines += ["## Where the saving comes from", "", md_table(attr.round(2)), "",
              "Path choice: the shortest path's true energy minus the energy-aware path's, both driven without a "
              "power term. Velocity profile: the energy-aware path without a power term minus the same path in the "
              "NMPC's energy mode. Shares of the shortest path without power, medians over the yards. Headroom: how "
              "far the full-knowledge bound lies below the shortest path without power.", "",
              "## Where the energy goes, by terrain", "", md_table(ground.round(1)), "",
              "## Every method", "", md_table(summary.round(3)), ""]
    if len(fails):
        lines += ["## Runs that failed", "",
                  md_table(fails[["route", "planner", "mode", "seed", "status", "collisions", "time_s"]]), ""]
    lines += ["## How it was measured", "",
              "Yards are `powerfit.sim.yards` (seeds from 0): 34–42 × 26–32 m, a ring road and one or two lanes of "
              "asphalt through a field of snow or sandy loam with patches of the other and of ice, and crates; the "
              "start and goal on the lanes, the straight way between them mostly over the field. Each run is "
              "`powerfit nav` on the simulator with the fast profile at the Husky's own limits, the scan-matching "
              "localizer, and success judged on the simulator's true pose. Energy is the simulator's true battery "
              "energy, the Husky's drive priced on the terrain under its true position (each terrain's physics "
              "calibrated on BorealTC; `husky_a200.yaml`). `lower_bound_j` is the least energy over the planners' "
              "routes with every crate and terrain known and the routes the yard's runs drove clear, each at its "
              "best speed profile on the ground it crosses.", "",
              "## Figures", "", "![energy per yard](energy.png)", ""]
    if example:
        lines += ["![paths](paths.png)", ""]
    (out / "report.md").write_text("\n".join(lines))
    return tg
