"""What every log format gives ingest, as rosbags' ``interfaces`` module does for its readers.

A :class:`LogReader` is an opened log: its format, its topics (:class:`TopicInfo`), warnings,
and raw reads of chosen topics, each a :class:`Topic` — the messages of one topic with their
log times, read in bulk by field path. ROS 1 bags, ROS 2 bags (sqlite3, MCAP), bare ``.db3`` and
MCAP files give :class:`~powerfit.ingest._decode.RawTopic`; CSV exports give
:class:`~powerfit.ingest._csv.CsvTopic`; both implement :class:`Topic`. :class:`LogFile` is the
one :class:`LogReader` every format's opener returns, with its reads cached per topic.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

__all__ = ["LogFile", "LogReader", "Topic", "TopicInfo"]


@dataclass(frozen=True, slots=True)
class TopicInfo:
    name: str
    msgtype: str
    count: int


class Topic(Protocol):
    """The messages of one topic."""

    name: str
    msgtype: str
    log_ns: np.ndarray                   # (n,) log times, ns

    def fields(self, paths: Sequence[str]) -> dict[str, np.ndarray]:
        """Arrays of the named fields (dotted paths, e.g. ``twist.twist.linear.x``) of every
        message; ``KeyError`` names a field the topic lacks."""
        ...

    def header_ns(self) -> np.ndarray | None:
        """Header stamps (ns) where the messages carry a std_msgs/Header, else None."""
        ...

    def first_message(self) -> Any:
        """The first message, deserialized (None where the format keeps no messages, as CSV)."""
        ...

    def joint_names(self) -> list[str]:
        """A sensor_msgs/JointState topic's joint names, in its arrays' order ([] if unknown)."""
        ...


class LogReader(Protocol):
    """An opened log (see the module docstring)."""

    path: Path
    format: str
    topics: dict[str, TopicInfo]
    warnings: list[str]

    def read(self, names: Iterable[str]) -> dict[str, Topic]: ...

    def close(self) -> None: ...


@dataclass
class LogFile:
    """An opened log: its format, its topics, and a way to read raw messages.

    Reads are cached per topic, so asking twice costs nothing; :meth:`close` releases the
    underlying reader (``with open_log(p) as lf:`` does it for you).
    """

    path: Path
    format: str
    topics: dict[str, TopicInfo]
    _reader: Callable[[list[str]], dict[str, Topic]] = field(repr=False)
    warnings: list[str] = field(default_factory=list)
    _close: Callable[[], None] | None = field(repr=False, default=None)
    _cache: dict[str, Topic | None] = field(repr=False, default_factory=dict)

    def read(self, names: Iterable[str]) -> dict[str, Topic]:
        wanted = [n for n in names if n in self.topics]
        missing = [n for n in wanted if n not in self._cache]
        if missing:
            got = self._reader(missing)
            for n in missing:
                self._cache[n] = got.get(n)
        return {n: t for n in wanted if (t := self._cache[n]) is not None}

    def close(self) -> None:
        if self._close is not None:
            self._close()
            self._close = None

    def __enter__(self) -> LogFile:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
