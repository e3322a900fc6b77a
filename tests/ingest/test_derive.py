"""Derived quantities against known answers."""

from __future__ import annotations

import numpy as np
import pytest

from powerfit.ingest import derive


def test_power_sign_convention_detected() -> None:
    v, i = np.full(10, 12.0), np.full(10, 0.5)
    p, cur, note = derive.power_with_sign(v, -i)
    assert np.allclose(p, 6.0) and np.allclose(cur, 0.5) and "flipped" in note
    p, _, note = derive.power_with_sign(v, i)
    assert np.allclose(p, 6.0) and "kept" in note


def test_percentage_scales() -> None:
    volt = np.linspace(12.3, 12.0, 100)
    soc, why = derive.soc_from_percentage(volt / 11.1, volt)
    assert soc is None and "11.1" in why
    soc, why = derive.soc_from_percentage(np.linspace(90, 80, 100), volt)
    assert soc is not None and soc[0] == pytest.approx(0.9) and "0-100" in why
    soc, why = derive.soc_from_percentage(np.linspace(0.9, 0.8, 100), volt)
    assert soc is not None and soc[-1] == pytest.approx(0.8)


def test_coulomb_counting() -> None:
    t = np.arange(0, 3600.0, 1.0)
    soc = derive.soc_coulomb(t, np.full(t.size, 0.9), 1.0, 1.8)
    assert soc[-1] == pytest.approx(1 - 0.9 * 3599 / 3600 / 1.8)


def test_wheel_unit_detection() -> None:
    v = np.linspace(-0.2, 0.2, 200)
    k, note = derive.wheel_speed_unit(v / 0.033, v, 0.033)
    assert k == 1.0 and "rad/s" in note
    k, note = derive.wheel_speed_unit(v.copy(), v, 0.033)
    assert k == pytest.approx(1 / 0.033) and "m/s" in note


def test_derivative_of_a_ramp() -> None:
    y = 0.3 * np.arange(100) / 10.0
    assert np.allclose(derive.derivative(y, 10.0), 0.3)
