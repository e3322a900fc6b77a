"""The least energy a reference path allows: dynamic programming over speed along the path.

The path is cut into its segments (0.02 m apart). At each node the robot has a speed from a
grid 0 … v_max (fine enough to climb to v_max within the acceleration limit); along a segment
it accelerates uniformly between the two node speeds, turning at ω = v̄·κ with κ the segment's
curvature (heading change over length). Every move must keep |ω| ≤ ω_max, each wheel within its
speed limit at the given voltage (thesis table 3.7) and its acceleration limit. The energy of a segment is the simulator's *true* battery-side power
(:func:`powerfit.sim.power.true_power_w`, idle load included) times its duration; the robot
starts and ends at rest. The minimum over all speed profiles is found exactly on the grid by
a forward pass (Bellman), vectorised over the (v_in, v_out) pairs of each segment.

It bounds what any controller can spend *on this path*; a run that leaves it (cutting a corner
toward the local goal, or going around an obstacle the path did not know) is measured against
it all the same, which is why the ratio is reported and not clipped. :func:`full_knowledge_bound`
removes the path's ignorance: the least over routes planned with every obstacle known.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from powerfit.core.errors import ConfigError
from powerfit.core.robot import RobotDescription
from powerfit.core.terrain import TerrainLayer
from powerfit.sim.power import true_power_w

__all__ = ["LowerBound", "TruePower", "driven_path_bound", "energy_lower_bound", "full_knowledge_bound"]

MAX_SPEEDS = 201            # the speed grid's finest (a 1 m/s robot at 1 m/s² on 5 mm segments)
REVERSAL_RAD = 2.5          # a heading change this sharp between 2 cm steps is a reversal, not a turn


@dataclass(frozen=True)
class LowerBound:
    energy_j: float
    time_s: float
    speeds_mps: np.ndarray        # speed at each path node of the optimal profile
    length_m: float


def energy_lower_bound(path: np.ndarray, params: RobotDescription, *, voltage_v: float = 12.0, v_max_mps: float | None = None,
                       n_speeds: int = 41, terrain: TerrainLayer | None = None) -> LowerBound:
    """The least energy along ``path`` (see the module docstring); on ``terrain`` each segment is
    priced with the physics of the ground under its middle."""
    path = np.asarray(path, float)
    if path.ndim != 2 or path.shape[1] != 2 or len(path) < 2:
        raise ConfigError("energy_lower_bound: the path must be an (n >= 2, 2) array of x, y")
    seg = np.diff(path, axis=0)
    ds = np.hypot(seg[:, 0], seg[:, 1])
    keep = ds > 1e-9
    mid = (path[:-1] + seg / 2)[keep]
    seg, ds = seg[keep], ds[keep]
    if terrain is not None:
        ground = terrain.at(mid)
        on = [params.on_terrain(name) for name in terrain.classes]
    else:
        ground, on = np.zeros(len(ds), int), [params]
    heading = np.arctan2(seg[:, 1], seg[:, 0])
    turn = np.r_[0.0, np.angle(np.exp(1j * np.diff(heading)))]          # heading change entering each segment
    kappa = turn / ds
    g, lim = params.geometry, params.limits
    R, L = g.wheel_radius_m, g.track_m
    vmax = min(lim.v_max_mps, v_max_mps if v_max_mps is not None else np.inf)
    wlim = float(lim.wheel_limit(voltage_v))
    acc_max = lim.wheel_accel_max_radps2 * R
    # the speed grid fine enough that one step up is within the acceleration limit over the
    # shortest segment even at the top speed (Δ(v²) = 2·v·dv ≤ 2·a·ds): coarser, a fast robot on
    # 2 cm segments could never climb the last steps (a Husky would top out at 0.79 of 1 m/s);
    # at most MAX_SPEEDS, so that a stray millimetre segment does not ask for thousands
    if acc_max > 0:
        n_speeds = min(max(n_speeds, int(np.ceil(vmax * vmax / (acc_max * float(ds.min())))) + 1), MAX_SPEEDS)
    V = np.linspace(0.0, vmax, n_speeds)
    vi, vo = np.meshgrid(V, V, indexing="ij")
    vbar = 0.5 * (vi + vo)
    cost = np.full(n_speeds, np.inf)
    cost[0] = 0.0                                                        # at rest at the start
    choice = np.zeros((len(ds), n_speeds), int)
    times = np.zeros((len(ds), n_speeds))
    for j, (d, k, gk) in enumerate(zip(ds, kappa, ground, strict=False)):
        a = (vo**2 - vi**2) / (2 * d)
        w = vbar * k
        alpha = np.where(vbar > 0, a * k, 0.0)
        wl, wr = (vbar - w * L / 2) / R, (vbar + w * L / 2) / R
        al, ar = (a - alpha * L / 2) / R, (a + alpha * L / 2) / R
        ok = (vbar > 0) & (np.abs(a) <= acc_max + 1e-12) & (np.abs(w) <= lim.omega_max_radps + 1e-12) & \
            (np.maximum(np.abs(wl), np.abs(wr)) <= wlim + 1e-12)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(ok, d / np.where(vbar > 0, vbar, 1.0), np.inf)
        p = true_power_w(on[gk], wl, wr, al, ar, np.full_like(wl, voltage_v))
        e = np.where(ok, p * t, np.inf)
        total = cost[:, None] + e
        best = np.argmin(total, axis=0)
        cost = total[best, np.arange(n_speeds)]
        choice[j] = best
        times[j] = t[best, np.arange(n_speeds)]
    if not np.isfinite(cost[0]):
        raise ConfigError("energy_lower_bound: no admissible speed profile on this path (limits too tight?)")
    speeds = np.zeros(len(ds) + 1, int)
    total_t = 0.0
    for j in range(len(ds) - 1, -1, -1):                                 # end at rest, walk back
        total_t += times[j, speeds[j + 1]]
        speeds[j] = choice[j, speeds[j + 1]]
    return LowerBound(float(cost[0]), float(total_t), V[speeds], float(ds.sum()))


def driven_path_bound(xy: np.ndarray, params: RobotDescription, *, voltage_v: float,
                      v_max_mps: float | None = None, terrain: TerrainLayer | None = None) -> float:
    """The least energy (J) of the path a run drove (its true x, y, resampled every 2 cm): what
    any speed profile would have spent on the same route. NaN for a path under 4 cm, one with a
    reversal (a recovery's back-off, which the bound's forward drive would price as a crawl round
    in place), or one without an admissible profile."""
    xy = np.asarray(xy, float)
    if len(xy) < 2:
        return float("nan")
    s_along = np.r_[0.0, np.cumsum(np.hypot(*np.diff(xy, axis=0).T))]
    if s_along[-1] <= 0.04:
        return float("nan")
    at = np.linspace(0.0, s_along[-1], max(2, int(s_along[-1] / 0.02) + 1))
    driven = np.column_stack([np.interp(at, s_along, xy[:, 0]), np.interp(at, s_along, xy[:, 1])])
    seg = np.diff(driven, axis=0)
    heading = np.arctan2(seg[:, 1], seg[:, 0])
    if np.any(np.abs(np.angle(np.exp(1j * np.diff(heading)))) > REVERSAL_RAD):
        return float("nan")
    try:
        return energy_lower_bound(driven, params, voltage_v=voltage_v, v_max_mps=v_max_mps, terrain=terrain).energy_j
    except ConfigError:
        return float("nan")


class TruePower:
    """The simulator's true power with a CasADi Function's calling convention (named inputs), so
    that the energy-aware planner can search under the physics itself."""

    _names = ("v_mps", "omega_radps", "a_mps2", "alpha_radps2", "voltage_v")

    def __init__(self, params: RobotDescription) -> None:
        self.params = params

    def on_terrain(self, name: str) -> TruePower:
        """The truth on terrain ``name`` (the description's parameters there)."""
        return TruePower(self.params.on_terrain(name))

    def n_in(self) -> int:
        return len(self._names)

    def name_in(self, i: int) -> str:
        return self._names[i]

    def __call__(self, v: Any, w: Any, a: Any, alpha: Any, volt: Any) -> np.ndarray:
        g = self.params.geometry
        v, w, a, alpha, volt = np.broadcast_arrays(*(np.asarray(x, float) for x in (v, w, a, alpha, volt)))
        wl, wr = g.wheel_speeds(v, w)
        al, ar = g.wheel_speeds(a, alpha)
        return true_power_w(self.params, wl, wr, al, ar, volt)


def full_knowledge_bound(full_map: Any, start: tuple[float, float, float], goal: tuple[float, float],
                         params: RobotDescription, *, voltage_v: float = 12.0, v_max_mps: float | None = None,
                         omega_max_radps: float | None = None) -> LowerBound:
    """The least energy from ``start`` to ``goal`` with every obstacle known: the route and its
    speed together. Candidate routes on the full map — the exact shortest grid path, and the
    energy-aware lattice's route under the simulator's true power — each get the exact speed
    profile of :func:`energy_lower_bound`; the bound is the least of them. On a terrain map the
    lattice prices each move on its ground, its route is also taken pulled taut (each stretch over
    its own ground), and every route is priced on the ground it crosses."""
    from powerfit.nav.energy_plan import energy_aware_path
    from powerfit.nav.planning import Planner, inflate, plan_path, pull_taut, reference_inflation_m, resample_path

    infl = reference_inflation_m(params)
    vmax = min(params.limits.v_max_mps, v_max_mps if v_max_mps is not None else np.inf)
    wmax = min(params.limits.omega_max_radps, omega_max_radps if omega_max_radps is not None else np.inf)
    routes = [plan_path(full_map, start[:2], goal, planner=Planner.grid, inflation_m=infl).path]
    inflated = inflate(full_map, infl)
    lattice = energy_aware_path(full_map, inflated, start, goal, TruePower(params), params,
                                v_max_mps=vmax, omega_max_radps=wmax, quickest=False)
    routes += [lattice.path, resample_path(pull_taut(full_map, inflated, lattice.path))]
    bounds = [energy_lower_bound(r, params, voltage_v=voltage_v, v_max_mps=vmax, terrain=full_map.terrain)
              for r in routes]
    return min(bounds, key=lambda b: b.energy_j)
