"""A titled pyqtgraph plot with axis units and export of its data (CSV) and picture (PNG).

Every live plot in VM Studio is a :class:`PlotPanel`, so every plot exports the same way
(:mod:`vm_studio.gui.plot_panel_export`: CSV, and PNG at a multiple of the on-screen size) and places
its legend the same way (:mod:`vm_studio.gui.plot_legend`). Its curves are drawn with the pieces of
:mod:`vm_studio.gui.plot_items` (palette, never SI-prefixed axes, :class:`Curve`); every name of those
modules that plots use is importable from here as well.

Live plots are updated in place: :meth:`PlotPanel.set_curves` gives the existing curve items new data
(``setData``) and keeps the legend entries, creating or removing items only when the number of curves
changes. Background, axes, text and the neutral curve colour follow the widget's palette.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QEvent, Qt, Signal
from PySide6.QtGui import QColor, QPalette
from PySide6.QtWidgets import QHBoxLayout, QVBoxLayout, QWidget

from vm_studio.gui.plot_items import NEUTRAL as NEUTRAL
from vm_studio.gui.plot_items import PALETTE as PALETTE
from vm_studio.gui.plot_items import Curve as Curve
from vm_studio.gui.plot_items import CurveItem as CurveItem
from vm_studio.gui.plot_items import LiteralUnitsAxis as LiteralUnitsAxis
from vm_studio.gui.plot_items import curve_pen as curve_pen
from vm_studio.gui.plot_items import literal_axes as literal_axes
from vm_studio.gui.plot_labels import BusyLabel as BusyLabel
from vm_studio.gui.plot_labels import ElidedLabel as ElidedLabel
from vm_studio.gui.plot_legend import PlotLegend
from vm_studio.gui.plot_legend import QuietLegend as QuietLegend
from vm_studio.gui.plot_panel_export import PNG_SCALES as PNG_SCALES
from vm_studio.gui.plot_panel_export import PlotExport
from vm_studio.gui.plot_panel_export import plot_data_columns as plot_data_columns
from vm_studio.gui.plot_panel_export import write_plot_csv as write_plot_csv
from vm_studio.gui.theme import blend

pg.setConfigOptions(antialias=True, background="w", foreground="k")


def _same_data(item: pg.PlotDataItem, x: np.ndarray, y: np.ndarray) -> bool:
    """True if ``item`` already shows exactly ``x``, ``y``."""
    old_x, old_y = item.getOriginalDataset()
    if old_x is None or old_y is None:
        return len(x) == 0 and len(y) == 0
    return (
        old_x.shape == x.shape
        and old_y.shape == y.shape
        and np.array_equal(old_x, x, equal_nan=True)
        and np.array_equal(old_y, y, equal_nan=True)
    )


def would_be_seen(widget: QWidget) -> bool:
    """True if ``widget`` is visible, or will be once its window is shown.

    False for a widget hidden inside its window: on a tab that is not current, or hidden itself or
    by a hidden parent. Live plots compute only when this is True and catch up in their
    ``showEvent``.
    """
    if widget.isVisible():
        return True
    window = widget.window()
    if window.isVisible():
        return False
    return widget is window or widget.isVisibleTo(window)


class PlotPanel(PlotExport, PlotLegend, QWidget):
    """A plot with a title row and "CSV" / "PNG" export buttons.

    Parameters
    ----------
    title
        Shown above the plot and used as the default export file name.
    x_label, x_units, y_label, y_units
        Axis labels; units are shown in brackets and written into the CSV headers.

    Signals
    -------
    curves_set()
        :meth:`set_curves` gave the plot new curves (they are painted at the next repaint).
    """

    curves_set = Signal()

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
        self._make_legend()
        self.title_label = ElidedLabel(title)
        self._make_export_buttons()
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
        self._notes: list[pg.TextItem] = []
        self._palette_key: int | None = None
        self._text_colour = QColor("black")
        self.follow_palette()

    # -- palette ---------------------------------------------------------------------------------------
    def changeEvent(self, event: QEvent) -> None:
        super().changeEvent(event)
        if event.type() in (QEvent.Type.PaletteChange, QEvent.Type.ApplicationPaletteChange):
            self.follow_palette()

    def colours(self) -> dict[str, QColor]:
        """The plot's colours from the widget palette: background, text (axes, labels, the neutral
        curve), legend frame and note text."""
        palette = self.palette()
        base = QColor(palette.color(QPalette.ColorRole.Base))
        text = QColor(palette.color(QPalette.ColorRole.Text))
        return {
            "background": base,
            "text": text,
            "frame": blend(base, text, 0.22),
            "note": blend(text, base, 0.25),
        }

    def follow_palette(self) -> None:
        """Colour background, axes, labels, legend and the neutral curves from the widget palette."""
        key = self.palette().cacheKey()
        if key == self._palette_key:
            return
        self._palette_key = key
        colours = self.colours()
        base, text = colours["background"], colours["text"]
        self._text_colour = text
        self.plot_widget.setBackground(base)
        for side in ("left", "bottom", "right", "top"):
            axis = self.plot_item.getAxis(side)
            axis.setPen(text)
            axis.setTextPen(text)
        legend_brush = QColor(base)
        legend_brush.setAlpha(170)  # curves behind the legend stay visible, its text readable
        self.legend.setBrush(legend_brush)
        self.legend.setPen(colours["frame"])
        self.legend.setLabelTextColor(text)
        self._below_legend.setLabelTextColor(text)
        for note in self._notes:
            note.setColor(colours["note"])
        for item in self.plot_item.listDataItems():
            if isinstance(item, CurveItem) and item.pen_key is not None:
                color, style, _neutral = item.pen_key
                self._set_pen(item, color, style)

    def _set_pen(self, item: CurveItem, color: int, style: Qt.PenStyle) -> bool:
        """Give ``item`` the pen of palette colour ``color`` and ``style``; True if the pen changed."""
        text = self._text_colour.name() if color % len(PALETTE) == NEUTRAL else None
        key = (color, style, text)
        if item.pen_key == key:
            return False
        item.setPen(curve_pen(color, style=style, neutral=text))
        item.pen_key = key
        return True

    def set_title(self, text: str, tooltip: str = "", error: bool = False) -> None:
        """Show ``text`` as the title (shortened with "…" when the panel is narrow; full in the tooltip)."""
        self.title_label.set_full_text(text, tooltip, error)

    def show_note(self, text: str) -> None:
        """Write ``text`` in the middle of an empty plot (e.g. why it shows nothing), replacing any
        earlier note; :meth:`clear` and :meth:`set_curves` with curves remove it."""
        if [note.toPlainText() for note in self._notes] == [text]:
            return
        self._remove_notes()
        self.plot_item.setRange(xRange=(0.0, 1.0), yRange=(0.0, 1.0), padding=0.05)
        note = pg.TextItem(text, color=self.colours()["note"], anchor=(0.5, 0.5))
        note.setTextWidth(max(self.plot_widget.width() * 0.7, 120))
        note.setPos(0.5, 0.5)
        self.plot_item.addItem(note)
        self._notes.append(note)

    def _remove_notes(self) -> None:
        if self._notes:
            for note in self._notes:
                self.plot_item.removeItem(note)
            self._notes = []
            self.plot_item.enableAutoRange()  # a note fixed the range to the unit square

    # -- drawing ---------------------------------------------------------------------------------------
    def clear(self) -> None:
        """Remove every curve (and its legend entry) and any note."""
        self._remove_notes()
        self.plot_item.clear()
        if self.legend is not None:
            self.legend.clear()
            self._legend_inside(self._legend_preferred)

    def add_curve(self, x, y, name: str, index: int = 0, style: Qt.PenStyle = Qt.PenStyle.SolidLine):
        """Add one named curve with palette colour ``index`` (it joins the legend)."""
        item = CurveItem()
        self._set_pen(item, index, style)
        item.setData(np.asarray(x, dtype=float), np.asarray(y, dtype=float), name=name)
        self.plot_item.addItem(item)
        self.plot_item.getViewBox().prepareForPaint()  # the new auto range, then the legend's place
        self._place_legend_where_free()
        return item

    def curve_items(self) -> list[pg.PlotDataItem]:
        """The curve items, in drawing order."""
        return list(self.plot_item.listDataItems())

    def set_curves(self, curves: Sequence[Curve]) -> list[pg.PlotDataItem]:
        """Show exactly ``curves``, updating the existing items in place.

        The n-th curve goes to the n-th existing item: ``setData`` when its data or name changed, its
        pen only when its colour or style changed (an unchanged curve is not touched, so it costs no
        repaint); items are created or removed only when the number of curves changes. Legend entries
        are kept and relabelled; the legend is rebuilt only when which items it lists changes. A note
        is removed when there are curves to show. Emits :attr:`curves_set` if anything changed.
        Returns the items, in order.
        """
        changed = bool(curves and self._notes)
        if curves:
            self._remove_notes()
        items = self.curve_items()
        for item in items[len(curves) :]:
            self.plot_item.removeItem(item)  # also leaves the legend
            changed = True
        items = items[: len(curves)]
        while len(items) < len(curves):
            item = CurveItem()
            self.plot_item.addItem(item)  # unnamed: joins no legend; set_curves names it below
            items.append(item)
        restyled = set()
        for item, curve in zip(items, curves, strict=True):
            if not isinstance(item, CurveItem):
                item.setPen(curve_pen(curve.color, style=curve.style))
                restyled.add(id(item))
            elif self._set_pen(item, curve.color, curve.style):
                restyled.add(id(item))
            x, y = np.asarray(curve.x, dtype=float), np.asarray(curve.y, dtype=float)
            if item.name() != curve.name or not _same_data(item, x, y):
                item.setData(x, y, name=curve.name)
                changed = True
        wanted = [(item, c.legend_text) for item, c in zip(items, curves, strict=True) if c.legend_text]
        changed |= self._sync_legend(wanted, restyled) or bool(restyled)
        if changed:
            # apply the new auto range now: the axes take their new ticks before the next paint, which
            # is then the only one (deferred to the paint, the range change would ask for a second)
            self.plot_item.getViewBox().prepareForPaint()
            self._place_legend_where_free()
            self.curves_set.emit()
        return items


__all__ = [
    "NEUTRAL",
    "PALETTE",
    "PNG_SCALES",
    "BusyLabel",
    "Curve",
    "CurveItem",
    "ElidedLabel",
    "LiteralUnitsAxis",
    "PlotPanel",
    "QuietLegend",
    "curve_pen",
    "literal_axes",
    "plot_data_columns",
    "would_be_seen",
    "write_plot_csv",
]
