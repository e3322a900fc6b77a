"""Controller safety: the thesis's eq. 3.8 has a pole inside the velocity box; a smooth model has none."""

from __future__ import annotations

import pytest

from powerfit.model.expr import parse
from powerfit.model.safety import check_safety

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


@pytest.mark.parametrize("text", [
    "6 + 1e-9/abs(v_mps - 0.0123456789)",            # below 1e-6 W everywhere a sample lands
    "6 + 1e-6*tan(6*v_mps + 1.5)",                   # tan's pole at v = 0.0118
    "6 + 0.001*log(abs(v_mps - 0.0123456789))",      # log of a narrow zero
    "6 + 1e-9/sqrt(abs(v_mps - 0.0123456789))",      # a zero the minimiser reaches only to 1e-5
    "6 + 1e-9/(abs(v_mps - 0.0123456789) + 1e-12)",  # finite, but 1000 W at the near-pole
])
def test_narrow_poles_between_the_samples_are_found(text: str) -> None:
    env = {"v_mps": (-0.07, 0.23), "omega_radps": (-1.1, 1.1), "soc": (0.1, 1.0)}
    rep = check_safety(parse(text, list(env)), env, bound=900.0)
    assert not rep.safe and rep.pole is not None and abs(rep.pole["v_mps"] - 0.012) < 0.001, rep.reasons


def test_a_denominator_that_only_its_interval_brings_to_zero_is_a_note() -> None:
    env = {"v_mps": (-0.07, 0.23)}
    rep = check_safety(parse("6 + 0.1/(v_mps^2 + 0.01)", ["v_mps"]), env)
    assert rep.safe
