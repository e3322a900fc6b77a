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


def test_a_measurement_is_written_without_a_floats_noise() -> None:
    from powerfit.core.numbers import measured

    got = measured({"time_s": 36.199999999999974, "energy_j": [315.04178523, 1e-12 / 3], "n": 3, "ok": True,
                    "inf": float("inf"), "name": "x"})
    assert got == {"time_s": 36.2, "energy_j": [315.0417852, 3.333333333e-13], "n": 3, "ok": True,
                   "inf": float("inf"), "name": "x"}
