"""CSV and PNG export of a :class:`~vm_studio.gui.plot_panel.PlotPanel`.

The CSV holds one x and one y column per named curve, headed by the curve name and the axis labels with
their units, every value at full precision, written atomically (temporary file, then rename). The PNG is
the plot rendered again at a chosen multiple of the on-screen size (:data:`PNG_SCALES`), so text and
lines stay sharp.
"""

from __future__ import annotations

import csv
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtGui import QColor, QImage
from PySide6.QtWidgets import QFileDialog, QMenu, QMessageBox, QToolButton, QWidget

#: Resolutions offered for PNG export, as multiples of the on-screen size.
PNG_SCALES = (1, 2, 3, 4)


def plot_data_columns(plot_item: pg.PlotItem) -> tuple[list[str], list[np.ndarray]]:
    """The data of every named curve of ``plot_item`` as CSV columns (x and y per curve).

    Column headers carry the axis labels (with units) and the curve name.
    """
    x_label = plot_item.getAxis("bottom").labelText or "x"
    y_label = plot_item.getAxis("left").labelText or "y"
    x_units = plot_item.getAxis("bottom").labelUnits
    y_units = plot_item.getAxis("left").labelUnits
    if x_units:
        x_label = f"{x_label} ({x_units})"
    if y_units:
        y_label = f"{y_label} ({y_units})"
    headers: list[str] = []
    columns: list[np.ndarray] = []
    for n, item in enumerate(plot_item.listDataItems()):
        x, y = item.getData()
        if x is None or y is None:
            continue
        name = item.name() or f"curve {n + 1}"
        headers += [f"{name}: {x_label}", f"{name}: {y_label}"]
        columns += [np.asarray(x, dtype=float), np.asarray(y, dtype=float)]
    return headers, columns


def write_plot_csv(plot_item: pg.PlotItem, path: str | os.PathLike) -> None:
    """Write the data of every curve to ``path`` as CSV (atomically: temp file + rename)."""
    headers, columns = plot_data_columns(plot_item)
    n_rows = max((len(c) for c in columns), default=0)
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(headers)
            for i in range(n_rows):
                writer.writerow([repr(float(c[i])) if i < len(c) else "" for c in columns])
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class PlotExport:
    """The "CSV…" and "PNG…" buttons of a plot panel and what they write (mixed into ``PlotPanel``).

    Uses the panel's ``title``, ``plot_item`` and ``plot_widget``.
    """

    csv_button: QToolButton
    png_button: QToolButton
    png_menu: QMenu

    def _make_export_buttons(self: Any) -> None:
        """Create :attr:`csv_button` and :attr:`png_button` (with its menu of :data:`PNG_SCALES`)."""
        self.csv_button = QToolButton(text="CSV…", toolTip="Export the plotted data as CSV")
        self.png_button = QToolButton(
            text="PNG…", toolTip="Save the plot as a PNG picture (at 1× to 4× the screen resolution)"
        )
        self.png_menu = QMenu(self.png_button)
        for scale in PNG_SCALES:
            action = self.png_menu.addAction(f"{scale}×")
            action.setData(scale)
            action.triggered.connect(lambda _checked=False, k=scale: self._ask_export_png(k))
        self.png_menu.aboutToShow.connect(self._label_png_sizes)
        self.png_button.setMenu(self.png_menu)
        self.png_button.setPopupMode(QToolButton.ToolButtonPopupMode.InstantPopup)
        self.csv_button.clicked.connect(self._ask_export_csv)

    def export_csv(self: Any, path: str | os.PathLike) -> None:
        """Write the plotted data to ``path`` (CSV, one x and y column per curve, units in headers)."""
        write_plot_csv(self.plot_item, path)

    def png_size(self: Any, scale: float = 1.0) -> tuple[int, int]:
        """Pixel size of a PNG export at ``scale`` times the on-screen size."""
        return round(self.plot_widget.width() * scale), round(self.plot_widget.height() * scale)

    def export_png(self: Any, path: str | os.PathLike, scale: float = 1.0) -> None:
        """Save the plot picture to ``path`` (PNG) at ``scale`` times the on-screen size.

        The plot is rendered again at that resolution (not an enlarged screenshot): fonts and lines
        are as sharp as on a screen of that pixel density.
        """
        if not scale > 0:
            raise ValueError(f"the PNG scale must be > 0, got {scale!r}")
        width, height = self.png_size(scale)
        image = QImage(width, height, QImage.Format.Format_ARGB32)
        image.setDevicePixelRatio(scale)
        image.fill(QColor("white"))
        QWidget.render(self.plot_widget, image)
        image.setDevicePixelRatio(1.0)
        if not image.save(str(path), "PNG"):
            raise OSError(f"could not write the picture {path}")

    def _default_name(self: Any, suffix: str) -> str:
        safe = "".join(c if c.isalnum() else "_" for c in self.title).strip("_").lower()
        return f"{safe or 'plot'}{suffix}"

    def _ask_export_csv(self: Any) -> None:
        path, _ = QFileDialog.getSaveFileName(
            self, "Export plot data", self._default_name(".csv"), "CSV (*.csv)"
        )
        if path:
            try:
                self.export_csv(path)
            except OSError as exc:
                QMessageBox.critical(self, "Export failed", f"Could not write {path}:\n{exc}")

    def _label_png_sizes(self: Any) -> None:
        for action in self.png_menu.actions():
            scale = int(action.data())
            width, height = self.png_size(scale)
            screen = " (screen)" if scale == 1 else ""
            action.setText(f"{scale}×{screen}: {width} × {height} px")

    def _ask_export_png(self: Any, scale: float = 1.0) -> None:
        path, _ = QFileDialog.getSaveFileName(
            self, "Save plot picture", self._default_name(".png"), "PNG (*.png)"
        )
        if path:
            try:
                self.export_png(path, scale)
            except OSError as exc:
                QMessageBox.critical(self, "Export failed", str(exc))


__all__ = ["PNG_SCALES", "PlotExport", "plot_data_columns", "write_plot_csv"]
