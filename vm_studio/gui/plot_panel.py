"""A titled pyqtgraph plot with axis units and export of its data (CSV) and picture (PNG).

Every live plot in VM Studio is a :class:`PlotPanel`, so every plot exports the same way. The PNG is
rendered at a chosen multiple of the on-screen size (:data:`PNG_SCALES`), so text and lines stay sharp.
"""

from __future__ import annotations

import csv
import os
import tempfile
from pathlib import Path

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QSize, Qt
from PySide6.QtGui import QColor, QFontMetrics, QImage
from PySide6.QtWidgets import (
    QFileDialog,
    QHBoxLayout,
    QLabel,
    QMenu,
    QMessageBox,
    QSizePolicy,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

pg.setConfigOptions(antialias=True, background="w", foreground="k")

#: Resolutions offered for PNG export, as multiples of the on-screen size.
PNG_SCALES = (1, 2, 3, 4)

#: Colour cycle for curves (colour-blind friendly, Okabe-Ito).
PALETTE = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442", "#000000"]


class LiteralUnitsAxis(pg.AxisItem):
    """An axis whose tick labels are the plotted values times :meth:`setScale`, never SI-prefixed.

    VM Studio's units are model units (F0, L0, f0.5, L0/s) or none at all; an automatic prefix would
    turn 0.9 F0 into "900" (pyqtgraph recomputes the prefix whenever the range or the label changes,
    even after ``enableAutoSIPrefix(False)``). Here the prefix scale is always 1.
    """

    def __init__(self, orientation: str, **kwargs) -> None:
        super().__init__(orientation, **kwargs)
        self.autoSIPrefix = False

    def enableAutoSIPrefix(self, enable: bool = True) -> None:
        self.autoSIPrefix = False
        self.updateAutoSIPrefix()

    def updateAutoSIPrefix(self) -> None:
        self.autoSIPrefixScale = 1.0
        self.labelUnitPrefix = ""
        self._updateLabel()


def literal_axes() -> dict[str, LiteralUnitsAxis]:
    """One :class:`LiteralUnitsAxis` per side, for ``pg.PlotWidget(axisItems=...)``."""
    return {side: LiteralUnitsAxis(side) for side in ("left", "bottom", "right", "top")}


def curve_pen(index: int, width: float = 2.0, style: Qt.PenStyle = Qt.PenStyle.SolidLine) -> pg.mkPen:
    """Pen number ``index`` of the palette."""
    return pg.mkPen(PALETTE[index % len(PALETTE)], width=width, style=style)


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


class ElidedLabel(QLabel):
    """A one-line label (bold by default) that shortens itself with "…" when its room is narrower than
    the text.

    The full text is :meth:`full_text` and, while shortened, the tooltip. The label asks for the room
    of its full text but can shrink to :data:`MIN_WIDTH`, so a title never pushes the buttons beside
    it off the panel or widens the window.
    """

    MIN_WIDTH = 40

    def __init__(
        self,
        text: str = "",
        parent: QWidget | None = None,
        bold: bool = True,
        mode: Qt.TextElideMode = Qt.TextElideMode.ElideRight,
    ) -> None:
        super().__init__(parent)
        self._mode = mode
        font = self.font()
        font.setBold(bold)
        self.setFont(font)
        self.setTextFormat(Qt.TextFormat.PlainText)
        self.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        self._full = ""
        self._tip = ""
        self._error = False
        self.set_full_text(text)

    def full_text(self) -> str:
        return self._full

    def set_full_text(self, text: str, tooltip: str = "", error: bool = False) -> None:
        """Show ``text`` (shortened to fit); ``tooltip`` is added below the full text in the tooltip."""
        self._full, self._tip = text, tooltip
        if error != self._error:
            self._error = error
            self.setStyleSheet("color: #a00000" if error else "")
        self.updateGeometry()
        self._elide()

    def sizeHint(self) -> QSize:
        hint = super().sizeHint()
        return QSize(QFontMetrics(self.font()).horizontalAdvance(self._full) + 4, hint.height())

    def minimumSizeHint(self) -> QSize:
        return QSize(self.MIN_WIDTH, super().minimumSizeHint().height())

    def resizeEvent(self, event) -> None:
        super().resizeEvent(event)
        self._elide()

    def _elide(self) -> None:
        width = max(self.contentsRect().width(), 0)
        shown = QFontMetrics(self.font()).elidedText(self._full, self._mode, width)
        super().setText(shown)
        tips = [t for t in ((self._full if shown != self._full else ""), self._tip) if t]
        self.setToolTip("\n".join(tips))


class QuietLegend(pg.LegendItem):
    """A legend that draws nothing (not even its frame) while it has no entries."""

    def paint(self, p, *args) -> None:
        if self.items:
            super().paint(p, *args)


class PlotPanel(QWidget):
    """A plot with a title row and "CSV" / "PNG" export buttons.

    Parameters
    ----------
    title
        Shown above the plot and used as the default export file name.
    x_label, x_units, y_label, y_units
        Axis labels; units are shown in brackets and written into the CSV headers.
    """

    def __init__(
        self,
        title: str,
        x_label: str,
        x_units: str,
        y_label: str,
        y_units: str,
        parent: QWidget | None = None,
    ) -> None:
        super().__init__(parent)
        self.title = title
        self.plot_widget = pg.PlotWidget(axisItems=literal_axes())
        self.plot_item: pg.PlotItem = self.plot_widget.getPlotItem()
        for side in ("top", "right"):  # present (never SI-prefixed) but shown only on request
            self.plot_item.hideAxis(side)
        self.plot_item.setLabel("bottom", x_label, units=x_units or None)
        self.plot_item.setLabel("left", y_label, units=y_units or None)
        self.plot_item.showGrid(x=True, y=True, alpha=0.25)
        self.legend = QuietLegend(
            offset=(-10, 10),
            labelTextSize="8pt",
            brush=pg.mkBrush(255, 255, 255, 170),  # curves behind the legend stay visible, text readable
            pen=pg.mkPen("#c8c8c8"),
        )
        self.legend.setParentItem(self.plot_item.vb)
        self.plot_item.legend = self.legend  # named curves join it (pyqtgraph's addLegend does the same)
        self.title_label = ElidedLabel(title)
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
        top = QHBoxLayout()
        top.setContentsMargins(2, 0, 2, 0)
        top.addWidget(self.title_label, 1)
        top.addWidget(self.csv_button)
        top.addWidget(self.png_button)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(0)
        layout.addLayout(top)
        layout.addWidget(self.plot_widget, 1)

    def place_legend(self, corner: str) -> None:
        """Put the legend at ``corner`` ("top-left", "top-center", "top-right", "center-left",
        "center-right", "bottom-left", "bottom-center", "bottom-right"), where the curves of this
        plot leave room."""
        if self.legend is None:
            return
        vertical, horizontal = corner.split("-")
        x = {"left": 0.0, "center": 0.5, "right": 1.0}[horizontal]
        y = {"top": 0.0, "center": 0.5, "bottom": 1.0}[vertical]
        offset = ({0.0: 10, 0.5: 0, 1.0: -10}[x], {0.0: 10, 0.5: 0, 1.0: -10}[y])
        self.legend.anchor(itemPos=(x, y), parentPos=(x, y), offset=offset)

    def set_legend_columns(self, columns: int) -> None:
        """Lay the legend entries out in ``columns`` columns (short names side by side keep the legend
        low on a small plot)."""
        if self.legend is not None:
            self.legend.setColumnCount(columns)

    def set_title(self, text: str, tooltip: str = "", error: bool = False) -> None:
        """Show ``text`` as the title (shortened with "…" when the panel is narrow; full in the tooltip)."""
        self.title_label.set_full_text(text, tooltip, error)

    def show_note(self, text: str) -> None:
        """Write ``text`` in the middle of an empty plot (e.g. why it shows nothing); :meth:`clear`
        removes it."""
        self.plot_item.setRange(xRange=(0.0, 1.0), yRange=(0.0, 1.0), padding=0.05)
        note = pg.TextItem(text, color="#444444", anchor=(0.5, 0.5))
        note.setTextWidth(max(self.plot_widget.width() * 0.7, 120))
        note.setPos(0.5, 0.5)
        self.plot_item.addItem(note)

    # -- drawing ---------------------------------------------------------------------------------------
    def clear(self) -> None:
        """Remove every curve (and its legend entry)."""
        self.plot_item.clear()
        if self.legend is not None:
            self.legend.clear()

    def add_curve(self, x, y, name: str, index: int = 0, style: Qt.PenStyle = Qt.PenStyle.SolidLine):
        """Plot one named curve with palette colour ``index``."""
        return self.plot_item.plot(
            np.asarray(x, dtype=float),
            np.asarray(y, dtype=float),
            name=name,
            pen=curve_pen(index, style=style),
        )

    # -- export ----------------------------------------------------------------------------------------
    def export_csv(self, path: str | os.PathLike) -> None:
        """Write the plotted data to ``path`` (CSV, one x and y column per curve, units in headers)."""
        write_plot_csv(self.plot_item, path)

    def png_size(self, scale: float = 1.0) -> tuple[int, int]:
        """Pixel size of a PNG export at ``scale`` times the on-screen size."""
        return round(self.plot_widget.width() * scale), round(self.plot_widget.height() * scale)

    def export_png(self, path: str | os.PathLike, scale: float = 1.0) -> None:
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

    def _default_name(self, suffix: str) -> str:
        safe = "".join(c if c.isalnum() else "_" for c in self.title).strip("_").lower()
        return f"{safe or 'plot'}{suffix}"

    def _ask_export_csv(self) -> None:
        path, _ = QFileDialog.getSaveFileName(
            self, "Export plot data", self._default_name(".csv"), "CSV (*.csv)"
        )
        if path:
            try:
                self.export_csv(path)
            except OSError as exc:
                QMessageBox.critical(self, "Export failed", f"Could not write {path}:\n{exc}")

    def _label_png_sizes(self) -> None:
        for action in self.png_menu.actions():
            scale = int(action.data())
            width, height = self.png_size(scale)
            screen = " (screen)" if scale == 1 else ""
            action.setText(f"{scale}×{screen}: {width} × {height} px")

    def _ask_export_png(self, scale: float = 1.0) -> None:
        path, _ = QFileDialog.getSaveFileName(
            self, "Save plot picture", self._default_name(".png"), "PNG (*.png)"
        )
        if path:
            try:
                self.export_png(path, scale)
            except OSError as exc:
                QMessageBox.critical(self, "Export failed", str(exc))
