"""Symbolic regression against the baselines on real robots' power, on held-out runs.

For each public recording in ``../shared/realpower`` (a Clearpath Husky A200 on six terrains, a
DJI Matrice 100's flights, a DTU REGBOT): ingest through its bundled recipe (whole files held
out for validation: ``--split run``), then, for each of several seeds, fit on 2 threads with
the whole budget given to the search, and fit linear regression, polynomial ridge (degrees 2
and 3), an MLP and gradient boosting on the same training runs with the same seed (in the same
process, without a time limit). Printed per seed, on the held-out runs: R², NMAE (MAE / mean
|P|, meaningful near 0 W), seconds, and the selected expression's size in nodes; then each
model's median (and range) of R² and NMAE over the seeds. Both the search and the MLP depend
on their seed by a few hundredths of R² on these small sets of held-out runs, so the targets
are judged on the medians. Where the margin over linear regression is missed and no model of
any kind reached it on that recording (on the input sets run so far), the row says so.

Targets (Husky and M100): symbolic regression within 0.03 R² of the best baseline, at least
0.15 R² above linear regression, selected expression <= 40 nodes. A row that misses says why.
The REGBOT's six runs of 4-7 s (34 s in all) are reported, not targeted.

Run: ``python benchmarks/realpower.py [--quick] [--only husky|husky-onset|m100|regbot] [--seeds N]``
(``--only husky`` runs both of its input sets; ``--quick``: one seed, a third of each budget;
default 3 seeds, about 25 minutes).
"""

from __future__ import annotations

import fnmatch
import sys
import time
from pathlib import Path

import numpy as np

from powerfit.core import columns as C
from powerfit.core.table import Table
from powerfit.fit import FitSettings, baselines_of, fit_model
from powerfit.ingest import ingest_logs

REALPOWER = Path(__file__).resolve().parents[2] / "shared" / "realpower"
SR = "symbolic regression (selected)"

#: name -> (recipe, file pattern, features, search budget in s). The M100's inputs leave out the
#: supply voltage (its sag under load would tell the model the current it is asked to predict)
#: and the SoC (each flight starts on another pack's charge, so SoC tells the flight apart rather
#: than the physics: with it, gradient boosting's held-out R² falls from 0.51 to 0.44). The
#: payload (from parameters.csv, through the recipe's lookup) lifts every model's held-out R²
#: (boosting 0.30 -> 0.51).
#: ``name_*`` stands for a one-hot feature's 0/1 columns, less any constant on the training runs
#: (the Husky's one MIXED drive is held out whole, so no model trains on that terrain).
#: The M100's search gets 240 s: its power is a sum of several two-feature interactions
#: (polynomial ridge of degree 2 is among the best baselines), which a search of 120 s finds
#: or not depending on the machine's speed (held-out R² medians 0.53-0.57).
#: The Husky runs twice: on the motion alone, and with the onset terms ``moving`` and
#: ``turning`` (its current steps on as the wheels turn and as it yaws, almost whatever the speed;
#: a formula of 40 nodes does not build those steps from the speeds, boosting's trees do).
CASES = {
    "husky": ("borealtc_husky", "borealtc_husky/*/pro_*.csv",
              (C.V, C.OMEGA, C.WHEEL_L, C.WHEEL_R, C.ACC, C.ALPHA, "terrain_*"), 60.0),
    "husky-onset": ("borealtc_husky", "borealtc_husky/*/pro_*.csv",
                    (C.V, C.OMEGA, C.WHEEL_L, C.WHEEL_R, C.ACC, C.ALPHA, C.MOVING, C.TURNING, "terrain_*"), 60.0),
    "m100": ("m100_rodrigues", "m100_rodrigues/flights/*.csv",
             (C.V, C.OMEGA, C.ACC, C.ALPHA, "vz_body_mps", "airspeed_mps", "accel_z_mps2", "payload_g"), 240.0),
    "regbot": ("regbot_dtu", "regbot_dtu/*.txt", (C.V, C.OMEGA, C.WHEEL_L, C.WHEEL_R, C.ACC, C.ALPHA), 60.0),
}


def _arg(name: str, default: str | None) -> str | None:
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def main() -> int:
    if not REALPOWER.is_dir():
        print(f"{REALPOWER} is not on this machine: the public recordings are needed (see its README)")
        return 1
    quick = "--quick" in sys.argv
    only = _arg("--only", None)
    seeds = range(int(_arg("--seeds", "1" if quick else "3") or "3"))
    if not seeds:
        print("--seeds N: give at least 1")
        return 1
    failures = 0
    seen: dict[str, list[tuple[float, str]]] = {}       # recipe -> (R², "model (case, seed)") of every fit
    baseline_medians: dict[str, list[tuple[float, str]]] = {}   # recipe -> (median R², "model (case)")
    # (recipe, pattern) -> (table, ingest s): the Husky's two cases share one ingest
    tables: dict[tuple[str, str], tuple[Table, float]] = {}
    for name, (recipe, pattern, feats, budget) in CASES.items():
        if only and only not in (name, name.split("-")[0]):
            continue
        budget = budget / 3 if quick else budget
        if (recipe, pattern) not in tables:
            t = time.perf_counter()
            table = ingest_logs(sorted(REALPOWER.glob(pattern)), recipe=recipe)
            tables[recipe, pattern] = (table, time.perf_counter() - t)
        table, ingest_s = tables[recipe, pattern]
        f = table.frame
        train = f[C.SPLIT] == "train"
        expanded: list[str] = []
        for p in feats:
            found = sorted(k for k in f if fnmatch.fnmatchcase(k, p)) if "*" in p else [p]
            if not found:
                print(f"{name}: no column of the table matches {p}")
                return 1
            expanded += [k for k in found if "*" not in p or f.loc[train, k].nunique() > 1]
        feats = tuple(expanded)
        print(f"\n## {name}: {len(table.meta['runs'])} runs, {len(f)} rows at {table.meta['rate_hz']} Hz "
              f"(ingest {ingest_s:.1f} s); split {table.meta['split']['method']}, "
              f"{table.meta['split']['val_rows']} validation rows; mean power {f[C.POWER].mean():.1f} W; "
              f"search {budget:g} s on 2 threads, seeds {', '.join(map(str, seeds))}; inputs {', '.join(feats)}")
        print("| seed | model | val R² | val NMAE | seconds | nodes |\n|---|---|---|---|---|---|")
        scores: dict[str, list[tuple[float, float]]] = {}        # model -> (R², NMAE) per seed
        nodes: list[int] = []
        for seed in seeds:
            s = FitSettings(features=feats, time_limit_s=budget, threads=2, seed=seed, baselines=False)
            t = time.perf_counter()
            doc = fit_model(table, s, source=recipe)
            fit_s = time.perf_counter() - t
            sel = doc["front"][doc["selected"]]
            nodes.append(sel["complexity"])
            rows = [(SR, sel["val"], fit_s, sel["complexity"])]
            rows += [(b["name"], b["val"], b.get("seconds", float("nan")), None)
                     for b in baselines_of(table, s, source=recipe)]
            for label, m, sec, n in rows:
                scores.setdefault(label, []).append((m["r2"], m["nmae"]))
                seen.setdefault(recipe, []).append((m["r2"], f"{label} ({name}, seed {seed})"))
                print(f"| {seed} | {label} | {m['r2']:.3f} | {m['nmae'] * 100:.1f} % | {sec:.1f} | {n or ''} |")
            runs = np.array([r["r2"] for r in doc.get("validation_runs", [])], float)
            per_run = (f"; per held-out run R² median {np.nanmedian(runs):.3f} (min {np.nanmin(runs):.3f}, "
                       f"max {np.nanmax(runs):.3f})") if np.isfinite(runs).any() else ""
            print(f"|   | search: {doc['search']['chunks']} chunks on {doc['search']['search_rows']} of "
                  f"{doc['search']['train_rows']} training rows{per_run} | | | | |")
            text = doc["expression"]
            print(f"|   | selected: `{text[:300]}`{' ...' if len(text) > 300 else ''} | | | | |")
        for w in doc["coverage"]["warnings"]:
            print(f"warning: {w}")
        print("\n| over seeds | val R² median (min-max) | val NMAE median (min-max) |\n|---|---|---|")
        med = {}
        for label, v in scores.items():
            r2, nmae = np.array(v).T
            med[label] = float(np.median(r2))
            print(f"| {label} | {med[label]:.3f} ({r2.min():.3f}-{r2.max():.3f}) | {np.median(nmae) * 100:.1f} % "
                  f"({nmae.min() * 100:.1f}-{nmae.max() * 100:.1f} %) |")
        if name == "regbot":
            continue
        sr_med = med.pop(SR)
        best = max(med, key=lambda k: med[k])
        gap, over = med[best] - sr_med, sr_med - med["linear regression"]
        ok = gap <= 0.03 and over >= 0.15 and max(nodes) <= 40     # (40 is also the search's own limit)
        failures += not ok
        print(f"target: within 0.03 R² of the best baseline ({best}: {gap:+.3f}), >= 0.15 above linear "
              f"({over:+.3f}), <= 40 nodes (at most {max(nodes)}): {'met' if ok else 'MISSED'}")
        others = [x for x in baseline_medians.get(recipe, []) if x[0] > med[best]]
        if others:
            top_b, who_b = max(others)
            print(f"  the best baseline on another input set of this recording: {who_b} {top_b:.3f} "
                  f"(symbolic regression here {sr_med - top_b:+.3f})")
        baseline_medians.setdefault(recipe, []).extend((r, f"{k} ({name})") for k, r in med.items())
        reach = med["linear regression"] + 0.15
        top, who = max(seen[recipe])
        if over < 0.15 and top < reach:
            print(f"  0.15 above linear regression is {reach:.3f}: above every model's held-out R² on this "
                  f"recording, on every input set and seed run so far (best {top:.3f}: {who})")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
