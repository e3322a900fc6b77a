"""Tables 4.2 and 4.3 in the thesis's layout, the mode comparison against the lower bound, targets, report.md."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from powerfit.core.plotting import figure, save_png
from powerfit.experiment.runner import REPLAN_CONFIGS

__all__ = ["DIFFERENCES", "md_table", "mode_table", "table_4_2", "table_4_3", "targets", "write_report"]

THESIS_4_2 = {1: (712.14, 70.60), 3: (742.71, 73.1)}
THESIS_4_3 = {1: (75.3, 515.7, 71.8, 490.9), 2: (68.7, 471.2, 65.5, 442.1), 3: (73.1, 494.1, 68.9, 467.1),
              4: (74.3, 512.8, 72.4, 488.8), 5: (76.7, 505.2, 73.67, 483.8)}

DIFFERENCES = [
    "Robot: the simulated TurtleBot3 Burger of `powerfit simulate` (first-principles power, LiPo battery, ACS712 "
    "current sensor, LDS-01 lidar by ray casting), not the thesis's hardware; energies are the simulator's true "
    "battery-side energy, not a current-sensor integral.",
    "Power model: powerfit's symbolic-regression model `burger_power.json`, bundled with the package (pyoperon), with |x| smoothed as "
    "sqrt(x^2 + 0.01^2) for the solver, not the thesis's Eureqa eq. 3.8.",
    "Reference path: OMPL RRT* (an iteration budget, so the same path on any machine) with an exact grid motion check, inflated by the robot's radius + 0.055 m "
    "(the thesis inflated by 0.055 m alone, which let the NMPC clip visible obstacles with a 0.105 m robot); "
    "planned once per configuration on the obstacles visible at the start.",
    "Control period 0.2 s for every profile (the thesis re-solved while moving through its 1.8 s sample); the "
    "thesis profile keeps N 4, Nc 1, dt 1.8 s and the weights of table 3.6.",
    "Replanning takes as long as powerfit's RRT* really takes (2000 RRT* iterations a plan, about a second), not the thesis's 470–550 s "
    "Matlab planner, and the robot waits, idle, for it; tracking a replanned path pulls the local goal back until "
    "the chord to it is clear.",
    "The fast profile (ten free moves of 0.4 s, re-solved every 0.2 s; seeded starts) adds an input-rate penalty and a "
    "safety guard on the nearest lidar return per sector, which the thesis's formulation does not have. Both profiles "
    "start each solve from the better of the shifted last solution and a small grid of seeds, which keeps the "
    "thesis's cost from parking the robot at v = 0 facing away from the goal. The energy mode (Dinkelbach's form of energy per metre) "
    "is powerfit's.",
    "A potential-field run that makes no progress along its path for 10 s stops and replans from where it stands, "
    "as a navigation stack's recovery behaviour would (the 'recoveries' column counts them); the thesis had none.",
    "A collision monitor checks every command against the lidar before it is sent, as Nav2's collision_monitor does: a "
    "move whose arc, and the stop after it, would bring the robot within 1 cm of a return seen in the last 2 s (or still in the lidar's 0.12 m blind zone) is slowed, to a stop at worst "
    "(the 'monitor_limited' column counts such periods); the thesis had none.",
    "Runs: N seeds per combination with sensor noise and a ±1 cm start jitter; the thesis averaged 'a few' real runs.",
    "A run is reached only when the simulator's true pose ends within 0.10 m of the goal with no collision; the "
    "robot localizes on the map (its lidar matched to the occupancy map, fused with odometry), and a run whose "
    "estimate arrived while the true robot did not counts as missed. The thesis profile keeps the thesis's local "
    "goal, the path point 29 ahead; the fast profile pulls it back into line of sight of the map's walls.",
]


def _reached(g: pd.DataFrame) -> pd.Series:
    """The runs that reached the goal without a collision: a crash ends a run early and cheaply, so
    only these are held against an energy bound."""
    return g["success"].astype(bool) & (g["collisions"] == 0)


def _agg(g: pd.DataFrame) -> pd.Series:
    ok = g[_reached(g)]
    return pd.Series({"runs": len(g), "success": int(g["success"].sum()), "collisions": int(g["collisions"].sum()),
                      "recoveries": int(g["recoveries"].sum()) if "recoveries" in g else 0,
                      "time_s": g["time_s"].mean(), "time_sd": g["time_s"].std(ddof=0),
                      "energy_j": g["energy_j"].mean(), "energy_sd": g["energy_j"].std(ddof=0),
                      "compute_s": g["compute_s"].mean(), "bound_ratio": (ok["energy_j"] / ok["lower_bound_j"]).mean(),
                      "reference_bound_ratio": (ok["energy_j"] / ok["reference_bound_j"]).mean()
                      if "reference_bound_j" in g else float("nan"),
                      "driven_bound_ratio": (ok["energy_j"] / ok["driven_bound_j"]).mean()})


def _pm(values: pd.Series, fmt: str = ".1f") -> str:
    """Mean ± standard deviation over seeds; the mean alone for one run (no spread to show)."""
    if len(values) == 0:
        return "–"
    if len(values) == 1:
        return f"{values.mean():{fmt}}"
    return f"{values.mean():{fmt}} ± {values.std(ddof=0):{fmt}}"


#: The mode table's columns as the report shows them.
MODE_COLUMNS = {"profile": "Profile", "mode": "Mode", "avoid": "Avoidance", "runs": "Runs", "success": "Reached (true pose)",
                "collisions": "Collisions", "recoveries": "Recoveries", "time_s": "Time [s]", "time_sd": "Time sd [s]",
                "energy_j": "Energy [J]", "energy_sd": "Energy sd [J]", "compute_s": "Compute [s]",
                "bound_ratio": "Energy / full-knowledge bound", "reference_bound_ratio": "Energy / reference-path bound",
                "driven_bound_ratio": "Energy / driven-path bound"}


def table_4_2(df: pd.DataFrame) -> pd.DataFrame:
    """Recalculation vs potential field, thesis profile without power (thesis table 4.2)."""
    rows = []
    sub = df[(df["profile"] == "thesis") & (df["mode"] == "no_power")]
    for c in sorted(sub.loc[sub["avoid"] == "replan", "scenario"].unique()):
        rp = sub[(sub["scenario"] == c) & (sub["avoid"] == "replan")]
        pf = sub[(sub["scenario"] == c) & (sub["avoid"] == "potential")]
        rows.append({"Obstacle Configuration": int(c),
                     "Recalculation Time [s]": _pm(rp["time_s"]),
                     "Potential Field Avoidance Time [s]": _pm(pf["time_s"]),
                     "Recalculation compute [s]": _pm(rp["compute_s"], ".2f"),
                     "Potential field compute [s]": _pm(pf["compute_s"], ".2f"),
                     "Thesis (recalc / field) [s]": "{} / {}".format(*THESIS_4_2.get(int(c), ("–", "–")))})
    return pd.DataFrame(rows)


def table_4_3(df: pd.DataFrame, profile: str = "thesis") -> pd.DataFrame:
    """No power vs power, one profile, potential-field avoidance (thesis table 4.3)."""
    rows = []
    sub = df[(df["profile"] == profile) & (df["avoid"] == "potential")]
    for c in sorted(sub["scenario"].unique()):
        n = sub[(sub["scenario"] == c) & (sub["mode"] == "no_power")]
        p = sub[(sub["scenario"] == c) & (sub["mode"] == "power")]
        th = THESIS_4_3.get(int(c))
        rows.append({"Configuration": int(c),
                     "No Power Time Travelled [s]": _pm(n["time_s"]),
                     "No Power Energy Consumption [J]": _pm(n["energy_j"]),
                     "Power Time Travelled [s]": _pm(p["time_s"]),
                     "Power Energy Consumption [J]": _pm(p["energy_j"]),
                     "Energy change [%]": f"{(p['energy_j'].mean() / n['energy_j'].mean() - 1) * 100:+.1f}",
                     "Thesis energy change [%]": f"{(th[3] / th[1] - 1) * 100:+.1f}" if th else "–"})
    return pd.DataFrame(rows)


def mode_table(df: pd.DataFrame) -> pd.DataFrame:
    """Every profile × mode × avoidance over all configurations: means, spread (with several
    seeds), energy over the lower bounds; columns named for people (:data:`MODE_COLUMNS`)."""
    out = df.groupby(["profile", "mode", "avoid"], sort=False).apply(_agg, include_groups=False).reset_index()
    if df["seed"].nunique() <= 1:
        out = out.drop(columns=["time_sd", "energy_sd"])
    return out.rename(columns=MODE_COLUMNS)


def absences(df: pd.DataFrame, configs: tuple[int, ...]) -> dict[str, list[str]]:
    """Per table, each requested configuration it does not cover, and why."""
    out: dict[str, list[str]] = {"table_4_2": [], "table_4_3": [], "table_4_3_fast": []}
    for c in configs:
        sub = df[df["scenario"] == c]
        if sub.empty:
            for key in out:
                out[key].append(f"configuration {c}: no runs in the results")
            continue
        if not ((sub["avoid"] == "replan") & (sub["profile"] == "thesis")).any():
            out["table_4_2"].append(f"configuration {c}: no recalculation runs (the thesis replanned in configurations "
                                    f"{', '.join(map(str, REPLAN_CONFIGS))} only, and so does this experiment)"
                                    if (sub["profile"] == "thesis").any() else
                                    f"configuration {c}: the thesis profile was not requested (--profile)")
        for key, prof in (("table_4_3", "thesis"), ("table_4_3_fast", "fast")):
            if not (sub["profile"] == prof).any():
                out[key].append(f"configuration {c}: the {prof} profile was not requested (--profile)")
    return out


def targets(df: pd.DataFrame) -> list[tuple[str, bool, str]]:
    """(target, met, measured — and, when missed, why) for the report's first lines. Energies are
    compared over the runs that reached the goal without collision (a crash ends a run early and
    cheaply); the failures have their own line."""
    pot = df[(df["avoid"] == "potential") & _reached(df)]
    g = pot.groupby(["profile", "mode"])["energy_j"]
    mean, sd = g.mean(), g.std(ddof=0)
    out = []
    if ("thesis", "power") in mean and ("thesis", "no_power") in mean:
        saving = 1 - mean[("thesis", "power")] / mean[("thesis", "no_power")]
        gap = mean[("thesis", "no_power")] - mean[("thesis", "power")]
        spread = max(sd[("thesis", "no_power")], sd[("thesis", "power")])
        why = "" if saving >= 0.05 else (
            (f"; the difference ({gap:+.0f} J) is within the runs' spread (sd up to {spread:.0f} J)" if abs(gap) <= spread
             else f"; the power term cost {-gap:.0f} J more" if gap < 0 else f"; it saved {gap:.0f} J only") +
            ": with the thesis's weight 0.001 the power term is a small part of the cost, and a short-horizon power "
            "penalty cannot see the idle load (≈6 W) that driving slower pays for longer")
        out.append(("thesis profile: power term saves >= 5 % energy vs no_power", saving >= 0.05,
                    f"{saving * 100:+.1f} %{why}"))
    elif (df["profile"] == "thesis").any():
        out.append(("thesis profile: power term saves >= 5 % energy vs no_power", False,
                    "no successful thesis-profile runs of both modes to compare"))
    best = mean.idxmin()
    if ("thesis", "no_power") in mean:
        gain = 1 - mean[best] / mean[("thesis", "no_power")]
        out.append((f"best profile/mode ({best[0]}/{best[1]}) uses >= 10 % less energy than thesis/no_power",
                    gain >= 0.10, f"{gain * 100:.1f} % less"))
    # the closest to the bound of the combinations whose every run reached the goal cleanly, by the
    # mode table's own column (its mean over those runs), so that the verdict names a row of the table
    whole = df.groupby(["profile", "mode", "avoid"], sort=False).filter(lambda g: bool(_reached(g).all()))
    if len(whole):
        ratios = (whole["energy_j"] / whole["lower_bound_j"]).groupby([whole["profile"], whole["mode"],
                                                                        whole["avoid"]], sort=False).mean()
        top = ratios.idxmin()
        ratio = float(ratios[top])
        sel = whole[(whole["profile"] == top[0]) & (whole["mode"] == top[1]) & (whole["avoid"] == top[2])]
        driven = float((sel["energy_j"] / sel["driven_bound_j"]).median())
        why = "" if ratio <= 1.15 else (
            f"; the bound knows every obstacle from the start, the robot meets the hidden one on the way: against the "
            f"bound of the path each run actually drove the median is {driven:.2f}x")
        out.append((f"best profile/mode/avoidance ({'/'.join(top)}) within 1.15x of the full-knowledge energy lower "
                    "bound", ratio <= 1.15, f"{ratio:.2f}x (mean over its {len(sel)} runs, every one reached){why}"))
    else:
        out.append(("best profile/mode/avoidance within 1.15x of the full-knowledge energy lower bound", False,
                    "no combination reached the goal cleanly on every run"))
    good = _reached(df)
    bad = df[~good]
    why = "" if bad.empty else "; failed: " + ", ".join(
        f"config {r.scenario} {r.profile}/{r.mode}/{r.avoid} seed {r.seed} ({r.status}, {r.time_s:.0f} s)"
        for r in bad.itertuples())
    out.append(("every run succeeds with no collision", bad.empty, f"{int(good.sum())}/{len(df)} runs{why}"))
    rp = df[(df["avoid"] == "replan") & (df["profile"] == "thesis") & (df["mode"] == "no_power")]
    pf = df[(df["avoid"] == "potential") & (df["profile"] == "thesis") & (df["mode"] == "no_power") &
            df["scenario"].isin(rp["scenario"].unique())]
    if len(rp) and len(pf):
        r = rp["compute_s"].mean() / pf["compute_s"].mean()
        why = "" if r >= 10 else (
            f"; powerfit's RRT* replans in {(rp['replan_s'] / rp['replans'].clip(lower=1)).mean():.2f} s (the thesis's "
            "Matlab RRT* took 470–550 s), so replanning adds little to the NMPC's own compute")
        out.append(("potential-field compute >= 10x below replanning", r >= 10, f"{r:.1f}x{why}"))
    return out


def md_table(t: pd.DataFrame) -> str:
    """A table as Markdown (3 significant digits for floats)."""
    if t.empty:
        return "No runs for this table."
    cols = [str(c) for c in t.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in t.iterrows():
        lines.append("| " + " | ".join(f"{v:.3g}" if isinstance(v, float) else str(v) for v in r) + " |")
    return "\n".join(lines)


def plot_energy_vs_bound(df: pd.DataFrame, path: Path) -> None:
    """Every profile, mode and avoidance's energy over the bound, per configuration, as ratios from
    the baseline 1 (points with their spread, not bars from zero, which hid the few per cent they
    are about); runs that did not reach the goal cleanly are left out, as in the tables."""
    pot = df[_reached(df)].copy()
    pot["ratio"] = pot["energy_j"] / pot["lower_bound_j"]
    groups = list(pot.groupby(["profile", "mode", "avoid"], sort=False))
    fig, ax = figure(figsize=(10, 4.5), layout="constrained")
    width = 0.8 / max(len(groups), 1)
    for i, ((prof, mode, avoid), g) in enumerate(groups):
        m = g.groupby("scenario")["ratio"].agg(["median", "min", "max"])
        ax.errorbar(m.index + (i - len(groups) / 2 + 0.5) * width, m["median"], capsize=2, fmt="o", ms=4,
                    yerr=np.vstack([m["median"] - m["min"], m["max"] - m["median"]]), label=f"{prof}/{mode}/{avoid}")
    ax.axhline(1.0, color="k", lw=1, label="the bound")
    ax.axhline(1.15, color="k", lw=0.8, ls="--", label="1.15x bound (target)")
    configs = sorted(int(c) for c in pot["scenario"].unique())
    ax.set_xticks(configs, [str(c) for c in configs])          # configurations are categories
    ax.set_xlabel("thesis obstacle configuration")
    several = pot["seed"].nunique() > 1
    ax.set_ylabel("energy / full-knowledge lower bound" +
                  ("\n(median; whiskers: min–max over seeds)" if several else "\n(one seed)"))
    fig.legend(fontsize=7, loc="outside right upper")                      # off the points
    ax.set_title("Energy of each profile, mode and avoidance against the least energy possible with every obstacle "
                 "known", fontsize=9)
    save_png(fig, path)


def write_report(out: Path, df: pd.DataFrame, bounds: dict[str, dict[int, Any]], figures: list[tuple[str, Path]],
                 meta: dict[str, Any]) -> list[tuple[str, bool, str]]:
    """Write results.csv, the tables (Markdown + CSV), figures and report.md into ``out``. ``bounds``:
    ``{"full": {configuration: LowerBound}, "reference": {...}}`` (full-knowledge and reference-path)."""
    df.to_csv(out / "results.csv", index=False)
    t42, t43, t43f, tm = table_4_2(df), table_4_3(df), table_4_3(df, "fast"), mode_table(df)
    for name, t in (("table_4_2", t42), ("table_4_3", t43), ("table_4_3_fast", t43f), ("modes", tm)):
        t.to_csv(out / f"{name}.csv", index=False)
        (out / f"{name}.md").write_text(md_table(t) + "\n")
    plot_energy_vs_bound(df, out / "energy_vs_bound.png")
    tg = targets(df)
    missing = absences(df, tuple(meta.get("configs", sorted(df["scenario"].unique()))))

    def absent(key: str) -> list[str]:
        return ["Not covered: " + "; ".join(missing[key]) + ".", ""] if missing[key] else []

    fails = df[~_reached(df)]
    lines = ["# powerfit experiment thesis", ""]
    lines += [f"- **{'met' if ok else 'MISSED'}**: {what} — {got}" for what, ok, got in tg]
    seeds = f"{meta['runs']} seed{'s' if meta['runs'] != 1 else ''} each; means ± standard deviation over seeds" \
        if meta["runs"] != 1 else "1 seed each, so no spread is shown"
    lines += ["", f"{len(df)} runs ({seeds}), {meta['workers']} workers "
              f"({meta['scheduler'] or 'LocalCluster'}), {meta['wall_s']:.0f} s wall. Model: `{meta['model']}`.", ""]
    if len(fails):
        lines += ["## Runs that failed", "",
                  md_table(fails[["scenario", "profile", "mode", "avoid", "seed", "status", "collisions", "time_s"]]), ""]
    lever = meta.get("leverage")
    if lever:
        lines += ["## Can the power term save energy on this robot?", "", lever["note"][0].upper() + lever["note"][1:] + ".",
                  ""]
    lines += ["## Table 4.2 — recalculation vs potential field (thesis profile, no power)", "", md_table(t42), "",
              *absent("table_4_2"),
              "## Table 4.3 — no power vs power (thesis profile)", "", md_table(t43), "", *absent("table_4_3"),
              "## Table 4.3 in the fast profile", "", md_table(t43f), "", *absent("table_4_3_fast"),
              "## Every profile and mode (means over all configurations)", "", md_table(tm.round(3)), "",
              "## Energy lower bounds", "",
              md_table(pd.DataFrame([{"configuration": c, "full-knowledge route [m]": round(b.length_m, 3),
                                 "its least energy [J]": round(b.energy_j, 1), "its time [s]": round(b.time_s, 1),
                                 "reference path [m]": round(bounds["reference"][c].length_m, 3),
                                 "its least energy [J] ": round(bounds["reference"][c].energy_j, 1)}
                                for c, b in sorted(bounds["full"].items())])), "",
              "The full-knowledge bound (`lower_bound_j`) is the least energy from start to goal with every obstacle "
              "known, route and speed together: the exact shortest grid route and the energy-aware lattice's route "
              "under the simulator's true power, each with the exact least-energy speed profile (dynamic "
              "programming over speed within the robot's limits; `powerfit.experiment.bound`). The reference-path "
              "bound (`reference_bound_j`) is the same speed optimisation on the reference path, which does not "
              "know the hidden obstacle.", "",
              f"Prediction error of the fitted model on the runs' logged true power: mean absolute percentage error "
              f"{df['prediction_mape_pct'].mean():.1f} % (thesis: within 10 %).", "",
              "## Figures", "", "![energy against the bound](energy_vs_bound.png)", ""]
    for caption, p in figures:
        lines += [f"### {caption}", "", f"![{caption}]({p.relative_to(out).as_posix()})", ""]
    lines += ["## Differences from the thesis's hardware experiment", ""] + [f"- {d}" for d in DIFFERENCES] + [""]
    (out / "report.md").write_text("\n".join(lines))
    return tg
