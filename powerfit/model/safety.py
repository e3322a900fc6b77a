"""Is an expression safe for a controller over its operating envelope?

Checked on the envelope (the box of the data plus a margin), with dense grid samples,
uniform random samples and an interval bound:

* **finite** — no NaN/inf anywhere sampled (catches log/sqrt of negatives);
* **bounded** — |f| stays below ``bound``;
* **finite gradients** — central differences of f are finite;
* **no pole** — no denominator (right operand of '/', base of a negative power), ``log``
  argument or ``tan`` argument's cosine changes sign or vanishes. Samples find the wide poles;
  a narrow one (``1e-9/abs(v - 0.0123)`` is below 1e-6 W everywhere but within 1e-7 of its
  pole) slips between them, so each such argument whose interval bound contains zero is also
  minimised in square over the box (scipy's bounded L-BFGS-B from the samples nearest zero):
  an argument that comes within 1e-6 of its largest sampled size of zero is a pole.

The interval bound is conservative: an argument whose interval contains zero while neither the
samples nor the minimiser come near it is reported as a note, not a failure. Shared by ``fit`` (marks front
members) and ``export`` (re-checks whatever a file claims).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from powerfit.model.expr import Node, evaluate, interval, singular_arguments, to_string

__all__ = ["SafetyReport", "check_safety", "envelope_samples"]


@dataclass(frozen=True, slots=True)
class SafetyReport:
    safe: bool
    reasons: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    pole: dict[str, float] | None = None
    max_abs: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"safe": self.safe, "reasons": self.reasons, "notes": self.notes, "pole": self.pole,
                "max_abs": self.max_abs}


def envelope_samples(envelope: dict[str, tuple[float, float]], n_random: int = 20_000,
                     n_grid: int = 20_000, seed: int = 0) -> dict[str, np.ndarray]:
    """Dense grid plus uniform random points covering the envelope box."""
    names = list(envelope)
    d = max(1, len(names))
    per = max(2, round(n_grid ** (1.0 / d)))
    axes = [np.linspace(lo, hi, per) for lo, hi in envelope.values()]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, d) if names else np.zeros((0, 0))
    rng = np.random.default_rng(seed)
    lo = np.array([v[0] for v in envelope.values()])
    hi = np.array([v[1] for v in envelope.values()])
    rand = lo + (hi - lo) * rng.random((n_random, d))
    pts = np.vstack([grid, rand])
    return {n: pts[:, i] for i, n in enumerate(names)}


def _where(env: dict[str, np.ndarray], i: int) -> dict[str, float]:
    return {n: float(v[i]) for n, v in env.items()}


def _fmt_point(p: dict[str, float]) -> str:
    return ", ".join(f"{n}={v:.4g}" for n, v in p.items())


def check_safety(node: Node, envelope: dict[str, tuple[float, float]], *, bound: float = 1e4,
                 seed: int = 0, samples: dict[str, np.ndarray] | None = None) -> SafetyReport:
    """Check ``node`` over ``envelope`` (name -> (lo, hi), physical units)."""
    env = samples if samples is not None else envelope_samples(envelope, seed=seed)
    n = len(next(iter(env.values()))) if env else 1
    reasons: list[str] = []
    notes: list[str] = []
    pole = None
    f = np.broadcast_to(evaluate(node, env), (n,))
    bad = ~np.isfinite(f)
    if bad.any():
        reasons.append(f"not finite at {int(bad.sum())} of {n} envelope samples (e.g. {_fmt_point(_where(env, int(np.argmax(bad))))})")
    max_abs = float(np.nanmax(np.abs(np.where(bad, np.nan, f)))) if (~bad).any() else float("inf")
    if max_abs > bound:
        reasons.append(f"|value| reaches {max_abs:.3g} > {bound:.3g} inside the envelope")
    for name, (lo, hi) in envelope.items():
        h = max(1e-9, 1e-6 * (hi - lo))
        up, dn = dict(env), dict(env)
        up[name], dn[name] = env[name] + h, env[name] - h
        with np.errstate(all="ignore"):
            g = (np.broadcast_to(evaluate(node, up), (n,)) - np.broadcast_to(evaluate(node, dn), (n,))) / (2 * h)
        if not np.isfinite(g).all():
            reasons.append(f"gradient in {name} is not finite inside the envelope")
    box = {k: (float(a), float(b)) for k, (a, b) in envelope.items()}
    for den, kind in singular_arguments(node):
        with np.errstate(all="ignore"):
            d = np.broadcast_to(evaluate(den, env), (n,))
        finite = np.isfinite(d)
        if not finite.any():
            continue
        dmin, dmax = float(np.nanmin(d[finite])), float(np.nanmax(d[finite]))
        i = int(np.nanargmin(np.where(finite, np.abs(d), np.inf)))
        text = to_string(den)
        if dmin < 0 < dmax or d[i] == 0:
            where = _where(env, i)
            pole = pole or where
            reasons.append(f"{kind} {text} changes sign inside the envelope: pole near {_fmt_point(where)}")
            continue
        core = _zero_core(den)
        if core is not den:                 # abs(g), sqrt(g), g^2 ... vanish exactly where g does
            c = np.broadcast_to(evaluate(core, env), (n,))
            cf = np.isfinite(c)
            if cf.any() and float(np.nanmin(c[cf])) < 0 < float(np.nanmax(c[cf])):
                j = int(np.nanargmin(np.where(cf, np.abs(c), np.inf)))
                pole = pole or _where(env, j)
                reasons.append(f"{kind} {text} vanishes where {to_string(core)} changes sign inside the envelope: "
                               f"pole near {_fmt_point(_where(env, j))}")
                continue
        lo, hi = interval(den, box)
        scale = float(np.nanmax(np.abs(d[finite])))
        if not lo <= 1e-6 * scale:          # the interval bound keeps it away from zero
            continue
        best, at = _closest_to_zero(den, box, env, np.abs(d))
        with np.errstate(all="ignore"):
            f_at = float(np.asarray(evaluate(node, {k: np.array([v]) for k, v in at.items()})).ravel()[0])
        if best <= 1e-6 * max(scale, 1e-300) or not np.isfinite(f_at) or abs(f_at) > bound:
            pole = pole or at
            reasons.append(f"{kind} {text} reaches {best:.2g} inside the envelope (largest {scale:.3g}; the "
                           f"expression is {f_at:.3g} there): pole near {_fmt_point(at)}")
        elif lo <= 0 <= hi:
            notes.append(f"interval bound of {kind} {text} includes 0 (it stays at least {best:.3g} from it)")
    return SafetyReport(not reasons, reasons, notes, pole, max_abs)


def _closest_to_zero(den: Node, box: dict[str, tuple[float, float]], env: dict[str, np.ndarray],
                     size: np.ndarray, starts: int = 4) -> tuple[float, dict[str, float]]:
    """The least |den| over ``box`` found by minimising den² from the samples nearest zero."""
    from scipy.optimize import minimize

    names = list(box)
    bounds = [box[k] for k in names]

    def sq(x: np.ndarray) -> float:
        with np.errstate(all="ignore"):
            v = float(np.asarray(evaluate(den, {k: np.array([x[j]]) for j, k in enumerate(names)})).ravel()[0])
        return v * v if np.isfinite(v) else 1e300

    order = np.argsort(np.where(np.isfinite(size), size, np.inf))[:starts]
    best, at = np.inf, _where(env, int(order[0]))
    for i in order:
        x0 = np.array([env[k][i] for k in names])
        r = minimize(sq, x0, method="L-BFGS-B", bounds=bounds, options={"ftol": 1e-30, "gtol": 1e-30, "maxiter": 200})
        val = float(np.sqrt(min(r.fun, sq(x0))))
        if val < best:
            best, at = val, {k: float(v) for k, v in zip(names, r.x if r.fun <= sq(x0) else x0, strict=True)}
    return best, at


def _zero_core(den: Node) -> Node:
    """The innermost argument whose zero makes ``den`` zero: through abs, sqrt, cbrt, square,
    negation and positive powers (``abs(v - c)`` vanishes exactly where ``v - c`` changes sign)."""
    while True:
        if den.op in ("abs", "sqrt", "cbrt", "square", "neg"):
            den = den.args[0]
        elif den.op in ("^", "pow") and den.args[1].op == "num" and den.args[1].value > 0:
            den = den.args[0]
        else:
            return den
