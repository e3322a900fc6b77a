"""A site's terrain map from its runs: ``powerfit map terrain RUNS... --prior WORLD -o site.yaml``.

Each run folder of ``nav`` on a terrain map holds what it measured as evidence (summed log
likelihoods per cell and class, with no prior in them: :mod:`powerfit.learn.belief`). Fusing
adds the runs' evidence to the prior's belief — each measurement counted once, whatever order
the runs come in — and writes the prior world again with the fused terrain in place of its own:
``site.yaml`` (and ``site.png``, ``site_confidence.png``, ``site_evidence.npz`` beside it) is a
world ``nav --world`` drives on, or a terrain map ``nav --terrain`` believes over another world's
obstacles. Runs of another robot, of another world or of another grid, a run already in the
prior, or a run without a learnt map are refused, naming the run, and nothing is written.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from powerfit.core.errors import ConfigError
from powerfit.learn.belief import TerrainBelief, read_evidence, write_belief
from powerfit.learn.drive import LEARNT_STEM, TerrainMap, load_terrain_map

__all__ = ["RunEvidence", "fuse_runs", "read_run_evidence", "write_site"]


@dataclass(frozen=True)
class RunEvidence:
    """One run's learnt map: its grid and classes, its evidence and where it was learnt."""

    folder: Path
    terrain: TerrainMap
    arrays: dict[str, np.ndarray]

    @property
    def learnt(self) -> dict[str, Any]:
        return self.terrain.learnt


def read_run_evidence(folder: Path) -> RunEvidence:
    """A run folder's learnt terrain (``terrain_learnt.yaml`` and its evidence), checked."""
    folder = Path(folder)
    path = folder / f"{LEARNT_STEM}.yaml"
    if not path.is_file():
        why = "not a run folder" if not (folder / "summary.json").is_file() else \
            "the run learnt no terrain (one kind of floor, a model that does not price the ground, or learn_terrain off)"
        raise ConfigError(f"{folder}: no {path.name}: {why}; pass run folders of `powerfit nav` on a terrain map")
    tmap = load_terrain_map(path)
    evidence = folder / str(tmap.learnt.get("evidence", ""))
    arrays = read_evidence(evidence, tmap.layer.classes, tmap.layer.cells.shape)
    return RunEvidence(folder, tmap, arrays)


def fuse_runs(prior: TerrainMap, runs: list[RunEvidence], *, trust: float) -> TerrainBelief:
    """The prior's belief (its classes, ``trust`` or its own confidence) with every run's
    evidence added (see the module docstring for what is refused)."""
    if not runs:
        raise ConfigError("no runs to fuse; pass the run folders of `powerfit nav` on this site")
    first = runs[0]
    platform, world = first.learnt.get("platform"), first.learnt.get("world_sha256")
    prior_platform = prior.learnt.get("platform")
    if prior_platform is not None and prior_platform != platform:
        raise ConfigError(f"{first.folder}: a run of the {platform}, and {prior.source} was learnt by the "
                          f"{prior_platform}: fuse one robot's runs (another robot draws other watts)")
    fused_before = set(prior.learnt.get("runs") or [])
    seen: dict[str, Path] = {}
    for run in runs:
        if run.learnt.get("platform") != platform:
            raise ConfigError(f"{run.folder}: a run of the {run.learnt.get('platform')}, and {first.folder} of the "
                              f"{platform}: fuse one robot's runs (another robot draws other watts)")
        if run.learnt.get("world_sha256") != world:
            raise ConfigError(f"{run.folder}: driven on another world ({run.learnt.get('world')}) than "
                              f"{first.folder} ({first.learnt.get('world')}): fuse one site's runs")
        sha = str(run.learnt.get("evidence_sha256"))
        if sha in fused_before:
            raise ConfigError(f"{run.folder}: already fused into {prior.source}; leave it out (its measurements "
                              "would count twice)")
        if sha in seen:
            raise ConfigError(f"{run.folder}: the same evidence as {seen[sha]}; pass each run once")
        seen[sha] = run.folder
    classes = first.terrain.layer.classes
    belief = TerrainBelief.from_layer(prior.layer, classes, trust=trust, confidence=prior.confidence,
                                      cell_m=first.terrain.layer.resolution_m)
    for run in runs:
        layer = run.terrain.layer
        if (layer.cells.shape != belief.shape or abs(layer.resolution_m - belief.resolution_m) > 1e-9
                or not np.allclose(layer.origin, belief.origin, atol=1e-6)):
            raise ConfigError(f"{run.folder}: its learnt terrain lies on another grid ({layer.cells.shape[1]}x"
                              f"{layer.cells.shape[0]} cells of {layer.resolution_m:g} m at "
                              f"{tuple(round(v, 3) for v in layer.origin)}) than {prior.source}'s "
                              f"({belief.shape[1]}x{belief.shape[0]} at {tuple(round(v, 3) for v in belief.origin)}): "
                              "fuse runs of the prior's world")
        if layer.classes != belief.classes:
            raise ConfigError(f"{run.folder}: its learnt terrain tells {', '.join(layer.classes)} apart, the prior "
                              f"{', '.join(belief.classes)}: another model's")
        belief.evidence += run.arrays["evidence"]
        belief.energy_j += run.arrays["energy_j"]
        belief.distance_m += run.arrays["distance_m"]
        belief.samples += run.arrays["samples"].astype(np.int64)
    return belief


def write_site(belief: TerrainBelief, prior_source: str, runs: list[RunEvidence], output: Path, *,
               trust: float, force: bool = False) -> Path:
    """``output`` (a world YAML): the prior world with the fused terrain, its images and evidence
    beside it, all or nothing."""
    import yaml

    from powerfit.core.outputs import all_or_nothing, check_outputs

    stem = output.stem
    doc = _prior_document(prior_source)
    files = [output, output.with_name(f"{stem}.png"), output.with_name(f"{stem}_confidence.png"),
             output.with_name(f"{stem}_evidence.npz")]
    check_outputs(files, force=force)
    first = runs[0].learnt
    meta = {"platform": first.get("platform"), "platform_sha256": first.get("platform_sha256"),
            "world": first.get("world"), "world_sha256": first.get("world_sha256"), "prior": prior_source,
            "trust": trust, "runs": sorted(str(r.learnt.get("evidence_sha256")) for r in runs),
            "run_folders": [str(r.folder) for r in runs]}
    with all_or_nothing(files):
        output.parent.mkdir(parents=True, exist_ok=True)
        write_belief(belief, output.parent, stem, meta)
        learnt = yaml.safe_load(output.read_text(encoding="utf-8"))
        if doc is not None:                     # the prior world, its terrain the fused one
            doc["terrain"] = learnt["terrain"]
            output.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return output


def _prior_document(source: str) -> dict[str, Any] | None:
    """The prior world's YAML document (a bundled world's or a file's), None for a prior that is
    only a terrain map."""
    from importlib import resources

    from powerfit.core.yamlio import load_yaml, read_text
    from powerfit.sim.world import BUNDLED_WORLDS

    if source in BUNDLED_WORLDS:
        text = resources.files("powerfit").joinpath("data", "worlds", f"{source}.yaml").read_text()
    else:
        text = read_text(source)
    doc = load_yaml(text, source)
    if not isinstance(doc, dict) or not ("obstacles" in doc or "image" in doc):
        return None
    if "image" in doc:                           # a map_server map: its image where the site file is
        image = Path(str(doc["image"]))
        doc["image"] = str(image if image.is_absolute() else (Path(source).parent / image).resolve())
    return doc
