"""``powerfit map terrain``: a site's runs fused over the prior into a world nav drives on, each
measurement counted once; runs of another robot or world, a run already fused, a run given twice
or without a learnt map: one line, exit 1, nothing written."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from powerfit.learn.belief import TerrainBelief, write_belief
from powerfit.learn.drive import load_terrain_map, world_digest
from powerfit.sim import VectorWorld, resolve_world

WORLD = {"name": "lot", "start": [1.0, 2.0, 0.0], "goals": [[7.0, 2.0]],
         "obstacles": [{"type": "wall", "points": [[0, 0], [8, 0], [8, 4], [0, 4], [0, 0]], "thickness": 0.1}],
         "terrain": {"default": "asphalt", "regions": [{"class": "snow", "polygon": [[4, 0], [6, 0], [6, 4], [4, 4]]}]}}


def _run(folder: Path, world: Path, at: tuple[float, float], favour: int, *, platform: str = "husky_a200") -> Path:
    """A run folder whose learnt map says the cell at ``at`` is class ``favour`` (3 measurements)."""
    folder.mkdir()
    (folder / "summary.json").write_text("{}")
    layer = resolve_world(str(world)).terrain
    b = TerrainBelief.from_layer(layer, ("asphalt", "ice", "sandy_loam", "snow"), trust=0.7)
    cell = b.cell_of(np.array(at))
    for _ in range(3):
        ll = np.full(len(b.classes), -6.0)
        ll[favour] = 0.0
        b.add(cell, ll, energy_j=60.0, distance_m=0.2)
    write_belief(b, folder, "terrain_learnt", {"platform": platform, "world": str(world),
                                               "world_sha256": world_digest(str(world))})
    return folder


@pytest.fixture
def site(tmp_path: Path) -> tuple[Path, Path, Path]:
    world = tmp_path / "lot.yaml"
    world.write_text(yaml.safe_dump(WORLD))
    return world, _run(tmp_path / "r1", world, (1.2, 1.2), 3), _run(tmp_path / "r2", world, (5.2, 1.2), 0)


def test_runs_fuse_over_the_prior_into_a_world_nav_drives_on(powerfit_here, site, tmp_path: Path) -> None:
    world, r1, r2 = site
    code, err = powerfit_here("map", "terrain", str(r1), str(r2), "--prior", str(world), "-o", "site.yaml")
    assert code == 0, err
    out = tmp_path / "site.yaml"
    w = resolve_world(str(out))                       # a world: the prior's obstacles, the fused terrain
    assert isinstance(w, VectorWorld) and w.goals == ((7.0, 2.0),) and w.terrain is not None
    assert w.terrain.names_at(np.array([[1.2, 1.2], [5.2, 1.2], [3.0, 3.0], [5.2, 3.6]])) == \
        ["snow", "asphalt", "asphalt", "snow"]        # each run's cell learnt; the rest as the prior said
    tmap = load_terrain_map(out)
    assert tmap.confidence is not None and sorted(tmap.learnt["run_folders"]) == sorted([str(r1), str(r2)])
    # a run already in a fused map would count twice
    code, err = powerfit_here("map", "terrain", str(r1), "--prior", str(out), "-o", "again.yaml")
    assert code == 1 and "already fused into" in err and not (tmp_path / "again.yaml").exists()


def test_runs_that_are_not_one_sites_are_refused(powerfit_here, site, tmp_path: Path) -> None:
    world, r1, _ = site
    other = tmp_path / "other.yaml"
    other.write_text(yaml.safe_dump({**WORLD, "name": "other", "goals": [[6.0, 2.0]]}))
    r3 = _run(tmp_path / "r3", other, (1.2, 1.2), 0)
    jackal = _run(tmp_path / "r4", world, (1.2, 1.2), 0, platform="jackal")
    bare = tmp_path / "bare"
    bare.mkdir()
    (bare / "summary.json").write_text("{}")
    for runs, expect in (([r1, r3], "driven on another world"), ([r1, jackal], "a run of the jackal"),
                         ([r1, r1], "given twice"), ([bare], "the run learnt no terrain")):
        code, err = powerfit_here("map", "terrain", *map(str, runs), "--prior", str(world), "-o", "site.yaml")
        assert code == 1 and expect in err, err
        assert len(err.strip().splitlines()) == 1 and not (tmp_path / "site.yaml").exists()
    small = tmp_path / "small.yaml"                   # a prior of another size: another grid
    small.write_text(yaml.safe_dump({**WORLD, "obstacles": [{"type": "wall", "points": [[0, 0], [5, 0], [5, 4],
                                                                                       [0, 4], [0, 0]], "thickness": 0.1}],
                                     "terrain": {"default": "asphalt"}}))
    code, err = powerfit_here("map", "terrain", str(r1), "--prior", str(small), "-o", "site.yaml")
    assert code == 1 and "on another grid" in err and not (tmp_path / "site.yaml").exists()
