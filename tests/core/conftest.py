"""Shared fixtures of the core tests."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(params=["auto", "ros2_resolved", "sdirk2"])
def scheme(request):
    """The default scheme ("auto": "ros2" for every test muscle here), "ros2_resolved" ("auto" for very
    stiff tendons) and "sdirk2": tests taking this fixture run under each."""
    return request.param


@pytest.fixture
def run_python():
    """Run ``python -c code *args`` from the repository root in a fresh interpreter, by default on the
    plain-Python path (VM_STUDIO_NO_NUMBA=1 must be set before vm_studio is imported); fails the test
    with the child's stderr unless it exits 0. Returns the CompletedProcess."""

    def run(code, *args, numba=False, timeout=300):
        env = {k: v for k, v in os.environ.items() if k != "VM_STUDIO_NO_NUMBA"}
        if not numba:
            env["VM_STUDIO_NO_NUMBA"] = "1"
        env["PYTHONPATH"] = os.pathsep.join([str(REPO_ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
        proc = subprocess.run(
            [sys.executable, "-c", code, *map(str, args)],
            env=env,
            cwd=REPO_ROOT,
            capture_output=True,
            text=True,
            timeout=timeout,
        )
        assert proc.returncode == 0, proc.stderr
        return proc

    return run
