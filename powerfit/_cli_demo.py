"""CLI: ``powerfit demo`` — the whole pipeline that exists so far, on the simulated TurtleBot3."""

from __future__ import annotations

from pathlib import Path

import typer

from powerfit.cli import app, cli_errors, progress_bar


@app.command("demo")
@cli_errors
def demo_cmd(
    output: Path = typer.Option(Path("demo-out"), "-o", "--output", help="Folder for the demo's logs, table, plots and report."),
    minutes: float = typer.Option(3.0, "--minutes", help="Simulated minutes of teleop."),
    seed: int = typer.Option(0, "--seed", help="Seed of the simulated session."),
    force: bool = typer.Option(False, "--force", help="Replace an existing demo folder."),
) -> None:
    """Run the pipeline on the embedded default: simulate teleop, write a bag, ingest it, plot it."""
    from powerfit import columns as C
    from powerfit._io import atomic_path
    from powerfit.ingest import IngestSettings, ingest
    from powerfit.ingest.plot import plot_table
    from powerfit.sim import simulate_teleop, write_log

    with atomic_path(output, force=force) as tmp:
        tmp.mkdir()
        with progress_bar("simulating teleop", minutes * 60) as update:
            run = simulate_teleop(minutes=minutes, seed=seed, progress=update)
        bag = tmp / "teleop.bag"
        n = write_log(run, bag, "bag")
        typer.echo(f"[1/3] simulated {minutes:g} min of teleop: {n} messages -> {output / bag.name}")
        table = ingest([bag], IngestSettings())
        table.write(tmp / "table.parquet")
        typer.echo(f"[2/3] ingested {len(table.frame)} rows -> {output / 'table.parquet'}")
        plot_table(table, tmp / "table.png")
        truth = run.sim.energy_j
        measured = float(table.frame[C.POWER].sum() / table.meta["rate_hz"])
        span = float(table.frame[C.T].iloc[-1] - table.frame[C.T].iloc[0])
        report = (f"# powerfit demo\n\n![training table](table.png)\n\n"
                  f"- simulated {run.sim.t_s:.0f} s of teleop, true energy {truth:.1f} J\n"
                  f"- ingested {len(table.frame)} rows at {table.meta['rate_hz']} Hz over {span:.0f} s; "
                  f"measured energy {measured:.1f} J (ACS712-quantised current)\n"
                  f"- next stages (fit, export, nav, experiment) join the demo as they land\n")
        (tmp / "report.md").write_text(report)
        typer.echo(f"[3/3] plot and report -> {output / 'table.png'}, {output / 'report.md'}")
