"""CLI: ``powerfit plan`` and ``powerfit nav``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import typer

from powerfit.cli._app import app, cli_errors, nav_progress
from powerfit.cli._display import physics_note
from powerfit.cli._options import files, old_name, platform_option, point, pose, positive, renamed, robot_limit
from powerfit.core.choices import Avoid, Objective, RobotKind
from powerfit.core.errors import ConfigError
from powerfit.core.robot import load_platform
from powerfit.nav.localize import Localization
from powerfit.nav.nmpc import Mode, Profile, Shooting, Solver
from powerfit.nav.planning import REFERENCE_INFLATION_M, Planner


@app.command("plan")
@cli_errors
def plan_cmd(
    source: str = typer.Argument(..., help="map_server map YAML, world YAML, or a bundled world (e.g. thesis_config1)."),
    start: str = typer.Option(..., "--start", help="Start X,Y[,TH] in metres and radians, as nav takes it; TH sets the heading --objective energy or time starts from (without it: facing the goal)."),
    goal: str = typer.Option(..., "--goal", help="Goal X,Y in metres."),
    output: Path = typer.Option(..., "-o", "--output", help="Path CSV to write (x, y in metres); a PNG is drawn beside it."),
    planner: Planner = typer.Option(Planner.grid, "--planner", help="grid (exact 8-connected search, pulled taut: the shortest grid path, or proof there is none) or OMPL's rrtstar, informed, bitstar."),
    budget: float = typer.Option(None, "--budget", help="Planning budget in seconds of the computer's time (default 0.5; as fit's --budget)."),
    time_s: float = old_name("--time"),
    iterations: int = typer.Option(None, "--iterations", help="Planning budget in RRT* iterations instead of seconds: the same path on any machine."),
    seed: int = typer.Option(0, "--seed", min=0, help="Seed of OMPL's sampler."),
    inflate: float = typer.Option(None, "--inflate", help=f"Obstacle inflation in metres (default: the platform's radius + its planning margin, as nav plans: {REFERENCE_INFLATION_M} m for the TurtleBot3; the thesis inflated by {REFERENCE_INFLATION_M} m alone)."),
    spacing: float = typer.Option(0.02, "--spacing", help="Spacing of the resampled path in metres."),
    hide_hidden: bool = typer.Option(True, "--known-only/--all-obstacles", help="For worlds: plan on what is visible at the start (hidden obstacles left out), as the thesis."),
    platform: str = platform_option(),
    objective: Objective = typer.Option(Objective.shortest, "--objective", help="shortest (the --planner's path), energy (the route and manoeuvres of least energy under --model, on the terrain each move crosses: a state lattice over position and heading) or time (the lattice's quickest); energy and time print the model's energy and time of the route beside the shortest path's."),
    model: Path = typer.Option(None, "--model", help="Power model JSON or CasADi Function for --objective energy or time (default: the bundled model of --platform)."),
    v_max: float = typer.Option(None, "--v-max", help="--objective energy or time: top speed, m/s (default: the thesis profile's, made the platform's)."),
    omega_max: float = typer.Option(None, "--omega-max", help="--objective energy or time: top turn rate, rad/s (default: the thesis profile's, made the platform's)."),
    force: bool = typer.Option(False, "--force", help="Overwrite existing outputs."),
) -> None:
    """Plan a reference path on an occupancy grid: an exact grid search pulled taut (or OMPL's RRT*), resampled."""
    from powerfit.core.outputs import check_outputs
    from powerfit.routes import PlanRequest, write_plan

    png = output.with_suffix(".png")
    check_outputs([output, png], force=force, inputs=files(source, platform, model))
    x, y, th = pose(start, "--start")
    req = PlanRequest(source, (x, y) if start.count(",") == 1 else (x, y, th), point(goal, "--goal"), platform=load_platform(platform),
                      planner=planner, time_s=positive(renamed(budget, time_s, "--budget", "--time", 0.5), "--budget", "seconds"), iterations=iterations, seed=seed,
                      inflation_m=inflate, spacing_m=positive(spacing, "--spacing", "metres"), known_only=hide_hidden,
                      objective=objective, model=model,
                      v_max_mps=robot_limit(v_max, "--v-max", "v_max_mps", "m/s"),
                      omega_max_radps=robot_limit(omega_max, "--omega-max", "omega_max_radps", "rad/s"))
    out = write_plan(req, output, png, force=force)
    r = out.result
    if out.note:
        typer.echo(f"note: {out.note}", err=True)
    typer.echo(f"wrote {output} ({len(r.path)} points every {spacing} m) and {png}: {r.planner} path of "
               f"{r.length_m:.3f} m, planned in {r.solve_s:.2f} s")
    if out.predicted is not None and out.shortest is not None:
        for name, p, length in (("this route", out.predicted, r.length_m), ("shortest path", out.shortest, out.shortest_m)):
            ground = ", ".join(f"{t} {v['distance_share'] * 100:.0f} % of the way, {v['energy_share'] * 100:.0f} % of "
                               f"the energy" for t, v in p.terrain.items())
            typer.echo(f"  {name}: {length:.2f} m, predicted {p.energy_j:.0f} J (±{p.band_frac * 100:.0f} %) in "
                       f"{p.time_s:.1f} s" + (f"; {ground}" if ground else ""))
        saved = 1 - out.predicted.energy_j / out.shortest.energy_j if out.shortest.energy_j > 0 else 0.0
        typer.echo(f"  predicted saving against the shortest path: {saved * 100:.1f} % of the energy, "
                   f"{out.predicted.time_s - out.shortest.time_s:+.1f} s")


@app.command("nav")
@cli_errors
def nav_cmd(
    output: Path = typer.Option(..., "-o", "--output", help="Run folder: log.parquet, summary.json, path.png, timeseries.png."),
    world: str = typer.Option("thesis_config1", "--world", help="World YAML, map_server map YAML, or a bundled world (default: thesis configuration 1)."),
    start: str = typer.Option(None, "--start", help="Start X,Y[,TH] in metres and radians; TH 0 (facing +x) when left out (default: the world's start)."),
    goal: str = typer.Option(None, "--goal", help="Goal X,Y in metres (default: the world's first goal)."),
    platform: str = platform_option(),
    model: Path = typer.Option(None, "--model", help="Power model: a model JSON (from `powerfit fit`) or a CasADi Function file (`powerfit export --to function`); default: the bundled model of --platform (TurtleBot3 Burger, Husky A200)."),
    no_power: bool = typer.Option(False, "--no-power", help="Drop the power term (weight 0)."),
    params: Path = typer.Option(None, "--params", help="Parameter YAML (controller weights, horizons and limits; navigation tolerances, recoveries and monitor; localization), over its profile, in powerfit's form or a ROS 2 parameter file's (powerfit_nav: ros__parameters: ...); start from a bundled one: `powerfit params copy thesis` (or fast). Options given here override it."),
    profile: Profile = typer.Option(None, "--profile", help="NMPC profile: thesis (N 4, Nc 1, dt 1.8 s) or fast (N 10, dt 0.4 s re-solved every 0.2 s, safety guard); default: the --params file's, else thesis."),
    mode: Mode = typer.Option(None, "--mode", help="With a power model: power (thesis: w·ΣP) or energy (energy per metre of progress); default: the profile's (power)."),
    power_weight: float = typer.Option(None, "--power-weight", help="Weight of the power term: w_power per watt (power mode) or w_energy per joule (energy mode); default: the profile's (0.001, 0.02)."),
    avoid: Avoid = typer.Option(Avoid.potential, "--avoid", help="Obstacle avoidance: potential (thesis potential field) or replan (stop and plan again)."),
    solver: Solver = typer.Option(None, "--solver", help="NLP solver: ipopt (interior point, MUMPS; the default) or fatrop (interior point, BLASFEO; about 2x faster here)."),
    shooting: Shooting = typer.Option(None, "--shooting", help="Transcription: single (the moves are the unknowns; fastest for these horizons; the default) or multiple (fatrop's stage-wise layout, for long horizons)."),
    jit: bool = typer.Option(False, "--jit", help="Compile the NMPC to C with gcc (cached per machine in ~/.cache/powerfit or $POWERFIT_CACHE_DIR; the first build takes seconds; 1.5-3x faster solves)."),
    localization: Localization = typer.Option(Localization.scan, "--localization", help="Pose on the map: scan (each lidar scan matched to the map, fused with odometry), tf (ROS: the map->odom transform of AMCL or slam_toolbox on /tf) or odom (odometry alone; drifts)."),
    planner: Planner = typer.Option(None, "--planner", help="Reference path: grid (exact 8-connected search, pulled taut) or rrtstar/informed/bitstar (OMPL); default rrtstar for the thesis profile, grid otherwise."),
    robot: RobotKind = typer.Option(RobotKind.sim, "--robot", help="Robot: sim (the simulator, in-process), ros1 (rospy: a TurtleBot3 or `powerfit simulate robot --ros1`), ros2 (rclpy over DDS: a ROS 2 robot or `powerfit simulate robot --ros2`; pip install 'powerfit[ros2]')."),
    odom_topic: str = typer.Option("/odom", "--odom-topic", help="ROS robots: odometry topic."),
    scan_topic: str = typer.Option("/scan", "--scan-topic", help="ROS robots: lidar scan topic."),
    battery_topic: str = typer.Option("/battery_state", "--battery-topic", help="ROS robots: battery state topic (voltage, current)."),
    battery_voltage: str = typer.Option(None, "--battery-voltage", help="ROS robots whose battery is no BatteryState: the pack voltage as TOPIC.FIELD of any message (a Jackal's /status.measured_battery), with --battery-current."),
    battery_current: str = typer.Option(None, "--battery-current", help="With --battery-voltage: the discharge current (positive while discharging) as TOPIC.FIELD of the same topic (/status.total_current)."),
    cmd_topic: str = typer.Option("/cmd_vel", "--cmd-topic", help="ROS robots: velocity command topic."),
    twist_stamped: bool = typer.Option(False, "--twist-stamped", help="ROS 2 robots: send geometry_msgs/TwistStamped on the command topic (as Jazzy's Nav2 with enable_stamped_cmd_vel) instead of Twist."),
    wait: float = typer.Option(10.0, "--wait", help="ROS robots: seconds to wait for the ROS master and each topic at start."),
    seed: int = typer.Option(0, "--seed", min=0, help="Seed of sensor noise and the planner."),
    time_limit: float = typer.Option(None, "--time-limit", help="Give up after this many seconds of driving (robot time); default 300."),
    recover_after: float = typer.Option(None, "--recover-after", help="Potential field: no progress along the path for this many seconds -> stop and replan from here (0: never); default 10."),
    monitor_margin: float = typer.Option(None, "--monitor-margin", help="Collision monitor: slow any command whose arc and stop would come this close (m, beyond the robot's radius) to a lidar return seen in the last 2 s, or still in the lidar's blind zone; negative: monitor off; default 0.01."),
    objective: Objective = typer.Option(Objective.shortest, "--objective", help="Reference path: shortest (the planner's), energy (the route and manoeuvres of least energy under the power model, on the terrain each move crosses) or time (the lattice's quickest)."),
    allow_other_model: bool = typer.Option(False, "--allow-other-model", help="Drive with a model fitted for another robot (refused otherwise); the summary says so."),
    reserve: float = typer.Option(None, "--reserve", help="Refuse (exit 1, nothing driven) a goal whose predicted energy, with its band, would take the pack below this share of its charge, e.g. 0.2; without it, such a goal is only warned about."),
    terrain: Path = typer.Option(None, "--terrain", help="The terrain map the robot believes, over --world's obstacles: a learnt map (a run's terrain_learnt.yaml, `powerfit map terrain -o`) or any world or map with a terrain: section; default: --world's own (in the simulator the world's terrain stays the truth)."),
    learn_terrain: bool = typer.Option(None, "--learn-terrain/--no-learn-terrain", help="On a terrain map with a model that prices the ground: tell the terrain from the measured power as it drives (with --objective energy, replan where that changes the route's energy by over navigation.terrain_replan_share), and write terrain_learnt.yaml in the run folder; default: the --params file's (on)."),
    serve: bool = typer.Option(False, "--serve", help="--robot ros2: drive to each goal received on /goal_pose (geometry_msgs/PoseStamped in the map frame, RViz2's 2D Goal Pose) until Ctrl-C; each run in OUTPUT/goal_NNN, listed in OUTPUT/goals.csv."),
    force: bool = typer.Option(False, "--force", help="Replace an existing run folder."),
) -> None:
    """Drive the robot to a goal on a map: reference path, localization on the map, then the energy-aware NMPC with potential-field avoidance."""
    from powerfit.core.outputs import check_outputs
    from powerfit.core.signals import stop_on_signals
    from powerfit.mission import NavRefused, NavRequest, navigate
    from powerfit.nav.params import NavOverrides, resolve_params
    from powerfit.runfolder import is_refusal, write_refusal, write_run

    robot_description = load_platform(platform)
    resolved = resolve_params(params, NavOverrides(
        profile=profile, mode=mode, solver=solver, shooting=shooting, jit=True if jit else None,
        power_weight=power_weight, time_limit_s=time_limit, stall_s=recover_after, monitor_margin_m=monitor_margin,
        learn_terrain=learn_terrain),
        platform=robot_description)
    req = NavRequest(
        world=world, start=pose(start, "--start") if start else None, goal=point(goal, "--goal") if goal else None,
        platform=robot_description, model=model, power_term=not no_power, params=resolved,
        avoid=avoid, robot=robot, localization=localization, planner=planner,
        topics=(odom_topic, scan_topic, battery_topic, cmd_topic), twist_stamped=twist_stamped,
        battery_fields=_battery_fields(battery_voltage, battery_current),
        wait_s=positive(wait, "--wait", "seconds"),
        seed=seed, reserve=reserve, objective=objective, allow_other_model=allow_other_model, terrain=terrain)
    force = force or is_refusal(output)      # a refusal's folder never blocks the corrected command
    check_outputs([output], force=force, inputs=files(model, world, params, platform, terrain))
    if serve:
        if robot is not RobotKind.ros2 or goal:
            raise ConfigError("--serve drives to the goals sent on /goal_pose over ROS 2: pass --robot ros2, "
                              "and no --goal")
        from powerfit.serve import serve_goals

        with stop_on_signals() as stop:
            n = serve_goals(req, output, stop=stop, force=force, say=typer.echo,
                            report=lambda run, folder: _report(run, folder, req))
        typer.echo(f"served {n} goals; the runs are in {output} (goals.csv lists them)")
        if stop.raised:
            raise typer.Exit(stop.exit_code)
        return
    with stop_on_signals() as stop, nav_progress(req.goal) as progress:
        try:
            out = navigate(req, stop=stop, progress=progress)
        except NavRefused as err:
            with stop.deferred():
                write_refusal(err, output, force=force)
            typer.echo(f"powerfit: error: {str(err).splitlines()[0]}; nothing was driven and the refusal is in "
                       f"{output} (the corrected command replaces it)", err=True)
            raise typer.Exit(stop.exit_code if stop.raised else 1) from None
        with stop.deferred():          # a signal now is noted, and the run folder still written whole
            write_run(out, output, force=force)
    _report(out, output, req)
    if stop.raised:
        what = "the run so far" if out.summary["status"] == "interrupted" else \
            f"the run, which had ended ({out.summary['status']}),"
        typer.echo(f"powerfit: interrupted by {stop.name}; the robot was "
                   f"sent a stop and {what} is in {output}", err=True)
        raise typer.Exit(stop.exit_code)
    if not out.summary["success"]:
        s = out.summary
        why = s.get("error") or {
            "missed": f"the robot believed it arrived, but its true pose is {s.get('true_goal_error_m', 0):.3f} m from "
                      f"the goal (more than {req.settings.success_tolerance_m} m)",
            "timeout": f"the goal was not reached in --time-limit {req.settings.time_limit_s:g} s",
            "collision": "the robot collided"}.get(s["status"], s["status"])
        typer.echo(f"powerfit: error: {why}; the robot was stopped and the run is in {output}", err=True)
        raise typer.Exit(1)
    if req.robot is RobotKind.sim:
        physics_note(req.platform)


def _battery_fields(voltage: str | None, current: str | None) -> tuple[str, str] | None:
    """--battery-voltage and --battery-current, both or neither."""
    if (voltage is None) != (current is None):
        raise ConfigError("--battery-voltage and --battery-current go together: the pack voltage and the discharge "
                          "current, TOPIC.FIELD of one topic (e.g. /status.measured_battery, /status.total_current)")
    return None if voltage is None or current is None else (voltage, current)


def _report(out: Any, output: Path, req: Any) -> None:
    """The lines ``nav`` prints of a finished run."""
    from powerfit.nav.predict import end_soc_words

    s = out.summary
    where = (f" (true pose {s['true_goal_error_m']:.3f} m from the goal)" if "true_goal_error_m" in s else
             f" (by {s['judged_by']})")
    clearance = s.get("min_clearance_m", float("nan"))
    seen = (f"{s['collisions']} collisions, min clearance {clearance:.3f} m" if math.isfinite(clearance) else
            "collisions and clearance unknown (a live robot: no truth)")
    typer.echo(f"wrote {output}: {s['status']} in {s['time_s']:.1f} s{where}, {s.get('energy_j', 0):.0f} J, "
               f"{seen}, solve {s.get('solve_ms_median', float('nan')):.2f} ms median")
    if "predicted_energy_j" in s:
        spent = "true (the simulator's)" if "true_goal_error_m" in s else "measured (the battery's)"   # as the figures say
        typer.echo(f"  energy: {spent} {s.get('energy_j', float('nan')):.0f} J, the model predicts "
                   f"{s['predicted_energy_j']:.0f} J for the drive ({s.get('prediction_error_pct', float('nan')):+.1f} %), "
                   f"{s['planned_energy']['predicted_energy_j']:.0f} J for the reference path before it; "
                   f"{end_soc_words(s['predicted_end_soc'])}")
    truth, guess = s.get("terrain") or {}, s.get("predicted_terrain") or {}
    if truth:                           # the ground it crossed: the simulator's truth beside the model's
        typer.echo("  terrain: " + ", ".join(
            f"{t} {v['distance_share'] * 100:.0f} % of the way, {v['energy_share'] * 100:.0f} % of the energy"
            + (f" (predicted {guess[t]['energy_share'] * 100:.0f} %)" if t in guess else "") for t, v in truth.items()))
    learnt = s.get("terrain_learning")
    if learnt:                          # what its own power told it of the ground
        typer.echo(f"  learnt terrain: {learnt['cells_driven']} cells of {learnt['cell_m']:g} m driven ("
                   + ", ".join(f"{c} {n}" for c, n in learnt["classes"].items())
                   + f"), {learnt['changed_cells']} unlike the map, {len(learnt['replans'])} replans; "
                   f"{output}/terrain_learnt.yaml")
    if s.get("model_note"):             # another robot's model insisted on, or the description changed since
        typer.echo(f"  note: {s['model_note']}")
    lever = s.get("power_leverage")
    if lever and not lever["can_save_energy"]:
        typer.echo(f"  note: {lever['note']}")      # on stdout with the run's report: stderr is for errors


@app.command("predict")
@cli_errors
def predict_cmd(
    source: Path = typer.Argument(..., help="A run folder (from `powerfit nav`) or a reference path CSV (x,y; from `powerfit plan`)."),
    model: Path = typer.Option(None, "--model", help="Power model JSON or CasADi Function (default: a run's own model, else the bundled model of the platform)."),
    platform: str = typer.Option(None, "--platform", help="Robot description: a bundled name or a YAML file (default: the robot a run folder drove, else turtlebot3_burger)."),
    allow_other_model: bool = typer.Option(False, "--allow-other-model", help="Price with a model fitted for another robot (refused otherwise)."),
    soc: float = typer.Option(1.0, "--soc", help="State of charge at the start of a path (a run folder has its own)."),
    v_max: float = typer.Option(None, "--v-max", help="A path's top speed, m/s (default: the thesis profile's, made the platform's)."),
    omega_max: float = typer.Option(None, "--omega-max", help="A path's top turn rate, rad/s (default: the thesis profile's, made the platform's)."),
    world: str = typer.Option(None, "--world", help="The world or map whose terrain the path crosses (a run folder names its own): each stretch priced on its ground."),
) -> None:
    """The energy, time and end SoC the power model predicts for a plan or a finished run, with a band from its validation."""
    from powerfit.runfolder import predict

    p, measured = predict(source, model=model, platform=load_platform(platform) if platform else None, soc=soc,
                          v_max_mps=robot_limit(v_max, "--v-max", "v_max_mps", "m/s"),
                          omega_max_radps=robot_limit(omega_max, "--omega-max", "omega_max_radps", "rad/s"),
                          allow_other_model=allow_other_model, world=world)
    extra = f"; the run took {measured:.0f} J ({(p.energy_j - measured) / measured * 100:+.1f} %)" if measured else ""
    typer.echo(f"{source}: {p.energy_j:.1f} J ({p.low_j:.1f} .. {p.high_j:.1f}), {p.time_s:.1f} s, {p.soc_words}{extra}")
    typer.echo(f"  {p.how}")
    for name, share in p.terrain.items():
        typer.echo(f"  {name}: {share['distance_m']:.1f} m ({share['distance_share'] * 100:.0f} % of the way), "
                   f"{share['energy_j']:.0f} J ({share['energy_share'] * 100:.0f} % of the energy)")
