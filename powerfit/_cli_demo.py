"""CLI: ``powerfit demo`` — the pipeline on the embedded default (a simulated TurtleBot3)."""

from __future__ import annotations

from pathlib import Path

import typer

from powerfit.cli import app, cli_errors, progress_bar


@app.command("demo")
@cli_errors
def demo_cmd(
    output: Path = typer.Option(Path("demo-out"), "-o", "--output", help="Folder for the demo's logs, table, model, code, plots and report."),
    minutes: float = typer.Option(5.0, "--minutes", help="Simulated minutes of teleop to learn from."),
    fit_seconds: float = typer.Option(30.0, "--fit-seconds", help="Budget of the symbolic-regression search."),
    seed: int = typer.Option(0, "--seed", help="Seed of the simulated session."),
    force: bool = typer.Option(False, "--force", help="Replace an existing demo folder."),
) -> None:
    """Simulate teleop, ingest, fit a power model, export it to CasADi, drive thesis configuration 1 with and
    without it, and report with plots."""
    import numpy as np

    from powerfit import columns as C
    from powerfit._io import atomic_path
    from powerfit.export import export_model, load_power_function
    from powerfit.fit import FitSettings, fit_model
    from powerfit.fit.metrics import metrics
    from powerfit.fit.plot import plot_fit
    from powerfit.ingest import IngestSettings, ingest
    from powerfit.ingest.plot import plot_table
    from powerfit.ingest.resample import Series, resample_mean
    from powerfit.modelfile import save_model
    from powerfit.sim import simulate_teleop, write_log
    from powerfit.sim.logs import EPOCH0_NS

    with atomic_path(output, force=force) as tmp:
        tmp.mkdir()
        with progress_bar("simulating teleop", minutes * 60) as update:
            run = simulate_teleop(minutes=minutes, seed=seed, progress=update)
        n = write_log(run, tmp / "teleop.bag", "bag")
        typer.echo(f"[1/5] simulated {minutes:g} min of teleop: {n} messages -> {output / 'teleop.bag'}")
        table = ingest([tmp / "teleop.bag"], IngestSettings())
        table.write(tmp / "table.parquet")
        plot_table(table, tmp / "table.png")
        typer.echo(f"[2/5] ingested {len(table.frame)} rows -> {output / 'table.parquet'}, {output / 'table.png'}")
        with progress_bar("fitting", fit_seconds) as update:
            doc = fit_model(table, FitSettings(time_limit_s=fit_seconds, seed=seed), source=str(output / "table.parquet"),
                            on_chunk=lambda r: update(r.elapsed_s))
        save_model(doc, tmp / "model.json")
        plot_fit(doc, table, tmp / "fit.png")
        typer.echo(f"[3/5] fitted {len(doc['front'])} expressions in {doc['search']['seconds']:.0f} s -> "
                   f"{output / 'model.json'}, {output / 'fit.png'}")
        export_model(tmp / "model.json", "casadi", tmp / "power_model.py")
        f = load_power_function(tmp / "power_model.py")
        typer.echo(f"[4/5] exported to CasADi -> {output / 'power_model.py'} ({f.name()}: {f.n_in()} inputs)")
        seg = table.meta["segments"][0]
        grid = table.frame[C.T].to_numpy() + seg["epoch_start_s"] - seg["start_s"] - EPOCH0_NS / 1e9
        tr = run.sim.trace
        truth = resample_mean(Series(tr["t_s"], tr["power_w"]), grid, table.meta["rate_hz"])
        cols = {i["name"]: table.frame[i["name"]].to_numpy() for i in doc["inputs"]}
        sel = doc["selected"]
        lines = ["# powerfit demo", "",
                 f"A simulated TurtleBot3 Burger drove {minutes:g} minutes of the thesis's teleop programs; powerfit "
                 "ingested the ROS 1 bag it wrote, fitted a power model by symbolic regression and exported it to CasADi.",
                 "", "![training table](table.png)", "", "![fit](fit.png)", "",
                 f"- true energy (simulator physics) {run.sim.energy_j:.0f} J; measured (ACS712) energy in the table "
                 f"{table.frame[C.POWER].sum() / table.meta['rate_hz']:.0f} J"]
        if sel is not None:
            from powerfit.modelfile import model_from_dict

            pred = model_from_dict(doc).predict(cols)
            m = metrics(truth, pred)
            lines += [f"- selected expression (complexity {doc['front'][sel]['complexity']}): "
                      f"`{doc['target']['name']} = {doc['expression']}`",
                      f"- against the simulator's true power on every row: MAPE {m['mape']:.2f} %, R² {m['r2']:.3f} "
                      "(the thesis's Eureqa model: about 10 %)",
                      f"- CasADi: `power_model.py` (`power_function()`, inputs {', '.join(cols)}); at the session's "
                      f"median inputs it predicts {float(f(*[float(np.median(v)) for v in cols.values()])):.2f} W"]
        lines += ["", "## Thesis configuration 1, with and without the power term", "",
                  "| run | result | time [s] | energy [J] | min clearance [m] | NMPC solve, median [ms] |",
                  "|---|---|---|---|---|---|"]
        for label, use_power in (("power", True), ("no_power", False)):
            summary = _drive_config1(tmp / f"nav_{label}", tmp / "model.json" if use_power else None, seed)
            lines.append(f"| {label} | {summary['status']} | {summary['time_s']:.1f} | {summary['energy_j']:.0f} | "
                         f"{summary['min_clearance_m']:.3f} | {summary['solve_ms_median']:.2f} |")
        lines += ["", "![driven path with the power term](nav_power/path.png)", "",
                  "The thesis's chapter-4 comparison over five configurations, every profile and mode, against the least "
                  "energy each path allows: `powerfit experiment thesis -o report`."]
        (tmp / "report.md").write_text("\n".join(lines) + "\n")
        typer.echo(f"[5/5] drove thesis configuration 1 with and without the power term; report -> {output / 'report.md'}")


def _drive_config1(out: Path, model_json: Path | None, seed: int) -> dict:
    """One navigation run of thesis configuration 1, with its log, summary and plots in ``out``."""
    import json

    import numpy as np

    from powerfit.export import load_power_function
    from powerfit.nav.nmpc import CONTROLLER_SMOOTH_ABS, NMPC, THESIS
    from powerfit.nav.planning import REFERENCE_INFLATION_M, REFERENCE_ITERATIONS, inflate, plan_path
    from powerfit.nav.plot import plot_run
    from powerfit.nav.robot import SimRobot
    from powerfit.nav.run import run_navigation
    from powerfit.sim import Simulator, default_robot, render_map, thesis_world

    w = thesis_world(1)
    params = default_robot()
    known = render_map(w.without(hidden=True), 0.05)
    inflation = params.geometry.robot_radius_m + REFERENCE_INFLATION_M
    ref = plan_path(known, (0.0, 0.0), w.goals[0], seed=seed, inflation_m=inflation, iterations=REFERENCE_ITERATIONS)
    power = load_power_function(model_json, clamp=True, smooth_abs=CONTROLLER_SMOOTH_ABS) \
        if model_json is not None else None
    sim = Simulator(params, w, seed=seed)
    res = run_navigation(SimRobot(sim, seed=seed), ref.path, w.goals[0], NMPC(THESIS, power=power))
    out.mkdir()
    res.log.to_parquet(out / "log.parquet", index=False)
    (out / "summary.json").write_text(json.dumps(res.summary, indent=2) + "\n")
    tr = sim.trace
    plot_run(known, inflate(known, inflation), ref.path, res.log, w.goals[0], out,
             true_xy=np.column_stack([tr["x"], tr["y"]]), hidden=render_map(w, 0.05).occupied & ~known.occupied,
             title=f"thesis configuration 1 ({'power' if power is not None else 'no power'}): {res.summary['status']}")
    return res.summary
