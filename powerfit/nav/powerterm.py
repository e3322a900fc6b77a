"""The power model as the controller sees it: its inputs, its cheapest cruise, its leverage.

A power model's inputs are canonical column names (``v_mps``, ``omega_radps``, wheel speeds,
accelerations, ``moving``, ``turning``, ``soc``, ``voltage_v``, and one-hot ``terrain_<name>``
indicators where it was fitted across terrains); :func:`power_inputs` supplies them from the
controller's moves and the terrain under them. :func:`power_leverage` answers the question a user asks first when the
power term changes nothing: *can* it? Minimising energy differs from minimising time only
where driving slower or turning slower costs less energy per metre or per radian; a robot
whose idle load dominates (the TurtleBot3: ≈6 W of ≈7 W) spends least by being quickest,
so no weight on the power term saves energy there.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from powerfit.core import columns as C
from powerfit.core.errors import ControlError
from powerfit.core.robot import Geometry, RobotDescription
from powerfit.model.power import PowerCallable

__all__ = ["TERRAIN_PREFIX", "TerrainAware", "cruise_energy_per_m", "evaluate_along", "evaluate_power",
           "model_terrains", "power_inputs", "power_leverage"]

TERRAIN_PREFIX = C.TERRAIN_PREFIX


def model_terrains(power: PowerCallable) -> tuple[str, ...]:
    """The terrains a model tells apart: those its ``terrain_<name>`` inputs name."""
    return tuple(power.name_in(i)[len(TERRAIN_PREFIX):] for i in range(power.n_in())
                 if power.name_in(i).startswith(TERRAIN_PREFIX))


def power_inputs(power: PowerCallable, v: Any, w: Any, acc: Any, alpha: Any, soc: Any, volt: Any, geometry: Geometry,
                 terrain: str | dict[str, Any] | None = None) -> list[Any]:
    """The arguments of ``power`` (a CasADi Function) in its input order, from a move; ``terrain``:
    the terrain under it (a name, or each name's indicator: numbers, arrays or symbols)."""
    wl, wr = geometry.wheel_speeds(v, w)
    moving, turning = geometry.onset(wl, wr, w)
    values = {C.V: v, C.OMEGA: w, C.WHEEL_L: wl, C.WHEEL_R: wr, C.ACC: acc, C.ALPHA: alpha, C.SOC: soc,
              C.VOLTAGE: volt, C.MOVING: moving, C.TURNING: turning}
    args = []
    for i in range(power.n_in()):
        name = power.name_in(i)
        if name.startswith(TERRAIN_PREFIX):
            if terrain is None:
                raise ControlError(f"the power model takes the terrain ({', '.join(model_terrains(power))}), and "
                                   "this map has no terrain layer: add one to the world (terrain: {default: NAME}), "
                                   "or drive a model fitted on one kind of floor")
            ground = name[len(TERRAIN_PREFIX):]
            args.append(float(terrain == ground) if isinstance(terrain, str) else terrain.get(ground, 0.0))
            continue
        if name not in values:
            raise ControlError(f"the power model's input '{name}' is not something the NMPC can predict; "
                               f"usable inputs: {', '.join(values)}")
        args.append(values[name])
    return args


def evaluate_power(power: PowerCallable, geometry: Geometry, v: Any, w: Any, acc: Any = 0.0, alpha: Any = 0.0,
                   soc: Any = 0.9, voltage_v: Any = 12.0, terrain: str | None = None) -> np.ndarray:
    """The model's power (W) for moves given as numbers or arrays (broadcast together), on
    ``terrain`` (a model of the physics itself, :class:`TerrainAware`, takes that ground's)."""
    if terrain is not None and isinstance(power, TerrainAware):
        power = power.on_terrain(terrain)
    v, w, acc, alpha, soc, voltage_v = np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(x, float)) for x in (v, w, acc, alpha, soc, voltage_v)))
    args = power_inputs(power, v, w, acc, alpha, soc, voltage_v, geometry, terrain)
    return np.asarray(power(*(np.full_like(v, a) if np.ndim(a) == 0 else a for a in args)), float).ravel()


def evaluate_along(power: PowerCallable, geometry: Geometry, v: Any, w: Any, acc: Any, alpha: Any, soc: Any,
                   voltage_v: Any, ground: np.ndarray | None) -> np.ndarray:
    """:func:`evaluate_power` for rows each on its own terrain (``ground``: one name per row;
    None: one kind of floor)."""
    if ground is None:
        return evaluate_power(power, geometry, v, w, acc, alpha, soc, voltage_v)
    rows = np.broadcast_arrays(*(np.atleast_1d(np.asarray(x, float)) for x in (v, w, acc, alpha, soc, voltage_v)))
    out = np.empty(rows[0].shape)
    for name in np.unique(ground):
        on = ground == name
        vv, ww, aa, al, so, vo = (x[on] for x in rows)
        out[on] = evaluate_power(power, geometry, vv, ww, aa, al, so, vo, terrain=str(name))
    return out


@runtime_checkable
class TerrainAware(Protocol):
    """A power function that knows each terrain's physics itself (the simulator's truth)."""

    def on_terrain(self, name: str) -> PowerCallable: ...


def cruise_energy_per_m(power: PowerCallable, geometry: Geometry, *, v_max_mps: float = 0.2, soc: float = 0.9,
                        voltage_v: float = 12.0, terrain: str | None = None) -> float:
    """Least energy per metre (J/m) of straight, steady driving at up to ``v_max_mps`` under ``power``
    (on ``terrain``, for a model that prices the ground)."""
    v = np.linspace(0.1 * v_max_mps, v_max_mps, 64)
    return float(np.min(evaluate_power(power, geometry, v, 0.0, soc=soc, voltage_v=voltage_v, terrain=terrain) / v))


def power_leverage(power: PowerCallable, platform: RobotDescription, *, v_max_mps: float, omega_max_radps: float,
                   soc: float = 0.9, terrain: str | None = None) -> dict[str, Any]:
    """What the power term can change, from the model alone (steady moves, no acceleration).

    Returns the model's idle power, its power at top speed and turning in place at the top
    turn rate, the speed and turn rate of least energy per metre and per radian, and
    ``can_save_energy``: False when both are at the limits and a small steering correction at
    top speed (0.05 rad/s) costs under 10 % more than driving straight — then the least energy
    is the least time, and ``note`` says so with the figures. (A skid-steer base pays its tracks'
    scrub for any yaw: there the power term saves by steering less and more gently, not by
    driving slower.) ``terrain``: the ground it is judged on, for a model that prices the ground."""
    geo = platform.geometry
    volt = float(platform.battery.ocv(soc))
    n = 64
    v = np.linspace(v_max_mps / n, v_max_mps, n)
    w = np.linspace(omega_max_radps / n, omega_max_radps, n)
    zero = np.zeros(n)
    p_drive = evaluate_power(power, geo, v, zero, soc=soc, voltage_v=volt, terrain=terrain)
    p_turn = evaluate_power(power, geo, zero, w, soc=soc, voltage_v=volt, terrain=terrain)
    idle = float(evaluate_power(power, geo, 0.0, 0.0, soc=soc, voltage_v=volt, terrain=terrain)[0])
    best_v = float(v[np.argmin(p_drive / v)])
    best_w = float(w[np.argmin(p_turn / w)])
    at_limits = best_v >= 0.95 * v_max_mps and best_w >= 0.95 * omega_max_radps
    steer = float(evaluate_power(power, geo, v_max_mps, min(0.05, omega_max_radps), soc=soc, voltage_v=volt, terrain=terrain)[0])
    steer_cost = steer / float(p_drive[-1]) - 1.0
    out: dict[str, Any] = {
        "idle_w": idle, "top_speed_w": float(p_drive[-1]), "turn_in_place_w": float(p_turn[-1]),
        "least_energy_speed_mps": best_v, "least_energy_turn_radps": best_w, "steering_cost": steer_cost,
        "v_max_mps": v_max_mps, "omega_max_radps": omega_max_radps,
        "can_save_energy": not at_limits or steer_cost >= 0.1}
    if at_limits and steer_cost >= 0.1:
        out["note"] = (f"the power term can save energy by steering less: at the top speed {v_max_mps:g} m/s the "
                       f"model draws {p_drive[-1]:.2f} W straight but {steer:.2f} W with a 0.05 rad/s correction "
                       f"(+{100 * steer_cost:.0f} %), though energy per metre and per radian are least at the limits")
    elif at_limits:
        out["note"] = (f"the power term cannot save energy on this robot: the model draws {idle:.2f} W standing still, "
                       f"{p_drive[-1]:.2f} W at the top speed {v_max_mps:g} m/s and {p_turn[-1]:.2f} W turning "
                       f"in place at {omega_max_radps:g} rad/s, so energy per metre and per radian are least at "
                       "the limits — the least energy is the least time, and a heavier power term only slows the robot")
    else:
        out["note"] = (f"the power term can save energy: energy per metre is least at {best_v:.3g} m/s "
                       f"(top {v_max_mps:g}) and per radian at {best_w:.3g} rad/s (top {omega_max_radps:g}); "
                       f"the model draws {idle:.2f} W standing still, {p_drive[-1]:.2f} W at top speed, "
                       f"{p_turn[-1]:.2f} W turning in place")
    return out
