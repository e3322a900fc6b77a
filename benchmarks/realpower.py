"""Symbolic regression against the baselines on real robots' power, on held-out runs.

For each public recording in ``../shared/realpower`` (a Clearpath Husky A200 on six terrains, a
DJI Matrice 100's flights, a DTU REGBOT): ingest through its bundled recipe (whole files held
out for validation: ``--split run``), fit with a 60 s budget on 2 threads, and print, on the
held-out runs, R², NMAE (MAE / mean |P|, meaningful near 0 W) and seconds for the selected
expression (and its size in nodes) beside linear regression, polynomial ridge (degrees 2 and
3), an MLP and gradient boosting, all fitted on the same training runs in the same process.

Targets (Husky and M100): symbolic regression within 0.03 R² of the best baseline, at least
0.15 R² above linear regression, selected expression <= 40 nodes. A row that misses says why.
The REGBOT's six runs of 4-7 s (34 s in all) are reported, not targeted.

Run: ``python benchmarks/realpower.py [--quick] [--only husky|m100|regbot]`` (``--quick``: 20 s).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from powerfit.core import columns as C
from powerfit.fit import FitSettings, fit_model
from powerfit.ingest import ingest_logs

REALPOWER = Path(__file__).resolve().parents[2] / "shared" / "realpower"

#: name -> (recipe, file pattern, features). The M100's inputs leave out the supply voltage (its
#: sag under load would tell the model the current it is asked to predict) and the SoC (each
#: flight starts on another pack's charge, so SoC tells the flight apart rather than the
#: physics: with it, gradient boosting's held-out R² falls from 0.87 to 0.78). The payload
#: (from parameters.csv, through the recipe's lookup) lifts every model's held-out R²:
#: boosting 0.49 -> 0.62, symbolic regression 0.42 -> 0.44.
CASES = {
    "husky": ("borealtc_husky", "borealtc_husky/*/pro_*.csv",
              (C.V, C.OMEGA, C.WHEEL_L, C.WHEEL_R, C.ACC, C.ALPHA, "terrain")),
    "m100": ("m100_rodrigues", "m100_rodrigues/flights/*.csv",
             (C.V, C.OMEGA, C.ACC, C.ALPHA, "climb_mps", "airspeed_mps", "accel_z_mps2", "payload_g")),
    "regbot": ("regbot_dtu", "regbot_dtu/*.txt", (C.V, C.OMEGA, C.WHEEL_L, C.WHEEL_R, C.ACC, C.ALPHA)),
}


def main() -> int:
    if not REALPOWER.is_dir():
        print(f"{REALPOWER} is not on this machine: the public recordings are needed (see its README)")
        return 1
    quick = "--quick" in sys.argv
    only = sys.argv[sys.argv.index("--only") + 1] if "--only" in sys.argv else None
    budget = 20.0 if quick else 60.0
    failures = 0
    for name, (recipe, pattern, feats) in CASES.items():
        if only and name != only:
            continue
        t = time.perf_counter()
        table = ingest_logs(sorted(REALPOWER.glob(pattern)), recipe=recipe)
        ingest_s = time.perf_counter() - t
        f = table.frame
        print(f"\n## {name}: {len(table.meta['runs'])} runs, {len(f)} rows at {table.meta['rate_hz']} Hz "
              f"(ingest {ingest_s:.1f} s); split {table.meta['split']['method']}, "
              f"{table.meta['split']['val_rows']} validation rows; mean power {f[C.POWER].mean():.1f} W")
        t = time.perf_counter()
        doc = fit_model(table, FitSettings(features=feats, time_limit_s=budget, threads=2, seed=0, baselines=True),
                        source=recipe)
        fit_s = time.perf_counter() - t
        sel = doc["front"][doc["selected"]]
        rows = [("symbolic regression (selected)", sel["val"], fit_s, sel["complexity"])]
        rows += [(b["name"], b["val"], b.get("seconds", float("nan")), None) for b in doc["baselines"]]
        print(f"search: {doc['search']['chunks']} chunks on {doc['search']['search_rows']} of "
              f"{doc['search']['train_rows']} training rows")
        print("| model | val R² | val NMAE | seconds | nodes |\n|---|---|---|---|---|")
        for label, m, sec, nodes in rows:
            print(f"| {label} | {m['r2']:.3f} | {m['nmae'] * 100:.1f} % | {sec:.1f} | {nodes if nodes else ''} |")
        print(f"selected: {doc['expression']}")
        runs = doc.get("validation_runs", [])
        if runs:
            r2 = np.array([r["r2"] for r in runs], float)
            print(f"per held-out run: R² median {np.nanmedian(r2):.3f} (min {np.nanmin(r2):.3f}, "
                  f"max {np.nanmax(r2):.3f}) over {len(runs)} runs")
        if name == "regbot":
            continue
        best = max(doc["baselines"], key=lambda b: b["val"]["r2"])
        lin = next(b for b in doc["baselines"] if b["name"] == "linear regression")
        gap, over = best["val"]["r2"] - sel["val"]["r2"], sel["val"]["r2"] - lin["val"]["r2"]
        ok = gap <= 0.03 and over >= 0.15 and sel["complexity"] <= 40
        failures += not ok
        print(f"target: within 0.03 R² of the best baseline ({best['name']}: {gap:+.3f}), >= 0.15 above linear "
              f"({over:+.3f}), <= 40 nodes ({sel['complexity']}): {'met' if ok else 'MISSED'}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
