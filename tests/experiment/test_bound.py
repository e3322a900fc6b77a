"""The energy lower bound: below what the simulator spends driving the path, above the idle floor."""

from __future__ import annotations

import numpy as np
import pytest

from powerfit.core.errors import ConfigError
from powerfit.experiment.bound import energy_lower_bound
from powerfit.sim import Simulator, bundled_world, default_platform
from powerfit.sim.power import idle_power_w


def test_straight_line_between_idle_floor_and_a_real_drive() -> None:
    p = default_platform()
    line = np.column_stack([np.linspace(0.0, 2.0, 101), np.zeros(101)])
    b = energy_lower_bound(line, p, voltage_v=12.0, v_max_mps=0.2)
    floor = float(idle_power_w(p, 12.0)) * 2.0 / 0.2              # idle load for the fastest possible time
    assert floor < b.energy_j < 1.5 * floor
    assert b.speeds_mps[0] == 0 and b.speeds_mps[-1] == 0 and b.speeds_mps.max() == pytest.approx(0.2)
    sim = Simulator(p, bundled_world("open_room"), start=(-1.0, 0.0, 0.0))
    while sim.x < 1.0:                                               # full speed, then stop
        sim.step(0.2, 0.0, 0.05)
    sim.step(0.0, 0.0, 1.0)
    assert sim.energy_j > b.energy_j


def test_a_fast_robot_reaches_its_top_speed_and_spends_no_more_than_the_simulator() -> None:
    """On 2 cm segments a 1 m/s Husky climbs to its top speed within its acceleration limit (on a
    grid of 41 speeds it could not pass 0.79 m/s), and driving the line on the simulator at full
    speed spends at least the bound."""
    from powerfit.core.robot import load_platform

    husky = load_platform("husky_a200")
    line = np.column_stack([np.linspace(0.0, 12.0, 601), np.zeros(601)])
    b = energy_lower_bound(line, husky, voltage_v=25.0)
    assert b.speeds_mps.max() == pytest.approx(1.0)
    sim = Simulator(husky, bundled_world("open_field"), start=(-7.0, 0.0, 0.0))       # a 40 x 40 m field
    x0, e0 = sim.x, sim.energy_j
    for _ in range(400):                             # full speed, then stop (1 m/s² brakes in 0.5 m)
        if sim.x >= x0 + 12.0 - 0.5:
            break
        sim.step(1.0, 0.0, 0.05)
    sim.step(0.0, 0.0, 1.5)
    assert sim.x == pytest.approx(x0 + 12.0, abs=0.1) and not sim.collisions
    assert b.energy_j < sim.energy_j - e0 < 1.1 * b.energy_j


def test_a_stray_short_segment_does_not_blow_up_the_speed_grid() -> None:
    from powerfit.core.robot import load_platform

    x = np.r_[np.linspace(0.0, 2.0, 101), 2.0 + 1e-6, np.linspace(2.02, 4.0, 100)]     # one 1 µm segment
    b = energy_lower_bound(np.column_stack([x, 0.0 * x]), load_platform("husky_a200"), voltage_v=25.0)
    assert np.isfinite(b.energy_j) and b.speeds_mps.max() > 0.5


def test_corners_cost_more_and_bad_paths_are_refused() -> None:
    p = default_platform()
    straight = np.column_stack([np.linspace(0.0, 2.0, 101), np.zeros(101)])
    corner = np.vstack([np.column_stack([np.linspace(0.0, 1.0, 51), np.zeros(51)]),
                        np.column_stack([np.ones(50), np.linspace(0.02, 1.0, 50)])])
    assert energy_lower_bound(corner, p).energy_j > energy_lower_bound(straight, p).energy_j
    with pytest.raises(ConfigError, match="path"):
        energy_lower_bound(np.zeros((1, 2)), p)


def test_full_knowledge_bound_pays_for_the_hidden_obstacle() -> None:
    """With every obstacle known the least energy is at least the reference path's (which runs
    through the hidden obstacle) and its route avoids the obstacle the reference path meets."""
    from powerfit.experiment.bound import energy_lower_bound, full_knowledge_bound
    from powerfit.experiment.runner import reference_paths
    from powerfit.sim import Simulator, default_platform, render_map, thesis_world

    p = default_platform()
    w = thesis_world(1)
    volt = float(Simulator(p, w).voltage_v)
    full = full_knowledge_bound(render_map(w), (0.0, 0.0, 0.0), (1.8, 1.8), p, voltage_v=volt, v_max_mps=0.2)
    ref = energy_lower_bound(reference_paths((1,))[1], p, voltage_v=volt, v_max_mps=0.2)
    assert full.energy_j > ref.energy_j and full.length_m > ref.length_m
    assert full.energy_j < 1.2 * ref.energy_j                       # a detour, not a different problem
