"""The thesis NMPC drives the simulated TurtleBot3 to a goal; failures stop the robot."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from powerfit.errors import ControlError
from powerfit.export import load_power_function
from powerfit.nav.nmpc import NMPC, THESIS
from powerfit.sim import Simulator, bundled_world, default_robot
from tests.export.test_export import model_doc


@pytest.fixture(scope="module")
def power(tmp_path_factory) -> object:
    p = tmp_path_factory.mktemp("nmpc") / "m.json"
    p.write_text(json.dumps(model_doc()))
    return load_power_function(p)


def drive(ctrl: NMPC, goal: np.ndarray, start=(-1.5, 0.0, 0.3), steps: int = 400) -> tuple[Simulator, list]:
    sim = Simulator(default_robot(), bundled_world("open_room"), start=start)
    u, sols = (0.0, 0.0), []
    for _ in range(steps):
        s = ctrl.solve(np.array([sim.x, sim.y, sim.theta, sim.soc]), goal, u_prev=u, voltage_v=sim.voltage_v,
                       wheel_limit_radps=float(sim.p.limits.wheel_limit(sim.voltage_v)))
        sols.append(s)
        u = (s.v_mps, s.omega_radps)
        sim.step(*u, THESIS.dt_s / 6)
        if np.hypot(sim.x - goal[0], sim.y - goal[1]) < 0.05:
            break
    return sim, sols


def test_reaches_the_goal_with_the_power_term(power) -> None:
    goal = np.array([1.5, 0.5])
    sim, sols = drive(NMPC(THESIS, power=power), goal)
    assert np.hypot(sim.x - goal[0], sim.y - goal[1]) < 0.05
    assert all(s.success for s in sols) and not sim.collisions
    v = np.array([s.v_mps for s in sols])
    w = np.array([s.omega_radps for s in sols])
    wheels = np.abs(np.concatenate([(2 * v + w * 0.16) / 0.066, (2 * v - w * 0.16) / 0.066]))
    assert wheels.max() <= float(sim.p.limits.wheel_limit(12.3)) + 1e-6
    assert v.max() <= THESIS.v_max_mps + 1e-9 and sols[0].terms["power"] > 0


def test_injected_failure_stops_and_reports(power) -> None:
    ctrl = NMPC(THESIS, power=power)
    s = ctrl.solve(np.array([0.0, 0.0, 0.0, 0.9]), np.array([1.0, 0.0]), fail=True)
    assert (s.v_mps, s.omega_radps) == (0.0, 0.0) and not s.success and "injected" in s.status


def test_power_inputs_must_be_predictable(tmp_path: Path) -> None:
    import casadi as ca

    x = ca.SX.sym("lidar_temperature")
    f = ca.Function("power_w", [x], [6 + x], ["lidar_temperature"], ["power_w"])
    with pytest.raises(ControlError, match="lidar_temperature"):
        NMPC(THESIS, power=f)
