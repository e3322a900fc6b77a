"""CLI: ``powerfit experiment thesis``, ``energy``, ``terrain`` and ``site``."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import typer

from powerfit.cli._app import cli_errors, experiment_app, progress_bar
from powerfit.cli._options import int_list, positive
from powerfit.core.errors import ConfigError
from powerfit.nav.nmpc import Profile


def _check_common(output: Path, force: bool, runs: int, workers: int, time_limit: float,
                  scheduler: str | None) -> None:
    """The options every experiment takes, refused before any work starts."""
    from powerfit.core.outputs import check_outputs
    from powerfit.experiment.runner import check_scheduler

    check_outputs([output], force=force)      # (and claimed for the whole experiment)
    if runs < 1 or workers < 1:
        raise ConfigError(f"--runs {runs}, --workers {workers}: both must be >= 1")
    positive(time_limit, "--time-limit", "seconds")
    if scheduler is not None:
        check_scheduler(scheduler)


def _drive(name: str, n: int, output: Path, workers: int, scheduler: str | None,
           run: Callable[[Callable[[int], None]], Any]) -> None:
    """Drive an experiment's ``n`` runs behind a progress bar (``run`` takes its update) and print
    each target as met or missed, and where the report is."""
    typer.echo(f"{n} runs on {'scheduler ' + scheduler if scheduler else f'a LocalCluster of {workers} workers'}")
    with progress_bar(f"experiment {name}: {n} runs", n) as update:
        res = run(update)
    for what, ok, got in res.targets:
        typer.echo(f"{'met' if ok else 'MISSED'}: {what} -- {got}")
    typer.echo(f"wrote {output}/report.md ({res.runs} runs in {res.wall_s:.0f} s)")


@experiment_app.command("thesis")
@cli_errors
def thesis_cmd(
    output: Path = typer.Option(..., "-o", "--output", help="Report folder: results.csv, tables, figures, report.md."),
    runs: int = typer.Option(3, "--runs", help="Seeds per combination (sensor noise, ±1 cm start jitter, the replans' RRT* samples)."),
    workers: int = typer.Option(2, "--workers", help="Worker processes of the dask LocalCluster."),
    scheduler: str = typer.Option(None, "--scheduler", help="Address of an existing dask scheduler (tcp://host:port) instead of a LocalCluster."),
    model: Path = typer.Option(None, "--model", help="Power model JSON (default: the bundled TurtleBot3 model)."),
    configs: str = typer.Option("1,2,3,4,5", "--configs", help="Thesis configurations to run."),
    profiles: list[Profile] = typer.Option(list(Profile), "--profile", help="NMPC profile to compare; repeat the option for several (default: every profile)."),
    time_limit: float = typer.Option(300.0, "--time-limit", help="Simulated seconds before a run counts as failed."),
    force: bool = typer.Option(False, "--force", help="Replace an existing report folder."),
) -> None:
    """Reproduce thesis tables 4.2 and 4.3 in simulation, compare every profile and mode with the energy lower bound."""
    from powerfit.experiment.runner import ExperimentSettings
    from powerfit.experiment.thesis import prepare_thesis, run_thesis

    _check_common(output, force, runs, workers, time_limit, scheduler)
    s = ExperimentSettings(runs=runs, configs=int_list(configs, "--configs", range(1, 6)),
                           profiles=tuple(dict.fromkeys(p.value for p in profiles)), time_limit_s=time_limit)
    plan = prepare_thesis(s, model)
    _drive("thesis", len(plan.specs), output, workers, scheduler,
           lambda update: run_thesis(plan, output, workers=workers, scheduler=scheduler, force=force, progress=update))


@experiment_app.command("energy")
@cli_errors
def energy_cmd(
    output: Path = typer.Option(..., "-o", "--output", help="Report folder: results.csv, summary and attribution tables, figures, report.md."),
    pairs: int = typer.Option(20, "--pairs", help="Start-goal pairs (the navigation suite's generated maps, scaled to each robot)."),
    platforms: str = typer.Option("turtlebot3_burger,husky_a200", "--platforms", help="Robots to compare (bundled descriptions)."),
    model: list[str] = typer.Option([], "--model", help="PLATFORM=MODEL.json: a robot's power model (default: the bundled model of each robot); repeat for several."),
    runs: int = typer.Option(1, "--runs", help="Seeds per combination (sensor noise)."),
    workers: int = typer.Option(2, "--workers", help="Worker processes of the dask LocalCluster."),
    scheduler: str = typer.Option(None, "--scheduler", help="Address of an existing dask scheduler (tcp://host:port) instead of a LocalCluster."),
    time_limit: float = typer.Option(300.0, "--time-limit", help="Simulated seconds before a run counts as failed."),
    force: bool = typer.Option(False, "--force", help="Replace an existing report folder."),
) -> None:
    """Shortest against energy-aware paths, with and without the NMPC's energy mode, on two robots; the saving split into path choice and velocity profile."""
    from powerfit.experiment.energy_experiment import prepare_energy, run_energy

    _check_common(output, force, runs, workers, time_limit, scheduler)
    plan = prepare_energy(platforms, model, pairs=pairs, runs=runs, time_limit_s=time_limit)
    _drive("energy", len(plan.specs), output, workers, scheduler,
           lambda update: run_energy(plan, output, workers=workers, scheduler=scheduler, force=force, progress=update))


@experiment_app.command("terrain")
@cli_errors
def terrain_cmd(
    output: Path = typer.Option(..., "-o", "--output", help="Report folder: results.csv, summary, attribution and terrain tables, figures, report.md."),
    pairs: int = typer.Option(20, "--pairs", help="Mixed-terrain yards (seeds 0, 1, ...; powerfit.sim.yards), one start-goal pair each."),
    model: Path = typer.Option(None, "--model", help="The Husky's power model (default: its bundled terrain model, which prices each ground)."),
    runs: int = typer.Option(1, "--runs", help="Seeds per combination (sensor noise)."),
    workers: int = typer.Option(2, "--workers", help="Worker processes of the dask LocalCluster."),
    scheduler: str = typer.Option(None, "--scheduler", help="Address of an existing dask scheduler (tcp://host:port) instead of a LocalCluster."),
    time_limit: float = typer.Option(300.0, "--time-limit", help="Simulated seconds before a run counts as failed."),
    force: bool = typer.Option(False, "--force", help="Replace an existing report folder."),
) -> None:
    """The Husky on mixed-terrain yards: shortest, quickest and energy-aware paths (with and without energy mode) against the full-knowledge bound; the saving split into path choice and velocity profile, the energy by terrain."""
    from powerfit.experiment.terrain_experiment import prepare_terrain, run_terrain

    _check_common(output, force, runs, workers, time_limit, scheduler)
    plan = prepare_terrain(model, pairs=pairs, runs=runs, time_limit_s=time_limit)
    if plan.note:
        typer.echo(f"note: {plan.note}", err=True)
    _drive("terrain", len(plan.specs), output, workers, scheduler,
           lambda update: run_terrain(plan, output, workers=workers, scheduler=scheduler, force=force, progress=update))



@experiment_app.command("site")
@cli_errors
def site_cmd(
    output: Path = typer.Option(..., "-o", "--output", help="Report folder: results.csv, missions.csv, figures, the learnt site map, report.md."),
    yard: int = typer.Option(8, "--yard", help="The mixed-terrain yard (powerfit.sim.yards seed) the missions patrol."),
    missions: int = typer.Option(8, "--missions", help="Missions round the yard's four patrol points (two rounds by default), each learning from the ones before."),
    wrong: float = typer.Option(0.3, "--wrong", help="Share of the prior terrain map's regions that are wrong (half drawn as another class, half left out)."),
    seed: int = typer.Option(0, "--seed", help="Which regions of the prior are wrong, and how."),
    workers: int = typer.Option(2, "--workers", help="Worker processes of the dask LocalCluster."),
    scheduler: str = typer.Option(None, "--scheduler", help="Address of an existing dask scheduler (tcp://host:port) instead of a LocalCluster."),
    time_limit: float = typer.Option(300.0, "--time-limit", help="Simulated seconds before a mission counts as failed."),
    force: bool = typer.Option(False, "--force", help="Replace an existing report folder."),
) -> None:
    """A robot that learns its site's terrain from its own power: missions on a yard whose prior terrain map is partly wrong, each learnt map feeding the next, against full knowledge and the prior alone."""
    from powerfit.experiment.site_experiment import prepare_site, run_site, task_count

    _check_common(output, force, 1, workers, time_limit, scheduler)
    spec = prepare_site(yard=yard, missions=missions, wrong=wrong, seed=seed, time_limit_s=time_limit)
    _drive("site", task_count(spec), output, workers, scheduler,
           lambda update: run_site(spec, output, workers=workers, scheduler=scheduler, force=force, progress=update))
