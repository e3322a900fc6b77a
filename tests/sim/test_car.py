"""A car-like robot (drive: ackermann): its turning radius holds in the description, the
simulator, the NMPC and the reference planner, and ingest derives no wheel speeds for it."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from powerfit.core.errors import ConfigError
from powerfit.core.robot import Geometry, load_platform, robot_from_dict
from powerfit.ingest.pipeline import ingest_logs
from powerfit.sim import Simulator, bundled_world, simulate_teleop, write_log

CAR = load_platform("f1tenth")
R = CAR.geometry.min_turn_radius_m


def test_the_cars_tightest_turn_and_a_description_that_mixes_drives() -> None:
    assert R == pytest.approx(0.3302 / np.tan(0.4189))
    assert Geometry().min_turn_radius_m == 0.0
    with pytest.raises(ConfigError, match=r"a car .* gives wheelbase_m and steer_max_rad, and only a car"):
        robot_from_dict({"geometry": {"wheelbase_m": 0.3}})
    with pytest.raises(ConfigError, match="gives wheelbase_m and steer_max_rad"):
        robot_from_dict({"geometry": {"drive": "ackermann", "wheelbase_m": 0.3}})


def test_the_simulated_car_never_turns_tighter_nor_in_place() -> None:
    sim = Simulator(CAR, bundled_world("open_field"), start=(0.0, 0.0, 0.0))
    sim.step(0.0, 1.0, 2.0)                                     # a spin: a car stands
    assert abs(sim.theta) < 1e-9 and np.hypot(sim.x, sim.y) < 1e-9
    sim.step(1.0, 4.0, 3.0)                                     # full lock at 1 m/s: the radius, not 0.25 m
    tr = sim.trace
    moving = np.abs(tr["v"]) > 0.5
    assert np.median(np.abs(tr["v"][moving] / tr["omega"][moving])) == pytest.approx(R, rel=0.02)


def test_teleop_keeps_the_turning_radius_and_ingest_derives_no_wheel_speeds(tmp_path: Path) -> None:
    run = simulate_teleop(robot=CAR, minutes=1.0, seed=2, epoch_s=1.7e9)
    tr = run.sim.trace
    assert np.max(np.abs(tr["omega"]) - np.abs(tr["v"]) / R) < 0.01     # wheel slip's noise, no more
    write_log(run, tmp_path / "car.bag", "bag")
    table = ingest_logs(tmp_path / "car.bag", platform=CAR)
    frame = table.frame
    assert frame["wheel_left_radps"].isna().all() and frame["wheel_right_radps"].isna().all()
    assert "not derived" in table.meta["joint_states_unit"]
    assert frame["moving"].max() > 0.9                                   # the onset still from its motion
    from powerfit.fit.search import default_features

    assert not {"wheel_left_radps", "wheel_right_radps"} & set(default_features(table, "power_w"))


def _curvature(path: np.ndarray, step: int = 10) -> np.ndarray:
    """Menger curvature of points ``step`` apart along a path."""
    a, b, c = path[:-2 * step], path[step:-step], path[2 * step:]
    ab, bc, ca = (np.linalg.norm(u - w, axis=1) for u, w in ((a, b), (b, c), (c, a)))
    cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    return 2 * cross / np.maximum(ab * bc * ca, 1e-12)


def test_nav_plans_arcs_the_car_can_drive_and_drives_them() -> None:
    from powerfit.mission import NavRequest, navigate

    out = navigate(NavRequest(world="thesis_config1", platform=CAR, power_term=False, profile="fast"))
    assert out.summary["success"] and out.summary["collisions"] == 0
    assert out.summary["planner"].startswith("reeds_shepp")
    assert np.max(_curvature(out.reference.path)) < 1.05 / R            # no corner tighter than the car turns
    log = out.result.log
    assert np.max(np.abs(log["omega_radps"]) - np.abs(log["v_mps"]) / R) < 1e-4     # the NMPC's constraint
    square = dataclasses.replace(CAR, geometry=dataclasses.replace(CAR.geometry, drive="differential",
                                                                   wheelbase_m=None, steer_max_rad=None))
    assert square.geometry.min_turn_radius_m == 0.0


def test_the_energy_lattice_refuses_a_car() -> None:
    """The lattice's routes turn in place: a car's is planned with the shortest objective instead."""
    from powerfit.routes import lattice_reference
    from powerfit.sim import known_map

    with pytest.raises(ConfigError, match=r"f1tenth \(a car, turning radius 0.742 m\) cannot; .*--objective shortest"):
        lattice_reference(known_map(bundled_world("thesis_config1")), (0.0, 0.0, 0.0), (1.8, 1.8),
                          lambda *a: 1.0, CAR, v_max_mps=1.0, omega_max_radps=1.0, accel_mps2=1.0)
