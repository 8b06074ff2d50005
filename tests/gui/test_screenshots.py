"""Screenshots of the main window under Xvfb (a real X display, not the offscreen platform).

Runs ``xvfb-run -a python -m vm_studio.gui.screenshot OUT_DIR`` in a subprocess and checks that every PNG
exists, is not trivially small and is not one flat colour. Never skipped when xvfb-run is installed; on
CI (``CI=true``) a missing xvfb-run is a failure.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from PySide6.QtGui import QImage

from vm_studio.gui.editor_screenshots import SIZES, screenshot_names

EXPECTED = [
    "fiber_types_first_level.png",
    "fiber_types_coefficients.png",
    "scaling_dialog.png",
    "help.png",
    *screenshot_names(),
]


def distinct_colours(path: Path, samples: int = 4000) -> int:
    image = QImage(str(path))
    assert not image.isNull(), f"{path.name} is not a readable PNG"
    width, height = image.width(), image.height()
    step = max(1, (width * height) // samples)
    colours = set()
    for n in range(0, width * height, step):
        colours.add(image.pixel(n % width, n // width))
    return len(colours)


def test_screenshots_under_xvfb(tmp_path):
    xvfb = shutil.which("xvfb-run")
    if xvfb is None:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(
                "xvfb-run is not installed: the screenshot test needs it on CI (apt-get install xvfb)"
            )
        pytest.skip("xvfb-run is not installed")
    env = dict(os.environ, QT_QPA_PLATFORM="xcb", PYQTGRAPH_QT_LIB="PySide6")
    out = tmp_path / "shots"
    result = subprocess.run(
        [
            xvfb,
            "-a",
            "-s",
            "-screen 0 1920x1200x24",
            sys.executable,
            "-m",
            "vm_studio.gui.screenshot",
            str(out),
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, f"screenshot run failed:\n{result.stdout}\n{result.stderr}"
    for name in EXPECTED:
        path = out / name
        assert path.is_file(), f"{name} was not written:\n{result.stdout}\n{result.stderr}"
        assert path.stat().st_size > 20_000, f"{name} is suspiciously small ({path.stat().st_size} bytes)"
        assert distinct_colours(path) > 20, f"{name} is (nearly) one flat colour"
    main = QImage(str(out / EXPECTED[0]))
    assert main.width() >= 1200 and main.height() >= 800
    for width, height in SIZES:  # the sized shots are the whole window at that size
        for view in ("fiber_editor", "protocol_lab", "muscle_editor", "run_panel"):
            image = QImage(str(out / f"{view}_{width}x{height}.png"))
            assert (image.width(), image.height()) == (width, height), view
