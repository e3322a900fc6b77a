"""The whitelist expression parser: exact round trips, and code is never accepted."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from powerfit.model.expr import ExpressionError, Node, evaluate, from_sympy, interval, parse, to_string, to_sympy

NAMES = ["v_mps", "omega_radps", "soc"]


def nodes() -> st.SearchStrategy[Node]:
    leaf = st.one_of(st.floats(-50, 50, allow_nan=False).filter(lambda v: abs(v) > 1e-3).map(lambda v: Node("num", value=v)),
                     st.sampled_from(NAMES).map(lambda n: Node("var", name=n)))
    return st.recursive(leaf, lambda kids: st.one_of(
        st.tuples(st.sampled_from(["+", "-", "*", "/", "^"]), kids, kids).map(lambda t: Node(t[0], (t[1], t[2]))),
        st.tuples(st.sampled_from(["exp", "tanh", "abs", "neg", "square"]), kids).map(lambda t: Node(t[0], (t[1],)))),
        max_leaves=12)


@settings(max_examples=200, deadline=None)
@given(nodes())
def test_round_trip_is_exact(node: Node) -> None:
    assert parse(to_string(node), NAMES) == node


@settings(max_examples=100, deadline=None)
@given(nodes())
def test_sympy_conversion_preserves_values(node: Node) -> None:
    env = {n: np.array([0.13, -0.4, 0.9]) for n in NAMES}
    a = np.broadcast_to(evaluate(node, env), (3,))
    try:
        back = from_sympy(to_sympy(node))
    except ExpressionError:          # exact arithmetic left the reals (e.g. (-1)^0.5 = I): refused, not wrong
        return
    b = np.broadcast_to(evaluate(back, env), (3,))
    # where floats hold the value: (|v|(2+v))^exp(7.5) underflows to 0 as written, and its exact
    # rewrite (2+v)^1808 |v|^1808 to inf * 0
    ok = np.isfinite(a) & (np.abs(a) < 1e6) & (np.abs(a) > 1e-200)
    assert np.allclose(a[ok], b[ok], rtol=1e-9, atol=1e-9)


def test_a_constant_power_is_a_float_and_refused_where_it_overflows() -> None:
    """A power of constants is taken in floating point: SymPy's exact 50^(50^50) or
    sqrt(2)^(2^52) would not end."""
    import sympy as sp

    assert to_sympy(parse("2^3 * v_mps", NAMES)) == 8 * sp.Symbol("v_mps", real=True)
    assert float(to_sympy(parse("sqrt(2)^(2^4)", NAMES))) == pytest.approx(256.0)
    for text, why in (("50^(50^50)", "not a finite number"), ("sqrt(2)^(2^52)", "not a finite number"),
                      ("(-2)^0.5", "not a finite real number")):
        with pytest.raises(ExpressionError, match=why):
            to_sympy(parse(text, NAMES))


@pytest.mark.parametrize("text", [
    "__import__('os').system('touch /tmp/pwned')", "v_mps.__class__", "(lambda: 1)()", "open('x')",
    "v_mps[0]", "eval('1')", "exec", "1 if v_mps else 2", "v_mps; 1", "globals()", "x + 1", "exp(v_mps, 2)",
])
def test_code_is_refused(text: str) -> None:
    with pytest.raises(ExpressionError):
        parse(text, NAMES)


def test_operon_output_parses() -> None:
    text = "(6.104998 + (0.182604 * ((((-0.388436) * v_mps) + ((-2.102970) * soc)) ^ 2)))"
    node = parse(text, NAMES)
    v = evaluate(node, {"v_mps": np.array(0.1), "soc": np.array(0.5)})
    assert float(v) == pytest.approx(6.104998 + 0.182604 * (-0.388436 * 0.1 - 2.10297 * 0.5) ** 2)


def test_interval_bounds_contain_samples() -> None:
    node = parse("exp(v_mps) * soc - square(omega_radps) / (2 + soc)", NAMES)
    box = {"v_mps": (-0.1, 0.2), "omega_radps": (-1.0, 1.0), "soc": (0.2, 1.0)}
    lo, hi = interval(node, box)
    rng = np.random.default_rng(0)
    env = {k: rng.uniform(a, b, 5000) for k, (a, b) in box.items()}
    vals = evaluate(node, env)
    assert lo <= vals.min() and vals.max() <= hi


def test_an_exact_value_that_is_undefined_is_refused_not_turned_into_nan() -> None:
    """tanh(1/(1-1)): floats give tanh(inf) = 1, exact arithmetic tanh(zoo) = nan — the conversion
    refuses instead of handing back a tree that evaluates to nan (a case the property test below came upon)."""
    one = Node("num", value=1.0)
    node = Node("tanh", (Node("/", (one, Node("-", (one, one)))),))
    with pytest.raises(ExpressionError, match="exact value is undefined"):
        from_sympy(to_sympy(node))


def test_a_constant_function_is_taken_in_floating_point_and_never_runs_for_hours() -> None:
    """exp(exp(exp(9))) of constants made SymPy's exact evaluation compute ln 2 to millions of digits
    (a test drew it and ran for twenty minutes)."""
    node = parse("exp(exp(2.5)) * v_mps + tanh(0.5)", NAMES)
    back = from_sympy(to_sympy(node))
    env = {n: np.array([0.13, 0.4]) for n in NAMES}
    assert np.allclose(evaluate(back, env), np.exp(np.exp(2.5)) * env["v_mps"] + np.tanh(0.5), rtol=1e-12)
    with pytest.raises(ExpressionError, match="not a finite real number"):
        to_sympy(parse("exp(exp(exp(9))) * v_mps", NAMES))


def test_a_constant_no_float_holds_is_refused_not_turned_into_zero() -> None:
    """SymPy splits (-8 v)^-360 into v^-360 / 8^360, and 1/8^360 is below any float: the round trip
    gave 0 where the expression is 7e-7 (a property-test draw); it is refused instead."""
    with pytest.raises(ExpressionError, match="below any float"):
        from_sympy(to_sympy(parse("(-8*v_mps)^(-360)", NAMES)))
