"""The thesis's NMPC (section 3.6), in CasADi: local goal, predicted power, potential field.

States x, y, θ, SoC; inputs v, ω. The unicycle (thesis eq. 3.1) is integrated with RK4 and
SoC falls by P·dt/(V·capacity). Over the prediction horizon N the cost is

    J = Σ_k  w_goal·‖p_k − g‖ + w_power·P(u_k) + w_oa·a·(α_o·e^{−μ_o‖p_k − o‖²} − α_g·e^{−μ_g‖p_k − g‖²})

(thesis eq. 3.4, 3.9–3.11) with g the local goal, o the nearest lidar point and a ∈ {0, 1}
the activation flag. The first ``control_horizon`` moves are free, later ones repeat the
last. Constraints: |v|, |ω|, each wheel's speed at the present supply voltage (thesis
table 3.7) and acceleration limits. The power term takes any CasADi function whose inputs
are canonical column names (``v_mps``, ``omega_radps``, wheel speeds, accelerations,
``soc``, ``voltage_v``). The problem is built once, with parameters, and warm-started from
the shifted previous solution. An iteration limit that ends on a feasible iterate uses it
(and says so); any other failed solve returns a stop command and its status.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from powerfit import columns as C
from powerfit.errors import ConfigError, ControlError

__all__ = ["NMPCSettings", "NMPC", "Solution", "THESIS", "CONTROLLER_SMOOTH_ABS"]

#: The controller's copy of a power model replaces |x| by sqrt(x^2 + eps^2) with this eps
#: (powerfit.export.load_power_function(..., smooth_abs=...)): Ipopt needs derivatives
#: everywhere, and the difference is at most eps per |.| term (~0.02 W for fitted models).
CONTROLLER_SMOOTH_ABS = 0.01


@dataclass(frozen=True, slots=True)
class NMPCSettings:
    horizon: int = 4
    control_horizon: int = 1
    dt_s: float = 1.8
    w_goal: float = 2.0
    w_power: float = 0.001
    w_oa: float = 12.0
    alpha_obs: float = 8.0
    mu_obs: float = 15.0
    alpha_goal: float = 1.0
    mu_goal: float = 12.0
    v_max_mps: float = 0.2
    v_min_mps: float = 0.0
    omega_max_radps: float = 1.0
    accel_max_mps2: float = 0.3
    alpha_max_radps2: float = 2.0
    rk4_steps: int = 4
    solver: str = "ipopt"

    def __post_init__(self) -> None:
        if self.horizon < 1 or not 1 <= self.control_horizon <= self.horizon:
            raise ConfigError(f"horizon {self.horizon}, control horizon {self.control_horizon}: need 1 <= Nc <= N")
        if not self.dt_s > 0:
            raise ConfigError(f"dt_s = {self.dt_s}: must be > 0")
        if self.solver not in ("ipopt", "sqpmethod", "fatrop"):
            raise ConfigError(f"solver {self.solver!r}: choose ipopt, sqpmethod or fatrop")
        if not (self.v_max_mps > 0 and self.omega_max_radps > 0 and self.v_min_mps <= 0 <= self.v_max_mps):
            raise ConfigError("speed limits must satisfy v_min <= 0 < v_max and omega_max > 0")


#: The thesis profile (table 3.6, section 3.6).
THESIS = NMPCSettings()


@dataclass(frozen=True)
class Solution:
    v_mps: float
    omega_radps: float
    status: str
    success: bool
    solve_ms: float
    cost: float
    terms: dict[str, float] = field(default_factory=dict)
    predicted: np.ndarray | None = None        # (N + 1, 4) states


class NMPC:
    """Build once, solve many times (:meth:`solve`)."""

    def __init__(self, settings: NMPCSettings = THESIS, *, power: Any | None = None, wheel_radius_m: float = 0.033,
                 wheel_separation_m: float = 0.160, capacity_ah: float = 1.8) -> None:
        import casadi as ca

        s = self.s = settings
        N, Nc, dt = s.horizon, s.control_horizon, s.dt_s
        R, L = wheel_radius_m, wheel_separation_m
        U = ca.SX.sym("U", 2, Nc)
        # parameters: state (4), local goal (2), obstacle (2), active, wheel limit, voltage, previous input (2)
        P = ca.SX.sym("P", 13)
        x0, goal, obs = P[0:4], P[4:6], P[6:8]
        active, wlim, volt, u_prev = P[8], P[9], P[10], P[11:13]

        def inputs_at(k: int) -> Any:
            return U[:, min(k, Nc - 1)]

        def power_of(u: Any, u_before: Any, soc: Any) -> Any:
            if power is None:
                return 0.0
            v, w = u[0], u[1]
            values = {C.V: v, C.OMEGA: w, C.WHEEL_L: (2 * v - w * L) / (2 * R), C.WHEEL_R: (2 * v + w * L) / (2 * R),
                      C.ACC: (v - u_before[0]) / dt, C.ALPHA: (w - u_before[1]) / dt, C.SOC: soc, C.VOLTAGE: volt}
            args = []
            for i in range(power.n_in()):
                name = power.name_in(i)
                if name not in values:
                    raise ControlError(f"the power model's input '{name}' is not something the NMPC can predict; "
                                       f"usable inputs: {', '.join(values)}")
                args.append(values[name])
            return power(*args)

        def f(x: Any, u: Any, p_w: Any) -> Any:
            return ca.vertcat(u[0] * ca.cos(x[2]), u[0] * ca.sin(x[2]), u[1], -p_w / (volt * capacity_ah * 3600.0))

        x = x0
        states = [x]
        j_goal = j_power = j_oa = 0
        g_cons = []
        h = dt / s.rk4_steps
        for k in range(N):
            u = inputs_at(k)
            u_before = u_prev if k == 0 else inputs_at(k - 1)
            p_w = power_of(u, u_before, x[3])
            for _ in range(s.rk4_steps):
                k1 = f(x, u, p_w)
                k2 = f(x + h / 2 * k1, u, p_w)
                k3 = f(x + h / 2 * k2, u, p_w)
                k4 = f(x + h * k3, u, p_w)
                x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            states.append(x)
            d_goal2 = ca.sumsqr(x[0:2] - goal)
            j_goal += ca.sqrt(d_goal2 + 1e-6)
            j_power += p_w
            j_oa += active * (s.alpha_obs * ca.exp(-s.mu_obs * ca.sumsqr(x[0:2] - obs)) -
                              s.alpha_goal * ca.exp(-s.mu_goal * d_goal2))
        for k in range(Nc):
            u = U[:, k]
            before = u_prev if k == 0 else U[:, k - 1]
            g_cons += [(2 * u[0] + u[1] * L) / (2 * R) - wlim, -(2 * u[0] + u[1] * L) / (2 * R) - wlim,
                       (2 * u[0] - u[1] * L) / (2 * R) - wlim, -(2 * u[0] - u[1] * L) / (2 * R) - wlim,
                       (u[0] - before[0]) / dt - s.accel_max_mps2, (before[0] - u[0]) / dt - s.accel_max_mps2,
                       (u[1] - before[1]) / dt - s.alpha_max_radps2, (before[1] - u[1]) / dt - s.alpha_max_radps2]
        J = s.w_goal * j_goal + s.w_power * j_power + s.w_oa * j_oa
        self._terms = ca.Function("terms", [ca.vec(U), P], [j_goal, j_power, j_oa, ca.horzcat(*states).T])
        nlp = {"x": ca.vec(U), "p": P, "f": J, "g": ca.vertcat(*g_cons)}
        if s.solver == "ipopt":
            opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 100,
                    "ipopt.tol": 1e-6, "ipopt.warm_start_init_point": "yes"}
        elif s.solver == "sqpmethod":
            opts = {"print_time": False, "print_header": False, "print_iteration": False, "print_status": False,
                    "qpsol": "qrqp", "qpsol_options": {"print_iter": False, "print_header": False, "error_on_fail": False},
                    "error_on_fail": False}
        else:
            opts = {"print_time": False}
        self._solver = ca.nlpsol("nmpc", s.solver, nlp, opts)
        self._ng = len(g_cons)
        self._lbx = np.tile([s.v_min_mps, -s.omega_max_radps], Nc)
        self._ubx = np.tile([s.v_max_mps, s.omega_max_radps], Nc)
        self._guess = np.zeros(2 * Nc)
        self.uses_power = power is not None

    def solve(self, state: np.ndarray, goal: np.ndarray, *, obstacle: np.ndarray | None = None, active: bool = False,
              wheel_limit_radps: float = 6.0, voltage_v: float = 11.8, u_prev: tuple[float, float] = (0.0, 0.0),
              fail: bool = False) -> Solution:
        """Best (v, ω) now. ``fail=True`` injects a solver failure (for tests of the safe stop)."""
        obs = np.asarray(obstacle if obstacle is not None else (1e3, 1e3), float)
        p = np.concatenate([np.asarray(state, float), np.asarray(goal, float), obs,
                            [float(active), wheel_limit_radps, voltage_v], np.asarray(u_prev, float)])
        t = time.perf_counter()
        try:
            if fail:
                raise RuntimeError("injected solver failure")
            sol = self._solver(x0=self._guess, p=p, lbx=self._lbx, ubx=self._ubx, lbg=-np.inf, ubg=np.zeros(self._ng))
            stats = self._solver.stats()
            ok = bool(stats.get("success", False))
            status = str(stats.get("return_status", "unknown"))
            u = np.clip(np.asarray(sol["x"]).ravel(), self._lbx, self._ubx)   # interior-point slack off the bounds
            if not ok and status in ("Maximum_Iterations_Exceeded", "Solved_To_Acceptable_Level") \
                    and float(np.max(np.asarray(sol["g"]))) <= 1e-6 and np.all(np.isfinite(u)):
                ok, status = True, f"{status} (feasible iterate used)"
        except RuntimeError as err:
            ok, status, u = False, f"error: {err}", None
        ms = (time.perf_counter() - t) * 1e3
        if not ok or u is None or not np.all(np.isfinite(u)):
            self._guess = np.zeros_like(self._guess)
            return Solution(0.0, 0.0, status, False, ms, float("nan"))
        Nc = self.s.control_horizon
        self._guess = np.concatenate([u[2:], u[-2:]]) if Nc > 1 else u.copy()     # shifted warm start
        jg, jp, jo, xs = self._terms(u, p)
        terms = {"goal": float(jg), "power": float(jp), "obstacle": float(jo)}
        cost = self.s.w_goal * terms["goal"] + self.s.w_power * terms["power"] + self.s.w_oa * terms["obstacle"]
        return Solution(float(u[0]), float(u[1]), status, True, ms, cost, terms, np.asarray(xs))
