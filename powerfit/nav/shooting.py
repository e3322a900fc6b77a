"""Receding-horizon optimal control in CasADi: a problem, two transcriptions, one solve loop.

:class:`ShootingMPC` is built once and solved many times. The problem is given as callbacks
that build CasADi SX expressions: ``step(k, x, u, u_before, p) -> (x_next, aux)``,
``stage(k, x_next, u, u_before, p, aux) -> {name: term}``, ``terminal(x_N, x_0, p)`` and
``constraints(k, u, u_before, p) -> [(expression, lower, upper)]``, with ``p`` the parameter
vector cut into its named fields (:class:`~powerfit.nav.layout.ParamLayout`). The cost is
Σ weights[name]·term. The first ``control_horizon`` moves are free, later ones repeat the last.

Two transcriptions implement one small interface (:class:`Transcription`): the NLP's
unknowns and constraints, its bounds for a solve, its primal start, and how a solution carries
over to the next solve.

- :class:`SingleShooting` (the default): the moves are the only unknowns, the states a symbolic
  rollout (fatrop gets it as one dense stage). For the profiles' few free moves this is the
  cheapest for every solver (fast profile, fatrop compiled: a solve median of 1.2–1.7 ms against
  1.7–2.3 ms in multiple shooting, which needs more iterations from its lifted start).
- :class:`MultipleShooting` (fatrop only, for long horizons): fatrop's stage-wise layout, which
  its Riccati-based solver exploits. The unknowns are, stage by stage, the state
  z_k = [x_k, u_{k−1}] (the previous move is carried in the state so that input rates,
  acceleration limits and the power model's accelerations stay within one stage) and the move
  u_k; each stage's constraints begin with closing the gap z_{k+1} = F(z_k, u_k), then its
  limits, then (after the control horizon) u_k = u_{k−1}; z_0 is pinned by its bounds.

Warm start: the last solution and its multipliers, shifted by ``shift`` of a move — the
fraction of a move that passes between solves (the fast profile re-solves every 0.2 s with
moves of 0.4 s: half a move; shifting a whole move started Ipopt 0.2 s in the future and cost
it about half again as many iterations). Multiple shooting always shifts a whole move (from
interpolated states fatrop failed more often).

Seeding (``seed_levels``, one count per input, with ``max_step`` the largest change of each
input from one move to the next): besides the shifted previous solution, candidate move
sequences that ramp from u_prev, as fast as ``max_step`` allows, to each target on a grid of
the input box are scored on the cost plus a penalty on violated constraints, all in one
vectorised call; the solver starts from the best. A local solver warm-started only from its
last answer stays in that answer's basin (in the thesis profile, parked at v = 0 facing away
from the goal); the seeds let it leave when another basin is clearly better.

An iteration limit that ends on a feasible iterate uses it (and says so); any other failed
solve returns a stop command and its status.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, Protocol

import numpy as np

from powerfit.core.errors import ConfigError
from powerfit.nav.layout import ParamLayout, ParamView

__all__ = ["WITHDRAWN", "MultipleShooting", "Problem", "ShootingMPC", "SingleShooting", "Solution", "Solver",
           "Transcription", "check_solver"]


class Solver(StrEnum):
    ipopt = "ipopt"
    fatrop = "fatrop"


#: Solvers tried and withdrawn, with why (said when one is asked for).
WITHDRAWN = {"sqpmethod": "CasADi's SQP (qrqp or qpOASES) does not converge on this cost — with the clamped power "
                          "model's kinks it stalls on tiny steps: thesis configuration 3 timed out and configuration 4 "
                          "collided"}


def check_solver(name: str) -> Solver:
    if name in WITHDRAWN:
        raise ConfigError(f"solver {name!r}: {WITHDRAWN[name]}; choose {' or '.join(Solver)}")
    if name not in tuple(Solver):
        raise ConfigError(f"solver {name!r}: choose {' or '.join(Solver)}")
    return Solver(name)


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


@dataclass(frozen=True)
class Problem:
    """The optimal-control problem a transcription lays out (see the module docstring)."""

    layout: ParamLayout
    step: Callable[..., Any]
    stage: Callable[..., dict[str, Any]]
    weights: dict[str, float]
    horizon: int
    control_horizon: int
    lbu: np.ndarray
    ubu: np.ndarray
    terminal: Callable[..., dict[str, Any]] | None = None
    constraints: Callable[..., list[Any]] | None = None

    @property
    def nx(self) -> int:
        return self.layout.sizes()["x0"]

    @property
    def nu(self) -> int:
        return self.layout.sizes()["u_prev"]


def _add(into: dict[str, Any], terms: dict[str, Any]) -> None:
    for name, term in terms.items():
        into[name] = into[name] + term


def _move(U: Any, k: int) -> Any:
    """Move ``k`` of the free moves ``U`` (nu × Nc): after the control horizon, the last repeats."""
    return U[:, min(k, U.shape[1] - 1)]


def _scalar(aux: Any) -> Any:
    import casadi as ca

    return ca.SX(np.nan) if aux is None else ca.SX(aux)


@dataclass
class Rollout:
    """The single-shooting rollout of the free moves ``U`` (nu × Nc): the NLP of single shooting,
    the seeds' score and multiple shooting's lift."""

    U: Any
    states: list[Any]
    terms: dict[str, Any]
    first_aux: Any
    g: list[Any]
    lo: list[float]
    hi: list[float]

    @classmethod
    def of(cls, pb: Problem, P: Any, p: ParamView) -> Rollout:
        import casadi as ca

        U = ca.SX.sym("U", pb.nu, pb.control_horizon)

        def move(k: int) -> Any:
            return _move(U, k)

        x, rollout, terms = p.x0, [p.x0], {name: 0 for name in pb.weights}
        first_aux = None
        for k in range(pb.horizon):
            u, before = move(k), (p.u_prev if k == 0 else move(k - 1))
            x, aux = pb.step(k, x, u, before, p)
            if k == 0:
                first_aux = _scalar(aux)
            _add(terms, pb.stage(k, x, u, before, p, aux))
            rollout.append(x)
        if pb.terminal is not None:
            _add(terms, pb.terminal(x, p.x0, p))
        g, lo, hi = [], [], []
        if pb.constraints is not None:
            for k in range(pb.control_horizon):
                for e, lo_k, hi_k in pb.constraints(k, U[:, k], p.u_prev if k == 0 else U[:, k - 1], p):
                    g.append(e)
                    lo.append(lo_k)
                    hi.append(hi_k)
        return cls(U, rollout, terms, first_aux, g, lo, hi)

    def move(self, k: int) -> Any:
        return _move(self.U, k)


@dataclass
class NLP:
    """A transcription's nonlinear program and where its moves sit in the unknowns."""

    w: Any
    terms: dict[str, Any]
    g: Any
    lbg: np.ndarray
    ubg: np.ndarray
    lbw: np.ndarray
    ubw: np.ndarray
    u_index: np.ndarray              # the moves' positions in w
    g_blocks: list[int]              # constraints per stage
    states: Any                      # (N + 1) × nx
    first_aux: Any
    options: dict[str, Any] = field(default_factory=dict)


class Transcription(Protocol):
    """How a :class:`Problem` becomes an NLP, and how one solve's answer starts the next."""

    #: entries of ``lam_x`` per stage, for the receding-horizon shift of the multipliers
    lam_x_block: int
    #: the fraction of a move the warm start shifts by
    shift: float

    def transcribe(self, pb: Problem, P: Any, p: ParamView, ro: Rollout, solver: str) -> NLP: ...

    def bounds(self, nlp: NLP, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def start(self, moves: np.ndarray, p: np.ndarray) -> np.ndarray: ...

    def accept(self, w: np.ndarray) -> None: ...

    def reset(self) -> None:
        """Forget any start carried from the last solve (a failure, or a better seed)."""
        ...


class SingleShooting:
    """The moves are the unknowns; the states are the rollout's expressions."""

    def __init__(self, nu: int, shift: float) -> None:
        self.lam_x_block, self.shift = nu, float(np.clip(shift, 0.0, 1.0))

    def transcribe(self, pb: Problem, P: Any, p: ParamView, ro: Rollout, solver: str) -> NLP:
        import casadi as ca

        Nc, nu = pb.control_horizon, pb.nu
        w = ca.vec(ro.U)
        g = ca.vertcat(*ro.g)
        opts: dict[str, Any] = {}
        if solver == "fatrop":      # one stage, no states: the unstructured interface
            opts = {"structure_detection": "manual", "nx": [0], "nu": [w.shape[0]], "ng": [g.shape[0]], "N": 0}
        return NLP(w, ro.terms, g, np.array(ro.lo, float), np.array(ro.hi, float),
                   np.tile(pb.lbu, Nc), np.tile(pb.ubu, Nc), np.arange(nu * Nc), [len(ro.g) // Nc] * Nc,
                   ca.horzcat(*ro.states).T, ro.first_aux, opts)

    def bounds(self, nlp: NLP, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return nlp.lbw, nlp.ubw

    def start(self, moves: np.ndarray, p: np.ndarray) -> np.ndarray:
        return moves

    def accept(self, w: np.ndarray) -> None:
        pass

    def reset(self) -> None:
        pass


class MultipleShooting:
    """fatrop's stage-wise layout: states and moves stage by stage, the gaps closed by constraints."""

    def __init__(self, nx: int, nu: int) -> None:
        self.nx, self.nu = nx, nu
        self.lam_x_block, self.shift = nx + 2 * nu, 1.0
        self._guess: np.ndarray | None = None
        self._lift: Any = None

    def transcribe(self, pb: Problem, P: Any, p: ParamView, ro: Rollout, solver: str) -> NLP:
        import casadi as ca

        nx, nu, N = self.nx, self.nu, pb.horizon
        nz, totals = nx + nu, {name: 0 for name in pb.weights}
        Z = [ca.SX.sym(f"z{k}", nz) for k in range(N + 1)]
        Us = [ca.SX.sym(f"u{k}", nu) for k in range(N)]
        parts, g, lbg_l, ubg_l, eq, g_blocks = [], [], [], [], [], []
        first_aux = None
        for k in range(N):
            xk, before, u = Z[k][0:nx], Z[k][nx:], Us[k]
            x_next, aux = pb.step(k, xk, u, before, p)
            if k == 0:
                first_aux = _scalar(aux)
            _add(totals, pb.stage(k, x_next, u, before, p, aux))
            parts += [Z[k], Us[k]]
            block = [Z[k + 1] - ca.vertcat(x_next, u)]
            lo, hi, e = [0.0] * nz, [0.0] * nz, [True] * nz
            if k < pb.control_horizon:
                path = pb.constraints(k, u, before, p) if pb.constraints is not None else []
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
            g_blocks.append(len(lo))
        parts.append(Z[N])
        if pb.terminal is not None:
            _add(totals, pb.terminal(Z[N][0:nx], p.x0, p))
        w = ca.vertcat(*parts)
        stride = nz + nu
        u_index = np.concatenate([k * stride + nz + np.arange(nu) for k in range(N)])
        lbw, ubw = np.full(w.shape[0], -np.inf), np.full(w.shape[0], np.inf)
        lbw[u_index], ubw[u_index] = np.tile(pb.lbu, N), np.tile(pb.ubu, N)
        # the lift: a move sequence's rollout laid out as w (the seeds; the first guess)
        zs = [ca.vertcat(ro.states[0], p.u_prev)] + [ca.vertcat(ro.states[k + 1], ro.move(k)) for k in range(N)]
        lifted = [e for k in range(N) for e in (zs[k], ro.move(k))] + [zs[N]]
        self._lift = ca.Function("lift", [ca.vec(ro.U), P], [ca.vertcat(*lifted)])
        return NLP(w, totals, ca.vertcat(*g), np.array(lbg_l), np.array(ubg_l), lbw, ubw, u_index,
                   g_blocks, ca.horzcat(*[z[0:nx] for z in Z]).T, first_aux, {"equality": eq})

    def bounds(self, nlp: NLP, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = self.nx + self.nu                            # z_0 = [x0, u_prev], pinned by its bounds
        lbw, ubw = nlp.lbw.copy(), nlp.ubw.copy()
        lbw[:n] = ubw[:n] = p[:n]
        return lbw, ubw

    def start(self, moves: np.ndarray, p: np.ndarray) -> np.ndarray:
        if self._guess is None:
            return np.asarray(self._lift(moves, p)).ravel()
        guess = self._guess.copy()
        guess[:self.nx + self.nu] = p[:self.nx + self.nu]
        return guess

    def accept(self, w: np.ndarray) -> None:
        self._guess = _shift(w, self.nx + 2 * self.nu, self.shift)

    def reset(self) -> None:
        self._guess = None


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
    """Receding-horizon optimal control of a :class:`Problem`, built once, solved many times
    (the module docstring tells the transcriptions, the warm start and the seeds)."""

    def __init__(self, problem: Problem, *, solver: str = "ipopt", max_iter: int = 100, jit: bool = False,
                 seed_levels: tuple[int, ...] | None = None, max_step: np.ndarray | None = None,
                 shift: float = 1.0, multiple: bool = False) -> None:
        import casadi as ca

        pb = problem
        self.solver_name = check_solver(solver)
        self.layout = pb.layout
        self.nx, self.nu, self.N, self.Nc = pb.nx, pb.nu, pb.horizon, pb.control_horizon
        if multiple and solver != "fatrop":
            raise ConfigError(f"multiple shooting is for fatrop's stage-wise layout, not {solver}: use solver='fatrop', "
                              "or multiple=False")
        self.multiple = multiple and pb.control_horizon > 1          # one free move is one stage either way
        self.transcription: Transcription = (MultipleShooting(self.nx, self.nu) if self.multiple
                                             else SingleShooting(self.nu, shift))
        self.names = list(pb.weights)
        self.weights = np.array([pb.weights[n] for n in self.names], float)
        self._lbu, self._ubu = np.asarray(pb.lbu, float), np.asarray(pb.ubu, float)
        P = ca.SX.sym("P", pb.layout.size)
        p = pb.layout.view(P)
        ro = Rollout.of(pb, P, p)
        nlp = self._nlp = self.transcription.transcribe(pb, P, p, ro, solver)
        J = sum(wt * nlp.terms[n] for n, wt in zip(self.names, self.weights, strict=False) if wt != 0)
        terms = ca.vertcat(*[ca.SX(nlp.terms[n]) if isinstance(nlp.terms[n], (int, float)) else nlp.terms[n]
                             for n in self.names])
        self._terms = ca.Function("terms", [nlp.w, P], [terms, nlp.states, nlp.first_aux])
        opts = {**_base_options(solver, max_iter), **nlp.options}
        self._solver = ca.nlpsol("mpc", solver, {"x": nlp.w, "p": P, "f": J, "g": nlp.g}, opts)
        self._nw, self._ng = nlp.w.shape[0], nlp.g.shape[0]
        self._g_block = nlp.g_blocks[0] if len(set(nlp.g_blocks)) == 1 else 0
        self._targets: np.ndarray | None = None
        if seed_levels is not None:
            self._build_seeds(ro, P, seed_levels, max_step)
        if jit:               # the NLP's functions and the helpers, compiled to C once per machine
            self._compile(solver, opts)
        self.seeded = 0                       # solves that started from a seed, not the warm start
        self.reset()

    @property
    def shift(self) -> float:
        return self.transcription.shift

    def _build_seeds(self, ro: Rollout, P: Any, seed_levels: tuple[int, ...], max_step: np.ndarray | None) -> None:
        import casadi as ca

        nu, lbu, ubu = self.nu, self._lbu, self._ubu
        if len(seed_levels) != nu or min(seed_levels) < 1:
            raise ConfigError(f"seed_levels {seed_levels}: need one count >= 1 per input ({nu})")
        axes = [np.linspace(lo, hi, n) if n > 1 else np.array([(lo + hi) / 2])
                for lo, hi, n in zip(lbu, ubu, seed_levels, strict=False)]
        self._targets = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, nu)       # (K, nu)
        step_limit = np.full(nu, np.inf) if max_step is None else np.asarray(max_step, float)
        self._reach = np.cumsum(np.broadcast_to(step_limit, (self.Nc, nu)), axis=0)          # (Nc, nu)
        Jss = sum(wt * ro.terms[n] for n, wt in zip(self.names, self.weights, strict=False) if wt != 0)
        gs = ca.vertcat(*ro.g) if ro.g else ca.SX(0, 1)
        viol = ca.sum1(ca.fmax(0, gs - ca.DM(ro.hi)) + ca.fmax(0, ca.DM(ro.lo) - gs)) if ro.g else ca.SX(0)
        self._score = ca.Function("score", [ca.vec(ro.U), P], [Jss + 1e3 * viol]).map(len(self._targets) + 1)

    def _compile(self, solver: str, opts: dict[str, Any]) -> None:
        from powerfit.nav.compiled import compiled_functions, compiled_nlpsol

        self._solver = compiled_nlpsol("mpc", solver, self._solver, opts)
        holders: list[tuple[Any, str]] = [(self, "_terms")]
        if self._targets is not None:
            holders.append((self, "_score"))
        if isinstance(self.transcription, MultipleShooting):
            holders.append((self.transcription, "_lift"))
        for (owner, attr), f in zip(holders, compiled_functions("mpc_aux", [getattr(o, a) for o, a in holders]),
                                    strict=False):
            setattr(owner, attr, f)

    def reset(self) -> None:
        """Forget the warm start (the next solve starts from standing still)."""
        self._moves = np.tile(np.clip(np.zeros(self.nu), self._lbu, self._ubu), self.Nc)
        self.transcription.reset()
        self._lam_x = np.zeros(self._nw)
        self._lam_g = np.zeros(self._ng)

    def seeds(self, u_prev: np.ndarray) -> np.ndarray:
        """Candidate move sequences, (K, Nc·nu): ramps from ``u_prev`` to each grid target."""
        targets = self._targets if self._targets is not None else np.zeros((0, len(u_prev)))
        delta = targets[:, None, :] - np.asarray(u_prev, float)[None, None, :]
        ramp = np.asarray(u_prev, float) + np.clip(delta, -self._reach, self._reach)
        return np.asarray(np.clip(ramp, self._lbu, self._ubu), float).reshape(len(targets), -1)

    def _start(self, p: np.ndarray) -> np.ndarray:
        """The primal start: the warm start, or the best seed when that scores clearly better."""
        if self._targets is not None:
            cand = np.vstack([self._moves[None, :], self.seeds(p[self.nx:self.nx + self.nu])])
            score = np.asarray(self._score(cand.T, p)).ravel()
            best = int(np.argmin(np.where(np.isfinite(score), score, np.inf)))
            if best > 0 and score[best] < score[0] - 1e-9:      # another basin is better: start there, fresh
                self._moves = cand[best]
                self.transcription.reset()
                self._lam_x, self._lam_g = np.zeros_like(self._lam_x), np.zeros_like(self._lam_g)
                self.seeded += 1
        return self.transcription.start(self._moves, p)

    def _run(self, p: np.ndarray) -> tuple[bool, str, Any, np.ndarray | None]:
        """One call of the solver: (usable, status, the raw solution, its unknowns)."""
        try:
            lbw, ubw = self.transcription.bounds(self._nlp, p)
            sol = self._solver(x0=self._start(p), p=p, lbx=lbw, ubx=ubw, lbg=self._nlp.lbg, ubg=self._nlp.ubg,
                               lam_x0=self._lam_x, lam_g0=self._lam_g)
        except RuntimeError as err:
            return False, f"error: {err}", None, None
        stats = self._solver.stats()
        ok = bool(stats.get("success", False))
        status = str(stats.get("return_status", "unknown"))
        if self.solver_name == "fatrop":       # fatrop's return codes
            status = {"0": "Solve_Succeeded", "1": "Maximum_Iterations_Exceeded"}.get(status, f"fatrop status {status}")
        w = np.asarray(sol["x"]).ravel()
        gv = np.asarray(sol["g"]).ravel()
        viol = float(np.max(np.r_[gv - self._nlp.ubg, self._nlp.lbg - gv, 0.0]))
        if not ok and viol <= 1e-6 and np.all(np.isfinite(w)) and status in (
                "Maximum_Iterations_Exceeded", "Solved_To_Acceptable_Level", "Maximum_Iterations_Reached"):
            ok, status = True, f"{status} (feasible iterate used)"
        return ok, status, sol, w

    def solve(self, p: np.ndarray) -> Solution:
        """Best first move for the parameter vector ``p`` (:meth:`ParamLayout.pack`); a failure
        returns u = 0 and its status."""
        t = time.perf_counter()
        p = np.asarray(p, float)
        ok, status, sol, w = self._run(p)
        ms = (time.perf_counter() - t) * 1e3
        if not ok or w is None or not np.all(np.isfinite(w)):
            self.reset()
            return Solution(0.0, 0.0, status, False, ms, float("nan"))
        nu, u_index = self.nu, self._nlp.u_index
        u = np.clip(w[u_index], np.tile(self._lbu, len(u_index) // nu),
                    np.tile(self._ubu, len(u_index) // nu))       # interior-point slack off the bounds
        moves = u[:self.Nc * nu]
        r = self.shift
        self._moves = _shift(moves, nu, r)                      # shifted warm start, multipliers too
        self.transcription.accept(w)
        self._lam_x = _shift(np.asarray(sol["lam_x"]).ravel(), self.transcription.lam_x_block, r)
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
