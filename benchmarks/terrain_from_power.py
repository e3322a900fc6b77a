"""Terrain told from the robot's own power, on the real Husky's held-out drives (BorealTC), against
a classifier trained on the same windows; and the online filter's time per control period.

From ``../shared/realpower/borealtc_husky`` (drivers' power 24 V x (left + right current), wheel
speeds; about 6.5 Hz), every drive on ASPHALT, FLOORING, ICE, SANDY_LOAM and SNOW (MIXED is left
out: its ground changes within a drive) is cut into windows of 2 s. The drives are split by their number: even drives train the baseline, odd drives
are held out and scored by both.

* **filter** — :class:`powerfit.learn.online.PowerLikelihood`, the likelihood ``nav`` learns with,
  from a terrain model of the real Husky fitted on the even drives (``powerfit ingest`` with the
  ``borealtc_husky`` recipe and ``powerfit fit``, 120 s; ``--simulated``: the bundled model of the
  simulated Husky instead, which no BorealTC row trained). A window's class is the one of
  greatest summed log likelihood over its believed samples (the regimes the model was taught on,
  as online), even priors; ``unknown`` where no class explains it.
* **boosting** — scikit-learn's ``HistGradientBoostingClassifier`` on each window's mean and
  spread of power, mean |v| and |omega|, trained on the even drives' windows.

Prints each class's accuracy on the held-out windows for both, the share of windows the filter
could judge (a window with no believed sample is left undecided and counts as wrong), and the
filter's time per period on a replayed drive against the model's single evaluation, and the
0.2 s control period.

Run: ``python benchmarks/terrain_from_power.py``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from powerfit.core.robot import load_platform
from powerfit.export import load_power
from powerfit.learn.belief import UNKNOWN
from powerfit.learn.online import CORRELATION_S, PowerLikelihood
from powerfit.model.modelfile import bundled_model

REALPOWER = Path(__file__).resolve().parents[2] / "shared" / "realpower" / "borealtc_husky"
TERRAINS = {"ASPHALT": "asphalt", "FLOORING": "flooring", "ICE": "ice", "SANDY_LOAM": "sandy_loam", "SNOW": "snow"}
VOLT, TRACK_M, WINDOW_S = 24.0, 0.555, 2.0


def windows(terrain: str) -> list[dict[str, Any]]:
    """Every 2 s window of every drive on ``terrain``: its drive number and samples."""
    import pandas as pd

    out = []
    for f in sorted((REALPOWER / terrain).glob("pro_*.csv")):
        d = pd.read_csv(f)
        t = d["time"].to_numpy(float)
        v = ((d["velL"] + d["velR"]) / 2).to_numpy(float)
        w = ((d["velR"] - d["velL"]) / TRACK_M).to_numpy(float)
        p = VOLT * (d["curL"] + d["curR"]).to_numpy(float)
        n = int(f.stem.split("_")[1])
        for t0 in np.arange(t[0], t[-1] - WINDOW_S, WINDOW_S):
            on = (t >= t0) & (t < t0 + WINDOW_S)
            if on.sum() >= 5:
                out.append({"drive": n, "t": t[on], "v": v[on], "w": w[on], "p": p[on]})
    return out


def features(win: dict[str, Any]) -> list[float]:
    return [float(np.mean(win["p"])), float(np.std(win["p"])), float(np.mean(np.abs(win["v"]))),
            float(np.mean(np.abs(win["w"])))]


def filter_class(lik: PowerLikelihood, win: dict[str, Any]) -> str | None:
    """The window's class by the summed log likelihood of its believed samples (None: none believed)."""
    total = np.zeros(len(lik.classes))
    used = 0
    t, v, w, p = win["t"], win["v"], win["w"], win["p"]
    for i in range(1, len(t)):
        dt = t[i] - t[i - 1]
        if dt <= 0 or (abs(v[i]) < 0.1 and abs(w[i]) < 0.1) or not lik.believed(v[i], w[i]):
            continue
        pred = lik.predict(v[i], w[i], (v[i] - v[i - 1]) / dt, (w[i] - w[i - 1]) / dt, 0.9, VOLT)
        total += lik(p[i], pred) * min(1.0, dt / CORRELATION_S)
        used += 1
    return lik.classes[int(np.argmax(total))] if used else None


FEATURES = ("v_mps,omega_radps,a_mps2,alpha_radps2,moving,turning,terrain_asphalt,terrain_flooring,terrain_ice,"
            "terrain_sandy_loam,terrain_snow")


def fit_on_even_drives(folder: Path, time_limit_s: int) -> Path:
    """A terrain model of the real Husky from the even drives (``powerfit ingest`` with the
    BorealTC recipe, then ``powerfit fit``, as a user would): the robot's own model of its site."""
    import subprocess

    files = [str(f) for t in TERRAINS for f in sorted((REALPOWER / t).glob("pro_*.csv"))
             if int(f.stem.split("_")[1]) % 2 == 0]
    table, model = folder / "even.parquet", folder / "borealtc_terrain.json"
    exe = [sys.executable, "-m", "powerfit"]
    subprocess.run([*exe, "ingest", *files, "--recipe", "borealtc_husky", "--split", "block", "-o", str(table)], check=True,
                   capture_output=True)
    subprocess.run([*exe, "fit", str(table), "-o", str(model), "--features", FEATURES,
                    "--operators", "add,sub,mul,aq,square,abs,tanh,exp", "--budget", str(time_limit_s),
                    "--threads", "1", "--seed", "1"], check=True, capture_output=True)
    return model


def main() -> int:
    import argparse
    import tempfile


    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", type=Path, help="a terrain model of the real Husky (default: fit one on the even drives)")
    ap.add_argument("--simulated", action="store_true", help="use the bundled model of the simulated Husky instead")
    ap.add_argument("--time-limit", type=int, default=120, help="the fit's time limit (s)")
    args = ap.parse_args()
    if not REALPOWER.is_dir():
        print(f"{REALPOWER} is absent: nothing to measure")
        return 1
    robot = load_platform("husky_a200")
    with tempfile.TemporaryDirectory() as tmp:
        path = bundled_model(robot.name, terrain=True) if args.simulated else \
            args.model or fit_on_even_drives(Path(tmp), args.time_limit)
        pf = load_power(path)
    return score(pf, robot)


def score(pf: Any, robot: Any) -> int:
    from sklearn.ensemble import HistGradientBoostingClassifier

    lik = PowerLikelihood(pf, robot, (*pf.terrains, UNKNOWN))
    data = {name: windows(folder) for folder, name in TERRAINS.items()}
    known = [n for n in data if n in pf.terrains]
    train = [(features(w), n) for n in known for w in data[n] if w["drive"] % 2 == 0]
    clf = HistGradientBoostingClassifier(random_state=0).fit([f for f, _ in train], [n for _, n in train])
    print(f"BorealTC Husky, 2 s windows; held out: the odd drives; model {pf.source.name} "
          f"(terrains {', '.join(pf.terrains)})")
    print(f"{'terrain':12s} {'windows':>7s} {'filter':>8s} {'judged':>7s} {'boosting':>9s}   filter's calls")
    tot = {"filter": 0, "boost": 0, "n": 0}
    for name in data:
        held = [w for w in data[name] if w["drive"] % 2 == 1]
        calls = [filter_class(lik, w) for w in held]
        judged = sum(c is not None for c in calls)
        right = sum(c == name for c in calls)
        said = {c: calls.count(c) for c in set(calls)}
        if name in known:
            boost = int(np.sum(clf.predict([features(w) for w in held]) == name))
            tot["filter"] += right
            tot["boost"] += boost
            tot["n"] += len(held)
            print(f"{name:12s} {len(held):7d} {right / len(held):8.1%} {judged / len(held):7.1%} "
                  f"{boost / len(held):9.1%}   {said}")
        else:
            print(f"{name:12s} {len(held):7d} {'(none)':>8s} {judged / len(held):7.1%} {'(none)':>9s}   {said} "
                  "(a class the model does not know)")
    print(f"{'all known':12s} {tot['n']:7d} {tot['filter'] / tot['n']:8.1%} {'':7s} {tot['boost'] / tot['n']:9.1%}")
    # the filter's time per period, against one evaluation of the model
    win = data["asphalt"][0]
    times, evals = [], []
    for i in range(1, len(win["t"])):
        t0 = time.perf_counter()
        pred = lik.predict(win["v"][i], win["w"][i], 0.0, 0.0, 0.9, VOLT)
        lik(win["p"][i], pred)
        times.append((time.perf_counter() - t0) * 1e3)
        t0 = time.perf_counter()
        pf.function(*[0.5] * pf.function.n_in())
        evals.append((time.perf_counter() - t0) * 1e3)
    med, p99 = float(np.median(times)), float(np.percentile(times, 99))
    print(f"filter per period: median {med:.3f} ms, 99th percentile {p99:.3f} ms "
          f"({med / float(np.median(evals)):.1f}x one model evaluation, {med / 200:.4f} of a 0.2 s period); "
          f"target <= 1 ms: {'met' if p99 <= 1.0 else 'MISSED'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
