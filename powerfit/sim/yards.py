"""Seeded mixed-terrain yards for a robot the size of a Husky: paved lanes among fields of snow
or sandy loam, with iced and sandy patches and crates, inside a fence.

Each yard is a vector world (the dict a world YAML holds, :func:`yard`), so the simulator draws
the exact power of the ground under the robot and the planners see the same layer rasterised.
A yard is 34–42 m by 26–32 m with 6–11 crates in the field (a 10 m lidar sees the fence or a crate
from most of it). A ring road of asphalt, 2.4–2.8 m wide, runs inside the fence and one or two
lanes cross the field; the start and the goal lie on the lanes at least 18 m apart, drawn so that
the straight way between them runs mostly over the field: the question each pair asks is whether
to cross the field or go round by the road. The field is snow (three yards in four) or sandy loam,
with patches of the other and of ice. The same seed gives the same yard.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from powerfit.core.errors import ConfigError

__all__ = ["YARD_CLEARANCE_M", "write_yard", "yard", "yard_seed", "yard_world"]

#: how far the start and goal keep from a crate or the fence (m): a Husky's radius and margin
YARD_CLEARANCE_M = 1.0


def _rect(x0: float, y0: float, x1: float, y1: float) -> list[list[float]]:
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def _lanes(rng: np.random.Generator, w: float, h: float) -> list[tuple[float, float, float, float]]:
    """Asphalt strips (x0, y0, x1, y1): a ring road inside the fence, and one or two lanes across."""
    lw = float(rng.uniform(2.4, 2.8))
    out = [(0.0, 0.0, w, lw), (0.0, h - lw, w, h), (0.0, 0.0, lw, h), (w - lw, 0.0, w, h)]
    for _ in range(1 if rng.random() < 0.7 else 2):
        if rng.random() < 0.5:                    # a cross lane along x, at a random height
            y = float(rng.uniform(0.35 * h, 0.65 * h))
            out.append((0.0, y - lw / 2, w, y + lw / 2))
        else:
            x = float(rng.uniform(0.35 * w, 0.65 * w))
            out.append((x - lw / 2, 0.0, x + lw / 2, h))
    return out


def _on(lanes: list[tuple[float, float, float, float]], x: float, y: float, pad: float = 0.0) -> bool:
    return any(x0 - pad <= x <= x1 + pad and y0 - pad <= y <= y1 + pad for x0, y0, x1, y1 in lanes)


def yard(seed: int) -> dict[str, Any]:
    """The world dict of yard ``seed`` (name ``yard_<seed>``): fence, crates, terrain, start and goal."""
    if seed < 0:
        raise ConfigError(f"yard seed {seed}: must be >= 0")
    for attempt in range(200):
        rng = np.random.default_rng([seed, attempt, 7177])
        got = _draw(rng)
        if got is not None:
            got["name"] = f"yard_{seed}"
            return got
    raise ConfigError(f"yard seed {seed}: no start and goal found in 200 tries")


def _draw(rng: np.random.Generator) -> dict[str, Any] | None:
    w, h = float(rng.uniform(34.0, 42.0)), float(rng.uniform(26.0, 32.0))
    field = "snow" if rng.random() < 0.75 else "sandy_loam"
    other = "sandy_loam" if field == "snow" else "snow"
    lanes = _lanes(rng, w, h)
    regions: list[dict[str, Any]] = []
    for cls, count in ((other, int(rng.integers(1, 3))), ("ice", int(rng.integers(1, 3)))):
        for _ in range(count):
            pw, ph = float(rng.uniform(2.5, 6.0)), float(rng.uniform(2.5, 5.0))
            x, y = float(rng.uniform(0.5, w - pw - 0.5)), float(rng.uniform(0.5, h - ph - 0.5))
            regions.append({"class": cls, "polygon": _rect(x, y, x + pw, y + ph)})
    regions += [{"class": "asphalt", "polygon": _rect(*lane)} for lane in lanes]     # lanes over the patches
    crates: list[tuple[float, float, float]] = []
    for _ in range(60):
        if len(crates) >= int(rng.integers(6, 12)):
            break
        s = float(rng.uniform(0.8, 1.5))
        x, y = float(rng.uniform(2.0, w - 2.0)), float(rng.uniform(2.0, h - 2.0))
        if _on(lanes, x, y, pad=s / 2 + 0.2) or any(np.hypot(x - a, y - b) < 3.0 for a, b, _ in crates):
            continue
        crates.append((x, y, s))

    def clear(x: float, y: float) -> bool:
        inside = YARD_CLEARANCE_M <= x <= w - YARD_CLEARANCE_M and YARD_CLEARANCE_M <= y <= h - YARD_CLEARANCE_M
        return inside and all(np.hypot(x - a, y - b) > s / np.sqrt(2) + YARD_CLEARANCE_M for a, b, s in crates)

    def on_lane() -> tuple[float, float] | None:
        for _ in range(50):
            x, y = float(rng.uniform(1.0, w - 1.0)), float(rng.uniform(1.0, h - 1.0))
            if clear(x, y) and _on(lanes, x, y, pad=-0.6):      # on a lane, off its edge
                return x, y
        return None

    start, goal = on_lane(), on_lane()
    if start is None or goal is None or np.hypot(goal[0] - start[0], goal[1] - start[1]) < 18.0:
        return None
    t = np.linspace(0.0, 1.0, 101)            # the straight way: mostly over the field
    line = [(start[0] + (goal[0] - start[0]) * k, start[1] + (goal[1] - start[1]) * k) for k in t]
    if np.mean([_on(lanes, x, y) for x, y in line]) > 0.5:
        return None
    heading = float(np.arctan2(goal[1] - start[1], goal[0] - start[0]))
    return {"description": f"a {w:.1f} m x {h:.1f} m yard: {field} with asphalt lanes, {other} and ice patches, "
                           f"{len(crates)} crates",
            "start": [round(start[0], 3), round(start[1], 3), round(heading, 4)],
            "goals": [[round(goal[0], 3), round(goal[1], 3)]],
            "obstacles": [{"type": "wall", "points": [*_rect(0.0, 0.0, w, h), [0.0, 0.0]], "thickness": 0.1,
                           "label": "fence"},
                          *({"type": "rect", "center": [round(x, 3), round(y, 3)], "size": [round(s, 3)] * 2,
                             "label": "crate"} for x, y, s in crates)],
            "terrain": {"default": field, "regions": regions}}


def yard_seed(name: str) -> int:
    """The seed of the yard named ``yard_<seed>``."""
    return int(name.rpartition("_")[2])


def write_yard(seed: int, folder: Path) -> Path:
    """Yard ``seed`` as a world YAML in ``folder`` (``yard_<seed>.yaml``), for ``nav --world``."""
    import yaml

    path = Path(folder) / f"yard_{seed}.yaml"
    path.write_text(yaml.safe_dump(yard(seed)))
    return path


def yard_world(seed: int) -> Any:
    """Yard ``seed`` as a :class:`~powerfit.sim.world.VectorWorld`."""
    from powerfit.sim.world import world_from_dict

    return world_from_dict(yard(seed), f"yard_{seed}.yaml")
