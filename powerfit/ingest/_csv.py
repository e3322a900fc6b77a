"""Per-topic CSV exports with epoch time.

Three dialects, told apart by their time column:

* ``rostopic echo -p``: ``%time`` (record time, ns), fields prefixed ``field.``, array items
  numbered (``field.velocity0``), header stamps in ns (``field.header.stamp``);
* bagpy: ``Time`` (float seconds), dotted field names without prefix, header stamps split
  into ``header.stamp.secs``/``nsecs``, arrays as one quoted ``(a, b)`` cell;
* generic: any column named like a time (``time``, ``timestamp``, ``stamp``, ``t``, ``epoch``…)
  whose unit — s, ms, µs or ns — is told from the magnitude of epoch values.

One file is one topic, named after the file (``odom.csv`` → ``/odom``); the message type is
inferred from the fields present.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from powerfit.core.errors import FormatError
from powerfit.ingest.interfaces import LogFile, Topic, TopicInfo

__all__ = ["CsvTopic", "epoch_unit_scale", "open_csv", "read_csv_topic"]

_TIME_NAMES = ("%time", "time", "Time", "timestamp", "Timestamp", "stamp", "t", "epoch", "time_s",
               "t_s", "time_ns", "time_ms", "time_us", "rosbagTimestamp")


def epoch_unit_scale(values: np.ndarray) -> tuple[float, str]:
    """Seconds per unit of an epoch-like time column, told from its magnitude."""
    finite = values[np.isfinite(values)]
    med = float(np.median(np.abs(finite))) if finite.size else 0.0
    if med > 1e17:
        return 1e-9, "ns"
    if med > 1e14:
        return 1e-6, "us"
    if med > 1e11:
        return 1e-3, "ms"
    return 1.0, "s"


def _infer_type(cols: Sequence[str]) -> str:
    c = {x.removeprefix("field.") for x in cols}
    if "voltage" in c:
        return "sensor_msgs/msg/BatteryState"
    if "pose.pose.position.x" in c and "twist.twist.linear.x" in c:
        return "nav_msgs/msg/Odometry"
    if "linear_acceleration.x" in c:
        return "sensor_msgs/msg/Imu"
    if "velocity0" in c or "velocity" in c:
        return "sensor_msgs/msg/JointState"
    if "ranges0" in c or "ranges" in c:
        return "sensor_msgs/msg/LaserScan"
    if "linear.x" in c and "angular.z" in c:
        return "geometry_msgs/msg/Twist"
    if "twist.linear.x" in c:
        return "geometry_msgs/msg/TwistStamped"
    if c & {"data"}:
        return "std_msgs/msg/Float64"
    if "current" in c:
        return "std_msgs/msg/Float64"
    return "csv/unknown"


@dataclass
class CsvTopic:
    """One CSV file read as a topic."""

    name: str
    msgtype: str
    path: Path
    frame: pd.DataFrame
    log_ns: np.ndarray
    dialect: str
    time_unit: str

    def _column(self, path: str) -> np.ndarray | None:
        f = self.frame
        for name in (f"field.{path}", path):
            if name in f.columns:
                return pd.to_numeric(f[name], errors="coerce").to_numpy(float)
        items = [c for c in (f"field.{path}{k}" for k in range(4096)) if c in f.columns] or \
                [c for c in (f"{path}{k}" for k in range(4096)) if c in f.columns]
        if items:
            return np.column_stack([pd.to_numeric(f[c], errors="coerce").to_numpy(float) for c in items])
        return None

    def fields(self, paths: Sequence[str]) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {}
        for p in paths:
            if p == "header.stamp":
                stamp = self.header_ns()
                if stamp is None:
                    raise KeyError(p)
                out[p] = stamp
                continue
            col = self._column(p)
            if col is None and p in self.frame.columns and self.frame[p].dtype == object:
                col = _tuple_cells(self.frame[p])
            if col is None:
                raise KeyError(p)
            out[p] = col
        return out

    def header_ns(self) -> np.ndarray | None:
        f = self.frame
        if "field.header.stamp" in f.columns:
            col = f["field.header.stamp"]
            if pd.api.types.is_integer_dtype(col):
                return col.to_numpy(np.int64)
            return np.round(pd.to_numeric(col, errors="coerce").to_numpy(np.float64)).astype(np.int64)
        for sec, nsec in (("header.stamp.secs", "header.stamp.nsecs"), ("header.stamp.sec", "header.stamp.nanosec")):
            if sec in f.columns and nsec in f.columns:
                return (f[sec].to_numpy(np.int64) * 10**9 + f[nsec].to_numpy(np.int64))
        return None

    def joint_names(self) -> list[str]:
        f = self.frame
        return [str(f[c].iloc[0]) for c in (f"field.name{k}" for k in range(64)) if c in f and len(f)]

    def first_message(self) -> None:
        return None


def _tuple_cells(col: pd.Series) -> np.ndarray | None:
    try:
        rows = [np.array([float(x) for x in str(v).strip("()[] ").split(",") if x.strip()]) for v in col]
    except ValueError:
        return None
    width = max((r.size for r in rows), default=0)
    out = np.full((len(rows), width), np.nan)
    for i, r in enumerate(rows):
        out[i, : r.size] = r
    return out


def read_csv_topic(path: Path, *, strict: bool = True, warnings: list[str] | None = None) -> CsvTopic:
    """Read one CSV as a topic. ``strict=False`` (for ``inspect``) skips short rows with a warning."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    short: list[tuple[int, int, int]] = []

    def on_bad(row: pacsv.InvalidRow) -> str:
        short.append((row.number or -1, row.expected_columns, row.actual_columns))
        return "skip"

    try:
        # one thread: with Arrow's pool, the Python row handler runs on its workers, and a process
        # that read a file with bad rows aborted at exit now and then ("terminate called without an
        # active exception": 8 of 60 `inspect` runs of a REGBOT log under load, 0 of 120 so).
        # A topic export parses in tenths of a second either way (200 k rows: 0.11 s, 0.07 s threaded).
        tbl = pacsv.read_csv(path, read_options=pacsv.ReadOptions(use_threads=False),
                             parse_options=pacsv.ParseOptions(invalid_row_handler=on_bad),
                             convert_options=pacsv.ConvertOptions(strings_can_be_null=True))
    except pa.ArrowInvalid as err:
        msg = str(err).splitlines()[0]
        if "Empty CSV file" in msg:
            raise FormatError(f"{path}: file is empty") from err
        raise FormatError(f"{path}: not a readable CSV ({msg})") from err
    frame = None
    if short and not strict:
        (warnings if warnings is not None else []).append(
            f"{path}: {len(short)} rows carry fewer values than the header's {short[0][1]} columns; "
            "shown padded with NaN, and `ingest` refuses the file")
        try:
            frame = pd.read_csv(path)
        except (pd.errors.ParserError, pd.errors.EmptyDataError, ValueError) as err:
            raise FormatError(f"{path}: not a readable CSV ({str(err).splitlines()[0][:120]})") from err
    elif short:
        line, want, got = short[0]
        where = f"line {line}" if line >= 0 else "first such row"
        raise FormatError(f"{path}: {len(short)} rows carry fewer values than the header's {want} columns "
                          f"({where}: {got} values), so values cannot be matched to columns; "
                          "re-export the topic (e.g. `rostopic echo -b BAG -p TOPIC`) or repair the header")
    if frame is None:
        try:
            frame = tbl.to_pandas()
        except UnicodeDecodeError as err:
            raise FormatError(f"{path}: the header is not UTF-8 text (byte {err.object[err.start]:#04x} at "
                              f"{err.start}); re-export the CSV as UTF-8") from err
    if frame.empty:
        raise FormatError(f"{path}: CSV has a header but no rows")
    tcol = next((c for c in _TIME_NAMES if c in frame.columns), None)
    if tcol is None:
        raise FormatError(f"{path}: no time column (looked for {', '.join(_TIME_NAMES[:8])} …); "
                          "add an epoch time column")
    t = pd.to_numeric(frame[tcol], errors="coerce").to_numpy(np.float64)
    if not np.isfinite(t).any():
        raise FormatError(f"{path}: the time column {tcol!r} holds no numbers; give epoch seconds or nanoseconds")
    if tcol == "%time":
        dialect, scale, unit = "rostopic", 1e-9, "ns"
    elif tcol == "Time":
        dialect, scale, unit = "bagpy", 1.0, "s"
    else:
        dialect = "generic"
        scale, unit = epoch_unit_scale(t)
    good = np.isfinite(t)
    frame, t = frame.loc[good].reset_index(drop=True), t[good]
    if np.any(np.abs(t * (scale * 1e9)) > 9.2e18):
        raise FormatError(f"{path}: time column {tcol!r} holds values beyond any clock ({np.nanmax(np.abs(t)):.3g}); "
                          "give epoch seconds or nanoseconds")
    if unit == "ns":
        ns = pd.to_numeric(frame[tcol], errors="coerce")
        log_ns = ns.to_numpy(np.int64) if pd.api.types.is_integer_dtype(ns) else np.round(t).astype(np.int64)
    else:
        log_ns = (np.round(t * (scale * 1e9))).astype(np.int64)
    name = "/" + path.stem.lstrip("-").replace("-", "/")
    return CsvTopic(name, _infer_type(list(frame.columns)), path, frame, log_ns, dialect, unit)


def open_csv(path: Path, *, strict: bool = True) -> LogFile:

    files = sorted(path.glob("*.csv")) if path.is_dir() else [path]
    topics = {}
    data: dict[str, CsvTopic] = {}
    warnings: list[str] = []
    for f in files:
        t = read_csv_topic(f, strict=strict, warnings=warnings)
        data[t.name] = t
        topics[t.name] = TopicInfo(t.name, t.msgtype, len(t.frame))
    dialects = sorted({t.dialect for t in data.values()})

    def read(names: list[str]) -> dict[str, Topic]:
        return {n: data[n] for n in names if n in data}

    return LogFile(path, f"csv ({', '.join(dialects)})", topics, read, warnings)
