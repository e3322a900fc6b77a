"""The thesis's NMPC (section 3.6), in CasADi: local goal, predicted power, potential field.

States x, y, θ, SoC; inputs v, ω. The unicycle (thesis eq. 3.1) is integrated with RK4 and
SoC falls by P·dt/(V·capacity). Over the prediction horizon N the cost is

    J = Σ_k  w_goal·‖p_k − g‖ + w_power·P(u_k) + w_oa·a·(α_o·e^{−μ_o‖p_k − o‖²} − α_g·e^{−μ_g‖p_k − g‖²})
          + w_rate·‖u_k − u_{k−1}‖²

(thesis eq. 3.4, 3.9–3.11; the rate term is 0 in the thesis profile) with g the local goal,
o the nearest lidar point and a ∈ {0, 1} the activation flag. The first ``control_horizon``
moves are free, later ones repeat the last. Constraints: |v|, |ω|, each wheel's speed at the
present supply voltage (thesis table 3.7) and acceleration limits.

Modes: ``power`` is the thesis's term w_power·Σ P_k. ``energy`` minimises energy per metre of
progress by Dinkelbach's parametric form of the ratio, E/s ↦ E − λ·s with λ the least energy
per metre the power model allows in straight cruise (:func:`cruise_energy_per_m`): the term is
w_energy·(Σ P_k·dt − λ·(p_N − p_0)·ĝ), with ĝ the unit vector from the robot to the local
goal (progress measured along it does not saturate when the local goal is reached within the
horizon), so time spent on the ≈6 W idle load is paid for and progress is worth what it costs.
The term's scale is a parameter of each solve (the navigator sets it to 0, plain tracking, while
the robot makes no progress).
Without a power model both terms are 0 (``no_power``).

The power term takes any CasADi function whose inputs are canonical column names (``v_mps``,
``omega_radps``, wheel speeds, accelerations, ``soc``, ``voltage_v``). Each solve's parameters
are one vector whose fields are declared once by name (:func:`layout`); the problem is solved
by :class:`~powerfit.nav.shooting.ShootingMPC` in single or multiple shooting (that module
tells the transcriptions, the warm start and the seeds). The solver holds no robot figures of
its own: the wheel limit comes from the robot's description at the voltage each solve is given.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from enum import StrEnum
from typing import TYPE_CHECKING, Any

import numpy as np

from powerfit.core.bounds import bounded, check_bounds
from powerfit.core.errors import ConfigError, ControlError
from powerfit.core.numbers import brief
from powerfit.core.robot import RobotDescription, default_platform
from powerfit.model.power import CONTROLLER_SMOOTH_ABS, PowerFunction
from powerfit.nav.layout import ParamLayout
from powerfit.nav.powerterm import cruise_energy_per_m, model_terrains, power_inputs
from powerfit.nav.shooting import Problem, ShootingMPC, Solution, Solver, check_solver

if TYPE_CHECKING:
    import casadi

    from powerfit.core.terrain import TerrainLayer

__all__ = [
    "CONTROLLER_SMOOTH_ABS",
    "FAST",
    "MAX_HORIZON",
    "NMPC",
    "PROFILES",
    "THESIS",
    "Mode",
    "NMPCSettings",
    "Profile",
    "Shooting",
    "ShootingMPC",
    "Solution",
    "Solver",
    "guard_points",
    "layout",
    "profile",
]


#: The most moves a horizon may hold: CasADi's build grows with the square of it (measured on
#: 2 cores, the fast profile: 0.24 s at 10 moves, 7 s at 100, 28 s at 200), and a horizon of
#: 100 moves looks 40 s ahead at the fast profile's 0.4 s, past any local goal.
MAX_HORIZON = 100
#: the largest weight of a cost term, and of a potential's shape parameter: far beyond any tuning
MAX_WEIGHT = 1e6
MAX_SHAPE = 1e4

class Profile(StrEnum):
    """The NMPC's named settings (:data:`PROFILES`)."""

    thesis = "thesis"
    fast = "fast"


class Mode(StrEnum):
    """What the power term of the cost prices."""

    power = "power"        # the thesis: w·ΣP over the horizon
    energy = "energy"      # energy per metre of progress (Dinkelbach)


class Shooting(StrEnum):
    single = "single"      # the moves are the unknowns
    multiple = "multiple"  # fatrop's stage-wise layout, for long horizons


@dataclass(frozen=True, slots=True)
class NMPCSettings:
    horizon: int = 4
    control_horizon: int = 1
    dt_s: float = bounded(1.8, 0.01, 10.0, "s")
    control_period_s: float | None = bounded(None, 0.01, 10.0, "s", nullable=True)   # how long a move is driven before the next solve; None: dt_s
    w_goal: float = bounded(2.0, 0.0, MAX_WEIGHT)
    w_power: float = bounded(0.001, 0.0, MAX_WEIGHT)
    w_oa: float = bounded(12.0, 0.0, MAX_WEIGHT)
    alpha_obs: float = bounded(8.0, 0.0, MAX_SHAPE)
    mu_obs: float = bounded(15.0, 0.0, MAX_SHAPE)
    alpha_goal: float = bounded(1.0, 0.0, MAX_SHAPE)
    mu_goal: float = bounded(12.0, 0.0, MAX_SHAPE)
    w_rate: float = bounded(0.0, 0.0, MAX_WEIGHT)
    w_clear: float = bounded(0.0, 0.0, MAX_WEIGHT)    # safety guard on the nearest return per sector (0: off)
    clearance_margin_m: float = bounded(0.02, 0.0, 1.0, "m")   # the safety guard keeps the robot's radius plus this from returns
    guard_points: int = 6
    mode: Mode = Mode.power
    w_energy: float = bounded(0.02, 0.0, MAX_WEIGHT)  # per joule, energy mode
    energy_price_jpm: float | None = bounded(None, 0.0, 1e5, "J/m", nullable=True)   # λ of the energy mode; None: cruise_energy_per_m(power)
    v_max_mps: float = bounded(0.2, 0.0, 50.0, "m/s", lo_open=True)
    v_min_mps: float = bounded(0.0, -50.0, 0.0, "m/s")
    omega_max_radps: float = bounded(1.0, 0.0, 50.0, "rad/s", lo_open=True)
    accel_max_mps2: float = bounded(0.3, 0.0, 100.0, "m/s²", lo_open=True)
    alpha_max_radps2: float = bounded(2.0, 0.0, 1000.0, "rad/s²", lo_open=True)
    rk4_steps: int = 4
    solver: Solver = Solver.ipopt
    transcription: Shooting = Shooting.single   # or multiple: fatrop's stage-wise layout (long horizons)
    max_iter: int = 100
    jit: bool = False                       # compile the NLP's functions to C with gcc (cached per machine; ~2x faster solves)
    seed_levels: tuple[int, int] | None = (3, 5)   # (v, ω) grid of seeds scored before each solve; None: warm start only

    def __post_init__(self) -> None:
        check_bounds(self)
        if not 1 <= self.control_horizon <= self.horizon <= MAX_HORIZON:
            raise ConfigError(f"horizon {brief(self.horizon)}, control horizon {brief(self.control_horizon)}: "
                              f"need 1 <= Nc <= N <= {MAX_HORIZON}")
        for name, top in (("rk4_steps", 20), ("guard_points", 36), ("max_iter", 10_000)):   # (each multiplies the build)
            if not 1 <= getattr(self, name) <= top:
                raise ConfigError(f"{name} {brief(getattr(self, name))}: need 1 .. {top}")
        if self.seed_levels is not None and not (len(self.seed_levels) == 2 and all(1 <= n <= 50 for n in self.seed_levels)):
            raise ConfigError(f"seed_levels {brief(self.seed_levels)}: two counts (v, omega) in 1 .. 50, or null")
        if self.control_period_s is not None and not self.control_period_s <= self.dt_s:
            raise ConfigError(f"control_period_s = {self.control_period_s}: must be in (0, dt_s = {self.dt_s}]")
        object.__setattr__(self, "solver", check_solver(self.solver))       # the enum, from its name
        for name, enum in (("transcription", Shooting), ("mode", Mode)):
            value = getattr(self, name)
            if value not in tuple(enum):
                raise ConfigError(f"{name} {brief(value)}: choose {', '.join(enum)}")
            object.__setattr__(self, name, enum(value))
        if self.transcription is Shooting.multiple and self.solver is not Solver.fatrop:
            raise ConfigError(f"multiple shooting (--shooting multiple) is for fatrop's stage-wise layout, not {self.solver}: "
                              "use --solver fatrop, or --shooting single")


#: The thesis profile (table 3.6, section 3.6): N 4, Nc 1, dt 1.8 s.
THESIS = NMPCSettings()
#: powerfit's fast profile: ten free moves of 0.4 s (a 4 s horizon), re-solved every control
#: period (0.2 s) — the first move's acceleration limits and the power model's accelerations
#: use that period, since that is how soon the robot really changes speed — a small
#: input-rate penalty so that the motion is smooth, and the safety guard: a penalty on coming
#: closer than the robot's radius + 2 cm to the nearest lidar return in each of six sectors,
#: which the thesis's single-point potential field does not give. The horizon must be long
#: enough to turn round and make progress (π s at 1 rad/s): with 2 s (ten moves of 0.2 s) the
#: robot parked facing away from the goal, or circled in front of a hidden obstacle for
#: minutes, since within the horizon no move beat standing still.
FAST = NMPCSettings(horizon=10, control_horizon=10, dt_s=0.4, control_period_s=0.2, w_rate=0.5, w_clear=500.0,
                    rk4_steps=1)
PROFILES = {Profile.thesis: THESIS, Profile.fast: FAST}


def profile(name: Profile | str, *, mode: Mode | str = Mode.power, solver: Solver | str = Solver.ipopt,
            jit: bool = False, transcription: Shooting | str = Shooting.single) -> NMPCSettings:
    """A named profile (``thesis`` or ``fast``) in a mode, with a solver and transcription."""
    if name not in tuple(Profile):
        raise ConfigError(f"profile {name!r}: choose {', '.join(Profile)}")
    # names become their enums, or are refused with the choices, as the settings are built
    return replace(PROFILES[Profile(name)], mode=mode, solver=solver, jit=jit,  # type: ignore[arg-type]
                   transcription=transcription)  # type: ignore[arg-type]


def guard_points(scan_xy: np.ndarray, xy: np.ndarray, n: int, *, reach_m: float = 1.0) -> np.ndarray:
    """The nearest lidar return in each of ``n`` sectors around ``xy`` within ``reach_m`` (far ones dropped)."""
    if scan_xy.size == 0:
        return np.zeros((0, 2))
    rel = scan_xy - xy
    d = np.hypot(rel[:, 0], rel[:, 1])
    near = d <= reach_m
    if not near.any():
        return np.zeros((0, 2))
    rel, d, pts = rel[near], d[near], scan_xy[near]
    sector = ((np.arctan2(rel[:, 1], rel[:, 0]) + np.pi) / (2 * np.pi) * n).astype(int) % n
    order = np.lexsort((d, sector))
    first = np.r_[True, sector[order][1:] != sector[order][:-1]]
    return np.asarray(pts[order][first], float)




def layout(guard: int, terrain: int = 0) -> ParamLayout:
    """The NMPC's parameter vector: the state and the move before, the local goal, the nearest
    obstacle and the activation flag of the potential field, the wheel-speed limit at the present
    voltage and the voltage, ``guard`` guard points, the energy term's scale (0 sets it aside
    while the navigator sees no progress), and, for a model that prices the ground, each stage's
    terrain indicators (``terrain`` values a stage, horizon × terrain)."""
    fields = {"x0": 4, "u_prev": 2, "goal": 2, "obstacle": 2, "active": 1, "wheel_limit": 1, "voltage": 1,
              "guard": 2 * guard, "energy_scale": 1}
    if terrain:
        fields["terrain"] = terrain
    return ParamLayout.of(**fields)


#: where an absent obstacle or guard point is put (m): far enough that its terms vanish
FAR_M = 1e3


class NMPC:
    """The navigation controller: :class:`~powerfit.nav.shooting.ShootingMPC` with the thesis's
    cost, built once for a robot (its geometry, limits and pack) and a power model."""

    def __init__(self, settings: NMPCSettings = THESIS, *, power: PowerFunction | casadi.Function | None = None,
                 platform: RobotDescription | None = None, terrain: TerrainLayer | None = None) -> None:
        """``power``: a :class:`~powerfit.model.power.PowerFunction` (its controller's copy is
        used) or a CasADi function of canonical inputs; None: no power term. ``terrain``: the
        map's terrain, which a model with terrain inputs is fed along the horizon (at the
        positions the last solution predicted)."""
        if isinstance(power, PowerFunction):
            power = power.controller
        platform = platform if platform is not None else default_platform()
        lim = platform.limits             # the profile's limits, within the robot's
        s = self.s = replace(settings, v_max_mps=min(settings.v_max_mps, lim.v_max_mps),
                             v_min_mps=max(settings.v_min_mps, -lim.v_max_mps),
                             omega_max_radps=min(settings.omega_max_radps, lim.omega_max_radps))
        self.platform = platform
        self.terrains = model_terrains(power) if power is not None else ()
        self.terrain = terrain
        if self.terrains and terrain is None:
            raise ControlError(f"the power model takes the terrain ({', '.join(self.terrains)}), and the map has no "
                               "terrain layer: add one to the world (terrain: {default: NAME})")
        if power is not None:   # fail early, with the input's name
            import casadi as ca

            z = ca.SX.sym("z")
            power_inputs(power, z, z, z, z, z, z, platform.geometry, dict.fromkeys(self.terrains, z))
        self._last: Solution | None = None
        self._ground_here: str | None = None     # the terrain under the robot at the last solve
        self.energy_price_jpm = 0.0
        if power is not None and s.mode is Mode.energy:
            self.energy_price_jpm = s.energy_price_jpm if s.energy_price_jpm is not None else \
                cruise_energy_per_m(power, platform.geometry, v_max_mps=s.v_max_mps,
                                    terrain=terrain.classes[terrain.default] if self.terrains and terrain else None)
        self.layout = layout(s.guard_points, s.horizon * len(self.terrains))
        self.uses_power = power is not None
        self._power = power
        self._h0 = s.control_period_s if s.control_period_s is not None else s.dt_s
        h0 = self._h0
        self.mpc = ShootingMPC(self._problem(), solver=s.solver, max_iter=s.max_iter, jit=s.jit,
                               seed_levels=s.seed_levels, multiple=s.transcription is Shooting.multiple,
                               max_step=np.array([[s.accel_max_mps2 * self._interval(k), s.alpha_max_radps2 * self._interval(k)]
                                                  for k in range(s.control_horizon)]),
                               shift=h0 / s.dt_s)

    def _interval(self, k: int) -> float:
        """Time over which move k changes from the one before: the control period for the first."""
        return self._h0 if k == 0 else self.s.dt_s

    def _problem(self) -> Problem:
        """The thesis's cost, dynamics and limits as CasADi callbacks (the module docstring)."""
        import casadi as ca

        s, power, geo = self.s, self._power, self.platform.geometry
        turn_radius = geo.min_turn_radius_m          # a car's tightest turn (0: turns in place)
        capacity_ah = self.platform.battery.capacity_ah
        clearance_m = geo.robot_radius_m + s.clearance_margin_m
        dt, n_rk, n_guard, interval = s.dt_s, s.rk4_steps, s.guard_points, self._interval

        n_terrain = len(self.terrains)

        def power_of(k: int, u: Any, before: Any, soc: Any, p: Any) -> Any:
            if power is None:
                return 0.0
            h = interval(k)
            ground = {name: p.terrain[k * n_terrain + i] for i, name in enumerate(self.terrains)} if n_terrain else None
            return power(*power_inputs(power, u[0], u[1], (u[0] - before[0]) / h, (u[1] - before[1]) / h, soc,
                                        p.voltage, geo, ground))

        def f(x: Any, u: Any, p_w: Any, p: Any) -> Any:
            return ca.vertcat(u[0] * ca.cos(x[2]), u[0] * ca.sin(x[2]), u[1], -p_w / (p.voltage * capacity_ah * 3600.0))

        def step(k: int, x: Any, u: Any, before: Any, p: Any) -> tuple[Any, Any]:
            p_w = power_of(k, u, before, x[3], p)
            h = dt / n_rk
            for _ in range(n_rk):
                k1 = f(x, u, p_w, p)
                k2 = f(x + h / 2 * k1, u, p_w, p)
                k3 = f(x + h / 2 * k2, u, p_w, p)
                k4 = f(x + h * k3, u, p_w, p)
                x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            return x, p_w

        def stage(k: int, x: Any, u: Any, before: Any, p: Any, p_w: Any) -> dict[str, Any]:
            d2 = ca.sumsqr(x[0:2] - p.goal)      # on the state after the move (thesis eq. 3.4)
            oa = p.active * (s.alpha_obs * ca.exp(-s.mu_obs * ca.sumsqr(x[0:2] - p.obstacle)) -
                             s.alpha_goal * ca.exp(-s.mu_goal * d2))
            guard = 0
            for j in range(n_guard):
                d = ca.sqrt(ca.sumsqr(x[0:2] - p.guard[2 * j:2 * j + 2]) + 1e-9)
                guard += ca.fmax(0, clearance_m - d) ** 2
            return {"goal": ca.sqrt(d2 + 1e-6), "power": p_w, "energy": p.energy_scale * p_w * dt, "obstacle": oa,
                    "rate": ca.sumsqr(u - before), "guard": guard}

        def terminal(xN: Any, x0: Any, p: Any) -> dict[str, Any]:
            to_goal = p.goal - x0[0:2]
            progress = ca.dot(xN[0:2] - x0[0:2], to_goal) / ca.sqrt(ca.sumsqr(to_goal) + 1e-6)
            return {"energy": -p.energy_scale * self.energy_price_jpm * progress}

        def constraints(k: int, u: Any, before: Any, p: Any) -> list[tuple[Any, float, float]]:
            # each wheel's speed and each acceleration as a fraction of its limit, within ±1
            wl, wr = geo.wheel_speeds(u[0], u[1])
            h = interval(k)
            out = [(wr / p.wheel_limit, -1.0, 1.0), (wl / p.wheel_limit, -1.0, 1.0),
                   ((u[0] - before[0]) / (h * s.accel_max_mps2), -1.0, 1.0),
                   ((u[1] - before[1]) / (h * s.alpha_max_radps2), -1.0, 1.0)]
            if turn_radius > 0:      # a car: |ω|·R_min ≤ |v|, squared to stay smooth at v = 0
                out.append((((u[1] * turn_radius) ** 2 - u[0] ** 2) / s.v_max_mps ** 2, -ca.inf, 0.0))
            return out

        uses_power = power is not None
        weights = {"goal": s.w_goal, "power": s.w_power if uses_power and s.mode is Mode.power else 0.0,
                   "energy": s.w_energy if uses_power and s.mode is Mode.energy else 0.0, "obstacle": s.w_oa,
                   "rate": s.w_rate, "guard": s.w_clear}
        return Problem(self.layout, step, stage, weights, s.horizon, s.control_horizon,
                       np.array([s.v_min_mps, -s.omega_max_radps]), np.array([s.v_max_mps, s.omega_max_radps]),
                       terminal=terminal, constraints=constraints)

    def predicted_power(self, u: tuple[float, float], before: tuple[float, float], soc: float, voltage_v: float) -> float:
        """The power model's prediction (W) for the move u after ``before``; NaN without a model."""
        if self._power is None:
            return float("nan")
        h0 = self._h0
        args = power_inputs(self._power, u[0], u[1], (u[0] - before[0]) / h0, (u[1] - before[1]) / h0, soc, voltage_v,
                             self.platform.geometry, self._ground_here)
        return float(self._power(*args))

    def _horizon_terrain(self, state: np.ndarray) -> np.ndarray:
        """Each stage's terrain indicators (horizon × terrains, flattened): the ground under the
        positions the last solution predicted after each move, else under the robot."""
        n = self.s.horizon
        xy = np.repeat(np.asarray(state[:2], float)[None, :], n, axis=0)
        last = self._last
        if last is not None and last.predicted is not None and len(last.predicted) > 1:
            ahead = last.predicted[1:, :2]
            if np.hypot(*(ahead[0] - xy[0])) < 1.0:          # the last plan still starts near here
                xy = ahead[np.minimum(np.arange(n), len(ahead) - 1)]
        assert self.terrain is not None
        names = self.terrain.name_array(xy)
        self._ground_here = str(self.terrain.names_at(np.asarray(state[:2], float))[0])
        return np.array([[float(name == t) for t in self.terrains] for name in names]).ravel()

    def solve(self, state: np.ndarray, goal: np.ndarray, *, voltage_v: float, wheel_limit_radps: float | None = None,
              obstacle: np.ndarray | None = None, active: bool = False, u_prev: tuple[float, float] = (0.0, 0.0),
              guard: np.ndarray | None = None, energy_scale: float = 1.0) -> Solution:
        """Best (v, ω) now from ``state`` (x, y, θ, SoC) toward the local ``goal``, at the pack's
        ``voltage_v``. ``wheel_limit_radps``: each wheel's speed limit (default: the robot's at
        that voltage); ``guard``: lidar returns the safety guard keeps the robot's radius plus
        ``clearance_margin_m`` from (see :func:`guard_points`); ``energy_scale`` multiplies the
        energy mode's term (0: plain tracking)."""
        g = np.full((self.s.guard_points, 2), FAR_M)
        if guard is not None and len(guard):
            g[:min(len(guard), len(g))] = np.asarray(guard, float)[:len(g)]
        limit = wheel_limit_radps if wheel_limit_radps is not None else float(self.platform.limits.wheel_limit(voltage_v))
        values = {"x0": state, "u_prev": u_prev, "goal": goal, "obstacle": obstacle if obstacle is not None else (FAR_M, FAR_M),
                  "active": float(active), "wheel_limit": limit, "voltage": voltage_v, "guard": g,
                  "energy_scale": energy_scale}
        if self.terrains:
            values["terrain"] = self._horizon_terrain(np.asarray(state, float))
        sol = self._last = self.mpc.solve(self.layout.pack(values))
        return sol
