"""The simulated battery monitor reads on its own clock, averaging its window, as a real one does:
ingest's energy from a simulated log then matches the simulator's true energy on every robot."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from powerfit.core.robot import Drivetrain, Motor, bundled_platforms, load_platform
from powerfit.ingest.pipeline import ingest_logs
from powerfit.sim import sensors, write_log
from powerfit.sim.api import simulate_teleop


@pytest.fixture(scope="module")
def jackal_run():
    return simulate_teleop(robot=load_platform("jackal"), minutes=1.0, seed=1, epoch_s=1.7e9)


def test_window_means_tile_the_true_energy_exactly(jackal_run) -> None:
    tr, p = jackal_run.sim.trace, jackal_run.params
    period = 1.0 / p.sensors.battery_rate_hz
    times = sensors.battery_times(p, tr, np.random.default_rng(0))
    assert np.all(np.diff(times) == pytest.approx(period))
    assert tr["t_s"][0] <= times[0] < tr["t_s"][0] + period          # its own phase, not the command clock's
    # windows of one period tile the run: their means times the period sum to the true energy
    tiled = np.arange(tr["t_s"][0] - jackal_run.sim.dt_s + period, tr["t_s"][-1] + 1e-9, period)
    energy = sensors.window_mean(tr, "power_w", tiled, period).sum() * period
    covered = tiled[-1] - (tr["t_s"][0] - jackal_run.sim.dt_s)
    assert energy == pytest.approx(jackal_run.sim.energy_j * covered / jackal_run.sim.t_s, rel=2e-3)
    # a zero window reads the value in force at the instant
    at = tr["t_s"][[5, 50, 500]]
    assert np.array_equal(sensors.window_mean(tr, "current_a", at, 0.0), tr["current_a"][[5, 50, 500]])


def _ingested_ratio(run, tmp_path) -> float:
    path = tmp_path / f"{run.params.name}_{run.params.sensors.battery_window_s:g}.bag"
    write_log(run, path, "bag")
    frame = ingest_logs([path], platform=run.params).frame
    return float(frame["power_w"].sum() * np.median(np.diff(frame["t_s"])) / run.sim.energy_j)


@pytest.mark.parametrize("name", bundled_platforms())
def test_ingested_energy_is_within_1_percent_of_the_truth(name: str, tmp_path) -> None:
    run = simulate_teleop(robot=load_platform(name), minutes=1.0, seed=2, epoch_s=1.7e9)
    assert _ingested_ratio(run, tmp_path) == pytest.approx(1.0, abs=0.01)


def test_instantaneous_readings_miss_a_spiky_robots_energy(tmp_path) -> None:
    """The known answer the averaging fixes: a Jackal on the Burger's 9-ohm servos draws 470 W for
    25 ms at each key press, at the start of a command period, and a 30 Hz reading at the instant
    over- or under-samples those spikes by where its clock's phase falls (6-13 % over, measured)."""
    jackal = load_platform("jackal")
    spiky = dataclasses.replace(jackal, motor=Motor(), drivetrain=Drivetrain())
    instant = dataclasses.replace(spiky, sensors=dataclasses.replace(spiky.sensors, battery_average_s=0.0))
    runs = [simulate_teleop(robot=r, minutes=1.0, seed=1, epoch_s=1.7e9) for r in (spiky, instant)]
    assert runs[0].sim.energy_j == pytest.approx(runs[1].sim.energy_j)      # the same drive
    assert _ingested_ratio(runs[0], tmp_path) == pytest.approx(1.0, abs=0.01)
    assert abs(_ingested_ratio(runs[1], tmp_path) - 1.0) > 0.03
