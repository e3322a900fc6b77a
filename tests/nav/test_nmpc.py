"""The thesis NMPC drives the simulated TurtleBot3 to a goal; failures stop the robot."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from powerfit.core.errors import ConfigError, ControlError
from powerfit.export import load_power_function
from powerfit.nav.layout import ParamLayout
from powerfit.nav.nmpc import (
    CONTROLLER_SMOOTH_ABS,
    FAST,
    NMPC,
    THESIS,
    ShootingMPC,
    guard_points,
)
from powerfit.nav.powerterm import cruise_energy_per_m
from powerfit.nav.shooting import Problem, _shift
from powerfit.sim import Simulator, bundled_world, default_platform
from tests.export.test_export import model_doc


@pytest.fixture(scope="module")
def power(tmp_path_factory) -> object:
    p = tmp_path_factory.mktemp("nmpc") / "m.json"
    p.write_text(json.dumps(model_doc()))
    return load_power_function(p, smooth_abs=CONTROLLER_SMOOTH_ABS)


def drive(ctrl: NMPC, goal: np.ndarray, start=(-1.5, 0.0, 0.3), steps: int = 400,
          period: float = THESIS.dt_s / 6) -> tuple[Simulator, list]:
    sim = Simulator(default_platform(), bundled_world("open_room"), start=start)
    u, sols = (0.0, 0.0), []
    for _ in range(steps):
        s = ctrl.solve(np.array([sim.x, sim.y, sim.theta, sim.soc]), goal, u_prev=u, voltage_v=sim.voltage_v,
                       wheel_limit_radps=float(sim.p.limits.wheel_limit(sim.voltage_v)))
        sols.append(s)
        u = (s.v_mps, s.omega_radps)
        sim.step(*u, period)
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


def test_a_failed_solve_stops_and_reports(power) -> None:
    ctrl = NMPC(THESIS, power=power)

    def broken(**_kw):
        raise RuntimeError("Error in Function::call for 'mpc' [IpoptInterface] at .../casadi/core/function.cpp")

    ctrl.mpc._solver = broken
    s = ctrl.solve(np.array([0.0, 0.0, 0.0, 0.9]), np.array([1.0, 0.0]), voltage_v=11.8)
    assert (s.v_mps, s.omega_radps) == (0.0, 0.0) and not s.success and "IpoptInterface" in s.status


def test_power_inputs_must_be_predictable(tmp_path: Path) -> None:
    import casadi as ca

    x = ca.SX.sym("lidar_temperature")
    f = ca.Function("power_w", [x], [6 + x], ["lidar_temperature"], ["power_w"])
    with pytest.raises(ControlError, match="lidar_temperature"):
        NMPC(THESIS, power=f)


def test_a_model_on_the_motion_onset_terms_solves() -> None:
    """A model on ``moving`` and ``turning`` (a skid-steer's dry friction and scrub) builds into
    the controller's symbolic problem, and the first move heads for the goal."""
    import casadi as ca

    m, t = ca.SX.sym("m"), ca.SX.sym("t")
    f = ca.Function("power_w", [m, t], [1 + 3 * m + 5 * t], ["moving", "turning"], ["power_w"])
    ctrl = NMPC(THESIS, power=f)
    s = ctrl.solve(np.array([0.0, 0.0, 0.0, 0.9]), np.array([1.0, 0.0]), voltage_v=11.8)
    assert s.success, s.status
    assert s.v_mps > 0.05 and abs(s.omega_radps) < 0.2
    geo = default_platform().geometry
    for v, w in [(0.0, 0.0), (0.1, 0.0), (0.0, 0.5), (0.1, 0.02)]:
        moving, turning = geo.onset(*geo.wheel_speeds(v, w), w)
        assert ctrl.predicted_power((v, w), (v, w), 0.9, 12.0) == pytest.approx(1 + 3 * moving + 5 * turning, abs=1e-12)
    assert ctrl.predicted_power((0.0, 0.0), (0.0, 0.0), 0.9, 12.0) == pytest.approx(1.0)    # at rest: neither term


@pytest.mark.parametrize("transcription", ["single", "multiple"])
@pytest.mark.parametrize("settings", [THESIS, FAST, replace(FAST, control_horizon=4)], ids=["thesis", "fast", "fast-Nc4"])
def test_fatrop_and_ipopt_agree(power, settings, transcription) -> None:
    """Ipopt (single shooting) and fatrop, in one dense stage or in its stage-wise multiple-shooting
    layout, solve the same problem: the same moves, and the same predicted path."""
    first, paths = [], []
    for solver in ("ipopt", "fatrop"):
        t = transcription if solver == "fatrop" else "single"
        ctrl, u = NMPC(replace(settings, solver=solver, transcription=t), power=power), (0.0, 0.0)
        assert ctrl.mpc.multiple == (t == "multiple" and settings.control_horizon > 1)
        for _ in range(3):
            s = ctrl.solve(np.array([0.0, 0.0, 0.0, 0.9]), np.array([0.5, 0.1]), u_prev=u, voltage_v=11.8)
            u = (s.v_mps, s.omega_radps)
        assert s.success, s.status
        first.append(u)
        paths.append(s.predicted)
    assert np.allclose(first[0], first[1], atol=1e-4)
    assert paths[0].shape == paths[1].shape == (settings.horizon + 1, 4)
    assert np.allclose(paths[0], paths[1], atol=1e-3)


def test_seeds_leave_a_parked_local_minimum(power) -> None:
    """Facing away from the goal, standing still is a stationary point of the thesis cost (at
    v = 0 turning does not move the predicted positions). Warm-started from rest the solver
    parks there; the seeded start finds a turning arc of clearly lower cost."""
    state, goal = np.array([0.0, 0.0, 2.5, 0.9]), np.array([0.6, 0.0])
    parked = NMPC(replace(THESIS, seed_levels=None), power=power).solve(state, goal, voltage_v=11.8)
    seeded_ctrl = NMPC(THESIS, power=power)
    seeded = seeded_ctrl.solve(state, goal, voltage_v=11.8)
    assert parked.success and seeded.success
    assert parked.v_mps < 1e-3
    assert seeded.v_mps > 0.05 and abs(seeded.omega_radps) > 0.3
    assert seeded.cost < 0.9 * parked.cost and seeded_ctrl.mpc.seeded == 1


@pytest.mark.parametrize(("solver", "multiple"), [("ipopt", False), ("fatrop", False), ("fatrop", True)],
                         ids=["ipopt", "fatrop", "fatrop-multiple"])
def test_receding_horizon_matches_lqr_on_a_linear_problem(solver, multiple) -> None:
    """Lateral error of a unicycle at 0.2 m/s, linearised: e_y' = v·e_θ, e_θ' = ω. Unconstrained,
    quadratic cost: the receding-horizon controller (the NMPC's transcription, horizon 20) must
    land within 1.2x of the infinite-horizon LQR cost, from the same start."""
    import casadi as ca
    from scipy.linalg import solve_discrete_are

    v, dt = 0.2, 0.2
    A = np.array([[1.0, v * dt], [0.0, 1.0]])
    B = np.array([[0.5 * v * dt * dt], [dt]])
    Q, R = np.diag([10.0, 1.0]), np.array([[0.5]])
    P = solve_discrete_are(A, B, Q, R)
    x0 = np.array([0.3, -0.2])
    lqr_cost = float(x0 @ P @ x0)

    def step(k, x, u, before, p):
        return ca.mtimes(ca.DM(A), x) + ca.mtimes(ca.DM(B), u), None

    def stage(k, x_next, u, before, p, aux):
        x = ca.solve(ca.DM(A), x_next - ca.mtimes(ca.DM(B), u))     # the state the move started from
        return {"x": ca.bilin(ca.DM(Q), x, x), "u": ca.bilin(ca.DM(R), u, u)}

    problem = Problem(ParamLayout.of(x0=2, u_prev=1), step, stage, {"x": 1.0, "u": 1.0}, horizon=20,
                      control_horizon=20, lbu=np.array([-1e3]), ubu=np.array([1e3]))
    mpc = ShootingMPC(problem, solver=solver, multiple=multiple)
    x, cost = x0.copy(), 0.0
    for _ in range(200):
        s = mpc.solve(np.concatenate([x, [0.0]]))
        assert s.success, s.status
        u = np.array([s.v_mps])
        cost += float(x @ Q @ x + u @ R @ u)
        x = A @ x + B @ u
    assert np.linalg.norm(x) < 1e-4                                   # regulated to zero
    assert lqr_cost <= cost <= 1.2 * lqr_cost, (cost, lqr_cost)


def test_energy_mode_prices_progress(power) -> None:
    lam = cruise_energy_per_m(power, default_platform().geometry)
    assert 20 < lam < 80                          # ≈ 6–8 W over ≤ 0.2 m/s: tens of joules a metre
    goal = np.array([1.5, 0.0])
    e = {}
    for mode in ("power", "energy"):
        sim, sols = drive(NMPC(replace(FAST, mode=mode), power=power), goal, start=(-1.5, 0.0, 0.0), steps=600,
                          period=FAST.control_period_s)
        assert np.hypot(sim.x - goal[0], sim.y - goal[1]) < 0.05 and all(s.success for s in sols)
        e[mode] = sim.energy_j
    assert e["energy"] <= e["power"] * 1.01, e    # pricing time on the idle load never costs energy


def test_energy_scale_zero_is_plain_tracking(power) -> None:
    """The navigator sets the energy term aside (scale 0) while the robot makes no progress: the
    controller then solves exactly the problem without a power term; at scale 1 its cost differs."""
    energy = NMPC(replace(FAST, mode="energy", w_energy=1.0), power=power)
    plain = NMPC(replace(FAST, mode="energy"), power=None)
    x0, goal = np.array([0.0, 0.0, 0.8, 0.9]), np.array([1.0, 0.0])
    eased = energy.solve(x0, goal, energy_scale=0.0, voltage_v=12.0)
    base = plain.solve(x0, goal, voltage_v=12.0)
    assert eased.terms["energy"] == pytest.approx(0.0, abs=1e-9) and eased.cost == pytest.approx(base.cost, rel=1e-4)
    assert (eased.v_mps, eased.omega_radps) == pytest.approx((base.v_mps, base.omega_radps), abs=1e-3)
    full = energy.solve(x0, goal, voltage_v=12.0)
    assert full.terms["energy"] != pytest.approx(0.0, abs=1e-3)


def test_guard_points_keep_the_nearest_return_per_sector() -> None:
    scan = np.array([[1.0, 0.0], [0.5, 0.0], [0.0, 0.7], [-0.3, 0.0], [-2.0, 0.0], [0.0, -0.9]])
    g = guard_points(scan, np.zeros(2), 4)
    assert {tuple(p) for p in g} == {(0.5, 0.0), (0.0, 0.7), (-0.3, 0.0), (0.0, -0.9)}
    assert guard_points(np.zeros((0, 2)), np.zeros(2), 6).shape == (0, 2)


def test_jit_compiles_once_and_solves_the_same(power, tmp_path, monkeypatch) -> None:
    """--jit: the NLP's functions compiled to C give the interpreted solution; the library is
    cached under the hash of its source, so a second controller compiles nothing."""
    import shutil

    if shutil.which("gcc") is None:
        pytest.skip("no gcc on PATH")
    monkeypatch.setenv("POWERFIT_CACHE_DIR", str(tmp_path))
    state, goal = np.array([0.0, 0.0, 0.1, 0.9]), np.array([0.6, 0.3])
    plain = NMPC(THESIS, power=power).solve(state, goal, u_prev=(0.1, 0.0), voltage_v=11.8)
    first = NMPC(replace(THESIS, jit=True), power=power)
    libs = sorted((tmp_path / "casadi").glob("*.so"))
    assert len(libs) == 2                                      # the NLP, and the helpers (terms, seed scores)
    stamps = [p.stat().st_mtime_ns for p in libs]
    again = NMPC(replace(THESIS, jit=True), power=power)
    assert sorted((tmp_path / "casadi").glob("*.so")) == libs and [p.stat().st_mtime_ns for p in libs] == stamps
    for ctrl in (first, again):
        s = ctrl.solve(state, goal, u_prev=(0.1, 0.0), voltage_v=11.8)
        assert s.success and np.allclose([s.v_mps, s.omega_radps], [plain.v_mps, plain.omega_radps], atol=1e-8)


def test_jit_without_a_compiler_is_refused(power, tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("POWERFIT_CACHE_DIR", str(tmp_path))       # nothing cached: it must compile
    monkeypatch.setenv("PATH", "/nonexistent")
    with pytest.raises(ConfigError, match="gcc"):
        NMPC(replace(THESIS, jit=True), power=power)


def test_warm_start_shifts_by_the_time_that_passed() -> None:
    z = np.array([1.0, 10.0, 2.0, 20.0, 3.0, 30.0])             # three moves of two inputs
    assert np.allclose(_shift(z, 2), [2, 20, 3, 30, 3, 30])     # a whole move
    assert np.allclose(_shift(z, 2, 0.5), [1.5, 15, 2.5, 25, 3, 30])
    assert np.allclose(_shift(z, 2, 0.0), z)
    assert NMPC(FAST).mpc.shift == pytest.approx(0.5) and NMPC(THESIS).mpc.shift == 1.0


def test_multiple_shooting_is_refused_for_other_solvers() -> None:
    with pytest.raises(ConfigError, match=r"multiple shooting .* is for fatrop"):
        replace(FAST, transcription="multiple")
    with pytest.raises(ConfigError, match="transcription 'double'"):
        replace(FAST, solver="fatrop", transcription="double")


def test_solution_reports_the_power_model_on_its_first_move(power) -> None:
    """The log's predicted power comes from the solve (the stage-0 power the cost used): it must be
    what the power model gives for the returned move after u_prev, at that SoC and voltage."""
    ctrl = NMPC(FAST, power=power)
    s = ctrl.solve(np.array([0.0, 0.0, 0.0, 0.8]), np.array([0.5, 0.2]), u_prev=(0.05, 0.1), voltage_v=11.6)
    assert s.success
    expected = ctrl.predicted_power((s.v_mps, s.omega_radps), (0.05, 0.1), 0.8, 11.6)
    assert np.isfinite(expected) and abs(s.first_aux - expected) < 1e-6 * max(1.0, abs(expected))


def test_withdrawn_solver_is_refused_with_the_reason() -> None:
    with pytest.raises(ConfigError, match=r"sqpmethod.*does not converge.*choose ipopt or fatrop"):
        replace(THESIS, solver="sqpmethod")
