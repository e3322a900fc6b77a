"""Run folders: what ``powerfit nav`` writes of a drive (or of a refusal to drive), read back and
checked, and a run priced again by a power model (``powerfit predict RUN``).

A run folder holds the log (``log.parquet``), the summary (``summary.json``), the parameters and
the robot it drove with (``params.yaml``, ``platform.yaml``) and its figures; a refusal's folder
holds its reason alone, and never blocks the corrected command.
"""

from __future__ import annotations

import dataclasses
import json
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from powerfit.core.errors import ConfigError, NavRefused
from powerfit.core.maps import MAX_COORDINATE_M, is_map_file, load_map
from powerfit.core.numbers import measured
from powerfit.core.outputs import atomic_path, check_output
from powerfit.core.robot import RobotDescription, default_platform
from powerfit.core.terrain import TerrainLayer
from powerfit.mission import NavOutcome
from powerfit.model.modelfile import BUNDLED_MODELS, BUNDLED_TERRAIN_MODELS, bundled_model
from powerfit.model.power import PowerFunction
from powerfit.nav.params import dump_params
from powerfit.nav.predict import EnergyPrediction, predict_drive, predict_path
from powerfit.routes import check_model, check_terrain, path_speeds

__all__ = ["REFUSALS", "is_refusal", "load_run", "predict", "write_refusal", "write_run"]


REFUSALS = ("no_path", "beyond_reserve")


def is_refusal(folder: Path) -> bool:
    """Whether ``folder`` is a run folder powerfit wrote for a refused goal: a retry of the
    corrected command may replace it without ``--force`` (it holds nothing that was driven)."""
    from powerfit.core.outputs import MARKER

    summary = folder / "summary.json"
    if not (folder.is_dir() and (folder / MARKER).is_file() and summary.is_file()):
        return False
    try:
        s = json.loads(summary.read_text())
    except (OSError, ValueError):
        return False
    return isinstance(s, dict) and s.get("status") in REFUSALS and s.get("judged_by") == "nothing driven"


def write_refusal(err: NavRefused, output: Path, *, force: bool = False) -> None:
    """The run folder of a goal refused before the robot moved: summary.json (status ``no_path``
    or ``beyond_reserve``, the reason in ``error``), an empty log.parquet with the run log's
    columns, params.yaml, and path.png with the map, start and goal."""
    from powerfit.nav.plot import plot_plan
    from powerfit.nav.run import empty_log

    check_output(output, force=force)
    s, a = err.summary, err.plot_args
    with atomic_path(output, force=force) as tmp:
        tmp.mkdir()
        empty_log().to_parquet(tmp / "log.parquet", index=False)
        (tmp / "summary.json").write_text(json.dumps(measured(s), indent=2) + "\n")
        if err.params is not None:
            (tmp / "params.yaml").write_text(dump_params(err.params), encoding="utf-8")
        plot_plan(a["known"], a["inflated"], np.empty((0, 2)), a["start"][:2], a["goal"][:2], tmp / "path.png",
                  title=f"{Path(str(s['world'])).stem}: {s['status']} (nothing driven)\n"
                        + textwrap.fill(str(s["error"]), 100))


def write_run(out: NavOutcome, output: Path, *, force: bool = False) -> None:
    """The run folder: log.parquet, reference_path.csv, summary.json, params.yaml (what it ran
    with, to drive it again with ``--params``), path.png, timeseries.png."""
    from powerfit.nav.plot import plot_run

    check_output(output, force=force)
    s, a = out.summary, out.plot_args
    with atomic_path(output, force=force) as tmp:
        tmp.mkdir()
        out.result.log.to_parquet(tmp / "log.parquet", index=False)
        np.savetxt(tmp / "reference_path.csv", out.reference.path, delimiter=",", header="x,y", comments="",
                   fmt="%.6f")
        (tmp / "summary.json").write_text(json.dumps(measured(s), indent=2) + "\n")
        if out.params is not None:
            (tmp / "params.yaml").write_text(dump_params(out.params), encoding="utf-8")
        if out.platform is not None:        # the robot as driven: `predict RUN` prices it as this one
            (tmp / "platform.yaml").write_text(out.platform.dump(), encoding="utf-8")
        if out.learner is not None:         # the terrain it learnt, for the next drive and `map terrain`
            from powerfit.learn.drive import write_learnt

            write_learnt(out.learner, tmp, {k: s.get(k) for k in ("platform", "platform_sha256", "world", "model_sha256",
                                                                  "terrain_map")})
        plot_run(a["known"], a["inflated"], out.reference.path, out.result.log, a["goal"], tmp,
                 true_xy=a["true_xy"], hidden=a["hidden"], replanned=out.result.replanned,
                 title=f"{Path(str(s['world'])).stem}: {s['status']} in {s['time_s']:.1f} s, {s.get('energy_j', 0):.0f} J",
                 subtitle=f"{s['platform']}, {s['profile']} profile, mode {s['mode']}, avoid {s['avoid']}, "
                          f"localization {s['localization']}, {s['robot']} robot",
                 planner=str(s.get("planner", "")),
                 estimate={"scan": "pose on the map", "tf": "pose on the map (tf)"}.get(str(s["localization"]), "odometry"))


def load_run(folder: Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """A run folder's log and summary, as far as ``predict`` reads them: a folder is data, and a
    damaged one is refused in one line."""
    import pyarrow as pa

    from powerfit.core import columns as C
    from powerfit.core.numbers import brief, finite_number

    log_path, summary_path = folder / "log.parquet", folder / "summary.json"
    if not log_path.is_file():
        raise ConfigError(f"{folder}: not a run folder (no log.parquet); pass a folder from `powerfit nav -o`")
    try:
        log = pd.read_parquet(log_path)
    except (pa.ArrowException, OSError, ValueError) as err:
        raise ConfigError(f"{log_path}: not a readable Parquet log ({type(err).__name__}); re-run `powerfit nav -o`") from err
    missing = [c for c in (C.V, C.OMEGA) if c not in log]
    if missing or not all(pd.api.types.is_numeric_dtype(log[c]) for c in (C.V, C.OMEGA)):
        raise ConfigError(f"{log_path}: a run log needs numeric {C.V} and {C.OMEGA} columns"
                          + (f" (lacks {', '.join(missing)})" if missing else ""))
    if log.empty:
        raise ConfigError(f"{log_path}: the run log holds no rows; nothing to predict")
    _check_run_log(log, log_path)
    summary: Any = {}
    if summary_path.is_file():
        try:
            summary = json.loads(summary_path.read_text())
        except (ValueError, RecursionError) as err:   # (JSON, UTF-8, a number of over 4300 digits)
            raise ConfigError(f"{summary_path}: not valid JSON ({type(err).__name__}); re-run `powerfit nav -o` "
                              "or remove it") from err
        if not isinstance(summary, dict):
            raise ConfigError(f"{summary_path}: a run summary is a JSON object")
        for key, top in (("control_period_s", 60.0), ("energy_j", 1e12)):
            value = summary.get(key)
            if value is not None and not (finite_number(value) and 0 < value <= top):
                raise ConfigError(f"{summary_path}: {key} {brief(value)} must be a positive number up to {top:g}")
        for key in ("world", "platform", "model", "platform_sha256", "model_sha256", "status"):
            value = summary.get(key)
            if value is not None and not (isinstance(value, str) and len(value) <= 4096):
                raise ConfigError(f"{summary_path}: {key} {brief(value)} must be text (a name or a path)")
    return log, summary


def predict(source: Path, *, model: Path | None = None, platform: RobotDescription | None = None, soc: float = 1.0,
            v_max_mps: float | None = None, omega_max_radps: float | None = None,
            allow_other_model: bool = False, world: str | None = None) -> tuple[EnergyPrediction, float | None]:
    """What ``powerfit predict`` tells: the energy a power model predicts for a finished run (a
    run folder) or a reference path (a path CSV: driven from ``soc`` at up to the given speeds,
    within the platform's: default :func:`path_speeds`), and the energy the run measured (None for a path).

    A run is priced as the robot it drove (its ``platform.yaml``, else the platform its summary
    names) with the model it drove with (its summary's, when that file is still the one it used),
    unless ``platform`` or ``model`` say otherwise; a path, as ``platform`` (default: the
    TurtleBot3) with its bundled model. A model fitted for another robot is refused
    (:func:`check_model`). On a terrain world (a run's own, else ``world``) each row is priced on
    the ground under it."""

    if source.is_dir():
        log, summary = load_run(source)
        robot = platform if platform is not None else _run_platform(source, summary)
        pf = _run_model(model, summary, robot)
        check_model(pf, robot, allow_other=allow_other_model)
        layer = _run_terrain(source, summary) if world is None else _world_terrain(world)
        note = check_terrain(layer, robot, pf)
        p = predict_drive(pf.function, robot, log, period_s=summary.get("control_period_s", 0.2), band=pf.band,
                          terrain=layer)
        return (dataclasses.replace(p, how=f"{p.how}; note: {note}") if note else p), summary.get("energy_j")
    from powerfit.export import load_power

    robot = platform if platform is not None else default_platform()
    layer = _world_terrain(world)
    own = bundled_model(robot.name, terrain=layer is not None and robot.name in BUNDLED_TERRAIN_MODELS)
    pf = load_power(model or own)      # the platform's own model unless one is given (on terrain: the ground's)
    check_model(pf, robot, allow_other=allow_other_model)
    if not 0 < soc <= 1:
        raise ConfigError(f"--soc {soc}: a state of charge in (0, 1]")
    try:
        path = np.loadtxt(source, delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError) as err:
        raise ConfigError(f"{source}: not a path CSV with a header and x,y columns ({err})") from err
    if path.ndim != 2 or path.shape[1] < 2 or len(path) < 2:
        raise ConfigError(f"{source}: a path needs at least two x,y rows")
    bad = ~(np.isfinite(path[:, :2]).all(axis=1) & (np.abs(path[:, :2]) <= MAX_COORDINATE_M).all(axis=1))
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise ConfigError(f"{source}: row {row + 1} of the path is ({path[row, 0]:.6g}, {path[row, 1]:.6g}); every "
                          f"point must be finite and within ±{MAX_COORDINATE_M:g} m — fix or drop that row")
    v, w = path_speeds(robot, v_max_mps, omega_max_radps)
    note = check_terrain(layer, robot, pf)
    p = predict_path(pf.function, robot, path[:, :2], v_max_mps=v, omega_max_radps=w, soc0=soc, band=pf.band,
                     terrain=layer)
    return (dataclasses.replace(p, how=f"{p.how}; note: {note}") if note else p), None


def _run_terrain(folder: Path, summary: dict[str, Any]) -> TerrainLayer | None:
    """The terrain a run drove on: its world's layer, None on one kind of floor. A run that crossed
    terrain (its summary says which) but whose world is gone is refused, saying how to name it; a
    run without terrain needs no world to be priced."""
    try:
        return _world_terrain(summary.get("world"))
    except ConfigError as err:
        if not summary.get("terrain"):
            return None
        raise ConfigError(f"{folder}: the run drove on terrain ({', '.join(summary['terrain'])}), and its world "
                          f"{summary.get('world')!r} cannot be read ({err}); pass --world with it") from err


#: the fastest a run's logged speed or turn rate is (m/s, rad/s): beyond any wheeled robot's
MAX_LOGGED_SPEED = 100.0


def _check_run_log(log: pd.DataFrame, log_path: Path) -> None:
    """What a run log ``nav`` writes always holds: times that run forward, speeds a robot has, a
    state of charge between 0 and 1 — so that a tampered log is refused, not priced (a reversed
    clock would give negative joules, a SoC of 5 an end SoC of 5)."""
    from powerfit.core import columns as C

    for col in (C.V, C.OMEGA):
        values = log[col].to_numpy(float)
        if not (np.isfinite(values).all() and np.abs(values).max() <= MAX_LOGGED_SPEED):
            row = int(np.argmax(~np.isfinite(values) | (np.abs(np.nan_to_num(values, nan=np.inf)) > MAX_LOGGED_SPEED)))
            raise ConfigError(f"{log_path}: row {row} has {col} = {values[row]:.6g}; a run log's speeds are finite "
                              f"and within ±{MAX_LOGGED_SPEED:g}; re-run `powerfit nav -o`")
    for col in ("odom_v_mps", "odom_omega_radps"):        # the measured motion predict prices (NaN: the command)
        if col in log and (np.abs(np.nan_to_num(log[col].to_numpy(float))) > MAX_LOGGED_SPEED).any():
            raise ConfigError(f"{log_path}: its {col} reaches {np.nanmax(np.abs(log[col].to_numpy(float))):.3g}; a run "
                              f"log's speeds are within ±{MAX_LOGGED_SPEED:g}; re-run `powerfit nav -o`")
    if "t_s" in log:
        t = log["t_s"].to_numpy(float)
        if not (np.isfinite(t).all() and (np.diff(t) >= 0).all()):
            raise ConfigError(f"{log_path}: its t_s does not run forward in finite steps; re-run `powerfit nav -o`")
    if C.SOC in log:
        soc = log[C.SOC].to_numpy(float)
        if np.isfinite(soc).any() and not (0.0 <= np.nanmin(soc) and np.nanmax(soc) <= 1.0):
            raise ConfigError(f"{log_path}: its {C.SOC} runs {np.nanmin(soc):.3g} .. {np.nanmax(soc):.3g}; a state "
                              "of charge lies between 0 and 1")


def _world_terrain(world: str | None) -> TerrainLayer | None:
    """The terrain layer of a world (bundled name, world YAML or map_server map), None without one
    (or without a world); a world that is gone is refused, naming it."""
    if not world:
        return None
    if is_map_file(world):
        return load_map(world).terrain
    from powerfit.sim import resolve_world

    return resolve_world(str(world)).terrain


def _run_platform(folder: Path, summary: dict[str, Any]) -> RobotDescription:
    """The robot a run drove: its run folder's description, else the bundled one its summary names."""
    from powerfit.core.robot import bundled_platforms, load_platform

    if (folder / "platform.yaml").is_file():
        return load_platform(folder / "platform.yaml")
    name = summary.get("platform")
    if name is None:
        return default_platform()
    if name not in bundled_platforms():
        raise ConfigError(f"{folder}: the run drove the {name!r}, whose description is not in the folder nor bundled; "
                          "pass --platform ITS.yaml")
    return load_platform(name)


def _run_model(model: Path | None, summary: dict[str, Any], robot: RobotDescription) -> PowerFunction:
    """The model to price a run with: the one given, else the run's own, else (a run that drove
    with none) the robot's bundled one. A run's own model that is gone or changed since is
    refused, never swapped for another without a word."""
    from powerfit.core.outputs import sha256_of
    from powerfit.export import load_power

    if model is not None:
        return load_power(model)
    own = summary.get("model")
    if isinstance(own, str):
        if not Path(own).is_file() or summary.get("model_sha256") not in (None, sha256_of(Path(own))):
            raise ConfigError(f"the run's model {own} is gone or changed since the run; pass --model MODEL.json to "
                              "price it with another")
        return load_power(Path(own))
    if robot.name not in BUNDLED_MODELS:
        raise ConfigError(f"the run drove without a model and the {robot.name} has no bundled one; "
                          "pass --model MODEL.json")
    return load_power(bundled_model(robot.name))
