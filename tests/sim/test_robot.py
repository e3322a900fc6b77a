"""Simulator dynamics: limits, battery bookkeeping, collisions, determinism, other robots."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from powerfit.core.robot import Battery, Geometry, RobotDescription
from powerfit.sim import Simulator, bundled_world, default_platform, simulate_teleop, wheel_targets
from powerfit.sim.power import idle_power_w

P = default_platform()


def test_charge_times_voltage_equals_energy(teleop_run) -> None:
    tr, dt = teleop_run.sim.trace, teleop_run.sim.dt_s
    energy = np.sum(tr["power_w"]) * dt
    vi = np.sum(tr["voltage_v"] * tr["current_a"]) * dt
    assert vi == pytest.approx(energy, rel=0.01)
    # coulomb counting: the SoC drop is the charge drawn
    charge_ah = np.sum(tr["current_a"]) * dt / 3600
    soc_drop = P.battery.soc_at_ocv(12.3) - tr["soc"][-1]
    assert soc_drop * P.battery.capacity_ah == pytest.approx(charge_ah, rel=1e-6)


def test_wheel_limits_never_exceeded(teleop_run) -> None:
    tr = teleop_run.sim.trace
    cap = P.limits.wheel_limit(tr["voltage_v"].max())
    assert np.abs(tr["wl"]).max() <= cap + 1e-9
    assert np.abs(tr["wr"]).max() <= cap + 1e-9
    acc = np.abs(np.concatenate([tr["acc_l"], tr["acc_r"]]))
    assert acc.max() <= P.limits.wheel_accel_max_radps2 + 1e-6


def test_high_commands_fall_short_at_low_voltage() -> None:
    # thesis 3.6.1: at high commands the measured speed falls short of the command
    sim = Simulator(P, bundled_world("open_room"), start=(-1.8, 0.0, 0.0), voltage0_v=11.1)
    for _ in range(20):
        sim.step(0.22, 0.0, 0.1)
    assert sim.trace["v"][-1] < 0.2108 * 0.96           # below the firmware clamp
    assert sim.trace["v"][-1] == pytest.approx(P.limits.wheel_limit(sim.voltage_v) * P.geometry.wheel_radius_m, rel=0.02)
    slow = Simulator(P, bundled_world("open_room"), start=(-1.8, 0.0, 0.0))
    for _ in range(20):
        slow.step(0.05, 0.0, 0.1)
    assert slow.trace["v"][-1] == pytest.approx(0.05, rel=0.02)  # low commands are met


def test_wheel_targets_follow_eq_3_5_3_6() -> None:
    wl, wr = wheel_targets(P, 0.1, 0.5, 12.0)
    assert wr == pytest.approx((2 * 0.1 + 0.5 * 0.16) / (2 * 0.033))
    assert wl == pytest.approx((2 * 0.1 - 0.5 * 0.16) / (2 * 0.033))


def test_collision_stops_and_is_reported() -> None:
    sim = Simulator(P, bundled_world("open_room"), start=(1.6, 0.0, 0.0))
    for _ in range(60):
        sim.step(0.2, 0.0, 0.1)
    assert sim.collisions, "driving into the wall must be reported"
    assert sim.x < 2.0 - 0.025 - P.geometry.robot_radius_m + 0.01
    assert abs(sim.trace["v"][-1]) < 1e-9


def test_same_seed_same_run() -> None:
    a = simulate_teleop(minutes=0.5, seed=11)
    b = simulate_teleop(minutes=0.5, seed=11)
    c = simulate_teleop(minutes=0.5, seed=12)
    assert np.array_equal(a.sim.trace["x"], b.sim.trace["x"])
    assert np.array_equal(a.sim.trace["power_w"], b.sim.trace["power_w"])
    assert not np.array_equal(a.sim.trace["x"], c.sim.trace["x"])


def test_a_made_up_robot_runs() -> None:
    heavy = RobotDescription(name="heavy", geometry=Geometry(wheel_radius_m=0.05, wheel_separation_m=0.3,
                                                       robot_radius_m=0.2, mass_kg=5.0, yaw_inertia_kgm2=0.1),
                        motor=dataclasses.replace(P.motor, coulomb_friction_nm=0.1),
                        battery=Battery(cells_series=4, capacity_ah=5.0), limits=P.limits,
                        drivetrain=P.drivetrain, electronics=P.electronics, sensors=P.sensors)
    sim = Simulator(heavy, bundled_world("open_room"), voltage0_v=16.4)
    for _ in range(50):
        sim.step(0.1, 0.0, 0.1)
    assert sim.voltage_v > 14.0 and sim.x > 0.4
    base = Simulator(P, bundled_world("open_room"))
    for _ in range(50):
        base.step(0.1, 0.0, 0.1)

    def motion_j(s: Simulator) -> float:      # energy above the standstill draw
        idle = idle_power_w(s.p, s.trace["voltage_v"])
        return float(np.sum(s.trace["power_w"] - idle) * s.dt_s)

    assert motion_j(sim) > motion_j(base) > 0      # heavier, with more friction: more energy to move


def test_full_discharge_goes_from_12_3_to_11_2_v() -> None:
    small = dataclasses.replace(P, battery=dataclasses.replace(P.battery, capacity_ah=0.05))
    run = simulate_teleop(robot=small, full_discharge=True, seed=2)
    tr = run.sim.trace
    assert tr["voltage_v"][0] > 12.1
    assert 11.0 < np.median(tr["voltage_v"][-200:]) <= 11.25


def test_trace_grows_by_appending_and_reads_back_every_step() -> None:
    """The trace's buffers double as they fill; what comes back is every appended step, in order,
    read-only, and the last step's current and mean power are kept on the simulator."""
    sim = Simulator(P, bundled_world("open_room"), start=(0.0, 0.0, 0.0), seed=3)
    steps = []
    for k in range(300):                                   # 300 × 0.2 s = 12 000 physics steps
        n0 = len(sim.trace)
        sim.step(0.1 + 0.0002 * k, 0.3, 0.2)
        steps.append(sim.trace["power_w"][n0:].copy())
        assert sim.step_power_w == pytest.approx(float(np.mean(steps[-1])))
        assert sim.current_a == sim.trace["current_a"][-1]
    pw = sim.trace["power_w"]
    assert len(sim.trace) == pw.size == 12_000 and np.array_equal(pw, np.concatenate(steps))
    assert np.all(np.diff(sim.trace["t_s"]) > 0)
    with pytest.raises(ValueError):
        pw[0] = 0.0
