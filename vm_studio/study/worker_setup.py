"""Dask worker preload for the LocalCluster that VM Studio starts (docs/studies.md "Running").

Imported by every worker process at its start (``LocalCluster(preload=[...])``): on POSIX the worker
moves into a process group of its own, so that Ctrl-C on a terminal (SIGINT to the terminal's
foreground process group) reaches only the process that runs the study or fit. That process then
stops the work, writes what is finished and closes the cluster, which ends the workers. A Ctrl-C that
arrives while a worker is still starting (before this module runs) ends that worker, and the starting
study with it: nothing has run yet, and the parent's KeyboardInterrupt tears the cluster down.
"""

from __future__ import annotations

import contextlib
import os

__all__ = ["leave_terminal_group"]


def leave_terminal_group() -> bool:
    """Put this process into a new process group (POSIX); True if it now leads its own group."""
    if not hasattr(os, "setpgid"):
        return False
    with contextlib.suppress(OSError):  # a session leader cannot change its group; it leads one
        os.setpgid(0, 0)
    return os.getpgid(0) == os.getpid()


leave_terminal_group()
