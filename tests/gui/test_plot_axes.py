"""Axis tick labels of every plot: unitless and model-unit axes never get an automatic SI prefix, so
0.9 F0 reads 0.9 after any number of recomputations, not 900."""

from __future__ import annotations

import shutil
from pathlib import Path

import pyqtgraph as pg
import pytest
from PySide6.QtGui import QImage, QPainter

from vm_studio.gui.document import MuscleDocument
from vm_studio.gui.muscle_editor import MuscleEditor

DATABASES = Path(__file__).resolve().parents[2] / "databases"


def drawn_tick_labels(axis: pg.AxisItem) -> list[str]:
    """The tick label texts the axis paints now (pyqtgraph's own draw specification)."""
    image = QImage(10, 10, QImage.Format.Format_ARGB32)
    painter = QPainter(image)
    try:
        specs = axis.generateDrawSpecs(painter)
    finally:
        painter.end()
    if specs is None:
        return []
    _axis_spec, _tick_specs, text_specs = specs
    return [text for _rect, _flags, text in text_specs]


def numbers(labels: list[str]) -> list[float]:
    return [float(t.replace("−", "-")) for t in labels if t.strip()]


def plot_axes(panel) -> list[pg.AxisItem]:
    item = panel.plot_item
    return [item.getAxis(name) for name in ("left", "bottom", "right") if item.getAxis(name).isVisible()]


@pytest.fixture
def editor(qtbot, tmp_path: Path) -> MuscleEditor:
    for name in ("human.yaml", "human_arm.yaml"):
        shutil.copy(DATABASES / name, tmp_path / name)
    widget = MuscleEditor(MuscleDocument.open(tmp_path / "human_arm.yaml"))
    qtbot.addWidget(widget)
    widget.resize(1400, 900)
    widget.show()
    widget.tabs.setCurrentWidget(widget.force_plots)
    return widget


def wait_result(qtbot, plots, previous=None):
    plots.runner.wait()
    qtbot.waitUntil(
        lambda: (
            plots.last_result is not None and plots.last_result is not previous and not plots.runner.is_busy()
        ),
        timeout=20000,
    )
    return plots.last_result


def test_force_f0_axis_reads_f0_after_edits(editor: MuscleEditor, qtbot) -> None:
    plots = editor.force_plots
    editor.select_muscle(0)
    plots.compute_now()
    result = wait_result(qtbot, plots)
    db = editor.document.db
    for mass in (db.muscles[0].mass_g * 1.5, db.muscles[0].mass_g * 0.5):
        editor.set_cell(0, "mass_g", repr(mass))  # an edit: a recompute and a redraw
        result = wait_result(qtbot, plots, result)
    editor.set_recruitment_mode("natural_continuous")  # a mode change: another redraw
    result = wait_result(qtbot, plots, result)
    for panel in (plots.ramp_plot, plots.time_plot, plots.length_plot):
        right = panel.plot_item.getAxis("right")
        values = numbers(drawn_tick_labels(right))
        assert values, f"{panel.title}: no tick labels on the F0 axis"
        # the tetanus peaks near 0.95 F0; the length plot reaches a little more with passive force
        assert max(values) <= 3.0, f"{panel.title}: F0 axis reads {values} (SI prefix applied)"
        assert right.labelString().find("(F0)") >= 0
        left = panel.plot_item.getAxis("left")
        newtons = numbers(drawn_tick_labels(left))
        assert max(newtons) > 10 * max(values), f"{panel.title}: N axis reads {newtons}"


def test_no_axis_of_any_plot_rescales_its_ticks(editor: MuscleEditor, qtbot) -> None:
    from vm_studio.gui.plot_panel import PlotPanel

    plots = editor.force_plots
    editor.select_muscle(0)
    plots.compute_now()
    result = wait_result(qtbot, plots)
    editor.set_cell(0, "mass_g", repr(editor.document.db.muscles[0].mass_g * 2))
    wait_result(qtbot, plots, result)
    editor.tabs.setCurrentWidget(editor.pcsa_editor)
    editor.pcsa_editor.redraw_plots()
    panels = editor.findChildren(PlotPanel)
    assert len(panels) >= 5
    for panel in panels:
        # only the force plots show a right (F0) axis; no plot shows a top axis
        assert not panel.plot_item.getAxis("top").isVisible()
        assert panel.plot_item.getAxis("right").isVisible() == (panel.parentWidget() is plots)
        for axis in plot_axes(panel):
            # a drawn tick label is value * scale: no hidden prefix factor on top of the axis scale
            assert axis.autoSIPrefixScale == 1.0, f"{panel.title} {axis.orientation}"
            assert axis.labelUnitPrefix == "", f"{panel.title} {axis.orientation}"
