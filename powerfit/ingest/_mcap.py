"""Columnar MCAP reading: each topic's messages found through the file's own indexes.

An MCAP file that ends in a summary (what ``ros2 bag record``, rosbags and powerfit's recorder
write) lists its chunks (``ChunkIndex``: where each chunk lies, its compression, and where the
``MessageIndex`` of each channel in it lies); each ``MessageIndex`` is an array of (log time,
offset) pairs into the chunk's decompressed records. So a topic's messages are located with
numpy alone — no record is parsed in Python: each chunk that holds a wanted channel is read and
decompressed once into one buffer, its index pairs read as one array, and every message's
length and payload offset gathered from the buffer. The payloads stay in the buffer as spans
(:class:`~powerfit.ingest._decode.Packed`) for the field decoder. ``mcap``'s own reader walks
every record in Python (about 1 µs each), which dominates a long log's ingest.

Anything unexpected — no summary or no message indexes, a compression other than zstd, lz4 or
none, an index that does not point at a message record of its channel — returns None, and the
caller reads the file with ``mcap``'s reader instead.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from powerfit.ingest._decode import Packed

__all__ = ["read_columnar"]

_MESSAGE, _CHUNK, _MESSAGE_INDEX = 0x05, 0x06, 0x07
_RECORD_HEAD = 9                      # opcode u8 + length u64
_MESSAGE_HEAD = 2 + 4 + 8 + 8         # channel u16, sequence u32, log time u64, publish time u64


def _decompress(compression: str, data: memoryview, size: int) -> bytes | memoryview:
    if compression == "":
        return data
    if compression == "zstd":
        import zstandard

        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    import lz4.frame

    return lz4.frame.decompress(data)


def _u64_at(buf: np.ndarray, at: np.ndarray) -> np.ndarray:
    return buf[at[:, None] + np.arange(8)].view("<u8")[:, 0]


def read_columnar(path: Path, summary: Any, channel_ids: Iterable[int]) -> dict[int, tuple[np.ndarray, Packed]] | None:
    """Log times (ns, in time order) and payloads of each channel in ``channel_ids``; None where
    the file's indexes cannot be used (see the module docstring)."""
    wanted = set(channel_ids)
    chunks = sorted(getattr(summary, "chunk_indexes", None) or [], key=lambda c: c.message_start_time)
    if not chunks or any(c.compression not in ("", "zstd", "lz4") for c in chunks):
        return None
    counts = dict(summary.statistics.channel_message_counts) if summary.statistics else {}
    if any(counts.get(cid, 0) and not any(cid in c.message_index_offsets for c in chunks) for cid in wanted):
        return None                       # messages of the channel, but no index of them
    use = [c for c in chunks if wanted & set(c.message_index_offsets)]
    buf = np.empty(sum(int(c.uncompressed_size) for c in use), np.uint8)
    pieces: dict[int, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {cid: [] for cid in wanted}
    base = 0
    with path.open("rb") as f:
        for c in use:
            f.seek(c.chunk_start_offset)
            raw = memoryview(f.read(c.chunk_length))
            if len(raw) != c.chunk_length or raw[0] != _CHUNK:
                return None
            body = raw[_RECORD_HEAD:]
            size = struct.unpack_from("<Q", body, 16)[0]
            name_len = struct.unpack_from("<I", body, 28)[0]
            at = 32 + name_len
            records_len = struct.unpack_from("<Q", body, at)[0]
            data = _decompress(c.compression, body[at + 8:at + 8 + records_len], size)
            if len(data) != size or size != c.uncompressed_size:
                return None
            chunk = buf[base:base + size]
            chunk[:] = np.frombuffer(data, np.uint8)
            first = min(c.message_index_offsets.values())
            f.seek(first)
            index = f.read(c.message_index_length)
            for cid in wanted & set(c.message_index_offsets):
                o = c.message_index_offsets[cid] - first
                if index[o] != _MESSAGE_INDEX or struct.unpack_from("<H", index, o + _RECORD_HEAD)[0] != cid:
                    return None
                nbytes = struct.unpack_from("<I", index, o + _RECORD_HEAD + 2)[0]
                pairs = np.frombuffer(index, "<u8", count=nbytes // 8, offset=o + _RECORD_HEAD + 6).reshape(-1, 2)
                offs = pairs[:, 1].astype(np.int64)
                if not offs.size:
                    continue
                if offs.max() + _RECORD_HEAD + _MESSAGE_HEAD > size or (chunk[offs] != _MESSAGE).any() or \
                        (chunk[offs[:, None] + _RECORD_HEAD + np.arange(2)].view("<u2")[:, 0] != cid).any():
                    return None
                length = _u64_at(chunk, offs + 1).astype(np.int64)
                log_ns = _u64_at(chunk, offs + _RECORD_HEAD + 6).astype(np.int64)
                if (offs + _RECORD_HEAD + length > size).any():
                    return None
                pieces[cid].append((log_ns, offs + _RECORD_HEAD + _MESSAGE_HEAD + base, length - _MESSAGE_HEAD))
            base += size
    out: dict[int, tuple[np.ndarray, Packed]] = {}
    for cid, parts in pieces.items():
        if not parts:
            out[cid] = (np.zeros(0, np.int64), Packed(buf, np.zeros(0, np.int64), np.zeros(0, np.int64)))
            continue
        t, starts, lengths = (np.concatenate(x) for x in zip(*parts, strict=True))
        order = np.argsort(t, kind="stable")
        out[cid] = (t[order], Packed(buf, starts[order], lengths[order]))
    return out
