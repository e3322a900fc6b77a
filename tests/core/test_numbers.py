"""What counts as a number read from a file, and how a refused one is named."""

from __future__ import annotations

import numpy as np
import pytest

from powerfit.core.numbers import brief, finite_number


@pytest.mark.parametrize(("value", "ok"), [
    (1, True), (-2.5, True), (np.int64(3), True), (np.float32(0.5), True),     # numpy's scalars, as code passes them
    (10**400, False), (float("nan"), False), (float("inf"), False),          # beyond a float; not finite
    (True, False), (np.bool_(True), False), ("1", False), (None, False), ([1], False),
])
def test_finite_number(value: object, ok: bool) -> None:
    assert finite_number(value) is ok


def test_brief_keeps_a_short_value_and_cuts_a_long_one_saying_how_long() -> None:
    assert brief(0.25) == "0.25" and brief("east") == "'east'"
    assert brief(10**400) == "1" + "0" * 19 + "… (401 characters)"
