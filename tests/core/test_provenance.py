"""Every bundled description says where its values come from, and the commands say once where a
robot's power physics do not stand on its own data."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from powerfit.core.errors import ConfigError
from powerfit.core.provenance import ON_DATA, POWER_SECTIONS
from powerfit.core.robot import bundled_platforms, load_platform, robot_from_dict
from powerfit.sim.power import true_power_w

SECTIONS = ("geometry", "limits", "motor", "drivetrain", "electronics", "battery")


@pytest.mark.parametrize("name", bundled_platforms())
def test_every_bundled_description_states_each_sections_basis(name: str) -> None:
    robot = load_platform(name)
    assert set(SECTIONS) <= set(robot.provenance), sorted(set(SECTIONS) - set(robot.provenance))
    assert all(p.source for p in robot.provenance.values())
    if robot.terrain:
        assert "terrain" in robot.provenance
    on_data = all(robot.provenance[s].basis in ON_DATA for s in (*POWER_SECTIONS, *(["terrain"] * bool(robot.terrain))))
    assert (robot.power_physics_note() is None) == on_data


def test_the_notes_name_what_is_not_calibrated() -> None:
    assert load_platform("turtlebot3_burger").power_physics_note() is None
    note = load_platform("jackal").power_physics_note()
    assert note and "motor derived" in note and "electronics assumed" in note
    assert "electronics assumed" in (load_platform("husky_a200").power_physics_note() or "")
    bare = robot_from_dict({"name": "mine"})
    assert "states no provenance" in (bare.power_physics_note() or "")


def test_provenance_is_documentation_not_the_robot(tmp_path: Path) -> None:
    robot = load_platform("jackal")
    raw = yaml.safe_load(robot.dump())
    assert raw["provenance"]["motor"]["basis"] == "derived"
    assert robot_from_dict(raw) == robot                      # the dump reads back whole
    del raw["provenance"]
    assert robot_from_dict(raw).digest() == robot.digest()    # and the digest ignores it


@pytest.mark.parametrize(("provenance", "said"), [
    ({"motr": {"basis": "derived"}}, "provenance of 'motr': no such section"),
    ({"motor": {"basis": "guessed"}}, "choose calibrated, figures"),
    ({"motor": "derived"}, "provenance.motor must be"),
    ({"motor": {"basis": "measured", "by": "me"}}, "provenance.motor must be")])
def test_bad_provenance_is_one_line(provenance: dict, said: str) -> None:
    with pytest.raises(ConfigError, match=said):
        robot_from_dict({"name": "mine", "provenance": provenance}, "mine.yaml")


def test_the_jackal_is_the_huskys_calibration_scaled_as_its_file_says() -> None:
    """The derivation in jackal.yaml, recomputed from husky_a200.yaml: a recalibrated Husky makes
    this fail until the Jackal is derived afresh."""
    h, j = load_platform("husky_a200"), load_platform("jackal")
    speed = h.limits.wheel_limit_radps[1] / j.limits.wheel_limit_radps[1] * 25.0 / 24.0
    k = h.motor.torque_constant_nm_per_a * speed
    load = (j.geometry.mass_kg * j.geometry.wheel_radius_m) / (h.geometry.mass_kg * h.geometry.wheel_radius_m)
    weight = j.geometry.mass_kg / h.geometry.mass_kg
    expect = {
        "torque_constant_nm_per_a": k,
        "winding_resistance_ohm": h.motor.winding_resistance_ohm * (k / h.motor.torque_constant_nm_per_a) ** 2
        / load * (j.limits.wheel_limit_radps[1] / h.limits.wheel_limit_radps[1]),
        "no_load_current_a": h.motor.torque_constant_nm_per_a * h.motor.no_load_current_a * load / k,
        "idle_current_a": h.motor.idle_current_a * weight,
    }
    for key, value in expect.items():
        assert getattr(j.motor, key) == pytest.approx(value, rel=0.005), key
    scrub = h.drivetrain.scrub_torque_nm * weight * j.geometry.wheel_separation_m / h.geometry.wheel_separation_m
    assert j.drivetrain.scrub_torque_nm == pytest.approx(scrub, rel=0.005)


def test_a_jackal_pays_to_turn_in_place_as_a_skid_steer_does() -> None:
    """Borrowing the Burger's physics gave the Jackal the same power standing and turning in place."""
    for name in ("jackal", "husky_a200"):
        p = load_platform(name)
        volts = float(p.battery.ocv(0.8))

        def power(v: float, w: float, p=p, volts=volts) -> float:
            wl, wr = p.geometry.wheel_speeds(v, w)
            return float(true_power_w(p, np.array([wl]), np.array([wr]), np.zeros(1), np.zeros(1), volts)[0])

        rest, straight, spin = power(0, 0), power(0.5 * p.limits.v_max_mps, 0), power(0, 0.5 * p.limits.omega_max_radps)
        assert rest < straight < spin and spin > 2.5 * straight, (name, rest, straight, spin)


def test_simulate_says_the_note_once_and_only_for_such_a_robot(tmp_path: Path) -> None:
    for name, expect in (("jackal", 1), ("turtlebot3_burger", 0)):
        r = subprocess.run([sys.executable, "-m", "powerfit", "simulate", "teleop", "-o", f"{name}.bag", "--platform",
                            name, "--minutes", "0.05", "--start-time", "1700000000"], cwd=tmp_path, capture_output=True,
                           text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        assert r.stderr.count("note: the jackal's power physics") == expect, r.stderr
