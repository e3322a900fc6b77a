"""CLI: ``powerfit inspect``, ``powerfit ingest`` and ``powerfit record``."""

from __future__ import annotations

from pathlib import Path

import typer

from powerfit.cli._app import app, cli_errors
from powerfit.cli._display import fit_width, terminal_width
from powerfit.cli._options import files, old_name, renamed
from powerfit.core import columns as C
from powerfit.core.choices import SocMethod, Split, TimeBase
from powerfit.core.robot import load_platform


def _ts(ns: int | None) -> str:
    import pandas as pd

    return "-" if ns is None else pd.Timestamp(ns, unit="ns").strftime("%Y-%m-%d %H:%M:%S.%f")[:-3]


@app.command("inspect")
@cli_errors
def inspect_cmd(
    logs: list[Path] = typer.Argument(..., help="Log files or folders (bag, ROS 2 bag folder, db3, mcap, CSV)."),
    typestore: str = typer.Option(None, "--typestore", help="Message definitions for logs that lack them: noetic, humble or jazzy."),
    recover: bool = typer.Option(False, "--recover", help="Read the readable prefix of a truncated MCAP."),
    recipe_out: Path = typer.Option(None, "--recipe-out", help="Write the recipe guessed from a table's columns (CSV, text) to this YAML, alone; the report goes to stderr."),
    force: bool = typer.Option(False, "--force", help="Overwrite --recipe-out."),
    platform: str = typer.Option(None, "--platform", help="The robot that wrote the log (bundled name or robot YAML): a guessed recipe names it, checks the speeds against its limits and the voltage against its pack, and takes its pack's nominal voltage where the log has none."),
) -> None:
    """What each log holds, as `rosbag info` tells it.

    Format, size, duration, start and end, message totals, and per topic its count, rate, type and
    header-clock offset; for a table of columns, a recipe guessed from them."""
    from powerfit.core.errors import ConfigError, FormatError
    from powerfit.core.outputs import atomic_path, check_outputs
    from powerfit.ingest.guess import guess_joined_recipe, guess_recipe
    from powerfit.ingest.inspect import inspect_log

    width = terminal_width()
    robot = None
    if platform is not None:
        from powerfit.core.robot import load_platform

        robot = load_platform(platform)

    def guessed_for(path: Path) -> str:
        run = _run_of_tables(Path(path))
        if run is not None:
            return guess_joined_recipe(run[0], run[1], robot, platform)
        return guess_recipe(path, robot, platform)

    if recipe_out is not None:
        tables = [p for p in logs if (Path(p).is_file() and Path(p).suffix.lower() in _TABULAR)
                  or _run_of_tables(Path(p)) is not None]
        if len(tables) != 1 or len(logs) != 1:
            raise ConfigError(f"--recipe-out {recipe_out}: give one table (CSV or text), or one run's folder of "
                              f"tables, to guess a recipe from; got {len(logs)} log(s)")
        check_outputs([recipe_out], force=force, inputs=list(logs))
        guessed = guessed_for(Path(tables[0]))
        if not any(line and not line.startswith("#") for line in guessed.splitlines()):
            raise ConfigError(f"{tables[0]}: no data rows to guess a recipe from; {recipe_out} not written")
        with atomic_path(recipe_out, force=force) as tmp:
            tmp.write_text(guessed)
        typer.echo(f"wrote {recipe_out}: the recipe guessed from {tables[0]}; check every line, then `powerfit "
                   f"ingest {tables[0]} --recipe {recipe_out}`", err=True)
        return
    for path in logs:
        tabular = Path(path).is_file() and Path(path).suffix.lower() in _TABULAR
        try:
            lf, reports = inspect_log(path, typestore=typestore, recover=recover)
        except FormatError as err:
            if not tabular:
                raise
            typer.echo(fit_width(f"{path}: not a ROS log or topic export ({str(err).split(': ', 1)[-1]})", width))
            typer.echo(guessed_for(Path(path)), nl=False)
            continue
        starts = [r.start_ns for r in reports if r.start_ns is not None]
        ends = [r.end_ns for r in reports if r.end_ns is not None]
        size = sum(f.stat().st_size for f in ([Path(path)] if Path(path).is_file() else Path(path).rglob("*"))
                   if f.is_file())
        duration = (max(ends) - min(starts)) / 1e9 if starts else 0.0
        head = [("path", str(path)), ("format", lf.format), ("size", _size(size)),
                ("duration", f"{duration:.1f} s ({int(duration // 60)} min {duration % 60:04.1f} s)"),
                ("start", _ts(min(starts)) + " UTC" if starts else "-"), ("end", _ts(max(ends)) + " UTC" if ends else "-"),
                ("messages", str(sum(r.count for r in reports)))]
        for key, value in head:
            typer.echo(fit_width(f"{key + ':':<10} {value}", width))
        for w in lf.warnings:
            typer.echo(fit_width(f"warning:   {w}", width))
        typer.echo("topics:")
        tw = max((len(r.topic) for r in reports), default=5)
        cw = max((len(str(r.count)) for r in reports), default=1)
        for r in reports:
            if r.header_offset_s is None:
                off = "no header"
            elif abs(r.header_offset_s) > 1.0:
                off = f"header {r.header_offset_s:+.6g} s: another clock"
            else:
                off = f"header {r.header_offset_s * 1e3:+.3f} ms"
            typer.echo(fit_width(f"  {r.topic:<{tw}}  {r.count:>{cw}} msgs @ {r.rate_hz:7.2f} Hz  {r.msgtype}  ({off})",
                                 width))
        joined = _run_of_tables(Path(path))
        if joined is not None:
            typer.echo(fit_width(f"tables, not ROS messages: one run of {len(joined[1])} files in {joined[0]}, a "
                                 "recipe that joins them by time (edit; --recipe FILE):", width))
            typer.echo(guessed_for(Path(path)), nl=False)
        elif tabular and any(r.msgtype.endswith("unknown") for r in reports):
            typer.echo(fit_width("no ROS message fields: a recipe guessed from the columns (edit; --recipe FILE):",
                                 width))
            typer.echo(guessed_for(Path(path)), nl=False)


#: Files that may be any robot's table rather than a ROS topic export.
_TABULAR = (".csv", ".txt", ".tsv", ".dat", ".log")


def _run_of_tables(path: Path) -> tuple[Path, list[Path]] | None:
    """A folder of a robot's own tables (no rostopic export: none starts with ``%time``) as one run:
    the folder and its tables; a folder of such folders stands for its first. None otherwise."""
    if not path.is_dir():
        return None
    for folder in (path, *sorted(p for p in path.iterdir() if p.is_dir())):
        tables = sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in _TABULAR)
        if len(tables) >= 2:
            heads = []
            for t in tables:
                with t.open("r", encoding="utf-8", errors="replace") as f:
                    heads.append(f.readline())
            return None if any(h.lstrip().startswith("%time") for h in heads) else (folder, tables)
    return None


def _size(n: int) -> str:
    for unit in ("B", "KB", "MB", "GB"):
        if n < 1024 or unit == "GB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{n} B"
        n /= 1024  # type: ignore[assignment]
    return f"{n} B"


@app.command("ingest")
@cli_errors
def ingest_cmd(
    logs: list[Path] = typer.Argument(..., help="Logs of one or more runs; files whose times overlap form one run."),
    output: Path = typer.Option(..., "-o", "--output", help="Parquet table to write."),
    rate: float = typer.Option(10.0, "--rate", help="Grid rate in Hz."),
    time_base: TimeBase = typer.Option(None, "--time-base", help="Time base: record (log) time or header stamps (default log)."),
    time: TimeBase = old_name("--time"),
    topic: list[str] = typer.Option([], "--topic", help="Role override ROLE=NAME (battery, odom, joint_states, imu, cmd_vel); a battery that is no BatteryState by its fields, of any message type: battery_voltage=/status.measured_battery and current=/status.total_current."),
    current_topic: str = typer.Option(None, "--current-topic", help="Topic carrying battery current (A) when BatteryState lacks it."),
    current_raw: bool = typer.Option(False, "--current-raw", help="--current-topic carries ACS712 ADC counts (thesis eq. 2.1-2.3)."),
    soc: SocMethod = typer.Option(SocMethod.auto, "--soc", help="State of charge: percentage, coulomb counting, voltage map, or auto."),
    capacity: float = typer.Option(None, "--capacity", help="Battery capacity in Ah, for coulomb counting (default: the platform's pack)."),
    split: Split = typer.Option(Split.run, "--split", help="Validation split: whole segments (run), time blocks, or random rows."),
    val_frac: float = typer.Option(0.3, "--val-frac", help="Fraction of rows for validation."),
    seed: int = typer.Option(0, "--seed", min=0, help="Seed of the split."),
    max_gap: float = typer.Option(0.5, "--max-gap", help="Longest gap (s) bridged by interpolation; longer gaps split segments."),
    typestore: str = typer.Option(None, "--typestore", help="Message definitions for logs that lack them: noetic, humble or jazzy."),
    recover: bool = typer.Option(False, "--recover", help="Read the readable prefix of a truncated MCAP."),
    platform: str = typer.Option(None, "--platform", help="Robot description: a bundled platform name or a robot YAML file; default: the recipe's platform, else turtlebot3_burger."),
    recipe: str = typer.Option(None, "--recipe", help="Tabular logs (CSV, whitespace text, Parquet) through a recipe: a bundled one (borealtc_husky, regbot_dtu, m100_rodrigues, turtlebot3_acs712; powerfit_run: run folders of `powerfit nav`, what the robot measured) or a recipe YAML mapping columns to roles (with join: a run of several files, given as its folder); `powerfit inspect LOG` prints a guess to edit."),
    plot: Path = typer.Option(None, "--plot", help="Also draw the final input data (thesis fig. 3.8) to this PNG."),
    csv: bool = typer.Option(False, "--csv", help="Also write the table as CSV beside the Parquet file."),
    force: bool = typer.Option(False, "--force", help="Overwrite existing outputs."),
) -> None:
    """Resample teleop logs onto one grid, derive power, SoC, accelerations, wheel speeds and the onset terms; write one table."""
    from powerfit.core.outputs import all_or_nothing, check_outputs
    from powerfit.ingest.pipeline import IngestSettings, ingest
    from powerfit.ingest.roles import parse_topic_overrides

    outputs = [output, output.with_suffix(".csv") if csv else None, plot]
    check_outputs(outputs, force=force, inputs=[*logs, *files(platform, recipe)])
    settings = IngestSettings(rate_hz=rate, time=renamed(time_base, time, "--time-base", "--time", TimeBase.log), topics=parse_topic_overrides(topic),
                              current_topic=current_topic, current_raw=current_raw, soc=soc,
                              capacity_ah=capacity, split=split, val_frac=val_frac, seed=seed,
                              max_gap_s=max_gap, typestore=typestore, recover=recover,
                              platform=load_platform(platform) if platform else None, recipe=recipe)
    table = ingest(logs, settings)
    with all_or_nothing(outputs):
        written = table.write(output, force=force, csv=csv)
        if plot is not None:
            from powerfit.ingest.plot import plot_table

            plot_table(table, plot, force=force)
            written.append(plot)
    m, f = table.meta, table.frame
    typer.echo(f"wrote {', '.join(map(str, written))}")
    typer.echo(f"  rows {len(f)} ({m['split']['train_rows']} train / {m['split']['val_rows']} val, split {m['split']['method']}), "
               f"segments {len(m['segments'])}, {len(set(f['run']))} run(s), {m['rate_hz']} Hz, time base {m['time_base']}")
    typer.echo(f"  roles: {', '.join(f'{k}={v}' for k, v in m['topics'].items())}")
    typer.echo(f"  power: {m['current_source']}, sign {m['current_sign']}; mean {f[C.POWER].mean():.3f} W, "
               f"energy {f[C.POWER].sum() / m['rate_hz']:.1f} J")
    typer.echo(f"  soc: {m['soc']}; wheels: {m['joint_states_unit']}; a: {m['acceleration']}")
    for w in m["warnings"]:
        typer.echo(f"  warning: {w}")


@app.command("record")
@cli_errors
def record_cmd(
    output: Path = typer.Option(..., "-o", "--output", help="ROS 2 bag folder to write (MCAP storage), for `powerfit ingest`."),
    ros2: bool = typer.Option(False, "--ros2", help="Record over ROS 2 (DDS, this ROS_DOMAIN_ID); for ROS 1 use `rosbag record`."),
    topic: list[str] = typer.Option(None, "--topic", help="A topic to record (repeat it); default: /odom /joint_states /battery_state /imu /scan /cmd_vel."),
    duration: float = typer.Option(None, "--duration", help="Stop after this many seconds on the robot's clock (default: until Ctrl-C)."),
    wait: float = typer.Option(10.0, "--wait", help="Seconds to wait for a publisher of every topic."),
    force: bool = typer.Option(False, "--force", help="Replace an existing bag folder powerfit wrote."),
) -> None:
    """Record a robot's topics to a ROS 2 bag (MCAP) as `ros2 bag record` would, until Ctrl-C: a teleop session over ROS 2, ready for `powerfit ingest`."""
    from powerfit.cli._app import progress_bar
    from powerfit.cli._options import positive
    from powerfit.core.errors import ConfigError
    from powerfit.core.outputs import check_outputs
    from powerfit.core.signals import stop_on_signals
    from powerfit.ros.record import DEFAULT_TOPICS, record_ros2

    if not ros2:
        raise ConfigError("record: pass --ros2 (ROS 1 has `rosbag record`, whose bags `powerfit ingest` reads)")
    topics = list(dict.fromkeys(topic)) if topic else list(DEFAULT_TOPICS)
    bad = [t for t in topics if not t.startswith("/") or " " in t]
    if bad:
        raise ConfigError(f"--topic {bad[0]!r}: a ROS topic name starts with / (e.g. /odom)")
    if duration is not None:
        positive(duration, "--duration", "seconds")
    check_outputs([output], force=force)
    with stop_on_signals() as stop, progress_bar("recording", duration) as update:
        rec = record_ros2(output, topics, wait_s=positive(wait, "--wait", "seconds"), duration_s=duration, stop=stop,
                          force=force, progress=lambda s, _n: update(s),
                          started=lambda _types: typer.echo(f"recording {len(topics)} topics to {output}; Ctrl-C "
                                                            "ends it"))
    counts = ", ".join(f"{t} {n}" for t, n in rec.counts.items())
    typer.echo(f"wrote {output} (ROS 2 bag, MCAP): {rec.messages} messages over {rec.duration_s:.1f} s ({counts})")
    silent = [t for t, n in rec.counts.items() if n == 0]
    if silent:
        typer.echo(f"  note: nothing arrived on {', '.join(silent)}", err=True)
