"""Expressions as data: a whitelist parser, a numpy evaluator, SymPy conversion, intervals.

A model file holds expressions as text. Loading one must never run code, so text is only
ever read by :func:`parse`, which accepts numbers, declared variable names, ``+ - * /``,
``^``/``**``, parentheses and calls to the functions in :data:`FUNCTIONS` — and nothing else
(no attributes, subscripts, keywords, lambdas or unknown names). The result is a small tree
of :class:`Node` values; everything downstream (evaluation, derivatives, export) works on
that tree or on a SymPy expression built from it node by node, never from text.

Shared by ``fit`` (which writes expressions) and ``export`` (which reads them).
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from powerfit.core.errors import ExpressionError

__all__ = [
    "FUNCTIONS",
    "MAX_EXPRESSION_CHARS",
    "ExpressionError",
    "Node",
    "denominators",
    "evaluate",
    "from_sympy",
    "interval",
    "parse",
    "singular_arguments",
    "size",
    "to_string",
    "to_sympy",
    "to_sympy_rounded",
    "variables",
]


#: Allowed functions: name -> (numpy implementation, arity).
FUNCTIONS: dict[str, tuple[Callable[..., Any], int]] = {
    "exp": (np.exp, 1), "log": (np.log, 1), "sqrt": (np.sqrt, 1), "sin": (np.sin, 1),
    "cos": (np.cos, 1), "tan": (np.tan, 1), "tanh": (np.tanh, 1), "abs": (np.abs, 1),
    "square": (np.square, 1), "cbrt": (np.cbrt, 1), "pow": (np.power, 2),
}


@dataclass(frozen=True, slots=True)
class Node:
    """One node: ``op`` is 'num', 'var', '+', '-', '*', '/', '^', 'neg' or a function name."""

    op: str
    args: tuple[Node, ...] = ()
    value: float = 0.0
    name: str = ""


_TOKEN = re.compile(r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[A-Za-z_][A-Za-z0-9_]*)"
                    r"|(?P<op>\*\*|[-+*/^(),]))")
#: The longest expression text a model file may hold (the parser refuses longer: a file is data).
MAX_EXPRESSION_CHARS = 20_000
#: The deepest nesting an expression may have (the parser and every tree walk recurse).
MAX_DEPTH = 200


def _tokens(text: str) -> list[tuple[str, str]]:
    if len(text) > MAX_EXPRESSION_CHARS:
        raise ExpressionError(f"expression is {len(text)} characters long (at most {MAX_EXPRESSION_CHARS})")
    out, pos = [], 0
    text = text.rstrip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            raise ExpressionError(f"unexpected character {text[pos]!r} at position {pos} of {text[:60]!r}; "
                                  "expressions may hold only numbers, input names, + - * / ^ and allowed functions")
        kind = m.lastgroup or ""
        tok = m.group(kind)
        out.append((kind, "^" if tok == "**" else tok))
        pos = m.end()
    return out


class _Parser:
    def __init__(self, text: str, names: Sequence[str]) -> None:
        self.text, self.toks, self.i = text, _tokens(text), 0
        self.names = set(names)
        self.depth = 0

    def peek(self) -> tuple[str, str] | None:
        return self.toks[self.i] if self.i < len(self.toks) else None

    def take(self, tok: str | None = None) -> tuple[str, str]:
        t = self.peek()
        if t is None or (tok is not None and t[1] != tok):
            want = f"{tok!r}" if tok else "more input"
            raise ExpressionError(f"expected {want} at token {self.i} of {self.text[:60]!r}")
        self.i += 1
        return t

    def parse(self) -> Node:
        node = self.expr()
        if self.peek() is not None:
            raise ExpressionError(f"unexpected {self.peek()[1]!r} at token {self.i} of {self.text[:60]!r}")  # type: ignore[index]
        return node

    def expr(self) -> Node:
        node = self.term()
        while (t := self.peek()) and t[1] in "+-" and t[0] == "op":
            self.take()
            node = Node(t[1], (node, self.term()))
        return node

    def term(self) -> Node:
        node = self.unary()
        while (t := self.peek()) and t[1] in "*/" and t[0] == "op":
            self.take()
            node = Node(t[1], (node, self.unary()))
        return node

    def unary(self) -> Node:
        # every nesting (signs, powers, brackets, calls) passes here: the depth is bounded, so a
        # chain of 30,000 '-' or '^2' is refused instead of exhausting the stack
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise ExpressionError(f"expression is nested too deeply (more than {MAX_DEPTH} levels)")
        try:
            return self._unary()
        finally:
            self.depth -= 1

    def _unary(self) -> Node:
        t = self.peek()
        if t and t == ("op", "-"):
            self.take()
            nxt = self.toks[self.i] if self.i < len(self.toks) else None
            after = self.toks[self.i + 1] if self.i + 1 < len(self.toks) else None
            if nxt is not None and nxt[0] == "num" and after != ("op", "^"):
                self.take()
                return Node("num", value=-float(nxt[1]))      # a negative literal
            return Node("neg", (self.unary(),))
        if t and t == ("op", "+"):
            self.take()
            return self.unary()
        return self.power()

    def power(self) -> Node:
        base = self.atom()
        if (t := self.peek()) and t == ("op", "^"):
            self.take()
            return Node("^", (base, self.unary()))       # right-associative
        return base

    def atom(self) -> Node:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise ExpressionError(f"expression is nested too deeply (more than {MAX_DEPTH} levels)")
        try:
            kind, tok = self.take()
            if kind == "num":
                return Node("num", value=float(tok))
            if kind == "name":
                if (t := self.peek()) and t == ("op", "("):
                    if tok not in FUNCTIONS:
                        hint = difflib.get_close_matches(tok, list(FUNCTIONS), n=1)
                        more = f"; did you mean '{hint[0]}'?" if hint else f"; allowed: {', '.join(FUNCTIONS)}"
                        raise ExpressionError(f"function {tok!r} is not allowed{more}")
                    self.take("(")
                    args = [self.expr()]
                    while self.peek() == ("op", ","):
                        self.take()
                        args.append(self.expr())
                    self.take(")")
                    if len(args) != FUNCTIONS[tok][1]:
                        raise ExpressionError(f"{tok}() takes {FUNCTIONS[tok][1]} argument(s), got {len(args)}")
                    return Node(tok, tuple(args))
                if tok in self.names:
                    return Node("var", name=tok)
                hint = difflib.get_close_matches(tok, sorted(self.names), n=1)
                more = f"; did you mean '{hint[0]}'?" if hint else f"; inputs are {', '.join(sorted(self.names)) or 'none'}"
                raise ExpressionError(f"unknown name {tok!r} in expression{more}")
            if tok == "(":
                node = self.expr()
                self.take(")")
                return node
            raise ExpressionError(f"unexpected {tok!r} at token {self.i - 1} of {self.text[:60]!r}")
        finally:
            self.depth -= 1


def parse(text: str, names: Sequence[str]) -> Node:
    """Parse ``text`` whose only free names are ``names``; raise :class:`ExpressionError` otherwise."""
    if not isinstance(text, str):
        raise ExpressionError(f"expression must be text, got {type(text).__name__}")
    return _Parser(text, names).parse()


def _fmt(v: float) -> str:
    r = repr(float(v))
    return r if "inf" not in r and "nan" not in r else ("1e999" if v > 0 else "-1e999")


_PREC = {"+": 1, "-": 1, "*": 2, "/": 2, "neg": 3, "^": 4}


def to_string(n: Node) -> str:
    """Text that :func:`parse` reads back to the same tree (round trip exact)."""
    if n.op == "num":
        s = _fmt(n.value)
        return f"({s})" if n.value < 0 or s.startswith("-") else s
    if n.op == "var":
        return n.name
    if n.op in FUNCTIONS:
        return f"{n.op}({', '.join(to_string(a) for a in n.args)})"
    if n.op == "neg":
        a = n.args[0]
        inner = to_string(a)
        return f"-({inner})" if a.op in ("+", "-", "*", "/", "num") else f"-{inner}"
    a, b = n.args
    p = _PREC[n.op]
    sa, sb = to_string(a), to_string(b)
    pa, pb = _PREC.get(a.op, 9), _PREC.get(b.op, 9)
    if pa < p or (n.op == "^" and pa <= p):          # '^' is right-associative
        sa = f"({sa})"
    if pb < p or (pb == p and n.op != "^") or (n.op == "^" and b.op == "neg"):
        sb = f"({sb})"
    return f"{sa} {n.op} {sb}" if n.op in "+-" else f"{sa}{'^' if n.op == '^' else ' ' + n.op + ' '}{sb}"


def evaluate(n: Node, env: Mapping[str, Any]) -> np.ndarray:
    """Evaluate vectorised over the arrays in ``env`` (name -> array)."""
    with np.errstate(all="ignore"):
        return np.asarray(_eval(n, env), dtype=float)


def _eval(n: Node, env: Mapping[str, Any]) -> Any:
    op = n.op
    if op == "num":
        return np.float64(n.value)          # numpy semantics: 0/0 is nan, not an exception
    if op == "var":
        return env[n.name]
    if op == "neg":
        return -_eval(n.args[0], env)
    if op in FUNCTIONS:
        return FUNCTIONS[op][0](*(_eval(a, env) for a in n.args))
    a, b = _eval(n.args[0], env), _eval(n.args[1], env)
    if op == "+":
        return a + b
    if op == "-":
        return a - b
    if op == "*":
        return a * b
    if op == "/":
        return a / b
    return np.power(a, b)


def size(n: Node) -> int:
    """Nodes in the tree — an expression's complexity as powerfit counts it: every number,
    variable, operator and function is one (so a weighted variable ``w*x`` is three)."""
    count, todo = 0, [n]
    while todo:
        node = todo.pop()
        count += 1
        todo.extend(node.args)
    return count


def depth(n: Node) -> int:
    """Levels of the tree (a leaf is 1), counted without recursion."""
    deepest, todo = 0, [(n, 1)]
    while todo:
        node, level = todo.pop()
        deepest = max(deepest, level)
        todo.extend((a, level + 1) for a in node.args)
    return deepest


def variables(n: Node) -> set[str]:
    if n.op == "var":
        return {n.name}
    return set().union(*(variables(a) for a in n.args)) if n.args else set()


def denominators(n: Node) -> list[Node]:
    """Sub-expressions that divide: right operands of '/', bases raised to a negative power."""
    out: list[Node] = []
    if n.op == "/":
        out.append(n.args[1])
    if n.op in ("^", "pow"):
        e = n.args[1]
        if not (e.op == "num" and e.value >= 0):
            out.append(n.args[0])
    for a in n.args:
        out.extend(denominators(a))
    return out


def singular_arguments(n: Node) -> list[tuple[Node, str]]:
    """Every sub-expression whose zero makes the expression blow up, with what it is: the
    denominators, the arguments of ``log``, and the cosine of each ``tan``'s argument."""
    out: list[tuple[Node, str]] = [(d, "denominator") for d in denominators(n)]

    def walk(m: Node) -> None:
        if m.op == "log":
            out.append((m.args[0], "log argument"))
        elif m.op == "tan":
            out.append((Node("cos", (m.args[0],)), "tan pole (cos of its argument)"))
        for a in m.args:
            walk(a)

    walk(n)
    return out


# -- SymPy (built node by node: no text is ever sympified) ----------------------------------

def _sympy_number(v: float) -> Any:
    """A constant as SymPy holds it: an exact integer where it is one, else a 17-digit float."""
    import sympy as sp

    return sp.Integer(int(v)) if v.is_integer() and abs(v) < 2**53 else sp.Float(v, 17)


#: the largest constant a function takes exactly in SymPy (beyond it: in floating point)
EXACT_ARGUMENT_LIMIT = 100.0
#: the one-argument functions as numpy takes them, for constants
_FLOAT_FUNCTIONS: dict[str, Any] = {"exp": np.exp, "log": np.log, "sqrt": np.sqrt, "sin": np.sin, "cos": np.cos,
                                    "tan": np.tan, "tanh": np.tanh, "abs": np.abs, "cbrt": np.cbrt}


def to_sympy(n: Node, symbols: Mapping[str, Any] | None = None) -> Any:
    import sympy as sp

    symbols = symbols or {}
    op = n.op
    if op == "num":
        return _sympy_number(n.value)
    if op == "var":
        return symbols.get(n.name) or sp.Symbol(n.name, real=True)
    args = [to_sympy(a, symbols) for a in n.args]
    simple = {"exp": sp.exp, "log": sp.log, "sqrt": sp.sqrt, "sin": sp.sin, "cos": sp.cos, "tan": sp.tan,
              "tanh": sp.tanh, "abs": sp.Abs, "cbrt": sp.cbrt}
    if op in simple:
        x = args[0]
        # a function of a large constant is taken in floating point: SymPy's exact exp(exp(exp(9)))
        # runs mpmath for hours (a small one stays exact, as SymPy simplifies around it)
        if x.is_number and x.is_real and x.is_finite and abs(float(x)) > EXACT_ARGUMENT_LIMIT:
            with np.errstate(all="ignore"):
                v = float(_FLOAT_FUNCTIONS[op](float(x)))
            if not math.isfinite(v):
                raise ExpressionError(f"the constant {to_string(n)[:60]} is not a finite real number")
            return _sympy_number(v)
        return simple[op](args[0])
    if op == "square":
        return args[0] ** 2
    if op in ("^", "pow"):
        base, power = args
        if base.is_number and power.is_number:      # no variable in either: a constant, taken in
            try:                                    # floating point (SymPy's exact 50^(50^50) would not end)
                v = float(base) ** float(power)
            except (OverflowError, ZeroDivisionError) as err:
                raise ExpressionError(f"the constant {to_string(n)} is not a finite number ({err})") from err
            if isinstance(v, complex) or not math.isfinite(v):
                raise ExpressionError(f"the constant {to_string(n)} is not a finite real number")
            return _sympy_number(v)
        return base ** power
    if op == "neg":
        return -args[0]
    a, b = args
    return {"+": a + b, "-": a - b, "*": a * b, "/": a / b}[op]


def to_sympy_rounded(node: Node, digits: int = 4) -> Any:
    """:func:`to_sympy` with every constant rounded to ``digits`` significant digits, for people
    to read (a model file keeps full precision)."""
    import sympy as sp

    e = to_sympy(node)
    return e.xreplace({f: sp.Float(float(f), digits) for f in e.atoms(sp.Float)})


def from_sympy(e: Any) -> Node:
    """The tree of a SymPy expression made of the allowed operations."""
    import sympy as sp

    if e.is_Symbol:
        return Node("var", name=str(e))
    if e is sp.zoo or e is sp.nan:     # exact arithmetic found no value (tanh(1/0)), where floats give one
        raise ExpressionError(f"the expression's exact value is undefined ({e}: a division by zero?)")
    if e.is_Number:                    # (oo and -oo too: float() gives ±inf)
        v = float(e)
        if v == 0.0 and not e.is_zero:  # an exact constant no float holds (1/8^360, split out of (-8v)^-360)
            raise ExpressionError(f"the constant {str(e)[:40]} is below any float; the expression cannot be rewritten")
        return Node("num", value=v)
    if e is sp.E:
        return Node("exp", (Node("num", value=1.0),))
    if e.is_Add:
        terms = [from_sympy(a) for a in e.args]
        out = terms[0]
        for t in terms[1:]:
            out = Node("+", (out, t))
        return out
    if e.is_Mul:
        num, den = [], []
        for a in e.args:
            if a.is_Pow and a.exp.is_Number and a.exp < 0:
                den.append(from_sympy(a.base ** (-a.exp)))
            else:
                num.append(from_sympy(a))
        out = num[0] if num else Node("num", value=1.0)
        for t in num[1:]:
            out = Node("*", (out, t))
        for t in den:
            out = Node("/", (out, t))
        return out
    if e.is_Pow:
        if e.exp == sp.Rational(1, 2):
            return Node("sqrt", (from_sympy(e.base),))
        if e.exp.is_Number and e.exp < 0:
            return Node("/", (Node("num", value=1.0), from_sympy(e.base ** (-e.exp))))
        return Node("^", (from_sympy(e.base), from_sympy(e.exp)))
    names = {sp.exp: "exp", sp.log: "log", sp.sin: "sin", sp.cos: "cos", sp.tan: "tan", sp.tanh: "tanh",
             sp.Abs: "abs"}
    if e.func in names:
        return Node(names[e.func], (from_sympy(e.args[0]),))
    raise ExpressionError(f"cannot represent {type(e).__name__} in a model expression")


# -- interval arithmetic (conservative bounds over a box) -----------------------------------

def interval(n: Node, box: Mapping[str, tuple[float, float]]) -> tuple[float, float]:
    """A conservative [lo, hi] of ``n`` over the box (may be infinite)."""
    with np.errstate(all="ignore"):
        return _iv(n, box)


def _iv(n: Node, box: Mapping[str, tuple[float, float]]) -> tuple[float, float]:
    op = n.op
    inf = math.inf
    if op == "num":
        return (n.value, n.value)
    if op == "var":
        return box[n.name]
    if op == "neg":
        lo, hi = _iv(n.args[0], box)
        return (-hi, -lo)
    if op in ("+", "-", "*", "/"):
        (a, b), (c, d) = _iv(n.args[0], box), _iv(n.args[1], box)
        if op == "+":
            return (a + c, b + d)
        if op == "-":
            return (a - d, b - c)
        if op == "/":
            if c <= 0 <= d:
                return (-inf, inf)
            c, d = 1 / d, 1 / c
        prods = [x * y for x in (a, b) for y in (c, d)]
        prods = [0.0 if math.isnan(p) else p for p in prods]
        return (min(prods), max(prods))
    if op in ("^", "pow"):
        (a, b), (c, d) = _iv(n.args[0], box), _iv(n.args[1], box)
        if c == d and float(c).is_integer():
            k = int(c)
            if k == 0:
                return (1.0, 1.0)
            if k < 0:
                if a <= 0 <= b:
                    return (-inf, inf)
                lo, hi = _iv(Node("^", (n.args[0], Node("num", value=-k))), box)
                return (min(1 / lo, 1 / hi), max(1 / lo, 1 / hi))
            cands = [a**k, b**k]
            if k % 2 == 0 and a < 0 < b:
                cands.append(0.0)
            return (min(cands), max(cands))
        if a < 0:
            return (-inf, inf)
        cands = [x**y for x in (a, b) for y in (c, d) if not (x == 0 and y < 0)]
        return (min(cands), max(cands)) if len(cands) == 4 else (-inf, inf)
    (a, b), = [_iv(x, box) for x in n.args]
    if op == "exp":
        return (math.exp(min(a, 700)), math.exp(min(b, 700)) if b < 700 else inf)
    if op == "log":
        return (-inf, inf) if a <= 0 else (math.log(a), math.log(b))
    if op == "sqrt":
        return (-inf, inf) if a < 0 else (math.sqrt(a), math.sqrt(b))
    if op == "cbrt":
        return (np.cbrt(a), np.cbrt(b))
    if op == "tanh":
        return (math.tanh(a), math.tanh(b))
    if op == "abs":
        return (0.0 if a <= 0 <= b else min(abs(a), abs(b)), max(abs(a), abs(b)))
    if op == "square":
        cands = [a * a, b * b] + ([0.0] if a < 0 < b else [])
        return (min(cands), max(cands))
    if op in ("sin", "cos"):
        if b - a >= 2 * math.pi:
            return (-1.0, 1.0)
        xs = np.linspace(a, b, 257)
        f = np.sin(xs) if op == "sin" else np.cos(xs)
        return (max(-1.0, float(f.min()) - 0.03 * (b - a)), min(1.0, float(f.max()) + 0.03 * (b - a)))
    return (-inf, inf)                      # tan and anything else: no bound claimed
