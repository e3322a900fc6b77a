"""CLI: ``powerfit plan``."""

from __future__ import annotations

from pathlib import Path

import typer

from powerfit.cli import app, cli_errors, sigterm_interrupts
from powerfit.errors import ConfigError
from powerfit.nav.planning import REFERENCE_INFLATION_M, REFERENCE_ITERATIONS, Planner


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
    iterations: int = typer.Option(None, "--iterations", help="Planning budget in RRT* iterations instead of seconds: the same path on any machine."),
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
    r = plan_path(m, s, g, planner=planner, time_s=time_s, seed=seed, inflation_m=inflate, spacing_m=spacing,
                  iterations=iterations)
    with atomic_path(output, force=force) as tmp:
        np.savetxt(tmp, r.path, delimiter=",", header="x,y", comments="", fmt="%.6f")
    plot_plan(m, inflate_map(m, inflate), r.path, s, g, png, force=force,
              title=f"{r.planner}: {r.length_m:.3f} m in {r.solve_s:.2f} s (inflation {inflate} m)")
    typer.echo(f"wrote {output} ({len(r.path)} points every {spacing} m) and {png}: {r.planner} path of "
               f"{r.length_m:.3f} m, planned in {r.solve_s:.2f} s")


DEFAULT_MODEL = Path(__file__).resolve().parents[1] / "models" / "burger_power.json"


@app.command("nav")
@cli_errors
def nav_cmd(
    output: Path = typer.Option(..., "-o", "--output", help="Run folder: log.parquet, summary.json, path.png, timeseries.png."),
    world: str = typer.Option("thesis_config1", "--world", help="World YAML or bundled world (default: thesis configuration 1)."),
    start: str = typer.Option(None, "--start", help="Start X,Y,TH (default: the world's start)."),
    goal: str = typer.Option(None, "--goal", help="Goal X,Y (default: the world's first goal)."),
    model: Path = typer.Option(None, "--model", help="Power model JSON (default: models/burger_power.json)."),
    no_power: bool = typer.Option(False, "--no-power", help="Drop the power term (weight 0)."),
    profile: str = typer.Option("thesis", "--profile", help="NMPC profile: thesis (N 4, Nc 1, dt 1.8 s) or fast (N 10, dt 0.4 s re-solved every 0.2 s, safety guard)."),
    mode: str = typer.Option("power", "--mode", help="With a power model: power (thesis: w·ΣP) or energy (energy per metre of progress)."),
    avoid: str = typer.Option("potential", "--avoid", help="Obstacle avoidance: potential (thesis potential field) or replan (stop and rerun RRT*)."),
    solver: str = typer.Option("ipopt", "--solver", help="NLP solver: ipopt (interior point, MUMPS) or fatrop (interior point, BLASFEO; about 2x faster here)."),
    shooting: str = typer.Option("single", "--shooting", help="Transcription: single (the moves are the unknowns; fastest for these horizons) or multiple (fatrop's stage-wise layout, for long horizons)."),
    jit: bool = typer.Option(False, "--jit", help="Compile the NMPC to C with gcc (cached per machine in ~/.cache/powerfit or $POWERFIT_CACHE_DIR; the first build takes seconds; 1.5-3x faster solves)."),
    robot: str = typer.Option("sim", "--robot", help="Robot: sim (the simulator, in-process), ros1 (rospy: a TurtleBot3 or `powerfit simulate robot --ros1`), ros2 (rclpy, where ROS 2 is sourced)."),
    odom_topic: str = typer.Option("/odom", "--odom-topic", help="ROS robots: odometry topic."),
    scan_topic: str = typer.Option("/scan", "--scan-topic", help="ROS robots: lidar scan topic."),
    battery_topic: str = typer.Option("/battery_state", "--battery-topic", help="ROS robots: battery state topic (voltage, current)."),
    cmd_topic: str = typer.Option("/cmd_vel", "--cmd-topic", help="ROS robots: velocity command topic."),
    wait: float = typer.Option(10.0, "--wait", help="ROS robots: seconds to wait for each topic at start."),
    seed: int = typer.Option(0, "--seed", help="Seed of sensor noise and the planner."),
    time_limit: float = typer.Option(300.0, "--time-limit", help="Give up after this many simulated seconds."),
    recover_after: float = typer.Option(10.0, "--recover-after", help="Potential field: no progress along the path for this many seconds -> stop and replan from here (0: never)."),
    monitor_margin: float = typer.Option(0.01, "--monitor-margin", help="Collision monitor: slow any command whose arc and stop would come this close (m, beyond the robot's radius) to a lidar return seen in the last 2 s, or still in the lidar's blind zone; negative: monitor off."),
    force: bool = typer.Option(False, "--force", help="Replace an existing run folder."),
) -> None:
    """Drive the robot to a goal: RRT* reference path, then the energy-aware NMPC with potential-field avoidance."""
    import json

    import numpy as np

    from powerfit._io import atomic_path, check_output
    from powerfit.export import load_power_function
    from powerfit.nav.nmpc import CONTROLLER_SMOOTH_ABS, NMPC, profile as nmpc_profile
    from powerfit.nav.planning import inflate as inflate_map, plan_path
    from powerfit.nav.plot import plot_run
    from powerfit.nav.robot import SimRobot
    from powerfit.nav.run import AVOID, NavSettings, Replanner, run_navigation
    from powerfit.sim import Simulator, VectorWorld, default_robot, render_map, resolve_world

    settings = nmpc_profile(profile, mode=mode, solver=solver, jit=jit, transcription=shooting)
    if not np.isfinite(monitor_margin):
        raise ConfigError(f"--monitor-margin {monitor_margin}: give metres beyond the robot's radius (default 0.01), "
                          "or a negative number to turn the monitor off")
    margin = monitor_margin if monitor_margin >= 0 else None
    if avoid not in AVOID:
        raise ConfigError(f"--avoid {avoid!r}: choose {', '.join(AVOID)}")
    if robot not in ("sim", "ros1", "ros2"):
        raise ConfigError(f"--robot {robot!r}: choose sim, ros1 or ros2")
    if not recover_after >= 0:
        raise ConfigError(f"--recover-after {recover_after}: must be >= 0 seconds (0: never)")
    check_output(output, force=force)
    w = resolve_world(world)
    params = default_robot()
    st = tuple(float(v) for v in start.split(",")) if start else tuple(w.start)
    if len(st) != 3:
        raise ConfigError(f"--start {start!r}: expected X,Y,TH")
    gl = _xy(goal, "--goal") if goal else (tuple(w.goals[0]) if w.goals else None)
    if gl is None:
        raise ConfigError(f"{world}: the world names no goal; pass --goal X,Y")
    power = None
    if not no_power:
        mpath = model or DEFAULT_MODEL
        if not mpath.exists():
            raise ConfigError(f"{mpath}: no power model; pass --model MODEL.json (from `powerfit fit`) or --no-power")
        power = load_power_function(mpath, clamp=True, smooth_abs=CONTROLLER_SMOOTH_ABS)
    known = w.without(hidden=True) if isinstance(w, VectorWorld) else w
    m = render_map(known, 0.05)
    inflation = params.geometry.robot_radius_m + REFERENCE_INFLATION_M
    ref = plan_path(m, (st[0], st[1]), gl, seed=seed, inflation_m=inflation, iterations=REFERENCE_ITERATIONS)
    ctrl = NMPC(settings, power=power)
    sim = None
    if robot == "sim":
        sim = Simulator(params, w, start=st, seed=seed)  # type: ignore[arg-type]
        bot = SimRobot(sim, seed=seed)
    else:
        from powerfit.ros.robot import RosTopics

        topics = RosTopics(odom_topic, scan_topic, battery_topic, cmd_topic)
        if robot == "ros1":
            from powerfit.ros.robot import Ros1Robot

            bot = Ros1Robot(params, topics, wait_s=wait, origin=st)
        else:
            from powerfit.ros.ros2 import Ros2Robot

            bot = Ros2Robot(params, topics, wait_s=wait, origin=st)
    replanner = Replanner(m, inflation, robot_radius_m=params.geometry.robot_radius_m, seed=seed)   # replan, or recover
    with sigterm_interrupts():
        res = run_navigation(bot, ref.path, gl, ctrl, settings=NavSettings(time_limit_s=time_limit, stall_s=recover_after,
                                                                  monitor_margin_m=margin),
                             avoid=avoid, replanner=replanner)
    summary = {**res.summary, "world": world, "start": list(st), "goal": list(gl), "robot": robot, "profile": profile,
               "mode": mode if power is not None else "no_power", "avoid": avoid, "solver": solver,
               "shooting": shooting, "jit": jit, "monitor_margin_m": margin,
               "power_term": power is not None, "model": str(model or DEFAULT_MODEL) if power is not None else None,
               "reference_path_m": ref.length_m, "plan_s": ref.solve_s, "plan_inflation_m": inflation}
    with atomic_path(output, force=force) as tmp:
        tmp.mkdir()
        res.log.to_parquet(tmp / "log.parquet", index=False)
        np.savetxt(tmp / "reference_path.csv", ref.path, delimiter=",", header="x,y", comments="", fmt="%.6f")
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        true_xy = np.column_stack([sim.trace["x"], sim.trace["y"]]) if sim is not None else None
        hidden = render_map(w, 0.05).occupied & ~m.occupied if isinstance(w, VectorWorld) else None
        plot_run(m, inflate_map(m, inflation), ref.path, res.log, gl, tmp, true_xy=true_xy,
                 hidden=hidden, replanned=res.replanned,
                 title=f"{world}: {summary['status']} in {summary['time_s']:.1f} s, {summary.get('energy_j', 0):.0f} J")
    typer.echo(f"wrote {output}: {summary['status']} in {summary['time_s']:.1f} s, {summary.get('energy_j', 0):.0f} J, "
               f"{summary['collisions']} collisions, min clearance {summary.get('min_clearance_m', float('nan')):.3f} m, "
               f"solve {summary.get('solve_ms_median', float('nan')):.2f} ms median")
    if not summary["success"]:
        raise typer.Exit(1)
