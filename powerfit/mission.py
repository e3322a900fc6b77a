"""``navigate``: one drive to a goal, composed from the stages — the world's known map, the
reference path, the power function, the robot (simulated or over ROS), the NMPC and the loop —
and written as a run folder. The CLI's ``powerfit nav`` and a user's script call this.

This module composes stages, like :mod:`powerfit.experiment`; no stage imports it.
"""

from __future__ import annotations

import dataclasses
import json
import textwrap
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from powerfit.core.choices import RobotKind
from powerfit.core.errors import ConfigError, NavRefused, PlanningError
from powerfit.core.interfaces import Robot
from powerfit.core.maps import MAX_COORDINATE_M, is_map_file, load_map
from powerfit.core.numbers import measured
from powerfit.core.outputs import atomic_path, check_output
from powerfit.core.robot import RobotDescription, default_platform
from powerfit.core.signals import StopFlag
from powerfit.core.terrain import TerrainLayer
from powerfit.model.modelfile import BUNDLED_MODELS, BUNDLED_TERRAIN_MODELS, bundled_model
from powerfit.model.power import PowerFunction
from powerfit.nav.localize import Localization, ScanLocalizer
from powerfit.nav.nmpc import NMPC, Mode, NMPCSettings, Profile, Shooting, Solver
from powerfit.nav.params import NavOverrides, NavParams, dump_params, resolve_params
from powerfit.nav.planning import Planner, PlanResult, inflate, reference_inflation_m, reference_path
from powerfit.nav.powerterm import power_leverage
from powerfit.nav.predict import EnergyPrediction, predict_drive, predict_path
from powerfit.nav.run import Avoid, NavSettings, Replanner, RunResult, run_navigation
from powerfit.routes import Objective, check_model, check_terrain, lattice_reference, objective_of, path_speeds

__all__ = [
    "NavOutcome",
    "NavRefused",
    "NavRequest",
    "RobotKind",
    "load_run",
    "model_of",
    "navigate",
    "predict",
    "write_refusal",
    "write_run",
]


@dataclass(frozen=True)
class NavRequest:
    """One drive. ``model`` None with ``power_term`` True uses the bundled default model; a
    model is a model JSON or a serialized CasADi Function (``.casadi``).

    ``params`` is what the drive runs with (controller, navigation loop, localizer): a profile
    name (``"thesis"``, ``"fast"``), a parameter YAML file (:mod:`powerfit.nav.params`) or a
    :class:`~powerfit.nav.params.NavParams`; None: the thesis profile. ``profile``, ``mode``,
    ``solver``, ``shooting``, ``jit``, ``power_weight`` and ``time_limit_s``, when given,
    override it (as the command line's options override the file); :attr:`resolved` is what
    :func:`~powerfit.nav.params.resolve_params` makes of them, checked on construction."""

    world: str = "thesis_config1"
    start: tuple[float, float, float] | None = None      # default: the world's start
    goal: tuple[float, float] | None = None              # default: the world's first goal
    platform: RobotDescription = field(default_factory=default_platform)
    model: Path | str | None = None
    power_term: bool = True
    params: NavParams | Path | str | None = None
    profile: Profile | str | None = None
    mode: Mode | str | None = None
    solver: Solver | str | None = None
    shooting: Shooting | str | None = None
    jit: bool | None = None
    power_weight: float | None = None       # w_power (power mode) or w_energy (energy mode)
    time_limit_s: float | None = None
    avoid: Avoid = Avoid.potential
    localization: Localization = Localization.scan
    planner: Planner | None = None          # None: RRT* for the thesis profile, the grid search otherwise
    robot: RobotKind = RobotKind.sim
    topics: tuple[str, str, str, str] = ("/odom", "/scan", "/battery_state", "/cmd_vel")
    twist_stamped: bool = False         # ROS 2: commands as geometry_msgs/TwistStamped
    wait_s: float = 10.0
    seed: int = 0
    reserve: float | None = None            # refuse a goal the battery cannot reach keeping this SoC share
    objective: Objective = Objective.shortest   # the reference path: the planner's, or the lattice's of least energy or time
    allow_other_model: bool = False         # drive with a model fitted for another robot (the summary says so)
    terrain: Path | str | None = None       # the terrain map the robot believes (default: the world's own)

    def __post_init__(self) -> None:
        for name, enum in (("avoid", Avoid), ("robot", RobotKind), ("localization", Localization), ("planner", Planner)):
            value = getattr(self, name)
            if value is None:
                continue
            try:
                object.__setattr__(self, name, enum(value))
            except ValueError as err:
                raise ConfigError(f"{name} {value!r}: choose {', '.join(enum)}") from err
        if self.seed < 0:
            raise ConfigError(f"seed {self.seed}: must be >= 0")
        object.__setattr__(self, "objective", objective_of(self.objective))
        if self.objective is not Objective.shortest and not self.power_term and self.model is None:
            raise ConfigError(f"--objective {self.objective} plans with a power model: pass --model MODEL.json")
        if self.reserve is not None and not 0 <= self.reserve < 1:
            raise ConfigError(f"--reserve {self.reserve}: a share of the pack's charge to keep, in [0, 1)")
        if self.localization is Localization.tf and self.robot is RobotKind.sim:
            raise ConfigError("--localization tf reads a localizer's map -> odom from ROS /tf; the simulator has none "
                              "— use scan (powerfit's own) or odom")
        self.resolved                       # noqa: B018 (resolved, and so checked, now)

    @property
    def overrides(self) -> NavOverrides:
        return NavOverrides(profile=self.profile, mode=self.mode, solver=self.solver,  # type: ignore[arg-type]
                            shooting=self.shooting, jit=self.jit,  # type: ignore[arg-type]
                            power_weight=self.power_weight, time_limit_s=self.time_limit_s)

    @cached_property
    def resolved(self) -> NavParams:
        """What the drive runs with (:func:`~powerfit.nav.params.resolve_params`)."""
        return resolve_params(self.params, self.overrides, platform=self.platform)

    @property
    def settings(self) -> NavSettings:
        return self.resolved.navigation

    @property
    def controller(self) -> NMPCSettings:
        return self.resolved.controller

    @property
    def reference_planner(self) -> Planner:
        if self.planner is not None:
            return Planner(self.planner)
        return Planner.rrtstar if self.resolved.profile is Profile.thesis else Planner.grid


@dataclass(frozen=True)
class NavOutcome:
    result: RunResult
    summary: dict[str, Any]
    reference: PlanResult
    plot_args: dict[str, Any]
    params: NavParams | None = None
    platform: RobotDescription | None = None   # the robot as it was driven (platform.yaml in the run folder)
    learner: Any = None                         # the terrain it learnt (terrain_learnt.* in the run folder)


def _refused(req: NavRequest, m: Any, start: tuple[float, ...], goal: tuple[float, ...], status: str,
             message: str, **extra: Any) -> NavRefused:
    summary = {"success": False, "status": status, "error": message, "judged_by": "nothing driven",
               "collisions": 0, "time_s": 0.0, "energy_j": 0.0, "world": req.world, "platform": req.platform.name,
               "start": list(start), "goal": list(goal), "robot": req.robot.value,
               "profile": req.resolved.profile.value, "localization": req.localization.value,
               "objective": req.objective.value, "plan_inflation_m": reference_inflation_m(req.platform), **extra}
    plot_args = {"known": m, "inflated": inflate(m, reference_inflation_m(req.platform)), "start": start,
                 "goal": goal}
    return NavRefused(message, summary, plot_args, req.resolved)


def _robot(req: NavRequest, world: Any, start: tuple[float, float, float]) -> Robot:
    tf = req.localization is Localization.tf
    if req.robot is RobotKind.sim:
        from powerfit.sim import SimRobot, Simulator

        return SimRobot(Simulator(req.platform, world, start=start, seed=req.seed), seed=req.seed)
    from powerfit.ros.robot import RosTopics

    topics = RosTopics(*req.topics, cmd_vel_stamped=req.twist_stamped)
    if req.robot is RobotKind.ros1:
        from powerfit.ros.robot import Ros1Robot

        if req.twist_stamped:
            raise ConfigError("--twist-stamped is for ROS 2 (Nav2's enable_stamped_cmd_vel); a ROS 1 robot takes Twist")
        return Ros1Robot(req.platform, topics, wait_s=req.wait_s, origin=start, map_from_tf=tf)
    from powerfit.ros.ros2 import Ros2Robot

    return Ros2Robot(req.platform, topics, wait_s=req.wait_s, origin=start, map_from_tf=tf)


def model_of(req: NavRequest, *, terrain: bool = False) -> Path | None:
    """The power model file of a drive: the one given, else the platform's bundled model (on a
    ``terrain`` world the one that prices the ground, where one is bundled), else None."""
    if req.model is not None:
        return Path(req.model)
    if terrain and req.platform.name in BUNDLED_TERRAIN_MODELS:
        return bundled_model(req.platform.name, terrain=True)
    return bundled_model(req.platform.name) if req.platform.name in BUNDLED_MODELS else None


#: how far ``--start`` may lie from where a localizer's map -> odom puts a real robot (m)
START_AGREEMENT_M = 0.5


def navigate(req: NavRequest, *, stop: StopFlag | None = None, robot: Robot | None = None) -> NavOutcome:
    """Plan the reference path on the world's known map and drive the robot along it. With
    ``--localization tf`` on a real robot, the path starts where the localizer's map -> odom puts
    it (AMCL, slam_toolbox), not at ``--start``, whose position must then agree with it (its
    heading is not compared). Whatever fails once a robot is connected, it is sent a stop.
    ``robot``: one already connected (serving goals one after another), else connected here
    once the path is planned."""
    from powerfit.sim import resolve_world

    w = resolve_world(req.world)
    goal = req.goal if req.goal is not None else (tuple(w.goals[0]) if w.goals else None)
    if goal is None:
        raise ConfigError(f"{req.world}: the world names no goal; pass --goal X,Y")
    model = model_of(req, terrain=w.terrain is not None)
    if req.power_term:
        if model is None:
            raise ConfigError(f"no bundled power model of {req.platform.name!r} (bundled: {', '.join(BUNDLED_MODELS)}); "
                              "pass --model MODEL.json (from `powerfit fit` on its logs) or --no-power")
        if not model.exists():
            raise ConfigError(f"{model}: no power model; pass --model MODEL.json (from `powerfit fit`) or --no-power")
    try:
        if req.robot is RobotKind.sim or req.localization is not Localization.tf:
            start = req.start if req.start is not None else (float(w.start[0]), float(w.start[1]), float(w.start[2]))
        else:
            robot = robot or _robot(req, w, (0.0, 0.0, 0.0))   # the map pose comes from /tf, not from this origin
            ob = robot.observe()
            start = (float(ob.x), float(ob.y), float(ob.theta))
            given = req.start
            if given is not None and (off := np.hypot(given[0] - start[0], given[1] - start[1])) > START_AGREEMENT_M:
                raise ConfigError(f"--start ({given[0]:g}, {given[1]:g}) is {off:.2f} m from where /tf's "
                                  f"map -> odom puts the robot ({start[0]:.2f}, {start[1]:.2f}); leave --start out "
                                  "to start from /tf, or set the localizer's initial pose")
        if np.hypot(goal[0] - start[0], goal[1] - start[1]) <= req.settings.goal_tolerance_m:
            raise ConfigError(f"goal ({goal[0]}, {goal[1]}) is within the goal tolerance of the start "
                              f"({req.settings.goal_tolerance_m} m): nothing to drive; pass another --goal")
        return _drive(req, w, start, (float(goal[0]), float(goal[1])), model, robot, stop)
    except BaseException:
        if robot is not None:
            robot.stop()
        raise


def _drive(req: NavRequest, w: Any, start: tuple[float, float, float], goal: tuple[float, float], model: Path | None,
           robot: Robot | None, stop: StopFlag | None) -> NavOutcome:
    from powerfit.export import load_power
    from powerfit.sim import VectorWorld, known_map, render_map

    pf = load_power(model) if model is not None and model.exists() else None     # read once, for every use
    note = check_model(pf, req.platform, allow_other=req.allow_other_model) if pf is not None else None
    power = pf if req.power_term else None
    m = load_map(req.world) if is_map_file(req.world) else known_map(w)   # a map keeps its unknown cells
    believed = None
    if req.terrain is not None:         # the robot's own terrain map over the world's obstacles (in the simulator: not its truth)
        from powerfit.learn.drive import for_planning, load_terrain_map, stand_in_for

        believed = load_terrain_map(Path(req.terrain))
        unknown_as = stand_in_for(believed.learnt.get("unknown_energy_per_m"), pf, req.platform) if pf else None
        m = dataclasses.replace(m, terrain=for_planning(believed.layer, unknown_as))
    ground_note = check_terrain(m.terrain, req.platform, pf)
    if ground_note:
        note = f"{note}; {ground_note}" if note else ground_note
    settings = req.controller
    ctrl = NMPC(settings, power=power, platform=req.platform, terrain=m.terrain)
    try:
        if req.objective is not Objective.shortest:
            if pf is None:
                raise ConfigError(f"--objective {req.objective} plans with a power model, and the {req.platform.name} "
                                  "has no bundled one: pass --model MODEL.json")
            ref = lattice_reference(m, start, (float(goal[0]), float(goal[1])), pf.controller, req.platform,
                                    v_max_mps=ctrl.s.v_max_mps, omega_max_radps=ctrl.s.omega_max_radps,
                                    accel_mps2=ctrl.s.accel_max_mps2, objective=req.objective)
        else:
            ref = reference_path(m, (start[0], start[1]), (float(goal[0]), float(goal[1])), req.platform,
                                 seed=req.seed, planner=req.reference_planner)
    except PlanningError as err:        # nothing has moved: keep the refusal as a run folder that says why
        raise _refused(req, m, start, goal, "no_path", str(err)) from err
    leverage = power_leverage(power.controller, req.platform, v_max_mps=ctrl.s.v_max_mps,
                              omega_max_radps=ctrl.s.omega_max_radps,
                              terrain=m.terrain.names_at(np.asarray(start[:2]))[0] if m.terrain else None) \
        if power is not None else None
    robot = robot if robot is not None else _robot(req, w, start)
    try:                            # until the drive's own loop (which stops it in the end), stop on any failure
        # the drive's energy is predicted by the exact model (the NMPC's copy smooths each |x|), as
        # `powerfit predict RUN` prices it afterwards
        judge = None if pf is None else (pf.function, pf.band)
        soc0 = float(robot.observe().soc)
        planned = None
        if judge is not None:
            planned = predict_path(judge[0], req.platform, ref.path, v_max_mps=ctrl.s.v_max_mps,
                                   omega_max_radps=ctrl.s.omega_max_radps, accel_mps2=ctrl.s.accel_max_mps2,
                                   soc0=soc0 if np.isfinite(soc0) else 1.0, band=judge[1], terrain=m.terrain)
            keep = req.reserve if req.reserve is not None else 0.0
            b = req.platform.battery
            available = (soc0 - keep) * b.capacity_ah * b.nominal_v * 3600.0
            if planned.high_j > available and req.reserve is not None:
                raise _refused(req, m, start, goal, "beyond_reserve",
                               f"goal ({goal[0]}, {goal[1]}): the model predicts {planned.energy_j:.0f} J "
                               f"(up to {planned.high_j:.0f} J), but the pack at SoC {soc0:.2f} holds {available:.0f} J "
                               f"above the --reserve {req.reserve:g}; charge, or choose a nearer goal",
                               reference_path_m=ref.length_m, planner=ref.planner, planned_energy=planned.as_dict())
        replanner = Replanner(m, req.platform, seed=req.seed, planner=req.reference_planner)   # replan, or recover a stall
        learner = _learner(req, m, believed, pf, goal, ctrl.s)
        localizer = ScanLocalizer(m, start, settings=req.resolved.localization) \
            if req.localization is Localization.scan else None
    except BaseException:
        robot.stop()
        raise
    more: list[Any] = [learner] if learner is not None else []
    if req.robot is not RobotKind.sim:  # a live robot's clock and energy count from the drive, not from planning
        robot.restart()  # type: ignore[attr-defined]
    if req.robot is RobotKind.ros2:     # the plan, horizon, energy and SoC on topics, as Nav2 shows its drive
        more.append(robot.telemetry.begin(planned.end_soc if planned is not None else None))  # type: ignore[attr-defined]
    res = run_navigation(robot, ref.path, (float(goal[0]), float(goal[1])), ctrl, settings=req.settings,
                         avoid=req.avoid, replanner=replanner, stop=stop, localizer=localizer, more_behaviours=more)
    if m.terrain is not None and len(res.log):    # the ground the robot believed it was on, a row each
        res.log["terrain"] = m.terrain.names_at(res.log[["x", "y"]].to_numpy(float))
        if learner is not None:
            res.log["terrain_learnt"] = learner.belief.layer().names_at(res.log[["x", "y"]].to_numpy(float))
            res.log["terrain_replan"] = learner.mark(res.log["t_s"].to_numpy(float))
    summary = {**res.summary, "world": req.world, "platform": req.platform.name, "start": list(start),
               "goal": list(goal), "robot": req.robot.value, "profile": req.resolved.profile.value,
               "mode": settings.mode if power is not None else "no_power", "avoid": req.avoid.value,
               "solver": settings.solver, "shooting": settings.transcription, "jit": settings.jit,
               "w_power": settings.w_power, "w_energy": settings.w_energy,
               "params": req.resolved.source, "monitor_margin_m": req.settings.monitor_margin_m,
               "control_period_s": req.settings.control_period_s,
               # the model of the run: the controller's (with power_term) and the prediction's
               "power_term": power is not None, "model": str(model) if pf is not None else None,
               "model_sha256": pf.sha256 if pf is not None else None,
               "model_platform": pf.platform if pf is not None else None, "platform_sha256": req.platform.digest(),
               **({"model_note": note} if note else {}),
               "reference_path_m": ref.length_m, "plan_s": ref.solve_s, "planner": ref.planner,
               "objective": req.objective.value,
               "plan_inflation_m": reference_inflation_m(req.platform), "power_leverage": leverage,
               "terrain_map": str(req.terrain) if req.terrain is not None else None}
    if learner is not None:
        summary["terrain_learning"] = learner.summary()
    if judge is not None:
        drove = predict_drive(judge[0], req.platform, res.log, period_s=req.settings.control_period_s, band=judge[1],
                              terrain=m.terrain)
        summary.update(drove.as_dict())
        summary["planned_energy"] = planned.as_dict() if planned is not None else None
        measured = float(summary.get("energy_j") or 0.0)        # type: ignore[arg-type]
        if measured > 0:
            summary["prediction_error_pct"] = (drove.energy_j - measured) / measured * 100.0
    truth = robot.run_truth()
    plot_args = {"known": m, "inflated": inflate(m, reference_inflation_m(req.platform)), "goal": goal,
                 "true_xy": truth.xy if truth is not None else None,
                 "hidden": render_map(w).occupied & ~m.occupied if isinstance(w, VectorWorld) else None}
    return NavOutcome(res, summary, ref, plot_args, req.resolved, req.platform, learner)


def _learner(req: NavRequest, m: Any, believed: Any, pf: PowerFunction | None, goal: tuple[float, float],
             ctrl: NMPCSettings) -> Any:
    """The drive's terrain learner (:mod:`powerfit.learn`), None where there is nothing to learn
    or ``learn_terrain`` is off."""
    s = req.settings
    if not s.learn_terrain or m.terrain is None:
        return None
    from powerfit.learn.drive import learner_for

    # only a route chosen by its energy changes with the ground: other objectives learn, and keep their route
    share = s.terrain_replan_share if req.objective is Objective.energy else None
    return learner_for(m, believed, pf, req.platform, (float(goal[0]), float(goal[1])), trust=s.terrain_trust,
                       replan_share=share, v_max_mps=ctrl.v_max_mps,
                       omega_max_radps=ctrl.omega_max_radps, accel_mps2=ctrl.accel_max_mps2)


#: the statuses of a run folder that holds only a refusal (nothing was driven)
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
    from powerfit.nav.predict import predict_drive, predict_path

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
