"""Mixed-terrain yards: seeded, fenced, the start and the goal on the lanes with the straight way
between them over the field, and the ground a Husky's description prices."""

from __future__ import annotations

import numpy as np
import pytest

from powerfit.core.errors import ConfigError
from powerfit.core.robot import load_platform
from powerfit.sim.yards import YARD_CLEARANCE_M, yard, yard_world


@pytest.mark.parametrize("seed", [0, 7, 41])
def test_a_yard_puts_start_and_goal_on_the_lanes_with_the_field_between(seed: int) -> None:
    assert yard(seed) == yard(seed)
    w = yard_world(seed)
    layer = w.terrain
    assert layer is not None and w.name == f"yard_{seed}"
    layer.check(load_platform("husky_a200"))
    start, goal = np.array(w.start[:2]), np.array(w.goals[0])
    assert layer.names_at(np.array([start, goal])) == ["asphalt", "asphalt"]
    assert np.hypot(*(goal - start)) >= 18.0
    line = start + np.linspace(0, 1, 200)[:, None] * (goal - start)
    assert np.mean(np.array(layer.names_at(line)) != "asphalt") >= 0.5
    assert float(w.clearance(start)) > YARD_CLEARANCE_M - 0.1 and float(w.clearance(goal)) > YARD_CLEARANCE_M - 0.1
    x0, y0, x1, y1 = w.bounds
    assert 34 <= x1 - x0 <= 42.2 and 26 <= y1 - y0 <= 32.2
    assert {"snow", "asphalt", "ice"} <= set(layer.present)


def test_yards_differ_and_a_negative_seed_is_refused() -> None:
    assert yard(1)["terrain"] != yard(2)["terrain"]
    with pytest.raises(ConfigError, match="yard seed -1: must be >= 0"):
        yard(-1)
