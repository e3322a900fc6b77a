"""Controller safety: the thesis's eq. 3.8 has a pole inside the velocity box; a smooth model has none."""

from __future__ import annotations

import pytest

from powerfit.expr import parse
from powerfit.safety import check_safety

THESIS_EQ_3_8 = "0.693 + 0.404*v*w + 0.196*w^2*(soc^6) + (0.008 + 0.010*sin((v - 0.739)^-3)/(v - 0.222*w))"
BOX = {"v": (0.0, 1.0), "w": (0.0, 1.0), "soc": (0.0, 1.0)}         # normalised inputs, as Eureqa saw them


def test_thesis_expression_has_a_pole() -> None:
    rep = check_safety(parse(THESIS_EQ_3_8, list(BOX)), BOX)
    assert not rep.safe
    assert any("v - 0.222 * w" in r and "pole" in r for r in rep.reasons)
    assert rep.pole is not None and abs(rep.pole["v"] - 0.222 * rep.pole["w"]) < 0.02


def test_smooth_model_is_safe() -> None:
    rep = check_safety(parse("6 + 4*v + 20*v^2 + 0.8*abs(w) + 0.1*tanh(soc)", list(BOX)), BOX)
    assert rep.safe, rep.reasons


@pytest.mark.parametrize(("text", "needle"), [("log(v - 0.5)", "not finite"), ("1/(w - 0.3) + 6", "pole"),
                                              ("exp(60*v)", "|value|")])
def test_unsafe_shapes(text: str, needle: str) -> None:
    rep = check_safety(parse(text, list(BOX)), BOX, bound=1e4)
    assert not rep.safe and any(needle in r for r in rep.reasons)


def test_denominator_away_from_zero_is_safe() -> None:
    rep = check_safety(parse("6 + 1/(2 + v)", list(BOX)), BOX)
    assert rep.safe
