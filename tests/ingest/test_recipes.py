"""Recipes: any robot's tabular log onto the table — known answers on synthetic files, the three
public real-robot recordings as published, and bad recipes refused in one line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from powerfit.core import columns as C
from powerfit.core.errors import ConfigError, IngestError, PowerfitError
from powerfit.core.robot import load_platform
from powerfit.ingest import IngestSettings, ingest, ingest_logs
from powerfit.ingest.recipe import bundled_recipes, load_recipe

REALPOWER = Path(__file__).resolve().parents[3] / "shared" / "realpower"
needs_realpower = pytest.mark.skipif(not REALPOWER.is_dir(), reason=f"{REALPOWER} (the public real-robot "
                                     "recordings) is not on this machine")

SKID = """name: skid
platform: husky_a200
file: {delimiter: comma}
time: {column: t, unit: ms}
signals:
  wheel_left: {column: l, unit: km/h}
  wheel_right: {column: r, unit: km/h}
  current: {sum: [i1, i2], unit: mA}
  voltage: {nominal: 24}
"""


def _csv(path: Path, n: int = 200, rate: float = 20.0, l_kmh: float = 1.8, r_kmh: float = 3.6,
         i_ma: float = 2000.0) -> Path:
    t = np.arange(n) * 1000.0 / rate
    rows = "\n".join(f"{x:.1f},{l_kmh},{r_kmh},{i_ma},{i_ma}" for x in t)
    path.write_text("t,l,r,i1,i2\n" + rows + "\n")
    return path


def test_units_combinations_and_geometry_give_known_values(tmp_path: Path) -> None:
    (tmp_path / "skid.yaml").write_text(SKID)
    table = ingest_logs([_csv(tmp_path / "a.csv"), _csv(tmp_path / "b.csv")], recipe=str(tmp_path / "skid.yaml"))
    f = table.frame
    vl, vr = 1.8 / 3.6, 3.6 / 3.6                                        # km/h -> m/s
    assert f[C.V].to_numpy() == pytest.approx((vl + vr) / 2)
    assert f[C.OMEGA].to_numpy() == pytest.approx((vr - vl) / 0.555)     # the Husky's effective track
    assert f[C.WHEEL_L].to_numpy() == pytest.approx(vl / 0.1651)          # ground speed -> rad/s
    assert f[C.POWER].to_numpy() == pytest.approx(24 * 4.0)               # 2 x 2000 mA at the nominal 24 V
    assert table.meta["voltage_nominal"] and table.meta["platform"] == "husky_a200"
    assert [r["source"] for r in table.meta["runs"]] == [str(tmp_path / "a.csv"), str(tmp_path / "b.csv")]
    assert sorted(f["run"].unique()) == [0, 1]                            # both start at 0 s: two runs, not merged
    assert f.groupby("run")[C.T].min().tolist() == [pytest.approx(0.1), pytest.approx(0.1)]   # each from its own 0 s
    soc = f.loc[f["run"] == 0, C.SOC].to_numpy()                         # 4 A for 9.95 s from a 20 Ah pack
    assert soc[0] == pytest.approx(1.0, abs=1e-3) and soc[0] - soc[-1] == pytest.approx(4 * 9.9 / 3600 / 20, rel=0.02)


def test_the_start_of_charge_reads_the_open_circuit_behind_the_sag(tmp_path: Path) -> None:
    """A Husky that drives off at once draws 15 A: its terminal voltage sits 0.75 V under the
    open circuit, which the flat lead-acid curve would read as 0.3 of charge."""
    pack = load_platform("husky_a200").battery
    volt = float(pack.ocv(0.6)) - 15.0 * pack.internal_resistance_ohm
    (tmp_path / "r.yaml").write_text(SKID.replace("current: {sum: [i1, i2], unit: mA}", "current: {column: i, unit: A}")
                                     .replace("voltage: {nominal: 24}", "voltage: {column: u, unit: V}"))
    t = np.arange(200) * 50.0
    (tmp_path / "a.csv").write_text("t,l,r,i,u\n" + "".join(f"{x:.1f},3.6,3.6,15,{volt}\n" for x in t))
    soc = ingest_logs([tmp_path / "a.csv"], recipe=str(tmp_path / "r.yaml")).frame[C.SOC].to_numpy()
    assert soc[0] == pytest.approx(0.6, abs=0.005)          # (the terminal voltage alone: 0.30)
    assert pack.soc_at_ocv(volt) < 0.35


def test_a_run_folder_of_nav_ingests_what_the_robot_measured(tmp_path: Path) -> None:
    """`powerfit nav -o` folders as training rows: the odometry's twist (not the commands) and the
    battery's measured V x I (not the simulator's truth), one run per folder."""
    from powerfit.nav.run import empty_log

    t = np.arange(0.0, 20.0, 0.2)
    for k, folder in enumerate(("a", "b", "c")):
        log = empty_log().reindex(range(t.size))
        log["t_s"], log["odom_v_mps"], log["odom_omega_radps"] = t, 0.5 + 0.1 * k, 0.2
        log[C.V], log[C.OMEGA] = 1.0, 0.0                                # commanded: not what the wheels did
        log["power_measured_w"], log["power_true_w"], log[C.VOLTAGE] = 40.0 + k, 99.0, 12.0
        (tmp_path / folder).mkdir()
        log.to_parquet(tmp_path / folder / "log.parquet", index=False)
    table = ingest_logs([tmp_path / f for f in ("a", "b", "c")], recipe="powerfit_run")
    f = table.frame
    assert sorted(f["run"].unique()) == [0, 1, 2]
    assert [r["source"] for r in table.meta["runs"]] == [str(tmp_path / d / "log.parquet") for d in "abc"]
    for k in range(3):
        run = f[f["run"] == k]
        assert run[C.V].to_numpy() == pytest.approx(0.5 + 0.1 * k) and run[C.OMEGA].to_numpy() == pytest.approx(0.2)
        assert run[C.POWER].to_numpy() == pytest.approx(40.0 + k)
        assert run[C.WHEEL_L].to_numpy() == pytest.approx((0.5 + 0.1 * k - 0.2 * 0.160 / 2) / 0.033, rel=1e-3)
    with pytest.raises(PowerfitError, match="a folder; give its log files"):
        ingest_logs([tmp_path], recipe="powerfit_run")


def test_whitespace_text_with_comment_header_trailing_spaces_and_extra_columns(tmp_path: Path) -> None:
    (tmp_path / "r.yaml").write_text(
        "name: ws\nplatform: regbot\nfile: {delimiter: whitespace, comment: '%', header: false, "
        "names: [time, uL, uR, iL, iR, vL, vR, vbat]}\ntime: {column: time, unit: s}\nsignals:\n"
        "  wheel_left: {column: vL, unit: m/s}\n  wheel_right: {column: vR, unit: m/s}\n"
        "  power: {products: [[uL, iL], [uR, iR]], unit: W}\n  voltage: {column: vbat, unit: V}\n")
    lines = ["%% log", "%  1 time 0.003 sec", "% 2 3 voltage left right: 0.0 0.0"]
    lines += [f"{0.01 * k:.2f} 2.0 1.0 0.5 0.25 0.3 0.3 12.2 9 9 9 " for k in range(1, 301)]
    (tmp_path / "log.txt").write_text("\n".join(lines) + "\n")
    f = ingest_logs(tmp_path / "log.txt", recipe=str(tmp_path / "r.yaml")).frame
    assert f[C.POWER].to_numpy() == pytest.approx(2.0 * 0.5 + 1.0 * 0.25)
    assert f[C.V].to_numpy() == pytest.approx(0.3) and f[C.OMEGA].to_numpy() == pytest.approx(0.0, abs=1e-9)
    assert f[C.VOLTAGE].to_numpy() == pytest.approx(12.2)


def test_keep_trims_each_stretch_of_rows_inside_at_both_ends(tmp_path: Path) -> None:
    """Motors on for 5-12 s and 15-25 s of a 30 s file: with trim_s 1 the rows kept are
    6-11 s and 16-24 s (a drone's spool-up and touchdown left out), as two segments."""
    (tmp_path / "r.yaml").write_text(SKID + "keep: {column: i1, min: 1000, trim_s: 1.0}\n")
    t = np.arange(600) * 50.0
    on = ((t >= 5000) & (t < 12000)) | ((t >= 15000) & (t < 25000))
    rows = "\n".join(f"{x:.1f},1.8,3.6,{2000 * o},{2000 * o}" for x, o in zip(t, on, strict=True))
    (tmp_path / "a.csv").write_text("t,l,r,i1,i2\n" + rows + "\n")
    table = ingest_logs(tmp_path / "a.csv", recipe=str(tmp_path / "r.yaml"))
    spans = [(s["start_s"], s["end_s"]) for s in table.meta["segments"]]      # from the first row kept, 6 s
    assert spans == [(0.0, pytest.approx(4.95)), (pytest.approx(10.0), pytest.approx(17.95))]
    assert "less the first and last 1 s" in table.meta["recipe"]["keep"]
    (tmp_path / "r.yaml").write_text(SKID + "keep: {column: i1, min: 1000, trim_s: 6.0}\n")
    with pytest.raises(IngestError, match=r"keep\.trim_s 6 leaves no row"):
        ingest_logs(tmp_path / "a.csv", recipe=str(tmp_path / "r.yaml"))


@pytest.mark.parametrize(("edit", "needle"), [
    (("current: {sum: [i1, i2], unit: mA}", "current: {sum: [i1, i3], unit: mA}"), "names column 'i3', which the file lacks; its columns: t, l, r, i1, i2"),
    (("unit: km/h}\n  wheel_right", "unit: m/s/banana}\n  wheel_right"), "does not parse"),
    (("current: {sum: [i1, i2], unit: mA}", "current: {sum: [i1, i2], unit: V}"), "is not a A quantity"),
    (("  current: {sum: [i1, i2], unit: mA}\n  voltage: {nominal: 24}\n", ""), "no power signal"),
    (("  wheel_left: {column: l, unit: km/h}\n", ""), "no motion"),
    (("  voltage: {nominal: 24}\n", ""), "current without voltage"),
    (("voltage: {nominal: 24}", "voltage: {nominal: -24}"), "must be a positive number"),
    (("voltage: {nominal: 24}", "voltage: {nominal: 1" + "0" * 400 + "}"), "(401 characters): must be a positive"),
    (("unit: km/h}\n  wheel_right", "unit: km/h, scale: 1" + "0" * 400 + "}\n  wheel_right"),
     "scale 10000000000000000000… (401 characters): must be a number within ±1e+09"),
    (("signals:", "keep: {column: i1, min: 1" + "0" * 400 + "}\nsignals:"), "keep is {column: NAME"),
    (("platform: husky_a200\n", "platform: [1]\n"), "platform [1]: a bundled platform's name or a robot YAML"),
    (("file: {delimiter: comma}", "file: {delimiter: comma, comment: 5}"), "file.comment 5: the one character"),
    (("unit: km/h}\n  wheel_right", "unit: " + "k" * 900 + "}\n  wheel_right"), "… (902 characters) is not a unit a log is written in"),
    (("unit: km/h}\n  wheel_right", "unit: 9**9**9*m/s}\n  wheel_right"), "unit '9**9**9*m/s' is not a unit a log is"),
    (("unit: km/h}\n  wheel_right", "unit: m**(9**9)}\n  wheel_right"), "powers of at most two digits"),
    (("platform: husky_a200\n", "platform: husky_a200\nbattery: {capacity_ah: -2}\n"), "capacity_ah = -2"),
    (("platform: husky_a200\n", "platform: husky_a200\nbattery: {capacity_ah: 0.001}\n"), "pass --capacity-ah"),
    (("signals:", "signal:"), "unknown key 'signal'; did you mean 'signals'?"),
    (("signals:", "keep: {column: i1, min: 1, trim_s: -1}\nsignals:"), "keep.trim_s -1: give the seconds"),
    (("signals:", "keep: {column: i1, trim_s: 2}\nsignals:"), "at least one of min and max"),
    (("signals:", "keep: {column: i1, min: 5, max: 1}\nsignals:"), "keep.min 5 is above keep.max 1; swap them"),
    (("signals:", "keep: {column: i1, max: 10}\nsignals:"), "keep (rows with i1 in [-inf, 10]) leaves no row"),
    (("voltage: {nominal: 24}", "voltage: {nominal: 24, one_hot: true}"), "only a folder or labels feature takes it"),
    (("voltage: {nominal: 24}", "voltage: {labels: u, classes: [a]}"), "only a feature takes labels"),
    (("signals:", "features:\n  ground: {labels: g}\nsignals:"), "labels (a column of names) and classes"),
    (("signals:", "features:\n  ground: {labels: g, classes: [a, a]}\nsignals:"), "classes: [NAME, ...] (distinct"),
    (("signals:", "features:\n  power: {folder: [W, X], one_hot: true}\nsignals:"),
     "the column power_w would clash with the table's own column; rename the feature or the folder"),
    (("signals:", "features:\n  soc: {nominal: 1}\nsignals:"), "the column soc would clash"),
    (("wheel_left:", "wheel_lft:"), "signals.wheel_lft is not a role; did you mean 'wheel_left'?"),
])
def test_bad_recipes_are_refused_in_one_line(tmp_path: Path, edit: tuple[str, str], needle: str) -> None:
    assert edit[0] in SKID
    (tmp_path / "bad.yaml").write_text(SKID.replace(*edit))
    with pytest.raises(PowerfitError) as info:
        ingest([_csv(tmp_path / "a.csv")], IngestSettings(recipe=str(tmp_path / "bad.yaml")))
    assert needle in str(info.value) and "\n" not in str(info.value)


LOOKUP = "features:\n  load_kg: {lookup: {file: ../runs.csv, key: name, value: load}, unit: g, scale: 0.001}\n"


def test_lookup_feature_takes_each_runs_value_from_a_side_table(tmp_path: Path) -> None:
    (tmp_path / "logs").mkdir()
    (tmp_path / "skid.yaml").write_text(SKID + LOOKUP)
    (tmp_path / "runs.csv").write_text("name, load\n1, 250\na, 1500.0\n")
    files = [_csv(tmp_path / "logs" / "a.csv"), _csv(tmp_path / "logs" / "1.csv")]
    f = ingest_logs(files, recipe=str(tmp_path / "skid.yaml")).frame
    by_run = f.groupby("run")["load_kg"]
    assert by_run.min().tolist() == pytest.approx([1.5, 0.25]) == by_run.max().tolist()   # g x 0.001, per file


def test_trim_leaves_out_the_ends_of_each_stretch_and_rows_without_a_time() -> None:
    from powerfit.ingest.tabular import _trim_stretches

    inside = np.array([1, 1, 1, 0, 1, 1, 1, 1, 1, 1], bool)
    t = np.array([0.0, 1, 2, 3, 4, 5, 6, np.inf, 8, 9])
    assert _trim_stretches(inside, t, 1.0).tolist() == [0, 1, 0, 0, 0, 1, 1, 0, 1, 0]
    t[4] = np.nan                                         # the second stretch now starts at 5 s
    assert _trim_stretches(inside, t, 1.0).tolist() == [0, 1, 0, 0, 0, 0, 1, 0, 1, 0]
    assert not _trim_stretches(np.zeros(4, bool), np.arange(4.0), 1.0).any()


def test_a_folder_feature_one_hot_adds_a_0_1_column_per_folder(tmp_path: Path) -> None:
    (tmp_path / "skid.yaml").write_text(SKID + "features:\n  ground: {folder: [GRASS, SANDY-LOAM], one_hot: true}\n")
    for d in ("grass", "sandy-loam"):
        (tmp_path / d).mkdir()
    files = [_csv(tmp_path / "sandy-loam" / "a.csv"), _csv(tmp_path / "grass" / "b.csv")]
    table = ingest_logs(files, recipe=str(tmp_path / "skid.yaml"))
    by_run = table.frame.groupby("run")[["ground", "ground_grass", "ground_sandy_loam"]]
    assert by_run.min().to_numpy().tolist() == [[1.0, 0.0, 1.0], [0.0, 1.0, 0.0]] == by_run.max().to_numpy().tolist()
    assert "a 0/1 column per folder" in table.meta["recipe"]["features"]["ground"]
    (tmp_path / "skid.yaml").write_text(SKID + "features:\n  ground: {folder: [A, B], one_hot: yes please}\n")
    with pytest.raises(ConfigError, match="one_hot 'yes please': true or false"):
        load_recipe(str(tmp_path / "skid.yaml"))
    (tmp_path / "skid.yaml").write_text(SKID + "features:\n  ground: {folder: [A, B], one_hot: true}\n  ground_a: {nominal: 1}\n")
    with pytest.raises(ConfigError, match=r"the column ground_a would clash with features\.ground; rename the feature"):
        load_recipe(str(tmp_path / "skid.yaml"))


def test_a_labels_feature_numbers_each_rows_name_and_adds_a_0_1_column_per_class(tmp_path: Path) -> None:
    """A column of terrain names, row by row (a run log's terrain under the robot): the class's
    index and its indicator; a name the recipe's classes do not list is refused, naming it."""
    (tmp_path / "skid.yaml").write_text(SKID + "features:\n  terrain: {labels: g, classes: [asphalt, snow], one_hot: true}\n")
    t = np.arange(200) * 50.0
    names = np.where(t < 5000, "asphalt", " snow")              # (names are stripped)
    (tmp_path / "a.csv").write_text("t,l,r,i1,i2,g\n" + "".join(f"{x:.1f},1.8,3.6,2000,2000,{g}\n"
                                                                 for x, g in zip(t, names, strict=True)))
    table = ingest_logs([tmp_path / "a.csv"], recipe=str(tmp_path / "skid.yaml"))
    f = table.frame
    early, late = f[C.T] < 4.5, f[C.T] > 5.5       # (a grid row across the change holds its share of each)
    np.testing.assert_allclose(f.loc[early, ["terrain_asphalt", "terrain_snow", "terrain"]], [[1.0, 0.0, 0.0]] * early.sum())
    np.testing.assert_allclose(f.loc[late, ["terrain_asphalt", "terrain_snow", "terrain"]], [[0.0, 1.0, 1.0]] * late.sum())
    assert "index of g's name in asphalt/snow and a 0/1 column per name" in table.meta["recipe"]["features"]["terrain"]
    (tmp_path / "a.csv").write_text((tmp_path / "a.csv").read_text().replace("snow", "mud"))
    with pytest.raises(ConfigError, match=r"a\.csv: column 'g' holds 'mud', which the recipe's classes \(asphalt, snow\) "
                                          "do not name"):
        ingest_logs([tmp_path / "a.csv"], recipe=str(tmp_path / "skid.yaml"))


@pytest.mark.parametrize(("side", "needle"), [
    (None, "which is not a readable CSV file"),
    ("name,weight\na,1\n", "no column 'load' for the recipe's lookup; its columns: name, weight"),
    ("name,load\nb,1\n", "no row with name = 'a'"),
    ("name,load\na,heavy\n", "is 'heavy', not a number"),
])
def test_lookup_errors_name_the_side_table(tmp_path: Path, side: str | None, needle: str) -> None:
    (tmp_path / "logs").mkdir()
    (tmp_path / "skid.yaml").write_text(SKID + LOOKUP)
    if side is not None:
        (tmp_path / "runs.csv").write_text(side)
    with pytest.raises(PowerfitError) as info:
        ingest_logs([_csv(tmp_path / "logs" / "a.csv")], recipe=str(tmp_path / "skid.yaml"))
    assert needle in str(info.value) and "\n" not in str(info.value)


def test_cli_refuses_without_writing_and_names_the_recipes(tmp_path: Path) -> None:
    _csv(tmp_path / "a.csv")
    r = subprocess.run([sys.executable, "-m", "powerfit", "ingest", "a.csv", "--recipe", "borealtc_huskyy", "-o", "t.parquet"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "did you mean 'borealtc_husky'?" in r.stderr and len(r.stderr.splitlines()) == 1
    assert not (tmp_path / "t.parquet").exists()


def test_bundled_recipes_load() -> None:
    assert set(bundled_recipes()) >= {"borealtc_husky", "regbot_dtu", "m100_rodrigues", "turtlebot3_acs712"}
    for name in bundled_recipes():
        assert load_recipe(name).signals


@needs_realpower
@pytest.mark.parametrize(("recipe", "pattern", "runs", "mean_w"), [
    ("borealtc_husky", "borealtc_husky/*/pro_*.csv", 72, (150, 260)),
    ("regbot_dtu", "regbot_dtu/*.txt", 6, (0.3, 0.8)),
    ("m100_rodrigues", "m100_rodrigues/flights/*.csv", 17, (480, 560)),          # in flight: motors running
])
def test_the_public_recordings_ingest_as_published(recipe: str, pattern: str, runs: int, mean_w: tuple) -> None:
    files = sorted(REALPOWER.glob(pattern))
    table = ingest_logs(files, recipe=recipe)
    f, m = table.frame, table.meta
    assert f["run"].nunique() == runs == len(m["runs"]) and m["split"]["method"].startswith("run")
    assert mean_w[0] < f[C.POWER].mean() < mean_w[1]
    assert np.isfinite(f[[C.V, C.OMEGA, C.POWER, C.SOC, C.ACC]].to_numpy()).all()
    assert f[C.SOC].between(0, 1).all() and f[C.TURNING].between(0, 1).all()
    # a drone has no wheels, so neither their speeds nor the share of them that turn
    assert (C.MOVING in f) == (C.WHEEL_L in f) == (recipe != "m100_rodrigues")
    val_runs = f.loc[f[C.SPLIT] == "val", "run"].unique()
    assert not set(val_runs) & set(f.loc[f[C.SPLIT] == "train", "run"].unique())      # whole runs held out
    if recipe == "borealtc_husky":                                        # one terrain per drive, one-hot too
        ind = f.filter(like="terrain_")
        assert ind.shape[1] == 6 and (ind.sum(axis=1) == 1).all()
        assert (ind.to_numpy().argmax(axis=1) == f["terrain"].to_numpy()).all()
    if recipe == "m100_rodrigues":                                        # payload joined from parameters.csv
        import pandas as pd

        params = pd.read_csv(REALPOWER / "m100_rodrigues" / "parameters.csv").set_index("flight")["payload"]
        for k, run in enumerate(m["runs"]):
            got = f.loc[f["run"] == k, "payload_g"]
            assert got.min() == pytest.approx(params[int(Path(run["source"]).stem)]) == got.max()
        # in flight: the spool-up and touchdown on the ground (50-500 W; 411 rows under 10 A
        # without the trim) are left out, a handful of dips in the air stay
        assert (f[C.CURRENT] < 10).sum() < 20


@needs_realpower
def test_the_huskys_power_follows_the_onset_of_motion_not_its_speed() -> None:
    """A skid-steer's current steps on as its wheels turn and as it yaws (dry friction, scrub):
    on the Husky's held-out drives, a least-squares line per terrain on ``moving`` and
    ``turning`` explains the power (R² 0.63) where one on the speeds and their squares does not
    (0.42)."""
    f = ingest_logs(sorted(REALPOWER.glob("borealtc_husky/*/pro_*.csv")), recipe="borealtc_husky").frame
    train, y = (f[C.SPLIT] == "train").to_numpy(), f[C.POWER].to_numpy()
    ground_mps = f[[C.WHEEL_L, C.WHEEL_R]].abs() * load_platform("husky_a200").geometry.wheel_radius_m
    assert (f.loc[(ground_mps == 0).all(axis=1), [C.MOVING, C.TURNING]] == 0).all().all()       # at rest
    assert f.loc[(ground_mps >= 0.039).any(axis=1), C.MOVING].min() > 0.49      # a wheel at its first speed step

    def held_out_r2(*cols: object) -> float:
        x = np.column_stack([np.ones(len(f)), *cols, f.filter(like="terrain_").to_numpy()])
        coef = np.linalg.lstsq(x[train], y[train], rcond=None)[0]
        return 1 - float(np.var(y[~train] - x[~train] @ coef) / np.var(y[~train]))

    speeds = held_out_r2(f[C.V].abs(), f[C.OMEGA].abs(), f[C.V] ** 2, f[C.OMEGA] ** 2)
    onset = held_out_r2(f[C.MOVING], f[C.TURNING])
    assert onset > 0.55 and onset > speeds + 0.15, (onset, speeds)


@needs_realpower
def test_the_husky_with_the_burgers_pack_is_an_error_naming_the_capacity() -> None:
    files = sorted(REALPOWER.glob("borealtc_husky/*/pro_*.csv"))
    with pytest.raises(IngestError, match=r"from a 1.8 Ah pack .* pass --capacity-ah"):
        ingest(files, IngestSettings(recipe="borealtc_husky", platform=__import__("powerfit").load_platform()))


def test_recipe_errors_are_config_errors() -> None:
    with pytest.raises(ConfigError, match="no such recipe"):
        load_recipe("/nonexistent/recipe.yaml")


@needs_realpower
@pytest.mark.parametrize("name", ["borealtc_husky/ASPHALT/pro_00.csv", "m100_rodrigues/flights/1.csv",
                                  "regbot_dtu/square_1.txt"])
def test_inspect_prints_a_recipe_guess_that_loads_and_fits_80_columns(tmp_path: Path, name: str) -> None:
    import os

    robot = ["--platform", "husky_a200"] if name.startswith("borealtc") else []
    r = subprocess.run([sys.executable, "-m", "powerfit", "inspect", str(REALPOWER / name), *robot], capture_output=True,
                       text=True, timeout=120, env={**os.environ, "COLUMNS": "80"})
    assert r.returncode == 0, r.stderr
    assert max(len(line) for line in r.stdout.splitlines()) <= 80
    guess = r.stdout[r.stdout.index("# A recipe guessed"):]
    import yaml

    raw = yaml.safe_load(guess)
    assert raw["file"]["delimiter"] in ("comma", "whitespace") and "signals" in raw
    if name.startswith("borealtc"):                  # names a robot would use are found
        assert raw["signals"]["current"] == {"sum": ["curL", "curR"], "unit": "A"}
        assert raw["signals"]["wheel_left"]["column"] == "velL"
        assert raw["platform"] == "husky_a200" and 23 < raw["signals"]["voltage"]["nominal"] < 25   # its pack's
        (tmp_path / "g.yaml").write_text(guess)
        table = ingest_logs(REALPOWER / name, recipe=str(tmp_path / "g.yaml"))
        bundled = ingest_logs(REALPOWER / name, recipe="borealtc_husky").frame[C.POWER].mean()
        assert table.frame[C.POWER].mean() == pytest.approx(bundled, rel=0.02)
