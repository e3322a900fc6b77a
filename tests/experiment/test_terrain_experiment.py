"""`powerfit experiment terrain`: the runs, the bounds on the ground each crosses, the report."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from powerfit.experiment import terrain as T
from powerfit.experiment.terrain_report import terrain_targets
from tests.clirun import here as cli


def test_every_yard_is_driven_by_each_method() -> None:
    specs = T.terrain_specs(3, 2)
    assert len(specs) == 3 * len(T.METHODS) * 2
    assert {(s.planner, s.mode) for s in specs} == set(T.METHODS)
    assert {s.route for s in specs} == {"yard_0", "yard_1", "yard_2"} and specs[0].yard_seed == 0


def test_targets_read_the_issues_numbers() -> None:
    rows = []
    for k in range(3):
        for (planner, mode), e in zip(T.METHODS, (1000.0, 700.0, 690.0, 1100.0), strict=True):
            rows.append({"platform": "husky_a200", "route": f"yard_{k}", "planner": planner, "mode": mode, "seed": 0,
                         "success": True, "collisions": 0, "time_s": 40.0, "energy_j": e, "lower_bound_j": 670.0,
                         "predicted_energy_j": e * 1.01, "plan_s": 1.0, "true_goal_error_m": 0.1})
    df = pd.DataFrame(rows)
    from powerfit.experiment.energy import attribution

    got = {what.split(" (")[0]: (ok, text) for what, ok, text in terrain_targets(df, attribution(df))}
    saving = got["energy-aware path + energy mode >= 25 % less energy than the shortest path without power"]
    assert saving[0] and saving[1].startswith("31.0 %")
    assert got["energy-aware path + energy mode within 1.05x the full-knowledge bound"][0]
    assert got["whole-run energy predicted within 3 % of the true energy on every run"][0]


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore")          # dask's own shutdown warnings from the in-test LocalCluster
def test_experiment_terrain_runs_a_yard(tmp_path: Path) -> None:
    r = cli("experiment", "terrain", "-o", "rep", "--pairs", "1", "--workers", "2", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(tmp_path / "rep" / "results.csv")
    assert len(df) == len(T.METHODS) and df["success"].all() and (df["collisions"] == 0).all()
    shares = [json.loads(s) for s in df["terrain_energy_share"]]
    assert all(sum(s.values()) == pytest.approx(1.0, abs=1e-3) and "asphalt" in s for s in shares)
    energy = df.set_index(["planner", "mode"])["energy_j"]
    assert energy[("energy", "energy")] < energy[("shortest", "no_power")]        # the ground priced pays
    assert (df["lower_bound_j"] <= df["planners_bound_j"] + 1e-6).all()
    assert (df["energy_j"] > 0.97 * df["lower_bound_j"]).all()
    err = ((df["predicted_energy_j"] - df["energy_j"]) / df["energy_j"]).abs()
    assert np.all(err < 0.1)
    report = (tmp_path / "rep" / "report.md").read_text()
    assert report.startswith("# powerfit experiment terrain") and "Where the energy goes, by terrain" in report
    for name in ("summary.md", "attribution.csv", "terrain.csv", "energy.png", "paths.png"):
        assert (tmp_path / "rep" / name).exists(), name


@pytest.mark.parametrize(("bad", "word"), [(["--pairs", "0"], "--pairs 0"), (["--model", "missing.json"], "missing.json")])
def test_experiment_terrain_refuses_bad_input(tmp_path: Path, bad: list[str], word: str) -> None:
    r = cli("experiment", "terrain", "-o", "rep", *bad, cwd=tmp_path)
    assert r.returncode == 1 and word in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "rep").exists()
