"""The core, the model and the exporters pass ``mypy --strict`` (configured by pyproject.toml's
[tool.mypy]: strict, the files, the third-party modules without stubs)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _mypy() -> list[str]:
    found = shutil.which("mypy")
    if found:
        return [found]
    return [sys.executable, "-m", "mypy"]


def test_mypy_strict_is_clean(tmp_path):
    done = subprocess.run(
        [*_mypy(), "--cache-dir", str(tmp_path / "mypy_cache")],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stdout[-6000:] + done.stderr
