"""``powerfit experiment site``: the missions of :mod:`powerfit.experiment.site` on a Dask
cluster, as a report folder.

The learning arm is one task (each mission needs the ones before it); the other arms' missions
are a task each, so two workers drive the learning sequence beside the rest. Each worker writes
its own yard and prior from the settings (a remote worker has no view of the report folder). The
report folder keeps both (``world.yaml``, ``prior.yaml``) and the final learnt map (``site.yaml``
and its images), so that ``nav --world world.yaml --terrain site.yaml`` drives the next mission
on it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from powerfit.core.errors import ConfigError
from powerfit.experiment import site as S

__all__ = ["SiteResult", "prepare_site", "run_site", "site_task", "task_count"]


def task_count(spec: S.SiteSpec) -> int:
    """The cluster's tasks: the learning sequence, and each other arm's missions."""
    return 1 + 3 * spec.missions


@dataclass(frozen=True)
class SiteResult:
    targets: list[tuple[str, bool, str]]
    runs: int
    wall_s: float


def prepare_site(*, yard: int, missions: int, wrong: float, seed: int, time_limit_s: float) -> S.SiteSpec:
    """The experiment's settings, refused before any work starts."""
    if missions < 1 or missions > 50:
        raise ConfigError(f"--missions {missions}: 1 to 50")
    if yard < 0:
        raise ConfigError(f"--yard {yard}: a yard seed >= 0")
    if not 0.0 <= wrong <= 1.0:
        raise ConfigError(f"--wrong {wrong:g}: a share of the prior's regions, 0 to 1")
    if seed < 0:
        raise ConfigError(f"--seed {seed}: >= 0")
    spec = S.SiteSpec(yard, missions, wrong, seed, time_limit_s)
    from powerfit.sim.yards import yard as yard_dict

    S.missions(yard_dict(yard), missions)          # a yard without patrol points is refused here
    return spec


def site_task(spec: S.SiteSpec, arm: str, k: int) -> dict[str, Any]:
    """One task: a mission of a non-learning arm, or (``arm == "learn"``) the whole learning sequence."""
    if arm == "learn":
        return S.run_learning(spec)
    return S.run_mission(spec, arm, k)


def run_site(spec: S.SiteSpec, output: Path, *, workers: int = 2, scheduler: str | None = None, force: bool = False,
             progress: Callable[[int], None] | None = None) -> SiteResult:
    """Drive every arm's missions and write the report folder ``output`` (atomically)."""
    import pandas as pd

    from powerfit.core.outputs import atomic_path
    from powerfit.experiment.runner import on_cluster
    from powerfit.experiment.site_report import write_site_report

    with atomic_path(output, force=force) as tmp:
        tmp.mkdir()
        changes = S.prepare_folder(spec, tmp)
        calls: list[tuple[Any, ...]] = [(spec, "learn", 0)]
        calls += [(spec, arm, k) for arm in ("shortest", "full", "prior") for k in range(spec.missions)]
        t0 = time.perf_counter()
        results = on_cluster(site_task, calls, workers=workers, scheduler=scheduler, partial=output,
                             progress=(lambda d, _t: progress(d)) if progress is not None else None)
        wall = time.perf_counter() - t0
        learning = results[0]
        rows = [*learning["rows"], *results[1:]]
        paths = {(r["arm"], r["mission"]): r.pop("_xy", None) for r in rows}
        df = pd.DataFrame(rows)
        targets = write_site_report(tmp, df, spec, changes, learning.get("_belief"), paths,
                                    {"workers": workers, "scheduler": scheduler, "wall_s": wall})
    return SiteResult(targets, len(df), wall)
