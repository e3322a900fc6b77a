"""Bad input: exit code 1, one clear line naming the file and the way out, nothing written."""

from __future__ import annotations

import sqlite3
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from powerfit.core import columns as C
from powerfit.ingest import IngestSettings, ingest, read_table
from tests.clirun import here as cli
from tests.clirun import process
from tests.ingest.synth import signals, write_bag


def refused(r: subprocess.CompletedProcess[str], *needles: str) -> None:
    assert r.returncode == 1, (r.stdout, r.stderr)
    line = r.stderr.strip()
    assert len(line.splitlines()) == 1 and "Traceback" not in line, line
    for n in needles:
        assert n in line, line


def test_truncated_ros1_bag(logs, tmp_path: Path) -> None:
    data = logs["bag"].read_bytes()
    (tmp_path / "cut.bag").write_bytes(data[: len(data) // 3])
    refused(cli("ingest", "cut.bag", "-o", "t.parquet", cwd=tmp_path), "cut.bag", "rosbag reindex")
    assert not (tmp_path / "t.parquet").exists()


def test_truncated_mcap_and_recover(logs, tmp_path: Path) -> None:
    inner = next(logs["mcap"].glob("*.mcap"))
    data = inner.read_bytes()
    (tmp_path / "cut.mcap").write_bytes(data[: int(len(data) * 0.6)])
    refused(cli("ingest", "cut.mcap", "-o", "t.parquet", cwd=tmp_path), "cut.mcap", "--recover")
    assert not (tmp_path / "t.parquet").exists()
    r = cli("ingest", "cut.mcap", "-o", "t.parquet", "--recover", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "recovered" in r.stdout and "messages from the readable prefix" in r.stdout
    assert len(read_table(tmp_path / "t.parquet").frame) > 100


def test_empty_and_unknown_files(tmp_path: Path) -> None:
    (tmp_path / "empty.bag").write_bytes(b"")
    refused(cli("ingest", "empty.bag", "-o", "t.parquet", cwd=tmp_path), "empty.bag", "empty")
    (tmp_path / "x.dat").write_bytes(b"\x00\x01garbage")
    refused(cli("ingest", "x.dat", "-o", "t.parquet", cwd=tmp_path), "x.dat", "unknown format")
    refused(cli("ingest", "missing.bag", "-o", "t.parquet", cwd=tmp_path), "missing.bag", "no such file")
    assert not (tmp_path / "t.parquet").exists()


def test_missing_role_lists_topics(tmp_path: Path) -> None:
    write_bag(tmp_path / "b.bag", odom=False)
    refused(cli("ingest", "b.bag", "-o", "t.parquet", cwd=tmp_path), "odom", "/battery_state (sensor_msgs/msg/BatteryState)",
            "--topic odom=")


def test_no_current_source_then_raw_current(tmp_path: Path) -> None:
    truth = write_bag(tmp_path / "b.bag", current="nan", raw_current_topic=True)
    refused(cli("ingest", "b.bag", "-o", "t.parquet", cwd=tmp_path), "no topic carries battery current",
            "stock TurtleBot3 firmware", "--current-topic", "/current_adc")
    assert not (tmp_path / "t.parquet").exists()
    r = cli("ingest", "b.bag", "-o", "t.parquet", "--current-topic", "/current_adc", "--current-raw", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    f = read_table(tmp_path / "t.parquet").frame
    p_true = np.mean(truth["volt"] * truth["cur"])
    assert f[C.POWER].mean() == pytest.approx(p_true, rel=0.02)        # ADC quantisation: 0.049 A steps


def test_bag_without_definitions(tmp_path: Path) -> None:
    write_bag(tmp_path / "b", fmt="db3")
    db = next((tmp_path / "b").glob("*.db3"))
    con = sqlite3.connect(db)
    con.execute("DROP TABLE IF EXISTS message_definitions")
    con.execute("UPDATE topics SET type = 'acme_msgs/msg/Battery' WHERE name = '/battery_state'")
    con.commit()
    con.close()
    bare = tmp_path / "bare.db3"
    db.rename(bare)
    r = cli("ingest", "bare.db3", "-o", "t.parquet", "--topic", "battery=/battery_state", cwd=tmp_path)
    refused(r, "acme_msgs/msg/Battery", "--typestore")
    assert not (tmp_path / "t.parquet").exists()


def test_bare_db3_uses_typestore(tmp_path: Path) -> None:
    write_bag(tmp_path / "b", fmt="db3")
    db = next((tmp_path / "b").glob("*.db3"))
    con = sqlite3.connect(db)
    con.execute("DROP TABLE IF EXISTS message_definitions")
    con.commit()
    con.close()
    bare = tmp_path / "bare.db3"
    db.rename(bare)
    assert len(ingest([bare], IngestSettings(typestore="humble")).frame) > 500
    refused(cli("ingest", "bare.db3", "-o", "t.parquet", "--typestore", "kinetic", cwd=tmp_path), "--typestore", "humble")


def test_legacy_pr2_bag(realdata: Path, tmp_path: Path) -> None:
    bag = realdata / "robot_state_publisher_joint_states_indexed.bag"
    r = cli("inspect", str(bag), cwd=tmp_path)
    assert r.returncode == 0 and "1598" in r.stdout
    refused(cli("ingest", str(bag), "-o", "t.parquet", cwd=tmp_path), "no topic for battery", "joint_states (sensor_msgs/msg/JointState)")


def test_nan_values_are_dropped_and_counted(tmp_path: Path) -> None:
    write_bag(tmp_path / "b.bag", nan_rows=7)
    r = cli("ingest", "b.bag", "-o", "t.parquet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "dropped 7 of" in r.stdout
    assert np.isfinite(read_table(tmp_path / "t.parquet").frame[C.POWER]).all()


def test_unsorted_and_duplicate_stamps(tmp_path: Path) -> None:
    write_bag(tmp_path / "b.bag", shuffle=20, duplicates=10)
    tb = ingest([tmp_path / "b.bag"], IngestSettings(time="header"))
    joined = " ".join(tb.meta["warnings"])
    assert "backwards" in joined and "duplicate" in joined
    assert tb.frame[C.T].is_monotonic_increasing


def test_clock_mismatch_between_files(tmp_path: Path) -> None:
    write_bag(tmp_path / "battery.bag", odom=False)
    write_bag(tmp_path / "odom.bag", battery=False, t0_ns=47 * 10**9)       # sim time, not epoch
    refused(cli("ingest", "battery.bag", "odom.bag", "-o", "t.parquet", cwd=tmp_path), "clock mismatch", "odom.bag")


def test_clock_mismatch_between_header_stamps(tmp_path: Path) -> None:
    write_bag(tmp_path / "b.bag", odom_header_offset_s=1.7e9)
    r = cli("ingest", "b.bag", "-o", "t.parquet", cwd=tmp_path)             # log time: fine, reported
    assert r.returncode == 0 and "another clock" in r.stdout
    refused(cli("ingest", "b.bag", "-o", "u.parquet", "--time-base", "header", "--force", cwd=tmp_path),
            "clock mismatch", "--time-base log")
    assert not (tmp_path / "u.parquet").exists()


def test_csv_short_rows(realdata: Path, tmp_path: Path) -> None:
    refused(cli("ingest", str(realdata / "bagpy_gps_odom.csv"), "-o", "t.parquet", cwd=tmp_path),
            "bagpy_gps_odom.csv", "fewer values than the header's 17 columns")


def test_output_exists_is_untouched(logs, tmp_path: Path) -> None:
    out = tmp_path / "t.parquet"
    out.write_bytes(b"precious")
    refused(cli("ingest", str(logs["bag"]), "-o", str(out), cwd=tmp_path), "t.parquet", "--force")
    assert out.read_bytes() == b"precious"
    r = cli("ingest", str(logs["bag"]), "-o", str(out), "--force", cwd=tmp_path)
    assert r.returncode == 0 and out.read_bytes()[:4] == b"PAR1"


def test_gap_splits_segments(tmp_path: Path) -> None:
    write_bag(tmp_path / "b.bag", duration_s=120, gap=(40.0, 45.0))
    tb = ingest([tmp_path / "b.bag"])
    assert len(tb.meta["segments"]) == 2
    t = tb.frame[C.T].to_numpy()
    assert not ((t > 40.1) & (t < 44.9)).any()


def test_energy_on_smooth_signals(tmp_path: Path) -> None:
    truth = write_bag(tmp_path / "b.bag", duration_s=120)
    tb = ingest([tmp_path / "b.bag"])
    f = tb.frame
    g = f[C.T].to_numpy() + (tb.meta["segments"][0]["epoch_start_s"] - 1_700_000_000)
    s = signals(g)
    assert f[C.POWER].to_numpy() == pytest.approx(s["volt"] * s["cur"], rel=0.003)
    e_table = f[C.POWER].sum() / tb.meta["rate_hz"]
    lo, hi = g[0] - 0.05, g[-1] + 0.05
    tt = np.linspace(lo, hi, 200_001)
    ss = signals(tt)
    assert e_table == pytest.approx(np.trapezoid(ss["volt"] * ss["cur"], tt), rel=0.005)
    assert truth["t"].size > 3000


def test_recordings_with_the_same_topics_over_the_same_time_stay_apart(tmp_path: Path) -> None:
    write_bag(tmp_path / "a.bag")
    write_bag(tmp_path / "b.bag", duration_s=90.0)             # the same epoch, the same topics
    tb = ingest([tmp_path / "a.bag", tmp_path / "b.bag"])
    assert sorted(set(tb.frame["run"])) == [0, 1]
    assert any("kept as separate runs" in w for w in tb.meta["warnings"])
    per_run = tb.frame.groupby("run")[C.T].agg(["min", "max"])
    assert (per_run["max"] - per_run["min"]).round().tolist() in ([60.0, 90.0], [90.0, 60.0])


def test_per_topic_files_of_one_drive_stay_one_run(tmp_path: Path) -> None:
    write_bag(tmp_path / "battery.bag", odom=False)
    write_bag(tmp_path / "odom.bag", battery=False)
    tb = ingest([tmp_path / "battery.bag", tmp_path / "odom.bag"])
    assert set(tb.frame["run"]) == {0}


def test_the_same_log_twice_is_refused(logs, tmp_path: Path) -> None:
    refused(cli("ingest", str(logs["bag"]), str(logs["bag"]), "-o", "t.parquet", cwd=tmp_path), "given twice")
    assert not (tmp_path / "t.parquet").exists()


def test_a_clock_that_jumps_back_splits_the_run(tmp_path: Path) -> None:
    """A CSV export of two sessions, the second restarting its clock: two runs, nothing interleaved."""
    t = np.arange(0, 30, 1 / 30)
    s = signals(t)
    folder = tmp_path / "two_sessions"
    folder.mkdir()
    stamps = np.r_[t, t[t < 20] + 10.0]                  # second session stamped 10..30 s: overlaps the first
    high = np.r_[np.zeros(t.size), np.ones(int((t < 20).sum()))]
    pd.DataFrame({"time": stamps, "voltage": np.r_[s["volt"], s["volt"][t < 20]],
                  "current": np.r_[s["cur"], s["cur"][t < 20]] * (1 + high)}).to_csv(folder / "battery.csv", index=False)
    pd.DataFrame({"time": stamps, "twist.twist.linear.x": np.r_[s["v"], s["v"][t < 20]],
                  "twist.twist.angular.z": np.r_[s["w"], s["w"][t < 20]],
                  "pose.pose.position.x": 0.0}).to_csv(folder / "odom.csv", index=False)
    tb = ingest([folder])
    assert sorted(set(tb.frame["run"])) == [0, 1]
    assert any("clock jumps back" in w and "2 recordings" in w for w in tb.meta["warnings"])
    first, second = (tb.frame[tb.frame["run"] == r] for r in (0, 1))
    assert first[C.T].iloc[-1] == pytest.approx(29.9, abs=0.1) and second[C.T].iloc[-1] == pytest.approx(19.9, abs=0.1)
    # the second session's current was doubled: its power is twice the first's over the same stretch
    p1, p2 = first[C.POWER].to_numpy()[:150], second[C.POWER].to_numpy()[:150]
    assert np.allclose(p2, 2 * p1, rtol=0.02)


def test_a_clock_that_jumps_back_within_one_stream_is_refused(tmp_path: Path) -> None:
    from powerfit.core.errors import IngestError
    from powerfit.ingest.resample import clean

    t = np.r_[np.arange(0, 20, 0.1), np.arange(10, 30, 0.1)]     # a second recording restarted at 10 s
    with pytest.raises(IngestError, match=r"jumps back 9.9 s \(from 19.900 to 10.000 s\)"):
        clean(t, np.ones_like(t), "odom.csv", [])


def test_inspect_tells_what_rosbag_info_tells_within_the_terminal(logs, tmp_path: Path) -> None:
    import os

    r = process("inspect", str(logs["bag"]), cwd=tmp_path, env={**os.environ, "COLUMNS": "80"})
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert max(len(line) for line in lines) <= 80
    fields = {line.split(":", 1)[0] for line in lines if not line.startswith(" ")}
    assert {"path", "format", "size", "duration", "start", "end", "messages", "topics"} <= fields
    total = int(next(line for line in lines if line.startswith("messages:")).split()[1])
    counts = [int(line.split()[1]) for line in lines if line.startswith("  /")]
    assert total == sum(counts) and len(counts) >= 7


def test_a_log_beyond_the_robots_limits_is_named(tmp_path: Path) -> None:
    """A Husky's session ingested as a TurtleBot3: its speeds are 3.6x the Burger's limit, and the
    table says so, naming the value, the limit and the way out; as the Husky, nothing is said."""
    import pandas as pd

    from powerfit.core import columns as C
    from powerfit.core.robot import load_platform
    from powerfit.ingest.checks import robot_warnings

    husky, burger = load_platform("husky_a200"), load_platform("turtlebot3_burger")
    frame = pd.DataFrame({C.V: np.linspace(0, 0.75, 200), C.OMEGA: np.linspace(-1, 1, 200),
                          C.POWER: np.full(200, 150.0)})
    said = robot_warnings(frame, burger, "h.bag")
    assert len(said) == 1 and "speed reaches 0.746 m/s, 3.5x the turtlebot3_burger's limit 0.2108 m/s" in said[0]
    assert "--platform" in said[0] and robot_warnings(frame, husky, "h.bag") == []
    frame[C.POWER] = -5.0
    assert any("current's sign reversed" in w for w in robot_warnings(frame, husky, "h.bag"))


def test_a_plain_table_without_a_recipe_is_sent_to_inspect_which_writes_the_guess(tmp_path: Path) -> None:
    from tests.clirun import here

    (tmp_path / "x.csv").write_text("t,v,w,i,u\n" + "".join(f"{k * 0.1:.1f},0.1,0,1,12\n" for k in range(50)))
    r = here("ingest", "x.csv", "-o", "x.parquet", cwd=tmp_path)
    assert r.returncode == 1 and "a table of columns, not ROS messages; run `powerfit inspect x.csv --recipe-out" in r.stderr
    assert not (tmp_path / "x.parquet").exists()
    r = here("inspect", "x.csv", "--recipe-out", "r.yaml", cwd=tmp_path)
    assert r.returncode == 0 and r.stdout == "" and "wrote r.yaml" in r.stderr
    assert "time: {column: t, unit: s}" in (tmp_path / "r.yaml").read_text()
    r = here("inspect", "x.csv", "--recipe-out", "r.yaml", cwd=tmp_path)
    assert r.returncode == 1 and "r.yaml: output exists; pass --force" in r.stderr
    r = here("inspect", "x.csv", "x.csv", "--recipe-out", "s.yaml", cwd=tmp_path)
    assert r.returncode == 1 and "give one table" in r.stderr and not (tmp_path / "s.yaml").exists()
