"""``powerfit experiment thesis``: thesis tables 4.2 and 4.3 in simulation, every profile and mode
against the energy lower bounds, as a report folder.

:func:`prepare_thesis` checks the model and plans what will run (refusing a bad model before a
worker starts); :func:`run_thesis` drives the runs on a Dask cluster, adds the bounds (every
obstacle known, and on the reference path), draws the example runs and writes the report.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from powerfit.core.errors import ConfigError
from powerfit.experiment.runner import ExperimentSettings, RunSpec, plan_specs

__all__ = ["ThesisPlan", "ThesisResult", "prepare_thesis", "run_thesis"]


@dataclass(frozen=True)
class ThesisPlan:
    settings: ExperimentSettings
    model: Path                      # resolved
    model_label: str                 # as the report names it
    leverage: dict[str, Any]         # what the power term can change (nav.powerterm.power_leverage)
    specs: list[RunSpec]
    examples: frozenset[RunSpec]     # the runs whose logs become figures


@dataclass(frozen=True)
class ThesisResult:
    targets: list[tuple[str, bool, str]]     # (what, met, figure) of the report's verdicts
    runs: int
    wall_s: float


def prepare_thesis(settings: ExperimentSettings, model: Path | None) -> ThesisPlan:
    """What :func:`run_thesis` will run, with the model checked (``model`` None: the bundled one)."""
    from powerfit.export import load_power
    from powerfit.model.modelfile import DEFAULT_MODEL
    from powerfit.nav.nmpc import THESIS
    from powerfit.nav.powerterm import power_leverage
    from powerfit.routes import check_model
    from powerfit.sim import default_platform

    mpath = (model or DEFAULT_MODEL).resolve()
    if not mpath.exists():
        raise ConfigError(f"{mpath}: no power model; pass --model MODEL.json (from `powerfit fit`)")
    pf = load_power(mpath)                      # refuse a bad model before starting any worker
    check_model(pf, default_platform(), insist=None)
    leverage = power_leverage(pf.controller, default_platform(), v_max_mps=THESIS.v_max_mps,
                              omega_max_radps=THESIS.omega_max_radps)
    specs = plan_specs(settings)
    c = settings.configs[0]                    # figures: seed 0 of the first configuration, kept from the cluster run
    examples = frozenset(spec for spec in specs if spec.scenario == c and spec.seed == 0 and
                         (spec.mode != "energy" and (spec.avoid == "potential" or spec.profile == "thesis")))
    return ThesisPlan(settings, mpath, str(model or "the bundled burger_power.json"), leverage, specs, examples)


def run_thesis(plan: ThesisPlan, output: Path, *, workers: int = 2, scheduler: str | None = None,
               force: bool = False, progress: Callable[[int], None] | None = None) -> ThesisResult:
    """Drive every run of ``plan`` and write the report folder ``output`` (atomically)."""
    from powerfit.core.outputs import atomic_path
    from powerfit.experiment.bound import energy_lower_bound, full_knowledge_bound
    from powerfit.experiment.report import write_report
    from powerfit.experiment.runner import reference_paths, run_experiment
    from powerfit.sim import Simulator, default_platform, known_map, render_map, thesis_world

    s = plan.settings
    platform = default_platform()
    refs = reference_paths(s.configs)
    volts = {c: float(Simulator(platform, thesis_world(c)).voltage_v) for c in s.configs}
    ref_bounds = {c: energy_lower_bound(refs[c], platform, voltage_v=volts[c], v_max_mps=0.2) for c in s.configs}
    bounds = {c: full_knowledge_bound(render_map(w), (float(w.start[0]), float(w.start[1]), float(w.start[2])),
                                      (float(w.goals[0][0]), float(w.goals[0][1])), platform, voltage_v=volts[c],
                                      v_max_mps=0.2, omega_max_radps=1.0)
              for c in s.configs for w in [thesis_world(c)]}
    t0 = time.perf_counter()
    df, logs = run_experiment(s, refs, str(plan.model), workers=workers, scheduler=scheduler, keep_logs=plan.examples,
                              progress=(lambda d, _t: progress(d)) if progress is not None else None, partial=output)
    wall = time.perf_counter() - t0
    df["lower_bound_j"] = df["scenario"].map({c: b.energy_j for c, b in bounds.items()})         # every obstacle known
    df["reference_bound_j"] = df["scenario"].map({c: b.energy_j for c, b in ref_bounds.items()})  # on the reference path
    c = s.configs[0]
    with atomic_path(output, force=force) as tmp:
        tmp.mkdir()
        figures = _figures(tmp, plan, df, logs, refs, known_map(thesis_world(c)), c)
        targets = write_report(tmp, df, {"full": bounds, "reference": ref_bounds}, figures,
                               {"runs": s.runs, "workers": workers, "scheduler": scheduler, "wall_s": wall,
                                "model": plan.model_label, "configs": s.configs, "leverage": plan.leverage})
    return ThesisResult(targets, len(plan.specs), wall)


def _figures(tmp: Path, plan: ThesisPlan, df: Any, logs: dict[RunSpec, dict[str, Any]], refs: dict[int, Any],
             known: Any, c: int) -> list[tuple[str, Path]]:
    """The example runs' path and time-series figures of configuration ``c``."""
    from powerfit.nav.planning import inflate, reference_inflation_m
    from powerfit.nav.plot import plot_run
    from powerfit.sim import default_platform, render_map, thesis_world

    figures = []
    w = thesis_world(c)
    hidden = render_map(w).occupied & ~known.occupied
    inflated = inflate(known, reference_inflation_m(default_platform()))
    for spec in sorted(logs, key=plan.specs.index):
        prof, mode, avoid = spec.profile, spec.mode, spec.avoid
        row = df[(df["scenario"] == c) & (df["seed"] == 0) & (df["profile"] == prof) & (df["mode"] == mode) &
                 (df["avoid"] == avoid)].iloc[0]
        d = tmp / "figures" / f"config{c}_{prof}_{mode}_{avoid}"
        d.mkdir(parents=True)
        plot_run(known, inflated, refs[c], logs[spec]["_log"], w.goals[0], d,
                 true_xy=logs[spec]["_true_xy"], hidden=hidden, replanned=logs[spec]["_replanned"],
                 title=f"configuration {c}, {prof}/{mode}/{avoid}: {row['time_s']:.1f} s, {row['energy_j']:.0f} J",
                 subtitle=f"thesis configuration {c}, turtlebot3_burger, {prof} profile, mode {mode}, avoid {avoid}",
                 estimate="pose on the map")
        figures += [(f"Configuration {c}, {prof} profile, {mode}, {avoid}: path", d / "path.png"),
                    (f"Configuration {c}, {prof} profile, {mode}, {avoid}: speed, power, energy and SoC, pose error",
                     d / "timeseries.png")]
    return figures
