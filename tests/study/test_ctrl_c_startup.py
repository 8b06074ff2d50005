"""Ctrl-C while VM Studio starts its local Dask cluster stops the command: it is not lost.

SIGINT goes to the process group, as a terminal sends it, at a moment when the command's worker
processes exist but the cluster is still starting. The command ends with status 130 and its one-line
message, no traceback from it or a worker, the output folder says "interrupted", and every worker
process it started is gone. Also: the workers of a running cluster lead process groups of their own
(vm_studio.study.worker_setup), so that a terminal's Ctrl-C reaches only the command.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from vm_studio.study.runner import dask_client_for

from .conftest import write_study

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="process groups and SIGINT are POSIX")

DRIVER = """\
import signal, sys
from vm_studio import cli
if __name__ == "__main__":
    signal.signal(signal.SIGINT, signal.default_int_handler)  # a terminal session has it
    sys.exit(cli.main(sys.argv[1:]))
"""

STUDY = """\
parameters:
  - {name: composition.S.fraction, lower: 0.2, upper: 0.8, n: 4, balance: F}
design: grid
chunk_size: 2
"""


def _children(pid: int) -> set[int]:
    """The processes whose parent is ``pid`` (Linux /proc)."""
    found = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        with contextlib.suppress(OSError):  # a thread that just ended
            found |= {int(c) for c in (task / "children").read_text().split()}
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _leads_its_group(pid: int) -> bool:
    try:
        return os.getpgid(pid) == pid
    except ProcessLookupError:
        return False


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="reads /proc (Linux)")
def test_ctrl_c_during_the_cluster_start_up_stops_the_sweep(tmp_path):
    (tmp_path / "driver.py").write_text(DRIVER)
    study = write_study(tmp_path, STUDY)
    out = tmp_path / "out"
    command = [sys.executable, str(tmp_path / "driver.py"), "sweep", str(study), "--output", str(out)]
    process = subprocess.Popen(
        [*command, "--workers", "2"],
        start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
    )  # fmt: skip
    seen: set[int] = set()
    deadline = time.monotonic() + 120
    # multiprocessing's resource tracker and the two workers exist, each in a process group of its own
    # (set between fork and exec): the workers are still starting
    while not (len(seen) >= 3 and all(_leads_its_group(pid) for pid in seen)) and time.monotonic() < deadline:
        if process.poll() is not None:
            break
        seen |= _children(process.pid)
        time.sleep(0.002)
    assert len(seen) >= 3 and process.poll() is None, "the sweep ended before it started its workers"
    assert all(_leads_its_group(pid) for pid in seen)
    os.killpg(process.pid, signal.SIGINT)  # Ctrl-C: the driver's process group
    started = time.monotonic()
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    assert time.monotonic() - started < 60
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert "interrupted" in err and "Dask dashboard" not in err  # before the cluster was up
    assert json.loads((out / "manifest.json").read_text())["status"] == "interrupted"
    for _ in range(200):  # the workers end with their cluster (or with the command)
        if not any(_alive(pid) for pid in seen):
            break
        time.sleep(0.05)
    assert not [pid for pid in seen if _alive(pid)]


def _worker_group_state() -> tuple[bool, bool, bool]:
    import logging

    from vm_studio.study.worker_setup import ClosingClusterHeartbeats

    quiet = any(
        isinstance(f, ClosingClusterHeartbeats) for f in logging.getLogger("distributed.worker").filters
    )
    return os.getpgid(0) == os.getpid(), os.getpgid(0) != os.getpgid(os.getppid()), quiet


def test_closing_cluster_heartbeats_are_not_logged():
    import logging

    from vm_studio.study.worker_setup import HEARTBEAT_FAILURE, ClosingClusterHeartbeats

    def record(msg: str) -> logging.LogRecord:
        return logging.LogRecord("distributed.worker", logging.ERROR, __file__, 1, msg, None, None)

    drop = ClosingClusterHeartbeats()
    assert not drop.filter(record(HEARTBEAT_FAILURE + "."))
    assert drop.filter(record("Compute Failed"))


def test_workers_lead_process_groups_of_their_own():
    with dask_client_for(None, None, 2, 10.0, lambda _m: None) as client:
        states = client.run(_worker_group_state)
    assert len(states) == 2 and all(state == (True, True, True) for state in states.values()), states
