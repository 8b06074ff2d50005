"""vm_studio.core imports and runs without PySide6, yaml, scipy or the rest of vm_studio."""

import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import vm_studio.core

CORE_DIR = Path(vm_studio.core.__file__).parent

SCRIPT = textwrap.dedent(
    """
    import importlib.abc, sys

    class Blocker(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in {"PySide6", "yaml", "vm_studio", "scipy", "pyqtgraph"}:
                raise ImportError("blocked: " + name)
            return None

    sys.meta_path.insert(0, Blocker())
    import numpy as np
    import copied_core as core
    from copied_core.parameters import BlockParameters
    params = BlockParameters.from_literal(LITERAL)
    block = core.MuscleBlock(params)
    t = np.arange(0.0, 0.05, 1e-3)
    r = block.simulate(t, 0.6, 0.3)
    assert np.all(np.isfinite(r.force_n))
    assert not any(m.split(".")[0] in {"PySide6", "yaml", "vm_studio", "scipy"} for m in sys.modules)
    print(repr(float(r.force_n[-1])))
    """
)


def _run(tmp_path, env_extra):
    from vm_studio.reference.fixtures import mixed_muscle

    shutil.copytree(CORE_DIR, tmp_path / "copied_core", ignore=shutil.ignore_patterns("__pycache__"))
    script = SCRIPT.replace("LITERAL", repr(mixed_muscle().to_literal()))
    env = {"PATH": "/usr/bin:/bin", **env_extra}
    out = subprocess.run(
        [sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, env=env, timeout=300
    )
    assert out.returncode == 0, out.stderr
    return float(out.stdout.strip().splitlines()[-1])


def test_core_copy_imports_without_qt_yaml_or_vm_studio_pure_python(tmp_path):
    from vm_studio.core import MuscleBlock
    from vm_studio.reference.fixtures import mixed_muscle

    force = _run(tmp_path, {"VM_STUDIO_NO_NUMBA": "1"})
    import numpy as np

    expected = MuscleBlock(mixed_muscle()).simulate(np.arange(0.0, 0.05, 1e-3), 0.6, 0.3).force_n[-1]
    assert abs(force - expected) <= 1e-9 * abs(expected)  # plain-Python fallback = numba kernel
