"""The report of ``powerfit experiment site``: results.csv, the per-mission table, targets,
figures, the final learnt map and report.md."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from powerfit.core.plotting import mosaic, save_png
from powerfit.experiment.report import md_table
from powerfit.experiment.site import ARMS, PATROL, SiteSpec

__all__ = ["mission_table", "site_targets", "write_site_report"]

#: below this share of the shortest path's energy, a mission's full-knowledge saving is too small
#: for a share of it to mean anything (the runs' own spread is about this)
MIN_SAVING = 0.02


def mission_table(df: pd.DataFrame) -> pd.DataFrame:
    """Per mission: each arm's true energy, the savings over the shortest path, the share of the
    full-knowledge saving the learning and the prior-only arms reach, and the learning arm's
    accuracy on the cells it drove."""
    energy = df.pivot_table(index="mission", columns="arm", values="energy_j", aggfunc="first")
    energy = energy.reindex(columns=[a for a in ARMS if a in energy.columns])
    out = pd.DataFrame(index=energy.index)
    for arm in energy.columns:
        out[f"{arm}_j"] = energy[arm]
    base = energy.get("shortest")
    if base is not None:
        for arm in ("full", "prior", "learn"):
            if arm in energy:
                out[f"{arm}_saving_pct"] = (base - energy[arm]) / base * 100
        full = base - energy.get("full", np.nan)
        for arm in ("prior", "learn"):
            if arm in energy:
                share = (base - energy[arm]) / full
                out[f"{arm}_share_of_full"] = share.where(full / base >= MIN_SAVING)
    learn = df[df["arm"] == "learn"].set_index("mission")
    for col in ("accuracy", "cells_driven", "terrain_replans", "filter_ms_median", "filter_ms_p99"):
        if col in learn:
            out[f"learn_{col}"] = learn[col]
    return out.reset_index()


def site_targets(table: pd.DataFrame, df: pd.DataFrame) -> list[tuple[str, bool, str]]:
    """The issue's numbers over the missions after the first round (the learning robot has
    driven every leg once; with one round only, over its last mission), each with what was measured."""
    out: list[tuple[str, bool, str]] = []
    later = table[table["mission"] > PATROL] if table["mission"].max() > PATROL else table.iloc[-1:]
    which = (f"missions {int(later['mission'].min())}-{int(later['mission'].max())}" if len(later) > 1
             else f"mission {int(later['mission'].iloc[0])}")
    base = later["shortest_j"].sum()
    saved = {arm: float((later["shortest_j"] - later[f"{arm}_j"]).sum()) for arm in ("full", "prior", "learn")
             if f"{arm}_j" in later}
    full = saved.get("full", float("nan"))
    what = f"{which}: >= 90 % of the full-knowledge saving over the shortest path"
    if np.isfinite(full) and full / base >= MIN_SAVING:
        share = saved["learn"] / full
        out.append((what, bool(share >= 0.9),
                    f"{share * 100:.0f} % ({saved['learn'] / base * 100:.1f} % of the shortest path's energy against "
                    f"full knowledge's {full / base * 100:.1f} %); the prior alone {saved['prior'] / full * 100:.0f} % "
                    f"({saved['prior'] / base * 100:.1f} %)"))
    else:
        out.append((what, False, f"not measurable: full knowledge saves {full / base * 100:.1f} % there (under "
                                 f"{MIN_SAVING * 100:.0f} %, within the runs' spread)"))
    gap = float((later["prior_j"] - later["full_j"]).sum()) if {"prior_j", "full_j"} <= set(later) else float("nan")
    if np.isfinite(gap) and gap > 0:      # what learning recovers of what the wrong prior cost
        closed = float((later["prior_j"] - later["learn_j"]).sum()) / gap
        out.append((f"{which}: (beside) the share of the wrong prior's excess over full knowledge that learning "
                    "recovers", bool(closed >= 0.9), f"{closed * 100:.0f} % of {gap:.0f} J"))
    learn = df[(df["arm"] == "learn") & df["mission"].isin(later["mission"])]
    n, right = float(learn["cells_driven"].sum()), float(learn["cells_right"].sum())
    acc = right / n if n else float("nan")
    out.append((f"{which}: driven cells classified >= 95 % right", bool(np.isfinite(acc) and acc >= 0.95),
                f"{acc * 100:.1f} % of {int(n)} cells"))
    every = df[df["arm"] == "learn"]
    med = float(every["filter_ms_median"].median())
    p99 = float(every["filter_ms_p99"].max()) if "filter_ms_p99" in every else float("nan")
    out.append(("online filtering <= 1 ms per control period (99th percentile)", bool(np.isfinite(p99) and p99 <= 1.0),
                f"median {med:.3f} ms, 99th percentile {p99:.3f} ms, worst {float(every['filter_ms_max'].max()):.2f} "
                "ms (timed in the runs, beside the other worker's simulation)"))
    ok = df["success"].fillna(False).astype(bool) & (df.get("collisions", 0) == 0)
    out.append(("every mission reached on the true pose, no collision", bool(ok.all()),
                f"{int(ok.sum())}/{len(df)} runs"))
    return out


def plot_missions(table: pd.DataFrame, path: Path) -> None:
    """Energy per mission by arm; each arm's energy over full knowledge's, and the learning arm's
    accuracy on the cells it drove, per mission."""
    fig, axes = mosaic([["energy", "share"]], figsize=(11, 4.2))
    ax = axes["energy"]
    x = table["mission"].to_numpy()
    for arm, style in (("shortest", "k--"), ("full", "C2-"), ("prior", "C1-"), ("learn", "C0-")):
        if f"{arm}_j" in table:
            ax.plot(x, table[f"{arm}_j"], style, marker="o", label=arm)
    ax.set_xlabel("mission")
    ax.set_ylabel("true energy [J]")
    ax.set_title("Energy per mission")
    ax.legend(fontsize=8)
    ax = axes["share"]
    for arm, style in (("prior", "C1-"), ("learn", "C0-"), ("shortest", "k--")):
        if f"{arm}_j" in table and "full_j" in table:
            ax.plot(x, 100 * (table[f"{arm}_j"] / table["full_j"] - 1), style, marker="o", label=arm)
    ax.axhline(0.0, color="C2", lw=1.0, label="full knowledge")
    ax.set_xlabel("mission")
    ax.set_ylabel("energy over full knowledge [%]")
    ax.set_title("What the learning robot reaches")
    if "learn_accuracy" in table:
        acc = ax.twinx()
        acc.plot(x, 100 * table["learn_accuracy"], "C0:", marker="s", label="learn: driven cells right")
        acc.set_ylim(0, 105)
        acc.set_ylabel("driven cells classified right [%]")
        acc.legend(fontsize=8, loc="lower right")
    ax.legend(fontsize=8, loc="upper left")
    save_png(fig, path)


def plot_maps(folder: Path, belief: Any, paths: dict[tuple[str, int], Any], missions: int, path: Path) -> None:
    """The true terrain, the prior and what was learnt, with the last mission's true paths."""
    from powerfit.learn.drive import load_terrain_map
    from powerfit.nav.plot import draw_map
    from powerfit.sim import known_map, resolve_world

    world = resolve_world(str(folder / "world.yaml"))
    m = known_map(world)
    layers = {"true terrain": m.terrain, "prior (wrong in places)": load_terrain_map(folder / "prior.yaml").layer}
    if belief is not None:
        layers[f"learnt after {missions} missions"] = belief.layer("learnt")
    fig, axes = mosaic([list(layers)], figsize=(6 * len(layers), 5))
    blank = np.zeros_like(m.occupied)
    for name, layer in layers.items():
        ax = axes[name]
        import dataclasses

        handles = draw_map(ax, dataclasses.replace(m, terrain=layer), blank)
        for arm, style in (("full", "C2-"), ("prior", "C1-"), ("learn", "C0-")):
            xy = paths.get((arm, missions))
            if xy is not None:
                xy = np.asarray(xy)
                ax.plot(xy[:, 0], xy[:, 1], style, lw=1.5, label=f"{arm}, mission {missions}")
        ax.set_aspect("equal")
        ax.set_title(name)
    axes[list(layers)[-1]].legend(handles=axes[list(layers)[-1]].get_legend_handles_labels()[0] + handles,
                                  fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    save_png(fig, path)


def write_site_report(out: Path, df: pd.DataFrame, spec: SiteSpec, changes: list[str], belief: Any,
                      paths: dict[tuple[str, int], Any], meta: dict[str, Any]) -> list[tuple[str, bool, str]]:
    from powerfit.learn.belief import write_belief

    cols = [c for c in df.columns if c != "accuracy_by_class"]
    df[cols].to_csv(out / "results.csv", index=False)
    table = mission_table(df)
    table.to_csv(out / "missions.csv", index=False)
    tg = site_targets(table, df)
    plot_missions(table, out / "missions.png")
    plot_maps(out, belief, paths, spec.missions, out / "maps.png")
    if belief is not None:
        write_belief(belief, out, "site", {"platform": "husky_a200", "world": "world.yaml", "prior": "prior.yaml",
                                            "missions": spec.missions})
    learn = df[df["arm"] == "learn"]
    by_class = learn[["mission", "accuracy_by_class"]].dropna() if "accuracy_by_class" in learn else learn.iloc[:0]
    lines = ["# powerfit experiment site", ""]
    lines += [f"- **{'met' if ok else 'MISSED'}**: {what} — {got}" for what, ok, got in tg]
    lines += ["", f"Yard `yard_{spec.yard}`, {spec.missions} missions round its patrol points; the prior terrain map "
              f"wrong in {spec.wrong * 100:.0f} % of its regions (seed {spec.seed}):", ""]
    lines += [f"- {c}" for c in changes] or ["- (none)"]
    lines += ["", f"{len(df)} runs, {meta['workers']} workers ({meta['scheduler'] or 'LocalCluster'}), "
              f"{meta['wall_s']:.0f} s wall.", "", "## Per mission", "", md_table(table.round(3)), ""]
    if len(by_class):
        lines += ["## The learning arm's accuracy by true class", "",
                  md_table(pd.DataFrame([{"mission": m, **a} for m, a in by_class.itertuples(index=False)])), ""]
    lines += ["## How it was measured", "",
              "Four arms drive every mission on the simulator (the Husky A200 with its bundled terrain model, no "
              "power term): `shortest` the shortest path, `full` the least-energy lattice route on the true terrain, "
              "`prior` the same on the wrong prior, `learn` the same on the prior fused with every earlier "
              "mission's learnt terrain, learning as it drives (each period's measured battery power against the "
              "model on each class; `powerfit.learn`) and replanning where what it learns changes the route's "
              "energy by over 10 %. Energy is the simulator's true battery energy. A mission's share of the "
              "full-knowledge saving is (shortest − arm) / (shortest − full), shown where full knowledge saves at "
              f"least {MIN_SAVING * 100:.0f} %. Accuracy: the learnt class of each cell the mission drove, against "
              "the true ground under most of its rows at the true pose. The model prices ice as asphalt (it was "
              "fitted without an ice indicator in its expression), so power cannot tell those two apart.", "",
              "## Figures", "", "![missions](missions.png)", "", "![maps](maps.png)", ""]
    (out / "report.md").write_text("\n".join(lines))
    return tg
