"""``navigate``: one drive to a goal, composed from the stages — the world's known map, the
reference path, the power function, the robot (simulated or over ROS), the NMPC and the loop.
The CLI's ``powerfit nav`` and a user's script call this; :mod:`powerfit.runfolder` writes the
outcome as a run folder and reads it back.

This module composes stages, like :mod:`powerfit.experiment`; no stage imports it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from powerfit.core.choices import RobotKind
from powerfit.core.errors import ConfigError, NavRefused, PlanningError
from powerfit.core.interfaces import Robot
from powerfit.core.maps import is_map_file, load_map
from powerfit.core.robot import RobotDescription, default_platform
from powerfit.core.signals import StopFlag
from powerfit.model.modelfile import BUNDLED_MODELS, BUNDLED_TERRAIN_MODELS, bundled_model
from powerfit.model.power import PowerFunction
from powerfit.nav.localize import Localization, ScanLocalizer
from powerfit.nav.nmpc import NMPC, Mode, NMPCSettings, Profile, Shooting, Solver
from powerfit.nav.params import NavOverrides, NavParams, resolve_params
from powerfit.nav.planning import Planner, PlanResult, inflate, reference_inflation_m, reference_path
from powerfit.nav.powerterm import power_leverage
from powerfit.nav.predict import predict_drive, predict_path
from powerfit.nav.run import Avoid, NavSettings, Progress, Replanner, RunResult, run_navigation
from powerfit.routes import Objective, check_model, check_terrain, lattice_reference, objective_of

__all__ = [
    "NavOutcome",
    "NavRefused",
    "NavRequest",
    "RobotKind",
    "model_of",
    "navigate",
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
    #: a battery that is no BatteryState: TOPIC.FIELD of its pack voltage and its discharge current
    battery_fields: tuple[str, str] | None = None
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

    topics = RosTopics(*req.topics, cmd_vel_stamped=req.twist_stamped, battery_fields=req.battery_fields)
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


def navigate(req: NavRequest, *, stop: StopFlag | None = None, robot: Robot | None = None,
             progress: Progress | None = None) -> NavOutcome:
    """Plan the reference path on the world's known map and drive the robot along it. With
    ``--localization tf`` on a real robot, the path starts where the localizer's map -> odom puts
    it (AMCL, slam_toolbox), not at ``--start``, whose position must then agree with it (its
    heading is not compared). Whatever fails once a robot is connected, it is sent a stop.
    ``robot``: one already connected (serving goals one after another), else connected here
    once the path is planned. ``progress``: called each period with the robot's clock, its distance
    to the goal and the energy its battery sensor measured so far."""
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
        return _drive(req, w, start, (float(goal[0]), float(goal[1])), model, robot, stop, progress)
    except BaseException:
        if robot is not None:
            robot.stop()
        raise


def _drive(req: NavRequest, w: Any, start: tuple[float, float, float], goal: tuple[float, float], model: Path | None,
           robot: Robot | None, stop: StopFlag | None, progress: Progress | None = None) -> NavOutcome:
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
                                 seed=req.seed, planner=req.reference_planner, heading=float(start[2]))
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
                         avoid=req.avoid, replanner=replanner, stop=stop, localizer=localizer, more_behaviours=more,
                         progress=progress)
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
