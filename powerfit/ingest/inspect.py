"""``powerfit inspect``: what a log holds — topics, types, counts, rates, spans, clocks."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from powerfit.ingest._formats import open_log
from powerfit.ingest.interfaces import LogFile

__all__ = ["TopicReport", "inspect_log"]


@dataclass(frozen=True, slots=True)
class TopicReport:
    topic: str
    msgtype: str
    count: int
    rate_hz: float
    start_ns: int | None
    end_ns: int | None
    header_offset_s: float | None      # median(log time − header stamp); None without a header


def inspect_log(path: Path | str, *, typestore: str | None = None, recover: bool = False,
                skip_large: int = 200_000) -> tuple[LogFile, list[TopicReport]]:
    """Open a log and summarise every topic (header offsets for topics up to ``skip_large`` msgs)."""
    with open_log(path, typestore=typestore, recover=recover, strict=False) as lf:
        data = lf.read(list(lf.topics))
    reports = []
    for name, info in sorted(lf.topics.items()):
        top = data.get(name)
        if top is None or len(top.log_ns) == 0:
            reports.append(TopicReport(name, info.msgtype, info.count, 0.0, None, None, None))
            continue
        t = np.sort(top.log_ns)
        span = (t[-1] - t[0]) / 1e9
        rate = (t.size - 1) / span if span > 0 else 0.0
        offset = None
        if t.size <= skip_large:
            try:
                hdr = top.header_ns()
            except Exception:
                hdr = None
            if hdr is not None and hdr.size:
                offset = float(np.median(top.log_ns - hdr)) / 1e9
        reports.append(TopicReport(name, info.msgtype, int(t.size), float(rate), int(t[0]), int(t[-1]), offset))
    return lf, reports
