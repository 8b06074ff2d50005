"""Fixtures of the export tests: example databases, a fresh interpreter without vm_studio, and one
folder of persistent FMU core copies for the whole session.

``fresh_python`` is a virtual environment made WITHOUT system site packages (so neither the editable
vm_studio install nor numba is visible), with only the ``numpy`` package (and ``numpy.libs``) linked into
a private folder on its PYTHONPATH. Built once per test session. No network is needed.
"""

from __future__ import annotations

import os
import subprocess
import sys
import venv
from dataclasses import dataclass
from pathlib import Path

import numpy
import pytest

REPO = Path(__file__).resolve().parents[2]
DATABASES = REPO / "databases"
EXAMPLE_DATABASES = ("human_arm.yaml", "feline_hindlimb.yaml")
RECRUITMENT_MODES = ("natural", "natural_no_leff", "natural_continuous", "fes")


@dataclass
class FreshPython:
    """A python with numpy only; ``run`` adds folders to its PYTHONPATH and runs it in ``cwd``."""

    executable: Path
    numpy_dir: Path

    def env(self, extra_path=()) -> dict[str, str]:
        env = {
            "PATH": os.environ.get("PATH", "/usr/bin:/bin"),
            "HOME": os.environ.get("HOME", "/tmp"),
            "LANG": "C.UTF-8",
            "PYTHONNOUSERSITE": "1",
            "PYTHONDONTWRITEBYTECODE": "1",
            "PYTHONPATH": os.pathsep.join([str(self.numpy_dir), *map(str, extra_path)]),
        }
        for key in ("TMPDIR", "SYSTEMROOT"):
            if key in os.environ:
                env[key] = os.environ[key]
        return env

    def run(self, args, cwd, extra_path=(), check=True, timeout=600) -> subprocess.CompletedProcess:
        proc = subprocess.run(
            [str(self.executable), "-s", *map(str, args)],
            cwd=cwd,
            env=self.env(extra_path),
            capture_output=True,
            text=True,
            timeout=timeout,
        )
        if check and proc.returncode != 0:
            raise AssertionError(
                f"fresh python {args} failed ({proc.returncode}):\n"
                f"stdout:\n{proc.stdout}\nstderr:\n{proc.stderr}"
            )
        return proc


@pytest.fixture(scope="session")
def fresh_python(tmp_path_factory) -> FreshPython:
    root = tmp_path_factory.mktemp("fresh_python")
    env_dir = root / "venv"
    venv.EnvBuilder(system_site_packages=False, with_pip=False, symlinks=os.name != "nt", clear=True).create(
        env_dir
    )
    executable = env_dir / ("Scripts/python.exe" if os.name == "nt" else "bin/python")
    numpy_dir = root / "numpy_only"
    numpy_dir.mkdir()
    site = Path(numpy.__file__).resolve().parent.parent
    for name in ("numpy", "numpy.libs"):
        if (site / name).exists():
            (numpy_dir / name).symlink_to(site / name, target_is_directory=True)
    fresh = FreshPython(executable, numpy_dir)
    probe = fresh.run(
        [
            "-c",
            "import importlib.util as u, sys, numpy; "
            "print(numpy.__version__, u.find_spec('vm_studio') is None, "
            "u.find_spec('numba') is None, sys.prefix)",
        ],
        cwd=root,
    )
    version, no_vm, no_numba, prefix = probe.stdout.split()
    assert version == numpy.__version__
    assert no_vm == "True", "vm_studio must not be importable in the fresh interpreter"
    assert no_numba == "True", "the fresh interpreter must have numpy only"
    assert Path(prefix) != Path(sys.prefix)
    return fresh


@pytest.fixture(scope="session")
def example_databases():
    """The shipped example muscle databases, loaded once: {file name: MuscleDatabase}."""
    from vm_studio.model.storage import load_muscle_db

    missing = [name for name in EXAMPLE_DATABASES if not (DATABASES / name).exists()]
    assert not missing, f"shipped example databases missing: {missing}"
    return {name: load_muscle_db(DATABASES / name) for name in EXAMPLE_DATABASES}


@pytest.fixture
def arm_db(example_databases):
    """A private copy of human_arm.yaml's muscle database (tests may edit it)."""
    return example_databases["human_arm.yaml"].copy()


@pytest.fixture(scope="session", autouse=True)
def fmu_core_cache(tmp_path_factory):
    """``VM_STUDIO_CACHE_DIR`` for the session (inherited by the child interpreters that run FMUs): the
    FMUs' persistent core copies and their numba caches go there, never to the user's cache folder.
    Shared by the xdist workers of one run, so the FMUs' core is compiled about once per run."""
    base = tmp_path_factory.getbasetemp()
    folder = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "vm-studio-cache"
    folder.mkdir(exist_ok=True)
    previous = os.environ.get("VM_STUDIO_CACHE_DIR")
    os.environ["VM_STUDIO_CACHE_DIR"] = str(folder)
    yield folder
    if previous is None:
        os.environ.pop("VM_STUDIO_CACHE_DIR", None)
    else:
        os.environ["VM_STUDIO_CACHE_DIR"] = previous
