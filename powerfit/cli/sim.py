"""CLI: ``powerfit simulate …`` and ``powerfit map build``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import typer

from powerfit.cli._app import cli_errors, map_app, progress_bar, simulate_app
from powerfit.cli._display import physics_note
from powerfit.cli._options import files, platform_option, pose, positive
from powerfit.core.choices import LogFormat
from powerfit.core.errors import ConfigError
from powerfit.core.maps import MAP_RESOLUTION_M, MAX_RESOLUTION_M
from powerfit.core.robot import load_platform

#: The longest teleop session ``simulate teleop`` drives (a day; a pack is empty within hours).
MAX_MINUTES = 1440


@simulate_app.command("teleop")
@cli_errors
def simulate_teleop_cmd(
    output: Path = typer.Option(None, "-o", "--output", help="Log to write: a .bag file, or a folder for mcap/db3/csv (not with --ros1/--ros2)."),
    fmt: LogFormat = typer.Option(LogFormat.bag, "--format", help="ROS 1 bag, ROS 2 bag (mcap or sqlite3 db3), or rostopic-style CSVs."),
    minutes: float = typer.Option(None, "--minutes", help="Simulated minutes of teleoperation."),
    full_discharge: bool = typer.Option(False, "--full-discharge", help="Drive from 12.3 V down to 11.2 V, as the thesis's runs."),
    platform: str = platform_option(),
    world: str = typer.Option(None, "--world", help="World YAML, map YAML, or a bundled world name (default: open_room; open_field for a robot faster than 0.42 m/s)."),
    seed: int = typer.Option(0, "--seed", min=0, help="Seed for the operator's choices and sensor noise."),
    start_time: float = typer.Option(None, "--start-time", help="The session's start, epoch seconds (default: now, as a robot stamps its logs); fixed, the same command writes the same bytes."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing output."),
    ros1: bool = typer.Option(False, "--ros1", help="Drive a running robot over ROS 1 (/cmd_vel; walls seen in /scan), e.g. `powerfit simulate robot --ros1`, recorded with `rosbag record`."),
    ros2: bool = typer.Option(False, "--ros2", help="Drive a running robot over ROS 2 (DDS, this ROS_DOMAIN_ID), e.g. `powerfit simulate robot --ros2`, recorded with `powerfit record --ros2`."),
    wait: float = typer.Option(10.0, "--wait", help="--ros1/--ros2: seconds to wait for the ROS master and the robot's /scan at start."),
) -> None:
    """Drive the simulated robot with the thesis's teleop programs and write real log files (or drive a robot over ROS 1 or ROS 2)."""
    from powerfit.core.outputs import check_outputs
    from powerfit.core.signals import stop_on_signals
    from powerfit.sim.api import resolve_world, simulate_teleop, teleop_world
    from powerfit.sim.logs import write_log

    if minutes is not None and full_discharge:
        raise ConfigError("give either --minutes M or --full-discharge, not both")
    if minutes is None and not full_discharge:
        minutes = 5.0
    if minutes is not None and not (positive(minutes, "--minutes") <= MAX_MINUTES):
        raise ConfigError(f"--minutes {minutes:g}: at most {MAX_MINUTES} (a day); for a whole battery use --full-discharge")
    if ros1 and ros2:
        raise ConfigError("give --ros1 or --ros2, not both")
    if ros1 or ros2:
        from powerfit.ros.teleop import drive_teleop

        flag, recorder = ("--ros2", "`powerfit record --ros2`") if ros2 else ("--ros1", "`rosbag record`")
        if output is not None or full_discharge:
            raise ConfigError(f"{flag} drives a robot over ROS; record it with {recorder} instead of -o, and give "
                              "--minutes instead of --full-discharge")
        with stop_on_signals() as stop, progress_bar(f"teleop over ROS {2 if ros2 else 1}", minutes * 60) as update:
            driver = drive_teleop(load_platform(platform), minutes, ros2=ros2, seed=seed, progress=update, stop=stop,
                                  wait_s=positive(wait, "--wait", "seconds"))
        if stop.raised:
            typer.echo(f"powerfit: interrupted by {stop.name}; the robot was "
                       f"sent a stop after {len(driver.log)} manoeuvres", err=True)
            raise typer.Exit(stop.exit_code)
        typer.echo(f"drove {minutes:g} min of teleop over ROS {2 if ros2 else 1}: {len(driver.log)} manoeuvres")
        return
    if output is None:
        raise ConfigError("-o/--output: name the log to write (a .bag file, or a folder for mcap/db3/csv)")
    check_outputs([output], force=force, inputs=files(world, platform))
    params = load_platform(platform)
    w = resolve_world(world, default=teleop_world(params))
    total = minutes * 60 if minutes else None
    with progress_bar("simulating", total) as update:
        run = simulate_teleop(robot=params, world=w, minutes=None if full_discharge else minutes,
                              full_discharge=full_discharge, seed=seed, epoch_s=start_time, progress=update)
    n = write_log(run, output, fmt, force=force)
    sim = run.sim
    typer.echo(f"wrote {output} ({fmt.value}): {n} messages, {sim.t_s:.0f} s simulated, "
               f"{sim.energy_j:.0f} J, {sim.trace['voltage_v'][0]:.2f} -> {sim.voltage_v:.2f} V, "
               f"{len(sim.collisions)} collisions")
    physics_note(params)


@simulate_app.command("robot")
@cli_errors
def simulate_robot_cmd(
    ros1: bool = typer.Option(False, "--ros1", help="Run as a ROS 1 node on the ROS master (like turtlebot3_core)."),
    ros2: bool = typer.Option(False, "--ros2", help="Run as a ROS 2 node over DDS on this ROS_DOMAIN_ID (like turtlebot3_node)."),
    world: str = typer.Option("open_room", "--world", help="World YAML, map YAML or bundled world (e.g. thesis_config1)."),
    start: str = typer.Option(None, "--start", help="Start X,Y[,TH] in metres and radians; TH 0 when left out (default: the world's start)."),
    platform: str = platform_option(),
    speed: float = typer.Option(1.0, "--speed", help="Times faster than real time; other than 1, the node owns /clock (ROS 1: and sets /use_sim_time)."),
    duration: float = typer.Option(None, "--duration", help="Stop after this many simulated seconds (default: until Ctrl-C)."),
    truth: Path = typer.Option(None, "--truth", help="On exit, write the true power at every physics step (Parquet) and a JSON summary beside it."),
    twist_stamped: bool = typer.Option(False, "--twist-stamped", help="Take /cmd_vel as geometry_msgs/TwistStamped (Nav2's enable_stamped_cmd_vel) instead of Twist."),
    seed: int = typer.Option(0, "--seed", min=0, help="Seed of slip and sensor noise."),
) -> None:
    """The simulated robot as a live one: a ROS 1 or ROS 2 node like the TurtleBot3's (cmd_vel in; odom, joint_states, battery_state, imu, scan, tf and the true pose on /powerfit/true_pose out)."""
    from powerfit.core.signals import stop_on_signals
    from powerfit.ros.node import Link, Ros1Link, SimNodeSettings, run_sim_node
    from powerfit.sim import Simulator
    from powerfit.sim.api import resolve_world

    if ros1 == ros2:
        raise ConfigError("simulate robot: pass --ros1 or --ros2 (the middleware the node speaks)")
    positive(speed, "--speed")
    w = resolve_world(world)
    st = pose(start, "--start") if start else None
    if duration is not None:
        positive(duration, "--duration", "seconds")
    sim = Simulator(load_platform(platform), w, start=st, seed=seed)
    settings = SimNodeSettings(speed=speed, duration_s=duration, truth=truth, twist_stamped=twist_stamped)
    link: Link
    if ros2:
        from powerfit.ros.ros2 import Ros2Link

        link = Ros2Link()
    else:
        link = Ros1Link(settings)
    typer.echo(f"powerfit sim node ({'ROS 2' if ros2 else 'ROS 1'}) on {world} at ({sim.x:.2f}, {sim.y:.2f}, "
               f"{sim.theta:.2f}), {speed:g}x real time")
    with stop_on_signals() as stop:        # a signal ends the node between two ticks, the truth still written
        out = run_sim_node(sim, settings, link=link, seed=seed, stop=stop)
    typer.echo(f"sim node stopped after {out['t_s']:.1f} s: {out['energy_j']:.0f} J, {out['collisions']} collisions")


@map_app.command("build")
@cli_errors
def map_build_cmd(
    source: Path = typer.Argument(..., help="World YAML or bundled world (rendered exactly), or a log with LaserScan and Odometry (log-odds mapping)."),
    output: Path = typer.Option(..., "-o", "--output", help="Map YAML to write (its PGM is written beside it)."),
    resolution: float = typer.Option(MAP_RESOLUTION_M, "--resolution", help="Cell size in metres (0.05 = 20 cells/m, the thesis's map)."),
    match: bool = typer.Option(True, "--match/--odometry-only", help="A log: match each scan to the map built so far (the localizer's scan matcher), so that the odometry's drift does not smear the walls; or place each scan at its odometry pose."),
    force: bool = typer.Option(False, "--force", help="Overwrite existing outputs."),
) -> None:
    """Build a map_server occupancy map (YAML + PGM): render a world, or map a recorded drive (log-odds, each scan matched to the map so far)."""
    from powerfit.core.maps import save_map
    from powerfit.core.outputs import all_or_nothing, check_outputs
    from powerfit.sim.api import render_map, resolve_world

    if not (math.isfinite(resolution) and 0 < resolution <= MAX_RESOLUTION_M):    # (what load_map takes back)
        raise ConfigError(f"--resolution {resolution:g}: a cell size in (0, {MAX_RESOLUTION_M:g}] m")
    outputs = [output, output.with_suffix(".pgm")]
    check_outputs(outputs, force=force, inputs=[source])
    if source.suffix in (".bag", ".mcap", ".db3", ".csv") or source.is_dir():
        from powerfit.ingest.mapping import build_map
        from powerfit.nav.localize import ScanLocalizer

        with progress_bar(f"mapping {source.name}", 1.0) as update:
            m = build_map([source], resolution_m=resolution, matcher=ScanLocalizer if match else None, progress=update)
    else:
        m = render_map(resolve_world(str(source)), resolution)
    with all_or_nothing(outputs):
        save_map(m, output, force=force)
    rows, cols = m.shape
    typer.echo(f"wrote {output} and {output.with_suffix('.pgm').name}: {cols}x{rows} cells at {resolution} m, "
               f"{int(m.occupied.sum())} occupied")


@map_app.command("terrain")
@cli_errors
def map_terrain_cmd(
    runs: list[Path] = typer.Argument(..., help="Run folders of `powerfit nav` on this site (each with its terrain_learnt.yaml)."),
    prior: str = typer.Option(..., "--prior", help="The prior terrain: the world or map the runs planned on (a bundled world, a world YAML or map_server YAML with a terrain: section), or an earlier fused map."),
    output: Path = typer.Option(..., "-o", "--output", help="Site map YAML to write: the prior world with the fused terrain (its class image, confidence image and evidence beside it); `nav --world` drives on it, `nav --terrain` believes it."),
    trust: float = typer.Option(0.7, "--trust", help="Prior probability that the prior's class of a cell is right (a fused map's own confidence is used where it has one)."),
    force: bool = typer.Option(False, "--force", help="Overwrite existing outputs."),
) -> None:
    """Fuse a site's runs into one terrain map: each run's measured evidence added to the prior, each measurement counted once."""
    from powerfit.core.outputs import distinct_inputs
    from powerfit.learn.drive import load_terrain_map
    from powerfit.learn.fuse import fuse_runs, read_run_evidence, write_site

    if not 0.0 < trust < 1.0:
        raise ConfigError(f"--trust {trust:g}: a probability strictly between 0 and 1")
    distinct_inputs(runs, "run folder")
    evidence = [read_run_evidence(r) for r in runs]
    belief = fuse_runs(load_terrain_map(prior), evidence, trust=trust)
    write_site(belief, prior, evidence, output, trust=trust, force=force)
    _, conf = belief.best()
    driven = belief.driven
    sure = f", median confidence {float(np.median(conf[driven])):.2f} where driven" if driven.any() else ""
    typer.echo(f"wrote {output}: {len(runs)} runs fused over {prior}, {int(driven.sum())} of {driven.size} cells "
               f"({belief.resolution_m:g} m) driven{sure}")
