"""Terrain-aware planning time and saving, against the grid planner in the same run.

On a 40 x 40 m walled yard of snow with an asphalt road along two sides (0.05 m map, the lattice
on 0.1 m cells), and on the mixed-terrain yards of ``powerfit experiment terrain``
(:mod:`powerfit.sim.yards`, seeds 0-4), time ``energy_aware_path`` for the Husky under its
calibrated true physics (each move priced on the ground it crosses), the least-energy route
alone and with the quickest route searched too, against ``plan_path(planner=grid)`` (the exact
8-connected shortest path). Prints seconds, their ratio to the grid planner's, and the least
energy of each route at its best speed profile on the ground it crosses
(:func:`powerfit.experiment.bound.energy_lower_bound`). Target: terrain-aware planning <= 2 s on
the 40 x 40 m world.

Run: ``python benchmarks/terrain_plan.py``.
"""

from __future__ import annotations

import time

import numpy as np

from powerfit.core.maps import OccupancyMap
from powerfit.core.robot import load_platform
from powerfit.core.terrain import terrain_from_spec
from powerfit.experiment.bound import TruePower, energy_lower_bound
from powerfit.nav.energy_plan import energy_aware_path
from powerfit.nav.planning import Planner, inflate, plan_path, pull_taut, reference_inflation_m, resample_path


def square_yard() -> tuple[OccupancyMap, tuple[float, float, float], tuple[float, float]]:
    layer = terrain_from_spec({"default": "snow", "regions": [
        {"class": "asphalt", "polygon": [[0, 0], [40, 0], [40, 3], [0, 3]]},
        {"class": "asphalt", "polygon": [[37, 0], [40, 0], [40, 40], [37, 40]]}]}, "square_yard", (0, 0, 40, 40))
    occ = np.zeros((800, 800))
    occ[[0, -1], :] = occ[:, [0, -1]] = 1.0
    return OccupancyMap(occ, 0.05, (0.0, 0.0), terrain=layer), (2.0, 1.5, 0.0), (38.5, 38.0)


def main() -> int:
    from powerfit.sim import render_map
    from powerfit.sim.yards import yard_world

    husky = load_platform("husky_a200")
    infl = reference_inflation_m(husky)
    cases = {"40 x 40 m square yard": square_yard()}
    for seed in range(5):
        w = yard_world(seed)
        cases[f"yard_{seed}"] = (render_map(w), w.start, w.goals[0])
    print("| world | grid s | lattice s (ratio) | + quickest s (ratio) | shortest J | least-energy route J | saving |")
    print("|---|---|---|---|---|---|---|")
    for name, (m, start, goal) in cases.items():
        inflated = inflate(m, infl)
        energy_aware_path(m, inflated, start, goal, TruePower(husky), husky, v_max_mps=1.0, omega_max_radps=2.0,
                          quickest=False)                       # warm: imports and caches out of the timing
        t = time.perf_counter()
        grid = plan_path(m, start[:2], goal, planner=Planner.grid, inflation_m=infl)
        t_grid = time.perf_counter() - t
        t = time.perf_counter()
        e = energy_aware_path(m, inflated, start, goal, TruePower(husky), husky, v_max_mps=1.0, omega_max_radps=2.0,
                              quickest=False)
        t_lat = time.perf_counter() - t
        t = time.perf_counter()
        energy_aware_path(m, inflated, start, goal, TruePower(husky), husky, v_max_mps=1.0, omega_max_radps=2.0)
        t_both = time.perf_counter() - t
        short = energy_lower_bound(grid.path, husky, voltage_v=25.0, terrain=m.terrain).energy_j
        route = energy_lower_bound(resample_path(pull_taut(m, inflated, e.path)), husky, voltage_v=25.0,
                                   terrain=m.terrain).energy_j
        print(f"| {name} | {t_grid:.2f} | {t_lat:.2f} ({t_lat / t_grid:.1f}x) | {t_both:.2f} ({t_both / t_grid:.1f}x) "
              f"| {short:.0f} | {route:.0f} | {(1 - route / short) * 100:.1f} % |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
