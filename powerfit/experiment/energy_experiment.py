"""``powerfit experiment energy``: shortest against energy-aware paths, with and without the
NMPC's energy mode, on several robots, as a report folder.

:func:`prepare_energy` resolves each robot's model (refusing a bad one before a worker starts),
says what its power term can change, and plans the runs; :func:`run_energy` drives them on a
Dask cluster, adds the planners' and the lower bounds, keeps the first pair's runs for the
figures and writes the report (:mod:`powerfit.experiment.energy_report`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from powerfit.core.errors import ConfigError
from powerfit.experiment import energy as E

__all__ = ["EnergyPlan", "EnergyResult", "prepare_energy", "run_energy"]


@dataclass(frozen=True)
class EnergyPlan:
    platforms: tuple[str, ...]
    robots: dict[str, Any]                 # name -> RobotDescription
    models: dict[str, Path]                # name -> its power model, resolved
    leverage: dict[str, str]               # name -> what its power term can change
    routes: list[E.Pair]
    specs: list[E.EnergySpec]
    pairs: int
    runs: int
    time_limit_s: float


@dataclass(frozen=True)
class EnergyResult:
    targets: list[tuple[str, bool, str]]
    runs: int
    wall_s: float


def prepare_energy(platforms: str, models: list[str], *, pairs: int, runs: int, time_limit_s: float) -> EnergyPlan:
    """The runs of the experiment; ``models`` as the CLI takes them (``PLATFORM=MODEL.json``)."""
    from powerfit.core.robot import load_platform
    from powerfit.export import load_power
    from powerfit.model.modelfile import bundled_model
    from powerfit.nav.powerterm import power_leverage
    from powerfit.routes import check_model

    plats = tuple(dict.fromkeys(p.strip() for p in platforms.split(",") if p.strip()))
    robots = {p: load_platform(p) for p in plats}
    given: dict[str, Path] = {}
    for item in models:
        name, sep, file = item.partition("=")
        if not sep or name not in robots:
            raise ConfigError(f"--model {item!r}: write PLATFORM=MODEL.json with PLATFORM one of {', '.join(plats)}")
        given[name] = Path(file)
    paths: dict[str, Path] = {}
    leverage: dict[str, str] = {}
    for p, robot in robots.items():
        path = (given.get(p) or bundled_model(p)).resolve()
        pf = load_power(path)                       # refuse a bad model before starting any worker
        check_model(pf, robot, insist=None, fix=f"--model {p}=MODEL.json")
        paths[p] = path
        lim = E.nav_params(robot).controller
        lever = power_leverage(pf.controller, robot, v_max_mps=min(lim.v_max_mps, robot.limits.v_max_mps),
                               omega_max_radps=min(lim.omega_max_radps, robot.limits.omega_max_radps))
        leverage[p] = str(lever["note"])
    routes = E.pairs(pairs)
    return EnergyPlan(plats, robots, paths, leverage, routes, E.specs(plats, routes, runs), pairs, runs, time_limit_s)


def run_energy(plan: EnergyPlan, output: Path, *, workers: int = 2, scheduler: str | None = None,
               force: bool = False, progress: Callable[[int], None] | None = None) -> EnergyResult:
    """Drive every run of ``plan`` and write the report folder ``output`` (atomically)."""
    import pandas as pd

    from powerfit.core.outputs import atomic_path
    from powerfit.experiment.energy_report import write_energy_report
    from powerfit.experiment.runner import on_cluster

    bounds = E.bounds(plan.platforms, plan.routes)
    t0 = time.perf_counter()
    calls = [(s, str(plan.models[s.platform]), plan.time_limit_s) for s in plan.specs]
    rows = on_cluster(E.run_energy_one, calls, workers=workers, scheduler=scheduler, partial=output,
                      progress=(lambda d, _t: progress(d)) if progress is not None else None)
    wall = time.perf_counter() - t0
    first = plan.routes[0].route
    examples: dict[str, dict[str, Any]] = {}
    for spec, row in zip(plan.specs, rows, strict=True):
        xy, ref = row.pop("_xy", None), row.pop("_ref", None)
        row["planners_bound_j"] = bounds[(spec.platform, spec.route)]
        if spec.route == first and spec.seed == 0 and xy is not None:
            ex = examples.setdefault(spec.platform, {"route": first, "runs": {}})
            if "map" not in ex:
                ex["map"], ex["start"], ex["goal"] = E.pair_map(first, plan.robots[spec.platform])
            ex["runs"][(spec.planner, spec.mode)] = {**row, "_xy": xy, "_ref": ref}
    df = pd.DataFrame(rows)
    df["lower_bound_j"] = E.lower_bounds(df)
    with atomic_path(output, force=force) as tmp:
        tmp.mkdir()
        targets = write_energy_report(tmp, df, examples, {
            "pairs": plan.pairs, "platforms": plan.platforms, "runs": plan.runs, "workers": workers,
            "scheduler": scheduler, "wall_s": wall, "models": {p: str(m) for p, m in plan.models.items()},
            "leverage": plan.leverage})
    return EnergyResult(targets, len(plan.specs), wall)
