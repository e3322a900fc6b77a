"""CLI: ``powerfit plan``."""

from __future__ import annotations

from pathlib import Path

import typer

from powerfit.cli import app, cli_errors
from powerfit.errors import ConfigError
from powerfit.nav.planning import REFERENCE_INFLATION_M, Planner


def _xy(text: str, what: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError as err:
        raise ConfigError(f"{what} {text!r}: expected X,Y in metres, e.g. {what} 1.8,1.8") from err
    return x, y


@app.command("plan")
@cli_errors
def plan_cmd(
    source: str = typer.Argument(..., help="map_server map YAML, world YAML, or a bundled world (e.g. thesis_config1)."),
    start: str = typer.Option(..., "--start", help="Start X,Y in metres."),
    goal: str = typer.Option(..., "--goal", help="Goal X,Y in metres."),
    output: Path = typer.Option(..., "-o", "--output", help="Path CSV to write (x, y in metres); a PNG is drawn beside it."),
    planner: Planner = typer.Option(Planner.rrtstar, "--planner", help="OMPL planner."),
    time_s: float = typer.Option(0.5, "--time", help="Planning budget in seconds."),
    seed: int = typer.Option(0, "--seed", help="Seed of OMPL's sampler."),
    inflate: float = typer.Option(REFERENCE_INFLATION_M, "--inflate", help="Obstacle inflation in metres (thesis: 0.055)."),
    spacing: float = typer.Option(0.02, "--spacing", help="Spacing of the resampled path in metres."),
    hide_hidden: bool = typer.Option(True, "--known-only/--all-obstacles", help="For worlds: plan on what is visible at the start (hidden obstacles left out), as the thesis."),
    force: bool = typer.Option(False, "--force", help="Overwrite existing outputs."),
) -> None:
    """Plan an RRT* reference path on an occupancy grid (exact grid motion checks), shortcut and resample it."""
    import numpy as np

    from powerfit._io import atomic_path, check_output
    from powerfit.maps import load_map
    from powerfit.nav.planning import inflate as inflate_map, plan_path
    from powerfit.nav.plot import plot_plan
    from powerfit.sim import VectorWorld, render_map, resolve_world

    png = output.with_suffix(".png")
    check_output(output, force=force)
    check_output(png, force=force)
    s, g = _xy(start, "--start"), _xy(goal, "--goal")
    path = Path(source)
    if path.suffix in (".yaml", ".yml") and path.exists() and "image:" in path.read_text():
        m = load_map(path)
    else:
        w = resolve_world(source)
        if hide_hidden and isinstance(w, VectorWorld):
            w = w.without(hidden=True)
        m = render_map(w, 0.05)
    r = plan_path(m, s, g, planner=planner, time_s=time_s, seed=seed, inflation_m=inflate, spacing_m=spacing)
    with atomic_path(output, force=force) as tmp:
        np.savetxt(tmp, r.path, delimiter=",", header="x,y", comments="", fmt="%.6f")
    plot_plan(m, inflate_map(m, inflate), r.path, s, g, png, force=force,
              title=f"{r.planner}: {r.length_m:.3f} m in {r.solve_s:.2f} s (inflation {inflate} m)")
    typer.echo(f"wrote {output} ({len(r.path)} points every {spacing} m) and {png}: {r.planner} path of "
               f"{r.length_m:.3f} m, planned in {r.solve_s:.2f} s")
