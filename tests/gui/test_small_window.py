"""At 1024 × 700 every view of both editors fits: the window is not larger than asked, and no plot
title, axis label or button overlaps another widget or is cut off."""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

import pytest
from PySide6.QtCore import QPoint, QRect, QSize
from PySide6.QtGui import QFontMetrics
from PySide6.QtWidgets import QAbstractButton, QApplication, QLabel, QWidget

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fiber_fixtures import copy_all, temp_settings

from vm_studio.gui.main_window import MainWindow
from vm_studio.gui.plot_panel import PlotPanel

SIZE = QSize(1024, 700)


@pytest.fixture
def window(qtbot, tmp_path):
    folder = copy_all(tmp_path)
    win = MainWindow(settings=temp_settings(tmp_path))
    win.fiber_editor.show_message_boxes = False
    win.ask_unsaved = lambda docs: "discard"
    qtbot.addWidget(win)
    win.open_initial(folder / "human.yaml", folder / "human_arm.yaml")
    win.resize(SIZE)
    win.show()
    qtbot.waitExposed(win)
    yield win
    win.ask_unsaved = lambda docs: "discard"
    win.fiber_editor.curves.runner.wait()
    win.muscle_editor.force_plots.runner.wait()


def rect_in(widget: QWidget, window: QWidget) -> QRect:
    return QRect(widget.mapTo(window, QPoint(0, 0)), widget.size())


def settle(qtbot, window, wait_ms: int = 300) -> None:
    QApplication.processEvents()
    qtbot.wait(wait_ms)
    QApplication.processEvents()


def shown_plot_panels(window: QWidget) -> list[PlotPanel]:
    return [p for p in window.findChildren(PlotPanel) if p.isVisible() and p.width() > 0]


def text_fits(label: QLabel) -> bool:
    metrics = QFontMetrics(label.font())
    return metrics.horizontalAdvance(label.text()) <= label.contentsRect().width() + 1


def check_layout(window: QWidget, where: str) -> None:
    assert window.size() == SIZE, f"{where}: the window is {window.size()} (its minimum is too large)"
    panels = shown_plot_panels(window)
    assert panels, f"{where}: no plots shown"
    problems: list[str] = []
    window_rect = QRect(QPoint(0, 0), window.size())
    for panel in panels:
        name = f"{where} / {panel.title!r}"
        panel_rect = rect_in(panel, window)
        if not window_rect.contains(panel_rect):
            problems.append(f"{name}: the plot is cut off by the window ({panel_rect})")
        parts: dict[str, QWidget] = {
            "title": panel.title_label,
            "CSV button": panel.csv_button,
            "PNG button": panel.png_button,
            "plot": panel.plot_widget,
        }
        rects = {key: rect_in(w, window) for key, w in parts.items() if w.isVisible()}
        for (a, ra), (b, rb) in itertools.combinations(rects.items(), 2):
            if ra.intersects(rb):
                problems.append(f"{name}: {a} {ra} overlaps {b} {rb}")
        for key, r in rects.items():
            if not panel_rect.contains(r):
                problems.append(f"{name}: {key} {r} sticks out of its plot {panel_rect}")
        if not text_fits(panel.title_label) or (
            panel.title_label.text() != panel.title_label.full_text() and not panel.title_label.toolTip()
        ):
            problems.append(f"{name}: title {panel.title_label.text()!r} does not fit")
        for button in (panel.csv_button, panel.png_button):
            if button.width() < button.sizeHint().width():
                problems.append(f"{name}: button {button.text()!r} is squeezed")
        # axis labels lie inside the plot's visible area (not cut off, not over a neighbour)
        view = panel.plot_widget
        viewport = view.viewport().rect()
        for side in ("left", "bottom", "right"):
            axis = panel.plot_item.getAxis(side)
            if not axis.isVisible() or not axis.label.isVisible():
                continue
            # the text's own box: the label item's rectangle less its (empty) document margin
            margin = int(axis.label.document().documentMargin())
            label_rect = view.mapFromScene(axis.label.sceneBoundingRect()).boundingRect()
            label_rect = label_rect.adjusted(margin, margin, -margin, -margin)
            if not viewport.adjusted(-1, -1, 1, 1).contains(label_rect):
                problems.append(f"{name}: {side} axis label {label_rect} is cut off ({viewport})")
    for a, b in itertools.combinations(panels, 2):
        ra, rb = rect_in(a, window), rect_in(b, window)
        if ra.intersects(rb):
            problems.append(f"{where}: plots {a.title!r} and {b.title!r} overlap")
    # the status bar's file name fits its room and leaves most of the bar to the messages
    path_label = window.path_label
    if not text_fits(path_label) or path_label.width() > 0.45 * SIZE.width():
        problems.append(f"{where}: the status bar's file name {path_label.text()!r} takes too much room")
    # buttons and labels of the editors are not squeezed below their size hint
    for widget in window.findChildren(QAbstractButton):
        if widget.isVisible() and widget.text() and widget.width() < min(widget.sizeHint().width(), 60):
            problems.append(f"{where}: button {widget.text()!r} is squeezed to {widget.width()} px")
    assert not problems, "\n".join(problems)


def test_fibre_type_editor_fits_1024_by_700(qtbot, window):
    window.tabs.setCurrentWidget(window.fiber_editor)
    with qtbot.waitSignal(window.fiber_editor.curves.protocol_drawn, timeout=30000, raising=False):
        window.fiber_editor.curves.redraw()
    settle(qtbot, window)
    check_layout(window, "fibre types")


def test_muscle_editor_fits_1024_by_700(qtbot, window):
    editor = window.muscle_editor
    window.tabs.setCurrentWidget(editor)
    editor.select_muscle(0)
    editor.tabs.setCurrentWidget(editor.pcsa_editor)
    editor.pcsa_editor.redraw_plots()
    settle(qtbot, window)
    check_layout(window, "muscles / motor units")
    for mode in ("fes", "natural_continuous"):  # other titles and axis labels
        editor.set_recruitment_mode(mode)
        editor.pcsa_editor.redraw_plots()
        settle(qtbot, window)
        check_layout(window, f"muscles / motor units ({mode})")
    editor.tabs.setCurrentWidget(editor.force_plots)
    plots = editor.force_plots
    plots.compute_now()
    plots.runner.wait()
    qtbot.waitUntil(lambda: plots.last_result is not None and not plots.runner.is_busy(), timeout=30000)
    settle(qtbot, window)
    check_layout(window, "muscles / force")
