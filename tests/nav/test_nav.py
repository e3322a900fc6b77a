"""Closed-loop navigation on the simulated TurtleBot3: every thesis configuration, no collision."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from powerfit.experiment.runner import reference_paths
from powerfit.export import load_power_function
from powerfit.model.modelfile import DEFAULT_MODEL as MODEL
from powerfit.nav.localize import ScanLocalizer
from powerfit.nav.nmpc import CONTROLLER_SMOOTH_ABS, FAST, NMPC, THESIS, Profile
from powerfit.nav.params import NAVIGATION
from powerfit.nav.planning import reference_path
from powerfit.nav.run import Replanner, run_navigation
from powerfit.sim import SimRobot, Simulator, bundled_world, default_platform, known_map, thesis_world
from tests.clirun import here as cli
from tests.export.test_export import THESIS_EQ_3_8, model_doc

_REFERENCES: dict[int, np.ndarray] = {}


def reference(config: int) -> np.ndarray:
    """The experiment's reference path of a thesis configuration (the same whatever this process
    planned before: OMPL is seeded on every call)."""
    if config not in _REFERENCES:
        _REFERENCES.update(reference_paths((config,)))
    return _REFERENCES[config]


def navigate(world, goal, power=None, seed: int = 0, settings=THESIS, avoid: str = "potential", config: int = 0):
    m = known_map(world)
    if config:
        path = reference(config)
    else:
        path = reference_path(m, tuple(world.start[:2]), goal, default_platform(), seed=seed).path
    sim = Simulator(default_platform(), world, seed=seed)
    replanner = Replanner(m, default_platform(), seed=seed)          # as `powerfit nav`: replans, recovers
    rules = NAVIGATION[Profile.thesis if settings == THESIS else Profile.fast]    # each profile's, as `powerfit nav`
    return run_navigation(SimRobot(sim, seed=seed), path, goal, NMPC(settings, power=power), avoid=avoid, settings=rules,
                          replanner=replanner, localizer=ScanLocalizer(m, tuple(world.start))), sim


def check_run(res, sim, *, field_acted: bool = True) -> None:
    s = res.summary
    assert s["success"], s
    assert s["collisions"] == 0 and s["min_clearance_m"] > 0
    assert s["failed_solves"] == 0
    if field_acted:
        assert s["oa_active_fraction"] > 0                         # the potential field had to act
    tr = sim.trace
    cap = sim.p.limits.wheel_limit(tr["voltage_v"].max())
    assert max(np.abs(tr["wl"]).max(), np.abs(tr["wr"]).max()) <= cap + 1e-9


def test_straight_path_without_obstacles() -> None:
    res, sim = navigate(bundled_world("open_room"), (1.2, 0.0))
    assert res.summary["success"] and not sim.collisions
    assert np.abs(res.log["y"]).max() < 0.05                      # stays on the straight line
    assert res.summary["oa_active_fraction"] == 0.0


@pytest.fixture(scope="module")
def power():
    return load_power_function(MODEL, clamp=True, smooth_abs=CONTROLLER_SMOOTH_ABS)


@pytest.mark.slow
@pytest.mark.parametrize("config", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("profile", ["thesis", "fast"])
def test_thesis_configurations_avoid_the_hidden_obstacle(config: int, profile: str, power) -> None:
    w = thesis_world(config)
    res, sim = navigate(w, w.goals[0], power=power, seed=config, settings=THESIS if profile == "thesis" else FAST,
                        config=config)
    check_run(res, sim)


@pytest.mark.slow
@pytest.mark.parametrize("config", [1, 3])
def test_replanning_goes_around_the_hidden_obstacle(config: int, power) -> None:
    w = thesis_world(config)
    res, sim = navigate(w, w.goals[0], power=power, seed=config, avoid="replan", config=config)
    check_run(res, sim, field_acted=False)
    assert res.summary["replans"] >= 1 and res.summary["oa_active_fraction"] == 0
    replanned = res.log[res.log["step"] == "replan"]
    assert len(replanned) == res.summary["replans"] == len(res.replanned)
    assert (replanned["v_mps"] == 0).all()                          # the robot stood still while RRT* ran


def test_nav_cli_default_run(tmp_path: Path) -> None:
    r = cli("nav", "-o", "run", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    for key in ("success", "collisions", "time_s", "energy_j", "path_length_m", "min_clearance_m", "solve_ms_median",
                "solve_ms_p95"):
        assert key in s
    assert s["success"] and s["world"] == "thesis_config1" and s["power_term"]
    assert s["judged_by"] == "simulator truth" and s["localization"] == "scan" and s["true_goal_error_m"] <= 0.10
    assert s["localization_error_max_m"] < 0.10 and s["odometry_drift_m"] >= 0
    log = pd.read_parquet(tmp_path / "run" / "log.parquet")
    assert {"x", "y", "theta", "v_mps", "omega_radps", "power_true_w", "soc", "voltage_v", "cost_goal", "cost_power",
            "cost_obstacle", "oa_active", "solve_ms", "step", "solver_status"} <= set(log.columns)
    for png in ("path.png", "timeseries.png"):
        assert (tmp_path / "run" / png).read_bytes()[:4] == b"\x89PNG"
    assert s["profile"] == "thesis" and s["mode"] == "power" and s["avoid"] == "potential"
    assert s["monitor_margin_m"] == 0.01 and s["monitor_limited"] == 0 and not log["monitor_limited"].any()


def test_nav_cli_fast_energy_and_bad_options(tmp_path: Path) -> None:
    r = cli("nav", "-o", "run", "--world", "open_room", "--goal", "1.0,0.0", "--profile", "fast", "--mode", "energy",
            "--solver", "ipopt", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["success"] and (s["profile"], s["mode"]) == ("fast", "energy")
    assert s["energy_eased_s"] == 0.0                 # progress all the way: the energy term never set aside
    assert np.isfinite(pd.read_parquet(tmp_path / "run" / "log.parquet")["power_predicted_w"]).all()
    for bad, word in ((["--profile", "turbo"], "turbo"), (["--mode", "eco"], "eco"), (["--avoid", "pray"], "pray"),
                      (["--solver", "cplex"], "cplex"), (["--robot", "ros3"], "ros3")):     # a choice: usage error
        r = cli("nav", "-o", "bad", *bad, cwd=tmp_path)
        assert r.returncode == 2 and word in r.stderr and "Traceback" not in r.stderr and not (tmp_path / "bad").exists()
    for bad, word in ((["--monitor-margin", "nan"], "--monitor-margin"), (["--start", "a,b,c"], "--start"),
                      (["--start", "1,2,3,4"], "--start"), (["--time-limit", "0"], "--time-limit"),
                      (["--time-limit", "nan"], "--time-limit"), (["--goal", "0,0"], "goal tolerance"),
                      (["--platform", "nosuchbot"], "--platform")):
        r = cli("nav", "-o", "bad", *bad, cwd=tmp_path)
        assert r.returncode == 1 and word in r.stderr and "Traceback" not in r.stderr and not (tmp_path / "bad").exists()
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_nav_refuses_unsafe_and_malicious_models(tmp_path: Path) -> None:
    env = {"v_mps": [0.0, 1.0], "omega_radps": [0.0, 1.0], "soc": [0.0, 1.0]}
    (tmp_path / "thesis.json").write_text(json.dumps(model_doc(THESIS_EQ_3_8, env)))
    r = cli("nav", "-o", "run", "--model", "thesis.json", cwd=tmp_path)
    assert r.returncode == 1 and "pole near" in r.stderr and not (tmp_path / "run").exists()
    evil = model_doc()
    evil["expression"] = "__import__('os').system('touch MARKER')"
    (tmp_path / "evil.json").write_text(json.dumps(evil))
    r = cli("nav", "-o", "run", "--model", "evil.json", cwd=tmp_path)
    assert r.returncode == 1 and "refused to load" in r.stderr and not (tmp_path / "MARKER").exists()


class _BlockedRobot:
    """A robot whose wheels do not turn: commands pass the time, the pose never changes."""

    description = default_platform()
    energy_j = 0.0

    def __init__(self) -> None:
        self.t, self.stops, self.commands = 0.0, 0, []

    localization = "odom"
    sensor_holds = 0

    def truth(self) -> None:
        return None

    def run_truth(self) -> None:
        return None

    def observe(self):
        from powerfit.core.interfaces import Observation

        return Observation(self.t, 0.0, 0.0, 0.0, 0.0, 0.0, np.zeros((0, 2)), 12.0, 0.5, 0.9)

    def command(self, v: float, w: float, duration: float) -> None:
        self.commands.append((v, w))
        self.t += duration

    def stop(self) -> None:
        self.stops += 1


def test_a_stalled_potential_field_run_recovers_by_replanning() -> None:
    """No progress along the path for stall_s seconds: the robot is stopped and RRT* plans again
    from where it stands (the recovery behaviour); without a stall limit it never replans."""
    from powerfit.nav.run import NavSettings

    world = bundled_world("open_room")
    m = known_map(world)
    path = np.column_stack([np.linspace(0.0, 1.2, 61), np.zeros(61)])
    for stall_s, allowed in ((2.0, (2, 3)), (0.0, (0, 0))):      # 7 s: a replan every 2 s plus planning time
        robot = _BlockedRobot()
        res = run_navigation(robot, path, (1.2, 0.0), NMPC(THESIS), avoid="potential", replanner=Replanner(m, default_platform()),
                             settings=NavSettings(time_limit_s=7.0, stall_s=stall_s, back_off_m=0.0))
        s = res.summary
        expected = s["recoveries"]
        assert s["status"] == "timeout" and allowed[0] <= expected <= allowed[1], s
        assert (res.log["step"] == "recovery").sum() == expected
        assert len(res.replanned) == expected and robot.stops >= expected + 1    # stopped for each, and at the end
        for p in res.replanned:
            assert np.allclose(p[0], (0.0, 0.0), atol=0.03) and np.allclose(p[-1], (1.2, 0.0))
    robot = _BlockedRobot()                       # with a back-off: reversed (nothing behind) before the replan
    res = run_navigation(robot, path, (1.2, 0.0), NMPC(THESIS), avoid="potential", replanner=Replanner(m, default_platform()),
                         settings=NavSettings(time_limit_s=7.0, stall_s=2.0, back_off_m=0.15))
    assert res.summary["recoveries"] >= 1 and any(v < 0 for v, _ in robot.commands)
    log = res.log                                 # the back-off is logged, held 0.15 m / 0.05 m/s until the next row
    k = np.flatnonzero(log["step"].to_numpy() == "back_off")
    assert len(k) == res.summary["recoveries"] and (log["v_mps"].iloc[k] == -0.05).all()
    assert log["t_s"].iloc[k[0] + 1] - log["t_s"].iloc[k[0]] == pytest.approx(3.0 + 0.2, abs=0.05)


def test_stalls_at_one_place_escalate_and_end_saying_why() -> None:
    """A robot that cannot move stalls at the same place again and again: the recovery replans,
    then replans with wider clearance, then sets the field aside there, and the fifth stall ends
    the run as stuck, naming the place and what was tried — instead of replanning until the time
    limit."""
    from powerfit.nav.run import NavSettings

    m = known_map(bundled_world("open_room"))
    path = np.column_stack([np.linspace(0.0, 1.2, 61), np.zeros(61)])
    res = run_navigation(_BlockedRobot(), path, (1.2, 0.0), NMPC(THESIS), avoid="potential",
                         replanner=Replanner(m, default_platform()),
                         settings=NavSettings(time_limit_s=300.0, stall_s=2.0, back_off_m=0.0))
    s = res.summary
    assert s["status"] == "stuck" and not s["success"] and s["time_s"] < 30.0, s
    assert s["recoveries"] == 4 and s["recovery_kinds"] == {"replan": 1, "wider replan": 1, "field set aside": 2}
    assert "stalled 5 times within 0.3 m of (0.00, 0.00)" in s["error"] and "--profile fast" in s["error"]
    field_off = res.log[res.log["step"] == "drive"]
    assert not field_off["oa_active"].iloc[-5:].any()          # after the third stall: no potential field


@pytest.mark.slow
def test_a_maze_whose_field_holds_the_robot_is_passed_by_escalating() -> None:
    """The thesis profile's potential field holds the robot at a corner of a generated 0.7 m maze
    (seed 0): plain back-off-and-replan recovered 21 times there in 285 s; escalating, the robot
    passes every corner within three recoveries at one place."""
    from powerfit.mission import NavRequest, navigate
    from powerfit.sim.mapgen import generate

    g = generate("maze", 0)
    with tempfile.TemporaryDirectory() as d:
        world = g.save(Path(d) / "maze.yaml")
        out = navigate(NavRequest(world=str(world), start=g.start, goal=g.goal, profile="thesis"))
    s = out.summary
    assert s["success"] and s["collisions"] == 0 and s["recoveries"] <= 8, s
    assert s["recovery_kinds"].get("wider replan", 0) >= 1
    stalls = out.result.log[out.result.log["step"] == "recovery"][["x", "y"]].to_numpy()
    per_place = [int((np.hypot(*(stalls - p).T) <= 0.3).sum()) for p in stalls]
    assert max(per_place, default=0) <= 3


@pytest.mark.slow
@pytest.mark.parametrize("case", ["maze", "barn"])
def test_nav_reaches_the_goal_on_maps_it_was_not_tuned_on(case: str, tmp_path: Path) -> None:
    """A generated 0.7 m maze and a BARN world: the true pose ends within 0.10 m of the goal."""
    import csv

    if case == "maze":
        from powerfit.sim.mapgen import generate

        g = generate("maze", 1)
        world, start, goal = str(g.save(tmp_path / "maze.yaml")), g.start, g.goal
    else:
        barn = Path(__file__).resolve().parents[3] / "shared" / "barn"
        if not barn.is_dir():
            pytest.skip(f"{barn} is absent")
        with (barn / "cases.csv").open() as f:
            row = next(r for r in csv.DictReader(f) if r["world"] == "world_108")
        world = str(barn / row["yaml"])
        start = (float(row["start_x"]), float(row["start_y"]), float(row["start_theta"]))
        goal = (float(row["goal_x"]), float(row["goal_y"]))
    r = cli("nav", "--world", world, "--start", ",".join(map(str, start)), "--goal", ",".join(map(str, goal)),
            "--profile", "fast", "-o", "run", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["success"] and s["true_goal_error_m"] <= 0.10 and s["collisions"] == 0 and s["planner"] == "grid"
    assert "true pose" in r.stdout


def test_a_recoverys_true_power_is_its_mean_so_the_true_energy_counts_it() -> None:
    """A back-off or a replan's wait spans several commands and logged no true power, so the run's
    true-energy curve went flat over each recovery (290 J against the summary's 315 J): its power is
    the mean from the simulator's energy to the next step's."""
    from powerfit.core.interfaces import Observation, TruthSample
    from powerfit.nav.recorder import Recorder, Step, StepKind

    rec = Recorder(0.2)
    for kind, t, energy, power in ((StepKind.drive, 0.0, 0.0, 10.0), (StepKind.back_off, 0.2, 2.0, float("nan")),
                                   (StepKind.recovery, 3.4, 24.4, float("nan")), (StepKind.drive, 4.4, 24.4, 9.0)):
        ob = Observation(t, 0.0, 0.0, 0.0, 0.0, 0.0, np.empty((0, 2)), 12.0, 0.5, 0.9)
        rec.add(Step(kind, ob, np.zeros(3), (0.0, 0.0), np.zeros(2), TruthSample(0, 0, 0, False, power, energy),
                     power_true_w=power))
    log = rec.log()
    assert log["power_true_w"].tolist() == pytest.approx([10.0, 7.0, 0.0, 9.0])    # 22.4 J over 3.2 s, then none
