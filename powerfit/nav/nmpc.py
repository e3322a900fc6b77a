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
``omega_radps``, wheel speeds, accelerations, ``soc``, ``voltage_v``). The transcription is
:class:`ShootingMPC` (single shooting by default — for a few free moves the dense problem is
cheapest for every solver — or fatrop's stage-wise multiple shooting; built once with
parameters; warm-started from the shifted previous solution or a better seed). An iteration limit that ends on a feasible iterate uses it (and
says so); any other failed solve returns a stop command and its status.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Any

import numpy as np

from powerfit.core.errors import ConfigError
from powerfit.core.numbers import brief
from powerfit.core.robot import RobotDescription, default_platform
from powerfit.nav.powerterm import cruise_energy_per_m, power_inputs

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
    "profile",
]

#: The controller's copy of a power model replaces |x| by sqrt(x^2 + eps^2) with this eps
#: (powerfit.export.load_power_function(..., smooth_abs=...)): Ipopt needs derivatives
#: everywhere, and the difference is at most eps per |.| term (~0.02 W for fitted models).
CONTROLLER_SMOOTH_ABS = 0.01

#: The most moves a horizon may hold: CasADi's build grows with the square of it (measured on
#: 2 cores, the fast profile: 0.24 s at 10 moves, 7 s at 100, 28 s at 200), and a horizon of
#: 100 moves looks 40 s ahead at the fast profile's 0.4 s, past any local goal.
MAX_HORIZON = 100

class Profile(StrEnum):
    """The NMPC's named settings (:data:`PROFILES`)."""

    thesis = "thesis"
    fast = "fast"


class Mode(StrEnum):
    """What the power term of the cost prices."""

    power = "power"        # the thesis: w·ΣP over the horizon
    energy = "energy"      # energy per metre of progress (Dinkelbach)


class Solver(StrEnum):
    ipopt = "ipopt"
    fatrop = "fatrop"


class Shooting(StrEnum):
    single = "single"      # the moves are the unknowns
    multiple = "multiple"  # fatrop's stage-wise layout, for long horizons


#: Solvers tried and withdrawn, with why (said when one is asked for).
WITHDRAWN = {"sqpmethod": "CasADi's SQP (qrqp or qpOASES) does not converge on this cost — with the clamped power "
                          "model's kinks it stalls on tiny steps: thesis configuration 3 timed out and configuration 4 "
                          "collided"}


def _check_solver(name: str) -> None:
    if name in WITHDRAWN:
        raise ConfigError(f"solver {name!r}: {WITHDRAWN[name]}; choose {' or '.join(Solver)}")
    if name not in tuple(Solver):
        raise ConfigError(f"solver {name!r}: choose {' or '.join(Solver)}")


@dataclass(frozen=True, slots=True)
class NMPCSettings:
    horizon: int = 4
    control_horizon: int = 1
    dt_s: float = 1.8
    control_period_s: float | None = None   # how long a move is driven before the next solve; None: dt_s
    w_goal: float = 2.0
    w_power: float = 0.001
    w_oa: float = 12.0
    alpha_obs: float = 8.0
    mu_obs: float = 15.0
    alpha_goal: float = 1.0
    mu_goal: float = 12.0
    w_rate: float = 0.0
    w_clear: float = 0.0                    # safety guard on the nearest return per sector (0: off)
    clearance_margin_m: float = 0.02        # the safety guard keeps the robot's radius plus this from returns
    guard_points: int = 6
    mode: str = "power"
    w_energy: float = 0.02                  # per joule, energy mode
    energy_price_jpm: float | None = None   # λ of the energy mode; None: cruise_energy_per_m(power)
    v_max_mps: float = 0.2
    v_min_mps: float = 0.0
    omega_max_radps: float = 1.0
    accel_max_mps2: float = 0.3
    alpha_max_radps2: float = 2.0
    rk4_steps: int = 4
    solver: str = "ipopt"
    transcription: str = "single"           # or "multiple": fatrop's stage-wise layout (long horizons)
    max_iter: int = 100
    jit: bool = False                       # compile the NLP's functions to C with gcc (cached per machine; ~2x faster solves)
    seed_levels: tuple[int, int] | None = (3, 5)   # (v, ω) grid of seeds scored before each solve; None: warm start only

    def __post_init__(self) -> None:
        if not 1 <= self.control_horizon <= self.horizon <= MAX_HORIZON:
            raise ConfigError(f"horizon {brief(self.horizon)}, control horizon {brief(self.control_horizon)}: "
                              f"need 1 <= Nc <= N <= {MAX_HORIZON}")
        for name, top in (("rk4_steps", 20), ("guard_points", 36), ("max_iter", 10_000)):   # (each multiplies the build)
            if not 1 <= getattr(self, name) <= top:
                raise ConfigError(f"{name} {brief(getattr(self, name))}: need 1 .. {top}")
        if self.seed_levels is not None and not (len(self.seed_levels) == 2 and all(1 <= n <= 50 for n in self.seed_levels)):
            raise ConfigError(f"seed_levels {brief(self.seed_levels)}: two counts (v, omega) in 1 .. 50, or null")
        if not self.dt_s > 0:
            raise ConfigError(f"dt_s = {self.dt_s}: must be > 0")
        if self.control_period_s is not None and not 0 < self.control_period_s <= self.dt_s:
            raise ConfigError(f"control_period_s = {self.control_period_s}: must be in (0, dt_s = {self.dt_s}]")
        _check_solver(self.solver)
        if self.transcription not in tuple(Shooting):
            raise ConfigError(f"transcription {self.transcription!r}: choose {', '.join(Shooting)}")
        if self.transcription == "multiple" and self.solver != "fatrop":
            raise ConfigError(f"multiple shooting (--shooting multiple) is for fatrop's stage-wise layout, not {self.solver}: "
                              "use --solver fatrop, or --shooting single")
        if self.mode not in tuple(Mode):
            raise ConfigError(f"mode {self.mode!r}: choose {', '.join(Mode)}")
        if not (self.v_max_mps > 0 and self.omega_max_radps > 0 and self.v_min_mps <= 0 <= self.v_max_mps):
            raise ConfigError("speed limits must satisfy v_min <= 0 < v_max and omega_max > 0")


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


def profile(name: str, *, mode: str = "power", solver: str = "ipopt", jit: bool = False,
            transcription: str = "single") -> NMPCSettings:
    """A named profile (``thesis`` or ``fast``) in a mode, with a solver and transcription."""
    if name not in tuple(Profile):
        raise ConfigError(f"profile {name!r}: choose {', '.join(Profile)}")
    return replace(PROFILES[Profile(name)], mode=mode, solver=solver, jit=jit, transcription=transcription)


@dataclass(frozen=True)
class Solution:
    v_mps: float
    omega_radps: float
    status: str
    success: bool
    solve_ms: float
    cost: float
    terms: dict[str, float] = field(default_factory=dict)
    predicted: np.ndarray | None = None        # (N + 1, nx) states
    inputs: np.ndarray | None = None           # (Nc, nu) free moves
    first_aux: float = float("nan")            # what ``step`` carried for the first move (NMPC: its predicted power, W)


def _base_options(name: str, max_iter: int) -> dict[str, Any]:
    if name == "ipopt":
        # Warm start from the shifted primal-dual solution, so a small initial barrier and small
        # pushes off the bounds; the constraints are linear in the moves (single shooting), so
        # second-order corrections of the line search cannot help and are off (a quarter of the time).
        return {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": max_iter,
                "ipopt.tol": 1e-6, "ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-5,
                "ipopt.warm_start_bound_push": 1e-6, "ipopt.warm_start_mult_bound_push": 1e-6,
                "ipopt.warm_start_slack_bound_push": 1e-6, "ipopt.warm_start_slack_bound_frac": 1e-6,
                "ipopt.warm_start_bound_frac": 1e-6, "ipopt.max_soc": 0}
    # fatrop does not take the multipliers of a warm start; a small initial barrier still halves its
    # iterations from the shifted primal start (41 -> 22 in the fast profile), and a tolerance of
    # 1e-5 cuts them to 14 (the moves agree with 1e-6's to 5e-4)
    return {"print_time": False, "structure_detection": "auto", "fatrop.print_level": 0, "fatrop.max_iter": max_iter,
            "fatrop.tol": 1e-5, "fatrop.mu_init": 1e-5}


class ShootingMPC:
    """Receding-horizon optimal control, built once, solved many times.

    ``step(k, x, u, u_before, p) -> (x_next, aux)`` and ``stage(k, x_next, u, u_before, p, aux) ->
    {name: term}`` build CasADi SX expressions (``aux`` carries what both need, such as the
    predicted power, so it is built once; a solution reports the first move's as ``first_aux``);
    ``terminal(x_N, x_0, p)`` adds named terms on the
    last state. The cost is Σ weights[name]·term. ``constraints(k, u, u_before, p)`` lists
    ``(expression, lower, upper)`` for each free move, the bounds numbers (two-sided bounds give
    Ipopt one slack where two one-sided constraints gave it two; scale a parameter-dependent
    limit into the expression). The parameter vector is
    [x0 (nx), u_prev (nu), extra (n_extra)]. The first ``control_horizon`` moves are free,
    later ones repeat the last.

    Transcription: *single shooting* by default (the moves are the only unknowns, the states are
    a symbolic rollout; fatrop gets it as one dense stage). For the profiles' few free moves this
    is the cheapest for every solver (fast profile, fatrop compiled: a solve median of 1.2–1.7 ms
    against 1.7–2.3 ms in multiple shooting, which needs more iterations from its lifted start).
    ``multiple=True`` (fatrop only, for long
    horizons) gives fatrop *multiple shooting* in its stage-wise layout, which its Riccati-based
    solver exploits: the unknowns are, stage by stage, the
    state z_k = [x_k, u_{k−1}] (the previous move is carried in the state so that input rates,
    acceleration limits and the power model's accelerations stay within one stage) and the move
    u_k; each stage's constraints begin with closing the gap z_{k+1} = F(z_k, u_k), then its
    limits, then (after the control horizon) u_k = u_{k−1}; z_0 is pinned by its bounds.

    Warm start: the last solution and its multipliers, shifted by ``shift`` of a move — the
    fraction of a move that passes between solves (the fast profile re-solves every 0.2 s with
    moves of 0.4 s: half a move; shifting a whole move started Ipopt 0.2 s in the future and
    cost it about half again as many iterations). fatrop's multiple-shooting start always shifts
    a whole move (from interpolated states it failed more often).

    Seeding (``seed_levels``, one count per input, with ``max_step`` the largest change of each
    input from one move to the next): besides the shifted previous solution, candidate move
    sequences that ramp from u_prev, as fast as ``max_step`` allows, to each target on a grid
    of the input box are scored on the cost plus a penalty on violated constraints, all in one
    vectorised call; the solver starts from the best. A local solver warm-started only from its
    last answer stays in that answer's basin (in the thesis profile, parked at v = 0 facing
    away from the goal); the seeds let it leave when another basin is clearly better.
    """

    def __init__(self, nx: int, nu: int, n_extra: int, step: Callable[..., Any], stage: Callable[..., dict[str, Any]],
                 weights: dict[str, float], *, horizon: int, control_horizon: int, lbu: np.ndarray, ubu: np.ndarray,
                 terminal: Callable[..., dict[str, Any]] | None = None,
                 constraints: Callable[..., list[Any]] | None = None, solver: str = "ipopt", max_iter: int = 100,
                 jit: bool = False, seed_levels: tuple[int, ...] | None = None,
                 max_step: np.ndarray | None = None, shift: float = 1.0, multiple: bool = False) -> None:
        import casadi as ca

        _check_solver(solver)
        self.nx, self.nu, self.N, self.Nc = nx, nu, horizon, control_horizon
        self.solver_name = solver
        if multiple and solver != "fatrop":
            raise ConfigError(f"multiple shooting is for fatrop's stage-wise layout, not {solver}: use solver='fatrop', "
                              "or multiple=False")
        self.multiple = multiple and control_horizon > 1          # one free move is one stage either way
        # the fraction of a move that passes between solves (fatrop fails more from interpolated states)
        self.shift = 1.0 if self.multiple else float(np.clip(shift, 0.0, 1.0))
        self.names = list(weights)
        self.weights = np.array([weights[n] for n in self.names], float)
        lbu, ubu = np.asarray(lbu, float), np.asarray(ubu, float)
        self._lbu, self._ubu = lbu, ubu
        P = ca.SX.sym("P", nx + nu + n_extra)
        x0, u_prev = P[0:nx], P[nx:nx + nu]

        def add(into: dict[str, Any], terms: dict[str, Any]) -> None:
            for name, term in terms.items():
                into[name] = into[name] + term

        # the single-shooting rollout of the free moves: the NLP, or the seeds' lift for multiple shooting
        U = ca.SX.sym("U", nu, control_horizon)

        def move(k: int) -> Any:
            return U[:, min(k, control_horizon - 1)]

        def scalar(aux: Any) -> Any:
            return ca.SX(np.nan) if aux is None else ca.SX(aux)

        x, rollout, ss_terms = x0, [x0], {name: 0 for name in weights}
        for k in range(horizon):
            u, before = move(k), (u_prev if k == 0 else move(k - 1))
            x, aux = step(k, x, u, before, P)
            if k == 0:
                first_aux = scalar(aux)
            add(ss_terms, stage(k, x, u, before, P, aux))
            rollout.append(x)
        if terminal is not None:
            add(ss_terms, terminal(x, x0, P))
        ss_g, ss_lo, ss_hi = [], [], []
        if constraints is not None:
            for k in range(control_horizon):
                for e, lo, hi in constraints(k, U[:, k], u_prev if k == 0 else U[:, k - 1], P):
                    ss_g.append(e)
                    ss_lo.append(lo)
                    ss_hi.append(hi)
        n_path = len(ss_g) // control_horizon

        if not self.multiple:
            w, totals, g = ca.vec(U), ss_terms, ss_g
            states = ca.horzcat(*rollout).T
            lbg, ubg = np.array(ss_lo, float), np.array(ss_hi, float)
            self._lbw, self._ubw = np.tile(lbu, control_horizon), np.tile(ubu, control_horizon)
            self._u_index = np.arange(nu * control_horizon)
            self._g_blocks = [n_path] * control_horizon
        else:
            nz, totals = nx + nu, {name: 0 for name in weights}
            Z = [ca.SX.sym(f"z{k}", nz) for k in range(horizon + 1)]
            Us = [ca.SX.sym(f"u{k}", nu) for k in range(horizon)]
            parts, g, lbg_l, ubg_l, eq, self._g_blocks = [], [], [], [], [], []
            for k in range(horizon):
                xk, before, u = Z[k][0:nx], Z[k][nx:], Us[k]
                x_next, aux = step(k, xk, u, before, P)
                if k == 0:
                    first_aux = scalar(aux)
                add(totals, stage(k, x_next, u, before, P, aux))
                parts += [Z[k], Us[k]]
                block = [Z[k + 1] - ca.vertcat(x_next, u)]
                lo, hi, e = [0.0] * nz, [0.0] * nz, [True] * nz
                if k < control_horizon:
                    path = constraints(k, u, before, P) if constraints is not None else []
                    block += [c[0] for c in path]
                    lo, hi = lo + [c[1] for c in path], hi + [c[2] for c in path]
                    e = e + [c[1] == c[2] for c in path]
                else:
                    block.append(u - before)
                    lo, hi, e = lo + [0.0] * nu, hi + [0.0] * nu, e + [True] * nu
                g += block
                lbg_l += lo
                ubg_l += hi
                eq += e
                self._g_blocks.append(len(lo))
            parts.append(Z[horizon])
            if terminal is not None:
                add(totals, terminal(Z[horizon][0:nx], x0, P))
            w = ca.vertcat(*parts)
            g = [ca.vertcat(*g)]
            lbg, ubg = np.array(lbg_l), np.array(ubg_l)
            states = ca.horzcat(*[z[0:nx] for z in Z]).T
            stride = nz + nu
            self._u_index = np.concatenate([k * stride + nz + np.arange(nu) for k in range(horizon)])
            self._lbw, self._ubw = np.full(w.shape[0], -np.inf), np.full(w.shape[0], np.inf)
            self._lbw[self._u_index], self._ubw[self._u_index] = np.tile(lbu, horizon), np.tile(ubu, horizon)
            # the lift: a move sequence's rollout laid out as w (the seeds; the first guess)
            zs = [ca.vertcat(rollout[0], u_prev)] + [ca.vertcat(rollout[k + 1], move(k)) for k in range(horizon)]
            lifted = [e for k in range(horizon) for e in (zs[k], move(k))] + [zs[horizon]]
            self._lift = ca.Function("lift", [ca.vec(U), P], [ca.vertcat(*lifted)])
        J = sum(wt * totals[n] for n, wt in zip(self.names, self.weights, strict=False) if wt != 0)
        terms = ca.vertcat(*[ca.SX(totals[n]) if isinstance(totals[n], (int, float)) else totals[n] for n in self.names])
        self._terms = ca.Function("terms", [w, P], [terms, states, first_aux])
        gx = ca.vertcat(*g)
        self._lbg, self._ubg = lbg, ubg
        nlp = {"x": w, "p": P, "f": J, "g": gx}
        opts = _base_options(solver, max_iter)
        if self.multiple:
            opts["equality"] = eq
        elif solver == "fatrop":      # one stage, no states: the unstructured interface
            opts.update({"structure_detection": "manual", "nx": [0], "nu": [w.shape[0]], "ng": [gx.shape[0]], "N": 0})
        self._solver = ca.nlpsol("mpc", solver, nlp, opts)
        self._nw, self._ng = w.shape[0], gx.shape[0]
        self._g_block = self._g_blocks[0] if len(set(self._g_blocks)) == 1 else 0
        self._targets: np.ndarray | None = None
        if seed_levels is not None:
            if len(seed_levels) != nu or min(seed_levels) < 1:
                raise ConfigError(f"seed_levels {seed_levels}: need one count >= 1 per input ({nu})")
            axes = [np.linspace(lo, hi, n) if n > 1 else np.array([(lo + hi) / 2])
                    for lo, hi, n in zip(lbu, ubu, seed_levels, strict=False)]
            self._targets = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, nu)       # (K, nu)
            step_limit = np.full(nu, np.inf) if max_step is None else np.asarray(max_step, float)
            self._reach = np.cumsum(np.broadcast_to(step_limit, (control_horizon, nu)), axis=0)   # (Nc, nu)
            Jss = sum(wt * ss_terms[n] for n, wt in zip(self.names, self.weights, strict=False) if wt != 0)
            gs = ca.vertcat(*ss_g) if ss_g else ca.SX(0, 1)
            viol = ca.sum1(ca.fmax(0, gs - ca.DM(ss_hi)) + ca.fmax(0, ca.DM(ss_lo) - gs)) if ss_g else ca.SX(0)
            self._score = ca.Function("score", [ca.vec(U), P], [Jss + 1e3 * viol]).map(len(self._targets) + 1)
        if jit:               # the NLP's functions and the helpers, compiled to C once per machine
            from powerfit.nav.compiled import compiled_functions, compiled_nlpsol

            self._solver = compiled_nlpsol("mpc", solver, self._solver, opts)
            names = ["_terms"] + (["_score"] if self._targets is not None else []) + (["_lift"] if self.multiple else [])
            for attr, f in zip(names, compiled_functions("mpc_aux", [getattr(self, a) for a in names]), strict=False):
                setattr(self, attr, f)
        self.seeded = 0                       # solves that started from a seed, not the warm start
        self.reset()

    def reset(self) -> None:
        """Forget the warm start (the next solve starts from standing still)."""
        self._moves = np.tile(np.clip(np.zeros(self.nu), self._lbu, self._ubu), self.Nc)
        self._guess: np.ndarray | None = None
        self._lam_x = np.zeros(self._nw)
        self._lam_g = np.zeros(self._ng)

    def seeds(self, u_prev: np.ndarray) -> np.ndarray:
        """Candidate move sequences, (K, Nc·nu): ramps from ``u_prev`` to each grid target."""
        targets = self._targets if self._targets is not None else np.zeros((0, len(u_prev)))
        delta = targets[:, None, :] - np.asarray(u_prev, float)[None, None, :]
        ramp = np.asarray(u_prev, float) + np.clip(delta, -self._reach, self._reach)
        return np.clip(ramp, self._lbu, self._ubu).reshape(len(targets), -1)

    def _start(self, p: np.ndarray) -> np.ndarray:
        """The primal start: the warm start, or the best seed when that scores clearly better."""
        if self._targets is not None:
            cand = np.vstack([self._moves[None, :], self.seeds(p[self.nx:self.nx + self.nu])])
            score = np.asarray(self._score(cand.T, p)).ravel()
            best = int(np.argmin(np.where(np.isfinite(score), score, np.inf)))
            if best > 0 and score[best] < score[0] - 1e-9:      # another basin is better: start there, fresh
                self._moves, self._guess = cand[best], None
                self._lam_x, self._lam_g = np.zeros_like(self._lam_x), np.zeros_like(self._lam_g)
                self.seeded += 1
        if not self.multiple:
            return self._moves
        if self._guess is None:
            return np.asarray(self._lift(self._moves, p)).ravel()
        guess = self._guess.copy()
        guess[:self.nx + self.nu] = p[:self.nx + self.nu]
        return guess

    def solve(self, p: np.ndarray) -> Solution:
        """Best first move for the parameters ``p``; a failure returns u = 0 and its status."""
        t = time.perf_counter()
        p = np.asarray(p, float)
        try:
            lbw, ubw = self._lbw, self._ubw
            if self.multiple:                       # z_0 = [x0, u_prev], pinned by its bounds
                lbw, ubw = lbw.copy(), ubw.copy()
                lbw[:self.nx + self.nu] = ubw[:self.nx + self.nu] = p[:self.nx + self.nu]
            sol = self._solver(x0=self._start(p), p=p, lbx=lbw, ubx=ubw, lbg=self._lbg, ubg=self._ubg,
                               lam_x0=self._lam_x, lam_g0=self._lam_g)
            stats = self._solver.stats()
            ok = bool(stats.get("success", False))
            status = str(stats.get("return_status", "unknown"))
            if self.solver_name == "fatrop":       # fatrop's return codes
                status = {"0": "Solve_Succeeded", "1": "Maximum_Iterations_Exceeded"}.get(status, f"fatrop status {status}")
            w = np.asarray(sol["x"]).ravel()
            gv = np.asarray(sol["g"]).ravel()
            viol = float(np.max(np.r_[gv - self._ubg, self._lbg - gv, 0.0]))
            if not ok and viol <= 1e-6 and np.all(np.isfinite(w)) and status in (
                    "Maximum_Iterations_Exceeded", "Solved_To_Acceptable_Level", "Maximum_Iterations_Reached"):
                ok, status = True, f"{status} (feasible iterate used)"
        except RuntimeError as err:
            ok, status, w = False, f"error: {err}", None
        ms = (time.perf_counter() - t) * 1e3
        if not ok or w is None or not np.all(np.isfinite(w)):
            self.reset()
            return Solution(0.0, 0.0, status, False, ms, float("nan"))
        nu = self.nu
        u = np.clip(w[self._u_index], np.tile(self._lbu, len(self._u_index) // nu),
                    np.tile(self._ubu, len(self._u_index) // nu))       # interior-point slack off the bounds
        moves = u[:self.Nc * nu]
        r = self.shift
        self._moves = _shift(moves, nu, r)                      # shifted warm start, multipliers too
        if self.multiple:
            self._guess = _shift(w, self.nx + 2 * nu, r)
        self._lam_x = _shift(np.asarray(sol["lam_x"]).ravel(), self.nx + 2 * nu if self.multiple else nu, r)
        lam_g = np.asarray(sol["lam_g"]).ravel()
        # the constraint multipliers shift stage by stage when every stage has as many constraints
        self._lam_g = _shift(lam_g, self._g_block, r) if self._g_block else np.zeros_like(lam_g)
        terms, xs, aux0 = self._terms(w, p)
        terms = np.asarray(terms).ravel()
        named = {n: float(v) for n, v in zip(self.names, terms, strict=False)}
        return Solution(float(moves[0]), float(moves[1]) if nu > 1 else 0.0, status, True, ms,
                        float(self.weights @ terms), named, np.asarray(xs), moves.reshape(-1, nu), float(aux0))


def _shift(z: np.ndarray, block: int, fraction: float = 1.0) -> np.ndarray:
    """The receding horizon's shift by ``fraction`` of a move: 1 drops the first ``block`` entries
    and repeats the last ``block``; less interpolates between the sequence and its full shift."""
    full = np.concatenate([z[block:], z[-block:]]) if block and z.size > block else z.copy()
    return full if fraction >= 1.0 else (1.0 - fraction) * z + fraction * full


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
    return pts[order][first]


class NMPC:
    """The navigation controller: :class:`ShootingMPC` with the thesis's cost, built once."""

    def __init__(self, settings: NMPCSettings = THESIS, *, power: Any | None = None,
                 platform: RobotDescription | None = None) -> None:
        import casadi as ca

        platform = platform if platform is not None else default_platform()
        lim = platform.limits             # the profile's limits, within the robot's
        s = self.s = replace(settings, v_max_mps=min(settings.v_max_mps, lim.v_max_mps),
                             v_min_mps=max(settings.v_min_mps, -lim.v_max_mps),
                             omega_max_radps=min(settings.omega_max_radps, lim.omega_max_radps))
        self.platform = platform
        geo, capacity_ah = platform.geometry, platform.battery.capacity_ah
        clearance_m = geo.robot_radius_m + s.clearance_margin_m
        dt = s.dt_s
        if power is not None:   # fail early, with the input's name
            z = ca.SX.sym("z")
            power_inputs(power, z, z, z, z, z, z, geo)
        self.energy_price_jpm = 0.0
        if power is not None and s.mode == "energy":
            self.energy_price_jpm = s.energy_price_jpm if s.energy_price_jpm is not None else \
                cruise_energy_per_m(power, geo, v_max_mps=s.v_max_mps)
        # extra parameters: local goal (2), obstacle (2), active, wheel limit, voltage, guard points (2 each),
        # the energy term's scale (1; 0 sets it aside while the navigator sees no progress)
        GOAL, OBS, ACTIVE, WLIM, VOLT = slice(6, 8), slice(8, 10), 10, 11, 12
        G0, n_guard = 13, s.guard_points
        ESCALE = G0 + 2 * n_guard

        h0 = s.control_period_s if s.control_period_s is not None else dt

        def interval(k: int) -> float:
            """Time over which move k changes from the one before: the control period for the first."""
            return h0 if k == 0 else dt

        def power_of(k: int, u: Any, before: Any, soc: Any, p: Any) -> Any:
            if power is None:
                return 0.0
            h = interval(k)
            return power(*power_inputs(power, u[0], u[1], (u[0] - before[0]) / h, (u[1] - before[1]) / h, soc,
                                        p[VOLT], geo))

        def f(x: Any, u: Any, p_w: Any, p: Any) -> Any:
            return ca.vertcat(u[0] * ca.cos(x[2]), u[0] * ca.sin(x[2]), u[1], -p_w / (p[VOLT] * capacity_ah * 3600.0))

        n_rk = s.rk4_steps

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
            d2 = ca.sumsqr(x[0:2] - p[GOAL])      # on the state after the move (thesis eq. 3.4)
            oa = p[ACTIVE] * (s.alpha_obs * ca.exp(-s.mu_obs * ca.sumsqr(x[0:2] - p[OBS])) -
                              s.alpha_goal * ca.exp(-s.mu_goal * d2))
            guard = 0
            for j in range(n_guard):
                d = ca.sqrt(ca.sumsqr(x[0:2] - p[G0 + 2 * j:G0 + 2 * j + 2]) + 1e-9)
                guard += ca.fmax(0, clearance_m - d) ** 2
            return {"goal": ca.sqrt(d2 + 1e-6), "power": p_w, "energy": p[ESCALE] * p_w * dt, "obstacle": oa,
                    "rate": ca.sumsqr(u - before), "guard": guard}

        def terminal(xN: Any, x0: Any, p: Any) -> dict[str, Any]:
            to_goal = p[GOAL] - x0[0:2]
            progress = ca.dot(xN[0:2] - x0[0:2], to_goal) / ca.sqrt(ca.sumsqr(to_goal) + 1e-6)
            return {"energy": -p[ESCALE] * self.energy_price_jpm * progress}

        def constraints(k: int, u: Any, before: Any, p: Any) -> list[tuple[Any, float, float]]:
            # each wheel's speed and each acceleration as a fraction of its limit, within ±1
            wl, wr = geo.wheel_speeds(u[0], u[1])
            h = interval(k)
            return [(wr / p[WLIM], -1.0, 1.0), (wl / p[WLIM], -1.0, 1.0),
                    ((u[0] - before[0]) / (h * s.accel_max_mps2), -1.0, 1.0),
                    ((u[1] - before[1]) / (h * s.alpha_max_radps2), -1.0, 1.0)]

        uses_power = power is not None
        weights = {"goal": s.w_goal, "power": s.w_power if uses_power and s.mode == "power" else 0.0,
                   "energy": s.w_energy if uses_power and s.mode == "energy" else 0.0, "obstacle": s.w_oa,
                   "rate": s.w_rate, "guard": s.w_clear}
        self.mpc = ShootingMPC(4, 2, 8 + 2 * n_guard, step, stage, weights, horizon=s.horizon,
                               control_horizon=s.control_horizon, lbu=np.array([s.v_min_mps, -s.omega_max_radps]),
                               ubu=np.array([s.v_max_mps, s.omega_max_radps]), terminal=terminal,
                               constraints=constraints, solver=s.solver, max_iter=s.max_iter, jit=s.jit,
                               seed_levels=s.seed_levels, multiple=s.transcription == "multiple",
                               max_step=np.array([[s.accel_max_mps2 * interval(k), s.alpha_max_radps2 * interval(k)]
                                                  for k in range(s.control_horizon)]),
                               shift=h0 / dt)
        self.uses_power = uses_power
        self._power = power
        self._h0 = h0

    def predicted_power(self, u: tuple[float, float], before: tuple[float, float], soc: float, voltage_v: float) -> float:
        """The power model's prediction (W) for the move u after ``before``; NaN without a model."""
        if self._power is None:
            return float("nan")
        h0 = self._h0
        args = power_inputs(self._power, u[0], u[1], (u[0] - before[0]) / h0, (u[1] - before[1]) / h0, soc, voltage_v,
                             self.platform.geometry)
        return float(self._power(*args))

    def solve(self, state: np.ndarray, goal: np.ndarray, *, obstacle: np.ndarray | None = None, active: bool = False,
              wheel_limit_radps: float = 6.0, voltage_v: float = 11.8, u_prev: tuple[float, float] = (0.0, 0.0),
              guard: np.ndarray | None = None, energy_scale: float = 1.0) -> Solution:
        """Best (v, ω) now. ``guard``: lidar returns the safety guard keeps the robot's radius plus ``clearance_margin_m`` from
        (see :func:`guard_points`); ``energy_scale`` multiplies the energy mode's term (0: plain tracking)."""
        obs = np.asarray(obstacle if obstacle is not None else (1e3, 1e3), float)
        g = np.full((self.s.guard_points, 2), 1e3)
        if guard is not None and len(guard):
            g[:min(len(guard), len(g))] = np.asarray(guard, float)[:len(g)]
        p = np.concatenate([np.asarray(state, float), np.asarray(u_prev, float), np.asarray(goal, float), obs,
                            [float(active), wheel_limit_radps, voltage_v], g.ravel(), [energy_scale]])
        return self.mpc.solve(p)
