"""Open any supported log and read raw messages of chosen topics.

===============  ==========================================================================
input            reader
===============  ==========================================================================
``x.bag``        ROS 1 bag: ``rosbags.rosbag1.Reader`` (definitions from the bag; legacy
                 bags whose definitions do not parse use ``--typestore``)
folder with      ROS 2 bag (sqlite3 or MCAP storage): ``rosbags.rosbag2.Reader``
``metadata.yaml``
bare ``x.db3``   ROS 2 sqlite3 storage without metadata: read with :mod:`sqlite3`
bare ``x.mcap``  MCAP, ros1 or ros2 profile: ``mcap``'s reader (rosbags refuses ros1
                 MCAP); ``recover=True`` streams the readable prefix of a truncated
                 file with mcap's non-seeking ``StreamReader``
CSV file/folder  per-topic CSV exports (:mod:`powerfit.ingest._csv`)
===============  ==========================================================================
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from powerfit.core.errors import FormatError
from powerfit.ingest._csv import open_csv
from powerfit.ingest._decode import Packed, Packer, RawTopic, ros2_name
from powerfit.ingest.interfaces import LogFile, Topic, TopicInfo

__all__ = ["TYPESTORES", "LogFile", "TopicInfo", "open_log"]

TYPESTORES = {"noetic": "ROS1_NOETIC", "humble": "ROS2_HUMBLE", "jazzy": "ROS2_JAZZY"}


def _typestore(name: str | None, ros2: bool) -> Any:
    from rosbags.typesys import Stores, get_typestore

    key = name or ("humble" if ros2 else "noetic")
    if key not in TYPESTORES:
        raise FormatError(f"--typestore {key!r}: choose one of {', '.join(TYPESTORES)}")
    return get_typestore(getattr(Stores, TYPESTORES[key]))


def _register(ts: Any, defs: Iterable[tuple[str, Any]], path: Path, fallback: str | None) -> list[str]:
    """Register message definitions carried by the log; report those that do not parse."""
    from rosbags.typesys import get_types_from_msg

    bad = []
    for msgtype, msgdef in defs:
        if not msgdef:
            if msgtype not in ts.types:
                bad.append(msgtype)
            continue
        try:
            ts.register(get_types_from_msg(msgdef, msgtype))
        except Exception:
            if msgtype not in ts.types:
                bad.append(msgtype)
    return bad


def _open_ros1(path: Path, typestore: str | None) -> LogFile:
    """An indexed bag is read columnar (:mod:`powerfit.ingest._rosbag1`); any other, by rosbags."""
    from powerfit.ingest._rosbag1 import Bag1, BagFormatError

    try:
        bag = Bag1(path)
    except BagFormatError:
        return _open_ros1_rosbags(path, typestore)
    ts = _typestore(typestore, ros2=False)
    warnings = _ros1_warnings(path, ts, {(c.msgtype, c.msgdef) for c in bag.connections}, typestore)
    topics = _topic_table((c.topic, c.msgtype, c.count) for c in bag.connections)

    def read(names: list[str]) -> dict[str, Topic]:
        conns = [c for c in bag.connections if c.topic in names]
        try:
            got = bag.read(c.id for c in conns)
        except BagFormatError:
            with _open_ros1_rosbags(path, typestore) as lf:
                return lf.read(names)
        out: dict[str, Topic] = {}
        for name in {c.topic for c in conns}:
            parts = [got[c.id] for c in conns if c.topic == name]
            if len(parts) == 1:
                t, raws = parts[0]
            else:                                  # several connections on one topic: merge by time
                t = np.concatenate([p[0] for p in parts])
                order = np.argsort(t, kind="stable")
                raws = Packed(parts[0][1].buf, np.concatenate([p[1].starts for p in parts])[order],
                              np.concatenate([p[1].lengths for p in parts])[order])
                t = t[order]
            out[name] = RawTopic(name, topics[name].msgtype, t, raws, False, ts)
        return out

    return LogFile(path, "ros1 bag", topics, read, warnings, bag.close)


def _topic_table(conns: Iterable[tuple[str, str, int]]) -> dict[str, TopicInfo]:
    """Topics of a log from its connections (topic, type, messages); a topic on several connections
    counts all their messages."""
    topics: dict[str, TopicInfo] = {}
    for topic, msgtype, count in conns:
        prev = topics.get(topic)
        topics[topic] = TopicInfo(topic, msgtype, count + (prev.count if prev else 0))
    return topics


def _ros1_warnings(path: Path, ts: Any, defs: set[tuple[str, Any]], typestore: str | None) -> list[str]:
    bad = _register(ts, defs, path, typestore)
    if bad:
        return [f"{path}: definitions of {', '.join(sorted(bad))} do not parse; those topics need --typestore"]
    return []


def _open_ros1_rosbags(path: Path, typestore: str | None) -> LogFile:
    from rosbags.rosbag1 import Reader, ReaderError

    reader = Reader(path)
    try:
        reader.open()
    except ReaderError as err:
        hint = "is it truncated or unindexed? run `rosbag reindex` on it, then try again"
        raise FormatError(f"{path}: cannot read this ROS 1 bag ({err}); {hint}") from err
    except Exception as err:
        raise FormatError(f"{path}: corrupt ROS 1 bag ({err}); try `rosbag reindex`") from err
    ts = _typestore(typestore, ros2=False)
    defs = {(c.msgtype, c.msgdef.data if hasattr(c.msgdef, "data") else c.msgdef) for c in reader.connections}
    warnings = _ros1_warnings(path, ts, defs, typestore)
    topics = _topic_table((c.topic, c.msgtype, c.msgcount) for c in reader.connections)

    def read(names: list[str]) -> dict[str, Topic]:
        conns = [c for c in reader.connections if c.topic in names]
        buckets: dict[str, tuple[list[int], list[bytes]]] = {}
        for conn, t, raw in reader.messages(connections=conns):
            b = buckets.setdefault(conn.topic, ([], []))
            b[0].append(t)
            b[1].append(raw)
        return {n: RawTopic(n, topics[n].msgtype, np.asarray(b[0], np.int64), b[1], False, ts)
                for n, b in buckets.items() if n in topics}

    return LogFile(path, "ros1 bag", topics, read, warnings, reader.close)


def _open_ros2(path: Path, typestore: str | None) -> LogFile:
    from rosbags.rosbag2 import Reader

    reader = Reader(path)
    try:
        reader.open()
    except Exception as err:
        raise FormatError(f"{path}: cannot read this ROS 2 bag ({err}); check metadata.yaml and the "
                          "storage file beside it") from err
    ts = _typestore(typestore, ros2=True)
    defs = {(c.msgtype, c.msgdef.data if hasattr(c.msgdef, "data") else c.msgdef) for c in reader.connections}
    _register(ts, defs, path, typestore)
    topics = {c.topic: TopicInfo(c.topic, c.msgtype, c.msgcount) for c in reader.connections}
    storage = "mcap" if any(path.glob("*.mcap")) else "sqlite3"

    def read(names: list[str]) -> dict[str, Topic]:
        fast = _columnar_files(sorted(path.glob("*.mcap")), names) if storage == "mcap" else None
        if fast is not None:
            return {n: RawTopic(n, topics[n].msgtype, t, raws, True, ts) for n, (t, raws) in fast.items() if n in topics}
        packers = {n: Packer() for n in names if n in topics}
        conns = [c for c in reader.connections if c.topic in names]
        for conn, t, raw in reader.messages(connections=conns):
            packers[conn.topic].add(t, raw)
        return {n: RawTopic(n, topics[n].msgtype, *p.finish(), True, ts) for n, p in packers.items()}

    return LogFile(path, f"ros2 bag ({storage})", topics, read, _close=reader.close)


def _columnar(path: Path, summary: Any, names: list[str]) -> dict[str, tuple[np.ndarray, Packed]] | None:
    """The topics ``names`` of one MCAP file through its indexes (:mod:`powerfit.ingest._mcap`);
    None where they cannot be used (or two channels share a topic)."""
    from powerfit.ingest._mcap import read_columnar

    ids = {cid: ch.topic for cid, ch in summary.channels.items() if ch.topic in names}
    if len(set(ids.values())) != len(ids):
        return None
    got = read_columnar(path, summary, ids)
    return None if got is None else {ids[cid]: v for cid, v in got.items()}


def _columnar_files(files: list[Path], names: list[str]) -> dict[str, tuple[np.ndarray, Packed]] | None:
    """:func:`_columnar` over a ROS 2 bag's MCAP files (a split recording), joined in order."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    parts: list[dict[str, tuple[np.ndarray, Packed]]] = []
    for file in files:
        try:
            with file.open("rb") as f:
                summary = make_reader(f).get_summary()
        except (McapError, ValueError, EOFError, OSError):
            return None
        got = _columnar(file, summary, names) if summary is not None else None
        if got is None:
            return None
        parts.append(got)
    if len(parts) == 1:
        return parts[0]
    out: dict[str, tuple[np.ndarray, Packed]] = {}
    for n in {k for p in parts for k in p}:
        have = [p[n] for p in parts if n in p]
        raws = [b"".join(r) for _, r in have]           # (split bags are rare: joined by copying)
        joined = Packed.end_to_end(np.frombuffer(b"".join(raws), np.uint8),
                                   np.concatenate([r.lengths for _, r in have]))
        t = np.concatenate([t for t, _ in have])
        order = np.argsort(t, kind="stable")
        out[n] = (t[order], Packed(joined.buf, joined.starts[order], joined.lengths[order]))
    return out


def _open_db3(path: Path, typestore: str | None) -> LogFile:
    def connect() -> sqlite3.Connection:
        return sqlite3.connect(f"file:{path}?mode=ro", uri=True)

    con = connect()
    try:
        rows = con.execute("SELECT id, name, type FROM topics").fetchall()
        counts = dict(con.execute("SELECT topic_id, COUNT(*) FROM messages GROUP BY topic_id").fetchall())
        try:
            defs = con.execute("SELECT type, message_definition FROM message_definitions").fetchall()
        except sqlite3.DatabaseError:
            defs = []
    except sqlite3.DatabaseError as err:
        raise FormatError(f"{path}: not a readable ROS 2 sqlite3 bag ({err})") from err
    finally:
        con.close()
    ts = _typestore(typestore, ros2=True)
    _register(ts, [(t, d) for t, d in defs], path, typestore)
    ids = {name: i for i, name, _ in rows}
    topics = {name: TopicInfo(name, typ, int(counts.get(i, 0))) for i, name, typ in rows}

    def read(names: list[str]) -> dict[str, Topic]:
        out: dict[str, Topic] = {}
        con = connect()
        try:
            for n in names:
                if n not in ids:
                    continue
                packer = Packer()
                for t, raw in con.execute("SELECT timestamp, data FROM messages WHERE topic_id = ? "
                                          "ORDER BY timestamp", (ids[n],)):
                    packer.add(t, raw)
                out[n] = RawTopic(n, topics[n].msgtype, *packer.finish(), True, ts)
        finally:
            con.close()
        return out

    return LogFile(path, "ros2 sqlite3 (bare .db3)", topics, read)


def _open_mcap(path: Path, typestore: str | None, recover: bool) -> LogFile:
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    warnings: list[str] = []
    try:
        with path.open("rb") as f:
            summary = make_reader(f).get_summary()
    except (McapError, ValueError, EOFError, OSError) as err:
        summary = None
        if not recover:
            raise FormatError(f"{path}: MCAP file is truncated or corrupt ({err}); pass --recover to read "
                              "the readable prefix") from err
    if summary is None and not recover:
        raise FormatError(f"{path}: MCAP file has no summary (truncated?); pass --recover to read the readable prefix")

    def scan(names: list[str] | None) -> tuple[dict[int, Any], dict[int, Any], dict[str, tuple[list[int], list[bytes], list[int]]], int, str]:
        channels: dict[int, Any] = {}
        schemas: dict[int, Any] = {}
        buckets: dict[str, tuple[list[int], list[bytes], list[int]]] = {}
        n, note = 0, ""
        from mcap.records import Channel, Message, Schema
        from mcap.stream_reader import StreamReader

        with path.open("rb") as f:
            try:
                for rec in StreamReader(f, validate_crcs=False).records:
                    if isinstance(rec, Schema):
                        schemas.setdefault(rec.id, rec)
                    elif isinstance(rec, Channel):
                        channels.setdefault(rec.id, rec)
                    elif isinstance(rec, Message):
                        ch = channels.get(rec.channel_id)
                        if ch is None or (names is not None and ch.topic not in names):
                            continue
                        b = buckets.setdefault(ch.topic, ([], [], []))
                        b[0].append(rec.log_time)
                        b[1].append(rec.data)
                        b[2].append(rec.publish_time)
                        n += 1
            except Exception as err:
                note = str(err).splitlines()[0] if str(err) else type(err).__name__
        return channels, schemas, buckets, n, note

    if summary is not None:
        channels, schemas = dict(summary.channels), dict(summary.schemas)
        stats = summary.statistics
        counts = dict(stats.channel_message_counts) if stats else {}
    else:
        channels, schemas, buckets, kept, note = scan(None)
        counts = {}
        for cid, ch in channels.items():
            counts[cid] = len(buckets.get(ch.topic, ([], [], []))[0])
        warnings.append(f"{path}: recovered {kept} messages from the readable prefix ({note or 'no footer'})")

    profiles = {s.encoding for s in schemas.values()}
    ros1 = any(e == "ros1msg" for e in profiles)
    ts = _typestore(typestore, ros2=not ros1)
    _register(ts, [(s.name, s.data.decode(errors="replace")) for s in schemas.values()], path, typestore)
    topics = _topic_table((ch.topic, ros2_name(schemas[ch.schema_id].name) if ch.schema_id in schemas else "unknown",
                           int(counts.get(cid, 0))) for cid, ch in channels.items())

    def read(names: list[str]) -> dict[str, Topic]:
        if summary is not None:
            fast = _columnar(path, summary, names)
            if fast is not None:
                return {n: RawTopic(n, topics[n].msgtype, t, raws, not ros1, ts) for n, (t, raws) in fast.items()}
            packers: dict[str, Packer] = {}
            with path.open("rb") as f:
                for _, ch, msg in make_reader(f).iter_messages(topics=names):
                    p = packers.get(ch.topic)
                    if p is None:
                        p = packers[ch.topic] = Packer()
                    p.add(msg.log_time, msg.data)
            return {n: RawTopic(n, topics[n].msgtype, *p.finish(), not ros1, ts) for n, p in packers.items()}
        _, _, buckets, _, _ = scan(names)
        return {n: RawTopic(n, topics[n].msgtype, np.asarray(b[0], np.int64), b[1], not ros1, ts)
                for n, b in buckets.items()}

    return LogFile(path, f"mcap ({'ros1' if ros1 else 'ros2'} profile)", topics, read, warnings)


def open_log(path: Path | str, *, typestore: str | None = None, recover: bool = False,
             strict: bool = True) -> LogFile:
    """Open a log of any supported format (see the module docstring).

    ``strict=False`` tolerates malformed CSV rows (skipped, with a warning) for inspection.
    """
    path = Path(path)
    if not path.exists():
        raise FormatError(f"{path}: no such file or folder")
    if path.is_dir():
        if (path / "metadata.yaml").exists():
            return _open_ros2(path, typestore)
        if any(path.glob("*.csv")):
            return open_csv(path, strict=strict)
        inner = sorted([*path.glob("*.db3"), *path.glob("*.mcap")])
        if len(inner) == 1:
            return open_log(inner[0], typestore=typestore, recover=recover, strict=strict)
        raise FormatError(f"{path}: folder holds no metadata.yaml, CSV files or single .db3/.mcap; "
                          "point at a ROS 2 bag folder, a CSV export folder or a log file")
    if path.stat().st_size == 0:
        raise FormatError(f"{path}: file is empty")
    with path.open("rb") as f:
        magic = f.read(13)
    if magic.startswith(b"#ROSBAG V2.0"):
        return _open_ros1(path, typestore)
    if magic.startswith(b"\x89MCAP"):
        if (path.parent / "metadata.yaml").exists() and not recover:
            return _open_ros2(path.parent, typestore)
        return _open_mcap(path, typestore, recover)
    if magic.startswith(b"SQLite format"):
        if (path.parent / "metadata.yaml").exists():
            return _open_ros2(path.parent, typestore)
        return _open_db3(path, typestore)
    if magic.startswith(b"#ROSBAG"):
        raise FormatError(f"{path}: ROS bag version {magic[8:12].decode(errors='replace')!r} is not supported; "
                          "convert it with `rosbag fix` or `rosbags-convert`")
    if path.suffix.lower() in (".csv", ".txt"):
        return open_csv(path, strict=strict)
    raise FormatError(f"{path}: unknown format (starts with {magic[:8]!r}); expected a ROS 1 .bag, a ROS 2 "
                      "bag folder, .db3, .mcap or CSV exports")
