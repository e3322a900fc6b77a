"""Navigation parameters in YAML: the bundled profiles round-trip, a user's file changes what it
names and nothing else, the command line wins, bad files are refused in one line; the power
term's leverage is judged from the model."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import fields
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from powerfit.core.errors import ConfigError
from powerfit.core.robot import default_platform, load_platform
from powerfit.mission import NavRequest
from powerfit.nav.nmpc import FAST, PROFILES, THESIS, Profile
from powerfit.nav.params import NAVIGATION, SECTIONS, NavParams, bundled_params_text, dump_params, load_params
from powerfit.nav.powerterm import power_leverage


@pytest.mark.parametrize("profile", list(Profile))
def test_bundled_files_are_the_code_profiles(profile: Profile, tmp_path: Path) -> None:
    text = bundled_params_text(profile)
    assert text == dump_params(NavParams.of(profile)), "stale: run `python -m powerfit.nav.params`"
    (tmp_path / "p.yaml").write_text(text)
    back = load_params(tmp_path / "p.yaml")
    assert back.controller == PROFILES[profile] and back.navigation == NAVIGATION[profile] and back.profile is profile
    assert all(f"  {f.name}:" in text for cls in SECTIONS.values() for f in fields(cls))   # every key shown


def test_a_file_changes_what_it_names_over_its_profile(tmp_path: Path) -> None:
    f = tmp_path / "nav.yaml"
    f.write_text("profile: fast\ncontroller:\n  w_power: 0.5\n  seed_levels: [2, 3]\nnavigation:\n"
                 "  goal_tolerance_m: 0.08\n  monitor_margin_m: null\nlocalization:\n  lost_scans: 9\n")
    p = load_params(f)
    assert p.profile is Profile.fast and p.controller.w_power == 0.5 and p.controller.seed_levels == (2, 3)
    assert p.controller.horizon == FAST.horizon and p.controller.w_rate == FAST.w_rate     # the rest: fast's
    assert p.navigation.goal_tolerance_m == 0.08 and p.navigation.monitor_margin_m is None
    assert p.localization.lost_scans == 9
    assert load_params(f, profile="thesis").controller.horizon == THESIS.horizon          # --profile wins
    (tmp_path / "again.yaml").write_text(dump_params(p))
    assert load_params(tmp_path / "again.yaml").controller == p.controller                 # what a run writes reads back


@pytest.mark.parametrize("text", [
    # as Nav2 users keep one file for each node, the settings nested by section
    "powerfit_nav:\n  ros__parameters:\n    use_sim_time: true\n    profile: fast\n    controller:\n      w_power: 0.5\n"
    "    navigation:\n      goal_tolerance_m: 0.08\n",
    # as `ros2 param dump` writes them: dotted names, under the wildcard node
    "/**:\n  ros__parameters:\n    profile: fast\n    controller.w_power: 0.5\n    navigation.goal_tolerance_m: 0.08\n",
])
def test_a_ros2_parameter_file_is_read_as_powerfits_own(tmp_path: Path, text: str) -> None:
    (tmp_path / "own.yaml").write_text("profile: fast\ncontroller:\n  w_power: 0.5\nnavigation:\n"
                                       "  goal_tolerance_m: 0.08\n")
    (tmp_path / "ros2.yaml").write_text(text)
    own, ros2 = load_params(tmp_path / "own.yaml"), load_params(tmp_path / "ros2.yaml")
    assert ros2.controller == own.controller and ros2.navigation == own.navigation and ros2.profile is Profile.fast
    assert ros2.controller.w_power == 0.5 and ros2.controller != PROFILES[Profile.fast]


@pytest.mark.parametrize(("text", "needle"), [
    ("powerfit_nav:\n  ros__parameters:\n    controller.w_powr: 0.5\n", "did you mean controller.w_power?"),
    ("a:\n  ros__parameters: {}\nb:\n  ros__parameters: {}\n", "give powerfit's under powerfit_nav"),
    ("powerfit_nav:\n  ros__parameters: {}\ncontroller: {}\n", "controller has no ros__parameters"),
])
def test_a_bad_ros2_parameter_file_is_refused_naming_the_key(tmp_path: Path, text: str, needle: str) -> None:
    (tmp_path / "p.yaml").write_text(text)
    with pytest.raises(ConfigError, match=needle.replace("?", "\\?")):
        load_params(tmp_path / "p.yaml")


def test_request_overrides_apply_in_order(tmp_path: Path) -> None:
    f = tmp_path / "nav.yaml"
    f.write_text("controller:\n  mode: energy\n  w_energy: 0.1\nnavigation:\n  time_limit_s: 50\n")
    r = NavRequest(params=f)
    assert r.controller.mode == "energy" and r.controller.w_energy == 0.1 and r.settings.time_limit_s == 50
    r = NavRequest(params=f, power_weight=0.3, time_limit_s=20.0, solver="fatrop")
    assert r.controller.w_energy == 0.3 and r.controller.w_power == THESIS.w_power        # energy mode: w_energy
    assert r.settings.time_limit_s == 20.0 and r.controller.solver == "fatrop"
    assert NavRequest(profile="fast", power_weight=0.7).controller.w_power == 0.7
    assert NavRequest(params="fast").reference_planner.value == "grid"
    with pytest.raises(ConfigError, match="--power-weight"):
        NavRequest(power_weight=float("nan"))


def test_an_option_and_its_key_in_a_file_meet_one_range(tmp_path: Path) -> None:
    from powerfit.nav.params import NavOverrides

    for option, name, key, value in (("--recover-after", "stall_s", "stall_s", -1.0),
                                     ("--time-limit", "time_limit_s", "time_limit_s", 0.0),
                                     ("--power-weight", "power_weight", "w_power", -0.5)):
        section = "controller" if key == "w_power" else "navigation"
        (tmp_path / "p.yaml").write_text(f"{section}:\n  {key}: {value}\n")
        with pytest.raises(ConfigError) as in_file:
            NavRequest(params=tmp_path / "p.yaml")
        with pytest.raises(ConfigError) as given:
            NavOverrides(**{name: value})
        assert str(given.value).startswith(f"{option} {value}: must be a number in ")
        assert str(in_file.value).endswith(f"{key} {value}: " + str(given.value).split(": ", 1)[1])


@pytest.mark.parametrize(("text", "needle"), [
    ("controller:\n  w_powr: 1\n", "controller.w_powr is not a setting; did you mean controller.w_power?"),
    ("controller:\n  horizon: 2.5\n", "whole number"),
    ("controller:\n  w_power: .nan\n", "finite"),
    ("controller:\n  w_power: yes\n", "must be a number"),
    ("controller:\n  horizon: 0\n", "1 <= Nc <= N"),
    ("controller:\n  horizon: 101\n", "need 1 <= Nc <= N <= 100"),
    ("controller:\n  rk4_steps: 0\n", "rk4_steps 0: need 1 .. 20"),
    ("navigation:\n  control_period_s: 1.0e-9\n", "control_period_s 1e-09: must be a number in [0.01, 10] s"),
    ("navigation:\n  control_period_s: 0\n", "control_period_s 0.0: must be a number in [0.01, 10] s"),
    ("controller:\n  dt_s: 1e-9\n", "dt_s 1e-09: must be a number in [0.01, 10] s"),      # (YAML 1.2's 1e-9)
    ("controller:\n  accel_max_mps2: 0\n", "accel_max_mps2 0.0: must be a number in (0, 100] m/s²"),
    ("controller:\n  w_goal: -1\n", "w_goal -1.0: must be a number in [0, 1e+06]"),
    ("navigation:\n  stall_s: -1\n", "stall_s -1.0: must be a number in [0, 1e+06] s"),
    ("navigation:\n  success_tolerance_m: 0\n", "success_tolerance_m 0.0: must be a number in (0, 100] m"),
    ("navigation:\n  lookahead_points: 0\n", "lookahead_points 0: must be a whole number in 1 .. 100000"),
    ("navigation:\n  monitor_margin_m: -0.1\n", "monitor_margin_m -0.1: must be a number in [0, 100] m, or null"),
    ("controller:\n  v_max_mps: 1.0e9\n", "v_max_mps 1000000000.0: must be a number in (0, 50] m/s"),   # not text
    ("localization:\n  lost_scans: 0\n", "lost_scans 0: must be a whole number in 1 .. 10000"),
    ("localization:\n  range_sigma_m: 0\n", "range_sigma_m 0.0: must be a number in (0, 1] m"),
    ("localization:\n  min_confidence: 5\n", "min_confidence 5.0: must be a number in [0, 1]"),
    ("controller:\n  seed_levels: [3, 500]\n", "seed_levels (3, 500): two counts"),
    ("localization:\n  iterations: 10000000\n", "iterations 10000000: must be a whole number in 0 .. 1000000"),
    ("controller:\n  solver: [" + "1, " * 2000 + "1]\n", "solver [1, 1, 1, 1, 1, 1, 1… (6003 characters): must be text, one of ipopt, fatrop"),
    ("controller:\n  horizon: 1" + "0" * 400 + "\n", "horizon 10000000000000000000… (401 characters)"),
    ("controller:\n  w_power: 1" + "0" * 400 + "\n", "w_power 10000000000000000000… (401 characters): must be "
     "a finite number"),
    ("navigation:\n  line_of_sight: 1\n", "true or false"),
    ("navigation:\n  time_limit_s: null\n", "null is not allowed"),
    ("speed: 3\n", "speed is not a section"),
    ("profile: turbo\n", "profile 'turbo': choose thesis, fast"),
    ("controller: [1, 2]\n", "must be a mapping"),
    ("controller:\n  horizon: 4\n   bad: indent\n", "not valid YAML at line"),
    ("- a list\n", "a parameter file is a mapping"),
])
def test_bad_files_are_refused_in_one_line(tmp_path: Path, text: str, needle: str) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    with pytest.raises(ConfigError) as info:
        NavRequest(params=f)
    assert needle in str(info.value) and "\n" not in str(info.value) and str(f) in str(info.value)


def _model(expr) -> ca.Function:
    v, w = ca.SX.sym("v"), ca.SX.sym("w")
    return ca.Function("power", [v, w], [expr(v, w)], ["v_mps", "omega_radps"], ["power_w"])


def test_leverage_tells_an_idle_dominated_robot_from_one_whose_motion_costs() -> None:
    plat = default_platform()
    idle = power_leverage(_model(lambda v, w: 6.0 + 8 * v + 1.0 * w * w), plat, v_max_mps=0.2, omega_max_radps=1.0)
    assert not idle["can_save_energy"] and "cannot save energy" in idle["note"]
    assert idle["idle_w"] == pytest.approx(6.0) and idle["top_speed_w"] == pytest.approx(7.6)
    drive = power_leverage(_model(lambda v, w: 1.0 + 50 * v * v + 5 * w * w), plat, v_max_mps=0.2, omega_max_radps=1.0)
    assert drive["can_save_energy"]
    assert drive["least_energy_speed_mps"] == pytest.approx((1 / 50) ** 0.5, abs=0.004)     # argmin (1 + 50v²)/v
    assert drive["least_energy_turn_radps"] == pytest.approx((1 / 5) ** 0.5, abs=0.02)
    # a skid-steer's scrub: 100 W more for any yaw at speed, whatever its rate (energy per radian
    # still least at the top rate) -- the term saves by steering less
    skid = power_leverage(_model(lambda v, w: 50 + 100 * v + 100 * v * ca.tanh(20 * ca.fabs(w)) + 50 * ca.fabs(w)),
                          plat, v_max_mps=0.2, omega_max_radps=1.0)
    assert skid["can_save_energy"] and "steering less" in skid["note"]
    assert skid["steering_cost"] == pytest.approx(20 * np.tanh(1.0) / 70 + 2.5 / 70, rel=1e-3)


def test_a_model_on_the_motion_onset_terms_is_priced_from_the_moves() -> None:
    """The controller supplies ``moving`` and ``turning`` from its moves as ingest derives them:
    a Husky-like model of 25 W at rest, 100 W more once the wheels turn and 300 W more for any
    yaw costs 425 W turning in place and 125 W at top speed, whatever the rate and the speed."""
    m, t = ca.SX.sym("m"), ca.SX.sym("t")
    f = ca.Function("power", [m, t], [25 + 100 * m + 300 * t], ["moving", "turning"], ["power_w"])
    lever = power_leverage(f, load_platform("husky_a200"), v_max_mps=1.0, omega_max_radps=2.0)
    assert lever["idle_w"] == pytest.approx(25.0)
    assert lever["top_speed_w"] == pytest.approx(125.0, abs=1e-6) and lever["turn_in_place_w"] == pytest.approx(425.0, abs=1e-6)


@pytest.mark.slow
def test_nav_cli_runs_with_a_parameter_file_and_says_what_the_power_term_can_do(tmp_path: Path) -> None:
    (tmp_path / "nav.yaml").write_text("profile: fast\ncontroller:\n  w_power: 0.002\nnavigation:\n  time_limit_s: 90\n")
    r = subprocess.run([sys.executable, "-m", "powerfit", "nav", "-o", "run", "--params", "nav.yaml",
                        "--world", "open_room", "--goal", "1.0,0.5"], cwd=tmp_path, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["profile"] == "fast" and s["w_power"] == 0.002 and "nav.yaml over the fast profile" in s["params"]
    assert s["power_leverage"]["can_save_energy"] is False and "cannot save energy" in r.stdout
    again = load_params(tmp_path / "run" / "params.yaml")
    assert again.controller.w_power == 0.002 and again.navigation.time_limit_s == 90


def test_one_resolution_serves_the_cli_the_request_and_the_experiments(tmp_path: Path) -> None:
    """resolve_params is the one place options meet a profile and a file: the options win, the
    loop's options land in the navigation section, and the controller's limits stay within the
    robot's; a request resolves through it to the same parameters."""
    from powerfit.core.robot import load_platform
    from powerfit.nav.params import NavOverrides, resolve_params

    f = tmp_path / "nav.yaml"
    f.write_text("profile: fast\ncontroller:\n  v_max_mps: 5.0\n  omega_max_radps: 9.0\nnavigation:\n  stall_s: 3\n")
    burger = load_platform("turtlebot3_burger")
    p = resolve_params(f, NavOverrides(mode="energy", power_weight=0.4, stall_s=0.0, monitor_margin_m=-1.0,
                                       time_limit_s=42.0), platform=burger)
    assert p.profile is Profile.fast and p.controller.mode == "energy" and p.controller.w_energy == 0.4
    assert p.controller.w_power == FAST.w_power                                    # energy mode: w_energy only
    assert p.navigation.stall_s == 0.0 and p.navigation.monitor_margin_m is None and p.navigation.time_limit_s == 42.0
    assert p.controller.v_max_mps == burger.limits.v_max_mps < 5.0                 # within the robot's limits
    assert p.controller.omega_max_radps == burger.limits.omega_max_radps < 9.0
    assert resolve_params("thesis").controller == THESIS                           # a profile as bundled
    assert NavRequest(params=f, mode="energy", power_weight=0.4, time_limit_s=42.0).resolved.controller == \
        p.controller                                                               # the request: the same resolution
    for bad, word in ((NavOverrides, {"mode": "energi"}), (NavOverrides, {"stall_s": -1.0}),
                      (NavOverrides, {"monitor_margin_m": float("inf")})):
        with pytest.raises(ConfigError) as err:
            bad(**word)
        assert "\n" not in str(err.value)
    with pytest.raises(ConfigError, match="did you mean energy"):
        NavOverrides(mode="energi")


def test_the_profiles_scale_with_the_robot() -> None:
    """fast on a 2 m/s Jackal drives at 2 m/s (it was capped at the Burger's 0.2 m/s); the thesis
    profile, solving every 1.8 s, moves at most four radii between solves; margins and tolerances
    grow with the robot's size; the Burger keeps the profiles exactly."""
    from powerfit.core.robot import load_platform
    from powerfit.nav.params import MAX_RADII_A_PERIOD, NavOverrides, resolve_params

    burger, jackal, husky = (load_platform(n) for n in ("turtlebot3_burger", "jackal", "husky_a200"))
    assert resolve_params("fast", platform=burger).controller == FAST
    assert resolve_params("thesis", platform=burger).controller == THESIS
    fast = resolve_params("fast", platform=jackal)
    assert fast.controller.v_max_mps == jackal.limits.v_max_mps == 2.0 and fast.controller.omega_max_radps == 4.0
    thesis = resolve_params("thesis", platform=jackal).controller
    assert thesis.v_max_mps == pytest.approx(MAX_RADII_A_PERIOD * 0.34 / THESIS.dt_s) and thesis.v_max_mps < 2.0
    nav = resolve_params(None, NavOverrides(profile="fast"), platform=husky).navigation
    assert nav.success_tolerance_m == 0.25 and nav.goal_tolerance_m == 0.15 < nav.success_tolerance_m
    assert nav.activation_range_m == pytest.approx(0.45 * 0.6 / 0.105)
    assert "scaled to the husky_a200" in resolve_params("fast", platform=husky).source


def test_a_paths_speeds_come_from_the_same_resolution() -> None:
    """predict PATH and plan --objective energy price a path at the thesis profile's speeds made
    the robot's (the Burger's 0.2 m/s, a Husky's own 1 m/s), unless given, within its limits."""
    from powerfit.core.robot import load_platform
    from powerfit.routes import path_speeds

    assert path_speeds(load_platform("turtlebot3_burger"), None, None) == (THESIS.v_max_mps, THESIS.omega_max_radps)
    assert path_speeds(load_platform("husky_a200"), None, None) == (1.0, 2.0)
    assert path_speeds(load_platform("husky_a200"), 5.0, 0.5) == (1.0, 0.5)
