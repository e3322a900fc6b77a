"""Energy-aware reference paths: known answers on an open map, turning avoided where the model
makes it dear, nothing changed where idle power dominates, and bad models refused."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from powerfit.core.errors import ControlError, PlanningError
from powerfit.core.maps import OccupancyMap
from powerfit.core.robot import default_platform
from powerfit.nav.energy_plan import energy_aware_path
from powerfit.nav.planning import inflate, reference_inflation_m
from powerfit.sim.mapgen import generate


def _model(expr, names=("v_mps", "omega_radps")) -> ca.Function:
    syms = [ca.SX.sym(n) for n in names]
    return ca.Function("power", syms, [expr(*syms)], list(names), ["power_w"])


def _open(size_m: float = 3.0) -> OccupancyMap:
    n = round(size_m / 0.05)
    return OccupancyMap(np.zeros((n, n)), 0.05, (0.0, 0.0))


def test_a_straight_run_costs_its_cells_at_the_least_energy_speed() -> None:
    """P = 2 + 50 v²: energy per metre (2 + 50 v²)/v is least at v = 0.2 m/s, 20 J/m; 2.0 m
    straight along x is 20 cells of 0.1 m, 40 J, 10 s."""
    robot = default_platform()
    m = _open()
    p = energy_aware_path(m, inflate(m, 0.0), (0.45, 1.45, 0.0), (2.45, 1.45), _model(lambda v, w: 2 + 50 * v * v),
                          robot, v_max_mps=0.3, omega_max_radps=1.0)
    assert p.cruise_mps == pytest.approx(0.2, abs=0.005)
    assert p.energy_j == pytest.approx(40.0, rel=0.01) and p.time_s == pytest.approx(10.0, rel=0.01)
    assert p.turns_in_place == 0 and np.allclose(p.path[:, 1], 1.45)


def test_idle_dominated_power_takes_the_quickest_route() -> None:
    robot = default_platform()
    g = generate("office", 1)
    m = g.occupancy()
    p = energy_aware_path(m, inflate(m, reference_inflation_m(robot)), g.start, g.goal,
                          _model(lambda v, w: 6 + 8 * v + 1.0 * w * w), robot, v_max_mps=0.2, omega_max_radps=1.0)
    assert p.energy_j == pytest.approx(p.quickest_energy_j, rel=1e-6)
    assert p.time_s == pytest.approx(p.quickest_time_s, rel=1e-6)


def test_dear_turning_buys_a_route_with_less_turning() -> None:
    """A skid-steer-like model (turning costs 300 W whatever its rate) saves energy against the
    quickest route by turning less, and pays for it in time."""
    robot = default_platform()
    g = generate("office", 1)
    m = g.occupancy()
    skid = _model(lambda v, w: 25 + 120 * v + 300 * ca.tanh(4 * ca.fabs(w)))
    p = energy_aware_path(m, inflate(m, reference_inflation_m(robot)), g.start, g.goal, skid, robot,
                          v_max_mps=0.2, omega_max_radps=1.0)
    assert p.energy_j < 0.95 * p.quickest_energy_j and p.time_s >= p.quickest_time_s

    def turning(path: np.ndarray) -> float:
        h = np.unwrap(np.arctan2(*np.diff(path, axis=0).T[::-1]))
        return float(np.abs(np.diff(h)).sum())

    assert turning(p.path) < turning(p.quickest_path)


def test_bad_models_and_places_are_refused() -> None:
    robot = default_platform()
    m = _open()
    with pytest.raises(ControlError, match="payload_kg"):
        energy_aware_path(m, inflate(m, 0.0), (0.5, 0.5, 0.0), (2.0, 2.0),
                          _model(lambda v, p: 5 + v * p, ("v_mps", "payload_kg")), robot, v_max_mps=0.2,
                          omega_max_radps=1.0)
    with pytest.raises(ControlError, match="predicts -"):
        energy_aware_path(m, inflate(m, 0.0), (0.5, 0.5, 0.0), (2.0, 2.0), _model(lambda v, w: 1 - 40 * v), robot,
                          v_max_mps=0.2, omega_max_radps=1.0)
    walled = OccupancyMap(np.pad(np.zeros((20, 20)), 20, constant_values=1.0), 0.05, (0.0, 0.0))
    with pytest.raises(PlanningError, match=r"outside the map|inflated obstacle"):
        energy_aware_path(walled, inflate(walled, 0.1), (0.1, 0.1, 0.0), (1.5, 1.5), _model(lambda v, w: 5 + v),
                          robot, v_max_mps=0.2, omega_max_radps=1.0)


def test_the_reference_pulls_the_lattice_route_taut_and_keeps_clear() -> None:
    """A goal 35° off the lattice's headings: the lattice walks a staircase of straight and
    diagonal moves; the reference the controller drives is one straight leg on an open map."""
    from powerfit.routes import lattice_reference

    robot = default_platform()
    m = _open(4.0)
    fn = _model(lambda v, w: 2 + 50 * v * v + 3 * w * w)
    e = energy_aware_path(m, inflate(m, reference_inflation_m(robot)), (0.5, 0.5, 0.6), (3.3, 2.5), fn, robot,
                          v_max_mps=0.3, omega_max_radps=1.0)
    ref = lattice_reference(m, (0.5, 0.5, 0.6), (3.3, 2.5), fn, robot, v_max_mps=0.3, omega_max_radps=1.0,
                            accel_mps2=0.3)
    heading = np.arctan2(*np.diff(ref.path, axis=0).T[::-1])
    assert len(np.unique(np.round(np.arctan2(*np.diff(e.path, axis=0).T[::-1]), 3))) >= 2   # the staircase
    assert np.ptp(heading) < 1e-6 and ref.length_m == pytest.approx(np.hypot(2.8, 2.0), rel=1e-3)
