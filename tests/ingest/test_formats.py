"""Every log format ingests to the same table, with power true to the simulator."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from powerfit.core import columns as C
from powerfit.ingest import IngestSettings, ingest, read_table


@pytest.fixture(scope="module")
def tables(logs):
    return {fmt: ingest([path]) for fmt, path in logs.items()}


@pytest.mark.parametrize("fmt", ["bag", "mcap", "db3", "csv"])
def test_energy_matches_simulator_truth(tables, teleop_run, fmt: str) -> None:
    tb = tables[fmt]
    f = tb.frame
    tr = teleop_run.sim.trace
    t0 = tb.meta["segments"][0]["epoch_start_s"] - teleop_run.epoch_ns / 1e9
    span = (tr["t_s"] >= t0 + f[C.T].iloc[0] - 0.05) & (tr["t_s"] <= t0 + f[C.T].iloc[-1] + 0.05)
    truth = tr["power_w"][span].sum() * teleop_run.sim.dt_s
    measured = f[C.POWER].sum() / tb.meta["rate_hz"]
    assert measured == pytest.approx(truth, rel=0.01)
    assert set(C.THESIS_FEATURES) <= set(f.columns)
    assert f[C.T].is_monotonic_increasing


def test_formats_agree(tables) -> None:
    ref = tables["bag"].frame
    for fmt in ("mcap", "db3", "csv"):
        f = tables[fmt].frame
        assert len(f) == len(ref)
        for col in (C.V, C.OMEGA, C.WHEEL_L, C.WHEEL_R, C.POWER, C.VOLTAGE):
            assert np.allclose(f[col], ref[col], atol=2e-3 * max(1.0, ref[col].abs().max())), (fmt, col)


def test_conventions_detected(tables) -> None:
    bag, mcap = tables["bag"].meta, tables["mcap"].meta
    assert "flipped" in bag["current_sign"]
    assert "rad/s" in bag["joint_states_unit"] and "m/s at the wheel" in mcap["joint_states_unit"]
    assert "0-100" in mcap["soc"]                       # ROS 2 node percentage used
    assert "coulomb" in bag["soc"] and "voltage/11.1" in bag["soc_percentage_rejected"]


def test_wheels_match_odometry(tables) -> None:
    f = tables["bag"].frame
    v = (f[C.WHEEL_L] + f[C.WHEEL_R]) / 2 * 0.033
    assert np.abs(v - f[C.V]).max() < 0.01


def test_written_table_round_trips(tables, tmp_path) -> None:
    tb = tables["bag"]
    tb.write(tmp_path / "t.parquet", csv=True)
    back = read_table(tmp_path / "t.parquet")
    pd.testing.assert_frame_equal(back.frame, tb.frame)
    assert back.meta["scaler"][C.POWER]["max"] >= back.meta["scaler"][C.POWER]["min"]
    assert back.meta["sources"][0]["sha256"]
    train = tb.frame[tb.frame[C.SPLIT] == "train"]
    for col, mm in back.meta["scaler"].items():
        z = (train[col] - mm["min"]) / ((mm["max"] - mm["min"]) or 1.0)
        assert z.min() >= -1e-12 and z.max() <= 1 + 1e-12
    assert (tmp_path / "t.csv").exists()


def test_rate_option(logs) -> None:
    tb = ingest([logs["bag"]], IngestSettings(rate_hz=5.0))
    assert np.allclose(np.diff(tb.frame[C.T]), 0.2)


def test_mixed_formats_in_one_run(tmp_path) -> None:
    # battery from an MCAP bag, odometry from a ROS 1 bag, on one clock: one run, read and merged
    from tests.ingest.synth import write_bag

    write_bag(tmp_path / "battery", fmt="mcap", odom=False)
    write_bag(tmp_path / "odom.bag", battery=False)
    write_bag(tmp_path / "both.bag")
    ref = ingest([tmp_path / "both.bag"])
    mixed = ingest([tmp_path / "battery", tmp_path / "odom.bag"], IngestSettings(topics={}))
    assert len(set(mixed.frame["run"])) == 1
    assert mixed.frame[C.POWER].mean() == pytest.approx(ref.frame[C.POWER].mean(), rel=0.005)
    assert len(mixed.meta["sources"]) == 2


def test_one_recording_given_in_two_exports_is_refused(logs, tmp_path) -> None:
    # the battery CSV and the bag both carry /battery_state over the same time: not one run
    import shutil

    from powerfit.core.errors import IngestError

    csv_only = tmp_path / "battery_csv"
    csv_only.mkdir()
    shutil.copy(logs["csv"] / "battery_state.csv", csv_only / "battery_state.csv")
    with pytest.raises(IngestError, match="carries /battery_state over the same time as"):
        ingest([csv_only, logs["bag"]])


def _messy_bag(path, compression) -> None:
    """Many small chunks, two connections on one topic, out-of-order writes, a compressed codec."""
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC)
    Float, Str = ts.types["std_msgs/msg/Float64"], ts.types["std_msgs/msg/String"]
    w = Writer(path)
    if compression:
        w.set_compression(getattr(Writer.CompressionFormat, compression))
    w.chunk_threshold = 2000
    with w:
        a = w.add_connection("/x", "std_msgs/msg/Float64", typestore=ts)
        b = w.add_connection("/x", "std_msgs/msg/Float64", typestore=ts, callerid="/other")
        s = w.add_connection("/s", "std_msgs/msg/String", typestore=ts)
        for i in range(400):
            t = 10**9 + (i * 7919 % 400) * 10**7       # not written in time order
            w.write(a if i % 3 else b, t, ts.serialize_ros1(Float(data=float(i)), Float.__msgtype__))
            w.write(s, t + 1, ts.serialize_ros1(Str(data="x" * (i % 5)), Str.__msgtype__))


@pytest.mark.parametrize("compression", [None, "BZ2", "LZ4"])
def test_columnar_ros1_reader_equals_rosbags(tmp_path, compression) -> None:
    from rosbags.rosbag1 import Reader

    from powerfit.ingest._decode import Packed
    from powerfit.ingest._formats import open_log

    path = tmp_path / "messy.bag"
    _messy_bag(path, compression)
    ref: dict[str, list[tuple[int, bytes]]] = {}
    with Reader(path) as reader:
        assert len(reader.chunks) > 5
        for conn, t, raw in reader.messages():
            ref.setdefault(conn.topic, []).append((t, bytes(raw)))
    with open_log(path) as lf:
        assert lf.topics["/x"].count == 400 and lf.topics["/x"].msgtype == "std_msgs/msg/Float64"
        got = lf.read(["/x", "/s"])
        assert all(isinstance(t.raws, Packed) for t in got.values())      # the columnar reader read it
        for topic, pairs in ref.items():
            pairs.sort(key=lambda p: p[0])
            assert got[topic].log_ns.tolist() == [p[0] for p in pairs]
            assert list(got[topic].raws) == [p[1] for p in pairs]   # variable lengths included
        assert sorted(got["/x"].fields(["data"])["data"].tolist()) == list(map(float, range(400)))


def test_unindexed_ros1_bag_falls_back_to_rosbags_error(tmp_path) -> None:
    from powerfit.core.errors import FormatError
    from powerfit.ingest._formats import open_log

    path = tmp_path / "messy.bag"
    _messy_bag(path, None)
    raw = bytearray(path.read_bytes())
    cut = tmp_path / "cut.bag"
    cut.write_bytes(raw[: len(raw) // 2])                 # index_pos now points past the end
    with pytest.raises(FormatError, match="rosbag reindex"):
        open_log(cut)


def _bag_to_ros1_mcap(bag, out) -> None:
    """Re-record a ROS 1 bag as an MCAP file with the ros1 profile (the mcap library's writer)."""
    from mcap.writer import Writer
    from rosbags.rosbag1 import Reader

    with Reader(bag) as reader, open(out, "wb") as f:
        w = Writer(f)
        w.start(profile="ros1", library="powerfit-tests")
        chans = {}
        for c in reader.connections:
            name = c.msgtype.replace("/msg/", "/")
            sid = w.register_schema(name=name, encoding="ros1msg", data=c.msgdef.data.encode())
            chans[c.id] = w.register_channel(topic=c.topic, message_encoding="ros1", schema_id=sid)
        for c, t, raw in reader.messages():
            w.add_message(chans[c.id], log_time=t, data=raw, publish_time=t)
        w.finish()


def test_mcap_with_ros1_profile(logs, tables, tmp_path) -> None:
    from rosbags.highlevel import AnyReader

    path = tmp_path / "ros1.mcap"
    _bag_to_ros1_mcap(logs["bag"], path)
    with pytest.raises(Exception), AnyReader([path]) as r:  # noqa: B017 - rosbags refuses MCAP with the ros1 profile
        list(r.messages())
    tb = ingest([path])
    assert tb.meta["sources"][0]["format"] == "mcap (ros1 profile)"
    pd.testing.assert_series_equal(tb.frame[C.POWER], tables["bag"].frame[C.POWER])


def _messy_mcap(path, compression: str, index: str) -> None:
    """A ROS 2 MCAP of two topics in many small chunks: messages out of time order, of varying
    lengths, a topic absent from some chunks."""
    from mcap.writer import CompressionType, IndexType, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    Float, Str = ts.types["std_msgs/msg/Float64"], ts.types["std_msgs/msg/String"]
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=2048, compression=CompressionType[compression],
                   index_types=IndexType.ALL if index == "all" else IndexType.CHUNK)
        w.start(profile="ros2", library="powerfit-tests")
        chans = {}
        for topic, kind in (("/x", "std_msgs/msg/Float64"), ("/s", "std_msgs/msg/String")):
            sid = w.register_schema(name=kind, encoding="ros2msg", data=ts.generate_msgdef(kind)[0].encode())
            chans[topic] = w.register_channel(topic=topic, message_encoding="cdr", schema_id=sid)
        for i in range(600):
            t = 10**9 + (i * 7919 % 600) * 10**7
            w.add_message(chans["/x"], log_time=t, publish_time=t,
                          data=ts.serialize_cdr(Float(data=float(i)), Float.__msgtype__))
            if i % 50 < 20:
                w.add_message(chans["/s"], log_time=t + 1, publish_time=t + 1,
                              data=ts.serialize_cdr(Str(data="y" * (i % 7)), Str.__msgtype__))
        w.finish()


@pytest.mark.parametrize(("compression", "index"), [("ZSTD", "all"), ("LZ4", "all"), ("NONE", "all"), ("ZSTD", "chunks")])
def test_columnar_mcap_reader_equals_mcaps_own(tmp_path, compression: str, index: str) -> None:
    """Located through the file's indexes, every message and log time is the mcap reader's; a file
    without message indexes is read by the mcap reader instead, with the same result."""
    from mcap.reader import make_reader

    from powerfit.ingest._formats import open_log
    from powerfit.ingest._mcap import read_columnar

    path = tmp_path / "messy.mcap"
    _messy_mcap(path, compression, index)
    ref: dict[str, list[tuple[int, bytes]]] = {}
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert len(summary.chunk_indexes) > 5
        for _, ch, msg in reader.iter_messages(log_time_order=False):
            ref.setdefault(ch.topic, []).append((msg.log_time, bytes(msg.data)))
    columnar = read_columnar(path, summary, summary.channels)
    assert (columnar is None) == (index == "chunks")
    with open_log(path) as lf:
        got = lf.read(["/x", "/s"])
    for topic, pairs in ref.items():
        pairs.sort(key=lambda p: p[0])
        assert got[topic].log_ns.tolist() == [p[0] for p in pairs]
        assert list(got[topic].raws) == [p[1] for p in pairs]
    assert sorted(got["/x"].fields(["data"])["data"].tolist()) == list(map(float, range(600)))


def test_generic_csv_with_detected_time_units(tmp_path) -> None:
    from tests.ingest.synth import signals

    t = np.arange(0, 60, 1 / 30)
    s = signals(t)
    epoch = 1_700_000_000.0
    folder = tmp_path / "generic"
    folder.mkdir()
    pd.DataFrame({"timestamp": np.round((epoch + t) * 1e3).astype(np.int64),      # milliseconds
                  "voltage": s["volt"], "current": s["cur"]}).to_csv(folder / "battery.csv", index=False)
    pd.DataFrame({"time": np.round((epoch + t) * 1e6).astype(np.int64),           # microseconds
                  "twist.twist.linear.x": s["v"], "twist.twist.angular.z": s["w"],
                  "pose.pose.position.x": 0.0}).to_csv(folder / "odom.csv", index=False)
    tb = ingest([folder])
    assert "kept" in tb.meta["current_sign"]
    assert tb.frame[C.POWER].mean() == pytest.approx(np.mean(s["volt"] * s["cur"]), rel=0.01)
    assert tb.frame[C.T].iloc[-1] == pytest.approx(59.9, abs=0.1)
