"""Symbolic-regression engines behind one interface.

An :class:`Engine` is started on normalised float data and then advanced in chunks; after
each chunk it reports its current Pareto front as :class:`Candidate` expressions (text in
the feature names, parsed by the whitelist parser). ``operon`` (pyoperon, C++) is the
default; ``pysr`` needs Julia and is optional.
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from powerfit.core.choices import EngineName
from powerfit.core.errors import ConfigError, FitError
from powerfit.model.expr import Node, parse

__all__ = [
    "DEFAULT_OPERATORS",
    "OPERATORS",
    "Candidate",
    "Engine",
    "EngineName",
    "OperonEngine",
    "PySREngine",
    "make_engine",
    "parse_operators",
]

#: Building blocks (Eureqa's word) and their pyoperon symbol names.
OPERATORS = {"add": "add", "sub": "sub", "mul": "mul", "div": "div", "square": "square", "pow": "pow",
             "exp": "exp", "log": "log", "sin": "sin", "cos": "cos", "sqrt": "sqrt", "tanh": "tanh",
             "tan": "tan", "abs": "abs", "cbrt": "cbrt",
             # the analytic quotient a / sqrt(1 + b^2) (Ni, Drieberg and Rockett, 2013): a division
             # without poles, for models that must stay finite wherever a controller may evaluate them
             "aq": "aq"}
DEFAULT_OPERATORS = ("add", "sub", "mul", "div", "square", "abs", "tanh", "exp")


def parse_operators(text: str | None) -> tuple[str, ...]:
    if text is None:
        return DEFAULT_OPERATORS
    ops = tuple(o.strip() for o in text.split(",") if o.strip())
    for o in ops:
        if o not in OPERATORS:
            hint = difflib.get_close_matches(o, list(OPERATORS), n=1)
            more = f"; did you mean '{hint[0]}'?" if hint else ""
            raise ConfigError(f"--operators: unknown operator '{o}'{more} (known: {', '.join(OPERATORS)})")
    if not ops:
        raise ConfigError("--operators: give at least one building block, e.g. add,mul")
    return ops


@dataclass(frozen=True, slots=True)
class Candidate:
    node: Node                   # in normalised feature names
    length: int
    complexity: int


class Engine(Protocol):
    name: str
    version: str
    parameters: dict[str, Any]

    def step(self, X: np.ndarray, y: np.ndarray, seconds: float, evaluations: int | None) -> list[Candidate]: ...


_XVAR = re.compile(r"\bX(\d+)\b")


class OperonEngine:
    """pyoperon's NSGA-II with objectives (R², length); chunks continue by ``warm_start``."""

    name = "operon"

    def __init__(self, features: list[str], operators: tuple[str, ...], *, max_length: int, threads: int,
                 seed: int, population: int = 800) -> None:
        import importlib.metadata

        from pyoperon.sklearn import SymbolicRegressor

        self.features = features
        self.version = importlib.metadata.version("pyoperon")
        symbols = ",".join(["constant", "variable", *(OPERATORS[o] for o in operators)])
        self.parameters = {"allowed_symbols": symbols, "objectives": ["r2", "length"], "max_length": max_length,
                           "max_depth": 12, "population_size": population, "pool_size": population,
                           "optimizer_iterations": 5, "local_search_probability": 1.0,
                           "tournament_size": 5, "n_threads": threads, "random_state": seed}
        self._reg = SymbolicRegressor(**self.parameters, generations=10**9, max_evaluations=10**12,
                                      offspring_generator="basic", reinserter="keep-best")
        self._started = False
        self.evaluations = 0

    def step(self, X: np.ndarray, y: np.ndarray, seconds: float, evaluations: int | None) -> list[Candidate]:
        r = self._reg
        r.warm_start = self._started
        r.max_time = max(1, int(seconds))
        r.max_evaluations = int(evaluations) if evaluations else 10**12
        r.fit(X.astype(np.float32), y.astype(np.float32))
        self._started = True
        stats = getattr(r, "stats_", {}) or {}
        self.evaluations += int(stats.get("residual_evaluations", 0))
        out = []
        for m in r.pareto_front_:
            text = _XVAR.sub(lambda mm: self.features[int(mm.group(1)) - 1], m["model"])
            try:
                node = parse(text, self.features)
            except Exception as err:
                raise FitError(f"operon produced an expression powerfit cannot parse ({err}): {text[:120]}") from err
            out.append(Candidate(node, int(m["length"]), int(m["complexity"])))
        return out


class PySREngine:
    """PySR (Julia) behind the same interface; available only where Julia and PySR are installed."""

    name = "pysr"

    def __init__(self, features: list[str], operators: tuple[str, ...], *, max_length: int, threads: int,
                 seed: int) -> None:
        if "aq" in operators:
            raise ConfigError("--operators aq: the analytic quotient is Operon's; PySR has no such operator — use div "
                              "with --engine pysr, or --engine operon")
        try:
            import importlib.metadata

            import pysr  # noqa: F401

            self.version = importlib.metadata.version("pysr")
        except Exception as err:
            raise FitError("--engine pysr needs PySR and a Julia installation (pip install 'powerfit[pysr]'; "
                           f"PySR then installs Julia, which needs network access): {type(err).__name__}; "
                           "use --engine operon") from err
        from pysr import PySRRegressor

        binary = [o for o in operators if o in ("add", "sub", "mul", "div", "pow")]
        sym = {"add": "+", "sub": "-", "mul": "*", "div": "/", "pow": "^"}
        unary = [o for o in operators if o not in sym]
        self.features = features
        self.parameters = {"binary_operators": [sym[o] for o in binary], "unary_operators": unary,
                           "maxsize": max_length, "random_state": seed, "procs": threads}
        self._reg = PySRRegressor(**self.parameters, warm_start=True, niterations=5, progress=False,
                                  deterministic=threads <= 1, parallelism="serial" if threads <= 1 else "multithreading")
        self.evaluations = 0

    def step(self, X: np.ndarray, y: np.ndarray, seconds: float, evaluations: int | None) -> list[Candidate]:
        self._reg.set_params(timeout_in_seconds=max(1, int(seconds)))
        self._reg.fit(X, y, variable_names=self.features)
        out = []
        for _, row in self._reg.equations_.iterrows():
            node = parse(str(row["equation"]).replace("**", "^"), self.features)
            out.append(Candidate(node, int(row["complexity"]), int(row["complexity"])))
        return out


def make_engine(name: EngineName | str, features: list[str], operators: tuple[str, ...], *, max_length: int,
                threads: int, seed: int) -> Engine:
    name = EngineName(name)
    if name is EngineName.pysr:
        return PySREngine(features, operators, max_length=max_length, threads=threads, seed=seed)
    return OperonEngine(features, operators, max_length=max_length, threads=threads, seed=seed)
