"""``powerfit experiment terrain``: does pricing the ground pay, where the ground changes?

For the Husky, on each of the mixed-terrain yards (:mod:`powerfit.sim.yards`: asphalt lanes
among snow or sandy loam, with patches of sand and ice, and crates), four drives on the
simulator:

* the shortest path without power (the baseline: a navigator that knows nothing of energy);
* the energy-aware path (the lattice of :mod:`powerfit.nav.energy_plan`, each move priced by the
  power model on the ground it crosses) without a power term;
* the same path in the NMPC's energy mode (the model fed the terrain along its horizon);
* the quickest path (the lattice's, by time) without power.

Path choice and velocity profile are told apart as in ``experiment energy``: path choice is
``shortest/no_power − energy/no_power``, velocity profile ``energy/no_power − energy/energy``.
Every run is judged by the simulator's truth (true pose, true battery energy, the ground under the
true pose). The full-knowledge bound of each yard is the least energy over the routes the
planners find with every crate and every terrain known (the shortest grid route, the lattice's
route under the simulator's true power on each terrain, raw and pulled taut) and the routes its
runs drove without a collision, each at its best speed profile on the ground it crosses.
"""

from __future__ import annotations

import json
import tempfile
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from powerfit.core.choices import Objective
from powerfit.core.errors import ConfigError, PowerfitError

__all__ = ["METHODS", "TerrainSpec", "run_terrain_one", "terrain_bounds", "terrain_specs"]

PLATFORM = "husky_a200"
#: (planner, mode) of each drive: planner is the reference route's objective
METHODS = (("shortest", "no_power"), ("energy", "no_power"), ("energy", "energy"), ("time", "no_power"))


@dataclass(frozen=True, slots=True)
class TerrainSpec:
    platform: str
    route: str                       # yard_<seed>
    planner: str
    mode: str
    seed: int                        # the run's seed (sensor noise)

    @property
    def yard_seed(self) -> int:
        from powerfit.sim.yards import yard_seed

        return yard_seed(self.route)


def terrain_specs(pairs: int, runs: int, *, first: int = 0) -> list[TerrainSpec]:
    """Every drive: ``pairs`` yards from seed ``first``, each method, ``runs`` seeds each."""
    if pairs < 1 or runs < 1:
        raise ConfigError(f"--pairs {pairs} --runs {runs}: give at least one of each")
    return [TerrainSpec(PLATFORM, f"yard_{first + k}", planner, mode, s)
            for k in range(pairs) for planner, mode in METHODS for s in range(runs)]


def run_terrain_one(spec: TerrainSpec, model_path: str, time_limit_s: float) -> dict[str, Any]:
    """One drive on the simulator: its row of results.csv."""
    from powerfit.core.robot import load_platform
    from powerfit.experiment.bound import driven_path_bound
    from powerfit.experiment.energy import energy_weight, nav_params, start_voltage
    from powerfit.mission import NavRequest, navigate
    from powerfit.sim.yards import write_yard, yard_world

    platform = load_platform(spec.platform)
    energy_mode = spec.mode == "energy"
    row: dict[str, Any] = {**asdict(spec)}
    t = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        # the terrain is known here: the drive learns none of it (`experiment site` measures learning)
        params = replace(nav_params(platform), navigation=replace(nav_params(platform).navigation, learn_terrain=False))
        req = NavRequest(world=str(write_yard(spec.yard_seed, Path(tmp))), platform=platform, model=model_path,
                         power_term=energy_mode, params=params, mode="energy",
                         power_weight=energy_weight(spec.platform, model_path) if energy_mode else None,
                         objective=Objective(spec.planner), time_limit_s=time_limit_s, seed=spec.seed)
        try:
            out = navigate(req)
        except PowerfitError as err:               # a refusal is this run's failure, not the experiment's
            return {**row, "success": False, "status": f"error: {str(err)[:160]}", "collisions": 0,
                    "time_s": float("nan"), "energy_j": float("nan"), "predicted_energy_j": float("nan"),
                    "driven_bound_j": float("nan"), "terrain_energy_share": "", "terrain_distance_share": "",
                    "wall_s": time.perf_counter() - t}
    s = out.summary
    planned = s.get("planned_energy") or {}
    row.update({k: s.get(k) for k in ("success", "status", "collisions", "time_s", "energy_j", "path_length_m",
                                       "true_goal_error_m", "recoveries", "replans", "reference_path_m", "plan_s",
                                       "predicted_energy_j", "solve_ms_median", "energy_eased_s")})
    shares = s.get("terrain") or {}
    row["terrain_energy_share"] = json.dumps({k: round(v["energy_share"], 4) for k, v in shares.items()})
    row["terrain_distance_share"] = json.dumps({k: round(v["distance_share"], 4) for k, v in shares.items()})
    row["planned_energy_j"] = planned.get("predicted_energy_j", float("nan"))
    row["w_energy"] = s.get("w_energy") if energy_mode else float("nan")
    row["wall_s"] = time.perf_counter() - t
    row["driven_bound_j"] = float("nan")
    if s.get("success") and not s.get("collisions"):   # a route the robot drove clear of every obstacle
        row["driven_bound_j"] = driven_path_bound(out.plot_args["true_xy"], platform, voltage_v=start_voltage(platform),
                                                  v_max_mps=min(nav_params(platform).controller.v_max_mps,
                                                                platform.limits.v_max_mps),
                                                  terrain=yard_world(spec.yard_seed).terrain)
    row["_xy"] = out.plot_args["true_xy"]
    row["_ref"] = out.reference.path
    return row


def terrain_bounds(routes: list[str]) -> dict[str, float]:
    """The planners' full-knowledge bound (J) of each yard: every crate and terrain known."""
    from powerfit.core.robot import load_platform
    from powerfit.experiment.bound import full_knowledge_bound
    from powerfit.experiment.energy import nav_params, start_voltage
    from powerfit.sim import render_map
    from powerfit.sim.yards import yard_seed, yard_world

    robot = load_platform(PLATFORM)
    lim = nav_params(robot).controller
    out = {}
    for route in routes:
        w = yard_world(yard_seed(route))
        try:
            out[route] = full_knowledge_bound(render_map(w), w.start, w.goals[0], robot,
                                              voltage_v=start_voltage(robot),
                                              v_max_mps=min(lim.v_max_mps, robot.limits.v_max_mps),
                                              omega_max_radps=lim.omega_max_radps).energy_j
        except PowerfitError:
            out[route] = float("nan")
    return out
