"""Every log format ingests to the same table, with power true to the simulator."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from powerfit import columns as C
from powerfit.ingest import IngestSettings, ingest, read_table


@pytest.fixture(scope="module")
def tables(logs):
    return {fmt: ingest([path]) for fmt, path in logs.items()}


@pytest.mark.parametrize("fmt", ["bag", "mcap", "db3", "csv"])
def test_energy_matches_simulator_truth(tables, teleop_run, fmt: str) -> None:
    tb = tables[fmt]
    f = tb.frame
    tr = teleop_run.sim.trace
    t0 = tb.meta["segments"][0]["epoch_start_s"] - 1_718_000_000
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


def test_mixed_formats_in_one_run(logs, tmp_path) -> None:
    # battery from the CSV export, everything else from the ROS 2 bag: one run, read and merged
    import shutil

    csv_only = tmp_path / "battery_csv"
    csv_only.mkdir()
    shutil.copy(logs["csv"] / "battery_state.csv", csv_only / "battery_state.csv")
    ref = ingest([logs["mcap"]])
    mixed = ingest([csv_only, logs["bag"]], IngestSettings(topics={}))
    assert len(set(mixed.frame["run"])) == 1
    assert mixed.frame[C.POWER].mean() == pytest.approx(ref.frame[C.POWER].mean(), rel=0.005)
    assert len(mixed.meta["sources"]) == 2
