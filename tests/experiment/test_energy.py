"""`powerfit experiment energy`: its pairs and maps, the saving's attribution, targets, the command."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from powerfit.core.robot import load_platform
from powerfit.experiment import energy as E
from powerfit.experiment.energy_report import energy_targets
from tests.clirun import here as cli

COLUMNS = {"platform", "route", "planner", "mode", "seed", "success", "collisions", "time_s", "energy_j",
           "predicted_energy_j", "lower_bound_j"}


def test_twenty_pairs_cover_every_kind_and_combination() -> None:
    routes = E.pairs(20)
    assert len({r.route for r in routes}) == 20 and {r.kind for r in routes} == set(E.KINDS)
    specs = E.specs(E.PLATFORMS, routes, runs=1)
    assert len(specs) == 20 * 2 * 2 * 2
    assert {(s.planner, s.mode) for s in specs} == {(p, m) for p in ("shortest", "energy") for m in ("no_power", "energy")}
    with pytest.raises(Exception, match="--pairs 0"):
        E.pairs(0)


def test_maps_scale_with_the_robot() -> None:
    burger, husky = load_platform("turtlebot3_burger"), load_platform("husky_a200")
    m1, s1, g1 = E.pair_map("pillars_0", burger)
    m2, s2, g2 = E.pair_map("pillars_0", husky)
    k = 0.60 / 0.105                                                    # 5.7: cells split by 3, to 0.095 m
    assert m1.resolution_m == pytest.approx(0.05) and m2.resolution_m == pytest.approx(0.05 * k / 3)
    assert np.array_equal(m1.occupied, m2.occupied[::3, ::3])           # the same grid, scaled
    assert s2[:2] == pytest.approx((s1[0] * k, s1[1] * k)) and g2 == pytest.approx((g1[0] * k, g1[1] * k))
    assert s2[2] == pytest.approx(s1[2])
    p = E.nav_params(husky)
    assert p.controller.v_max_mps == 1.0 and p.navigation.success_tolerance_m == 0.25
    # the NMPC's safety guard keeps the robot outside the collision monitor's margin, as on the
    # TurtleBot3 (2 cm against 1 cm): with the guard inside it, the monitor held the Husky at
    # maze corners that the controller kept creeping toward, until the run timed out
    fast = E.nav_params(burger)
    assert p.controller.clearance_margin_m > p.navigation.monitor_margin_m
    assert (p.controller.clearance_margin_m / p.navigation.monitor_margin_m
            == pytest.approx(fast.controller.clearance_margin_m / fast.navigation.monitor_margin_m))
    assert E.nav_params(burger).controller == E.nav_params(burger).of("fast").controller   # the TurtleBot3: as is


def _frame() -> pd.DataFrame:
    """Two pairs, known energies: path choice saves 10 % and the velocity profile another 10 %."""
    rows = []
    for route, base in (("a_0", 1000.0), ("b_0", 2000.0)):
        for planner, mode, e, t in (("shortest", "no_power", 1.0, 10.0), ("shortest", "energy", 0.95, 10.5),
                                    ("energy", "no_power", 0.9, 10.5), ("energy", "energy", 0.8, 10.8)):
            rows.append({"platform": "husky_a200", "route": route, "planner": planner, "mode": mode, "seed": 0,
                         "success": True, "collisions": 0, "time_s": t, "energy_j": base * e,
                         "predicted_energy_j": base * e * 1.02, "lower_bound_j": base * 0.7})
    return pd.DataFrame(rows)


def test_attribution_splits_the_saving_into_path_and_profile() -> None:
    a = E.attribution(_frame()).iloc[0]
    assert a["path_choice_pct"] == pytest.approx(10.0) and a["velocity_profile_pct"] == pytest.approx(10.0)
    assert a["total_saving_pct"] == pytest.approx(20.0) and a["time_change_pct"] == pytest.approx(8.0)
    assert a["headroom_pct"] == pytest.approx(30.0)                    # the bound is 0.7 of shortest/no_power


def test_a_pair_with_a_recovery_is_left_out_of_the_saving_and_listed() -> None:
    """A Jackal's shortest path without power that needed 5 recoveries (94.7 s against 33.4 s) made a
    "59 % saving": a pair is compared only where its three compared runs are clean."""
    df = _frame().assign(recoveries=0, replans=0, status="reached")
    slow = df["route"].eq("b_0") & df["planner"].eq("shortest") & df["mode"].eq("no_power")
    df.loc[slow, ["energy_j", "time_s", "recoveries"]] = [9000.0, 94.7, 5]
    a = E.attribution(df).iloc[0]
    assert a["pairs"] == 1 and a["pairs_left_out"] == 1 and a["total_saving_pct"] == pytest.approx(20.0)
    out = E.left_out(df)
    assert out[["route", "planner", "mode", "why"]].values.tolist() == [["b_0", "shortest", "no_power", "5 recoveries"]]


def test_targets_judge_the_skid_steer_numbers() -> None:
    df = _frame()
    got = {what: ok for what, ok, _ in energy_targets(df, E.attribution(df))}
    assert got[next(w for w in got if ">= 15 %" in w)] and got[next(w for w in got if "10 % more time" in w)]
    assert not got[next(w for w in got if "1.10x" in w)]                  # 0.8 / 0.7 = 1.14
    assert got[next(w for w in got if "within 3 %" in w)]                 # 2 % on every run
    df.loc[0, "success"] = False                                          # a failed baseline run is not the target's
    df.loc[df["planner"].eq("energy") & df["mode"].eq("energy"), "collisions"] = [1, 0]
    assert not dict((w, ok) for w, ok, _ in energy_targets(df, E.attribution(df)))[
        next(w for w in got if "100 % success" in w)]


def test_the_bound_is_the_least_over_the_planners_and_the_clear_driven_routes() -> None:
    df = pd.DataFrame({"platform": ["h"] * 3 + ["t"], "route": ["a", "a", "b", "a"],
                       "planners_bound_j": [100.0, 100.0, 50.0, 10.0], "driven_bound_j": [90.0, np.nan, 60.0, np.nan]})
    assert E.lower_bounds(df).tolist() == [90.0, 90.0, 50.0, 10.0]


def test_a_driven_routes_bound_is_its_best_speed_profile_and_none_for_a_reversal() -> None:
    from powerfit.experiment.bound import driven_path_bound, energy_lower_bound

    husky = load_platform("husky_a200")
    x = np.linspace(0.0, 5.0, 40)
    line = np.column_stack([x, 0.0 * x])
    best = energy_lower_bound(np.column_stack([np.linspace(0, 5, 251), np.zeros(251)]), husky, voltage_v=25.0)
    assert driven_path_bound(line, husky, voltage_v=25.0) == pytest.approx(best.energy_j, rel=1e-6)
    back = np.vstack([line, line[::-1][1:]])                          # out and back: a back-off's reversal
    assert np.isnan(driven_path_bound(back, husky, voltage_v=25.0))
    arc = np.column_stack([np.cos(np.linspace(0, np.pi, 200)), np.sin(np.linspace(0, np.pi, 200))])
    assert np.isfinite(driven_path_bound(arc, husky, voltage_v=25.0))             # a U-turn on a 1 m arc is a turn
    assert np.isnan(driven_path_bound(line[:1], husky, voltage_v=25.0))


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore")          # dask's own shutdown warnings from the in-test LocalCluster
def test_experiment_energy_runs_both_robots(tmp_path: Path) -> None:
    r = cli("experiment", "energy", "-o", "rep", "--pairs", "1", "--workers", "2", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(tmp_path / "rep" / "results.csv")
    assert COLUMNS <= set(df.columns) and len(df) == 8
    assert set(df["platform"]) == set(E.PLATFORMS) and set(df["planner"]) == {"shortest", "energy"}
    assert df["success"].all() and (df["collisions"] == 0).all()       # judged on the simulator's true pose
    # the bound is the least over the planners' routes and the routes the runs drove, each at its
    # best speed profile: no run spends less than its own route's best (2 % for the speed grid)
    assert (df["lower_bound_j"] <= df["planners_bound_j"]).all() and (df["lower_bound_j"] <= df["driven_bound_j"]).all()
    assert (df["energy_j"] > 0.98 * df["driven_bound_j"]).all() and (df["energy_j"] < 3 * df["lower_bound_j"]).all()
    err = (df["predicted_energy_j"] - df["energy_j"]).abs() / df["energy_j"]
    assert (err[df["platform"] == "turtlebot3_burger"] < 0.05).all()
    report = (tmp_path / "rep" / "report.md").read_text()
    assert report.startswith("# powerfit experiment energy") and "Where the saving comes from" in report
    for name in ("summary.md", "attribution.csv", "energy.png", "paths.png"):
        assert (tmp_path / "rep" / name).exists(), name


@pytest.mark.parametrize(("bad", "word"), [(["--platforms", "roomba"], "roomba"), (["--pairs", "0"], "--pairs 0"),
                                           (["--model", "husky.json"], "PLATFORM=MODEL.json"),
                                           (["--model", "husky_a200=missing.json"], "missing.json"),
                                           (["--platforms", "jackal"], "no bundled power model of 'jackal'")])
def test_experiment_energy_refuses_bad_input(tmp_path: Path, bad: list[str], word: str) -> None:
    r = cli("experiment", "energy", "-o", "rep", *bad, cwd=tmp_path)
    assert r.returncode == 1 and word in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "rep").exists()
