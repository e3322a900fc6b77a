"""The terrain belief: a prior, the evidence of the robot's own power, and the posterior they make;
the likelihood of a measured power under each class; a learnt map on disk and read back."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from powerfit.core.errors import ConfigError
from powerfit.core.robot import load_platform
from powerfit.core.terrain import terrain_from_spec
from powerfit.export import load_power
from powerfit.learn.belief import UNKNOWN, UNKNOWN_PRIOR, TerrainBelief, read_evidence, write_belief
from powerfit.learn.drive import for_planning, load_terrain_map
from powerfit.learn.online import PowerLikelihood
from powerfit.model.modelfile import bundled_model

HUSKY = load_platform("husky_a200")
CLASSES = ("asphalt", "snow")


def _layer():
    """An 8 x 4 m yard of asphalt with a snow patch from x = 4 to 6."""
    return terrain_from_spec({"default": "asphalt", "regions": [
        {"class": "snow", "polygon": [[4, 0], [6, 0], [6, 4], [4, 4]]}]}, "yard.yaml", (0, 0, 8, 4))


def test_the_prior_holds_the_map_with_its_trust_and_evidence_moves_it() -> None:
    b = TerrainBelief.from_layer(_layer(), CLASSES, trust=0.7)
    assert b.classes == ("asphalt", "snow", UNKNOWN)
    p = b.posterior()
    cell = b.cell_of(np.array([1.2, 1.2]))
    assert cell is not None
    assert p[:, cell[0], cell[1]] == pytest.approx([0.7, 1 - 0.7 - UNKNOWN_PRIOR, UNKNOWN_PRIOR])
    snow = b.cell_of(np.array([5.1, 1.2]))
    assert snow is not None and int(np.argmax(p[:, snow[0], snow[1]])) == 1
    # two measurements that favour snow by 2 nats each outweigh the prior's log(0.7/0.29) = 0.88
    for _ in range(2):
        b.add(cell, np.array([-3.0, -1.0, -6.0]), energy_j=50.0, distance_m=0.2)
    k, conf = b.best()
    assert b.classes[k[cell]] == "snow" and conf[cell] > 0.9
    assert b.energy_per_m()[cell] == pytest.approx(250.0) and b.driven.sum() == 1


def test_evidence_reaches_into_its_own_region_of_the_prior_but_not_across_it() -> None:
    """A driven cell's evidence spreads to undriven cells near it on the same prior region (a wrong
    region is wrong beyond the robot's track), not across into the next region."""
    b = TerrainBelief.from_layer(_layer(), CLASSES, trust=0.7)
    here = b.cell_of(np.array([3.7, 2.0]))                   # asphalt, beside the snow patch at x = 4
    assert here is not None
    for _ in range(5):
        b.add(here, np.array([-8.0, 0.0, -8.0]), energy_j=100.0, distance_m=0.2)
    k, _ = b.best()
    near, across, far = (b.cell_of(np.array(p)) for p in ([3.2, 2.0], [4.3, 2.0], [0.3, 2.0]))
    assert b.classes[k[near]] == "snow"                      # 0.5 m off on the same asphalt
    assert b.classes[k[across]] == "snow"                    # the snow patch keeps its own
    assert b.classes[k[far]] == "asphalt"                    # 3.4 m off: beyond the spread
    spread = b.spread()
    assert spread[:, across[0], across[1]] == pytest.approx(0.0)   # nothing crossed the region's edge


def test_the_likelihood_names_the_ground_whose_prediction_the_measurement_matches() -> None:
    pf = load_power(bundled_model("husky_a200", terrain=True))
    classes = (*pf.terrains, UNKNOWN)
    lik = PowerLikelihood(pf, HUSKY, classes)
    predicted = lik.predict(1.0, 0.0, 0.0, 0.0, 0.9, 25.0)
    for i, name in enumerate(pf.terrains):
        ll = lik(float(predicted[i]), predicted)
        best = classes[int(np.argmax(ll))]
        # the model prices ice as asphalt (no ice term in its expression): those two tie
        assert best == name or {best, name} <= {"asphalt", "ice"}
    ll = lik(3.0 * float(predicted.max()) + 500.0, predicted)     # no class explains this draw
    assert classes[int(np.argmax(ll))] == UNKNOWN


def test_a_learnt_map_is_written_in_the_map_form_and_read_back(tmp_path: Path) -> None:
    b = TerrainBelief.from_layer(_layer(), CLASSES, trust=0.7)
    cell = b.cell_of(np.array([1.2, 1.2]))
    b.add(cell, np.array([-9.0, -1.0, -9.0]), energy_j=30.0, distance_m=0.1)
    path = write_belief(b, tmp_path, "terrain_learnt", {"platform": "husky_a200"})
    doc = yaml.safe_load(path.read_text())
    assert doc["terrain"]["classes"] == {0: "asphalt", 1: "snow", 2: UNKNOWN}
    tmap = load_terrain_map(path)
    assert tmap.layer.classes == b.classes and tmap.layer.cells.shape == b.shape
    assert tmap.layer.names_at(np.array([[1.2, 1.2]])) == ["snow"]
    assert tmap.confidence is not None and tmap.confidence.shape == b.shape
    arrays = read_evidence(tmp_path / tmap.learnt["evidence"], tmap.layer.classes, b.shape)
    assert np.allclose(arrays["evidence"], b.evidence) and arrays["samples"].sum() == 1
    # a learnt map's unknown ground is planned on as the known class named for it
    assert UNKNOWN not in for_planning(tmap.layer, "snow").classes


def test_a_confidence_or_evidence_that_is_not_of_the_map_is_refused(tmp_path: Path) -> None:
    b = TerrainBelief.from_layer(_layer(), CLASSES, trust=0.7)
    path = write_belief(b, tmp_path, "terrain_learnt", {})
    Image.fromarray(np.zeros((3, 3), np.uint8), mode="L").save(tmp_path / "terrain_learnt_confidence.png")
    with pytest.raises(ConfigError, match=r"confidence image terrain_learnt_confidence\.png is 3x3 pixels"):
        load_terrain_map(path)
    np.savez(tmp_path / "bad.npz", evidence=np.zeros((2, 2, 2)), energy_j=np.zeros((2, 2)),
             distance_m=np.zeros((2, 2)), samples=np.zeros((2, 2)))
    with pytest.raises(ConfigError, match="not of one map"):
        read_evidence(tmp_path / "bad.npz", b.classes, b.shape)
    (tmp_path / "pickled.npz").write_bytes(b"\x80\x04not a zip")
    with pytest.raises(ConfigError, match="not a terrain evidence file"):
        read_evidence(tmp_path / "pickled.npz", b.classes, b.shape)
    with pytest.raises(ConfigError, match="trust 1: a probability"):
        TerrainBelief.from_layer(_layer(), CLASSES, trust=1.0)
