"""``nav`` learns the ground from its own power: the Husky drives across a lot whose terrain map
leaves out a band of snow; its run folder holds a learnt map that finds the band where it drove,
judged against the simulator's true terrain; ``map terrain`` fuses it into a world ``nav`` drives."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from powerfit.learn.drive import load_terrain_map
from powerfit.sim import resolve_world

LOT = {"name": "lot", "start": [1.0, 3.0, 0.0], "goals": [[13.0, 3.0]],
       "obstacles": [{"type": "wall", "points": [[0, 0], [14, 0], [14, 6], [0, 6], [0, 0]], "thickness": 0.1}],
       "terrain": {"default": "asphalt", "regions": [{"class": "snow", "polygon": [[5, 0], [9, 0], [9, 6], [5, 6]]}]}}


@pytest.mark.timeout(240)
def test_a_drive_finds_the_snow_its_map_left_out(powerfit_here, tmp_path: Path) -> None:
    world, prior = tmp_path / "lot.yaml", tmp_path / "prior.yaml"
    world.write_text(yaml.safe_dump(LOT))
    prior.write_text(yaml.safe_dump({**LOT, "terrain": {"default": "asphalt"}}))     # the band left out
    code, err = powerfit_here("nav", "--world", str(world), "--terrain", str(prior), "--platform", "husky_a200",
                              "--profile", "fast", "--no-power", "-o", "run")
    assert code == 0, err
    run = tmp_path / "run"
    s = json.loads((run / "summary.json").read_text())
    learnt = s["terrain_learning"]
    assert learnt["classes"].get("snow", 0) >= 6 and learnt["changed_cells"] >= 6
    assert learnt["filter_ms_median"] < 5.0          # (a hang guard, not a timing: the benchmark times it)
    tmap = load_terrain_map(run / "terrain_learnt.yaml")
    truth = resolve_world(str(world)).terrain
    import pandas as pd

    log = pd.read_parquet(run / "log.parquet")
    moving = log[log["odom_v_mps"].abs() > 0.1]
    est, true = moving[["x", "y"]].to_numpy(float), moving[["true_x", "true_y"]].to_numpy(float)
    learnt_at = np.asarray(tmap.layer.names_at(est))
    true_at = np.asarray(truth.names_at(true))
    inside = np.abs(est[:, 0] - 7.0) < 1.7              # well inside the band, and well outside it
    outside = np.abs(est[:, 0] - 7.0) > 2.3
    assert (learnt_at[inside] == "snow").mean() >= 0.9 and (true_at[inside] == "snow").all()
    assert (learnt_at[outside] == "asphalt").mean() >= 0.9
    assert np.nanmedian(np.asarray(log["terrain"] == "asphalt")) == 1.0   # it believed the map as it drove
    # the run fuses into a site map: a world with the band where it was learnt
    code, err = powerfit_here("map", "terrain", "run", "--prior", str(prior), "-o", "site.yaml")
    assert code == 0, err
    site = resolve_world(str(tmp_path / "site.yaml")).terrain
    assert site.names_at(np.array([[7.0, 3.0], [2.0, 3.0], [7.0, 5.7]])) == ["snow", "asphalt", "asphalt"]
