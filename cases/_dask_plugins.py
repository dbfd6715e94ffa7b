"""Dask worker plugins of the local sweep cluster (imported by the workers by name, so a module of
its own: importing it loads ``distributed``).

:class:`IgnoreSigint`: Ctrl-C reaches every process of the terminal's process group, the local
cluster's workers too; the sweep (the parent) handles it — it stops, writes its table and closes
the cluster — so the workers ignore SIGINT instead of printing their event loop's
KeyboardInterrupt traceback. A worker the nanny restarts (after a crash) gets the plugin again.
"""
from __future__ import annotations

import signal
import threading

from distributed.diagnostics.plugin import WorkerPlugin

__all__ = ["IgnoreSigint"]


class IgnoreSigint(WorkerPlugin):
    """Set SIGINT to SIG_IGN in the worker process (its main thread runs the worker's loop)."""

    name = "railwear-ignore-sigint"

    def setup(self, worker) -> None:
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)
