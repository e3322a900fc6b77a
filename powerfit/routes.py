"""Reference routes: the path a drive follows and ``powerfit plan`` writes — the shortest (the
planner's), the least energy or the quickest (the state lattice's, under a power model, on the
terrain each move crosses) — with the checks a route makes of its map, robot and model first.

Like :mod:`powerfit.mission` this module composes stages; no stage imports it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from powerfit.core.choices import Objective
from powerfit.core.errors import ConfigError
from powerfit.core.maps import OccupancyMap, is_map_file, load_map
from powerfit.core.outputs import atomic_path
from powerfit.core.robot import RobotDescription, default_platform
from powerfit.core.terrain import TerrainLayer
from powerfit.model.modelfile import BUNDLED_TERRAIN_MODELS, bundled_model
from powerfit.model.power import PowerCallable, PowerFunction
from powerfit.nav.params import resolve_params
from powerfit.nav.planning import Planner, PlanResult, inflate, reference_inflation_m, reference_path
from powerfit.nav.powerterm import TerrainAware, evaluate_power, model_terrains
from powerfit.nav.predict import EnergyPrediction, predict_path

__all__ = ["Objective", "PlanRequest", "check_model", "check_terrain", "lattice_reference", "path_speeds", "plan",
           "write_plan"]


def objective_of(value: str | Objective) -> Objective:
    try:
        return Objective(value)
    except ValueError as err:
        raise ConfigError(f"--objective {value!r}: choose {', '.join(Objective)}") from err


def check_model(pf: PowerFunction, platform: RobotDescription, *, allow_other: bool = False,
                insist: str | None = "--allow-other-model", fix: str = "--model") -> str | None:
    """Refuse a model fitted for another robot, naming both (``allow_other``: use it, and say
    so; ``insist``: the option that allows it, None where nothing does); the note to record, if
    any (another robot's model allowed, or the robot's description changed since the fit)."""
    other = pf.fitted_for_other(platform)
    if other is not None and not allow_other:
        anyway = f", or {insist} to use it anyway" if insist else ""
        raise ConfigError(f"{other}; pass {fix} with a model of the {platform.name} (from `powerfit fit` on its "
                          f"logs){anyway}")
    terrains = model_terrains(pf.function)
    idle = float(evaluate_power(pf.function, platform.geometry, 0.0, 0.0, soc=0.9,
                                voltage_v=float(platform.battery.ocv(0.9)),
                                terrain=terrains[0] if terrains else None)[0])
    if not (np.isfinite(idle) and idle > 0):          # its electronics draw power at rest: every robot's do
        raise ConfigError(f"{pf.source} predicts {idle:.4g} W for the {platform.name} standing still; no robot "
                          f"draws that at rest (an edited expression?): pass {fix} with a model from `powerfit fit`")
    return other or pf.description_changed(platform)


def check_terrain(layer: TerrainLayer | None, platform: RobotDescription, pf: PowerFunction | None) -> str | None:
    """Refuse a map's terrain ``layer`` that the robot or the model cannot price (one line naming
    the file and the class); the note to print once where the model prices every ground alike."""
    if layer is None:
        if pf is not None and model_terrains(pf.function):
            raise ConfigError(f"{pf.source} takes the terrain ({', '.join(model_terrains(pf.function))}), and the "
                              "map has no terrain layer: add one to the world (terrain: {default: NAME}), or pass "
                              "--model with a model fitted on one kind of floor")
        return None
    layer.check(platform)
    if pf is None:
        return None
    known = tuple(getattr(pf, "terrains", ())) or model_terrains(pf.function)
    if not known:
        return (f"{pf.source} has no terrain inputs: it prices every ground of {layer.source} "
                f"({', '.join(layer.present)}) alike; fit one on logs with terrain columns to price them")
    for name in layer.present:
        if name not in known:
            raise ConfigError(f"{layer.source}: terrain {name!r} is not among the terrains {pf.source} was fitted "
                              f"across ({', '.join(known)}): the model never saw it; refit with logs on {name}, or "
                              "drive where the model knows the ground")
    return None


def lattice_reference(m: OccupancyMap, start: tuple[float, float, float], goal: tuple[float, float],
                      power: PowerCallable, robot: RobotDescription, *, v_max_mps: float, omega_max_radps: float,
                      accel_mps2: float, objective: Objective = Objective.energy) -> PlanResult:
    """The lattice's route of least energy (or least time) as the controller takes it: which way
    round each obstacle and over which ground, where to turn, pulled taut into straight legs
    (on one kind of ground) and resampled, with its figures."""
    from powerfit.nav.energy_plan import energy_aware_path
    from powerfit.nav.planning import path_length, pull_taut, resample_path

    if robot.geometry.min_turn_radius_m > 0:
        raise ConfigError(f"--objective {objective.value}: the lattice's routes turn in place, which the {robot.name} "
                          f"(a car, turning radius {robot.geometry.min_turn_radius_m:.3g} m) cannot; plan it with "
                          "--objective shortest (arcs in OMPL's Reeds-Shepp space)")
    if m.terrain is not None and not model_terrains(power) and not isinstance(power, TerrainAware):
        m = dataclasses.replace(m, terrain=None)     # the model prices every ground alike: one floor to it
    inflated = inflate(m, reference_inflation_m(robot))
    quick = objective is Objective.time
    e = energy_aware_path(m, inflated, start, goal, power, robot, v_max_mps=v_max_mps, omega_max_radps=omega_max_radps,
                          accel_mps2=accel_mps2, quickest=quick)
    route, energy, time_s = (e.quickest_path, e.quickest_energy_j, e.quickest_time_s) if quick else \
        (e.path, e.energy_j, e.time_s)
    legs = pull_taut(m, inflated, route)
    return PlanResult(resample_path(legs), route, path_length(legs),
                      f"{objective.value} lattice ({energy:.0f} J, {time_s:.1f} s by the lattice's moves)", e.solve_s)


def plan(world: str | Path = "thesis_config1", start: tuple[float, ...] | None = None,
         goal: tuple[float, float] | None = None, *, platform: RobotDescription | str | None = None,
         planner: Planner | str = Planner.grid, known_only: bool = True, seed: int = 0) -> PlanResult:
    """The reference path ``nav`` would drive: on a world (bundled name or YAML; ``known_only``:
    what is visible at the start, hidden obstacles left out) or a map_server map (its unknown
    cells planned as occupied), inflated for the robot description, from ``start`` (default: the
    world's) to ``goal`` (default: its first)."""
    from powerfit.core.robot import load_platform
    from powerfit.sim import known_map, render_map, resolve_world

    robot = platform if isinstance(platform, RobotDescription) else \
        load_platform(platform) if platform is not None else default_platform()
    if is_map_file(world):
        m = load_map(world)
        if start is None or goal is None:
            raise ConfigError(f"{world}: a map names no start or goal; pass start=(x, y) and goal=(x, y)")
    else:
        w = resolve_world(str(world))
        m = known_map(w) if known_only else render_map(w)
        start = start if start is not None else (float(w.start[0]), float(w.start[1]))
        if goal is None:
            if not w.goals:
                raise ConfigError(f"{world}: the world names no goal; pass goal=(x, y)")
            goal = (float(w.goals[0][0]), float(w.goals[0][1]))
    return reference_path(m, (float(start[0]), float(start[1])), (float(goal[0]), float(goal[1])), robot,
                          planner=planner, seed=seed, heading=float(start[2]) if len(start) > 2 else None)


def path_speeds(platform: RobotDescription, v_max_mps: float | None, omega_max_radps: float | None) -> tuple[float, float]:
    """The top speed and turn rate a path is priced (or planned) at: those given, else the thesis
    profile's as the one resolution makes them the robot's (:func:`~powerfit.nav.params.resolve_params`),
    within the robot's limits either way."""
    ctrl = resolve_params(None, platform=platform).controller
    lim = platform.limits
    v = v_max_mps if v_max_mps is not None else ctrl.v_max_mps
    w = omega_max_radps if omega_max_radps is not None else ctrl.omega_max_radps
    return min(v, lim.v_max_mps), min(w, lim.omega_max_radps)


#: the path's point spacing: below a millimetre a path is millions of points; above a metre it
#: skips corners
MIN_SPACING_M, MAX_SPACING_M = 0.001, 1.0
#: the largest planning budgets: RRT* iterations, and seconds
MAX_ITERATIONS, MAX_PLAN_S = 10_000_000, 3600.0


@dataclass(frozen=True)
class PlanRequest:
    """One ``powerfit plan``: a reference path on a map_server map or a world (bundled name or
    YAML; ``known_only``: what is visible at the start), inflated for the platform
    (``inflation_m`` None: its radius plus the planning margin, as nav plans)."""

    source: str
    start: tuple[float, float] | tuple[float, float, float]   # (x, y) or (x, y, heading): the lattice's start pose
    goal: tuple[float, float]
    platform: RobotDescription = field(default_factory=default_platform)
    planner: Planner = Planner.grid
    time_s: float = 0.5
    iterations: int | None = None
    seed: int = 0
    inflation_m: float | None = None
    spacing_m: float = 0.02
    known_only: bool = True
    objective: Objective = Objective.shortest   # or energy, time: the lattice's route under the model
    model: Path | None = None               # energy, time: default the platform's bundled model
    v_max_mps: float | None = None          # energy, time: default path_speeds (within the platform's)
    omega_max_radps: float | None = None

    def __post_init__(self) -> None:
        if not MIN_SPACING_M <= self.spacing_m <= MAX_SPACING_M:
            raise ConfigError(f"--spacing {self.spacing_m}: give {MIN_SPACING_M} to {MAX_SPACING_M} m between path "
                              "points (the NMPC's local goal is counted in points; 0.02 is the thesis's)")
        if self.iterations is not None and not 1 <= self.iterations <= MAX_ITERATIONS:
            raise ConfigError(f"--iterations {self.iterations}: must be 1 to {MAX_ITERATIONS:g} (RRT* converges in "
                              "a few thousand on a room)")
        if not (np.isfinite(self.time_s) and 0 < self.time_s <= MAX_PLAN_S):
            raise ConfigError(f"--budget {self.time_s:g}: a planning budget in (0, {MAX_PLAN_S:g}] seconds")
        if self.inflation_m is not None and not (np.isfinite(self.inflation_m) and self.inflation_m >= 0):
            raise ConfigError(f"--inflate {self.inflation_m}: must be a finite number of metres >= 0")
        object.__setattr__(self, "objective", objective_of(self.objective))

    @property
    def inflation(self) -> float:
        return self.inflation_m if self.inflation_m is not None else reference_inflation_m(self.platform)


@dataclass(frozen=True)
class PlanOutcome:
    """A written plan: the route, the note on its model (if any), and, for a lattice route, the
    model's prediction of it beside the shortest path's (energy, time, terrain shares)."""

    result: PlanResult
    note: str | None = None
    predicted: EnergyPrediction | None = None
    shortest: EnergyPrediction | None = None
    shortest_m: float | None = None


def write_plan(req: PlanRequest, output: Path, png: Path, *, force: bool = False) -> PlanOutcome:
    """Plan ``req`` and write the path CSV (x, y in metres) and its figure, both or neither."""
    from powerfit.core.outputs import all_or_nothing
    from powerfit.nav.planning import plan_path
    from powerfit.nav.plot import plot_plan
    from powerfit.sim import known_map, render_map, resolve_world

    if is_map_file(req.source):               # map_server maps keep their unknown cells (planned as occupied)
        m = load_map(req.source)
    else:
        w = resolve_world(req.source)
        m = known_map(w) if req.known_only else render_map(w)
    s, g, robot = (req.start[0], req.start[1]), req.goal, req.platform
    heading = req.start[2] if len(req.start) == 3 else float(np.arctan2(g[1] - s[1], g[0] - s[0]))
    if m.terrain is not None:
        m.terrain.check(robot)
    out = PlanOutcome(plan_path(m, s, g, planner=req.planner, time_s=req.time_s, seed=req.seed,
                                inflation_m=req.inflation, spacing_m=req.spacing_m, iterations=req.iterations))
    if req.objective is not Objective.shortest:
        from powerfit.export import load_power

        own = bundled_model(robot.name, terrain=m.terrain is not None and robot.name in BUNDLED_TERRAIN_MODELS)
        pf = load_power(req.model or own)     # the platform's own unless one is given (on terrain: the ground's)
        check_model(pf, robot, insist=None)
        note = check_terrain(m.terrain, robot, pf)
        v_top, w_top = path_speeds(robot, req.v_max_mps, req.omega_max_radps)
        r = lattice_reference(m, (s[0], s[1], heading), g, pf.function, robot,
                              v_max_mps=v_top, omega_max_radps=w_top, accel_mps2=0.3, objective=req.objective)

        def priced(path: np.ndarray) -> EnergyPrediction:
            return predict_path(pf.function, robot, path, v_max_mps=v_top, omega_max_radps=w_top, band=pf.band,
                                terrain=m.terrain)

        out = PlanOutcome(r, note, priced(r.path), priced(out.result.path), out.result.length_m)
    r = out.result
    with all_or_nothing([output, png]):
        with atomic_path(output, force=force) as tmp:
            np.savetxt(tmp, r.path, delimiter=",", header="x,y", comments="", fmt="%.6f")
        plot_plan(m, inflate(m, req.inflation), r.path, s, g, png, force=force,
                  title=f"{r.planner}: {r.length_m:.3f} m in {r.solve_s:.2f} s (inflation {req.inflation} m)")
    return out
