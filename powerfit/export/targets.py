"""One writer per export target, all working from the validated expression tree.

Generated code is produced by powerfit from the parsed tree (numbers, input names, the
allowed operations) — never by pasting text from the model file.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Callable
from pathlib import Path
from typing import Any

from powerfit.core.version import __version__
from powerfit.model.expr import FUNCTIONS, Node, to_string
from powerfit.model.modelfile import PowerModel

__all__ = ["casadi_expr", "header_lines", "matlab_code", "plain", "python_code"]


def casadi_expr(node: Node, symbols: dict[str, Any], *, smooth_abs: float | None = None) -> Any:
    """A CasADi expression (SX or MX) of ``node`` over ``symbols``.

    ``smooth_abs=ε`` replaces |x| by √(x² + ε²) — differentiable everywhere, for optimisers;
    the exported targets never set it.
    """
    import casadi as ca

    absf: Callable[[Any], Any] = ca.fabs if smooth_abs is None else (lambda a: ca.sqrt(a * a + smooth_abs**2))
    fns: dict[str, Callable[..., Any]] = {"exp": ca.exp, "log": ca.log, "sqrt": ca.sqrt, "sin": ca.sin, "cos": ca.cos,
                                          "tan": ca.tan, "tanh": ca.tanh, "abs": absf, "square": lambda a: a * a,
                                          "cbrt": lambda a: ca.sign(a) * ca.fabs(a) ** (1.0 / 3.0), "pow": lambda a, b: a**b}

    def walk(n: Node) -> Any:
        if n.op == "num":
            return float(n.value)
        if n.op == "var":
            return symbols[n.name]
        if n.op == "neg":
            return -walk(n.args[0])
        if n.op in FUNCTIONS:
            return fns[n.op](*(walk(a) for a in n.args))
        a, b = walk(n.args[0]), walk(n.args[1])
        if n.op == "^":
            if n.args[1].op == "num" and float(n.args[1].value).is_integer():
                return ca.constpow(a, float(n.args[1].value)) if not isinstance(a, float) else a ** b
            return a**b
        return {"+": lambda: a + b, "-": lambda: a - b, "*": lambda: a * b, "/": lambda: a / b}[n.op]()

    return walk(node)


def _num(v: float) -> str:
    r = repr(float(v))
    return r if "inf" not in r and "nan" not in r else f"float('{r}')"


def python_code(node: Node, lib: str) -> str:
    """Source of ``node`` as a Python expression using ``lib`` ('ca' or 'np')."""
    spellings: dict[str, dict[str, str | None]] = {
        "ca": {"abs": "ca.fabs", "square": None, "cbrt": None, "pow": None},
        "np": {"abs": "np.abs", "square": "np.square", "cbrt": "np.cbrt", "pow": "np.power"}}
    names = spellings[lib]

    def walk(n: Node) -> str:
        if n.op == "num":
            return f"({_num(n.value)})"
        if n.op == "var":
            return n.name
        if n.op == "neg":
            return f"(-{walk(n.args[0])})"
        if n.op in FUNCTIONS:
            args = [walk(a) for a in n.args]
            if n.op in names:
                fn = names[n.op]
                if fn is None:                      # CasADi spellings without a direct function
                    if n.op == "square":
                        return f"(({args[0]}) * ({args[0]}))"
                    if n.op == "cbrt":
                        return f"(ca.sign({args[0]}) * ca.fabs({args[0]}) ** (1.0 / 3.0))"
                    return f"(({args[0]}) ** ({args[1]}))"
                return f"{fn}({', '.join(args)})"
            return f"{lib}.{n.op}({', '.join(args)})"
        a, b = walk(n.args[0]), walk(n.args[1])
        if n.op == "^":
            return f"({a} ** {b})"
        return f"({a} {n.op} {b})"

    return walk(node)


def matlab_code(node: Node) -> str:
    """``node`` as an element-wise MATLAB/Octave expression."""
    fn = {"abs": "abs", "square": None, "cbrt": "nthroot", "pow": "power"}

    def walk(n: Node) -> str:
        if n.op == "num":
            return f"({float(n.value)!r})".replace("inf", "Inf").replace("nan", "NaN")
        if n.op == "var":
            return n.name
        if n.op == "neg":
            return f"(-{walk(n.args[0])})"
        if n.op in FUNCTIONS:
            args = [walk(a) for a in n.args]
            if n.op == "square":
                return f"(({args[0]}).^2)"
            if n.op == "cbrt":
                return f"nthroot({args[0]}, 3)"
            return f"{fn.get(n.op, n.op)}({', '.join(args)})"
        a, b = walk(n.args[0]), walk(n.args[1])
        op = {"+": "+", "-": "-", "*": ".*", "/": "./", "^": ".^"}[n.op]
        return f"({a} {op} {b})"

    return walk(node)


def plain(text: object, limit: int = 240) -> str:
    """Text from a model file or a path, made inert in any target's comments and docstrings:
    printable ASCII without quotes or backslashes, no comment terminator, one line."""
    s = "".join(c if c.isascii() and c.isprintable() and c not in "\"'`\\" else "?" for c in str(text))
    return s.replace("*/", "*?/")[:limit]


def header_lines(model: PowerModel, source: Path | str, sha256: str) -> list[str]:
    """Provenance for a generated file: source model, expression, envelope, metrics. Every string
    that came from the file or the command line passes through :func:`plain`."""
    doc = model.doc
    sel = doc.get("selected")
    m = doc["front"][sel] if sel is not None else None
    env = ", ".join(f"{k} in [{lo:.6g}, {hi:.6g}]" for k, (lo, hi) in model.envelope.items())
    lines = [f"Generated by powerfit {__version__} on {_dt.datetime.now(_dt.UTC).isoformat(timespec='seconds')}",
             f"source model: {plain(source)} (sha256 {plain(sha256)})",
             f"{model.target} [{plain(doc['target'].get('unit', ''))}] = {plain(to_string(model.node), 20000) if model.node is not None else 'n/a'}",
             "inputs (physical units): " + ", ".join(f"{i['name']} [{plain(i.get('unit', ''))}]" for i in doc["inputs"]),
             f"envelope: {env}"]
    if m:
        val = m["val"]
        v = {"r2": val["r2"], "mse": val["mse"], "mae": val["mae"], "max_error": val["max_error"], "mape": val["mape"]}
        def g(key: str, spec: str) -> str:  # null in the file = not finite when fitted
            value = v.get(key)
            return "n/a" if value is None else format(float(value), spec)

        lines.append(f"validation: R2 {g('r2', '.4f')}, MSE {g('mse', '.4g')}, MAE {g('mae', '.4g')}, "
                     f"max error {g('max_error', '.4g')}, MAPE {g('mape', '.3g')} %; complexity {int(m['complexity'])}")
    return lines
