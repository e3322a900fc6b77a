"""The simulated Husky A200: its drive reproduces the real Husky's currents (BorealTC) at rest,
straight and turning in place, and turning dominates as it does on the real robot."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from powerfit.core.robot import load_platform
from powerfit.sim import Simulator, resolve_world

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from husky_calibration import REALPOWER, TERRAINS, binned_points, drive_power, operating_points, solve, weighted_error

HUSKY = load_platform("husky_a200")
#: least shares of the teleop log's time above 0.6 m/s, and there turning faster than 0.1 rad/s,
#: where a navigator drives (4 minutes, seed 7: 46 % and 24 %; the differential drive's programs
#: alone reach 6.5 % and 0.3 %)
SPEED_SHARE, CORNERING_SHARE = 0.3, 0.1


@pytest.mark.skipif(not REALPOWER.is_dir(), reason=f"{REALPOWER} (BorealTC) is not on this machine")
@pytest.mark.parametrize("terrain", TERRAINS)
def test_drive_power_matches_the_real_husky(terrain: str) -> None:
    pt = operating_points(terrain)
    assert drive_power(HUSKY, pt["straight"][1], 0.0) == pytest.approx(pt["straight"][0], rel=0.08)
    assert drive_power(HUSKY, 0.0, pt["turn"][1]) == pytest.approx(pt["turn"][0], rel=0.16)    # 13-15 % over: the real draw barely grows with the rate
    assert drive_power(HUSKY, 0.0, 0.0) == pytest.approx(pt["rest"][0], abs=6.0)     # 16-26 W: the drivers' standby


@pytest.mark.skipif(not REALPOWER.is_dir(), reason=f"{REALPOWER} (BorealTC) is not on this machine")
def test_turning_while_driving_matches_the_real_husky_where_a_saturated_scrub_does_not() -> None:
    """Over every (speed, yaw rate) bin of the real rows, the calibrated description is within
    15 % (RMS, weighted by rows); a scrub saturated within 0.05 rad/s at any speed, fitted to the
    same points, cannot get within 20 %: at 0.23 m/s the real drivers draw 104 W at 0.03 rad/s
    and 152 W at 0.08 rad/s, not the turn's full scrub."""
    points = pd.concat([binned_points(t) for t in TERRAINS], ignore_index=True)
    rest = float(np.mean([operating_points(t)["rest"][0] for t in TERRAINS]))
    assert len(points) >= 30
    assert weighted_error(HUSKY, points) < 0.15
    coulomb, _ = solve(points, rest, onset=False)
    assert weighted_error(coulomb, points) > 0.20
    gentle = points[(points["v"].between(0.2, 0.25)) & (points["w"] < 0.1) & (points["n"] > 1000)]
    assert len(gentle) >= 3
    np.testing.assert_allclose(drive_power(HUSKY, gentle["v"].to_numpy(), gentle["w"].to_numpy()), gentle["p"], rtol=0.08)


def test_turning_dominates_in_place_and_builds_with_the_slip_while_driving() -> None:
    straight = drive_power(HUSKY, 0.5, 0.0)
    assert drive_power(HUSKY, 0.0, 0.6) > 3 * straight
    assert drive_power(HUSKY, 0.0, 1.0) / drive_power(HUSKY, 0.0, 0.5) < 1.3          # Coulomb-like scrub at rest
    # at 1 m/s the scrub saturates by 0.05 + 0.755 rad/s: a 0.05 rad/s correction costs a few
    # per cent of a full turn's scrub, 0.8 rad/s three quarters of it
    full = drive_power(HUSKY, 1.0, 2.0) - drive_power(HUSKY, 1.0, 0.0)
    assert (drive_power(HUSKY, 1.0, 0.05) - drive_power(HUSKY, 1.0, 0.0)) < 0.1 * full
    assert (drive_power(HUSKY, 1.0, 0.8) - drive_power(HUSKY, 1.0, 0.0)) > 0.4 * full


def test_simulator_starts_the_husky_on_its_own_pack() -> None:
    sim = Simulator(HUSKY, resolve_world("open_room"))
    assert 24.0 < sim.voltage_v < 26.0 and sim.soc == pytest.approx(0.9, abs=0.01)


def test_husky_teleop_drives_where_a_navigator_does_at_speed_straight_and_cornering() -> None:
    from powerfit.sim import simulate_teleop
    from powerfit.sim.api import teleop_world
    from powerfit.sim.teleop import TeleopDriver, _library

    assert teleop_world(HUSKY) == "open_field" and teleop_world(load_platform("turtlebot3_burger")) == "open_room"
    tr = simulate_teleop(robot=HUSKY, minutes=4, seed=7).sim.trace
    assert np.max(np.abs(tr["v"])) > 0.5                                        # the room kept it under 0.06 m/s
    rng = np.random.default_rng(0)
    names = {m.name for m in _library(rng, skid_steer=True)} - {m.name for m in _library(np.random.default_rng(0))}
    assert names == {f"{kind} v{v:.2f}" for kind in ("cruise arcs", "weave", "u-turn") for v in (0.2, 0.15, 0.1)}
    speed = np.abs(tr["v"]) > 0.6                  # where a navigator drives: at speed, straight and cornering
    assert speed.mean() > SPEED_SHARE and (speed & (np.abs(tr["omega"]) > 0.1)).mean() > CORNERING_SHARE
    assert not TeleopDriver(0).skid_steer                                 # a differential drive keeps the thesis's programs


def test_teleop_speeds_reach_the_robots_top_speed_and_its_arcs_the_small_corrections() -> None:
    """The programs' fastest set-point (0.2 m/s) becomes a faster robot's top speed (the Husky's
    1 m/s, where nav cruises); the Burger keeps the thesis's speeds. A skid-steer's cruise arcs
    go down to the 0.003 rad/s corrections a path tracker makes."""
    from powerfit.sim.teleop import FASTEST_SETPOINT_MPS, _library, speed_scale

    assert FASTEST_SETPOINT_MPS * speed_scale(HUSKY.limits.v_max_mps) == pytest.approx(HUSKY.limits.v_max_mps)
    assert speed_scale(load_platform("turtlebot3_burger").limits.v_max_mps) == 1.0
    arcs = [m for m in _library(np.random.default_rng(0), skid_steer=True) if m.name.startswith("cruise arcs")]
    rates = {abs(w) for m in arcs for _, w, _ in m.setpoints if w}
    assert min(rates) == pytest.approx(0.003) and max(rates) == pytest.approx(0.3)


def test_a_husky_log_starts_at_the_charge_its_pack_had(tmp_path: Path) -> None:
    """It drives off at 15 A at once: the terminal voltage of its first seconds sits 0.75 V under
    the open circuit, which the flat lead-acid curve reads as 0.3 of charge; ingest adds the sag
    back and starts where the simulator's pack did (0.90)."""
    import subprocess

    from powerfit.ingest import ingest_logs

    r = subprocess.run([sys.executable, "-m", "powerfit", "simulate", "teleop", "--platform", "husky_a200", "-o",
                        "h.bag", "--minutes", "0.5", "--seed", "7"], cwd=tmp_path, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    table = ingest_logs(tmp_path / "h.bag", platform="husky_a200")
    soc, volt = table.frame["soc"].to_numpy(), table.frame["voltage_v"].to_numpy()
    assert soc[0] == pytest.approx(0.90, abs=0.01)
    assert HUSKY.battery.soc_at_ocv(float(np.percentile(volt[:50], 95))) < 0.8      # the voltage alone reads less


@pytest.mark.skipif(not REALPOWER.is_dir(), reason=f"{REALPOWER} (BorealTC) is not on this machine")
def test_each_terrains_physics_are_solved_on_its_own_drives() -> None:
    """The description's terrain: section is what the per-terrain calibration solves (to 1 %), each
    terrain within its stated weighted RMS error of BorealTC's bins, asphalt better than the joint
    calibration's 23 %, snow near its drive-to-drive floor; and the ground orders as the real
    Husky's does: snow dearer than sandy loam, dearer than asphalt, per metre at 0.4 m/s."""
    from husky_calibration import TERRAIN_NAMES, per_terrain

    table = per_terrain(HUSKY).set_index("terrain")
    assert set(table.index) == set(HUSKY.terrain) == set(TERRAIN_NAMES.values())
    for name, row in table.iterrows():
        given = HUSKY.terrain[str(name)]
        for key in ("no_load_current_a", "scrub_torque_nm"):
            assert getattr(given, key) == pytest.approx(row[key], rel=0.01), (name, key)
    limits = {"asphalt": 0.21, "flooring": 0.08, "ice": 0.13, "sandy_loam": 0.07, "snow": 0.26}
    for name, limit in limits.items():
        assert table.loc[name, "error"] < limit
        assert table.loc[name, "error"] <= table.loc[name, "joint_error"]
    assert table.loc["snow", "error"] < table.loc["snow", "drive_floor"] + 0.03
    per_m = {t: drive_power(HUSKY.on_terrain(t), 0.4, 0.0) / 0.4 for t in HUSKY.terrain}
    assert per_m["snow"] > per_m["sandy_loam"] > per_m["asphalt"]
    assert drive_power(HUSKY.on_terrain("ice"), 0.0, 0.6) < 0.5 * drive_power(HUSKY.on_terrain("asphalt"), 0.0, 0.6)
