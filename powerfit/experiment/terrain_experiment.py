"""``powerfit experiment terrain``: the Husky on mixed-terrain yards, as a report folder.

:func:`prepare_terrain` resolves the model (refusing one that cannot price the yards' ground
before a worker starts) and plans the runs; :func:`run_terrain` drives them on a Dask cluster,
adds the full-knowledge and driven bounds, keeps the first yard's runs for the figure and writes
the report (:mod:`powerfit.experiment.terrain_report`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from powerfit.experiment import terrain as T

__all__ = ["TerrainPlan", "TerrainResult", "prepare_terrain", "run_terrain"]


@dataclass(frozen=True)
class TerrainPlan:
    model: Path
    note: str | None                       # the model's terrain note (it prices every ground alike), if any
    specs: list[T.TerrainSpec]
    pairs: int
    runs: int
    time_limit_s: float


@dataclass(frozen=True)
class TerrainResult:
    targets: list[tuple[str, bool, str]]
    runs: int
    wall_s: float


def prepare_terrain(model: Path | None, *, pairs: int, runs: int, time_limit_s: float) -> TerrainPlan:
    """The runs of the experiment, the Husky's model checked against the first yard's ground
    (default: its bundled terrain model)."""
    from powerfit.core.robot import load_platform
    from powerfit.export import load_power
    from powerfit.model.modelfile import bundled_model
    from powerfit.routes import check_model, check_terrain
    from powerfit.sim.yards import yard_world

    specs = T.terrain_specs(pairs, runs)           # bad counts refused before any model is read
    robot = load_platform(T.PLATFORM)
    path = (model or bundled_model(robot.name, terrain=True)).resolve()
    pf = load_power(path)
    check_model(pf, robot, insist=None, fix=f"--model with a model of the {robot.name}")
    note = check_terrain(yard_world(0).terrain, robot, pf)
    return TerrainPlan(path, note, specs, pairs, runs, time_limit_s)


def run_terrain(plan: TerrainPlan, output: Path, *, workers: int = 2, scheduler: str | None = None,
                force: bool = False, progress: Callable[[int], None] | None = None) -> TerrainResult:
    """Drive every run of ``plan`` and write the report folder ``output`` (atomically)."""
    import pandas as pd

    from powerfit.core.outputs import atomic_path
    from powerfit.core.robot import load_platform
    from powerfit.experiment.energy import lower_bounds
    from powerfit.experiment.runner import on_cluster
    from powerfit.experiment.terrain_report import write_terrain_report
    from powerfit.sim import render_map
    from powerfit.sim.yards import yard_seed, yard_world

    routes = list(dict.fromkeys(s.route for s in plan.specs))
    bounds = T.terrain_bounds(routes)
    t0 = time.perf_counter()
    calls = [(s, str(plan.model), plan.time_limit_s) for s in plan.specs]
    rows = on_cluster(T.run_terrain_one, calls, workers=workers, scheduler=scheduler, partial=output,
                      progress=(lambda d, _t: progress(d)) if progress is not None else None)
    wall = time.perf_counter() - t0
    first = routes[0]
    w = yard_world(yard_seed(first))
    example: dict[str, Any] = {"route": first, "map": render_map(w), "start": w.start, "goal": w.goals[0],
                               "robot": load_platform(T.PLATFORM), "runs": {}}
    for spec, row in zip(plan.specs, rows, strict=True):
        xy, ref = row.pop("_xy", None), row.pop("_ref", None)
        row["planners_bound_j"] = bounds[spec.route]
        if spec.route == first and spec.seed == 0 and xy is not None:
            example["runs"][(spec.planner, spec.mode)] = {**row, "_xy": xy, "_ref": ref}
    df = pd.DataFrame(rows)
    df["lower_bound_j"] = lower_bounds(df)
    with atomic_path(output, force=force) as tmp:
        tmp.mkdir()
        targets = write_terrain_report(tmp, df, example, {
            "pairs": plan.pairs, "runs": plan.runs, "workers": workers, "scheduler": scheduler, "wall_s": wall,
            "model": str(plan.model), "note": plan.note})
    return TerrainResult(targets, len(plan.specs), wall)
