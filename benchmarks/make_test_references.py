"""Regenerate the stored Radau references of the test suite (``tests/core/data/references``).

Runs the test modules that read stored references (``tests/core/stored_reference.py``) with
``VM_STUDIO_WRITE_REFERENCES=1``: each reference is then integrated with Radau and written, and the
tests run on the new data. Needed after a change of a reference's inputs (a shipped muscle, a test's
signals or solver options, ``vm_studio/reference/radau.py``), which the tests report by name.

    python benchmarks/make_test_references.py

Takes about a minute. The campaign's hard cases (``tests/core/data/m*.npz``) are made by
``benchmarks/accuracy_campaign.py --export-worst`` instead.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MODULES = [
    "tests/core/test_accuracy.py",
    "tests/core/test_ros2.py",
    "tests/core/test_accuracy_all_muscles.py",
    "tests/core/test_stiff_tendon_impacts.py",
]


def main() -> int:
    env = dict(os.environ, VM_STUDIO_WRITE_REFERENCES="1")
    argv = [sys.executable, "-m", "pytest", "-q", "-n", "0", "-p", "no:cacheprovider", *MODULES]
    return subprocess.run(argv, cwd=REPO, env=env, check=False).returncode


if __name__ == "__main__":
    raise SystemExit(main())
