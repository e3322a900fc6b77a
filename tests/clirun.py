"""``powerfit ARGS`` for the tests: in a process of its own, or in this one.

A command's refusals and its work run the same code either way (``cli_errors`` and the command),
and the executable's ``main`` is called in both, so its usage errors read the same. In this
process a call saves the second of imports a new interpreter spends. A test that needs a process
of its own says so with ``process``: a signal, a ROS environment, an installed wheel, a terminal
width, or an experiment's workers.
"""

from __future__ import annotations

import contextlib
import io
import os
import signal
import subprocess
import sys
from pathlib import Path


def process(*args: str, cwd: Path, timeout: float = 300,
            env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    """``python -m powerfit ARGS`` in a new process, with ``env`` (default: this one's, without
    ``COLUMNS``, as in a process without a terminal)."""
    if env is None:
        env = {k: v for k, v in os.environ.items() if k != "COLUMNS"}
    return subprocess.run([sys.executable, "-m", "powerfit", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env=env)


def here(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """The executable's ``main`` with ARGS, in this process, in ``cwd``: its exit code and what it
    wrote, as a finished process. The signal handlers ``main`` sets are put back."""
    from powerfit.cli import main

    out, err = io.StringIO(), io.StringIO()
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    argv, environ = sys.argv, os.environ.copy()
    code: int | str | None = 0
    try:
        os.environ.pop("COLUMNS", None)        # as in a new process without a terminal
        sys.argv = ["powerfit", *args]
        with contextlib.chdir(cwd), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                main()
            except SystemExit as exc:
                code = exc.code
    finally:
        sys.argv = argv
        os.environ.clear()
        os.environ.update(environ)
        for s, h in handlers.items():
            signal.signal(s, h)
    rc = code if isinstance(code, int) else (0 if code is None else 1)
    return subprocess.CompletedProcess(["powerfit", *args], rc, out.getvalue(), err.getvalue())
