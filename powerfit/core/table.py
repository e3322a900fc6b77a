"""The training table: a DataFrame of canonical columns plus metadata, stored as Parquet.

Metadata (JSON under the ``powerfit`` key of the Parquet schema metadata) records sources
(path, sha256, format), topics per role, rate, time base, current sign convention, SoC
method, segments, the min–max scaler (fitted on training rows), constant columns, split
and warnings.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any, TypedDict

import numpy as np
import pandas as pd

from powerfit.core import columns as C
from powerfit.core.choices import Split
from powerfit.core.errors import ConfigError, FormatError
from powerfit.core.numbers import finite_number
from powerfit.core.outputs import atomic_path, check_output

__all__ = ["META_KEY", "TABLE_SCHEMA_VERSION", "Split", "Table", "TableMeta", "assign_split", "combine_tables", "minmax_scaler",
           "read_table"]

META_KEY = b"powerfit"
TABLE_SCHEMA_VERSION = 1
_NOT_SCALED = {C.T, C.SEGMENT, C.SPLIT, "run"}


class TableMeta(TypedDict, total=False):
    """The training table's metadata (in the Parquet schema, under ``META_KEY``)."""

    schema_version: int
    powerfit_version: str
    platform: str                                  # the robot description's name
    platform_sha256: str                           # and its digest (RobotDescription.digest)
    sources: list[dict[str, Any]]                  # path, sha256, format of each log
    topics: dict[str, str]                         # role -> topic
    rate_hz: float
    time_base: str
    clock_offsets_s: dict[str, float]
    segments: list[dict[str, Any]]                 # segment, run, start_s, end_s, rows, epoch_start_s
    scaler: dict[str, dict[str, float]]            # column -> {min, max} over the training rows
    constant_columns: list[str]
    split: dict[str, Any]
    settings: dict[str, Any]
    warnings: list[str]
    # how ingest read the signals, in words
    current_sign: str
    current_source: str
    soc: str
    soc_percentage_rejected: str
    joint_states_unit: str
    acceleration: str
    # tabular logs read through a recipe
    recipe: dict[str, Any]                         # name, source, features, keep
    runs: list[dict[str, Any]]                     # run, source, rows, duration_s: one per file
    voltage_nominal: bool                          # no voltage logged: the recipe's nominal stands in
    power_source: str


@dataclass(frozen=True)
class Table:
    frame: pd.DataFrame
    meta: TableMeta = field(default_factory=lambda: TableMeta())

    @property
    def train(self) -> pd.DataFrame:
        return self.frame[self.frame[C.SPLIT] == "train"]

    @property
    def val(self) -> pd.DataFrame:
        return self.frame[self.frame[C.SPLIT] == "val"]

    def write(self, path: Path | str, *, force: bool = False, csv: bool = False) -> list[Path]:
        """Write Parquet (and optionally CSV beside it) atomically; refuse to overwrite without force."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        path = Path(path)
        outs = [path] + ([path.with_suffix(".csv")] if csv else [])
        for p in outs:
            check_output(p, force=force)
        tbl = pa.Table.from_pandas(self.frame, preserve_index=False)
        md = dict(tbl.schema.metadata or {})
        md[META_KEY] = json.dumps(self.meta, default=_jsonable).encode()
        tbl = tbl.replace_schema_metadata(md)
        with atomic_path(path, force=force) as tmp:
            pq.write_table(tbl, tmp)
        if csv:
            with atomic_path(outs[1], force=force) as tmp:
                self.frame.to_csv(tmp, index=False)
        return outs


def _jsonable(o: Any) -> Any:
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (Path, Enum)):
        return str(o.value if isinstance(o, Enum) else o)
    raise TypeError(type(o).__name__)


def read_table(path: Path | str) -> Table:
    """Read a powerfit Parquet table (or any Parquet/CSV table; metadata is then empty)."""
    path = Path(path)
    if not path.exists():
        raise FormatError(f"{path}: no such table")
    if path.suffix.lower() == ".csv":
        try:
            return Table(pd.read_csv(path), {})
        except (pd.errors.ParserError, UnicodeDecodeError, pd.errors.EmptyDataError) as err:
            raise FormatError(f"{path}: not a readable CSV table ({err})") from err
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        tbl = pq.read_table(path)
    except (pa.ArrowInvalid, OSError) as err:
        raise FormatError(f"{path}: not a readable Parquet table ({err})") from err
    raw = (tbl.schema.metadata or {}).get(META_KEY)
    try:
        meta = json.loads(raw) if raw else {}
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as err:
        raise FormatError(f"{path}: its powerfit metadata is not valid JSON ({type(err).__name__}); "
                          "re-run `powerfit ingest`") from err
    return Table(tbl.to_pandas(), _checked_meta(meta, path))


def _checked_meta(meta: Any, path: Path) -> TableMeta:
    """The metadata fields that fit reads, checked: a tampered table is refused in one line."""
    def bad(what: str) -> FormatError:
        return FormatError(f"{path}: metadata {what}; re-run `powerfit ingest` to rebuild the table")

    if not isinstance(meta, dict):
        raise bad("is not an object")
    scaler = meta.get("scaler", {})
    if not isinstance(scaler, dict) or not all(
            isinstance(v, dict) and all(finite_number(v.get(k)) for k in ("min", "max"))
            for v in scaler.values()):
        raise bad("'scaler' must map columns to finite {min, max}")
    if not isinstance(meta.get("constant_columns", []), list):
        raise bad("'constant_columns' must be a list")
    if not isinstance(meta.get("segments", []), list) or not all(isinstance(s, dict) for s in meta.get("segments", [])):
        raise bad("'segments' must be a list of objects")
    return meta  # type: ignore[return-value]


def minmax_scaler(frame: pd.DataFrame, train_mask: np.ndarray) -> tuple[dict[str, dict[str, float]], list[str]]:
    """Min and max of every numeric column over the training rows; constant columns listed."""
    scaler: dict[str, dict[str, float]] = {}
    constant: list[str] = []
    for col in frame.columns:
        if col in _NOT_SCALED or not pd.api.types.is_numeric_dtype(frame[col]):
            continue
        vals = frame.loc[train_mask, col].to_numpy(float)
        if not np.isfinite(vals).any():     # a column the robot has no values of (a car's wheel speeds)
            continue
        lo, hi = float(np.nanmin(vals)), float(np.nanmax(vals))
        scaler[col] = {"min": lo, "max": hi}
        if not hi > lo:
            constant.append(col)
    return scaler, constant


def assign_split(segment: np.ndarray, t_s: np.ndarray, how: Split, val_frac: float, seed: int,
                 block_s: float | None = None) -> tuple[np.ndarray, str]:
    """'train'/'val' labels. ``run`` keeps whole segments together; ``block`` whole blocks of
    ``block_s`` (default: a twentieth of the span, 5-60 s); ``random`` single rows. With fewer
    than three segments, ``run`` falls back to ``block``."""
    rng = np.random.default_rng(seed)
    n = segment.size
    if block_s is None:
        block_s = float(np.clip((t_s.max() - t_s.min()) / 20 if n else 60.0, 5.0, 60.0))
    note = how.value
    if how is Split.random:
        val = rng.random(n) < val_frac
        return np.where(val, "val", "train"), note
    if how is Split.run:
        groups = segment
        if np.unique(segment).size < 3:
            how, note = Split.block, f"block (fewer than 3 segments: whole {block_s:.0f} s blocks instead of segments)"
    if how is Split.block:
        groups = segment * 100000 + np.floor((t_s - t_s.min()) / block_s).astype(int)
    ids, counts = np.unique(groups, return_counts=True)
    order = rng.permutation(ids.size)
    val_ids, acc, target = [], 0, val_frac * n
    for k in order:                      # take a group when it brings the count closer to the target
        if abs(acc + counts[k] - target) < abs(acc - target):
            val_ids.append(ids[k])
            acc += counts[k]
    if len(val_ids) == ids.size and ids.size > 1:      # keep at least one group for training
        val_ids.pop()
    val = np.isin(groups, val_ids)
    return np.where(val, "val", "train"), note


def combine_tables(tables: list[Table], names: list[str], needed: Sequence[str] = ()) -> Table:
    """Several training tables of one robot as one: each run stays a run (ids renumbered so that no
    two tables' runs merge), each row keeps its split, and the scaler is taken afresh over every
    training row. The columns are those all the tables have; one of ``needed`` (the fit's target
    and inputs) that some table lacks is refused, naming it, rather than silently fitted without.
    ``names`` say where each came from, for messages and the runs' sources."""
    for t, name in zip(tables, names, strict=True):
        if t.frame.empty:
            raise ConfigError(f"{name}: the table holds no rows; leave it out of the tables to fit")
    if len(tables) == 1:
        return tables[0]
    for c in needed:
        have = [n for t, n in zip(tables, names, strict=True) if c in t.frame]
        if have and len(have) < len(tables):
            lacking = next(n for t, n in zip(tables, names, strict=True) if c not in t.frame)
            raise ConfigError(f"{lacking}: has no column {c}, which {have[0]} has; ingest the logs alike, or name "
                              "the inputs every table has with --features")
    robots = {t.meta["platform"] for t in tables if t.meta.get("platform")}
    digests = {t.meta["platform_sha256"] for t in tables if t.meta.get("platform_sha256")}
    if len(robots) > 1:
        raise ConfigError(f"{', '.join(names)}: tables of different robots ({', '.join(sorted(robots))}); a model "
                          "is of one robot: fit each robot's tables on their own")
    tables = [_structured(t, name) for t, name in zip(tables, names, strict=True)]
    common = [c for c in tables[0].frame.columns if all(c in t.frame for t in tables[1:])]
    frames: list[pd.DataFrame] = []
    runs: list[dict[str, Any]] = []
    segments: list[dict[str, Any]] = []
    sources: list[dict[str, Any]] = []
    warnings: list[str] = []
    run0 = seg0 = 0
    for t, name in zip(tables, names, strict=True):
        f = t.frame[common].copy()
        run, seg = f["run"].to_numpy(), f[C.SEGMENT].to_numpy()
        by_run = {int(r["run"]): r for r in t.meta.get("runs", []) if isinstance(r, dict) and "run" in r}
        for r in np.unique(run):
            entry = dict(by_run.get(int(r), {"source": name}))
            runs.append({**entry, "run": int(r) + run0, "table": name})
        segments += [{**s, "segment": int(s.get("segment", 0)) + seg0, "run": int(s.get("run", 0)) + run0}
                     for s in t.meta.get("segments", [])]
        f["run"], f[C.SEGMENT] = run + run0, seg + seg0
        run0, seg0 = int(f["run"].max()) + 1, int(f[C.SEGMENT].max()) + 1
        frames.append(f)
        sources += t.meta.get("sources", [{"path": name}])
        warnings += [f"{name}: {w}" for w in t.meta.get("warnings", [])]
    frame = pd.concat(frames, ignore_index=True)
    train = (frame[C.SPLIT] == "train").to_numpy()
    scaler, constant = minmax_scaler(frame, train if train.any() else np.ones(len(frame), bool))
    meta: TableMeta = {"schema_version": TABLE_SCHEMA_VERSION, "sources": sources, "runs": runs,
                       "segments": segments, "scaler": scaler, "constant_columns": constant, "warnings": warnings,
                       "voltage_nominal": any(bool(t.meta.get("voltage_nominal")) for t in tables)}
    if robots:
        meta["platform"] = robots.pop()
    if len(digests) == 1:                   # (descriptions of one name that differ: no one digest)
        meta["platform_sha256"] = digests.pop()
    recipes = [t.meta.get("recipe") for t in tables]
    if recipes[0] and all(r == recipes[0] for r in recipes):    # one recipe's tables: its features stand
        meta["recipe"] = recipes[0]
    return Table(frame, meta)


def _structured(t: Table, name: str) -> Table:
    """The table with its runs, segments and split in columns, as an ingested table has them: a
    plain CSV is one run of one segment, split in blocks over time (as `fit` splits it alone)."""
    f = t.frame
    if "run" in f and C.SEGMENT in f and C.SPLIT in f:
        return t
    f = f.copy()
    if "run" not in f:
        f["run"] = f[C.SEGMENT] if C.SEGMENT in f else 0
    if C.SEGMENT not in f:
        f[C.SEGMENT] = f["run"]
    meta = dict(t.meta)
    if C.SPLIT not in f:
        when = f[C.T].to_numpy(float) if C.T in f else np.arange(len(f), dtype=float)
        f[C.SPLIT], how = assign_split(f[C.SEGMENT].to_numpy(), when, Split.block, 0.3, 0)
        meta["warnings"] = [*t.meta.get("warnings", []), f"no split column: {how}"]
    return Table(f, meta)  # type: ignore[arg-type]
