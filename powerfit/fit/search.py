"""``fit_model``: table in, model document out (the Eureqa workflow, offline).

1. pick target and features, drop non-finite rows (counted), take the table's split and
   min–max scaler (or compute them, seeded);
2. fit the baselines, the linear ones first, within ``BASELINE_SHARE`` of ``time_limit_s`` (their
   time counts against it);
3. search in chunks: after each chunk the engine's current Pareto front is reported to
   ``on_chunk``; Ctrl-C ends the search and keeps the front of the last finished chunk;
4. for every front member: re-fit its constants in float64, fold the normalisation in
   (physical units), score it on train and validation rows, time it, check its safety over
   the envelope;
5. select (see :func:`select`).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import functools
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from enum import Enum
from typing import Any

import numpy as np
import pandas as pd

from powerfit.core import columns as C
from powerfit.core.choices import Normalize
from powerfit.core.errors import ConfigError, FitError
from powerfit.core.signals import StopFlag
from powerfit.core.table import Split, Table, assign_split
from powerfit.core.version import __version__
from powerfit.fit.baselines import fit_baselines
from powerfit.fit.coverage import coverage, coverage_warnings, regimes
from powerfit.fit.engines import DEFAULT_OPERATORS, Candidate, EngineName, make_engine
from powerfit.fit.metrics import BENCH_POINTS, metrics, ns_per_point
from powerfit.model.expr import (
    MAX_EXPRESSION_CHARS,
    ExpressionError,
    Node,
    evaluate,
    from_sympy,
    parse,
    size,
    to_string,
    to_sympy,
)
from powerfit.model.modelfile import MODEL_SCHEMA_VERSION
from powerfit.model.safety import check_safety, envelope_samples

__all__ = ["SELECTION_RULE", "ChunkReport", "FitSettings", "Normalize", "baselines_of", "fit_model", "select"]

#: the most search threads (Operon's pool; a machine's cores are the useful number)
MAX_THREADS = 256
#: larger magnitudes in a table are corrupt rows, not physics (and overflow float32 in the baselines)
MAX_MAGNITUDE = 1e12
#: the baselines get this share of the time limit (wall clock); the ones not started by then are
#: skipped and listed in the model's ``search.baselines_skipped``
BASELINE_SHARE = 0.3
SELECTION_RULE = ("the simplest safe member whose validation error is not significantly worse than the best safe "
                  "member's: mean paired difference of squared errors <= 2 standard errors (a one-standard-error "
                  "rule on paired residuals); ties go to the lower validation MSE")


@dataclass(frozen=True, slots=True)
class FitSettings:
    target: str = C.POWER
    features: tuple[str, ...] | None = None
    operators: tuple[str, ...] = DEFAULT_OPERATORS
    max_complexity: int = 40
    time_limit_s: float = 60.0
    max_evaluations: int | None = None
    threads: int = 2
    seed: int = 0
    normalize: Normalize = Normalize.minmax
    engine: EngineName = EngineName.operon
    envelope_margin: float = 0.05
    baselines: bool = True
    chunks: int = 20
    search_rows: int | None = 10_000   # the search's (stratified) share of the training rows; None: all
    min_rows: int = 50              # fewer usable rows: refused (a validation block of 15 rows is little)
    mirror: bool = False            # a left-right symmetric robot: train on every row turned the other way too

    def __post_init__(self) -> None:
        object.__setattr__(self, "normalize", Normalize(self.normalize))
        object.__setattr__(self, "engine", EngineName(self.engine))
        if not (np.isfinite(self.time_limit_s) and self.time_limit_s > 0):
            raise ConfigError(f"--budget {self.time_limit_s}: must be > 0 seconds")
        if not 1 <= self.threads <= MAX_THREADS:     # (a million threads abort Operon's pool)
            raise ConfigError(f"--threads {self.threads}: must be 1 to {MAX_THREADS} (this machine has "
                              f"{os.cpu_count()} cores)")
        if not 3 <= self.max_complexity <= 500:
            raise ConfigError(f"--max-complexity {self.max_complexity}: must be between 3 and 500")
        if self.search_rows is not None and self.search_rows < 100:
            raise ConfigError(f"--search-rows {self.search_rows}: must be at least 100 (or none: every row)")
        if self.max_evaluations is not None and self.max_evaluations < 50_000:
            raise ConfigError(f"--max-evaluations {self.max_evaluations}: must be at least 50000 "
                              "(each of the search's chunks needs several generations)")


@dataclass(frozen=True, slots=True)
class ChunkReport:
    chunk: int
    elapsed_s: float
    budget_s: float
    front: list[tuple[int, float, str]] = field(default_factory=list)   # (complexity, val R² normalised, text)


@dataclass(frozen=True, slots=True)
class FitData:
    """The table as the search sees it: usable rows, features, the split and the scalers."""

    features: list[str]
    X: np.ndarray                 # (rows, features), physical units
    Xn: np.ndarray                # normalised to the training rows' 0..1 (as the thesis)
    y: np.ndarray                 # target, physical units
    yn: np.ndarray
    train: np.ndarray             # bool per row
    norm: dict[str, dict[str, float]]
    envelope: dict[str, tuple[float, float]]
    dropped: int                  # rows with NaN/inf left out
    rows: int
    split_note: str
    run: np.ndarray               # run index per row (the table's, else its segment)
    coverage: list[dict[str, Any]]    # the regimes' rows and shares, training against held out (measured rows)
    #: per terrain indicator of the table (``terrain_<name>``, features or not): the rows on it
    terrain: dict[str, np.ndarray] = field(default_factory=dict)


def default_features(table: Table, target: str) -> list[str]:
    """The inputs a fit takes when none are named, from what the table is:

    * the thesis's motion inputs that are present (speeds, wheel speeds, accelerations);
    * the features its recipe declares (a drone's payload and airflow), a one-hot feature as its
      0/1 columns, and a terrain world's ``terrain_<name>`` columns;
    * the onset terms ``moving`` and ``turning`` for a skid-steer, whose tracks' scrub steps on as it
      yaws whatever the rate (a formula does not build that step from the speeds);
    * the SoC only where it is the pack's own state along one discharge (a ROS log's): a recipe's
      real logs start each file on another pack's charge, or count it from full where the voltage
      is nominal, so there the SoC tells the runs apart rather than the physics.
    The supply voltage is never a default input: where the target is power, it is derived from it."""
    f, meta = table.frame, table.meta
    recipe = meta.get("recipe") or {}
    motion = [c for c in C.THESIS_FEATURES if c != C.SOC]
    out = [c for c in motion if c in f]
    for name in recipe.get("features", {}):
        levels = [c for c in f.columns if c.startswith(f"{name}_")]
        out += levels or ([name] if name in f else [])
    out += [c for c in f.columns if c.startswith(C.TERRAIN_PREFIX) and c not in out]
    if _skid_steer(meta.get("platform")) and C.MOVING in f and C.TURNING in f:
        out += [C.MOVING, C.TURNING]
    if not recipe and C.SOC in f:
        out.append(C.SOC)
    return [c for c in dict.fromkeys(out) if c != target and pd.api.types.is_numeric_dtype(f[c])
            and f[c].notna().any()]           # (a car's table has no wheel speeds)


def _skid_steer(name: object) -> bool:
    """Whether the table's robot (a bundled description it names) is a skid-steer."""
    from powerfit.core.robot import Drive, bundled_platforms, load_platform

    return name in bundled_platforms() and load_platform(str(name)).geometry.drive is Drive.skid_steer


def _prepare(table: Table, s: FitSettings, source: str) -> FitData:
    f = table.frame
    cols = list(f.columns)
    if s.target not in f:
        raise FitError(f"{source}: no target column '{s.target}'; columns present: {', '.join(cols)}")
    constant = set(table.meta.get("constant_columns", []))
    if s.features is None:
        feats = [c for c in default_features(table, s.target) if c not in constant]
        if not feats:
            raise FitError(f"{source}: none of the default features ({', '.join(C.THESIS_FEATURES)}) is present; "
                           f"columns: {', '.join(cols)}; pass --features")
    else:
        feats = list(s.features)
        missing = [c for c in feats if c not in f]
        if missing:
            named = ", ".join(m[:40] for m in missing[:5]) + (f" and {len(missing) - 5} more" if len(missing) > 5 else "")
            have = ", ".join(cols[:30]) + (f" … ({len(cols)} in all)" if len(cols) > 30 else "")
            raise FitError(f"{source}: no column {named}; columns present: {have}")
        if s.target in feats:
            raise FitError(f"{source}: the target '{s.target}' cannot also be a feature")
    for c in [*feats, s.target]:
        if not pd.api.types.is_numeric_dtype(f[c]):
            raise FitError(f"{source}: column '{c}' is not numeric")
    data = f[[*feats, s.target]].to_numpy(float)
    huge = np.isfinite(data) & (np.abs(data) > MAX_MAGNITUDE)
    if huge.any():
        r, k = (int(v[0]) for v in np.nonzero(huge))
        raise FitError(f"{source}: column '{[*feats, s.target][k]}' holds {data[r, k]:.3g} at row {r}, beyond "
                       f"±{MAX_MAGNITUDE:.0e} (no robot's signal; the baselines compute in float32): fix or drop "
                       "those rows")
    good = np.isfinite(data).all(axis=1)
    dropped = int((~good).sum())
    if dropped > 0.5 * len(f):
        raise FitError(f"{source}: {dropped} of {len(f)} rows hold NaN/inf in {', '.join([*feats, s.target])}; "
                       "too many to drop — fix the table")
    sub = f.loc[good].reset_index(drop=True)
    if len(sub) < s.min_rows:
        raise FitError(f"{source}: only {len(sub)} usable rows; a fit needs at least {s.min_rows}")
    y = sub[s.target].to_numpy(float)
    if not np.ptp(y) > 0:
        raise FitError(f"{source}: target '{s.target}' is constant ({y[0]:.6g}); nothing to fit")
    if C.SPLIT in sub and set(sub[C.SPLIT].unique()) <= {"train", "val"} and (sub[C.SPLIT] == "val").any() \
            and (sub[C.SPLIT] == "train").sum() >= 10:
        split, split_note = sub[C.SPLIT].to_numpy(), "from the table"
    else:
        seg = sub[C.SEGMENT].to_numpy() if C.SEGMENT in sub else np.zeros(len(sub), int)
        t = sub[C.T].to_numpy(float) if C.T in sub else np.arange(len(sub), dtype=float)
        split, split_note = assign_split(seg, t, Split.block, 0.3, s.seed)
        split_note = f"computed ({split_note}, seed {s.seed})"
    train = split == "train"
    scaler = table.meta.get("scaler", {})
    norm: dict[str, dict[str, float]] = {}
    for c in [*feats, s.target]:
        if s.normalize is Normalize.none:
            norm[c] = {"min": 0.0, "max": 1.0}
        elif c in scaler and scaler[c]["max"] > scaler[c]["min"]:
            norm[c] = {"min": float(scaler[c]["min"]), "max": float(scaler[c]["max"])}
        else:
            v = sub.loc[train, c].to_numpy(float)
            if c == s.target and not np.ptp(v) > 0:
                v = y                         # the target flat on the training block only: scale by all rows
            norm[c] = {"min": float(v.min()), "max": float(v.max())}
        if not norm[c]["max"] > norm[c]["min"]:
            raise FitError(f"{source}: feature '{c}' is constant on the training rows; drop it from --features")
    X = sub[feats].to_numpy(float)
    run = sub["run"].to_numpy() if "run" in sub else sub[C.SEGMENT].to_numpy() if C.SEGMENT in sub \
        else np.zeros(len(sub), int)
    labels = regimes(sub)
    cov = coverage(labels, train) if labels is not None else []
    ground = {c[len(C.TERRAIN_PREFIX):]: sub[c].to_numpy(float) >= 0.5 for c in sub.columns
              if c.startswith(C.TERRAIN_PREFIX) and pd.api.types.is_numeric_dtype(sub[c])}
    if s.mirror:
        ground = {k: np.concatenate([v, v[train]]) for k, v in ground.items()}
        X, y, train, run = _mirrored(X, y, train, run, feats, source)
    Xn = np.column_stack([(X[:, i] - norm[c]["min"]) / (norm[c]["max"] - norm[c]["min"]) for i, c in enumerate(feats)])
    yn = (y - norm[s.target]["min"]) / (norm[s.target]["max"] - norm[s.target]["min"])
    lo, hi = X.min(axis=0), X.max(axis=0)
    pad = s.envelope_margin * (hi - lo)
    envelope = {c: (float(lo[i] - pad[i]), float(hi[i] + pad[i])) for i, c in enumerate(feats)}
    return FitData(features=feats, X=X, Xn=Xn, y=y, yn=yn, train=train, norm=norm, envelope=envelope,
                   dropped=dropped, rows=len(sub), split_note=split_note, run=run,
                   coverage=cov, terrain=ground)


#: What a left-right mirror does to the columns: the turn's sign flips, the wheels trade places;
#: every other feature (speed, acceleration, SoC, voltage, extras) is taken as even.
MIRROR_ODD = (C.OMEGA, C.ALPHA)
MIRROR_SWAP = (C.WHEEL_L, C.WHEEL_R)


def _mirrored(X: np.ndarray, y: np.ndarray, train: np.ndarray, run: np.ndarray, feats: list[str],
              source: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The rows with each training row added turned the other way (``--mirror``): a symmetric
    robot draws the same power turning left as right, and an expression that does not loses to
    one that does. Validation keeps the measured rows only."""
    wheels = [c in feats for c in MIRROR_SWAP]
    if any(wheels) and not all(wheels):
        have, lack = (MIRROR_SWAP if wheels[0] else MIRROR_SWAP[::-1])
        raise FitError(f"{source}: --mirror swaps the wheels, but the features hold {have} without {lack}: "
                       "add it to --features or leave both out")
    m = X[train].copy()
    for c in MIRROR_ODD:
        if c in feats:
            m[:, feats.index(c)] *= -1.0
    if all(wheels):
        i, j = feats.index(MIRROR_SWAP[0]), feats.index(MIRROR_SWAP[1])
        m[:, [i, j]] = m[:, [j, i]]
    return (np.vstack([X, m]), np.concatenate([y, y[train]]), np.concatenate([train, np.ones(len(m), bool)]),
            np.concatenate([run, run[train]]))


def stratified_rows(y: np.ndarray, group: np.ndarray, n: int | None, seed: int) -> np.ndarray:
    """Indices of at most ``n`` rows spread proportionally over every (group, decile of ``y``)
    stratum: each run and each power level keeps its share, so a search on them sees the
    whole table's variety at a fraction of its cost. All rows when ``n`` is None or larger."""
    if n is None or y.size <= n:
        return np.arange(y.size)
    rng = np.random.default_rng(seed)
    edges = np.quantile(y, np.linspace(0, 1, 11)[1:-1])
    stratum = np.unique(group, return_inverse=True)[1] * 10 + np.searchsorted(edges, y)
    order = np.lexsort((rng.random(y.size), stratum))          # strata in turn, random within each
    return np.sort(order[np.linspace(0, y.size - 1, n).round().astype(int)])


def _constants(n: Node, out: list[Node]) -> None:
    if n.op == "num":
        out.append(n)
    for k, a in enumerate(n.args):
        if n.op in ("^", "pow") and k == 1 and a.op == "num" and float(a.value).is_integer():
            continue                                   # integer exponents stay as they are
        _constants(a, out)


def _with_constants(n: Node, values: list[float], it: list[int]) -> Node:
    if n.op == "num" and it[0] < len(values):
        v = values[it[0]]
        it[0] += 1
        return Node("num", value=float(v))
    args = []
    for k, a in enumerate(n.args):
        if n.op in ("^", "pow") and k == 1 and a.op == "num" and float(a.value).is_integer():
            args.append(a)
        else:
            args.append(_with_constants(a, values, it))
    return Node(n.op, tuple(args), n.value, n.name)


def refit_constants(node: Node, env: dict[str, np.ndarray], y: np.ndarray, *, max_rows: int = 2000,
                    iterations: int = 10) -> Node:
    """Polish numeric constants in float64 (Levenberg–Marquardt on up to ``max_rows`` rows).

    Operon fits constants in float32; a few float64 iterations recover the last digits.
    The result is kept only if it lowers the error on those rows.
    """
    from scipy.optimize import least_squares

    consts: list[Node] = []
    _constants(node, consts)
    if not consts or len(y) <= len(consts):
        return node
    if len(y) > max_rows:
        idx = np.linspace(0, len(y) - 1, max_rows).astype(int)
        env, y = {k: v[idx] for k, v in env.items()}, y[idx]
    x0 = np.array([c.value for c in consts])

    def resid(p: np.ndarray) -> np.ndarray:
        r = evaluate(_with_constants(node, list(p), [0]), env) - y
        return np.where(np.isfinite(r), r, 1e6)

    base = float(np.mean(resid(x0) ** 2))
    try:
        sol = least_squares(resid, x0, method="lm", max_nfev=iterations * (len(x0) + 1))
    except (ValueError, np.linalg.LinAlgError):
        return node
    if np.all(np.isfinite(sol.x)) and float(np.mean(sol.fun**2)) < base:
        return _with_constants(node, list(sol.x), [0])
    return node


def fold_normalization(node: Node, feats: list[str], target: str, norm: dict[str, dict[str, float]]) -> Node:
    """The expression in physical units: x_n = (x − min)/(max − min), y = min + (max − min)·f."""
    import sympy as sp

    syms = {c: (sp.Symbol(c, real=True) - sp.Float(norm[c]["min"], 17)) / sp.Float(norm[c]["max"] - norm[c]["min"], 17)
            for c in feats}
    ymin, ymax = norm[target]["min"], norm[target]["max"]
    e = sp.Float(ymin, 17) + sp.Float(ymax - ymin, 17) * to_sympy(node, syms)
    if len(str(e)) < 400:      # the scaling folded into the constants, where that does not multiply the terms
        x = sp.expand(e)       # (a squared sum of squares expands to dozens: 33 nodes became 60 terms)
        e = x if sp.count_ops(x) <= sp.count_ops(e) else e
    return from_sympy(e)


def select(members: list[dict[str, Any]], sq_errors: list[np.ndarray] | None = None) -> int | None:
    """Index of the member chosen by :data:`SELECTION_RULE` (None when none is safe).

    ``sq_errors[i]`` are member i's squared validation errors, row by row (paired across
    members). Without them the rule falls back to "within 1 % of the best validation MSE".
    """
    safe = [i for i, m in enumerate(members) if m["safety"]["safe"] and np.isfinite(m["val"]["mse"])]
    if not safe:
        return None
    best = min(safe, key=lambda i: members[i]["val"]["mse"])
    near = []
    for i in safe:
        if sq_errors is None:
            ok = members[i]["val"]["mse"] <= 1.01 * members[best]["val"]["mse"]
        else:
            d = sq_errors[i] - sq_errors[best]
            se = float(np.std(d, ddof=1) / np.sqrt(max(1, d.size - 1))) if d.size > 1 else 0.0
            ok = float(np.mean(d)) <= 2.0 * se
        if ok:
            near.append(i)
    return min(near, key=lambda i: (members[i]["complexity"], members[i]["val"]["mse"]))


def baselines_of(table: Table, settings: FitSettings | None = None, *, source: str = "<table>") -> list[dict[str, Any]]:
    """The baselines alone, on the rows, inputs and split :func:`fit_model` would use, with no
    time limit: for a comparison that gives the search its whole budget (``baselines=False``)."""
    s = settings or FitSettings()
    d = _prepare(table, s, source)
    va = ~d.train
    return fit_baselines(d.Xn[d.train], d.y[d.train], d.Xn[va], d.y[va], s.seed)[0]


@dataclass
class _SearchRun:
    """What the chunked search left: its front, the chunks run, the rows it searched on."""

    front: list[Candidate]
    chunks: int
    interrupted: bool
    pick: np.ndarray


def _run_search(engine: Any, d: FitData, s: FitSettings, t0: float, interrupted: bool,
                on_chunk: Callable[[ChunkReport], None] | None, stop: StopFlag | None) -> _SearchRun:
    """The search in chunks until its deadline (or a signal), reporting each chunk's front."""
    tr, va = d.train, ~d.train
    # search: leave time for scoring and safety checks of the front (measured: ~0.1 s a member)
    deadline = t0 + s.time_limit_s - min(0.25 * s.time_limit_s, 1.0 + 0.04 * s.time_limit_s)
    chunk_s = max(1.0, (deadline - time.perf_counter()) / s.chunks)
    # pyoperon crashes (a segmentation fault) on a warm-started chunk smaller than a few populations:
    # 5000 evaluations did, on 1500 rows of 2 inputs; keep chunks >= 10000
    per_chunk_evals = None if s.max_evaluations is None else max(10_000, s.max_evaluations // s.chunks)
    front: list[Candidate] = []
    chunk = 0
    pick = stratified_rows(d.yn[tr], d.run[tr], s.search_rows, s.seed)
    Xtr, ytr = d.Xn[tr][pick], d.yn[tr][pick]          # constants are polished, and scores taken, on every row
    env_va = {c: d.Xn[va, i] for i, c in enumerate(d.features)}
    while not interrupted:
        left = deadline - time.perf_counter()
        if (chunk > 0 and left < 1.0) or (s.max_evaluations is not None and chunk >= s.chunks):
            break                           # (the first chunk always runs, even on an exhausted budget)
        left = max(left, 1.0)
        try:
            front = engine.step(Xtr, ytr, min(chunk_s, left), per_chunk_evals)
        except KeyboardInterrupt:
            interrupted = True
            break
        chunk += 1
        if stop is not None and stop.raised:   # a signal a library caught: this chunk's front is kept
            interrupted = True
            break
        if on_chunk is not None:
            rows = []
            for c in front:
                if size(c.node) > s.max_complexity:
                    continue                # dropped from the front too (_score_front)
                pred = np.broadcast_to(evaluate(c.node, env_va), (int(va.sum()),))
                rows.append((size(c.node), metrics(d.yn[va], pred)["r2"], to_string(c.node)))
            try:
                on_chunk(ChunkReport(chunk, time.perf_counter() - t0, s.time_limit_s, rows))
            except KeyboardInterrupt:
                interrupted = True
                break
    if not front and interrupted:
        # stopped inside the first chunk: one more second of search, so that a stopped fit still
        # leaves a model (a second Ctrl-C here ends it with nothing)
        front = engine.step(Xtr, ytr, 1.0, per_chunk_evals)
    return _SearchRun(front, chunk, interrupted, pick)


def fit_model(table: Table, settings: FitSettings | None = None, *, source: str = "<table>",
              on_chunk: Callable[[ChunkReport], None] | None = None, sha256: str = "",
              stop: StopFlag | None = None) -> dict[str, Any]:
    """Fit a power model; returns the model document (see :mod:`powerfit.model.modelfile`).

    With ``stop`` (from :func:`~powerfit.core.signals.stop_on_signals`) a signal ends the search
    and keeps its front: the flag is checked after every phase, because scikit-learn's MLP
    catches the interrupt itself and the engine's import must not be cut half-way."""
    s = settings or FitSettings()
    t0 = time.perf_counter()
    d = _prepare(table, s, source)
    feats, tr = d.features, d.train
    va = ~tr
    baselines: list[dict[str, Any]] = []
    skipped: list[str] = []
    interrupted = False
    if s.baselines:
        try:
            baselines, skipped = fit_baselines(d.Xn[tr], d.y[tr], d.Xn[va], d.y[va], s.seed,
                                               budget_s=BASELINE_SHARE * s.time_limit_s, stop=stop,
                                               groups={k: m[va] for k, m in d.terrain.items()})
        except KeyboardInterrupt:            # stopped during the baselines: skip them, keep a short search
            interrupted = True
    # the engine imports pyoperon (and scikit-learn): a signal that cut an import half-way would
    # break the next one, so with a flag it is only recorded until the import is done
    with stop.deferred() if stop is not None else contextlib.nullcontext():
        engine = make_engine(s.engine, feats, s.operators, max_length=s.max_complexity, threads=s.threads,
                             seed=s.seed)
    interrupted = interrupted or (stop is not None and stop.raised)
    run = _run_search(engine, d, s, t0, interrupted, on_chunk, stop)
    # the front is found: a signal from here on is recorded (the caller exits with it), and the
    # front is scored and returned whole rather than lost
    with stop.deferred() if stop is not None else contextlib.nullcontext():
        return _document(table, s, d, engine, run, baselines, skipped, source, sha256, t0)


def _document(table: Table, s: FitSettings, d: FitData, engine: Any, run: _SearchRun, baselines: list[dict[str, Any]],
              skipped: list[str], source: str, sha256: str, t0: float) -> dict[str, Any]:
    """The model document of a finished search: the front scored, one member selected."""
    feats, tr = d.features, d.train
    va = ~tr
    front, chunk, interrupted, pick = run.front, run.chunks, run.interrupted, run.pick
    if not front:
        raise FitError(f"{source}: the search returned no expression; give it more --time-limit")
    members, sq = _score_front(front, d, s)
    if not members:
        raise FitError(f"{source}: the search found no usable expression of at most {s.max_complexity} nodes; "
                       "raise --max-complexity or --time-limit")
    sel = select(members, sq)
    norm_sel = members[sel]["expression_normalized"] if sel is not None else None
    return {
        "schema_version": MODEL_SCHEMA_VERSION,
        "target": {"name": s.target, "unit": C.unit_of(s.target), "min": float(d.y.min()), "max": float(d.y.max())},
        "inputs": [{"name": c, "unit": C.unit_of(c), "min": float(d.X[:, i].min()), "max": float(d.X[:, i].max())}
                   for i, c in enumerate(feats)],
        "normalization": {"method": s.normalize.value, "columns": d.norm},
        "expression": members[sel]["expression"] if sel is not None else None,
        "expression_normalized": norm_sel,
        "selected": sel,
        "selection": {"rule": SELECTION_RULE, "loss": "validation MSE (physical units)"},
        "front": members,
        "envelope": {k: list(v) for k, v in d.envelope.items()},
        "envelope_margin": s.envelope_margin,
        "baselines": baselines,
        "engine": {"name": engine.name, "version": engine.version, "parameters": engine.parameters, "seed": s.seed,
                   "operators": list(s.operators)},
        "search": {"chunks": chunk, "seconds": round(time.perf_counter() - t0, 3), "time_limit_s": s.time_limit_s,
                   "baselines_skipped": skipped,
                   "max_evaluations": s.max_evaluations, "interrupted": interrupted,
                   "search_rows": int(pick.size), "train_rows": int(tr.sum()),
                   "evaluations": getattr(engine, "evaluations", None)},
        "platform": _platform_of(table),
        "data": {"path": source, "sha256": sha256, "rows": d.rows, "dropped_rows": d.dropped,
                 "train_rows": int(tr.sum()), "val_rows": int(va.sum()), "split": d.split_note,
                 "mirrored_rows": len(d.y) - d.rows},             # --mirror: training rows turned the other way
        "validation_runs": _per_run(members[sel] if sel is not None else None, d, table),
        "validation_terrains": _per_terrain(members[sel] if sel is not None else None, d),
        "coverage": {"regimes": d.coverage, "warnings": coverage_warnings(d.coverage)},
        "settings": {k: (v.value if isinstance(v, Enum) else v) for k, v in asdict(s).items()},
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "powerfit_version": __version__,
    }


def _platform_of(table: Table) -> dict[str, Any] | None:
    """The robot the table was ingested for (name and description digest); None for a plain table."""
    name = table.meta.get("platform")
    if not isinstance(name, str):
        return None
    digest = table.meta.get("platform_sha256")
    return {"name": name, "sha256": digest if isinstance(digest, str) else None}


def _per_run(member: dict[str, Any] | None, d: FitData, table: Table) -> list[dict[str, Any]]:
    """The selected member's scores on each held-out run, with the run's source where known."""
    if member is None:
        return []
    va = ~d.train
    node = parse(member["expression"], d.features)
    pred = np.broadcast_to(evaluate(node, {c: d.X[va, i] for i, c in enumerate(d.features)}), (int(va.sum()),))
    sources = {r["run"]: r["source"] for r in table.meta.get("runs", [])}
    out = []
    for r in np.unique(d.run[va]):
        m = d.run[va] == r
        if m.sum() < 3:
            continue
        sc = metrics(d.y[va][m], pred[m])
        measured = float(np.sum(d.y[va][m]))
        out.append({"run": int(r), "source": sources.get(int(r), ""), "rows": int(m.sum()),
                    "r2": sc["r2"], "nmae": sc["nmae"], "mae": sc["mae"],
                    "energy_error": float(np.sum(pred[m]) - measured) / measured if measured > 0 else None})
    return out


def _per_terrain(member: dict[str, Any] | None, d: FitData) -> dict[str, dict[str, Any]]:
    """The selected member's scores on the held-out rows of each terrain (the baselines' are in
    their ``val_by``)."""
    if member is None or not d.terrain:
        return {}
    va = ~d.train
    node = parse(member["expression"], d.features)
    pred = np.broadcast_to(evaluate(node, {c: d.X[va, i] for i, c in enumerate(d.features)}), (int(va.sum()),))
    return {name: {"rows": int(m[va].sum()), **metrics(d.y[va][m[va]], pred[m[va]])}
            for name, m in d.terrain.items() if m[va].sum() >= 3}


def _score_front(front: list[Candidate], d: FitData,
                 s: FitSettings) -> tuple[list[dict[str, Any]], list[np.ndarray]]:
    feats, tr = d.features, d.train
    va = ~tr
    env_n_tr = {c: d.Xn[tr, i] for i, c in enumerate(feats)}
    env_tr = {c: d.X[tr, i] for i, c in enumerate(feats)}
    env_va = {c: d.X[va, i] for i, c in enumerate(feats)}
    samples = envelope_samples(d.envelope, n_random=8000, n_grid=4000, seed=s.seed)
    bench = {c: np.tile(v, max(1, BENCH_POINTS // max(1, len(v))))[:BENCH_POINTS] for c, v in env_va.items()}
    yrange = float(np.abs(d.y).max())
    members, seen, sq = [], set(), []
    for cand in sorted(front, key=lambda c: size(c.node)):
        engine_text = to_string(cand.node)
        if engine_text in seen or size(cand.node) > s.max_complexity:
            continue                      # the engine's length counts a weighted variable as one node
        seen.add(engine_text)
        try:
            node_n = refit_constants(cand.node, env_n_tr, d.yn[tr])
            key = to_string(node_n)
            phys = fold_normalization(node_n, feats, s.target, d.norm)
            too_long = max(len(to_string(phys)), len(key), len(engine_text)) > MAX_EXPRESSION_CHARS
        except (ExpressionError, TypeError, ValueError, RecursionError):
            continue                      # e.g. exact arithmetic turned it complex or nested it past any use
        if too_long:
            continue                      # a model file holding it would be refused on load: never written

        n_tr, n_va = int(tr.sum()), int(va.sum())
        p_tr = np.broadcast_to(evaluate(phys, env_tr), (n_tr,))
        p_va = np.broadcast_to(evaluate(phys, env_va), (n_va,))
        rep = check_safety(phys, d.envelope, bound=100.0 * yrange, samples=samples)
        nb = len(next(iter(bench.values())))
        sq.append(np.where(np.isfinite(p_va), (p_va - d.y[va]) ** 2, np.inf))
        members.append({"expression": to_string(phys), "expression_normalized": key,
                        "expression_engine": engine_text, "complexity": size(cand.node),
                        "length": cand.length, "train": metrics(d.y[tr], p_tr), "val": metrics(d.y[va], p_va),
                        "eval_ns_per_point": ns_per_point(functools.partial(evaluate, phys, bench), nb, repeat=2),
                        "safety": rep.to_dict()})
    return members, sq
