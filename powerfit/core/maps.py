"""Occupancy-grid maps in map_server format (YAML + PGM), shared by ``sim`` and ``nav``.

Cells hold p(occupied) in 0..1 (NaN = unknown); row 0 is the bottom of the map
(y = origin y), unlike the PGM image whose first row is the top.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from powerfit.core.errors import ConfigError
from powerfit.core.outputs import atomic_path, check_output

__all__ = ["MAP_RESOLUTION_M", "OccupancyMap", "load_map", "save_map"]

#: The thesis's map: a probabilistic occupancy grid of 20 cells/m.
MAP_RESOLUTION_M = 0.05


@dataclass(frozen=True, slots=True)
class OccupancyMap:
    """A probabilistic occupancy grid.

    Attributes:
        prob: (rows, cols) p(occupied), NaN where unknown; row 0 at ``origin`` y.
        resolution_m: cell size (m); 0.05 m = 20 cells/m, the thesis's map.
        origin: (x, y) of the lower-left corner of cell (0, 0), metres.
    """

    prob: np.ndarray
    resolution_m: float
    origin: tuple[float, float]
    occupied_thresh: float = 0.65
    free_thresh: float = 0.196

    @property
    def occupied(self) -> np.ndarray:
        return np.nan_to_num(self.prob, nan=0.0) > self.occupied_thresh

    @property
    def shape(self) -> tuple[int, int]:
        return self.prob.shape  # type: ignore[return-value]

    @property
    def extent(self) -> tuple[float, float, float, float]:
        rows, cols = self.prob.shape
        x0, y0 = self.origin
        return (x0, x0 + cols * self.resolution_m, y0, y0 + rows * self.resolution_m)


def _read_pgm(path: Path) -> np.ndarray:
    data = path.read_bytes()
    tokens: list[bytes] = []
    pos = 0
    while len(tokens) < 4:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if pos >= len(data):
            raise ConfigError(f"{path}: truncated PGM header")
        if data[pos:pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        end = pos
        while end < len(data) and not data[end:end + 1].isspace():
            end += 1
        tokens.append(data[pos:end])
        pos = end
    magic, w, h, maxval = tokens[0], int(tokens[1]), int(tokens[2]), int(tokens[3])
    pos += 1
    if magic == b"P5":
        dtype = np.dtype(np.uint8) if maxval < 256 else np.dtype(">u2")
        if len(data) - pos < w * h * dtype.itemsize:
            raise ConfigError(f"{path}: PGM image is truncated ({w}x{h} expected)")
        img = np.frombuffer(data, dtype=dtype, count=w * h, offset=pos).reshape(h, w)
    elif magic == b"P2":
        img = np.array(data[pos:].split(), dtype=int)[: w * h].reshape(h, w)
    else:
        raise ConfigError(f"{path}: not a PGM image (magic {magic!r}); expected P5 or P2")
    return img.astype(float) / maxval


def load_map(path: Path | str) -> OccupancyMap:
    """Load a map_server map; ``mode`` trinary, scale or raw (default trinary, as map_server)."""
    path = Path(path)
    try:
        meta = yaml.safe_load(path.read_text())
    except FileNotFoundError as err:
        raise ConfigError(f"{path}: map file not found") from err
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: not valid YAML ({str(err).splitlines()[0]})") from err
    try:
        image = path.parent / str(meta["image"])
        res, origin = float(meta["resolution"]), [float(v) for v in meta["origin"][:2]]
        negate = int(meta.get("negate", 0))
        occ_th = float(meta.get("occupied_thresh", 0.65))
        free_th = float(meta.get("free_thresh", 0.196))
        mode = str(meta.get("mode", "trinary"))
    except (KeyError, TypeError, ValueError, IndexError) as err:
        raise ConfigError(f"{path}: not a map_server map (needs image, resolution, origin): {err!r}") from err
    if not image.exists():
        raise ConfigError(f"{path}: map image {image} not found")
    if not res > 0:
        raise ConfigError(f"{path}: resolution {res} must be > 0")
    img = _read_pgm(image)
    p = img if negate else 1.0 - img
    if mode == "trinary":
        prob = np.where(p > occ_th, 1.0, np.where(p < free_th, 0.0, np.nan))
    elif mode == "scale":
        prob = np.where((p >= free_th) & (p <= occ_th), np.nan, p)
    else:
        prob = p
    return OccupancyMap(prob[::-1].copy(), res, (origin[0], origin[1]), occ_th, free_th)


def save_map(m: OccupancyMap, path: Path | str, *, force: bool = False) -> None:
    """Write ``path`` (YAML) and its PGM beside it, as map_saver does (trinary, 0/205/254)."""
    path = Path(path)
    pgm = path.with_suffix(".pgm")
    check_output(pgm, force=force)
    img = np.full(m.prob.shape, 205, np.uint8)
    img[np.nan_to_num(m.prob, nan=-1) >= 0] = 254
    img[m.occupied] = 0
    img[(np.nan_to_num(m.prob, nan=-1) > m.free_thresh) & ~m.occupied] = 205
    rows, cols = m.prob.shape
    header = f"P5\n# powerfit map\n{cols} {rows}\n255\n".encode()
    with atomic_path(pgm, force=force) as tmp:
        tmp.write_bytes(header + img[::-1].tobytes())
    meta = {"image": pgm.name, "mode": "trinary", "resolution": float(m.resolution_m),
            "origin": [float(m.origin[0]), float(m.origin[1]), 0.0], "negate": 0,
            "occupied_thresh": float(m.occupied_thresh), "free_thresh": float(m.free_thresh)}
    with atomic_path(path, force=force) as tmp:
        tmp.write_text(yaml.safe_dump(meta, sort_keys=False))
