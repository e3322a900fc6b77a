"""CLI: ``powerfit demo`` — the pipeline on the embedded default (a simulated TurtleBot3)."""

from __future__ import annotations

from pathlib import Path

import typer

from powerfit.cli._app import app, cli_errors, progress_bar
from powerfit.cli._options import positive


@app.command("demo")
@cli_errors
def demo_cmd(
    output: Path = typer.Option(Path("demo-out"), "-o", "--output", help="Folder for the demo's logs, table, model, code, plots and report."),
    minutes: float = typer.Option(5.0, "--minutes", help="Simulated minutes of teleop to learn from."),
    fit_seconds: float = typer.Option(30.0, "--fit-seconds", help="Budget of the symbolic-regression search."),
    seed: int = typer.Option(0, "--seed", min=0, help="Seed of the simulated session."),
    force: bool = typer.Option(False, "--force", help="Replace an existing demo folder."),
) -> None:
    """The whole pipeline on the simulated TurtleBot3, with plots.

    Simulate teleop, ingest, fit a power model, export it to CasADi, drive thesis configuration 1
    with and without it, and report."""
    from powerfit.experiment.demo import run_demo

    run_demo(output, minutes=positive(minutes, "--minutes", "simulated minutes"),
             fit_seconds=positive(fit_seconds, "--fit-seconds", "seconds"), seed=seed, force=force, say=typer.echo,
             progress=progress_bar)
