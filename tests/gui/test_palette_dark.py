"""A dark palette gives dark derived cells, issue cells, group rows and plots (colours derived from the
palette), and the light palette keeps the familiar pale ones."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest
from PySide6.QtCore import Qt
from PySide6.QtGui import QColor, QPalette
from PySide6.QtWidgets import QApplication

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fiber_fixtures import copy_db, make_editor

from vm_studio.gui.document import MuscleDocument
from vm_studio.gui.muscle_editor import MuscleEditor
from vm_studio.gui.plot_panel import PlotPanel

DATABASES = Path(__file__).resolve().parents[2] / "databases"


def dark_palette() -> QPalette:
    palette = QPalette(QColor("#353535"))  # a dark window colour; Qt derives the rest
    for role, colour in (
        (QPalette.ColorRole.Window, "#353535"),
        (QPalette.ColorRole.Base, "#252525"),
        (QPalette.ColorRole.AlternateBase, "#2d2d2d"),
        (QPalette.ColorRole.Text, "#e8e8e8"),
        (QPalette.ColorRole.WindowText, "#e8e8e8"),
        (QPalette.ColorRole.Button, "#353535"),
        (QPalette.ColorRole.ButtonText, "#e8e8e8"),
    ):
        palette.setColor(role, QColor(colour))
    return palette


@pytest.fixture
def dark(qapp):
    original = QPalette(qapp.palette())
    qapp.setPalette(dark_palette())
    yield
    qapp.setPalette(original)


def lightness(brush_or_colour) -> float:
    colour = brush_or_colour.color() if hasattr(brush_or_colour, "color") else brush_or_colour
    return QColor(colour).lightnessF()


def open_muscles(qtbot, tmp_path: Path) -> MuscleEditor:
    for name in ("human.yaml", "human_arm.yaml"):
        shutil.copy(DATABASES / name, tmp_path / name)
    editor = MuscleEditor(MuscleDocument.open(tmp_path / "human_arm.yaml"))
    qtbot.addWidget(editor)
    editor.resize(1400, 900)
    editor.show()
    editor.select_muscle(0)
    return editor


def cell(editor: MuscleEditor, row: int, key: str, role: Qt.ItemDataRole):
    return editor.table_model.data(editor.index_of(row, key), role)


def assert_dark_plot(panel: PlotPanel) -> None:
    background = panel.plot_widget.backgroundBrush().color()
    assert lightness(background) < 0.3, f"{panel.title}: background {background.name()}"
    axis = panel.plot_item.getAxis("left")
    assert lightness(axis.textPen().color()) > 0.7, f"{panel.title}: axis text"
    assert lightness(axis.pen().color()) > 0.7, f"{panel.title}: axis line"
    assert lightness(panel.legend.opts["labelTextColor"]) > 0.7, f"{panel.title}: legend text"


def test_dark_palette_gives_dark_cells_and_plots(qtbot, tmp_path: Path, dark) -> None:
    editor = open_muscles(qtbot, tmp_path)
    background = cell(editor, 0, "pcsa_cm2", Qt.ItemDataRole.BackgroundRole)
    text = cell(editor, 0, "pcsa_cm2", Qt.ItemDataRole.ForegroundRole)
    assert lightness(background) < 0.35, background.color().name()  # a derived (greyed) cell
    assert lightness(text) > 0.55, text.color().name()
    assert lightness(text) - lightness(background) > 0.3  # readable
    assert editor.set_cell(0, "ur", "0.99")  # outside the physiological range: a warning cell
    warning = cell(editor, 0, "ur", Qt.ItemDataRole.BackgroundRole)
    assert warning is not None and lightness(warning) < 0.4, warning.color().name()
    pcsa = editor.pcsa_editor.model
    derived = pcsa.data(pcsa.index(2, 1), Qt.ItemDataRole.BackgroundRole)  # a threshold: derived
    assert lightness(derived) < 0.35
    for panel in editor.findChildren(PlotPanel):
        assert_dark_plot(panel)
    # the neutral curve colour follows the palette (black would vanish on a dark plot)
    plot = editor.pcsa_editor.activation_plot.plot_item

    def identity():
        return [c for c in plot.listDataItems() if c.name() == "identity"]

    qtbot.waitUntil(lambda: bool(identity()), timeout=5000)
    assert lightness(identity()[0].opts["pen"].color()) > 0.7


def test_fibre_editor_group_rows_and_plots_follow_the_palette(qtbot, tmp_path: Path, dark) -> None:
    editor = make_editor(qtbot, copy_db(tmp_path, "human.yaml"))
    model = editor.coefficient_model
    group = next(r for r in range(model.rowCount()) if model.rows[r].is_group)
    brush = model.data(model.index(group, 0), Qt.ItemDataRole.BackgroundRole)
    assert lightness(brush) < 0.35, brush.color().name()
    for panel in editor.curves.plots:
        assert_dark_plot(panel)
    editor.curves.wait()


def test_switching_palettes_recolours_open_plots(qtbot, tmp_path: Path, qapp) -> None:
    editor = open_muscles(qtbot, tmp_path)
    panel = editor.pcsa_editor.envelope_plot
    assert lightness(panel.plot_widget.backgroundBrush().color()) > 0.9  # light palette: white plots
    light_derived = cell(editor, 0, "pcsa_cm2", Qt.ItemDataRole.BackgroundRole).color()
    assert 0.8 < lightness(light_derived) < 0.95  # pale grey
    original = QPalette(qapp.palette())
    try:
        qapp.setPalette(dark_palette())
        QApplication.processEvents()
        assert_dark_plot(panel)
        assert lightness(cell(editor, 0, "pcsa_cm2", Qt.ItemDataRole.BackgroundRole)) < 0.35
    finally:
        qapp.setPalette(original)
        QApplication.processEvents()
    assert lightness(panel.plot_widget.backgroundBrush().color()) > 0.9
