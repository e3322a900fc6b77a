"""The recipe guesser reads names and values: it knows common exports, never sums currents of
different kinds, never guesses a voltage where a voltage column exists, and says how sure it is."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest
import yaml

from powerfit.core.robot import load_platform
from powerfit.ingest.guess import guess_recipe
from powerfit.ingest.pipeline import ingest_logs

REALPOWER = Path(__file__).resolve().parents[2].parent / "shared" / "realpower"
needs_realpower = pytest.mark.skipif(not REALPOWER.is_dir(), reason=f"{REALPOWER} is absent (the shared recordings)")


def _guess(tmp_path: Path, log: Path, platform: str | None = None) -> tuple[dict, Path]:
    text = guess_recipe(log, load_platform(platform) if platform else None, platform)
    assert max(len(line) for line in text.splitlines()) <= 80
    path = tmp_path / "guess.yaml"
    path.write_text(text)
    return yaml.safe_load(text), path


def _vesc_log(path: Path, n: int = 400) -> dict[str, np.ndarray]:
    """A VESC Tool log: semicolons, milliseconds of the day, phase and input currents, counters."""
    rng = np.random.default_rng(4)
    t = 36_000_000 + np.arange(n) * 50.0
    cols = {"ms_today": t, "input_voltage": 50.4 + 0.2 * rng.standard_normal(n), "temp_mos": 31 + 0 * t,
            "current_motor": 30 + 5 * rng.standard_normal(n), "current_in": 9 + 2 * rng.random(n),
            "d_axis_current": rng.standard_normal(n), "q_axis_current": 30 + rng.standard_normal(n),
            "erpm": 12000 + 0 * t, "duty_cycle": 0.4 + 0 * t, "amp_hours": np.cumsum(rng.random(n)) * 1e-4,
            "amp_hours_charged": np.zeros(n), "watt_hours": np.cumsum(rng.random(n)) * 5e-3}
    with path.open("w") as f:
        f.write(";".join(cols) + "\n")
        for row in zip(*cols.values(), strict=True):
            f.write(";".join(f"{v:.6g}" for v in row) + "\n")
    return cols


def test_a_vesc_log_takes_the_input_current_alone_and_its_own_voltage(tmp_path: Path) -> None:
    cols = _vesc_log(tmp_path / "vesc.csv")
    raw, recipe = _guess(tmp_path, tmp_path / "vesc.csv")
    assert raw["file"]["delimiter"] == "semicolon"
    assert raw["time"] == {"column": "ms_today", "unit": "ms"}
    assert raw["signals"]["current"] == {"column": "current_in", "unit": "A"}
    assert raw["signals"]["voltage"] == {"column": "input_voltage", "unit": "V"}
    text = recipe.read_text()
    assert "counters, not currents: amp_hours, amp_hours_charged" in text.replace("\n  #   ", " ")
    assert "current (sure)" in text and "voltage (sure)" in text
    raw["signals"]["v"] = {"column": "erpm", "unit": "m/s", "scale": 1e-5}         # motion, to ingest it
    raw["signals"]["omega"] = {"column": "duty_cycle", "unit": "rad/s", "scale": 0.01}
    recipe.write_text(yaml.safe_dump(raw))
    table = ingest_logs(tmp_path / "vesc.csv", recipe=str(recipe), platform="jackal").frame
    expect = float(np.mean(cols["input_voltage"] * cols["current_in"]))
    assert table["power_w"].mean() == pytest.approx(expect, rel=0.01)


def test_a_bus_voltage_column_is_the_pack_voltage_not_a_guessed_nominal(tmp_path: Path) -> None:
    log = tmp_path / "car.csv"
    t = np.arange(300) * 0.02
    log.write_text("t,vx,wz,cI,bus_voltage\n" + "".join(f"{a:.2f},{1.5:.2f},{0.1:.2f},{4 + a % 1:.3f},16.4\n" for a in t))
    raw, _ = _guess(tmp_path, log)
    s = raw["signals"]
    assert s["voltage"] == {"column": "bus_voltage", "unit": "V"}
    assert s["current"] == {"column": "cI", "unit": "A"}
    assert s["v"]["column"] == "vx" and s["omega"]["column"] == "wz"
    assert "nominal" not in log.with_name("guess.yaml").read_text().replace("# voltage: {nominal", "")


def test_a_ros_csv_export_is_read_by_its_field_names(tmp_path: Path) -> None:
    log = tmp_path / "cmd.csv"
    t0 = 1_700_000_000_000_000_000
    rows = "".join(f"{t0 + k * 100_000_000},0.2,0.5,12.1,-1.1\n" for k in range(100))
    log.write_text("%time,field.twist.linear.x,field.twist.angular.z,field.voltage,field.current\n" + rows)
    raw, _ = _guess(tmp_path, log)
    assert raw["time"] == {"column": "%time", "unit": "ns"}
    assert raw["signals"]["v"]["column"] == "field.twist.linear.x"
    assert raw["signals"]["omega"]["column"] == "field.twist.angular.z"
    assert raw["signals"]["voltage"]["column"] == "field.voltage"


def test_no_voltage_column_asks_for_one_or_takes_the_platforms_pack(tmp_path: Path) -> None:
    log = tmp_path / "drive.csv"
    log.write_text("time,velL,velR,curL,curR,current_total_ah\n"
                   + "".join(f"{k * 0.1:.1f},0.3,0.3,5,6,{k * 0.001:.3f}\n" for k in range(100)))
    raw, recipe = _guess(tmp_path, log)
    assert "voltage" not in raw["signals"]
    assert "--platform ROBOT" in recipe.read_text()
    assert raw["signals"]["current"] == {"sum": ["curL", "curR"], "unit": "A"}     # not the counter
    raw, _ = _guess(tmp_path, log, "husky_a200")
    assert raw["platform"] == "husky_a200"
    assert raw["signals"]["voltage"]["nominal"] == pytest.approx(load_platform("husky_a200").battery.nominal_v, rel=1e-3)


def test_speeds_beyond_the_platforms_limits_are_doubted(tmp_path: Path) -> None:
    log = tmp_path / "fast.csv"
    log.write_text("time,v,omega,power\n" + "".join(f"{k * 0.1:.1f},3.0,0.2,20\n" for k in range(50)))
    _raw, recipe = _guess(tmp_path, log, "turtlebot3_burger")
    text = " ".join(recipe.read_text().split())
    assert "v (likely): peak 3 m/s, beyond" in text and "check the unit" in text
    assert "power (sure)" in text


@needs_realpower
@pytest.mark.parametrize(("log", "recipe", "platform"), [
    ("borealtc_husky/ASPHALT/pro_00.csv", "borealtc_husky", "husky_a200"),
    ("m100_rodrigues/flights/1.csv", "m100_rodrigues", None),
    ("regbot_dtu/square_1.txt", "regbot_dtu", "regbot")])
def test_a_guessed_recipe_gives_the_bundled_recipes_power_within_2_percent(tmp_path: Path, log: str, recipe: str,
                                                                              platform: str | None) -> None:
    _raw, guessed = _guess(tmp_path, REALPOWER / log, platform)
    ours = ingest_logs(REALPOWER / log, recipe=str(guessed), **({"platform": platform} if platform else {})).frame
    bundled = yaml.safe_load(files("powerfit").joinpath(f"data/recipes/{recipe}.yaml").read_text())
    bundled.pop("keep", None)                     # the same rows on both sides
    (tmp_path / "bundled.yaml").write_text(yaml.safe_dump(bundled))
    theirs = ingest_logs(REALPOWER / log, recipe=str(tmp_path / "bundled.yaml")).frame
    assert len(ours) == len(theirs)
    assert ours["power_w"].mean() == pytest.approx(theirs["power_w"].mean(), rel=0.02)
