"""CLI: ``powerfit experiment thesis``."""

from __future__ import annotations

from pathlib import Path

import typer

from powerfit.cli._app import cli_errors, experiment_app, progress_bar
from powerfit.cli._options import int_list, positive
from powerfit.core.errors import ConfigError
from powerfit.nav.nmpc import Profile


def _check_common(output: Path, force: bool, runs: int, workers: int, time_limit: float,
                  scheduler: str | None) -> None:
    """The options every experiment takes, refused before any work starts."""
    from powerfit.core.outputs import check_output
    from powerfit.experiment.runner import check_scheduler

    check_output(output, force=force)
    if runs < 1 or workers < 1:
        raise ConfigError(f"--runs {runs}, --workers {workers}: both must be >= 1")
    positive(time_limit, "--time-limit", "seconds")
    if scheduler is not None:
        check_scheduler(scheduler)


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
    import time

    from powerfit.core.outputs import atomic_path
    from powerfit.experiment.bound import energy_lower_bound, full_knowledge_bound
    from powerfit.experiment.report import write_report
    from powerfit.experiment.runner import ExperimentSettings, plan_specs, reference_paths, run_experiment
    from powerfit.export import load_power_function
    from powerfit.model.modelfile import DEFAULT_MODEL, load_model
    from powerfit.nav.nmpc import CONTROLLER_SMOOTH_ABS, THESIS
    from powerfit.nav.planning import inflate, reference_inflation_m
    from powerfit.nav.plot import plot_run
    from powerfit.nav.powerterm import power_leverage
    from powerfit.sim import Simulator, default_platform, known_map, render_map, thesis_world

    _check_common(output, force, runs, workers, time_limit, scheduler)
    profs = tuple(dict.fromkeys(p.value for p in profiles))
    mpath = (model or DEFAULT_MODEL).resolve()
    if not mpath.exists():
        raise ConfigError(f"{mpath}: no power model; pass --model MODEL.json (from `powerfit fit`)")
    load_model(mpath)                                   # refuse a bad model before starting any worker
    leverage = power_leverage(load_power_function(mpath, clamp=True, smooth_abs=CONTROLLER_SMOOTH_ABS),
                              default_platform(), v_max_mps=THESIS.v_max_mps,
                              omega_max_radps=THESIS.omega_max_radps)
    s = ExperimentSettings(runs=runs, configs=int_list(configs, "--configs", range(1, 6)), profiles=profs,
                           time_limit_s=time_limit)
    params = default_platform()
    inflation = reference_inflation_m(params)
    refs = reference_paths(s.configs)
    maps = {c: known_map(thesis_world(c)) for c in s.configs}
    volts = {c: float(Simulator(params, thesis_world(c)).voltage_v) for c in s.configs}
    ref_bounds = {c: energy_lower_bound(refs[c], params, voltage_v=volts[c], v_max_mps=0.2) for c in s.configs}
    bounds = {c: full_knowledge_bound(render_map(w), (float(w.start[0]), float(w.start[1]), float(w.start[2])),
                                      (float(w.goals[0][0]), float(w.goals[0][1])), params, voltage_v=volts[c],
                                      v_max_mps=0.2, omega_max_radps=1.0)
              for c in s.configs for w in [thesis_world(c)]}
    n = len(plan_specs(s))
    c = s.configs[0]                          # figures: seed 0 of the first configuration, kept from the cluster run
    examples = frozenset(spec for spec in plan_specs(s) if spec.scenario == c and spec.seed == 0 and
                         (spec.mode != "energy" and (spec.avoid == "potential" or spec.profile == "thesis")))
    typer.echo(f"{n} runs on {'scheduler ' + scheduler if scheduler else f'a LocalCluster of {workers} workers'}")
    t0 = time.perf_counter()
    with progress_bar(f"experiment: {n} runs", n) as update:
        df, logs = run_experiment(s, refs, str(mpath), workers=workers, scheduler=scheduler, keep_logs=examples,
                                  progress=lambda d, _t: update(d))
    wall = time.perf_counter() - t0
    df["lower_bound_j"] = df["scenario"].map({c: b.energy_j for c, b in bounds.items()})         # every obstacle known
    df["reference_bound_j"] = df["scenario"].map({c: b.energy_j for c, b in ref_bounds.items()})  # on the reference path
    with atomic_path(output, force=force) as tmp:
        tmp.mkdir()
        figures = []
        w = thesis_world(c)
        hidden = render_map(w).occupied & ~maps[c].occupied
        for spec in sorted(logs, key=plan_specs(s).index):
            prof, mode, avoid = spec.profile, spec.mode, spec.avoid
            row = df[(df["scenario"] == c) & (df["seed"] == 0) & (df["profile"] == prof) & (df["mode"] == mode) &
                     (df["avoid"] == avoid)].iloc[0]
            d = tmp / "figures" / f"config{c}_{prof}_{mode}_{avoid}"
            d.mkdir(parents=True)
            plot_run(maps[c], inflate(maps[c], inflation), refs[c], logs[spec]["_log"], w.goals[0], d,
                     true_xy=logs[spec]["_true_xy"], hidden=hidden, replanned=logs[spec]["_replanned"],
                     title=f"configuration {c}, {prof}/{mode}/{avoid}: {row['time_s']:.1f} s, {row['energy_j']:.0f} J",
                     subtitle=f"thesis configuration {c}, turtlebot3_burger, {prof} profile, mode {mode}, avoid {avoid}",
                     estimate="pose on the map")
            figures += [(f"Configuration {c}, {prof} profile, {mode}, {avoid}: path", d / "path.png"),
                        (f"Configuration {c}, {prof} profile, {mode}, {avoid}: speed, power, energy and SoC, pose error",
                         d / "timeseries.png")]
        tg = write_report(tmp, df, {"full": bounds, "reference": ref_bounds}, figures, {"runs": runs, "workers": workers, "scheduler": scheduler,
                                                     "wall_s": wall, "model": str(model or "the bundled burger_power.json"),
                                                     "configs": s.configs, "leverage": leverage})
    for what, ok, got in tg:
        typer.echo(f"{'met' if ok else 'MISSED'}: {what} -- {got}")
    typer.echo(f"wrote {output}/report.md ({n} runs in {wall:.0f} s)")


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
    import time

    from powerfit.core.outputs import atomic_path
    from powerfit.core.robot import load_platform
    from powerfit.experiment import energy as E
    from powerfit.experiment.energy_report import write_energy_report
    from powerfit.experiment.runner import on_cluster
    from powerfit.export import load_power_function
    from powerfit.model.modelfile import bundled_model, load_model
    from powerfit.nav.nmpc import CONTROLLER_SMOOTH_ABS
    from powerfit.nav.powerterm import power_leverage

    _check_common(output, force, runs, workers, time_limit, scheduler)
    plats = tuple(dict.fromkeys(p.strip() for p in platforms.split(",") if p.strip()))
    robots = {p: load_platform(p) for p in plats}
    given: dict[str, Path] = {}
    for item in model:
        name, sep, file = item.partition("=")
        if not sep or name not in robots:
            raise ConfigError(f"--model {item!r}: write PLATFORM=MODEL.json with PLATFORM one of {', '.join(plats)}")
        given[name] = Path(file)
    models: dict[str, Path] = {}
    leverage: dict[str, str] = {}
    for p, robot in robots.items():
        path = (given.get(p) or bundled_model(p)).resolve()
        load_model(path)                                 # refuse a bad model before starting any worker
        models[p] = path
        lim = E.nav_params(robot).controller
        lever = power_leverage(load_power_function(path, clamp=True, smooth_abs=CONTROLLER_SMOOTH_ABS), robot,
                               v_max_mps=min(lim.v_max_mps, robot.limits.v_max_mps),
                               omega_max_radps=min(lim.omega_max_radps, robot.limits.omega_max_radps))
        leverage[p] = str(lever["note"])
    routes = E.pairs(pairs)
    specs = E.specs(plats, routes, runs)
    typer.echo(f"{len(specs)} runs on {'scheduler ' + scheduler if scheduler else f'a LocalCluster of {workers} workers'}")
    bounds = E.bounds(plats, routes)
    t0 = time.perf_counter()
    calls = [(s, str(models[s.platform]), time_limit) for s in specs]
    with progress_bar(f"experiment energy: {len(specs)} runs", len(specs)) as update:
        rows = on_cluster(E.run_energy_one, calls, workers=workers, scheduler=scheduler,
                          progress=lambda d, _t: update(d))
    wall = time.perf_counter() - t0
    first = routes[0].route
    examples: dict[str, dict] = {}
    for spec, row in zip(specs, rows, strict=True):
        xy, ref = row.pop("_xy", None), row.pop("_ref", None)
        row["planners_bound_j"] = bounds[(spec.platform, spec.route)]
        if spec.route == first and spec.seed == 0 and xy is not None:
            ex = examples.setdefault(spec.platform, {"route": first, "runs": {}})
            if "map" not in ex:
                ex["map"], ex["start"], ex["goal"] = E.pair_map(first, robots[spec.platform])
            ex["runs"][(spec.planner, spec.mode)] = {**row, "_xy": xy, "_ref": ref}
    import pandas as pd

    df = pd.DataFrame(rows)
    df["lower_bound_j"] = E.lower_bounds(df)
    with atomic_path(output, force=force) as tmp:
        tmp.mkdir()
        tg = write_energy_report(tmp, df, examples, {"pairs": pairs, "platforms": plats, "runs": runs,
                                                     "workers": workers, "scheduler": scheduler, "wall_s": wall,
                                                     "models": {p: str(m) for p, m in models.items()},
                                                     "leverage": leverage})
    for what, ok, got in tg:
        typer.echo(f"{'met' if ok else 'MISSED'}: {what} -- {got}")
    typer.echo(f"wrote {output}/report.md ({len(specs)} runs in {wall:.0f} s)")
