"""Preloaded into each worker process of an experiment's Dask ``LocalCluster``: a terminal's
Ctrl-C reaches the whole process group, and the experiment's driver — not each worker, with a
traceback apiece — answers it, shutting the cluster down (see
:func:`powerfit.experiment.runner.on_cluster`)."""

from __future__ import annotations

import signal
import threading
from typing import Any


def dask_setup(worker: Any) -> None:
    """(Dask's preload hook.) A worker ignores SIGINT; SIGTERM, which its nanny sends to stop it, still ends it."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
