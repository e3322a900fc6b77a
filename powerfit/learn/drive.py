"""Terrain learning as one drive uses it: the believed terrain map, the learner, what it writes.

``nav`` plans on the terrain it believes — the world's own layer, or ``--terrain FILE`` (a learnt
or fused map, or any YAML with a ``terrain:`` section) over the world's obstacles, while the
simulator keeps driving on the world's true ground. :func:`load_terrain_map` reads such a file
(one line on any fault); :func:`learner_for` builds the :class:`~powerfit.learn.online.TerrainLearner`
of a drive when its map has terrain and its model prices it; :func:`write_learnt` writes what
it learnt into the run folder.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from powerfit.core.errors import ConfigError
from powerfit.core.maps import OccupancyMap
from powerfit.core.robot import RobotDescription
from powerfit.core.terrain import TerrainLayer, terrain_confidence, terrain_from_spec
from powerfit.learn.belief import UNKNOWN, TerrainBelief, write_belief
from powerfit.learn.online import PowerLikelihood, TerrainLearner, stand_in_for
from powerfit.model.power import PowerFunction

__all__ = ["LEARNT_STEM", "TerrainMap", "for_planning", "learner_for", "load_terrain_map", "stand_in_for", "world_digest",
           "write_learnt"]

#: the learnt map's files in a run folder: terrain_learnt.yaml, .png, _confidence.png, the evidence
LEARNT_STEM = "terrain_learnt"


@dataclass(frozen=True)
class TerrainMap:
    """A terrain map read from a file: its layer, its confidence where it has one, and where it
    was learnt (the ``learnt:`` block of a learnt or fused map)."""

    layer: TerrainLayer
    confidence: np.ndarray | None
    learnt: dict[str, Any]
    source: Path


def load_terrain_map(path: Path | str) -> TerrainMap:
    """The terrain of ``path``: a learnt or fused map, a vector world or a map_server map with a
    ``terrain:`` section, or a YAML holding only that section."""
    import yaml

    from powerfit.core.yamlio import load_yaml, read_text
    from powerfit.sim.world import BUNDLED_WORLDS, bundled_world

    if str(path) in BUNDLED_WORLDS:
        layer = bundled_world(str(path)).terrain
        if layer is None:
            raise ConfigError(f"{path}: a bundled world of one kind of floor (no terrain); give one with terrain "
                              "(terrain_yard)")
        return TerrainMap(layer, None, {}, Path(str(path)))
    path = Path(path)
    try:
        doc = load_yaml(read_text(path), str(path))
    except FileNotFoundError as err:
        raise ConfigError(f"{path}: no such terrain map; give a learnt map (terrain_learnt.yaml in a run folder, "
                          "or `powerfit map terrain -o`) or a world with a terrain: section") from err
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        raise ConfigError(f"{path}: not a readable YAML terrain map ({type(err).__name__})") from err
    raw = doc.get("terrain") if isinstance(doc, dict) else None
    if raw is None:
        raise ConfigError(f"{path}: no terrain: section; give a world or map with one, or a learnt map "
                          "(terrain_learnt.yaml in a run folder, or `powerfit map terrain -o`)")
    if isinstance(doc, dict) and "image" in doc and "resolution" in doc:        # a map_server map
        from powerfit.core.maps import load_map

        layer = load_map(path).terrain
        assert layer is not None
    elif isinstance(doc, dict) and "obstacles" in doc:                          # a vector world
        from powerfit.sim import resolve_world

        world_layer = resolve_world(str(path)).terrain
        assert world_layer is not None
        layer = world_layer
    else:
        layer = terrain_from_spec(raw, str(path), (np.inf, np.inf, -np.inf, -np.inf))
    learnt = raw.get("learnt") if isinstance(raw, dict) else None
    if learnt is not None and not isinstance(learnt, dict):
        raise ConfigError(f"{path}: terrain.learnt must be a mapping (where the map was learnt)")
    return TerrainMap(layer, terrain_confidence(raw, path, layer), dict(learnt or {}), path)


def for_planning(layer: TerrainLayer, stand_in: str | None) -> TerrainLayer:
    """``layer`` with its ``unknown`` cells as ``stand_in`` (the known class nearest their
    measured energy per metre), so that the planner and the NMPC can price them."""
    if UNKNOWN not in layer.classes:
        return layer
    if stand_in is None:
        raise ConfigError(f"{layer.source}: the map has unknown ground and says nothing of its energy per metre; "
                          "fuse it again with `powerfit map terrain`")
    classes = tuple(c for c in layer.classes if c != UNKNOWN)
    lut = np.array([classes.index(stand_in if c == UNKNOWN else c) for c in layer.classes], np.uint8)
    default = layer.classes[layer.default]
    return TerrainLayer(classes, lut[layer.cells], layer.resolution_m, layer.origin,
                        classes.index(stand_in if default == UNKNOWN else default), layer.source)


def learner_for(m: OccupancyMap, believed: TerrainMap | None, pf: PowerFunction | None, platform: RobotDescription,
                goal: tuple[float, float], *, trust: float, replan_share: float | None, v_max_mps: float,
                omega_max_radps: float, accel_mps2: float) -> TerrainLearner | None:
    """The drive's terrain learner: None on one kind of floor, or with a model that does not
    price the ground (it could not tell one terrain from another)."""
    from powerfit.core.choices import Objective
    from powerfit.nav.predict import predict_path
    from powerfit.routes import lattice_reference

    if m.terrain is None or pf is None or not pf.terrains:
        return None
    confidence = believed.confidence if believed is not None else None
    prior_layer = believed.layer if believed is not None else m.terrain
    belief = TerrainBelief.from_layer(prior_layer, pf.terrains, trust=trust, confidence=confidence)
    likelihood = PowerLikelihood(pf, platform, belief.classes)

    def plan(pose: np.ndarray, layer: TerrainLayer) -> np.ndarray:
        on = dataclasses.replace(m, terrain=layer)
        return lattice_reference(on, (float(pose[0]), float(pose[1]), float(pose[2])), goal, pf.controller, platform,
                                 v_max_mps=v_max_mps, omega_max_radps=omega_max_radps, accel_mps2=accel_mps2,
                                 objective=Objective.energy).path

    def price(path: np.ndarray, layer: TerrainLayer) -> float:
        return predict_path(pf.function, platform, path, v_max_mps=v_max_mps, omega_max_radps=omega_max_radps,
                            accel_mps2=accel_mps2, terrain=layer).energy_j

    return TerrainLearner(belief, likelihood, m.terrain, plan=plan if replan_share is not None else None,
                          price=price, replan_share=replan_share or 0.0)


def world_digest(world: str) -> str:
    """The SHA-256 of a world's file (a bundled world's packaged YAML): runs on one site share it."""
    import hashlib
    from importlib import resources

    from powerfit.sim.world import BUNDLED_WORLDS

    if world in BUNDLED_WORLDS:
        data = resources.files("powerfit").joinpath("data", "worlds", f"{world}.yaml").read_bytes()
    else:
        data = Path(world).read_bytes()
    return hashlib.sha256(data).hexdigest()


def write_learnt(learner: TerrainLearner, folder: Path, meta: dict[str, Any]) -> Path:
    """The learnt map in a run folder (``terrain_learnt.yaml`` and its images and evidence);
    ``meta`` names the robot, the model and the world (``world`` is digested as ``world_sha256``)."""
    world = meta.get("world")
    return write_belief(learner.belief, folder, LEARNT_STEM,
                        {**meta, "world_sha256": world_digest(str(world)) if world is not None else None})
