"""Screenshots of the muscle sheet and the PCSA editor under Xvfb ("a screenshot test under Xvfb").

The screenshots are made in a subprocess on a real X server (``xvfb-run -a``, ``QT_QPA_PLATFORM=xcb``) so
that fonts, styles and pyqtgraph render as on a desktop. Skipped only when xvfb-run is missing and we are
not on CI (on CI, ``CI=true``, a missing xvfb-run is a failure).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from PySide6.QtGui import QImage

EXPECTED = ("muscle_sheet.png", "muscle_pcsa_editor.png", "muscle_force.png", "muscle_editor.png")


def _xvfb_run() -> str | None:
    found = shutil.which("xvfb-run")
    if found is None:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail("xvfb-run is not installed; CI must run the screenshot tests (apt-get install xvfb)")
        pytest.skip("xvfb-run is not installed (install xvfb to run the screenshot tests)")
    return found


def _colour_count(image: QImage, step: int = 7) -> int:
    colours = set()
    for y in range(0, image.height(), step):
        for x in range(0, image.width(), step):
            colours.add(image.pixel(x, y))
    return len(colours)


def test_muscle_screenshots_under_xvfb(tmp_path: Path) -> None:
    xvfb = _xvfb_run()
    env = dict(os.environ, QT_QPA_PLATFORM="xcb")
    code = "import sys; from vm_studio.gui.muscle_screenshots import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.run(
        [xvfb, "-a", "-s", "-screen 0 1920x1200x24", sys.executable, "-c", code, str(tmp_path)],
        env=env,
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert proc.returncode == 0, f"screenshot run failed:\n{proc.stdout}\n{proc.stderr}"
    for name in EXPECTED:
        path = tmp_path / name
        assert path.exists(), f"{name} not written; stdout:\n{proc.stdout}\nstderr:\n{proc.stderr}"
        image = QImage(str(path))
        assert not image.isNull()
        assert image.width() >= 600 and image.height() >= 150, (name, image.width(), image.height())
        assert path.stat().st_size > 20_000, name  # a real picture, not an empty window
        assert _colour_count(image) > 20, name  # text, grid, grey derived cells, curves
    sheet = QImage(str(tmp_path / "muscle_sheet.png"))
    # the greyed derived columns and the selection are visible: several distinct greys/blues
    assert _colour_count(sheet, 3) > 30
