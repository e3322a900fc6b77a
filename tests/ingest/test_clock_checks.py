"""Ingest names a clock that cannot be a clock, and power no pack can deliver, with the way out."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from powerfit.core.errors import IngestError
from powerfit.ingest.pipeline import ingest_logs

RECIPE = """name: t
file: {delimiter: comma, header: true}
time: {column: time, unit: UNIT}
signals:
  v: {column: v, unit: m/s}
  omega: {column: omega, unit: rad/s}
  current: {column: current, unit: A}
  voltage: {column: voltage, unit: V}
"""


def _log(tmp_path: Path, times: np.ndarray, current: np.ndarray | None = None, unit: str = "s") -> tuple[Path, str]:
    log = tmp_path / "log.csv"
    cur = np.full(times.size, 1.2) if current is None else current
    log.write_text("time,v,omega,current,voltage\n" + "".join(f"{t:.6g},0.2,0.1,{i:.4g},12.1\n"
                                                             for t, i in zip(times, cur, strict=True)))
    recipe = tmp_path / "r.yaml"
    recipe.write_text(RECIPE.replace("UNIT", unit))
    return log, str(recipe)


def test_a_clock_rounded_to_whole_seconds_is_named(tmp_path: Path) -> None:
    log, recipe = _log(tmp_path, np.floor(np.arange(600) / 19.0))
    with pytest.raises(IngestError, match=r"log.csv: 568 of 600 rows repeat a time stamp \(18.8 rows a stamp, a stamp "
                                          r"every 1 s\).*whole seconds.*give a finer time column"):
        ingest_logs(log, recipe=recipe)


def test_a_finer_clock_with_shared_stamps_is_averaged_with_a_warning(tmp_path: Path) -> None:
    log, recipe = _log(tmp_path, np.round(np.arange(600) / 30.0, 1))       # 30 Hz rows, 0.1 s stamps
    table = ingest_logs(log, recipe=recipe)
    assert any("rows repeat a time stamp" in w and "averaged" in w for w in table.meta["warnings"])


def test_milliseconds_read_as_seconds_say_which_unit_fits(tmp_path: Path) -> None:
    log, recipe = _log(tmp_path, np.arange(600) * 50.0)
    with pytest.raises(IngestError, match=r"the rows are 50 s apart .* is it in ms\? \(time: \{unit: ms\} makes the "
                                          r"step 0.05 s\)"):
        ingest_logs(log, recipe=recipe)
    log, recipe = _log(tmp_path, np.arange(600) * 50.0, unit="ms")
    assert len(ingest_logs(log, recipe=recipe).frame) > 250


def test_power_beyond_what_the_pack_can_deliver_is_warned(tmp_path: Path) -> None:
    amps = np.where(np.arange(600) % 50 == 0, 120.0, 1.2)                  # 120 A on a Burger's 3S pack
    log, recipe = _log(tmp_path, np.arange(600) * 0.05, amps)
    table = ingest_logs(log, recipe=recipe, platform="turtlebot3_burger")
    said = [w for w in table.meta["warnings"] if "can deliver" in w]
    assert said and "turtlebot3_burger" in said[0] and "V^2/4R" in said[0]
    log, recipe = _log(tmp_path, np.arange(600) * 0.05)
    assert not any("can deliver" in w for w in ingest_logs(log, recipe=recipe).meta["warnings"])
