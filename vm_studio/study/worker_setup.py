"""Dask worker preload for the LocalCluster that VM Studio starts (docs/studies.md "Running").

Imported by every worker process at its start (``LocalCluster(preload=[...])``):

- on POSIX the worker moves into a process group of its own (if it was not started in one), so that
  Ctrl-C on a terminal (SIGINT to the terminal's foreground process group) reaches only the process
  that runs the study or fit. That process then stops the work, writes what is finished and closes the
  cluster, which ends the workers;
- the worker does not log the failed heartbeats of a closing cluster: when a study stops (Ctrl-C, an
  error) the scheduler may close before a worker's next heartbeat, whose failure distributed logs at
  error level with a traceback (two stream-closed tracebacks under the study's one-line message). A
  scheduler that is really lost still shows: the study's own tasks fail and are reported.
"""

from __future__ import annotations

import contextlib
import logging
import os

__all__ = ["ClosingClusterHeartbeats", "leave_terminal_group"]

#: distributed's message for a heartbeat the scheduler did not answer (distributed.worker)
HEARTBEAT_FAILURE = "Failed to communicate with scheduler during heartbeat"


def leave_terminal_group() -> bool:
    """Put this process into a new process group (POSIX); True if it now leads its own group."""
    if not hasattr(os, "setpgid"):
        return False
    with contextlib.suppress(OSError):  # a session leader cannot change its group; it leads one
        os.setpgid(0, 0)
    return os.getpgid(0) == os.getpid()


class ClosingClusterHeartbeats(logging.Filter):
    """Drops distributed.worker's failed-heartbeat records (see the module docstring)."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not str(record.msg).startswith(HEARTBEAT_FAILURE)


def quiet_closing_heartbeats() -> None:
    """Install :class:`ClosingClusterHeartbeats` on the ``distributed.worker`` logger (once)."""
    logger = logging.getLogger("distributed.worker")
    if not any(isinstance(f, ClosingClusterHeartbeats) for f in logger.filters):
        logger.addFilter(ClosingClusterHeartbeats())


leave_terminal_group()
quiet_closing_heartbeats()
