"""A Python host that ran an exported FMU exits cleanly.

pythonfmu 0.7's Linux wrapper clears its interpreter handle in an ELF destructor that runs at process
exit after the C++ static destructors have freed that handle; the use-after-free corrupts the heap and
aborts the host at random ("corrupted double-linked list", exit code 134) after a finished simulation.
The slave releases the handle from an ``atexit`` handler (``_release_wrapper_at_exit`` in
vm_studio/export/fmu_slave_template.py). Under valgrind (memcheck, deterministic where the abort is
not), the host's whole life, its exit included, has no invalid access inside the FMU's wrapper library;
with the handler unregistered (the defect put back) the same run shows the invalid read.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

fmpy = pytest.importorskip("fmpy")
pytest.importorskip("pythonfmu")

from vm_studio.export.fmu import export_fmus  # noqa: E402
from vm_studio.model.storage import load_muscle_db  # noqa: E402

REPO = Path(__file__).resolve().parents[2]

_HOST = textwrap.dedent(
    """
    import atexit, json, sys
    import fmpy
    r = fmpy.simulate_fmu(sys.argv[1], start_time=0.0, stop_time=0.01, step_size=1e-3, output=["force_n"])
    released = [module for module in list(sys.modules.values())
                if isinstance(getattr(module, "_RELEASED_AT_EXIT", None), dict)]
    libraries = [lib for module in released for lib in module._RELEASED_AT_EXIT.values()]
    if sys.argv[2] == "defect":
        for library in libraries:
            atexit.unregister(library.finalizePythonInterpreter)
    print("RESULT " + json.dumps({"rows": len(r), "released": len(libraries)}))
    """
)


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    db = load_muscle_db(REPO / "databases" / "human_arm.yaml")
    return export_fmus(db, tmp_path_factory.mktemp("fmu_exit"), ["biceps_long"])[0]


def _host_under_valgrind(fmu: Path, mode: str, work: Path) -> tuple[subprocess.CompletedProcess[str], str]:
    log = work / f"valgrind_{mode}.log"
    env = {k: v for k, v in os.environ.items() if k not in ("VM_STUDIO_NO_NUMBA", "PYTHONMALLOC")}
    env.update(VM_STUDIO_NO_NUMBA="1", PYTHONMALLOC="malloc")  # plain malloc: memcheck sees every block
    done = subprocess.run(
        ["valgrind", "--error-exitcode=0", f"--log-file={log}", sys.executable, "-c", _HOST, str(fmu), mode],
        capture_output=True, text=True, env=env, timeout=500,
    )  # fmt: skip
    return done, log.read_text(errors="replace")


def _errors_in_wrapper(valgrind_log: str) -> list[str]:
    """valgrind's error records (blank-line separated) with a frame in the FMU's wrapper library."""
    records = re.split(r"\n==\d+== \n", valgrind_log)
    return [r for r in records if re.search(r"^==\d+== +(Invalid|Conditional|Use of)", r, re.M)
            and "/binaries/linux64/" in r]  # fmt: skip


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the wrapper's defect is Linux's")
@pytest.mark.parametrize(("mode", "clean"), [("released", True), ("defect", False)])
def test_python_host_exit_has_no_invalid_access_in_the_wrapper(fmu, tmp_path, mode, clean):
    assert shutil.which("valgrind"), "valgrind is installed by .ci/run"
    done, log = _host_under_valgrind(fmu, mode, tmp_path)
    assert done.returncode == 0, done.stderr + log[-3000:]
    result = json.loads(next(line for line in done.stdout.splitlines() if line.startswith("RESULT "))[7:])
    assert result == {"rows": 11, "released": 1}
    errors = _errors_in_wrapper(log)
    if clean:
        assert errors == [], "\n\n".join(errors)
    else:  # the control: valgrind does see the use-after-free when the release is not scheduled
        assert any("finalizePythonInterpreter" in e and "free'd" in e for e in errors), log[-3000:]
