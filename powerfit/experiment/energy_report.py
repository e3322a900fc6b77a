"""The report of ``powerfit experiment energy``: results.csv, tables, targets, figures, report.md."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from powerfit.core.plotting import figure, save_png
from powerfit.experiment.energy import attribution, comparable, left_out
from powerfit.experiment.report import md_table

__all__ = ["energy_targets", "summary_table", "write_energy_report"]

SKID_STEER = "husky_a200"


def summary_table(df: pd.DataFrame) -> pd.DataFrame:
    """Per robot, planner and mode: runs, successes, collisions, recoveries and replans beside the
    medians of time and energy, energy over the lower bound (see
    :func:`powerfit.experiment.energy.lower_bounds`), and the model's whole-run prediction error."""
    rows = []
    for (plat, planner, mode), g in df.groupby(["platform", "planner", "mode"], sort=False):
        err = (g["predicted_energy_j"] - g["energy_j"]) / g["energy_j"] * 100
        rows.append({"platform": plat, "planner": planner, "mode": mode, "runs": len(g),
                     "success": int(g["success"].sum()), "collisions": int(g["collisions"].sum()),
                     "recoveries": int(g["recoveries"].fillna(0).sum()), "replans": int(g["replans"].fillna(0).sum()),
                     "time_s": float(g["time_s"].median()), "energy_j": float(g["energy_j"].median()),
                     "energy / bound": float((g["energy_j"] / g["lower_bound_j"]).median()),
                     "prediction error % (median)": float(err.median()),
                     "prediction error % (worst)": float(err.abs().max())})
    return pd.DataFrame(rows)


def energy_targets(df: pd.DataFrame, attr: pd.DataFrame) -> list[tuple[str, bool, str]]:
    out: list[tuple[str, bool, str]] = []
    a = attr[attr["platform"] == SKID_STEER]
    sk = df[df["platform"] == SKID_STEER]
    if len(a):
        r = a.iloc[0]
        out.append(("skid-steer: energy-aware path + energy mode >= 15 % less energy than the shortest path "
                    "without power", r["total_saving_pct"] >= 15,
                    f"{r['total_saving_pct']:.1f} % (path choice {r['path_choice_pct']:.1f} %, velocity profile "
                    f"{r['velocity_profile_pct']:.1f} %; medians over the {int(r['pairs'])} pairs whose compared runs all "
                    f"reached the goal without a collision or a recovery, {int(r['pairs_left_out'])} left out; the "
                    f"lower bound is {r.get('headroom_pct', float('nan')):.1f} % below the shortest path without power)"))
        out.append(("skid-steer: at <= 10 % more time", r["time_change_pct"] <= 10, f"{r['time_change_pct']:+.1f} %"))
        best = sk[(sk["planner"] == "energy") & (sk["mode"] == "energy")]
        ok = bool(best["success"].all() and (best["collisions"] == 0).all())
        out.append(("skid-steer: 100 % success (true pose), no collision", ok,
                    f"{int(best['success'].sum())}/{len(best)} succeeded, {int(best['collisions'].sum())} collisions"))
        ratio = float((best["energy_j"] / best["lower_bound_j"]).median())
        out.append(("skid-steer: within 1.10x the full-knowledge lower bound", ratio <= 1.10,
                    f"{ratio:.2f}x (median; worst {float((best['energy_j'] / best['lower_bound_j']).max()):.2f}x)"))
    err = ((df["predicted_energy_j"] - df["energy_j"]) / df["energy_j"] * 100).abs()
    for plat, e in err.groupby(df["platform"], sort=False):
        out.append((f"{plat}: whole-run energy predicted within 3 % on every run", bool((e <= 3).all()),
                    f"median {e.median():.1f} %, worst {e.max():.1f} % over {e.notna().sum()} runs"))
    return out


def plot_energy(df: pd.DataFrame, path: Path) -> None:
    """Energy of each (planner, mode) per pair, over the pair's shortest/no_power run, per robot,
    drawn from the baseline 1 (a 2 % saving is a bar 0.02 down, not one of 0.98 from zero); runs
    that compare nothing (a collision, a missed goal, a timeout, a recovery) are left out as gaps."""
    plats = list(dict.fromkeys(df["platform"]))
    fig, axes = figure(ncols=len(plats), figsize=(6.5 * len(plats), 5), squeeze=False, layout="constrained")
    combos = [("shortest", "no_power"), ("shortest", "energy"), ("energy", "no_power"), ("energy", "energy")]
    for ax, plat in zip(axes[0], plats, strict=True):
        g = df[df["platform"] == plat]
        g = g.assign(energy_j=g["energy_j"].where(comparable(g)))    # a failed run's part-way energy is no saving
        piv = g.pivot_table(index="route", columns=["planner", "mode"], values="energy_j", aggfunc="median",
                            dropna=False)
        routes = list(piv.index)
        x = np.arange(len(routes))
        width = 0.8 / len(combos)
        base = piv[("shortest", "no_power")] if ("shortest", "no_power") in piv.columns else None
        for i, c in enumerate(combos):
            if c not in piv.columns or base is None:
                continue
            ax.bar(x + (i - len(combos) / 2 + 0.5) * width, piv[c] / base - 1, width, bottom=1.0,
                   label=f"{c[0]} path, {c[1]}")
        bound = g.groupby("route")["lower_bound_j"].first().reindex(routes)
        if base is not None:
            ax.plot(x, bound / base, "k_", ms=14, mew=2, label="lower bound (known routes)")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_xticks(x, routes, rotation=45, ha="right", fontsize=8)
        ax.set_xlabel("start-goal pair")
        ax.set_ylabel("energy / shortest path without power")
        ax.set_title(plat)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=5, fontsize=8)    # one legend, off the bars
    save_png(fig, path)


def plot_paths(examples: dict[str, dict[str, Any]], path: Path) -> None:
    """The true paths of each robot's first pair: shortest against energy-aware, both in energy mode."""
    fig, axes = figure(ncols=len(examples), figsize=(6.5 * len(examples), 5), squeeze=False)
    for ax, (plat, ex) in zip(axes[0], examples.items(), strict=True):
        m = ex["map"]
        h, w = m.prob.shape
        ext = (m.origin[0], m.origin[0] + w * m.resolution_m, m.origin[1], m.origin[1] + h * m.resolution_m)
        ax.imshow(np.nan_to_num(m.prob, nan=0.5), origin="lower", extent=ext, cmap="Greys", vmin=0, vmax=1)
        for (planner, mode), style in ((("shortest", "no_power"), "C0-"), (("energy", "energy"), "C3-")):
            run = ex["runs"].get((planner, mode))
            if run is not None and run.get("_xy") is not None:
                xy = np.asarray(run["_xy"])
                ax.plot(xy[:, 0], xy[:, 1], style, lw=1.5,
                        label=f"{planner} path, {mode}: {run['energy_j']:.0f} J, {run['time_s']:.0f} s")
                ref = np.asarray(run["_ref"])
                ax.plot(ref[:, 0], ref[:, 1], style[:2] + ":", lw=0.8)
        ax.plot(*ex["start"][:2], "go", label="start")
        ax.plot(*ex["goal"], "r*", ms=12, label="goal")
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(f"{plat}, {ex['route']} (true paths; dotted: reference)")
        ax.legend(fontsize=7, loc="best")
    save_png(fig, path)


def write_energy_report(out: Path, df: pd.DataFrame, examples: dict[str, dict[str, Any]],
                        meta: dict[str, Any]) -> list[tuple[str, bool, str]]:
    df.to_csv(out / "results.csv", index=False)
    summary, attr = summary_table(df), attribution(df)
    for name, t in (("summary", summary), ("attribution", attr)):
        t.to_csv(out / f"{name}.csv", index=False)
        (out / f"{name}.md").write_text(md_table(t) + "\n")
    plot_energy(df, out / "energy.png")
    if examples:
        plot_paths(examples, out / "paths.png")
    tg = energy_targets(df, attr)
    fails = df[~(df["success"].astype(bool) & (df["collisions"] == 0))]
    lines = ["# powerfit experiment energy", ""]
    lines += [f"- **{'met' if ok else 'MISSED'}**: {what} — {got}" for what, ok, got in tg]
    lines += ["", f"{len(df)} runs: {meta['pairs']} start–goal pairs × {len(meta['platforms'])} robots × planner "
              f"(shortest, energy) × mode (no_power, energy) × {meta['runs']} seed(s); {meta['workers']} workers "
              f"({meta['scheduler'] or 'LocalCluster'}), {meta['wall_s']:.0f} s wall.", ""]
    for plat, model in meta["models"].items():
        lines.append(f"- {plat}: model `{model}`")
    lines += ["", "## Where the saving comes from", "", md_table(attr.round(2)), "",
              "Path choice: the shortest path's energy minus the energy-aware path's, both driven without a power "
              "term. Velocity profile: the energy-aware path without a power term minus the same path in the "
              "NMPC's energy mode. Both as shares of the shortest path without power, medians over the pairs. "
              "Headroom: how far the lower bound lies below the shortest path without power — the most any "
              "route and speed profile known could save.", "",
              "## Every robot, planner and mode", "", md_table(summary.round(3)), ""]
    for plat, note in meta.get("leverage", {}).items():
        if note:
            lines += [f"**{plat}:** {note[0].upper() + note[1:]}.", ""]
    if len(fails):
        lines += ["## Runs that failed", "",
                  md_table(fails[["platform", "route", "planner", "mode", "seed", "status", "collisions", "time_s"]]), ""]
    if len(out_pairs := left_out(df)):
        lines += ["## Pairs left out of the saving", "",
                  "A saving is measured only where the shortest path without power, the energy-aware path without "
                  "power and the energy-aware path in energy mode all reached the goal without a collision or a "
                  "recovery; these runs kept their pairs out:", "", md_table(out_pairs), ""]
    lines += ["## How it was measured", "",
              "Pairs are the navigation suite's generated maps (offices, pillar corridors, cellular fields, S-bends, "
              "mazes; `powerfit.sim.mapgen`), each scaled by the robot's radius over the TurtleBot3's so that a "
              "corridor is to the Husky what it is to the TurtleBot3. Each run is `powerfit nav` on the simulator, "
              "with the fast profile at the robot's own speed and turn-rate limits, the scan-matching localizer, "
              "and success judged on the simulator's true pose. Energy is the simulator's true battery energy. "
              "`lower_bound_j` is the least energy from start to goal over every route known to be clear, each at "
              "its best speed profile under the simulator's true power: the planners' routes with every obstacle "
              "known (taut grid route, energy lattice; `planners_bound_j`, "
              "`powerfit.experiment.bound.full_knowledge_bound`) and the routes the pair's runs drove without a "
              "collision (`driven_bound_j`, `powerfit.experiment.bound.driven_path_bound`): a run at speed rounds "
              "the planners' corners in arcs, where a skid-steer's scrub costs a fraction of a turn in place. "
              "`predicted_energy_j` is the model's energy for the drive it logged.", "",
              "## Figures", "", "![energy per pair](energy.png)", ""]
    if examples:
        lines += ["![paths](paths.png)", ""]
    (out / "report.md").write_text("\n".join(lines))
    return tg
