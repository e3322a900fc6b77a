"""What the robot believes the ground is, cell by cell: a prior, the evidence of its own power,
and the posterior they make.

A :class:`TerrainBelief` is a grid of cells (0.5 m by default: a wheel's track across a cell
is about one control period of driving, so each driven cell gathers several measurements) over
the terrain classes the robot can tell apart plus ``unknown``. It keeps the prior's log
probabilities and, apart from them, the summed log likelihoods of the measurements (the
*evidence*), so that runs fuse by adding their evidence to one prior — no run's measurements
are counted twice, and a prior can be swapped. Each cell also sums the measured energy and the
distance driven on it: ground that no class explains is reported with its own energy per metre.

On disk (:func:`write_belief`, :func:`read_evidence`) a belief is the terrain issue's map form —
``terrain: {image, classes, resolution, origin, default, confidence}`` in a YAML, the class
image and an 8-bit confidence image beside it — plus ``terrain_evidence.npz`` (numpy arrays only,
loaded without pickles: a file is data) and, in the section, a ``learnt:`` block saying which
robot, world and model made it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from powerfit.core.errors import ConfigError
from powerfit.core.terrain import MAX_CLASSES, TerrainLayer

__all__ = ["BELIEF_CELL_M", "EVIDENCE_FILE", "UNKNOWN", "UNKNOWN_PRIOR", "TerrainBelief", "read_evidence",
           "write_belief"]

#: the class of ground that no terrain the model knows explains
UNKNOWN = "unknown"
#: a belief cell (m): about a Husky's half-width, so a drive across a cell spans several periods
BELIEF_CELL_M = 0.5
#: the prior probability of ``unknown`` in every cell: small, so that only persistent misfit reaches it
UNKNOWN_PRIOR = 0.01
#: how far a driven cell's evidence reaches into its undriven region (m, the Gaussian's sigma)
SPREAD_M = 1.0
#: the most a driven cell's evidence against a class counts in its neighbours (nats)
SPREAD_NATS = 4.0
#: the evidence file of a learnt map
EVIDENCE_FILE = "terrain_evidence.npz"
#: the arrays an evidence file holds, with their dimensions (classes, rows, columns)
_ARRAYS = {"evidence": 3, "energy_j": 2, "distance_m": 2, "samples": 2}


@dataclass
class TerrainBelief:
    """Per-cell beliefs over ``classes`` (the last is :data:`UNKNOWN`).

    Attributes:
        classes: terrain names; the last is ``unknown``.
        prior: (classes, rows, cols) log prior probabilities.
        evidence: (classes, rows, cols) summed log likelihoods of the measurements.
        energy_j, distance_m: (rows, cols) measured battery energy and distance driven per cell.
        samples: (rows, cols) measurements per cell.
        resolution_m, origin: the grid (row 0 at ``origin`` y, as an occupancy map).
        default: the class outside the grid (the prior's).
    """

    classes: tuple[str, ...]
    prior: np.ndarray
    evidence: np.ndarray
    energy_j: np.ndarray
    distance_m: np.ndarray
    samples: np.ndarray
    resolution_m: float
    origin: tuple[float, float]
    default: str
    _labels: np.ndarray | None = field(default=None, repr=False, compare=False)

    @classmethod
    def from_layer(cls, layer: TerrainLayer, classes: tuple[str, ...], *, trust: float,
                   confidence: np.ndarray | None = None, cell_m: float = BELIEF_CELL_M) -> TerrainBelief:
        """A belief whose prior is ``layer``: each cell its class with probability ``trust`` (or
        the cell's ``confidence``, a grid of the layer's shape), ``unknown`` :data:`UNKNOWN_PRIOR`,
        the rest shared evenly by the other ``classes``. A layer class outside ``classes`` is
        added to them."""
        if not 0.0 < trust < 1.0:
            raise ConfigError(f"terrain trust {trust:g}: a probability strictly between 0 and 1")
        names = tuple(dict.fromkeys([*classes, *layer.classes, UNKNOWN] if UNKNOWN not in (*classes, *layer.classes)
                                    else [*(c for c in (*classes, *layer.classes) if c != UNKNOWN), UNKNOWN]))
        if len(names) > MAX_CLASSES:
            raise ConfigError(f"{layer.source}: {len(names)} terrain classes; at most {MAX_CLASSES}")
        rows0, cols0 = layer.cells.shape
        shape = (max(1, int(np.ceil(rows0 * layer.resolution_m / cell_m))),
                 max(1, int(np.ceil(cols0 * layer.resolution_m / cell_m))))
        at = layer.on_grid(layer.origin, cell_m, shape)            # the layer's class at each cell centre
        index = np.array([names.index(c) for c in layer.classes])[at]
        if confidence is None:
            conf = np.full(shape, trust)
        else:
            rows = np.clip(((np.arange(shape[0]) + 0.5) * cell_m / layer.resolution_m).astype(int), 0, rows0 - 1)
            cols = np.clip(((np.arange(shape[1]) + 0.5) * cell_m / layer.resolution_m).astype(int), 0, cols0 - 1)
            conf = np.asarray(confidence, float)[np.ix_(rows, cols)]
        k = len(names)
        conf = np.clip(conf, 1.0 / k, 1.0 - UNKNOWN_PRIOR - 1e-6)     # never certain, never below even odds
        rest = (1.0 - conf - UNKNOWN_PRIOR) / max(1, k - 2)
        prob = np.broadcast_to(rest, (k, *shape)).copy()
        prob[-1] = UNKNOWN_PRIOR
        np.put_along_axis(prob, index[None], conf[None], axis=0)
        zeros = np.zeros(shape)
        return cls(names, np.log(prob), np.zeros((k, *shape)), zeros.copy(), zeros.copy(), zeros.astype(np.int64),
                   cell_m, layer.origin, layer.classes[layer.default])

    @property
    def shape(self) -> tuple[int, int]:
        return self.energy_j.shape      # type: ignore[return-value]

    def cell_of(self, xy: np.ndarray) -> tuple[int, int] | None:
        """The (row, column) of the cell under ``xy``, None outside the grid."""
        c = int(np.floor((xy[0] - self.origin[0]) / self.resolution_m))
        r = int(np.floor((xy[1] - self.origin[1]) / self.resolution_m))
        rows, cols = self.shape
        return (r, c) if 0 <= r < rows and 0 <= c < cols else None

    def add(self, cell: tuple[int, int], loglik: np.ndarray, energy_j: float, distance_m: float) -> None:
        """One measurement's log likelihood per class, and its energy and distance, in ``cell``."""
        r, c = cell
        self.evidence[:, r, c] += loglik
        self.energy_j[r, c] += energy_j
        self.distance_m[r, c] += distance_m
        self.samples[r, c] += 1

    def spread(self) -> np.ndarray:
        """(classes, rows, cols) the evidence as the posterior counts it: a driven cell's own; an
        undriven cell's, that of the driven cells near it on the same region of the prior (one
        class, connected) — ground is laid in regions, so a region the robot found wrong
        near its edge is probably wrong further in — weighted by a Gaussian of
        :data:`SPREAD_M` and averaged where several are near, each cell's vote capped at
        :data:`SPREAD_NATS` (a neighbour is never surer than a cell crossed once).
        Rasterised with scipy.ndimage (a compiled, separable Gaussian and connected labels)."""
        from scipy import ndimage

        driven = self.samples > 0
        out = self.evidence.copy()
        if not driven.any():
            return out
        regions = self._regions()
        # each driven cell's vote, relative to its likeliest class and capped: a cell driven over for
        # a long time is no surer of its neighbours than one crossed once
        vote = np.maximum(self.evidence - self.evidence.max(axis=0, keepdims=True), -SPREAD_NATS)
        sigma = SPREAD_M / self.resolution_m
        norm = 2.0 * np.pi * sigma**2                 # gaussian_filter's kernel sums to 1; its peak here is 1
        for label in np.unique(regions[driven]):
            inside = regions == label
            src = (driven & inside).astype(float)
            den = ndimage.gaussian_filter(src, sigma, mode="constant", truncate=2.5) * norm
            take = inside & ~driven & (den > 1e-3)
            if not take.any():
                continue
            for k in range(len(self.classes)):
                num = ndimage.gaussian_filter(vote[k] * src, sigma, mode="constant", truncate=2.5) * norm
                out[k][take] = num[take] / np.maximum(den[take], 1.0)
        return out

    def _regions(self) -> np.ndarray:
        """(rows, cols) a label per connected region of one prior class."""
        from scipy import ndimage

        if self._labels is None:
            cls = np.argmax(self.prior, axis=0)
            labels = np.zeros(cls.shape, np.int64)
            for k in np.unique(cls):
                lab, _ = ndimage.label(cls == k, structure=np.ones((3, 3)))
                labels[lab > 0] = lab[lab > 0] + labels.max()
            self._labels = labels
        return self._labels

    def posterior(self) -> np.ndarray:
        """(classes, rows, cols) posterior probabilities (the prior and :meth:`spread` evidence)."""
        z = self.prior + self.spread()
        z = z - z.max(axis=0, keepdims=True)
        p = np.exp(z)
        out: np.ndarray = p / p.sum(axis=0, keepdims=True)
        return out

    def best(self) -> tuple[np.ndarray, np.ndarray]:
        """(class index, its probability) per cell."""
        p = self.posterior()
        k = np.argmax(p, axis=0)
        return k, np.take_along_axis(p, k[None], axis=0)[0]

    @property
    def driven(self) -> np.ndarray:
        """(rows, cols) whether the robot drove on the cell."""
        out: np.ndarray = self.distance_m > 0
        return out

    def energy_per_m(self) -> np.ndarray:
        """(rows, cols) measured energy per metre driven (J/m), NaN where nothing was driven."""
        with np.errstate(invalid="ignore", divide="ignore"):
            out: np.ndarray = np.where(self.driven, self.energy_j / np.maximum(self.distance_m, 1e-12), np.nan)
        return out

    def layer(self, source: str = "<learnt terrain>", stand_in: dict[str, str] | None = None) -> TerrainLayer:
        """The most probable class per cell as a :class:`TerrainLayer`; ``stand_in`` names the
        class each ``unknown`` cell is planned on (without it, ``unknown`` is a class of its own)."""
        k, _ = self.best()
        classes = self.classes
        default = classes.index(self.default) if self.default in classes else 0
        if stand_in and UNKNOWN in stand_in:
            k = np.where(k == len(classes) - 1, classes.index(stand_in[UNKNOWN]), k)
        return TerrainLayer(classes, k.astype(np.uint8), self.resolution_m, self.origin, default, source)


def write_belief(belief: TerrainBelief, folder: Path, stem: str, meta: dict[str, Any]) -> Path:
    """Write ``belief`` in ``folder`` as ``{stem}.yaml`` (the map form of the module docstring),
    ``{stem}.png``, ``{stem}_confidence.png`` and the evidence file; the YAML's path."""
    import yaml
    from PIL import Image

    from powerfit.core.outputs import sha256_of

    k, conf = belief.best()
    Image.fromarray(k[::-1].astype(np.uint8), mode="L").save(folder / f"{stem}.png")
    Image.fromarray(np.round(conf[::-1] * 255).astype(np.uint8), mode="L").save(folder / f"{stem}_confidence.png")
    evidence = folder / (EVIDENCE_FILE if stem == "terrain_learnt" else f"{stem}_evidence.npz")
    with evidence.open("wb") as fh:
        np.savez_compressed(fh, evidence=belief.evidence, energy_j=belief.energy_j, distance_m=belief.distance_m,
                            samples=belief.samples)
    per_m = belief.energy_per_m()
    unknown = (k == len(belief.classes) - 1) & belief.driven
    learnt = {**meta, "evidence": evidence.name, "evidence_sha256": sha256_of(evidence),
              "cells_driven": int(belief.driven.sum()), "unknown_cells": int(unknown.sum()),
              "unknown_energy_per_m": round(float(np.nanmedian(per_m[unknown])), 1) if unknown.any() else None}
    doc = {"terrain": {"image": f"{stem}.png", "classes": dict(enumerate(belief.classes)),
                       "resolution": belief.resolution_m, "origin": [float(v) for v in belief.origin],
                       "default": belief.default, "confidence": f"{stem}_confidence.png", "learnt": learnt}}
    path = folder / f"{stem}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return path


def read_evidence(path: Path, classes: tuple[str, ...], shape: tuple[int, int]) -> dict[str, np.ndarray]:
    """A learnt map's evidence arrays, checked against its classes and grid (one line on any fault)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {name: np.asarray(z[name], float) for name in _ARRAYS}
    except FileNotFoundError as err:
        raise ConfigError(f"{path}: the learnt terrain's evidence file is missing; re-run `powerfit nav -o`") from err
    except (KeyError, ValueError, OSError, EOFError) as err:
        raise ConfigError(f"{path}: not a terrain evidence file ({type(err).__name__}: {str(err)[:80]}); "
                          "re-run `powerfit nav -o`") from err
    for name, dims in _ARRAYS.items():
        a = arrays[name]
        want = (len(classes), *shape) if dims == 3 else shape
        if a.shape != want:
            raise ConfigError(f"{path}: {name} is {'x'.join(map(str, a.shape))}, the terrain image and its classes "
                              f"{'x'.join(map(str, want))}: the files are not of one map")
        if not np.isfinite(a).all() or (dims == 2 and (a < 0).any()):
            raise ConfigError(f"{path}: {name} holds non-finite or negative values; re-run `powerfit nav -o`")
    return arrays
