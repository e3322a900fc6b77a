"""A columnar reader for indexed ROS 1 bags (format 2.0), for bulk ingest.

rosbags' ``Reader`` parses every index entry into a Python object on open and yields one
message at a time; on a one-hour bag (≈1 M messages) that is most of the ingest time.
The bag's own index already is columnar: after each chunk, one *index data* record per
connection holds ``count × (sec u32, nsec u32, offset u32)`` — one ``np.frombuffer``
each. Payloads then stay in one buffer of the wanted chunks (decompressed with the same
codecs rosbags uses: bz2, lz4 frame) and a topic is ``(times, starts, lengths)`` into it,
which :func:`powerfit.ingest._decode.decode_fields` gathers from without a per-message
Python object.

Only what this needs is read: the bag header, connection and chunk-info records at
``index_pos``, the wanted chunks and their index records. Anything unexpected (an
unindexed bag, index version ≠ 1, an index offset that is not a message record) raises
:class:`BagFormatError`, and :mod:`powerfit.ingest._formats` falls back to rosbags, which
also words the error for the user. Format reference: http://wiki.ros.org/Bags/Format/2.0
"""

from __future__ import annotations

import bz2
import struct
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np

from powerfit.ingest._decode import Packed, ros2_name

__all__ = ["Bag1", "BagFormatError", "Connection"]

MAGIC = b"#ROSBAG V2.0\n"
OP_MSG, OP_HEADER, OP_INDEX, OP_CHUNK, OP_CHUNK_INFO, OP_CONN = 2, 3, 4, 5, 6, 7
_U32 = struct.Struct("<I")
_INDEX_ENTRY = np.dtype([("sec", "<u4"), ("nsec", "<u4"), ("offset", "<u4")])


class BagFormatError(ValueError):
    """The bag is not one this reader handles; the caller falls back to rosbags."""


@dataclass(frozen=True, slots=True)
class Connection:
    id: int
    topic: str
    msgtype: str
    msgdef: str
    count: int


@dataclass(frozen=True, slots=True)
class _ChunkInfo:
    pos: int
    counts: dict[int, int]                       # connection id -> messages in the chunk


def _fields(buf: bytes | memoryview, start: int, end: int) -> dict[str, bytes]:
    """A record header: a run of ``u32 length, name=value`` fields."""
    out: dict[str, bytes] = {}
    pos = start
    while pos < end:
        (n,) = _U32.unpack_from(buf, pos)
        field = bytes(buf[pos + 4:pos + 4 + n])
        name, sep, value = field.partition(b"=")
        if not sep:
            raise BagFormatError("record header field without '='")
        out[name.decode("ascii", "replace")] = value
        pos += 4 + n
    return out


def _record(f: BinaryIO) -> tuple[dict[str, bytes], bytes]:
    head = f.read(4)
    if len(head) < 4:
        raise BagFormatError("record cut short")
    (hlen,) = _U32.unpack(head)
    header = f.read(hlen + 4)
    if len(header) < hlen + 4:
        raise BagFormatError("record header cut short")
    (dlen,) = _U32.unpack_from(header, hlen)
    data = f.read(dlen)
    if len(data) < dlen:
        raise BagFormatError("record data cut short")
    return _fields(header, 0, hlen), data


def _op(fields: dict[str, bytes]) -> int:
    op = fields.get("op", b"")
    return op[0] if len(op) == 1 else -1


class Bag1:
    """An opened indexed ROS 1 bag: its connections, and bulk reads of chosen ones."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._f = path.open("rb")
        try:
            self._open()
        except (struct.error, UnicodeDecodeError, KeyError, IndexError) as err:
            self.close()
            raise BagFormatError(f"unreadable bag index ({type(err).__name__})") from err
        except BaseException:
            self.close()
            raise

    def _open(self) -> None:
        f = self._f
        if f.read(len(MAGIC)) != MAGIC:
            raise BagFormatError("not a ROS bag 2.0")
        head, _ = _record(f)
        if _op(head) != OP_HEADER:
            raise BagFormatError("no bag header record")
        index_pos = struct.unpack("<Q", head["index_pos"])[0]
        n_conn, n_chunk = _U32.unpack(head["conn_count"])[0], _U32.unpack(head["chunk_count"])[0]
        if index_pos == 0 or (n_chunk and not n_conn):
            raise BagFormatError("bag is not indexed")
        f.seek(index_pos)
        conns: dict[int, tuple[str, str, str]] = {}
        for _ in range(n_conn):
            fields, data = _record(f)
            if _op(fields) != OP_CONN:
                raise BagFormatError("expected a connection record at index_pos")
            info = _fields(data, 0, len(data))
            cid = _U32.unpack(fields["conn"])[0]
            conns[cid] = (fields["topic"].decode(), info["type"].decode(),
                          info.get("message_definition", b"").decode("utf-8", "replace"))
        self.chunks: list[_ChunkInfo] = []
        totals: dict[int, int] = dict.fromkeys(conns, 0)
        for _ in range(n_chunk):
            fields, data = _record(f)
            if _op(fields) != OP_CHUNK_INFO or _U32.unpack(fields["ver"])[0] != 1:
                raise BagFormatError("expected a version-1 chunk info record")
            pairs = np.frombuffer(data, "<u4").reshape(-1, 2)
            counts = {int(c): int(n) for c, n in pairs}
            for c, n in counts.items():
                totals[c] = totals.get(c, 0) + n
            self.chunks.append(_ChunkInfo(struct.unpack("<Q", fields["chunk_pos"])[0], counts))
        self.connections = [Connection(cid, t, ros2_name(m), d, totals.get(cid, 0))
                            for cid, (t, m, d) in conns.items()]

    def close(self) -> None:
        self._f.close()

    def read(self, conn_ids: Iterable[int]) -> dict[int, tuple[np.ndarray, Packed]]:
        """Log times (ns, time-ordered) and packed payloads of each wanted connection."""
        try:
            return self._read(set(conn_ids))
        except (struct.error, KeyError, IndexError, OSError, EOFError) as err:
            raise BagFormatError(f"unreadable chunk ({type(err).__name__}: {err})") from err

    def _read(self, wanted: set[int]) -> dict[int, tuple[np.ndarray, Packed]]:
        import lz4.frame  # rosbags' own dependency, the codec of `rosbag record --lz4`

        f = self._f
        chunks = [c for c in self.chunks if wanted & c.counts.keys()]
        heads = []
        for c in chunks:                           # chunk headers: compression and sizes
            f.seek(c.pos)
            (hlen,) = _U32.unpack(f.read(4))
            head = f.read(hlen + 4)
            fields = _fields(head, 0, hlen)
            if _op(fields) != OP_CHUNK:
                raise BagFormatError("chunk info points at a non-chunk record")
            (dlen,) = _U32.unpack_from(head, hlen)
            size = _U32.unpack(fields["size"])[0]
            heads.append((c.pos + 8 + hlen, dlen, size, fields["compression"].decode()))
        buf = np.empty(sum(h[2] for h in heads), np.uint8)
        base = 0
        pieces: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {c: [] for c in wanted}
        for c, (datapos, dlen, size, codec) in zip(chunks, heads, strict=True):
            f.seek(datapos)
            if codec == "none":
                if f.readinto(buf[base:base + size].data) != size:
                    raise BagFormatError("chunk cut short")
            else:
                raw = f.read(dlen)
                if codec == "bz2":
                    out = bz2.decompress(raw)
                elif codec == "lz4":
                    out = lz4.frame.decompress(raw)
                else:
                    raise BagFormatError(f"unknown chunk compression {codec!r}")
                if len(out) != size:
                    raise BagFormatError("chunk decompresses to the wrong size")
                buf[base:base + size] = np.frombuffer(out, np.uint8)
            f.seek(datapos + dlen)
            for _ in range(len(c.counts)):           # one index data record per connection
                fields, data = _record(f)
                if _op(fields) != OP_INDEX or _U32.unpack(fields["ver"])[0] != 1:
                    raise BagFormatError("expected a version-1 index data record after a chunk")
                cid = _U32.unpack(fields["conn"])[0]
                if cid in wanted:
                    e = np.frombuffer(data, _INDEX_ENTRY)
                    t = e["sec"].astype(np.int64) * 1_000_000_000 + e["nsec"]
                    pieces[cid].append((t, e["offset"].astype(np.int64) + base))
            base += size
        return {cid: _locate(buf, p) for cid, p in pieces.items()}


def _u32_at(buf: np.ndarray, pos: np.ndarray) -> np.ndarray:
    return buf[pos[:, None] + np.arange(4)].view("<u4")[:, 0].astype(np.int64)


def _locate(buf: np.ndarray, pieces: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, Packed]:
    """Times and payload spans of one connection's message records, checked, time-ordered."""
    if not pieces:
        return np.zeros(0, np.int64), Packed(buf, np.zeros(0, np.int64), np.zeros(0, np.int64))
    t = np.concatenate([p[0] for p in pieces])
    rec = np.concatenate([p[1] for p in pieces])
    if rec.size and (rec.min() < 0 or rec.max() + 8 > buf.size):
        raise BagFormatError("index offset outside its chunk")
    hlen = _u32_at(buf, rec)
    # every writer lays out a connection's message headers alike; check the op byte of each
    first = _fields(buf[rec[0] + 4:rec[0] + 4 + hlen[0]].tobytes(), 0, int(hlen[0]))
    if _op(first) != OP_MSG or not np.all(hlen == hlen[0]):
        raise BagFormatError("index points at records of differing layouts")
    op_at = buf[rec[0] + 4:rec[0] + 4 + hlen[0]].tobytes().find(b"op=") + 3
    if not np.all(buf[rec + 4 + op_at] == OP_MSG):
        raise BagFormatError("index points at a non-message record")
    dlen = _u32_at(buf, rec + 4 + hlen)
    starts = rec + 8 + hlen
    if np.any(starts + dlen > buf.size):
        raise BagFormatError("message runs past its chunk")
    order = np.argsort(t, kind="stable")
    return t[order], Packed(buf, starts[order], dlen[order])
