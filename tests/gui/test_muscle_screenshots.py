"""Screenshots of the muscle sheet and the PCSA editor under Xvfb, compared with their approved images.

``vm_studio.gui.muscle_screenshots`` renders the muscle editor on the shipped arm database in a
subprocess on a real X server (``xvfb-run -a``, ``QT_QPA_PLATFORM=xcb``), so that fonts, styles and
pyqtgraph render as on a desktop, with the font, locale, style and database path pinned
(:mod:`xvfb_screenshots`). Each PNG must match ``tests/data/approved_images/<name>.png`` by the rules of
:mod:`image_approval`: a greyed derived column that lost its grey, a missing recruitment curve or a
changed tick label fails. Skipped only when xvfb-run is missing and we are not on CI (on CI, ``CI=true``,
a missing xvfb-run is a failure).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from image_approval import assert_image_approved, read_png
from xvfb_screenshots import pin_inputs, render_in_parallel, xvfb_run

#: Each picture and what a correct one shows (printed when it does not match, for whoever approves it).
EXPECTED = {
    "muscle_sheet": "the arm muscles, one row each, derived PCSA / F0 / fascicle Lmax columns greyed, "
    "biceps_long selected",
    "muscle_pcsa_editor": "motor units of biceps_long (S and F, 5 units each) with the firing-frequency "
    "(Fig. 2) and effective-activation (Fig. 6) plots",
    "muscle_force": "the live force plots of biceps_long, force in F0 (0-1) and N",
    "muscle_editor": "the whole muscle editor: sheet over the motor-unit editor",
}

RENDER = """
from vm_studio.gui.muscle_screenshots import save_muscle_screenshots

save_muscle_screenshots(sys.argv[1])
"""


@pytest.fixture(scope="module")
def shots(tmp_path_factory) -> Path:
    """The folder with the four muscle-editor screenshots, rendered once for the module."""
    xvfb = xvfb_run()
    out = tmp_path_factory.mktemp("muscle_screenshots")
    pin_inputs()
    render_in_parallel(xvfb, [(RENDER, [str(out)])])
    return out


def test_muscle_screenshots_are_written(shots: Path) -> None:
    """Every picture exists and is a real window, not a collapsed widget."""
    for name in EXPECTED:
        path = shots / f"{name}.png"
        assert path.is_file(), f"{path.name} was not written"
        height, width = read_png(path).shape[:2]
        assert width >= 600 and height >= 150, (name, width, height)


@pytest.mark.parametrize("name", list(EXPECTED))
def test_muscle_screenshot_matches_its_approved_image(shots: Path, name: str, tmp_path: Path) -> None:
    """The screenshot looks like its approved image (same size, same cells, curves, labels and ticks)."""
    assert_image_approved(shots / f"{name}.png", name, tmp_path / "image_failures", EXPECTED[name])
