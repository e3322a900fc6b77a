"""The robot description: bundled platforms, validation, kinematics and sensor conversions."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from powerfit.core.errors import ConfigError
from powerfit.core.robot import Drive, bundled_platforms, default_platform, load_platform

BURGER = default_platform()


def test_bundled_platforms_load_and_validate() -> None:
    assert "turtlebot3_burger" in bundled_platforms()
    for name in bundled_platforms():
        d = load_platform(name)
        assert d.name == name
        assert d.geometry.track_m > 0 and d.battery.capacity_ah > 0


def test_burger_values_are_the_robotis_ones() -> None:
    g = BURGER.geometry
    assert (g.wheel_radius_m, g.wheel_separation_m, g.robot_radius_m) == (0.033, 0.160, 0.105)
    assert g.drive is Drive.differential and g.track_m == 0.160
    assert BURGER.battery.cells_series == 3 and BURGER.battery.capacity_ah == 1.8


def test_kinematics_round_trip_thesis_eq_3_5() -> None:
    g = BURGER.geometry
    wl, wr = g.wheel_speeds(np.array([0.1]), np.array([0.5]))
    assert wr == pytest.approx((2 * 0.1 + 0.5 * 0.16) / (2 * 0.033))
    v, w = g.twist(wl, wr)
    assert v == pytest.approx([0.1]) and w == pytest.approx([0.5])


def test_skid_steer_uses_its_effective_track(tmp_path: Path) -> None:
    f = tmp_path / "skid.yaml"
    f.write_text("name: skid\ngeometry: {drive: skid_steer, wheel_radius_m: 0.165, wheel_separation_m: 0.555,"
                 " effective_track_m: 1.2, robot_radius_m: 0.5}\n")
    d = load_platform(f)
    assert d.geometry.drive is Drive.skid_steer and d.geometry.track_m == 1.2
    wl, wr = d.geometry.wheel_speeds(0.0, 1.0)            # in-place turn: each side runs track/2 per rad
    assert wr * 0.165 == pytest.approx(0.6) and wl == pytest.approx(-wr)


def test_onset_terms_step_smoothly_on_the_wheels_and_the_yaw() -> None:
    import casadi as ca

    g = load_platform("husky_a200").geometry
    u = 2 * 0.02 / g.wheel_radius_m                               # twice the onset speed, in rad/s
    moving, turning = g.onset(np.array([0.0, u, u, -u]), np.array([0.0, 0.0, u, u]), np.array([0.0, 0.0, 0.0, 2 * 0.05]))
    assert moving == pytest.approx([0.0, np.tanh(4) / 2, np.tanh(4), np.tanh(4)])      # rest, one wheel, both, a spin
    assert turning == pytest.approx([0.0, 0.0, 0.0, np.tanh(4)])
    wl, wr, w = ca.SX.sym("wl"), ca.SX.sym("wr"), ca.SX.sym("w")
    f = ca.Function("onset", [wl, wr, w], [*g.onset(wl, wr, w)])
    got = [np.asarray(x).ravel() for x in f(np.array([0.1, u]), np.array([-0.3, u / 4]), np.array([0.02, -0.2]))]
    want = g.onset(np.array([0.1, u]), np.array([-0.3, u / 4]), np.array([0.02, -0.2]))
    assert np.allclose(got, want, rtol=0, atol=1e-12)                    # the NMPC's terms are the table's
    grad = ca.Function("g", [wl, wr, w], [ca.jacobian(ca.vertcat(*g.onset(wl, wr, w)), ca.vertcat(wl, wr, w))])
    assert np.allclose(np.asarray(grad(0.0, 0.0, 0.0)), 0.0)             # smooth at rest: no kink for the solver


def test_planning_margin_grows_with_the_robots_speed() -> None:
    from powerfit.nav.planning import reference_inflation_m

    assert reference_inflation_m(load_platform("turtlebot3_burger")) == pytest.approx(0.105 + 0.055)   # the thesis's
    husky = load_platform("husky_a200")
    assert reference_inflation_m(husky) == pytest.approx(0.60 + 0.25)
    assert husky.geometry.planning_margin_m / 0.055 == pytest.approx(husky.limits.v_max_mps / 0.22, rel=0.01)


def test_acs712_equations() -> None:
    # thesis eq. 2.1-2.3: mid-scale is 0 A, one count is 5/1023/0.1 A
    s = BURGER.sensors
    assert s.acs712_current(np.array([511.5])) == pytest.approx([0.0])
    assert s.acs712_current(np.array([512.0])) - s.acs712_current(np.array([511.0])) == pytest.approx([5 / 1023 / 0.1])


def test_firmware_conventions() -> None:
    fw = BURGER.firmware
    assert fw.battery_percentage(11.1, ros2=False) == pytest.approx(1.0)        # voltage / 11.1
    assert fw.battery_percentage(12.3, ros2=True) == pytest.approx(100.0)
    assert fw.battery_percentage(10.0, ros2=True) == pytest.approx(0.0)
    assert fw.joint_velocity(2.0, 0.033, ros2=False) == 2.0                      # rad/s
    assert fw.joint_velocity(2.0, 0.033, ros2=True) == pytest.approx(0.066)      # m/s at the tyre


@pytest.mark.parametrize(("text", "message"), [
    ("geometry: {wheel_radus_m: 0.1}\n", "did you mean 'wheel_radius_m'"),
    ("geometry: {drive: tracked}\n", "geometry.drive = 'tracked'"),
    ("battery: {capacity_ah: -1}\n", "battery.capacity_ah = -1"),
    ("motors: {}\n", "did you mean 'motor'"),
    ("- a\n- b\n", "a robot file is a mapping"),
    ("geometry: [\n", "not valid YAML"),
    ("geometry: {planning_margin_m: -0.1}\n", "geometry.planning_margin_m = -0.1"),
    ("geometry: {wheel_radius_m: 1" + "0" * 400 + "}\n", "geometry.wheel_radius_m = 1" + "0" * 19 +
     "… (401 characters): must be a positive number"),          # YAML's integers have no limit
    ("geometry: {wheel_radius_m: fast}\n", "geometry.wheel_radius_m = 'fast': must be a positive number"),
    ("firmware: {percentage_ros2_v: 12}\n", "firmware.percentage_ros2_v = 12: must be two increasing"),
    ("battery: {ocv_soc: [0, 0.5, 1], ocv_cell_v: [3.0, east, 4.2]}\n",
     "battery.ocv_cell_v = (3.0, 'east', 4.2): must be a list of numbers"),
    ("limits: {wheel_limit_voltage_v: [9, " + "1" * 400 + "], wheel_limit_radps: [4, 5]}\n",
     "limits.wheel_limit_voltage_v = (9, " + "1" * 16 + "… (405 characters): must be a list of numbers"),
    ("sensors: {slip_std: .nan}\n", "sensors.slip_std = nan: must be zero or positive"),
    ("geometry:\n  " + "x" * 1000 + ": 1\n", "unknown key '" + "x" * 19 + "… (1002 characters) in section 'geometry'"),
    # counts are whole numbers in a robot's range; numbers no booleans, no larger than any robot's
    ("sensors: {lidar_beams: 2.5}\n", "sensors.lidar_beams = 2.5: must be a whole number from 3 to 100000"),
    ("sensors: {current_adc_bits: 2000}\n", "sensors.current_adc_bits = 2000: must be a whole number from 1 to 32"),
    ("sensors: {encoder_ticks_per_rev: 0.001}\n", "sensors.encoder_ticks_per_rev = 0.001: must be a whole number"),
    ("battery: {cells_series: true}\n", "battery.cells_series = True: must be a whole number from 1 to 64"),
    ("battery: {capacity_ah: 1.0e-300}\n", "battery.capacity_ah = 1e-300: must be 0.001 to 100000"),
    ("motor: {no_load_current_a: -100}\n", "motor.no_load_current_a = -100: must be 0 to 1000"),
    ("battery: {cutoff_v: 100}\n", "battery.cutoff_v = 100: at or above the full pack's 12.6 V"),
    ("battery: {internal_resistance_ohm: 1.0e+308}\n", "battery.internal_resistance_ohm = 1e+308: larger than any"),
    ("geometry: {mass_kg: yes}\n", "geometry.mass_kg = True: must be a number, not true or false"),
])
def test_bad_descriptions_are_refused_in_one_line(tmp_path: Path, text: str, message: str) -> None:
    f = tmp_path / "robot.yaml"
    f.write_text(text)
    with pytest.raises(ConfigError, match=re.escape(message)) as err:
        load_platform(f)
    assert "\n" not in str(err.value) and len(str(err.value)) < 400


def test_a_firmware_voltage_range_may_come_as_a_list() -> None:
    from powerfit.core.robot import Firmware

    assert Firmware(percentage_ros2_v=[10.5, 12.3]).percentage_ros2_v == [10.5, 12.3]    # as code passes it


def test_unknown_platform_name_suggests_a_bundled_one() -> None:
    with pytest.raises(ConfigError, match="did you mean 'turtlebot3_burger'"):
        load_platform("turtlebot3_burgr")
