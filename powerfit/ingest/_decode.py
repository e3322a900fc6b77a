"""Decode only the fields we need, vectorised over all messages of a topic.

Messages of one topic nearly always share one byte layout (same frame_id, same number of
joints): then each field sits at a fixed offset and a whole column is one strided numpy
view of the concatenated raw buffers. The layout is computed from the message definition
(ROS 1: packed little-endian; CDR: aligned, after a 4-byte encapsulation header) and
checked against rosbags' own deserializer on sample messages; any message of another
length, or any disagreement, falls back to rosbags' deserializer for those messages.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Packed", "Packer", "RawTopic", "decode_fields", "ros2_name"]

_SIZES = {"bool": 1, "int8": 1, "uint8": 1, "byte": 1, "char": 1, "int16": 2, "uint16": 2,
          "int32": 4, "uint32": 4, "int64": 8, "uint64": 8, "float32": 4, "float64": 8}
_DTYPES = {"bool": "<u1", "int8": "<i1", "uint8": "<u1", "byte": "<u1", "char": "<u1",
           "int16": "<i2", "uint16": "<u2", "int32": "<i4", "uint32": "<u4", "int64": "<i8",
           "uint64": "<u8", "float32": "<f4", "float64": "<f8"}
_BASE, _NAME, _ARRAY, _SEQUENCE = 1, 2, 3, 4


def ros2_name(msgtype: str) -> str:
    """``pkg/Type`` (ROS 1 bags, ros1 MCAP schemas) as rosbags' typestores name it: ``pkg/msg/Type``."""
    if "/msg/" not in msgtype and msgtype.count("/") == 1:
        return msgtype.replace("/", "/msg/", 1)
    return msgtype


class Packed(Sequence[bytes]):
    """Serialized messages as spans of one byte buffer: ``buf[starts[i]:starts[i] + lengths[i]]``.

    Readers that hold a topic's payloads in one buffer (the columnar ROS 1 bag reader) hand
    them over without a Python ``bytes`` per message; :func:`decode_fields` gathers fields
    straight from the buffer. Indexing gives ``bytes``, as a list of raws would.
    """

    def __init__(self, buf: np.ndarray, starts: np.ndarray, lengths: np.ndarray) -> None:
        self.buf, self.starts, self.lengths = buf, starts, lengths

    @classmethod
    def end_to_end(cls, buf: np.ndarray, lengths: np.ndarray) -> Packed:
        """Messages laid one after another in ``buf``, of these lengths."""
        starts = np.zeros(lengths.size, np.int64)
        np.cumsum(lengths[:-1], out=starts[1:])
        return cls(buf, starts, lengths)

    @classmethod
    def of(cls, raws: Sequence[bytes]) -> Packed:
        if isinstance(raws, Packed):
            return raws
        lengths = np.fromiter((len(r) for r in raws), dtype=np.int64, count=len(raws))
        return cls.end_to_end(np.frombuffer(b"".join(raws), np.uint8), lengths)

    def __len__(self) -> int:
        return int(self.starts.size)

    def __getitem__(self, i: Any) -> Any:
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(len(self)))]
        s = int(self.starts[i])
        return self.buf[s:s + int(self.lengths[i])].tobytes()

    def __iter__(self) -> Iterator[bytes]:
        return (self[k] for k in range(len(self)))


class Packer:
    """Builds a :class:`Packed` message by message, without keeping a ``bytes`` per message."""

    def __init__(self) -> None:
        self._buf = bytearray()
        self._lengths: list[int] = []
        self._times: list[int] = []

    def add(self, log_ns: int, raw: bytes | memoryview) -> None:
        self._times.append(log_ns)
        self._lengths.append(len(raw))
        self._buf += raw

    def finish(self) -> tuple[np.ndarray, Packed]:
        """Log times (in the order added) and the packed payloads; the packer is emptied."""
        out = (np.asarray(self._times, np.int64),
               Packed.end_to_end(np.frombuffer(self._buf, np.uint8), np.asarray(self._lengths, np.int64)))
        self._buf, self._lengths, self._times = bytearray(), [], []
        return out


@dataclass
class RawTopic:
    """Raw messages of one topic: serialized bytes and log times."""

    name: str
    msgtype: str
    log_ns: np.ndarray
    raws: Sequence[bytes]
    cdr: bool
    typestore: Any

    def deserialize(self, raw: bytes) -> Any:
        if self.cdr:
            return self.typestore.deserialize_cdr(raw, self.msgtype)
        return self.typestore.deserialize_ros1(raw, self.msgtype)

    def fields(self, paths: Sequence[str]) -> dict[str, np.ndarray]:
        """Arrays of the named fields (dotted paths) of every message, decoded in bulk."""
        return decode_fields(self, paths)

    def header_ns(self) -> np.ndarray | None:
        """Header stamps (ns) when the message type starts with a std_msgs/Header, else None."""
        fields = self.typestore.fielddefs.get(self.msgtype, ((), ()))[1]
        if not fields or fields[0][0] != "header":
            return None
        return decode_fields(self, ["header.stamp"])["header.stamp"]

    def first_message(self) -> Any:
        return self.deserialize(self.raws[0]) if self.raws else None

    def joint_names(self) -> list[str]:
        first = self.first_message()
        return [str(n) for n in getattr(first, "name", [])] if first is not None else []


def _layout(ts: Any, msgtype: str, msg: Any, cdr: bool) -> dict[str, tuple[int, str, int]]:
    """Offsets of every base-typed field: path -> (offset, dtype, count)."""
    out: dict[str, tuple[int, str, int]] = {}
    pos = 4 if cdr else 0

    def align(n: int) -> None:
        nonlocal pos
        if cdr and n > 1:
            pos += (-(pos - 4)) % n

    def base(path: str, typ: str, count: int, value: Any) -> None:
        nonlocal pos
        if typ == "string":
            strings = [value] if count == 1 and not isinstance(value, list) else list(value)
            for s in strings:
                align(4)
                pos += 4 + len(s.encode()) + (1 if cdr else 0)
            return
        size = _SIZES[typ]
        align(size)
        out[path] = (pos, _DTYPES[typ], count)
        pos += size * count

    def walk(mtype: str, obj: Any, prefix: str) -> None:
        nonlocal pos
        fields = ts.fielddefs[mtype][1]
        if not fields and cdr:                     # empty struct: one dummy byte in CDR
            pos += 1
        for fname, (ntype, desc) in fields:
            path = prefix + fname
            value = getattr(obj, fname)
            if ntype == _BASE:
                base(path, desc[0], 1, value)
            elif ntype == _NAME:
                walk(desc, value, path + ".")
            elif ntype in (_ARRAY, _SEQUENCE):
                (sub_ntype, sub_desc), _ = desc
                n = len(value)
                if ntype == _SEQUENCE:
                    align(4)
                    pos += 4
                if sub_ntype == _BASE:
                    if sub_desc[0] == "string":
                        base(path, "string", n, list(value))
                    elif n:
                        base(path, sub_desc[0], n, value)
                else:
                    for k, item in enumerate(value):
                        walk(sub_desc, item, f"{path}{k}.")
            else:  # pragma: no cover - rosbags adds node types rarely
                raise TypeError(f"unsupported node type {ntype} in {mtype}.{fname}")

    walk(msgtype, msg, "")
    return out


def _get(obj: Any, path: str) -> Any:
    """The field at ``path``; ``KeyError`` names a path the message lacks, or one that leads to a
    message or text rather than a number."""
    for part in path.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise KeyError(path) from None
    if hasattr(obj, "__msgtype__") and not (hasattr(obj, "sec") and hasattr(obj, "nanosec")):
        raise KeyError(f"{path} (a {obj.__msgtype__}, not a number: name one of its fields, "
                       f"{', '.join(f'{path}.{n}' for n in list(getattr(obj, '__dataclass_fields__', {}))[:4])} ...)")
    if isinstance(obj, str):
        raise KeyError(f"{path} (text, not a number)")
    return obj


def _slow(topic: RawTopic, idx: Sequence[int], paths: Sequence[str]) -> dict[str, np.ndarray]:
    cols: dict[str, list[Any]] = {p: [] for p in paths}
    for i in idx:
        msg = topic.deserialize(topic.raws[i])
        for p in paths:
            value = _get(msg, p)
            if hasattr(value, "sec") and hasattr(value, "nanosec"):
                value = value.sec * 10**9 + value.nanosec
            cols[p].append(np.asarray(value, dtype=float) if not isinstance(value, int) else value)
    return {p: _stack(v) for p, v in cols.items()}


def _stack(values: list[Any]) -> np.ndarray:
    if not values:
        return np.zeros(0)
    shapes = {np.shape(v) for v in values}
    if len(shapes) == 1:
        return np.asarray(values)
    width = max(np.size(v) for v in values)
    out = np.full((len(values), width), np.nan)
    for i, v in enumerate(values):
        flat = np.ravel(v)
        out[i, : flat.size] = flat
    return out


def decode_fields(topic: RawTopic, paths: Sequence[str]) -> dict[str, np.ndarray]:
    """Columns for dotted field ``paths`` (``header.stamp`` gives int64 ns).

    Scalars give (N,) arrays, arrays give (N, k); missing messages never occur: every
    message contributes a row.
    """
    n = len(topic.raws)
    if n == 0:
        return {p: np.zeros(0) for p in paths}
    if topic.msgtype not in topic.typestore.fielddefs:
        from powerfit.core.errors import FormatError

        raise FormatError(f"{topic.name}: type {topic.msgtype} has no definition in the log or the chosen "
                          "typestore; pass --typestore noetic, humble or jazzy")
    if not isinstance(topic.raws, Packed):     # packed once: fields are asked for several times
        topic.raws = Packed.of(topic.raws)
    packed = topic.raws
    lengths = packed.lengths
    first = topic.deserialize(topic.raws[0])
    want: dict[str, list[str]] = {}
    for p in paths:
        want[p] = [p + ".sec", p + ".nanosec"] if _is_time(first, p) else [p]
    lay = _layout(topic.typestore, topic.msgtype, first, topic.cdr)
    flat_paths = [q for qs in want.values() for q in qs]
    missing = [q for q in flat_paths if q not in lay]
    if missing:
        return _slow(topic, range(n), paths)
    same = lengths == lengths[0]
    rows = np.flatnonzero(same)
    starts = packed.starts[rows]
    out: dict[str, np.ndarray] = {}
    for p, qs in want.items():
        cols = []
        for q in qs:
            off, dt, count = lay[q]
            # one gather of the field's bytes from every message of the common layout
            width = count * np.dtype(dt).itemsize
            arr = packed.buf[(starts + off)[:, None] + np.arange(width)].view(dt)
            cols.append(arr[:, 0] if count == 1 else arr)
        col = cols[0].astype(np.int64) * 10**9 + cols[1].astype(np.int64) if len(cols) == 2 else cols[0]
        out[p] = col
    # verify against the reference deserializer on a few messages of the common layout
    probe = sorted({0, rows.size // 2, rows.size - 1}) if rows.size else []
    ref = _slow(topic, [int(rows[k]) for k in probe], paths)
    for p in paths:
        got = np.asarray(out[p])[probe].astype(float)
        exp = np.asarray(ref[p]).astype(float)
        if got.shape != exp.shape or not np.allclose(got, exp, equal_nan=True, rtol=0, atol=0):
            return _slow(topic, range(n), paths)
    if not same.all():
        odd = np.flatnonzero(~same)
        extra = _slow(topic, odd.tolist(), paths)
        full: dict[str, np.ndarray] = {}
        for p in paths:
            a, b = np.asarray(out[p]), np.asarray(extra[p])
            if a.ndim != b.ndim or (a.ndim == 2 and a.shape[1] != b.shape[1]):
                return _slow(topic, range(n), paths)
            col = np.empty((n, *a.shape[1:]), dtype=np.result_type(a, b))
            col[rows], col[odd] = a, b
            full[p] = col
        out = full
    return {p: (v.astype(np.int64) if p in want and len(want[p]) == 2 else v.astype(float)) for p, v in out.items()}


def _is_time(msg: Any, path: str) -> bool:
    try:
        value = _get(msg, path)
    except AttributeError:
        return False
    return hasattr(value, "sec") and hasattr(value, "nanosec")
