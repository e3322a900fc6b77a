"""``powerfit experiment site``: the wrong prior is wrong where it says, the patrol's legs cross
the field, the per-mission table and the targets are computed from the runs as stated; bad
settings are refused before any work."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from powerfit.core.errors import ConfigError
from powerfit.experiment.site import PATROL, mission_points, missions, wrong_prior
from powerfit.experiment.site_experiment import prepare_site
from powerfit.experiment.site_report import mission_table, site_targets
from powerfit.sim.world import world_from_dict
from powerfit.sim.yards import yard


def test_the_prior_is_wrong_in_the_stated_share_of_regions() -> None:
    world = yard(8)
    n = len(world["terrain"]["regions"])
    prior, changes = wrong_prior(world, 0.3, 0)
    assert len(changes) == round(0.3 * n)
    left_out = sum("left out" in c for c in changes)
    assert len(prior["terrain"]["regions"]) == n - left_out
    true_layer = world_from_dict(world, "w.yaml").terrain
    prior_layer = world_from_dict(prior, "p.yaml").terrain
    xy = np.stack(np.meshgrid(np.arange(0.25, 38.0, 0.5), np.arange(0.25, 29.0, 0.5)), -1).reshape(-1, 2)
    differ = np.mean(np.asarray(true_layer.names_at(xy)) != np.asarray(prior_layer.names_at(xy)))
    assert 0.01 < differ < 0.5                      # wrong in places, not everywhere
    assert wrong_prior(world, 0.0, 0)[1] == [] and wrong_prior(world, 0.3, 0) == (prior, changes)
    with pytest.raises(ConfigError, match=r"--wrong 1\.5"):
        wrong_prior(world, 1.5, 0)


def test_the_patrol_starts_at_the_yards_pair_and_each_leg_crosses_the_field() -> None:
    world = yard(8)
    pts = mission_points(world)
    assert len(pts) == PATROL and pts[0][:2] == tuple(world["start"][:2]) and pts[1][:2] == tuple(world["goals"][0])
    legs = missions(world, 2 * PATROL)
    assert legs[PATROL] == legs[0] and all(np.hypot(g[0] - s[0], g[1] - s[1]) >= 15.0 for s, g in legs)


def _runs() -> pd.DataFrame:
    """Eight missions: shortest 1000 J each; full knowledge 800 J; the prior 950 J; the learning
    arm 950 J in the first round and 810 J in the second."""
    rows = []
    for m in range(1, 9):
        for arm, e in (("shortest", 1000.0), ("full", 800.0), ("prior", 950.0), ("learn", 950.0 if m <= 4 else 810.0)):
            row = {"arm": arm, "mission": m, "energy_j": e, "success": True, "collisions": 0}
            if arm == "learn":
                row.update(cells_driven=40, cells_right=39 if m > 4 else 30, accuracy=0.0, filter_ms_median=0.3,
                           filter_ms_p99=0.6, filter_ms_max=2.0, terrain_replans=0)
            rows.append(row)
    return pd.DataFrame(rows)


def test_the_targets_are_measured_over_the_second_round() -> None:
    df = _runs()
    table = mission_table(df)
    assert table.loc[0, "full_saving_pct"] == pytest.approx(20.0)
    assert table.loc[0, "learn_share_of_full"] == pytest.approx(0.25)
    assert table.loc[7, "learn_share_of_full"] == pytest.approx(0.95)
    targets = site_targets(table, df)
    saving, recovered, accuracy, timing, success = targets
    assert recovered[1] and recovered[2] == "93 % of 600 J"           # (950 - 810) / (950 - 800)
    assert "missions 5-8" in saving[0] and saving[1] and saving[2].startswith("95 %")
    assert "the prior alone 25 %" in saving[2]
    assert accuracy[1] and "97.5 % of 160 cells" in accuracy[2]
    assert timing[1] and success[1]
    # a site where full knowledge saves nothing measurable is said so, not scored
    flat = df.assign(energy_j=df["energy_j"].where(df["arm"] != "full", 995.0))
    saving = site_targets(mission_table(flat), flat)[0]
    assert not saving[1] and "not measurable" in saving[2]


def test_bad_settings_are_refused_before_any_work() -> None:
    for kw, msg in (({"missions": 0}, "--missions 0"), ({"yard": -1}, "--yard -1"), ({"wrong": 2.0}, "--wrong 2"),
                    ({"seed": -3}, "--seed -3")):
        args = {"yard": 8, "missions": 8, "wrong": 0.3, "seed": 0, "time_limit_s": 300.0, **kw}
        with pytest.raises(ConfigError, match=msg):
            prepare_site(**args)
