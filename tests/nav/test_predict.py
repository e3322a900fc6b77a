"""Mission energy: known answers for a path, a drive's prediction against the simulator's true
energy, the reserve refusal, and the `predict` command."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from powerfit.core.robot import default_platform
from powerfit.mission import NavRefused, NavRequest, navigate
from powerfit.nav.predict import energy_band, predict_path
from tests.clirun import here


def _model(expr) -> ca.Function:
    v, w = ca.SX.sym("v"), ca.SX.sym("w")
    return ca.Function("power", [v, w], [expr(v, w)], ["v_mps", "omega_radps"], ["power_w"])


def test_a_straight_path_costs_idle_time_plus_speed() -> None:
    """P = 6 + 10 v on a 2 m line at 0.2 m/s, 0.3 m/s² from rest to rest: time = d/v + v/a,
    energy = 6 W x time + 10 x distance."""
    path = np.column_stack([np.linspace(0, 2, 101), np.zeros(101)])
    p = predict_path(_model(lambda v, w: 6 + 10 * v), default_platform(), path, v_max_mps=0.2, omega_max_radps=1.0,
                     accel_mps2=0.3, band=(0.05, "test"))
    t = 2 / 0.2 + 0.2 / 0.3
    assert p.time_s == pytest.approx(t, rel=1e-3)
    assert p.energy_j == pytest.approx(6 * t + 10 * 2, rel=0.01)
    assert p.high_j == pytest.approx(1.05 * p.energy_j) and p.end_soc < 1.0


def test_a_drive_counts_each_command_for_as_long_as_it_was_held() -> None:
    """P = 6 + 10 |v|: a 0.2 s command at 0.2 m/s, a 3 s back-off at -0.05 m/s (a stall recovery),
    a 1.5 s wait while a path is replanned, a last 0.2 s command: 8 x 0.2 + 6.5 x 3 + 6 x 1.5 + 8 x 0.2 J."""
    import pandas as pd

    from powerfit.nav.predict import predict_drive

    log = pd.DataFrame({"t_s": [0.0, 0.2, 3.2, 4.7], "v_mps": [0.2, -0.05, 0.0, 0.2], "omega_radps": [0.0] * 4})
    p = predict_drive(_model(lambda v, w: 6 + 10 * ca.fabs(v)), default_platform(), log, period_s=0.2)
    assert p.time_s == pytest.approx(4.9)
    assert p.energy_j == pytest.approx(8 * 0.2 + 6.5 * 3 + 6 * 1.5 + 8 * 0.2)


def test_a_drive_is_priced_as_the_odometry_measured_it_not_as_commanded() -> None:
    """P = 6 + 10 |v|. Commanded 0.2 m/s throughout, but the odometry's twist at the next row
    shows 0.1 m/s (the wheels lagged), then a 0.5 rad/s turn in place; a row without a twist and
    the last row keep their command: (6 + 1) x 0.6 + 8 x 0.2 + 6 x 0.2 + 8 x 0.2 J."""
    import pandas as pd

    from powerfit.nav.predict import measured_motion, predict_drive

    log = pd.DataFrame({"t_s": [0.0, 0.2, 0.4, 0.6, 0.8, 1.0], "v_mps": [0.2] * 6, "omega_radps": [0.0] * 6,
                        "odom_v_mps": [0.0, 0.1, 0.1, 0.1, np.nan, 0.0],
                        "odom_omega_radps": [0.0, 0.0, 0.0, 0.0, np.nan, 0.5]})
    v, w, held, measured = measured_motion(log, 0.2)
    assert measured and v == pytest.approx([0.1, 0.1, 0.1, 0.2, 0.0, 0.2])
    assert w == pytest.approx([0, 0, 0, 0, 0.5, 0]) and held == pytest.approx([0.2] * 6)
    power = _model(lambda v, w: 6 + 10 * ca.fabs(v))
    p = predict_drive(power, default_platform(), log, period_s=0.2)
    assert p.energy_j == pytest.approx(7 * 0.6 + 8 * 0.2 + 6 * 0.2 + 8 * 0.2) and "4 of 6 rows" in p.how
    no_odom = predict_drive(power, default_platform(), log.drop(columns=["odom_v_mps", "odom_omega_radps"]),
                            period_s=0.2)
    assert no_odom.energy_j == pytest.approx(8 * 1.2) and "commands" in no_odom.how


def test_a_measured_drive_pays_for_its_accelerations_and_survives_a_repeated_stamp() -> None:
    """P = 6 + 20 a: the odometry ramps 0 → 0.2 m/s over 1 s and holds it; a stamp repeated twice
    (rows held no time) leaves the energy finite and the time the same."""
    import pandas as pd

    from powerfit.nav.predict import predict_drive

    a = ca.SX.sym("a")
    power = ca.Function("power", [a], [6 + 20 * a], ["a_mps2"], ["power_w"])
    t = np.arange(11) * 0.2
    odom = np.r_[0.0, np.minimum(np.arange(1, 11) * 0.04, 0.2)]      # the twist at row i+1: row i's motion
    log = pd.DataFrame({"t_s": t, "v_mps": 0.2, "omega_radps": 0.0, "odom_v_mps": odom, "odom_omega_radps": 0.0})
    p = predict_drive(power, default_platform(), log, period_s=0.2)
    # 6 W for 2.2 s, plus 20 J per m/s gained: 0.16 m/s between the first row's mean speed and the
    # cruise, up to 0.2 m/s counting the first row's own start from rest
    assert 6 * 2.2 + 20 * 0.16 - 1e-9 <= p.energy_j <= 6 * 2.2 + 20 * 0.2
    twice = pd.concat([log.iloc[:5], log.iloc[4:5], log.iloc[4:5], log.iloc[5:]], ignore_index=True)
    again = predict_drive(power, default_platform(), twice, period_s=0.2)
    assert np.isfinite(again.energy_j) and again.time_s == pytest.approx(2.2)


def test_band_comes_from_held_out_runs() -> None:
    doc = {"validation_runs": [{"energy_error": 0.02}, {"energy_error": -0.04}], "selected": None, "front": []}
    assert energy_band(doc)[0] == pytest.approx(0.04)
    doc = {"validation_runs": [], "selected": 0, "front": [{"val": {"nmae": 0.03}}]}
    assert energy_band(doc)[0] == pytest.approx(0.03)


@pytest.mark.slow
def test_a_drive_is_predicted_within_3_percent_of_the_true_energy() -> None:
    out = navigate(NavRequest(world="open_room", goal=(1.5, 0.5), params="fast"))
    s = out.summary
    assert s["success"] and abs(s["prediction_error_pct"]) < 3.0, s["prediction_error_pct"]
    assert s["planned_energy"]["predicted_energy_j"] > 0 and s["predicted_end_soc"] < 1.0


def test_reserve_refuses_a_goal_beyond_the_battery(tmp_path: Path) -> None:
    (tmp_path / "tiny.yaml").write_text("name: tiny_pack_burger\nbattery: {capacity_ah: 0.002}\n")
    from powerfit.core.robot import load_platform

    robot = load_platform(tmp_path / "tiny.yaml")
    with pytest.raises(NavRefused, match=r"holds .* J above the --reserve 0.2; charge"):
        navigate(NavRequest(world="open_room", goal=(1.5, 0.5), params="fast", platform=robot,
                            model=Path(__file__).resolve().parents[2] / "powerfit/data/models/burger_power.json",
                            reserve=0.2, allow_other_model=True))                 # (the Burger's model, insisted on)
    r = here("nav", "-o", "run", "--world", "open_room", "--goal", "1.5,0.5", "--platform", str(tmp_path / "tiny.yaml"),
             "--model", str(Path(__file__).resolve().parents[2] / "powerfit/data/models/burger_power.json"),
             "--reserve", "0.2", "--profile", "fast", "--allow-other-model", cwd=tmp_path)
    assert r.returncode == 1 and "nothing was driven" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    s = json.loads((tmp_path / "run" / "summary.json").read_text())         # the refusal is kept, saying why
    assert s["status"] == "beyond_reserve" and s["energy_j"] == 0.0 and s["planned_energy"]["predicted_energy_high_j"] > 0
    again = here("nav", "-o", "run", "--world", "open_room", "--goal", "1.5,0.5", "--profile", "fast", cwd=tmp_path)
    assert again.returncode == 0, again.stderr                               # the refusal does not block the retry
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["status"] == "reached"
    third = here("nav", "-o", "run", "--world", "open_room", "--goal", "1.5,0.5", "--profile", "fast", cwd=tmp_path)
    assert third.returncode == 1 and "output exists; pass --force" in third.stderr    # a driven run is kept


@pytest.mark.slow
def test_predict_command_on_a_plan_and_a_run(tmp_path: Path) -> None:
    def cli(*args: str) -> subprocess.CompletedProcess[str]:
        return here(*args, cwd=tmp_path)

    assert cli("plan", "open_room", "--start", "0,0", "--goal", "1.5,0.5", "-o", "p.csv").returncode == 0
    r = cli("predict", "p.csv")
    assert r.returncode == 0 and " J (" in r.stdout and "end SoC" in r.stdout
    assert cli("nav", "-o", "run", "--world", "open_room", "--goal", "1.5,0.5", "--profile", "fast").returncode == 0
    r = cli("predict", "run")
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert r.returncode == 0 and f"the run took {s['energy_j']:.0f} J" in r.stdout
    bad = cli("predict", "nope.csv")
    assert bad.returncode == 1 and len(bad.stderr.splitlines()) == 1


@pytest.mark.parametrize(("log", "summary", "needle"), [
    (b"PAR1 not parquet", "{}", "log.parquet: not a readable Parquet log"),
    (None, "{bad", "summary.json: not valid JSON"),
    (None, "[1, 2]", "summary.json: a run summary is a JSON object"),
    (None, '{"control_period_s": "fast"}', "control_period_s 'fast' must be a positive number"),
    (None, '{"energy_j": ' + "1" * 400 + "}", "energy_j 11111111111111111111… (400 characters) must be"),
    ("no omega", "{}", "a run log needs numeric v_mps and omega_radps columns (lacks omega_radps)"),
    ("empty", "{}", "the run log holds no rows"),
    (None, '{"control_period_s": 1e300}', "control_period_s 1e+300 must be a positive number up to 60"),
])
def test_a_damaged_run_folder_is_refused_in_one_line(tmp_path: Path, log: bytes | str | None, summary: str,
                                                     needle: str) -> None:
    import pandas as pd

    run = tmp_path / "run"
    run.mkdir()
    frame = pd.DataFrame({"t_s": [0.0, 0.2, 0.4], "v_mps": [0.0, 0.1, 0.1], "omega_radps": [0.0, 0.0, 0.1]})
    if isinstance(log, bytes):
        (run / "log.parquet").write_bytes(log)
    else:
        {"no omega": frame.drop(columns=["omega_radps"]), "empty": frame.iloc[:0]}.get(log, frame).to_parquet(
            run / "log.parquet")
    (run / "summary.json").write_text(summary)
    r = here("predict", "run", cwd=tmp_path)
    assert r.returncode == 1 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr
    assert needle in r.stderr, r.stderr
    (run / "summary.json").unlink()
    if log is None:                                    # the same log without a summary: predicted
        assert here("predict", "run", cwd=tmp_path).returncode == 0


def test_a_run_is_priced_as_the_robot_it_drove_and_another_robots_model_is_refused(tmp_path: Path) -> None:
    """A Husky's run folder keeps its description and model: `predict RUN` with no options prices
    it as the Husky with the Husky's model, as nav did; the TurtleBot3's model is refused for it,
    by nav too, in one line and with nothing written."""
    from powerfit.model.modelfile import bundled_model

    def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
        return here(*args, cwd=cwd)

    r = cli("nav", "--platform", "husky_a200", "--world", "open_field", "--goal", "2,0", "--profile", "fast",
            "-o", "run", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["model_platform"] == "husky_a200" and len(s["platform_sha256"]) == 64 and (tmp_path / "run" / "platform.yaml").is_file()
    p = cli("predict", "run", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert f"{s['predicted_energy_j']:.1f} J" in p.stdout                  # the same figure as nav's
    burger = str(bundled_model("turtlebot3_burger"))
    for args in (["predict", "run", "--model", burger],
                 ["nav", "--platform", "husky_a200", "--model", burger, "--world", "open_field", "--goal", "2,0", "-o", "b"]):
        bad = cli(*args, cwd=tmp_path)
        assert bad.returncode == 1 and "fitted for the turtlebot3_burger, not the husky_a200" in bad.stderr, bad.stderr
        assert len(bad.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "b").exists()
    summary = tmp_path / "run" / "summary.json"                 # the run's model gone: refused, never swapped
    summary.write_text(json.dumps({**s, "model": str(tmp_path / "gone.json")}))
    gone = cli("predict", "run", cwd=tmp_path)
    assert gone.returncode == 1 and "gone.json is gone or changed since the run; pass --model" in gone.stderr
    insist = cli("nav", "--platform", "husky_a200", "--model", burger, "--world", "open_field", "--goal", "2,0",
                 "--profile", "fast", "--allow-other-model", "-o", "c", cwd=tmp_path)
    assert insist.returncode == 0 and "note: " in insist.stdout and "fitted for the turtlebot3_burger" in insist.stdout


@pytest.mark.parametrize(("rows", "says"), [("0,0\nnan,1\n2,2\n", "row 2 of the path is (nan, 1)"),
                                            ("0,0\n1e300,0\n", "row 2 of the path is (1e+300, 0)")])
def test_a_path_with_a_point_no_robot_reaches_is_refused(tmp_path: Path, rows: str, says: str) -> None:
    """(It predicted 0.0 J, exit 0.)"""
    (tmp_path / "p.csv").write_text("x,y\n" + rows)
    r = here("predict", "p.csv", cwd=tmp_path)
    assert r.returncode == 1 and says in r.stderr and "finite and within" in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
