"""The code base passes its linters: ruff (pinned in the test extra) on the package, the tests, the
benchmarks and the examples, and the import-linter layer contracts of pyproject.toml (the core imports
nothing else of vm_studio; command line and GUI over studies, OpenSim and export over the model over the
core; only the GUI imports Qt)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PATHS = ["vm_studio", "tests", "benchmarks", "examples"]


def _tool(name: str) -> str:
    found = shutil.which(name) or str(Path(sys.executable).with_name(name))
    assert Path(found).exists(), f"{name} is not installed (pip install -e '.[test]')"
    return found


def _run(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run(argv, cwd=REPO, capture_output=True, text=True, timeout=300)


def test_ruff_check_is_clean():
    done = _run(_tool("ruff"), "check", *PATHS)
    assert done.returncode == 0, done.stdout + done.stderr


def test_ruff_format_is_clean():
    done = _run(_tool("ruff"), "format", "--check", *PATHS)
    assert done.returncode == 0, done.stdout + done.stderr


def test_import_layers_hold():
    done = _run(_tool("lint-imports"), "--no-cache")
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr
