"""Terrain: what the ground is where the robot drives, and what each ground does to its drive.

Two records:

* :class:`TerrainPhysics` — the drive parameters that change with the ground (rolling
  resistance, the skid-steer scrub moment and its onset, a turning motor's no-load draw), one
  per terrain in a robot description's ``terrain:`` section; a value left out is the
  description's own.
* :class:`TerrainLayer` — a grid of terrain classes over a world, read from a vector world's
  ``terrain:`` section (a default class and polygons, later regions over earlier ones) or from a
  map_server map's ``terrain: {image: terrain.png, classes: {0: asphalt, ...}}``.

Class names are the terrain names the platform's description knows; :meth:`TerrainLayer.check`
refuses a class the robot has no physics for. Polygons are rasterised with matplotlib's
``Path.contains_points`` (already what the vector world's solids use; a compiled, well-kept
point-in-polygon test), images read with Pillow (matplotlib's own image reader).
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from powerfit.core.errors import ConfigError
from powerfit.core.maps import MAX_CELLS, MAX_COORDINATE_M, MAX_RESOLUTION_M
from powerfit.core.numbers import brief, finite_number

if TYPE_CHECKING:
    from powerfit.core.robot import RobotDescription

__all__ = ["TERRAIN_CELL_M", "TerrainLayer", "TerrainPhysics", "terrain_confidence", "terrain_from_image",
           "terrain_from_spec"]

#: The cell of a vector world's terrain grid (m): the thesis map's resolution.
TERRAIN_CELL_M = 0.05
#: The most terrain classes a layer holds (its cells are uint8).
MAX_CLASSES = 64
#: the most pixels a terrain image holds: a map's most cells
MAX_IMAGE_PIXELS = MAX_CELLS
#: the keys of a terrain given as an image of classes
IMAGE_KEYS = ("image", "classes", "resolution", "origin", "default", "confidence", "learnt")


@dataclass(frozen=True, slots=True)
class TerrainPhysics:
    """The drive parameters a terrain changes (None: the description's own value).

    See :class:`powerfit.core.robot.Drivetrain` and :class:`~powerfit.core.robot.Motor` for
    what each means; the Husky's are solved per terrain on BorealTC (``husky_a200.yaml``)."""

    rolling_resistance: float | None = None
    scrub_torque_nm: float | None = None
    scrub_onset_rad_per_m: float | None = None
    no_load_current_a: float | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if value is not None and not (finite_number(value) and value >= 0):
                raise ConfigError(f"terrain.{f.name} = {brief(value)}: must be zero or positive")

    def overrides(self, section: str) -> dict[str, float]:
        """The values set here that belong to ``section`` (``motor`` or ``drivetrain``)."""
        motor = {"no_load_current_a"}
        return {f.name: getattr(self, f.name) for f in fields(self)
                if getattr(self, f.name) is not None and (f.name in motor) == (section == "motor")}


def _unknown_class(source: str, name: str, known: tuple[str, ...], what: str) -> ConfigError:
    hint = difflib.get_close_matches(name, known, n=1)
    more = f"; did you mean '{hint[0]}'?" if hint else ""
    return ConfigError(f"{source}: terrain class {brief(name)} {what} (known: {', '.join(known) or 'none'}){more}")


@dataclass(frozen=True, slots=True)
class TerrainLayer:
    """Terrain classes on a grid.

    Attributes:
        classes: the terrain names, indexed by the cell values.
        cells: (rows, cols) uint8 class indices; row 0 at ``origin`` y (as an occupancy map).
        resolution_m: cell size (m).
        origin: (x, y) of the lower-left corner of cell (0, 0), metres.
        default: the class index outside the grid.
        source: the file it came from (for messages).
    """

    classes: tuple[str, ...]
    cells: np.ndarray
    resolution_m: float
    origin: tuple[float, float]
    default: int = 0
    source: str = "<terrain>"

    def at(self, xy: np.ndarray) -> np.ndarray:
        """Class indices at points ``xy`` (..., 2); the default class outside the grid."""
        p = np.asarray(xy, float)
        c = np.floor((p[..., 0] - self.origin[0]) / self.resolution_m).astype(int)
        r = np.floor((p[..., 1] - self.origin[1]) / self.resolution_m).astype(int)
        rows, cols = self.cells.shape
        inside = (r >= 0) & (r < rows) & (c >= 0) & (c < cols)
        out = np.full(np.shape(c), self.default, dtype=int)
        out[inside] = self.cells[r[inside], c[inside]]
        return out

    def name_array(self, xy: np.ndarray) -> np.ndarray:
        """The class name at each point of ``xy`` (..., 2), as an object array of its shape."""
        names: np.ndarray = np.asarray(self.classes, dtype=object)[self.at(xy)]
        return names

    def names_at(self, xy: np.ndarray) -> list[str]:
        return [str(n) for n in np.atleast_1d(self.name_array(xy)).ravel()]

    def on_grid(self, origin: tuple[float, float], resolution_m: float, shape: tuple[int, int]) -> np.ndarray:
        """Class indices at the cell centres of another grid (an occupancy map's), (rows, cols)."""
        rows, cols = shape
        xs = origin[0] + (np.arange(cols) + 0.5) * resolution_m
        ys = origin[1] + (np.arange(rows) + 0.5) * resolution_m
        return self.at(np.stack(np.meshgrid(xs, ys), axis=-1))

    @property
    def present(self) -> tuple[str, ...]:
        """The classes that cover some cell or lie outside the grid, in index order."""
        used = set(np.unique(self.cells).tolist()) | {self.default}
        return tuple(name for i, name in enumerate(self.classes) if i in used)

    def check(self, platform: RobotDescription) -> None:
        """Refuse a layer whose classes ``platform`` has no physics for (one line, naming both)."""
        known = tuple(platform.terrain)
        if not known:
            raise ConfigError(f"{self.source}: a terrain world ({', '.join(self.present)}), and the {platform.name}'s "
                              "description has no terrain: section to price them; drive a platform with one "
                              "(husky_a200), or add the section to its description")
        for name in self.present:
            if name not in known:
                raise _unknown_class(self.source, name, known, f"has no physics in the {platform.name}'s description")


def _polygon(source: str, i: int, raw: Any) -> np.ndarray:
    where = f"terrain.regions[{i}].polygon"
    try:
        pts = np.asarray(raw, float)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"{source}: {where} = {brief(raw)}: a list of [x, y] points") from err
    if pts.ndim != 2 or pts.shape[1] != 2 or not np.isfinite(pts).all():
        raise ConfigError(f"{source}: {where} = {brief(raw)}: a list of [x, y] points")
    if np.abs(pts).max() > MAX_COORDINATE_M:
        raise ConfigError(f"{source}: {where} reaches {np.abs(pts).max():.3g} m; every corner lies within "
                          f"±{MAX_COORDINATE_M:g} m (no site is larger)")
    if len(pts) > 1 and np.allclose(pts[0], pts[-1]):
        pts = pts[:-1]                       # a ring given closed
    x, y = pts[:, 0], pts[:, 1]
    area = 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
    if len(pts) >= 4 and _self_intersects(pts):
        raise ConfigError(f"{source}: {where} crosses itself; list the corners in order round the region")
    if len(pts) < 3 or area <= 0:
        raise ConfigError(f"{source}: {where} does not close around an area ({len(pts)} points, area {area:g} m²); "
                          "give at least 3 corners of a region")
    return pts


def _self_intersects(pts: np.ndarray) -> bool:
    """Whether two non-adjacent edges of the ring ``pts`` cross (orientation tests, all pairs at once)."""
    a, b = pts, np.roll(pts, -1, axis=0)
    n = len(pts)
    i, j = np.triu_indices(n, k=2)
    keep = ~((i == 0) & (j == n - 1))            # the first and last edges share a corner
    i, j = i[keep], j[keep]

    def orient(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
        return np.asarray(np.sign((q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0])))

    o1, o2 = orient(a[i], b[i], a[j]), orient(a[i], b[i], b[j])
    o3, o4 = orient(a[j], b[j], a[i]), orient(a[j], b[j], b[i])
    return bool(np.any((o1 * o2 < 0) & (o3 * o4 < 0)))


def terrain_from_spec(raw: Any, source: str, bounds: tuple[float, float, float, float],
                      resolution_m: float = TERRAIN_CELL_M) -> TerrainLayer:
    """A vector world's ``terrain:`` section (``default`` and ``regions`` of ``class`` and
    ``polygon``), rasterised over ``bounds`` (x0, y0, x1, y1) and the regions' own extent."""
    from matplotlib.path import Path as MplPath

    if isinstance(raw, dict) and "image" in raw:     # a grid of classes (a learnt map), on its own cells
        return terrain_from_image(raw, Path(source), map_resolution_m=None, map_origin=None, map_shape=None)
    if not isinstance(raw, dict) or "default" not in raw:
        raise ConfigError(f"{source}: terrain = {brief(raw)}: a mapping with default (a terrain class) and regions "
                          "(a list of {class, polygon}), or an image of classes with its resolution and origin")
    unknown = set(raw) - {"default", "regions"}
    if unknown:
        raise ConfigError(f"{source}: unknown keys {sorted(unknown)} in terrain; allowed: default, regions")
    default = raw["default"]
    if not isinstance(default, str) or not default:
        raise ConfigError(f"{source}: terrain.default = {brief(default)}: a terrain class name (asphalt, snow, ...)")
    regions = raw.get("regions") or []
    if not isinstance(regions, list):
        raise ConfigError(f"{source}: terrain.regions = {brief(regions)}: a list of {{class, polygon}}")
    classes, polys = [default], []
    for i, reg in enumerate(regions):
        if not isinstance(reg, dict) or set(reg) != {"class", "polygon"}:
            raise ConfigError(f"{source}: terrain.regions[{i}] = {brief(reg)}: a mapping of class and polygon")
        name = reg["class"]
        if not isinstance(name, str) or not name:
            raise ConfigError(f"{source}: terrain.regions[{i}].class = {brief(name)}: a terrain class name")
        if name not in classes:
            classes.append(name)
        polys.append((classes.index(name), _polygon(source, i, reg["polygon"])))
    if len(classes) > MAX_CLASSES:
        raise ConfigError(f"{source}: {len(classes)} terrain classes; at most {MAX_CLASSES}")
    x0, y0, x1, y1 = bounds
    for _, pts in polys:
        x0, y0 = min(x0, float(pts[:, 0].min())), min(y0, float(pts[:, 1].min()))
        x1, y1 = max(x1, float(pts[:, 0].max())), max(y1, float(pts[:, 1].max()))
    x0, y0 = np.floor(x0 / resolution_m) * resolution_m, np.floor(y0 / resolution_m) * resolution_m
    cols, rows = int(np.ceil((x1 - x0) / resolution_m)) + 1, int(np.ceil((y1 - y0) / resolution_m)) + 1
    if rows * cols > MAX_CELLS:
        raise ConfigError(f"{source}: the terrain spans {rows}x{cols} cells of {resolution_m} m; at most {MAX_CELLS}")
    cells = np.zeros((rows, cols), np.uint8)
    xs = x0 + (np.arange(cols) + 0.5) * resolution_m
    ys = y0 + (np.arange(rows) + 0.5) * resolution_m
    centres = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    for k, pts in polys:                     # later regions lie over earlier ones
        inside = MplPath(pts).contains_points(centres).reshape(rows, cols)
        cells[inside] = k
    return TerrainLayer(tuple(classes), cells, resolution_m, (float(x0), float(y0)), 0, source)


def terrain_from_image(raw: Any, map_yaml: Path, *, map_resolution_m: float | None,
                       map_origin: tuple[float, float] | None, map_shape: tuple[int, int] | None) -> TerrainLayer:
    """A map_server map's ``terrain: {image, classes, [resolution, origin]}``: each pixel value a
    class (``classes: {0: asphalt, 1: snow}``); without its own resolution and origin the image
    lies on the map's grid and must be its size (without a map — a vector world's or a learnt
    terrain's — it needs both). ``confidence`` (an 8-bit image of the same size, 255 = certain)
    and ``learnt`` (where a learnt map came from) are read by :mod:`powerfit.learn`."""
    source = str(map_yaml)
    if not isinstance(raw, dict) or not {"image", "classes"} <= set(raw):
        raise ConfigError(f"{source}: terrain = {brief(raw)}: a mapping with image (a PNG or PGM of class "
                          "values) and classes ({0: asphalt, 1: snow, ...})")
    unknown = set(raw) - set(IMAGE_KEYS)
    if unknown:
        raise ConfigError(f"{source}: unknown keys {sorted(unknown)} in terrain; allowed: {', '.join(IMAGE_KEYS)}")
    table = raw["classes"]
    if not isinstance(table, dict) or not table or not all(isinstance(k, int) and 0 <= k < 256 and
                                                           isinstance(v, str) and v for k, v in table.items()):
        raise ConfigError(f"{source}: terrain.classes = {brief(table)}: a mapping of pixel values 0..255 to terrain "
                          "class names ({0: asphalt, 1: snow})")
    if len(set(table.values())) > MAX_CLASSES:
        raise ConfigError(f"{source}: {len(set(table.values()))} terrain classes; at most {MAX_CLASSES}")
    image = map_yaml.parent / str(raw["image"])
    pixels = _read_class_image(source, image)
    own = "resolution" in raw or "origin" in raw
    if map_resolution_m is None or map_origin is None or map_shape is None:
        if not {"resolution", "origin"} <= set(raw):
            raise ConfigError(f"{source}: a terrain image outside a map_server map needs its own resolution (m) and "
                              "origin ([x, y] of its lower-left corner)")
        map_resolution_m, map_origin = 1.0, (0.0, 0.0)
    if own:
        try:
            res = float(raw.get("resolution", map_resolution_m))
            origin_raw = raw.get("origin", list(map_origin))
            origin = (float(origin_raw[0]), float(origin_raw[1]))
        except (TypeError, ValueError, IndexError) as err:
            raise ConfigError(f"{source}: terrain resolution {brief(raw.get('resolution'))} / origin "
                              f"{brief(raw.get('origin'))}: a cell size in m and [x, y]") from err
        if not (np.isfinite(res) and 0 < res <= MAX_RESOLUTION_M):
            raise ConfigError(f"{source}: terrain resolution {res}: a finite cell size in (0, {MAX_RESOLUTION_M:g}] m")
        if not all(np.isfinite(v) and abs(v) <= MAX_COORDINATE_M for v in origin):
            raise ConfigError(f"{source}: terrain origin {brief(raw.get('origin'))}: [x, y] within "
                              f"±{MAX_COORDINATE_M:g} m")
    else:
        assert map_shape is not None
        res, origin = map_resolution_m, map_origin
        if pixels.shape != tuple(map_shape):
            raise ConfigError(f"{source}: terrain image {image.name} is {pixels.shape[1]}x{pixels.shape[0]} pixels, "
                              f"the map {map_shape[1]}x{map_shape[0]}; give the map's size, or the terrain's own "
                              "resolution and origin")
    values = sorted(set(np.unique(pixels).tolist()))
    missing = [v for v in values if v not in table]
    if missing:
        raise ConfigError(f"{source}: terrain image {image.name} has pixel value {missing[0]}, which "
                          f"terrain.classes does not name (it names {sorted(table)}); add it to classes")
    names = tuple(dict.fromkeys(table[k] for k in sorted(table)))
    lut = np.zeros(256, np.uint8)
    for k, v in table.items():
        lut[k] = names.index(v)
    default_name = raw.get("default", table[values[0]] if values else names[0])
    if default_name not in names:
        raise _unknown_class(source, str(default_name), names, "(terrain.default) is not among terrain.classes")
    return TerrainLayer(names, lut[pixels[::-1]], res, origin, names.index(default_name), source)


def _read_class_image(source: str, image: Path) -> np.ndarray:
    """An image's pixel values (rows, cols) uint8, top row first, as stored: palette indices or grey levels."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(image) as im:
            if im.width * im.height > MAX_IMAGE_PIXELS:       # (a 60 kB 1-bit PNG can claim 2e8 pixels)
                raise ConfigError(f"{source}: terrain image {image.name} is {im.width}x{im.height} pixels; at most "
                                  f"{MAX_IMAGE_PIXELS:g}, a map's cells")
            if im.mode not in ("L", "P", "1"):
                raise ConfigError(f"{source}: terrain image {image.name} is a {im.mode} image; give one of class "
                                  "values (8-bit grey or palette)")
            return np.asarray(im if im.mode != "1" else im.convert("L"), dtype=np.uint8)
    except FileNotFoundError as err:
        raise ConfigError(f"{source}: terrain image {image} not found") from err
    except Image.DecompressionBombError as err:
        raise ConfigError(f"{source}: terrain image {image.name} claims more pixels than any map holds "
                          f"({err}); give one of at most {MAX_IMAGE_PIXELS:g}") from err
    except (UnidentifiedImageError, OSError, ValueError) as err:
        raise ConfigError(f"{source}: terrain image {image.name} is not an image Pillow reads "
                          f"({type(err).__name__}); give a PNG or PGM of class values") from err


def terrain_confidence(raw: Any, source_yaml: Path, layer: TerrainLayer) -> np.ndarray | None:
    """A terrain section's confidence layer (rows, cols) in [0, 1], row 0 at the layer's origin as
    its cells; None without one. One of another size than the class image is refused."""
    if not isinstance(raw, dict) or raw.get("confidence") is None:
        return None
    image = source_yaml.parent / str(raw["confidence"])
    pixels = _read_class_image(str(source_yaml), image)
    if pixels.shape != layer.cells.shape:
        raise ConfigError(f"{source_yaml}: confidence image {image.name} is {pixels.shape[1]}x{pixels.shape[0]} "
                          f"pixels, the terrain image {layer.cells.shape[1]}x{layer.cells.shape[0]}: they are not "
                          "of one map; give the confidence written with that terrain")
    out: np.ndarray = pixels[::-1].astype(float) / 255.0
    return out
