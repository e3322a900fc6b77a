"""Terrain-aware routes: the lattice prices each move on the ground it crosses, a route pulled
taut keeps to its ground, a model's terrain inputs are fed from the map (and along the NMPC's
horizon), and a model or robot that cannot price the map's ground is refused or noted."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from powerfit.core.errors import ConfigError, ControlError
from powerfit.core.maps import OccupancyMap
from powerfit.core.robot import default_platform, load_platform
from powerfit.core.terrain import terrain_from_spec
from powerfit.experiment.bound import TruePower
from powerfit.nav.energy_plan import energy_aware_path
from powerfit.nav.planning import inflate, path_length, pull_taut, reference_inflation_m
from powerfit.nav.predict import predict_path
from powerfit.sim import known_map, resolve_world

HUSKY = load_platform("husky_a200")


def _model(expr, names=("v_mps", "omega_radps", "terrain_snow", "terrain_asphalt")) -> ca.Function:
    syms = [ca.SX.sym(n) for n in names]
    return ca.Function("power", syms, [expr(*syms)], list(names), ["power_w"])


def _field() -> OccupancyMap:
    """An open 6 x 4 m field of snow with an asphalt lane along its bottom and right edges."""
    n, k = 80, 120
    layer = terrain_from_spec({"default": "snow", "regions": [
        {"class": "asphalt", "polygon": [[0, 0], [6, 0], [6, 0.8], [0, 0.8]]},
        {"class": "asphalt", "polygon": [[5.2, 0], [6, 0], [6, 4], [5.2, 4]]}]}, "field.yaml", (0, 0, 6, 4))
    return OccupancyMap(np.zeros((n, k)), 0.05, (0.0, 0.0), terrain=layer)


def test_the_lattice_goes_round_dear_ground_and_prices_each_move_on_its_own() -> None:
    """P = 2 + 20 v (1 + 4 snow): 22 J/m at 1 m/s on asphalt, 82 J/m on snow. From (0.4, 0.4) to
    (5.6, 3.6) the diagonal over the snow is 6.1 m (about 430 J at 0.3 m/s ... the cruise), the
    lane 8.4 m of asphalt: the lattice takes the lane, and the quickest route the diagonal."""
    robot = default_platform()
    m = _field()
    fn = _model(lambda v, w, snow, asphalt: 2 + 20 * ca.fabs(v) * (1 + 4 * snow) + 0.5 * w * w)
    p = energy_aware_path(m, inflate(m, 0.0), (0.4, 0.4, 0.0), (5.6, 3.6), fn, robot, v_max_mps=0.3,
                          omega_max_radps=1.0)
    on = m.terrain.names_at(p.path)
    assert on.count("snow") <= 2 and path_length(p.path) > 7.5
    assert path_length(p.quickest_path) < 6.6 and p.quickest_energy_j > 2.0 * p.energy_j
    # the energy it reports is the model's on each move's ground
    ground = np.asarray(m.terrain.classes, dtype=object)[m.terrain.at(p.path)]
    lane = predict_path(fn, robot, p.path, v_max_mps=0.3, omega_max_radps=1.0, terrain=m.terrain)
    assert lane.energy_j == pytest.approx(p.energy_j, rel=0.15) and lane.terrain["asphalt"]["distance_share"] > 0.9
    assert (ground == "asphalt").mean() > 0.9


def test_a_route_pulled_taut_keeps_to_its_ground() -> None:
    m = _field()
    route = np.array([[0.4, 0.4], [2.0, 0.4], [5.6, 0.4], [5.6, 2.0], [5.6, 3.6]])
    taut = pull_taut(m, inflate(m, 0.0), route)
    assert path_length(taut) == pytest.approx(path_length(route), rel=1e-6)     # no leg across the snow
    flat = pull_taut(dataclasses.replace(m, terrain=None), inflate(m, 0.0), route)
    assert len(flat) == 2                                                      # one floor: one straight leg


def test_the_husky_goes_round_the_snow_on_the_yards_drive_under_its_true_physics() -> None:
    w = resolve_world("terrain_yard")
    m = known_map(w)
    p = energy_aware_path(m, inflate(m, reference_inflation_m(HUSKY)), (1.5, 1.2, 0.0), (22.5, 14.5), TruePower(HUSKY),
                          HUSKY, v_max_mps=1.0, omega_max_radps=2.0)
    assert m.terrain.names_at(p.path).count("asphalt") > 0.9 * len(p.path)
    assert p.energy_j < 0.9 * p.quickest_energy_j and p.time_s > p.quickest_time_s


def test_models_and_robots_that_cannot_price_the_ground_are_refused_or_noted(tmp_path: Path) -> None:
    from powerfit.routes import check_terrain

    m = _field()
    fn = _model(lambda v, w, snow, asphalt: 2 + 20 * ca.fabs(v) * (1 + 4 * snow))

    @dataclasses.dataclass
    class Stub:                    # what check_terrain reads of a PowerFunction
        function: ca.Function
        source: Path = tmp_path / "m.json"

    assert check_terrain(m.terrain, HUSKY, Stub(fn)) is None     # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"field.yaml: terrain 'snow' is not among the terrains .*m.json was fitted across "
                                          r"\(ice\): the model never saw it"):
        check_terrain(m.terrain, HUSKY, Stub(_model(lambda v, w, ice: 2 + v, ("v_mps", "omega_radps", "terrain_ice"))))  # type: ignore[arg-type]
    note = check_terrain(m.terrain, HUSKY, Stub(_model(lambda v, w: 2 + v, ("v_mps", "omega_radps"))))  # type: ignore[arg-type]
    assert note is not None and "has no terrain inputs: it prices every ground" in note
    with pytest.raises(ConfigError, match=r"takes the terrain \(snow, asphalt\), and the map has no terrain layer"):
        check_terrain(None, HUSKY, Stub(fn))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="turtlebot3_burger's description has no terrain: section"):
        check_terrain(m.terrain, load_platform("turtlebot3_burger"), None)


def test_the_nmpc_feeds_the_terrain_along_its_horizon() -> None:
    from powerfit.nav.nmpc import NMPC, NMPCSettings

    m = _field()
    fn = _model(lambda v, w, snow, asphalt: 2 + 20 * ca.sqrt(v * v + 1e-4) * (1 + 4 * snow) + 0.5 * w * w)
    with pytest.raises(ControlError, match=r"takes the terrain \(snow, asphalt\), and the map has no terrain layer"):
        NMPC(NMPCSettings(), power=fn, platform=default_platform())
    ctrl = NMPC(NMPCSettings(horizon=6, control_horizon=6, dt_s=0.4), power=fn, platform=default_platform(),
                terrain=m.terrain)
    state = np.array([1.0, 0.6, np.pi / 2, 0.9])          # on the lane, 0.2 m from the snow, facing it
    assert ctrl.solve(state, np.array([1.0, 1.6]), voltage_v=12.0).success
    snow = ctrl._horizon_terrain(state).reshape(6, 2)[:, 0]   # after a solve: where it predicted each move ends
    assert snow[0] == 0.0 and snow[-1] == 1.0 and np.all(np.diff(snow) >= 0)   # from the lane onto the snow
    here = ctrl.predicted_power((0.2, 0.0), (0.2, 0.0), 0.9, 12.0)
    assert here == pytest.approx(2 + 20 * np.sqrt(0.04 + 1e-4), rel=1e-3)     # on the lane, where it stands


def test_plan_on_a_terrain_world_from_the_command_line(tmp_path: Path) -> None:
    """`plan --objective energy` on the yard prints the route's and the shortest path's predicted
    energy and time with each terrain's share, and says once that a model without terrain inputs
    prices every ground alike; a robot without terrain physics is refused, nothing written."""
    from powerfit.model.modelfile import bundled_model
    from tests.clirun import here

    r = here("plan", "terrain_yard", "--platform", "husky_a200", "--start", "1.5,1.2", "--goal", "22.5,14.5",
             "-o", "e.csv", "--objective", "energy", "--model", str(bundled_model("husky_a200")), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("has no terrain inputs: it prices every ground of terrain_yard.yaml") == 1
    r = here("plan", "terrain_yard", "--platform", "husky_a200", "--start", "1.5,1.2", "--goal", "22.5,14.5",
             "-o", "t.csv", "--objective", "energy", cwd=tmp_path)      # its bundled terrain model prices the ground
    assert r.returncode == 0 and "note:" not in r.stderr, r.stderr
    lines = {ln.split(":")[0].strip(): ln for ln in r.stdout.splitlines()}
    route, shortest = (float(lines[k].split("predicted ")[1].split(" J")[0]) for k in ("this route", "shortest path"))
    assert route < 0.85 * shortest            # round the snow by the asphalt drive
    assert "shortest path: 24.86 m, predicted" in r.stdout and "predicted saving against the shortest path" in r.stdout
    assert "snow" in r.stdout and (tmp_path / "e.png").is_file()
    r = here("plan", "terrain_yard", "--start", "1.5,1.2", "--goal", "22.5,14.5", "-o", "b.csv", cwd=tmp_path)
    assert r.returncode == 1 and "turtlebot3_burger's description has no terrain: section" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "b.csv").exists()
    r = here("plan", "terrain_yard", "--platform", "husky_a200", "--start", "1.5,1.2", "--goal", "22.5,14.5",
             "-o", "q.csv", "--objective", "quick", cwd=tmp_path)
    assert r.returncode != 0 and "quick" in r.stderr


def test_predict_prices_a_run_on_its_worlds_terrain_and_needs_the_world_only_there(tmp_path: Path) -> None:
    """A run on terrain is priced on the ground its log crossed; once its world file is gone,
    `predict RUN` says to pass --world. A run on one kind of floor needs no world to be priced."""
    import shutil
    from importlib import resources

    from tests.clirun import here

    for name in ("terrain_yard", "open_room"):
        shutil.copy(Path(str(resources.files("powerfit").joinpath("data", "worlds", f"{name}.yaml"))), tmp_path)
    plat = ["--platform", "husky_a200"]
    r = here("nav", "-o", "t", "--world", "terrain_yard.yaml", "--goal", "5,1.2", "--profile", "fast", *plat,
             cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "asphalt:" in here("predict", "t", cwd=tmp_path).stdout
    r = here("nav", "-o", "f", "--world", "open_room.yaml", "--goal", "1.5,0.5", "--profile", "fast", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    (tmp_path / "terrain_yard.yaml").unlink()
    (tmp_path / "open_room.yaml").unlink()
    r = here("predict", "t", cwd=tmp_path)
    assert r.returncode == 1 and "the run drove on terrain (asphalt" in r.stderr and "pass --world" in r.stderr
    assert here("predict", "t", "--world", "terrain_yard", cwd=tmp_path).returncode == 0
    assert here("predict", "f", cwd=tmp_path).returncode == 0
