"""``powerfit experiment energy``: does the power model pay for itself?

For each robot and each start–goal pair, four drives on the simulator: the shortest reference
path or the energy-aware one (:mod:`powerfit.nav.energy_plan`, under the robot's model), each
driven without a power term or in the NMPC's energy mode. Path choice and velocity profile
are told apart by the differences (no published source separates them):

* path choice: ``shortest/no_power − energy/no_power``;
* velocity profile: ``energy/no_power − energy/energy``.

The pairs are the navigation suite's generated maps (:mod:`powerfit.sim.mapgen`: offices,
cellular fields, pillar corridors, S-bends, mazes), each map scaled by the robot's radius over
the TurtleBot3's, so that its corridors are to a Husky what they are to a TurtleBot3. Every
run is judged by the simulator's truth (true pose within the goal tolerance, no collision;
true battery energy). The lower bound of each (robot, pair) is the least energy, route and
speed together under the simulator's true power, over every route known to be clear: the
planners' routes on the whole map with every obstacle known (the taut grid route and the
energy lattice's; :func:`powerfit.experiment.bound.full_knowledge_bound`) and the routes its
runs drove without a collision, each at its best speed profile (:func:`lower_bounds`). The
planners' routes turn at their corners; a drive at speed rounds them, which on a skid-steer
base costs a fraction of the scrub (see ``Drivetrain.scrub_onset_rad_per_m``).
"""

from __future__ import annotations

import functools
import math
import tempfile
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from powerfit.core.choices import Objective
from powerfit.core.errors import ConfigError, PowerfitError
from powerfit.core.maps import OccupancyMap
from powerfit.core.robot import RobotDescription
from powerfit.nav.params import NavParams

__all__ = ["MODES", "PLANNERS", "PLATFORMS", "EnergySpec", "Pair", "pair_map", "pairs", "run_energy_one", "specs"]

PLATFORMS = ("turtlebot3_burger", "husky_a200")
PLANNERS = ("shortest", "energy")
MODES = ("no_power", "energy")
#: The navigation suite's generated kinds, in the order pairs are drawn (round robin over seeds).
KINDS = ("office", "pillars", "cellular", "s_bend", "maze")
_REFERENCE_RADIUS_M = 0.105          # the TurtleBot3 Burger's, for which the generated maps are drawn
MONITOR_MARGIN_M = 0.05               # a scaled robot's collision-monitor margin (see nav_params)


@dataclass(frozen=True, slots=True)
class Pair:
    kind: str
    seed: int

    @property
    def route(self) -> str:
        return f"{self.kind}_{self.seed}"


@dataclass(frozen=True, slots=True)
class EnergySpec:
    platform: str
    route: str
    planner: str
    mode: str
    seed: int


def pairs(n: int) -> list[Pair]:
    """``n`` start–goal pairs: the generated kinds in turn, seed 0, 1, … of each."""
    if n < 1:
        raise ConfigError(f"--pairs {n}: must be at least 1")
    return [Pair(KINDS[k % len(KINDS)], k // len(KINDS)) for k in range(n)]


def specs(platforms: tuple[str, ...], routes: list[Pair], runs: int, planners: tuple[str, ...] = PLANNERS,
          modes: tuple[str, ...] = MODES) -> list[EnergySpec]:
    return [EnergySpec(p, r.route, pl, m, s) for p in platforms for r in routes for pl in planners for m in modes
            for s in range(runs)]


def _pair_of(route: str) -> Pair:
    kind, _, seed = route.rpartition("_")
    return Pair(kind, int(seed))


def _scale(platform: RobotDescription) -> tuple[float, int]:
    """The map's scale for this robot (radius / 0.105 m, at least 1) and the factor its cells are
    split by, so that they stay near 0.1 m: with larger cells the planners' inflation (measured
    from cell centres) would fall short of the robot's radius by more than its 0.055 m margin."""
    k = max(1.0, platform.geometry.robot_radius_m / _REFERENCE_RADIUS_M)
    return k, max(1, math.ceil(k / 2))


def pair_map(route: str, platform: RobotDescription) -> tuple[OccupancyMap, tuple[float, float, float],
                                                                tuple[float, float]]:
    """The pair's map scaled to the robot (coordinates times radius / 0.105 m, at least 1; see
    :func:`_scale`), its start pose and its goal."""
    from powerfit.core.maps import OccupancyMap
    from powerfit.sim.mapgen import generate

    g = generate(*asdict(_pair_of(route)).values())
    k, f = _scale(platform)
    occ = np.kron(g.occupied, np.ones((f, f), bool)) if f > 1 else g.occupied
    m = OccupancyMap(occ.astype(float), g.resolution_m * k / f, (g.origin[0] * k, g.origin[1] * k))
    return m, (g.start[0] * k, g.start[1] * k, g.start[2]), (g.goal[0] * k, g.goal[1] * k)


def nav_params(platform: RobotDescription) -> NavParams:
    """The fast profile for this robot. For one larger than the TurtleBot3 (the maps scaled by
    ``k`` = radius / 0.105 m): the robot's own speed and turn-rate limits (the profiles' 0.2 m/s is
    the TurtleBot3 thesis's), acceleration in proportion within its wheels' limit, the look-ahead, activation range and
    back-off times ``k``, the localizer's distances times the cells' growth (0.1 m against 0.05 m),
    and goal tolerances of 0.15 m (stop) and 0.25 m (success, Nav2's default
    ``xy_goal_tolerance``) instead of the TurtleBot3's 0.05 and 0.10 m, and a collision monitor
    margin of 5 cm instead of 1 cm (the localizer's error on 0.1 m cells is a few centimetres),
    with the NMPC's safety guard grown in proportion (10 cm instead of 2 cm), so that it keeps the
    robot outside the monitor's margin instead of inside it, where the two would fight."""
    from powerfit.nav.params import NavParams, for_platform

    p = NavParams.of("fast")
    k, f = _scale(platform)
    if k <= 1.0:
        return p
    cells = k / f                              # the map's cells over the TurtleBot3 maps' 0.05 m
    c, n = p.controller, p.navigation
    # the robot's own speeds, as nav takes them (for_platform); margins and tolerances for the maps' cells
    ctrl = replace(for_platform(p, platform).controller,
                   clearance_margin_m=c.clearance_margin_m * MONITOR_MARGIN_M / (n.monitor_margin_m or MONITOR_MARGIN_M))
    nav = replace(n, lookahead_points=round(n.lookahead_points * k), activation_range_m=n.activation_range_m * k,
                  back_off_m=n.back_off_m * k, goal_tolerance_m=0.15, success_tolerance_m=0.25,
                  monitor_margin_m=MONITOR_MARGIN_M)
    loc = p.localization
    loc = replace(loc, range_sigma_m=loc.range_sigma_m * cells, outlier_m=loc.outlier_m * cells,
                  inlier_m=loc.inlier_m * cells, odom_sigma_m=loc.odom_sigma_m * cells)
    return replace(p, controller=ctrl, navigation=nav, localization=loc,
                   source=f"the fast profile scaled to the {platform.name}")


@functools.lru_cache(maxsize=8)
def energy_weight(platform_name: str, model_path: str) -> float:
    """``w_energy`` (per joule) that weighs a metre's energy as much, against the other terms, as
    the fast profile's weight does on the TurtleBot3 with its bundled model: the fast profile's
    weight times the TurtleBot3's least cruise energy per metre over this robot's (a Husky pays
    about five times as many joules a metre, and at the TurtleBot3's weight its energy term
    would drown the obstacle and goal terms; for a model that prices the ground, its cheapest
    ground's). Cached: a worker's runs of one robot share it."""
    from powerfit.core.robot import default_platform, load_platform
    from powerfit.export import load_power_function
    from powerfit.model.modelfile import DEFAULT_MODEL
    from powerfit.nav.nmpc import CONTROLLER_SMOOTH_ABS
    from powerfit.nav.powerterm import cruise_energy_per_m, model_terrains

    platform = load_platform(platform_name)
    p = nav_params(platform).controller
    ref = default_platform()
    lam_ref = cruise_energy_per_m(load_power_function(DEFAULT_MODEL, clamp=True, smooth_abs=CONTROLLER_SMOOTH_ABS),
                                  ref.geometry, v_max_mps=nav_params(ref).controller.v_max_mps,
                                  voltage_v=ref.battery.nominal_v)
    fn = load_power_function(Path(model_path), clamp=True, smooth_abs=CONTROLLER_SMOOTH_ABS)
    # a model that prices the ground: its cheapest ground's, as the robot's one-floor model's
    lam = min(cruise_energy_per_m(fn, platform.geometry, v_max_mps=min(p.v_max_mps, platform.limits.v_max_mps),
                                  voltage_v=platform.battery.nominal_v, terrain=t)
              for t in (model_terrains(fn) or (None,)))
    return float(p.w_energy * lam_ref / lam) if lam > 0 else float(p.w_energy)


def run_energy_one(spec: EnergySpec, model_path: str, time_limit_s: float) -> dict[str, Any]:
    """One drive of the experiment on the simulator: its row of results.csv."""
    from powerfit.core.maps import save_map
    from powerfit.core.robot import load_platform
    from powerfit.mission import NavRequest, navigate

    platform = load_platform(spec.platform)
    weight = energy_weight(spec.platform, model_path) if spec.mode == "energy" else None
    m, start, goal = pair_map(spec.route, platform)
    row: dict[str, Any] = {**asdict(spec)}
    t = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        world = Path(tmp) / f"{spec.route}.yaml"
        save_map(m, world)
        req = NavRequest(world=str(world), start=start, goal=goal, platform=platform, model=model_path,
                         power_term=spec.mode == "energy", params=nav_params(platform), mode="energy",
                         power_weight=weight,
                         objective=Objective.energy if spec.planner == "energy" else Objective.shortest,
                         time_limit_s=time_limit_s, seed=spec.seed)
        try:
            out = navigate(req)
        except PowerfitError as err:               # a refusal is this run's failure, not the experiment's
            return {**row, "success": False, "status": f"error: {str(err)[:160]}", "collisions": 0,
                    "recoveries": 0, "replans": 0,
                    "time_s": float("nan"), "energy_j": float("nan"), "predicted_energy_j": float("nan"),
                    "driven_bound_j": float("nan"), "wall_s": time.perf_counter() - t}
    s = out.summary
    planned = s.get("planned_energy") or {}
    row.update({k: s.get(k) for k in ("success", "status", "collisions", "time_s", "energy_j", "path_length_m",
                                       "true_goal_error_m", "recoveries", "replans", "reference_path_m",
                                       "predicted_energy_j", "solve_ms_median", "energy_eased_s")})
    row["planned_energy_j"] = planned.get("predicted_energy_j", float("nan"))
    row["w_energy"] = s.get("w_energy") if spec.mode == "energy" else float("nan")
    row["wall_s"] = time.perf_counter() - t
    row["driven_bound_j"] = float("nan")
    if s.get("success") and not s.get("collisions"):   # a route the robot drove clear of every obstacle
        from powerfit.experiment.bound import driven_path_bound

        row["driven_bound_j"] = driven_path_bound(out.plot_args["true_xy"], platform, voltage_v=start_voltage(platform),
                                                  v_max_mps=_speed_limit(platform))
    row["_xy"] = out.plot_args["true_xy"]
    row["_ref"] = out.reference.path
    return row


def start_voltage(robot: Any) -> float:
    """The pack voltage the simulator starts at: 12.3 V (the thesis pack) or at 90 % charge."""
    b = robot.battery
    return 12.3 if b.thesis_pack else float(b.ocv(0.9))


def _speed_limit(robot: Any) -> float:
    return min(nav_params(robot).controller.v_max_mps, robot.limits.v_max_mps)


def bounds(platforms: tuple[str, ...], routes: list[Pair]) -> dict[tuple[str, str], float]:
    """The planners' full-knowledge bound (J) of each (robot, pair): the least energy over the
    routes the planners find with every obstacle known (see :func:`lower_bounds` for the bound
    the report uses)."""
    from powerfit.core.robot import load_platform
    from powerfit.experiment.bound import full_knowledge_bound

    out = {}
    for name in platforms:
        robot = load_platform(name)
        lim = nav_params(robot).controller
        for r in routes:
            m, start, goal = pair_map(r.route, robot)
            try:
                out[(name, r.route)] = full_knowledge_bound(m, start, goal, robot, voltage_v=start_voltage(robot),
                                                            v_max_mps=_speed_limit(robot),
                                                            omega_max_radps=lim.omega_max_radps).energy_j
            except PowerfitError:
                out[(name, r.route)] = float("nan")
    return out


def lower_bounds(df: Any) -> Any:
    """Each row's ``lower_bound_j``: the least energy of its (robot, pair) over every route known
    to be clear — the planners' routes with every obstacle known (``planners_bound_j``) and the
    routes the pair's runs drove without a collision, each at its best speed profile
    (``driven_bound_j``). The planners' grid and lattice routes turn at their corners; a run at
    speed rounds them in arcs, where a skid-steer's scrub is a fraction of a turn in place's, so a
    driven route can cost less than either."""
    driven = df.groupby(["platform", "route"])["driven_bound_j"].transform("min")
    return np.fmin(df["planners_bound_j"], driven)          # fmin: a NaN on one side leaves the other


def attribution(df: Any) -> Any:
    """Per robot: the saving split into path choice and velocity profile (medians of the per-pair
    differences, as shares of shortest/no_power), over the pairs whose compared runs are all
    :func:`comparable` (the rest are counted in ``pairs_left_out``), and the headroom: how much the lower bound lies below
    shortest/no_power (what no planner or controller could beat)."""
    import pandas as pd

    rows = []
    ok = comparable(df)
    df = df.assign(energy_j=df["energy_j"].where(ok), time_s=df["time_s"].where(ok))
    for plat, g in df.groupby("platform", sort=False):
        piv = g.pivot_table(index=["route", "seed"], columns=["planner", "mode"], values="energy_j", dropna=False)
        tim = g.pivot_table(index=["route", "seed"], columns=["planner", "mode"], values="time_s", dropna=False)
        bound = g.groupby(["route", "seed"])["lower_bound_j"].first() if "lower_bound_j" in g else None
        if not all(c in piv.columns for c in COMPARED):
            continue
        full = piv[list(COMPARED)].notna().all(axis=1)          # every compared run of the pair comparable
        piv, tim = piv[full], tim[full]
        base, path, best = (piv[c] for c in COMPARED)
        rows.append({
            "platform": plat, "pairs": int(full.sum()), "pairs_left_out": int((~full).sum()),
            "shortest_no_power_j": float(np.median(base)) if full.any() else float("nan"),
            "path_choice_pct": _median((base - path) / base * 100),
            "velocity_profile_pct": _median((path - best) / base * 100),
            "total_saving_pct": _median((base - best) / base * 100),
            "time_change_pct": _median((tim[COMPARED[2]] - tim[COMPARED[0]]) / tim[COMPARED[0]] * 100),
            # the most any route and speed profile known could save: down to the lower bound
            "headroom_pct": _median((base - bound.reindex(base.index)) / base * 100)
            if bound is not None else float("nan"),
        })
    return pd.DataFrame(rows)


#: the (planner, mode) runs of a pair the saving compares: the shortest path without power, the
#: energy-aware path without power (path choice), and with the energy mode (velocity profile)
COMPARED = (("shortest", "no_power"), ("energy", "no_power"), ("energy", "energy"))


def comparable(df: Any) -> Any:
    """Which runs a saving may be measured on: reached, no collision, no recovery. A crash ends a run
    early and cheaply; a recovery (backing off, replanning, waiting) adds its own energy and time —
    a baseline with 5 recoveries against a clean energy-aware run would show a saving the method
    did not make."""
    rec = df["recoveries"].fillna(0) if "recoveries" in df else 0
    return df["success"].astype(bool) & (df["collisions"] == 0) & (rec == 0)


def left_out(df: Any) -> Any:
    """The pairs the saving leaves out, with the runs that made them incomparable and why."""
    import pandas as pd

    bad = df[~comparable(df) & df[["planner", "mode"]].apply(tuple, axis=1).isin(COMPARED)]
    why = np.where(~bad["success"].astype(bool), bad["status"].astype(str),
                   np.where(bad["collisions"] > 0, "collision",
                            bad["recoveries"].fillna(0).astype(int).astype(str) + " recoveries"))
    if bad.empty:
        return pd.DataFrame(columns=["platform", "route", "seed", "planner", "mode", "why"])
    return bad.assign(why=why)[["platform", "route", "seed", "planner", "mode", "why"]]


def _median(values: Any) -> float:
    return float(np.median(values)) if len(values) else float("nan")
