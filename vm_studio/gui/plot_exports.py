"""SVG export for :class:`~vm_studio.gui.plot_panel.PlotPanel` plots.

:func:`add_svg_button` puts an "SVG…" button beside a panel's "CSV…" and "PNG…" buttons. The picture is
the plot painted onto Qt's SVG generator (vector text and lines, for papers), written atomically
(temporary file, then rename). pyqtgraph's own SVGExporter cannot parse the path data this Qt version
writes, so it is not used.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from PySide6.QtCore import QPoint, QRect, QSize
from PySide6.QtGui import QPainter
from PySide6.QtWidgets import QBoxLayout, QFileDialog, QLayout, QMessageBox, QToolButton

from vm_studio.gui.plot_panel import PlotPanel


def export_svg(panel: PlotPanel, path: str | os.PathLike) -> None:
    """Save the plot of ``panel`` to ``path`` as SVG."""
    from PySide6.QtSvg import QSvgGenerator

    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".svg")
    os.close(fd)
    try:
        view = panel.plot_widget
        size = QSize(max(view.width(), 1), max(view.height(), 1))
        generator = QSvgGenerator()
        generator.setFileName(tmp)
        generator.setSize(size)
        generator.setViewBox(QRect(QPoint(0, 0), size))
        generator.setTitle(panel.title)
        generator.setDescription("VM Studio plot")
        painter = QPainter(generator)
        try:
            view.render(painter)
        finally:
            painter.end()
        if Path(tmp).stat().st_size == 0:
            raise OSError(f"could not write the picture {path}")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _layout_holding(layout: QLayout | None, widget) -> QBoxLayout | None:
    if layout is None:
        return None
    if isinstance(layout, QBoxLayout) and layout.indexOf(widget) >= 0:
        return layout
    for i in range(layout.count()):
        found = _layout_holding(layout.itemAt(i).layout(), widget)
        if found is not None:
            return found
    return None


def title_row(panel: PlotPanel) -> QBoxLayout:
    """The row of the panel's title and export buttons (widgets can be added to it)."""
    row = _layout_holding(panel.layout(), panel.png_button)
    if row is None:
        raise LookupError(f"the plot {panel.title!r} has no title row")
    return row


def add_svg_button(panel: PlotPanel) -> QToolButton:
    """Add an "SVG…" button after the panel's "PNG…" button (once); returns it."""
    existing = getattr(panel, "svg_button", None)  # PlotPanel has no svg_button until this adds it
    if isinstance(existing, QToolButton):
        return existing
    button = QToolButton(text="SVG…", toolTip="Save the plot as an SVG vector picture")
    button.clicked.connect(lambda: _ask_export_svg(panel))
    row = _layout_holding(panel.layout(), panel.png_button)
    if row is not None:
        row.insertWidget(row.indexOf(panel.png_button) + 1, button)
    else:
        panel.layout().addWidget(button)
    panel.svg_button = button
    return button


def _ask_export_svg(panel: PlotPanel) -> None:
    safe = "".join(c if c.isalnum() else "_" for c in panel.title).strip("_").lower() or "plot"
    path, _ = QFileDialog.getSaveFileName(panel, "Save plot picture", f"{safe}.svg", "SVG (*.svg)")
    if path:
        try:
            export_svg(panel, path)
        except OSError as exc:
            QMessageBox.critical(panel, "Export failed", str(exc))


__all__ = ["add_svg_button", "export_svg", "title_row"]
