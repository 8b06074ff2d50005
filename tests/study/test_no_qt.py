"""vm_studio.study imports and runs with PySide6 made unimportable (ARCHITECTURE.md: studies are
Qt-free)."""

import subprocess
import sys

from .conftest import BASE_STUDY

SCRIPT = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name == "PySide6" or name.startswith("PySide6.") or name.startswith("shiboken"):
            raise ImportError("PySide6 blocked for this test")
        return None
sys.meta_path.insert(0, Block())
from pathlib import Path
import pandas as pd
import vm_studio.study
from vm_studio.study import cli_study, loads_study, sensitivity
from vm_studio.study.chunk import run_chunk
from vm_studio.study.runner import make_payload
study = loads_study(sys.argv[1])
payload = make_payload(study)
rows, _ = study.variant_rows()
result = run_chunk(payload, 0, 0, rows)
assert result.columns["status"] == ["ok", "ok"], result.columns["message"]
table = pd.DataFrame({"parameter": ["a", "b"], "S1": [0.5, 0.2], "S1_conf": [0.1, 0.1], "ST": [0.6, 0.3],
                      "ST_conf": [0.1, 0.1]})
sensitivity.plot_indices(table, "sobol", "peak_force_n", "test", Path(sys.argv[2]) / "plot")
assert not [m for m in sys.modules if m.startswith(("PySide6", "shiboken"))]
print("ok")
"""


def test_study_runs_without_pyside6(tmp_path):
    text = BASE_STUDY + "parameters:\n  - {name: muscle.ur, values: [0.6, 0.8]}\ndesign: grid\n"
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT, text, str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"
    assert (tmp_path / "plot.png").exists() and (tmp_path / "plot.svg").exists()
