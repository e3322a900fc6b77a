"""The experiment report on known rows: spread only with several seeds, people's column names,
every requested configuration present or its absence said."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from powerfit.experiment.bound import LowerBound
from powerfit.experiment.report import MODE_COLUMNS, mode_table, table_4_3, write_report


def _rows(seeds: int, configs=(1, 2), profiles=("fast",)) -> pd.DataFrame:
    rows = []
    for c in configs:
        for p in profiles:
            for m in ("no_power", "power"):
                for s in range(seeds):
                    rows.append({"scenario": c, "profile": p, "mode": m, "avoid": "potential", "seed": s,
                                 "success": True, "collisions": 0, "recoveries": 0, "status": "reached",
                                 "time_s": 20.0 + s, "energy_j": 150.0 + 10 * s, "compute_s": 1.0,
                                 "lower_bound_j": 100.0, "reference_bound_j": 95.0, "driven_bound_j": 140.0, "prediction_mape_pct": 1.0,
                                 "replans": 0, "replan_s": 0.0})
    return pd.DataFrame(rows)


def _report(tmp_path: Path, df: pd.DataFrame, runs: int, configs: tuple[int, ...]) -> str:
    one = {c: LowerBound(energy_j=100.0, time_s=10.0, length_m=2.0, speeds_mps=np.zeros(3)) for c in configs}
    bounds = {"full": one, "reference": one}
    write_report(tmp_path, df, bounds, [], {"runs": runs, "workers": 1, "scheduler": None, "wall_s": 1.0,
                                            "model": "m.json", "configs": configs,
                                            "leverage": {"note": "the power term cannot save energy on this robot"}})
    return (tmp_path / "report.md").read_text()


def test_one_seed_shows_no_spread_and_says_so(tmp_path: Path) -> None:
    text = _report(tmp_path, _rows(1), 1, (1, 2))
    assert not re.search(r"\d ± \d", text) and "1 seed each, so no spread is shown" in text and "1 seeds" not in text
    assert "The power term cannot save energy on this robot." in text
    tm = mode_table(_rows(1))
    assert "Time sd [s]" not in tm.columns and set(tm.columns) <= set(MODE_COLUMNS.values())
    assert not any("_" in c for c in tm.columns)


def test_several_seeds_show_mean_and_spread(tmp_path: Path) -> None:
    t = table_4_3(_rows(2), "fast")
    assert t.loc[0, "No Power Time Travelled [s]"] == "20.5 ± 0.5"
    assert "Energy sd [J]" in mode_table(_rows(2)).columns
    assert "2 seeds each; means ± standard deviation" in _report(tmp_path, _rows(2), 2, (1, 2))


def test_absent_configurations_are_stated(tmp_path: Path) -> None:
    text = _report(tmp_path, _rows(1, configs=(1, 2), profiles=("fast", "thesis")), 1, (1, 2, 3))
    assert "configuration 3: no runs in the results" in text                      # requested, none came back
    assert "configuration 2: no recalculation runs (the thesis replanned in configurations 1, 3 only" in text
    fast_only = _report(tmp_path / "f", _rows(1), 1, (1, 2)) if (tmp_path / "f").mkdir() is None else ""
    assert "Table 4.3 — no power vs power (thesis profile)\n\nNo runs for this table." in fast_only
    assert "configuration 1: the thesis profile was not requested (--profile)" in fast_only


def test_a_run_the_robot_believed_reached_but_truly_missed_is_not_reached(tmp_path: Path) -> None:
    """Success is the simulator's true pose: a `missed` run (the estimate arrived, the robot did
    not) counts against the mode, and the report says how success is judged."""
    df = _rows(2)
    df.loc[0, ["success", "status"]] = [False, "missed"]
    tm = mode_table(df)
    reached = dict(zip(tm["Mode"], tm["Reached (true pose)"], strict=True))
    assert (reached["no_power"], reached["power"]) == (3, 4)
    assert "true pose ends within 0.10 m of the goal" in _report(tmp_path, df, 2, (1, 2))


def test_the_bound_verdict_names_the_tables_best_row_replan_included() -> None:
    """The report said "MISSED: best profile/mode within 1.15x … 1.34x" while its own table showed
    fast/no_power/replan at 1.14x: the verdict weighs every combination whose runs all reached the
    goal, by the table's own column."""
    from powerfit.experiment.report import targets

    df = _rows(1, profiles=("thesis", "fast"))
    df["energy_j"] = df["profile"].map({"thesis": 134.0, "fast": 140.0})
    replan = df[df["profile"].eq("fast") & df["mode"].eq("no_power")].assign(avoid="replan", energy_j=114.0)
    crashed = replan.assign(mode="power", energy_j=60.0, collisions=1)        # cheap because it stopped early
    df = pd.concat([df, replan, crashed], ignore_index=True)
    verdict = next(t for t in targets(df) if "1.15x" in t[0])
    table = mode_table(df).set_index(["Profile", "Mode", "Avoidance"])["Energy / full-knowledge bound"]
    assert verdict[1] and "fast/no_power/replan" in verdict[0] and verdict[2].startswith("1.14x")
    assert table.min() == table[("fast", "no_power", "replan")] == 1.14     # the crashed run's 0.6x is in neither
