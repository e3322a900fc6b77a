"""Occupancy-grid maps in map_server format (YAML + PGM), shared by ``sim`` and ``nav``.

Cells hold p(occupied) in 0..1 (NaN = unknown); row 0 is the bottom of the map
(y = origin y), unlike the PGM image whose first row is the top.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import yaml

from powerfit.core.errors import ConfigError
from powerfit.core.numbers import brief
from powerfit.core.outputs import atomic_path, check_output
from powerfit.core.yamlio import load_yaml, read_text

if TYPE_CHECKING:
    from powerfit.core.terrain import TerrainLayer

__all__ = ["MAP_RESOLUTION_M", "MAX_CELLS", "MAX_COORDINATE_M", "OccupancyMap", "is_map_file", "load_map", "map_image", "save_map"]

#: The thesis's map: a probabilistic occupancy grid of 20 cells/m.
MAP_RESOLUTION_M = 0.05


@dataclass(frozen=True, slots=True)
class OccupancyMap:
    """A probabilistic occupancy grid.

    Attributes:
        prob: (rows, cols) p(occupied), NaN where unknown; row 0 at ``origin`` y.
        resolution_m: cell size (m); 0.05 m = 20 cells/m, the thesis's map.
        origin: (x, y) of the lower-left corner of cell (0, 0), metres.
        terrain: what the ground is (classes on their own grid), where the map says; None: one
            kind of floor.
    """

    prob: np.ndarray
    resolution_m: float
    origin: tuple[float, float]
    occupied_thresh: float = 0.65
    free_thresh: float = 0.196
    terrain: TerrainLayer | None = None

    @property
    def occupied(self) -> np.ndarray:
        return np.asarray(np.nan_to_num(self.prob, nan=0.0) > self.occupied_thresh, bool)

    @property
    def shape(self) -> tuple[int, int]:
        return self.prob.shape

    @property
    def extent(self) -> tuple[float, float, float, float]:
        rows, cols = self.prob.shape
        x0, y0 = self.origin
        return (x0, x0 + cols * self.resolution_m, y0, y0 + rows * self.resolution_m)


#: The largest coordinate a map's origin, a point or a pose takes (m; rad for a heading): 1000 km.
MAX_COORDINATE_M = 1e6
#: The largest map read: 10^8 cells (a 500 m square at 5 cm).
MAX_CELLS = 100_000_000
#: The coarsest cell a map has (m): the loader's and `map build --resolution`'s limit alike
MAX_RESOLUTION_M = 10.0


def _read_pgm(path: Path) -> np.ndarray:
    """A binary (P5) or plain (P2) PGM as an array in 0..1; anything else refused in one line."""
    data = path.read_bytes()
    if data[:2] not in (b"P5", b"P2"):
        raise ConfigError(f"{path}: not a PGM image (it does not start with P5 or P2); map_server maps are PGM")
    tokens: list[bytes] = []
    pos = 0
    while len(tokens) < 4:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if pos >= len(data):
            raise ConfigError(f"{path}: truncated PGM header")
        if data[pos:pos + 1] == b"#":
            nl = data.find(b"\n", pos)
            if nl < 0:
                raise ConfigError(f"{path}: truncated PGM header (a comment runs to the end)")
            pos = nl + 1
            continue
        end = pos
        while end < len(data) and not data[end:end + 1].isspace():
            end += 1
        tokens.append(data[pos:end])
        pos = end
    try:
        w, h, maxval = int(tokens[1]), int(tokens[2]), int(tokens[3])
    except ValueError as err:
        raise ConfigError(f"{path}: PGM header width, height and maximum must be whole numbers") from err
    if not (w > 0 and h > 0 and 0 < maxval < 65536):
        raise ConfigError(f"{path}: PGM header {w}x{h}, maximum {maxval}: width and height must be > 0 and the "
                          "maximum in 1..65535")
    if w * h > MAX_CELLS:
        raise ConfigError(f"{path}: {w}x{h} = {w * h} cells; powerfit reads maps of at most {MAX_CELLS} cells")
    pos += 1
    if tokens[0] == b"P5":
        dtype = np.dtype(np.uint8) if maxval < 256 else np.dtype(">u2")
        if len(data) - pos < w * h * dtype.itemsize:
            raise ConfigError(f"{path}: PGM image is truncated ({w}x{h} expected)")
        img = np.frombuffer(data, dtype=dtype, count=w * h, offset=pos).reshape(h, w)
    else:
        try:
            values = np.array(data[pos:].split()[: w * h], dtype=int)
        except ValueError as err:
            raise ConfigError(f"{path}: plain PGM pixels must be whole numbers") from err
        if values.size < w * h:
            raise ConfigError(f"{path}: PGM image is truncated ({w}x{h} expected, {values.size} pixels)")
        img = values.reshape(h, w)
    return np.clip(img.astype(float) / maxval, 0.0, 1.0)


def is_map_file(source: Path | str) -> bool:
    """Does ``source`` name a map_server map YAML (one with an ``image`` key)?"""
    path = Path(source)
    try:
        if path.suffix.lower() not in (".yaml", ".yml") or not path.is_file():
            return False
        meta = load_yaml(read_text(path), str(path))
    except (OSError, ValueError, yaml.YAMLError, RecursionError, ConfigError):
        return False
    return isinstance(meta, dict) and "image" in meta


def map_image(source: Path | str) -> Path | None:
    """The image file a map_server map YAML names (None for anything else)."""
    if not is_map_file(source):
        return None
    image = load_yaml(read_text(source), str(source)).get("image")
    return Path(source).parent / image if isinstance(image, str) and image else None


def load_map(path: Path | str) -> OccupancyMap:
    """Load a map_server map; ``mode`` trinary, scale or raw (default trinary, as map_server)."""
    path = Path(path)
    try:
        meta = load_yaml(read_text(path), str(path))
    except FileNotFoundError as err:
        raise ConfigError(f"{path}: map file not found") from err
    except (yaml.YAMLError, UnicodeDecodeError, RecursionError) as err:
        raise ConfigError(f"{path}: not valid YAML ({str(err).splitlines()[0] if str(err) else type(err).__name__})") from err
    if not isinstance(meta, dict):
        raise ConfigError(f"{path}: not a map_server map (a YAML mapping with image, resolution, origin)")
    try:
        image = path.parent / str(meta["image"])
        res, origin = float(meta["resolution"]), [float(v) for v in meta["origin"][:2]]
        negate = int(meta.get("negate", 0))
        occ_th = float(meta.get("occupied_thresh", 0.65))
        free_th = float(meta.get("free_thresh", 0.196))
        mode = str(meta.get("mode", "trinary"))
        terrain_raw = meta.get("terrain")
    except (KeyError, TypeError, ValueError, IndexError, OverflowError) as err:
        raise ConfigError(f"{path}: not a map_server map (needs image, resolution, origin; {type(err).__name__}: "
                          f"{str(err)[:60]})") from err
    try:
        found = image.is_file()
    except OSError:               # a name too long for the file system
        found = False
    if not found:
        raise ConfigError(f"{path}: map image {str(image)[:200]} not found")
    if not (np.isfinite(res) and 0 < res <= MAX_RESOLUTION_M):
        raise ConfigError(f"{path}: resolution {res} must be a finite cell size in (0, {MAX_RESOLUTION_M:g}] m")
    if len(origin) != 2 or not all(np.isfinite(origin)) or max(map(abs, origin)) > MAX_COORDINATE_M:
        raise ConfigError(f"{path}: origin {brief(meta['origin'])} must start with two finite numbers x, y "
                          f"within ±{MAX_COORDINATE_M:g} m")
    if not (0 <= free_th <= occ_th <= 1):
        raise ConfigError(f"{path}: thresholds free {free_th}, occupied {occ_th} must satisfy 0 <= free <= occupied <= 1")
    if mode not in ("trinary", "scale", "raw"):
        raise ConfigError(f"{path}: mode {brief(mode)}: choose trinary, scale or raw")
    try:
        img = _read_pgm(image)
    except OSError as err:
        raise ConfigError(f"{path}: cannot read the map image {image} ({err.strerror})") from err
    p = img if negate else 1.0 - img
    if mode == "trinary":
        prob = np.where(p > occ_th, 1.0, np.where(p < free_th, 0.0, np.nan))
    elif mode == "scale":
        prob = np.where((p >= free_th) & (p <= occ_th), np.nan, p)
    else:
        prob = p
    terrain = None
    if terrain_raw is not None:
        from powerfit.core.terrain import terrain_from_image

        terrain = terrain_from_image(terrain_raw, path, map_resolution_m=res, map_origin=(origin[0], origin[1]),
                                     map_shape=prob.shape)
    return OccupancyMap(prob[::-1].copy(), res, (origin[0], origin[1]), occ_th, free_th, terrain)


def save_map(m: OccupancyMap, path: Path | str, *, force: bool = False) -> None:
    """Write ``path`` (YAML) and its PGM beside it, as map_saver does (trinary, 0/205/254)."""
    path = Path(path)
    pgm = path.with_suffix(".pgm")
    check_output(pgm, force=force)
    check_output(path, force=force)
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
