"""The approved-image comparison fails when a picture breaks and passes when only anti-aliasing moves.

Two kinds of evidence:

* synthetic pictures (numpy, no Qt): an anti-aliased curve moved by one pixel or by half a pixel
  matches; a missing curve, a curve in another colour, a changed glyph-sized patch and a picture of
  another size do not; a failure writes ``<name>.actual.png`` and ``<name>.diff.png`` and says how to
  approve; approval rewrites the approved image, except on CI;
* a real plot (a :class:`~vm_studio.gui.plot_panel.PlotPanel`, offscreen, fixed size, font and
  palette) compared with its approved image ``plot_panel_force_length.png``: rendered again it matches,
  with its curves moved by one pixel it matches, and with its data set to zero, its force axis relabelled,
  its legend hidden or one curve missing it fails.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import image_approval as ia
from image_approval import assert_image_approved, compare_images, read_png, write_png

WIDTH, HEIGHT = 320, 200


# ------------------------------------------------------------------------------ synthetic pictures
def curve_picture(shift_x: float = 0.0, colour=(0, 114, 178), with_curve: bool = True) -> np.ndarray:
    """A white RGBA picture with a grid, a 2 px anti-aliased sine curve (moved right by ``shift_x`` px)
    and a block of glyph-like marks (the "tick labels")."""
    image = np.full((HEIGHT, WIDTH, 4), 255, dtype=np.uint8)
    image[::40, :, :3] = 215
    image[:, ::40, :3] = 215
    if with_curve:
        ys, xs = np.mgrid[0:HEIGHT, 0:WIDTH].astype(float)
        centre = 100 + 60 * np.sin((xs - shift_x) / 35.0)
        coverage = np.clip(1.5 - np.abs(ys - centre), 0.0, 1.0)[:, :, None]  # anti-aliased edges
        rgb = image[:, :, :3] * (1 - coverage) + np.asarray(colour, dtype=float) * coverage
        image[:, :, :3] = np.round(rgb).astype(np.uint8)
    image[185:195, 20:26, :3] = 40  # "0"
    image[185:195, 60:66, :3] = 40  # "1"
    return image


def test_identical_pictures_match():
    """A picture matches itself with no differing pixel."""
    comparison = compare_images(curve_picture(), curve_picture())
    assert comparison.matches and comparison.differing_fraction == 0.0


@pytest.mark.parametrize("shift_x", [1.0, 0.5, 0.25, -1.0])
def test_an_anti_aliasing_shift_of_one_pixel_matches(shift_x):
    """The curve moved by up to one pixel (its anti-aliased edges change) still matches."""
    comparison = compare_images(curve_picture(shift_x), curve_picture())
    assert comparison.matches, comparison.problems


def test_a_whole_picture_moved_by_one_pixel_matches():
    """Everything moved one pixel right and down (a layout rounding) still matches."""
    reference = curve_picture()
    moved = np.pad(reference, ((1, 0), (1, 0), (0, 0)), mode="edge")[:HEIGHT, :WIDTH]
    assert compare_images(moved, reference).matches


@pytest.mark.parametrize(
    "broken, why",
    [
        (curve_picture(with_curve=False), "the curve is missing"),
        (curve_picture(colour=(213, 94, 0)), "the curve has another colour"),
        (curve_picture(shift_x=6.0), "the curve moved by 6 px"),
    ],
)
def test_a_broken_curve_fails(broken, why):
    """A missing, recoloured or clearly moved curve does not match."""
    assert not compare_images(broken, curve_picture()).matches, why


def test_a_changed_label_fails_although_few_pixels_differ():
    """One glyph-sized change is far below the global fraction, and the tile check catches it."""
    changed = curve_picture()
    changed[185:195, 60:66, :3] = 255  # "1" erased
    changed[186:194, 62:70, :3] = 40  # another glyph beside it
    comparison = compare_images(changed, curve_picture())
    assert comparison.differing_fraction < ia.MAX_DIFFERING_FRACTION
    assert not comparison.matches and comparison.bad_tiles.any()
    assert "tile" in comparison.problems[0]


def test_another_size_fails_with_a_clear_message():
    comparison = compare_images(curve_picture()[:, :300], curve_picture())
    assert comparison.problems == ("the size changed: 300 × 200 px, approved 320 × 200 px",)


def test_a_failure_writes_the_actual_and_difference_pictures(tmp_path, monkeypatch):
    """The message names the approved image, the actual and diff files and the approval command."""
    monkeypatch.delenv(ia.APPROVE_ENV, raising=False)
    write_png(tmp_path / "approved" / "curve.png", curve_picture())
    with pytest.raises(AssertionError) as failure:
        assert_image_approved(
            curve_picture(with_curve=False), "curve", tmp_path / "failures", "a sine", tmp_path / "approved"
        )
    message = str(failure.value)
    for expected in ("curve.actual.png", "curve.diff.png", "a sine", f"{ia.APPROVE_ENV}=1 python -m pytest"):
        assert expected in message
    actual = read_png(tmp_path / "failures" / "curve.actual.png")
    assert np.array_equal(actual, curve_picture(with_curve=False))
    diff = read_png(tmp_path / "failures" / "curve.diff.png")
    assert diff.shape == actual.shape and (diff[:, :, :3] == (230, 0, 0)).all(axis=2).any()
    assert np.array_equal(read_png(tmp_path / "approved" / "curve.png"), curve_picture())  # untouched


def test_a_missing_approved_image_fails(tmp_path, monkeypatch):
    monkeypatch.delenv(ia.APPROVE_ENV, raising=False)
    with pytest.raises(AssertionError, match="has no approved image"):
        assert_image_approved(curve_picture(), "new", tmp_path / "failures", approved_dir=tmp_path)
    assert (tmp_path / "failures" / "new.actual.png").is_file()


def test_approval_rewrites_the_approved_image_but_not_on_ci(tmp_path, monkeypatch):
    """With the approval variable set a failing picture becomes the approved one; on CI it still fails."""
    approved = tmp_path / "approved"
    write_png(approved / "curve.png", curve_picture())
    monkeypatch.setenv(ia.APPROVE_ENV, "1")
    monkeypatch.setenv("CI", "true")
    with pytest.raises(AssertionError, match="refused on CI"):
        assert_image_approved(curve_picture(with_curve=False), "curve", tmp_path / "f", approved_dir=approved)
    assert np.array_equal(read_png(approved / "curve.png"), curve_picture())
    monkeypatch.delenv("CI")
    assert_image_approved(curve_picture(with_curve=False), "curve", tmp_path / "f", approved_dir=approved)
    assert np.array_equal(read_png(approved / "curve.png"), curve_picture(with_curve=False))


# ------------------------------------------------------------------------------------- a real plot
PLOT_SIZE = (480, 320)
PLOT_NAME = "plot_panel_force_length"
PLOT_DESCRIPTION = (
    "'Force-length' plot: L (L0) from 0.4 to 1.8 on x, FL (F0) from 0 to 1 on y, a blue and an orange bell "
    "curve peaking at 1.0 F0 near L = 1, legend 'SS' and 'F' at the bottom centre"
)


@pytest.fixture
def pinned_app(qapp):
    """The application with a fixed font (DejaVu Sans 9 pt) and the style's light palette, restored
    afterwards (so neither a test before nor this one changes another picture)."""
    from PySide6.QtGui import QFont, QFontInfo

    old_font, old_palette = qapp.font(), qapp.palette()
    qapp.setFont(QFont("DejaVu Sans", 9))
    qapp.setPalette(qapp.style().standardPalette())
    if QFontInfo(qapp.font()).family() != "DejaVu Sans":
        pytest.fail("the approved plot uses DejaVu Sans (Debian: fonts-dejavu-core)")
    yield qapp
    qapp.setFont(old_font)
    qapp.setPalette(old_palette)


def force_length(length_l0: np.ndarray, omega: float, beta: float, rho: float) -> np.ndarray:
    """Virtual Muscle's force-length relation FL(L) = exp(-|(L^beta - 1) / omega|^rho) (spec 8.1)."""
    return np.exp(-(np.abs((length_l0**beta - 1.0) / omega) ** rho))


def render_plot(
    qtbot,
    shift_px: float = 0.0,
    zero: bool = False,
    y_label: str = "FL",
    y_scale: float = 1.0,
    legend: bool = True,
    curves: int = 2,
) -> np.ndarray:
    """Render the force-length plot at :data:`PLOT_SIZE` (offscreen) and return it as RGBA.

    The arguments break it on purpose: curves moved by ``shift_px`` screen pixels, data set to zero, the
    force axis relabelled, forces (and the axis range) multiplied by ``y_scale`` (the same picture with
    other tick numbers), the legend hidden, fewer curves.
    """
    from PySide6.QtWidgets import QApplication

    from vm_studio.gui.plot_panel import Curve, PlotPanel

    panel = PlotPanel("Force-length", "L", "L0", y_label, "F0")
    qtbot.addWidget(panel)
    panel.resize(*PLOT_SIZE)
    panel.plot_item.setXRange(0.4, 1.8, padding=0.02)
    panel.plot_item.setYRange(0.0, y_scale, padding=0.05)
    panel.plot_item.disableAutoRange()
    panel.place_legend("bottom-center")
    panel.set_legend_columns(2)
    panel.show()
    QApplication.processEvents()
    length = np.linspace(0.4, 1.8, 281)
    x_px = panel.plot_item.getViewBox().viewPixelSize()[0]  # data units of one pixel on screen
    types = [("SS", 0, (1.12, 2.3, 1.62)), ("F", 1, (0.75, 1.55, 2.12))][:curves]
    panel.set_curves(
        [
            Curve(length + shift_px * x_px, (0 if zero else y_scale) * force_length(length, *p), name, colour)
            for name, colour, p in types
        ]
    )
    panel.legend.setVisible(legend)
    QApplication.processEvents()
    return grab_rgba(panel)


def grab_rgba(widget) -> np.ndarray:
    """The widget as painted now, as an RGBA uint8 array (height × width × 4)."""
    from PySide6.QtGui import QImage

    image = widget.grab().toImage().convertToFormat(QImage.Format.Format_RGBA8888)
    width, height, stride = image.width(), image.height(), image.bytesPerLine()
    rows = np.frombuffer(image.constBits(), dtype=np.uint8, count=image.sizeInBytes()).reshape(height, stride)
    return rows[:, : width * 4].reshape(height, width, 4).copy()


def test_the_plot_matches_its_approved_image(qtbot, pinned_app, tmp_path):
    """The force-length plot, rendered now, is the approved picture."""
    assert_image_approved(render_plot(qtbot), PLOT_NAME, tmp_path / "image_failures", PLOT_DESCRIPTION)


@pytest.mark.parametrize("shift_px", [1.0, 0.5])
def test_the_plot_with_its_curves_moved_one_pixel_matches(qtbot, pinned_app, shift_px):
    """Curves drawn one pixel (or half a pixel) to the right, with new anti-aliasing on every edge, still
    match."""
    moved = render_plot(qtbot, shift_px=shift_px)
    approved = read_png(ia.APPROVED_DIR / f"{PLOT_NAME}.png")
    assert not np.array_equal(moved, approved)  # the shift did change pixels
    comparison = compare_images(moved, approved)
    assert comparison.matches, comparison.problems


@pytest.mark.parametrize(
    "broken",
    [
        pytest.param({"zero": True}, id="data-set-to-zero"),
        pytest.param({"y_label": "force"}, id="axis-label-changed"),
        pytest.param({"y_scale": 1000.0}, id="force-ticks-read-0-1000"),
        pytest.param({"legend": False}, id="legend-hidden"),
        pytest.param({"curves": 1}, id="curve-missing"),
        pytest.param({"shift_px": 8.0}, id="curves-moved-8-px"),
    ],
)
def test_a_broken_plot_fails_the_comparison(qtbot, pinned_app, tmp_path, monkeypatch, broken):
    """Each deliberately broken rendering is refused, with the actual and diff pictures written."""
    monkeypatch.delenv(ia.APPROVE_ENV, raising=False)
    with pytest.raises(AssertionError, match="does not match its approved image") as failure:
        assert_image_approved(render_plot(qtbot, **broken), PLOT_NAME, tmp_path / "failures")
    assert "test_a_broken_plot_fails_the_comparison" in str(failure.value)  # the approval command
    assert (tmp_path / "failures" / f"{PLOT_NAME}.diff.png").is_file()
