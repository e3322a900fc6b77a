"""One run, several files: a recipe joins a run's power, odometry and IMU files by time."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from powerfit.core.errors import ConfigError, IngestError
from powerfit.core.robot import load_platform
from powerfit.ingest.pipeline import ingest_logs
from powerfit.sim import sensors, simulate_teleop

RECIPE = """name: rc_car
platform: jackal
file: {delimiter: comma, header: true}
time: {column: t, unit: s}
join:
  files:
    power: "POWER"
    odom: {pattern: "ODOM", time: stamp}
  base: power
  method: METHOD
  tolerance_s: 0.05
signals:
  v: {column: odom.vx, unit: m/s}
  omega: {column: odom.wz, unit: rad/s}
  current: {column: power.current, unit: A}
  voltage: {column: power.bus_voltage, unit: V}
"""


@pytest.fixture(scope="module")
def session():
    run = simulate_teleop(robot=load_platform("jackal"), minutes=1.0, seed=4, epoch_s=1.7e9)
    return run


def _write(folder: Path, run, shift_s: float = 0.0, power_name: str = "power.csv", odom_name: str = "odom.csv",
           odom_clock_offset_s: float = 0.0) -> None:
    """The run as an RC car logs it: the battery monitor at 50 Hz, the odometry at 30 Hz, each on its
    own stamps (the odometry's a little late, as its own node)."""
    folder.mkdir(parents=True, exist_ok=True)
    tr = run.sim.trace
    tp = np.arange(tr["t_s"][0], tr["t_s"][-1], 0.02)
    volts = sensors.window_mean(tr, "voltage_v", tp, 0.02)
    amps = sensors.window_mean(tr, "current_a", tp, 0.02)
    (folder / power_name).write_text("t,bus_voltage,current\n" + "".join(
        f"{t + shift_s:.4f},{v:.4f},{i:.4f}\n" for t, v, i in zip(tp, volts, amps, strict=True)))
    to = np.arange(tr["t_s"][0] + 0.013, tr["t_s"][-1], 1 / 30)
    vx, wz = (sensors.window_mean(tr, f, to, 0.0) for f in ("v", "omega"))
    (folder / odom_name).write_text("stamp,vx,wz\n" + "".join(
        f"{t + shift_s + odom_clock_offset_s:.4f},{a:.5f},{b:.5f}\n" for t, a, b in zip(to, vx, wz, strict=True)))


def _recipe(tmp_path: Path, power: str = "power*.csv", odom: str = "odom*.csv", method: str = "interpolate") -> str:
    path = tmp_path / "rc.yaml"
    path.write_text(RECIPE.replace("POWER", power).replace("ODOM", odom).replace("METHOD", method))
    return str(path)


@pytest.mark.parametrize("method", ["interpolate", "nearest"])
def test_a_folder_of_files_is_one_run_with_the_true_energy(tmp_path: Path, session, method: str) -> None:
    _write(tmp_path / "run1", session)
    table = ingest_logs(tmp_path / "run1", recipe=_recipe(tmp_path, method=method))
    frame = table.frame
    assert frame["run"].nunique() == 1
    energy = float(frame["power_w"].sum() / table.meta["rate_hz"])
    assert energy == pytest.approx(session.sim.energy_j, rel=0.01)
    # the speeds come from the odometry file, on the power file's rows
    assert frame["v_mps"].abs().max() == pytest.approx(np.abs(session.sim.trace["v"]).max(), rel=0.05)
    assert {s["path"].rsplit("/", 1)[-1] for s in table.meta["sources"]} == {"power.csv", "odom.csv"}


def test_a_folder_of_folders_is_several_runs_and_run_keys_pair_files(tmp_path: Path, session) -> None:
    _write(tmp_path / "site" / "a", session)
    _write(tmp_path / "site" / "b", session, shift_s=100.0)
    table = ingest_logs(tmp_path / "site", recipe=_recipe(tmp_path))
    assert table.frame["run"].nunique() == 2
    _write(tmp_path / "pairs", session, power_name="pro_00.csv", odom_name="odo_00.csv")
    _write(tmp_path / "pairs", session, power_name="pro_01.csv", odom_name="odo_01.csv")
    table = ingest_logs(tmp_path / "pairs", recipe=_recipe(tmp_path, "pro_{run}.csv", "odo_{run}.csv"))
    assert [r["source"].rsplit("/", 1)[-1] for r in table.meta["runs"]] == ["pro_00.csv", "pro_01.csv"]


def test_files_with_no_common_time_are_refused_naming_their_spans(tmp_path: Path, session) -> None:
    _write(tmp_path / "run", session, odom_clock_offset_s=5000.0)     # the odometry on another clock
    with pytest.raises(IngestError, match=r"power spans 0\.\d+\.\.60\.\d+ s and odom 500\d\.\d+\.\.5060\.\d+ s: no common time"):
        ingest_logs(tmp_path / "run", recipe=_recipe(tmp_path))


def test_a_run_lacking_a_file_or_given_as_one_file_is_one_line(tmp_path: Path, session) -> None:
    _write(tmp_path / "run", session)
    (tmp_path / "run" / "odom.csv").unlink()
    with pytest.raises(IngestError, match=r"no file matches join.files.odom \(odom\*.csv\)"):
        ingest_logs(tmp_path / "run", recipe=_recipe(tmp_path))
    with pytest.raises(IngestError, match="give the run's folder"):
        ingest_logs(tmp_path / "run" / "power.csv", recipe=_recipe(tmp_path))
    _write(tmp_path / "pairs", session, power_name="pro_00.csv", odom_name="odo_00.csv")
    (tmp_path / "pairs" / "odo_00.csv").rename(tmp_path / "pairs" / "odo_07.csv")
    with pytest.raises(IngestError, match=r"pro_00.csv has no odo_00.csv beside it"):
        ingest_logs(tmp_path / "pairs", recipe=_recipe(tmp_path, "pro_{run}.csv", "odo_{run}.csv"))


@pytest.mark.parametrize(("change", "said"), [
    (("odom.vx", "vx"), "names a column with its file, FILE.COLUMN"),
    (("tolerance_s: 0.05", "tolerance_s: 0"), "join.tolerance_s 0"),
    (("method: interpolate", "method: cubic"), "join.method 'cubic'"),
    (("base: power", "base: gps"), "join.base 'gps'"),
    (("POWER", "pro_{run}.csv"), "every pattern takes it or none does")])
def test_bad_join_sections_are_one_line(tmp_path: Path, change: tuple[str, str], said: str) -> None:
    from powerfit.ingest.recipe import load_recipe

    text = RECIPE.replace("METHOD", "interpolate").replace(*change).replace("POWER", "p*.csv").replace("ODOM", "o*.csv")
    (tmp_path / "r.yaml").write_text(text)
    with pytest.raises(ConfigError, match=said):
        load_recipe(tmp_path / "r.yaml")


def test_inspect_guesses_a_joined_recipe_for_a_folder_of_tables(tmp_path: Path, session) -> None:
    import subprocess
    import sys

    _write(tmp_path / "car", session)
    r = subprocess.run([sys.executable, "-m", "powerfit", "inspect", "car", "--platform", "jackal", "--recipe-out",
                        "guess.yaml"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    import yaml

    raw = yaml.safe_load((tmp_path / "guess.yaml").read_text())
    assert raw["join"]["base"] == "power" and raw["join"]["files"]["odom"] == {"pattern": "odom.csv", "time": "stamp"}
    assert raw["signals"]["v"]["column"] == "odom.vx" and raw["signals"]["voltage"]["column"] == "power.bus_voltage"
    table = ingest_logs(tmp_path / "car", recipe=str(tmp_path / "guess.yaml"))
    assert float(table.frame["power_w"].sum() / table.meta["rate_hz"]) == pytest.approx(session.sim.energy_j, rel=0.01)
    r = subprocess.run([sys.executable, "-m", "powerfit", "ingest", "car", "-o", "t.parquet"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "powerfit inspect" in r.stderr and "--recipe-out" in r.stderr, r.stderr
