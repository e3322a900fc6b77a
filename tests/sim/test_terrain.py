"""The simulator on terrain: the power of the ground under the robot's true position, the
terrain each step drove on, and each terrain's share of the run's distance and energy."""

from __future__ import annotations

import numpy as np
import pytest

from powerfit.core.errors import ConfigError
from powerfit.core.robot import load_platform
from powerfit.sim import Simulator, resolve_world, true_power_w
from powerfit.sim.robot import terrain_shares
from powerfit.sim.world import world_from_dict

HUSKY = load_platform("husky_a200")


def _strip(*, snow_from: float) -> object:
    """An open 20 x 4 m yard: asphalt, then snow from x = ``snow_from``."""
    return world_from_dict({"name": "strip", "start": [1.0, 2.0, 0.0], "obstacles": [],
                            "terrain": {"default": "asphalt", "regions": [
                                {"class": "snow", "polygon": [[snow_from, -5], [40, -5], [40, 9], [snow_from, 9]]}]}})


def test_the_robot_draws_the_power_of_the_ground_under_it() -> None:
    sim = Simulator(HUSKY, _strip(snow_from=6.0))
    sim.step(0.8, 0.0, 4.0)                      # up to speed on asphalt
    sim.step(0.8, 0.0, 6.0)                      # over onto the snow at x = 6
    tr = sim.trace
    ground = tr["terrain"].astype(int)
    on_snow = tr["x"] >= 6.0
    assert np.array_equal(ground == 1, on_snow)  # class 1 is snow, exactly where the true pose is
    for k, name in ((0, "asphalt"), (1, "snow")):
        at = ground == k
        # (the simulator holds each step's voltage from its start; the trace's sags within it by ~1 %)
        expect = true_power_w(HUSKY.on_terrain(name), tr["wl"][at], tr["wr"][at], tr["acc_l"][at], tr["acc_r"][at],
                              tr["voltage_v"][at])
        np.testing.assert_allclose(tr["power_w"][at], expect, rtol=0.015)
        other = true_power_w(HUSKY.on_terrain("asphalt" if k else "snow"), tr["wl"][at], tr["wr"][at],
                             tr["acc_l"][at], tr["acc_r"][at], tr["voltage_v"][at])
        assert np.mean(np.abs(other - tr["power_w"][at]) / tr["power_w"][at]) > 0.15
    cruise = np.abs(tr["v"]) > 0.79
    assert np.mean(tr["power_w"][cruise & on_snow]) > 1.8 * np.mean(tr["power_w"][cruise & ~on_snow])
    shares = terrain_shares(sim)
    assert set(shares) == {"asphalt", "snow"}
    assert sum(s["distance_share"] for s in shares.values()) == pytest.approx(1.0)
    assert sum(s["energy_j"] for s in shares.values()) == pytest.approx(sim.energy_j)
    assert shares["snow"]["energy_share"] > shares["snow"]["distance_share"]


def test_a_world_without_terrain_records_none_and_a_robot_without_terrain_is_refused() -> None:
    sim = Simulator(HUSKY, resolve_world("open_field"))
    sim.step(0.5, 0.0, 1.0)
    assert np.all(sim.trace["terrain"] == -1) and terrain_shares(sim) == {}
    with pytest.raises(ConfigError, match=r"terrain_yard\.yaml: a terrain world .* turtlebot3_burger's description has "
                                          r"no terrain: section"):
        Simulator(load_platform("turtlebot3_burger"), resolve_world("terrain_yard"))
