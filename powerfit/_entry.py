"""The ``powerfit`` executable's first step: handlers for SIGINT and SIGTERM before anything heavy
is imported.

Importing the command line takes a third of a second (numpy, typer, the core); a Ctrl-C or a
``kill`` in that time would otherwise end the process with a ``KeyboardInterrupt`` traceback and
exit -2. Here it gives the one line every later interrupt gives, and 128 + the signal's number.
Only the standard library is imported before the handlers are set.
"""

from __future__ import annotations

import signal
import sys
from types import FrameType

_EARLY: list[int] = []


def _early(signum: int, _frame: FrameType | None) -> None:
    _EARLY.append(signum)
    raise KeyboardInterrupt


def main() -> None:
    """Set the handlers, import the command line, run it (:func:`powerfit.cli.main`)."""
    signal.signal(signal.SIGINT, _early)
    signal.signal(signal.SIGTERM, _early)
    try:
        from powerfit.cli import main as cli_main
    except KeyboardInterrupt:
        sys.stderr.write("powerfit: error: interrupted before the command started; nothing was written\n")
        exec("pass")          # clear CPython's interrupted-exec mark (see powerfit.cli._app.main)
        sys.exit(128 + (_EARLY[-1] if _EARLY else signal.SIGINT))
    cli_main()
