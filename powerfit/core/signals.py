"""Stopping on SIGINT and SIGTERM in a way no library in between can swallow.

CasADi catches a ``KeyboardInterrupt`` raised inside a solve (Ipopt's and fatrop's interrupt
checks), prints it and reports a failed solve instead, so a loop that waits for the exception
drives on. :func:`stop_on_signals` records the signal in a :class:`StopFlag` *before* raising,
and the loop checks the flag after every call that might have swallowed it. Around a short call
that should finish (one solve, a few ms), :meth:`StopFlag.deferred` records without raising.
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from types import FrameType

__all__ = ["StopFlag", "stop_on_signals"]


@dataclass
class StopFlag:
    """Set to the signal's number when SIGINT or SIGTERM arrived."""

    signum: int | None = None
    _deferring: int = 0

    @contextmanager
    def deferred(self) -> Iterator[None]:
        """Inside this block a signal is only recorded: the call finishes, then the caller checks
        :attr:`raised` (a solve of a few ms, which CasADi would otherwise interrupt noisily)."""
        self._deferring += 1
        try:
            yield
        finally:
            self._deferring -= 1

    @property
    def raised(self) -> bool:
        return self.signum is not None

    @property
    def name(self) -> str:
        """The signal's name (SIGINT where none was recorded)."""
        return signal.Signals(self.signum or signal.SIGINT).name

    @property
    def exit_code(self) -> int:
        """The shell's convention: 128 + the signal (130 for SIGINT, 143 for SIGTERM)."""
        return 128 + (self.signum or signal.SIGINT)


@contextmanager
def stop_on_signals(flag: StopFlag | None = None) -> Iterator[StopFlag]:
    """Inside the block the first SIGINT or SIGTERM sets the flag and raises ``KeyboardInterrupt``
    (so that ``finally`` clauses run); later ones are ignored, so that what the first one
    interrupted can be saved; outside the block the previous handlers are back.

    Pass ``flag`` to read it where the block cannot be: a signal in the instant between the
    handlers' installation and the caller's ``try`` raises before ``with … as`` has bound it."""
    flag = StopFlag() if flag is None else flag

    def handler(signum: int, _frame: FrameType | None) -> None:
        if flag.raised:          # a second signal while the first is handled (a fit saving its front): noted once
            return
        flag.signum = signum
        if not flag._deferring:
            raise KeyboardInterrupt

    previous = {}
    try:
        for s in (signal.SIGINT, signal.SIGTERM):      # (one by one: a signal between them restores the first)
            previous[s] = signal.signal(s, handler)
        yield flag
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
