"""Screenshots of the main window under Xvfb (a real X display), compared with their approved images.

``vm_studio.gui.screenshot`` and ``vm_studio.gui.editor_screenshots`` render every view on the shipped
databases in subprocesses under ``xvfb-run`` (three at once: the tab views, the 1600 × 1000 window and
the 1024 × 700 window). Each PNG must match ``tests/data/approved_images/<name>.png`` by the rules of
:mod:`image_approval` (a small per-pixel tolerance, one-pixel shifts allowed, no changed feature): a plot
with a wrong axis, a missing curve or legend, overlapping labels or an empty panel fails, and the failure
message names the actual and difference pictures and how to approve a new picture. The subprocesses pin
what is not part of the picture: the font (DejaVu Sans 9 pt), the locale, the Qt style and platform theme,
and the run clock (the run panel reports its wall-clock time). Never skipped when xvfb-run is installed; on
CI (``CI=true``) a missing xvfb-run is a failure.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from image_approval import assert_image_approved, read_png
from xvfb_screenshots import pin_inputs, render_in_parallel, xvfb_run

from vm_studio.gui.editor_screenshots import SIZES, VIEWS, screenshot_names

TAB_VIEWS = (
    "fiber_types_first_level.png",
    "fiber_types_coefficients.png",
    "muscles.png",
    "scaling_dialog.png",
    "help.png",
)
EXPECTED = [*TAB_VIEWS, *screenshot_names()]

#: What each correct picture shows (printed when it does not match, for whoever approves it).
DESCRIPTIONS = {
    "fiber_types_first_level": "the human fibre types sheet (one column per type) over the live FL, FV, "
    "FPE, FSE, Af and tetanus plots, every curve present, axes in L0, L0/s and F0 (FL, Af, tetanus 0-1)",
    "fiber_types_coefficients": "the coefficient sheet grouped by element, two types selected, their "
    "curves highlighted, the sag protocol plotted",
    "muscles": "the muscle sheet of the arm database over the motor-unit editor",
    "scaling_dialog": "the f0.5 auto-scaling dialog with the values before and after",
    "help": "the help window on the auto-scaling page",
    "fiber_editor": "the fibre-type sheet over the live curves",
    "protocol_lab": "the protocol lab: active force-length at 0.5, 1 and 2 f0.5, force in F0 (0-1)",
    "muscle_editor": "the muscle sheet, brachialis selected, over the motor-unit PCSA editor and its plots",
    "run_panel": "the run panel after brachialis ran an activation ramp on a sine path: force (N and F0), "
    "fascicle length and velocity, Af and f_env of every unit",
}

#: The tab views, the scaling dialog and the help window (the window sizes are rendered apart).
TABS_CODE = """
from vm_studio.gui import editor_screenshots, screenshot

editor_screenshots.take_size_screenshots = lambda out: []
screenshot.take_screenshots(sys.argv[1])
"""

#: The four views at one window size (``sys.argv[2]``, "WIDTHxHEIGHT").
SIZE_CODE = """
from vm_studio.gui import editor_screenshots

editor_screenshots.SIZES = (tuple(int(n) for n in sys.argv[2].split("x")),)
editor_screenshots.take_size_screenshots(sys.argv[1])
"""


@pytest.fixture(scope="module")
def shots(tmp_path_factory) -> Path:
    """The folder with every screenshot of :data:`EXPECTED`, rendered once for the module."""
    xvfb = xvfb_run()
    out = tmp_path_factory.mktemp("screenshots")
    pin_inputs()
    jobs = [(TABS_CODE, [str(out)])] + [(SIZE_CODE, [str(out), f"{w}x{h}"]) for w, h in SIZES]
    render_in_parallel(xvfb, jobs)
    return out


def test_every_screenshot_is_written_at_its_window_size(shots: Path) -> None:
    """Every expected PNG exists; the sized shots are the whole window at exactly that size."""
    missing = [name for name in EXPECTED if not (shots / name).is_file()]
    assert not missing, f"not written: {missing}"
    for width, height in SIZES:
        for view in VIEWS:
            image = read_png(shots / f"{view}_{width}x{height}.png")
            assert image.shape[:2] == (height, width), view
    assert read_png(shots / "fiber_types_first_level.png").shape[:2] == (1000, 1600)


@pytest.mark.parametrize("name", [n.removesuffix(".png") for n in EXPECTED])
def test_screenshot_matches_its_approved_image(shots: Path, name: str, tmp_path: Path) -> None:
    """The screenshot looks like its approved image (same size, same curves, labels, ticks and layout)."""
    path = shots / f"{name}.png"
    assert path.is_file(), f"{path.name} was not written"
    view = name if name in DESCRIPTIONS else name.rsplit("_", 1)[0]
    assert_image_approved(path, name, tmp_path / "image_failures", DESCRIPTIONS[view])
