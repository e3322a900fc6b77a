"""The simulator's true power model: calibration targets and physical dependencies."""

from __future__ import annotations

import numpy as np
import pytest

from powerfit.sim import default_platform, true_power_w
from powerfit.sim.power import idle_power_w

P = default_platform()
R, L = P.geometry.wheel_radius_m, P.geometry.wheel_separation_m


def steady(v: float, w: float, volt: float = 11.7, acc: float = 0.0) -> float:
    wl, wr = (2 * v - w * L) / (2 * R), (2 * v + w * L) / (2 * R)
    return float(true_power_w(P, wl, wr, acc / R, acc / R, volt))


@pytest.mark.parametrize(("v", "w", "target"), [(0.0, 0.0, 6.0), (0.1, 0.0, 6.8), (0.2, 0.0, 7.8), (0.0, 1.0, 7.2)])
def test_calibration_targets(v: float, w: float, target: float) -> None:
    assert steady(v, w) == pytest.approx(target, abs=0.05)


def test_power_depends_on_acceleration() -> None:
    assert steady(0.1, 0.0, acc=0.3) > steady(0.1, 0.0) + 0.05


def test_power_depends_on_voltage() -> None:
    assert steady(0.1, 0.0, volt=12.3) > steady(0.1, 0.0, volt=11.2)
    assert idle_power_w(P, 12.3) - idle_power_w(P, 11.2) == pytest.approx(2 * P.motor.idle_current_a * 1.1)


def test_no_regeneration() -> None:
    # hard braking from 0.2 m/s: the motors never return power, total stays at or above idle
    assert steady(0.2, 0.0, acc=-2.0) >= float(idle_power_w(P, 11.7)) - 1e-12


def test_reverse_costs_like_forward() -> None:
    assert steady(-0.06, 0.0) == pytest.approx(steady(0.06, 0.0), rel=1e-9)


def test_turning_costs_more_than_straight() -> None:
    assert steady(0.1, 0.5) > steady(0.1, 0.0)
    assert np.isfinite(steady(0.0, -2.0))
