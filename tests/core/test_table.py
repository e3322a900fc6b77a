"""Training tables fitted together: each run stays a run, each row keeps its split."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from powerfit.core import columns as C
from powerfit.core.errors import ConfigError
from powerfit.core.table import Table, combine_tables


def _table(runs: int, power: float, platform: str = "husky_a200", extra: bool = False) -> Table:
    n = 10 * runs
    frame = pd.DataFrame({C.T: np.tile(np.arange(10) * 0.1, runs), C.SEGMENT: np.repeat(np.arange(runs), 10),
                          "run": np.repeat(np.arange(runs), 10), C.V: np.linspace(0, 1, n), C.POWER: power,
                          C.SPLIT: np.where(np.repeat(np.arange(runs), 10) == 0, "val", "train")})
    if extra:
        frame["cmd_v_mps"] = 0.0
    meta = {"platform": platform, "sources": [{"path": f"{power:g}.bag"}],
            "runs": [{"run": r, "source": f"{power:g}/{r}"} for r in range(runs)],
            "scaler": {C.V: {"min": 0.0, "max": 0.5}}}
    return Table(frame, meta)  # type: ignore[arg-type]


def test_runs_are_renumbered_splits_kept_and_the_scaler_taken_afresh() -> None:
    t = combine_tables([_table(2, 100.0, extra=True), _table(3, 200.0)], ["a.parquet", "b.parquet"])
    f = t.frame
    assert sorted(f["run"].unique()) == [0, 1, 2, 3, 4] and sorted(f[C.SEGMENT].unique()) == [0, 1, 2, 3, 4]
    assert f.loc[f["run"] >= 2, C.POWER].eq(200.0).all()                # the second table's runs follow the first's
    assert f.loc[f[C.SPLIT] == "val", "run"].unique().tolist() == [0, 2]  # each table's held-out run stays held out
    assert [r["source"] for r in t.meta["runs"]] == ["100/0", "100/1", "200/0", "200/1", "200/2"]
    assert [r["table"] for r in t.meta["runs"]] == ["a.parquet"] * 2 + ["b.parquet"] * 3
    assert "cmd_v_mps" not in f                                          # only the columns every table has
    train_v = f.loc[f[C.SPLIT] == "train", C.V]
    assert t.meta["scaler"][C.V] == {"min": train_v.min(), "max": train_v.max()}
    assert t.meta["platform"] == "husky_a200"


def test_tables_of_different_robots_are_refused() -> None:
    with pytest.raises(ConfigError, match=r"different robots \(husky_a200, turtlebot3_burger\)"):
        combine_tables([_table(1, 1.0), _table(1, 2.0, "turtlebot3_burger")], ["h.parquet", "b.parquet"])


def test_a_plain_table_is_one_run_split_in_blocks_beside_an_ingested_ones_runs() -> None:
    plain = Table(pd.DataFrame({C.T: np.arange(200) * 0.1, C.V: np.linspace(0, 1, 200), C.POWER: 5.0}))
    t = combine_tables([_table(3, 100.0), plain], ["a.parquet", "b.csv"])
    f = t.frame
    assert sorted(f["run"].unique()) == [0, 1, 2, 3]                    # the ingested table's three, and one
    assert f.loc[f["run"] < 3, C.SPLIT].tolist() == _table(3, 100.0).frame[C.SPLIT].tolist()
    b = f.loc[f["run"] == 3, C.SPLIT]
    assert set(b) == {"train", "val"} and 0.2 < (b == "val").mean() < 0.4   # blocks, as `fit` splits a lone CSV
    assert any(w.startswith("b.csv: no split column") for w in t.meta["warnings"])
    assert t.meta["runs"][-1] == {"source": "b.csv", "run": 3, "table": "b.csv"}


@pytest.mark.parametrize("value", [10**400, float("nan"), True, "0"])
def test_a_tampered_scaler_in_the_metadata_is_refused_in_one_line(tmp_path, value: object) -> None:
    """JSON's integers have no limit: one no float holds is refused like NaN, not an OverflowError."""
    import json

    import pyarrow as pa
    import pyarrow.parquet as pq

    from powerfit.core.errors import FormatError
    from powerfit.core.table import META_KEY, read_table

    tbl = pa.Table.from_pandas(pd.DataFrame({C.V: [0.0, 0.1]}), preserve_index=False)
    meta = {"scaler": {C.V: {"min": 0.0, "max": value}}}
    pq.write_table(tbl.replace_schema_metadata({META_KEY: json.dumps(meta)}), tmp_path / "t.parquet")
    with pytest.raises(FormatError, match="'scaler' must map columns to finite") as err:
        read_table(tmp_path / "t.parquet")
    assert "\n" not in str(err.value)
