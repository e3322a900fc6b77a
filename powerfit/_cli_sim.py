"""CLI: ``powerfit simulate …`` and ``powerfit map build``."""

from __future__ import annotations

from pathlib import Path

import typer

from powerfit.cli import cli_errors, map_app, progress_bar, simulate_app
from powerfit.errors import ConfigError
from powerfit.sim.logs import LogFormat


@simulate_app.command("teleop")
@cli_errors
def simulate_teleop_cmd(
    output: Path = typer.Option(..., "-o", "--output", help="Log to write: a .bag file, or a folder for mcap/db3/csv."),
    fmt: LogFormat = typer.Option(LogFormat.bag, "--format", help="ROS 1 bag, ROS 2 bag (mcap or sqlite3 db3), or rostopic-style CSVs."),
    minutes: float = typer.Option(None, "--minutes", help="Simulated minutes of teleoperation."),
    full_discharge: bool = typer.Option(False, "--full-discharge", help="Drive from 12.3 V down to 11.2 V, as the thesis's runs."),
    robot: Path = typer.Option(None, "--robot", help="Robot parameter YAML (default: TurtleBot3 Burger)."),
    world: str = typer.Option(None, "--world", help="World YAML, map YAML, or a bundled world name (default: open_room)."),
    seed: int = typer.Option(0, "--seed", help="Seed for the operator's choices and sensor noise."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing output."),
    ros1: bool = typer.Option(False, "--ros1", help="Drive a running sim node over ROS 1 instead (not available yet)."),
) -> None:
    """Drive the simulated robot with the thesis's teleop programs and write real log files."""
    from powerfit._io import check_output
    from powerfit.sim.api import resolve_robot, resolve_world, simulate_teleop
    from powerfit.sim.logs import write_log

    if ros1:
        raise ConfigError("--ros1: driving a live ROS 1 node is not available in this version; "
                          "write a log file with --format instead")
    if minutes is None and not full_discharge:
        minutes = 5.0
    check_output(output, force=force)
    params, w = resolve_robot(robot), resolve_world(world)
    total = minutes * 60 if minutes else None
    with progress_bar("simulating", total) as update:
        run = simulate_teleop(robot=params, world=w, minutes=None if full_discharge else minutes,
                              full_discharge=full_discharge, seed=seed, progress=update)
    n = write_log(run, output, fmt, force=force)
    sim = run.sim
    typer.echo(f"wrote {output} ({fmt.value}): {n} messages, {sim.t_s:.0f} s simulated, "
               f"{sim.energy_j:.0f} J, {sim.trace['voltage_v'][0]:.2f} -> {sim.voltage_v:.2f} V, "
               f"{len(sim.collisions)} collisions")


@map_app.command("build")
@cli_errors
def map_build_cmd(
    source: Path = typer.Argument(..., help="World YAML or bundled world (rendered exactly), or a log with LaserScan and Odometry (log-odds mapping)."),
    output: Path = typer.Option(..., "-o", "--output", help="Map YAML to write (its PGM is written beside it)."),
    resolution: float = typer.Option(0.05, "--resolution", help="Cell size in metres (0.05 = 20 cells/m, the thesis's map)."),
    force: bool = typer.Option(False, "--force", help="Overwrite existing outputs."),
) -> None:
    """Build a map_server occupancy map (YAML + PGM): render a world, or map a recorded drive (log-odds)."""
    from powerfit.maps import save_map
    from powerfit.sim.api import render_map, resolve_world

    if not (resolution > 0):
        raise ConfigError(f"--resolution {resolution}: must be > 0")
    if source.suffix in (".bag", ".mcap", ".db3", ".csv") or source.is_dir():
        from powerfit.nav.mapping import build_map

        m = build_map([source], resolution_m=resolution)
    else:
        m = render_map(resolve_world(str(source)), resolution)
    save_map(m, output, force=force)
    rows, cols = m.shape
    typer.echo(f"wrote {output} and {output.with_suffix('.pgm').name}: {cols}x{rows} cells at {resolution} m, "
               f"{int(m.occupied.sum())} occupied")
