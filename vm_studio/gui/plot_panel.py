"""A titled pyqtgraph plot with axis units and export of its data (CSV) and picture (PNG).

Every live plot in VM Studio is a :class:`PlotPanel`, so every plot exports the same way
(:mod:`vm_studio.gui.plot_panel_export`: CSV, and PNG at a multiple of the on-screen size).

Live plots are updated in place: :meth:`PlotPanel.set_curves` gives the existing curve items new data
(``setData``) and keeps the legend entries, creating or removing items only when the number of curves
changes. Background, axes, text and the neutral curve colour follow the widget's palette.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QEvent, Qt, QTimer, Signal
from PySide6.QtGui import QColor, QPalette
from PySide6.QtWidgets import QHBoxLayout, QVBoxLayout, QWidget

from vm_studio.gui.legend_placement import CORNERS, MARGIN_PX, best_corner, legend_rect, points_inside
from vm_studio.gui.plot_labels import BusyLabel, ElidedLabel
from vm_studio.gui.plot_panel_export import PNG_SCALES, PlotExport, plot_data_columns, write_plot_csv
from vm_studio.gui.theme import blend

pg.setConfigOptions(antialias=True, background="w", foreground="k")

#: Colour cycle for curves (colour-blind friendly, Okabe-Ito).
PALETTE = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442", "#000000"]
#: Palette index of the neutral curve colour: drawn in the palette's text colour (black on light).
NEUTRAL = 7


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


def curve_pen(
    index: int,
    width: float = 2.0,
    style: Qt.PenStyle = Qt.PenStyle.SolidLine,
    neutral: QColor | str | None = None,
) -> pg.mkPen:
    """Pen number ``index`` of the palette; the neutral colour is ``neutral`` when given."""
    colour = PALETTE[index % len(PALETTE)]
    if index % len(PALETTE) == NEUTRAL and neutral is not None:
        colour = neutral
    return pg.mkPen(colour, width=width, style=style)


@dataclass(frozen=True, eq=False)
class Curve:
    """One curve of a :class:`PlotPanel`.

    Attributes
    ----------
    x, y
        The data (any sequences of numbers).
    name
        The curve's name (CSV column headers).
    color
        Palette index (:data:`PALETTE`; :data:`NEUTRAL` follows the palette's text colour).
    style
        Line style.
    legend
        Legend text; ``""`` (default) uses ``name``, ``None`` gives the curve no legend entry.
    """

    x: Sequence[float] | np.ndarray
    y: Sequence[float] | np.ndarray
    name: str
    color: int = 0
    style: Qt.PenStyle = Qt.PenStyle.SolidLine
    legend: str | None = ""

    @property
    def legend_text(self) -> str | None:
        return self.name if self.legend == "" else self.legend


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


class CurveItem(pg.PlotDataItem):
    """A curve item that remembers its pen's look, so an unchanged pen is never set again."""

    pen_key: tuple | None = None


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


#: The PlotItem layout row under the bottom axis (rows 0-3: title, top axis, view, bottom axis).
_LEGEND_ROW = 4
#: A legend under the plot goes back inside only where this many pixels around it are free as well.
_LEGEND_HYSTERESIS_PX = 6.0


class QuietLegend(pg.LegendItem):
    """A legend that draws nothing (not even its frame) while it has no entries."""

    def paint(self, p, *args) -> None:
        if self.items:
            super().paint(p, *args)


class PlotPanel(PlotExport, QWidget):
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
        self.legend = QuietLegend(offset=(-10, 10), labelTextSize="8pt")
        self.legend.setParentItem(self.plot_item.vb)
        self.plot_item.legend = self.legend  # named curves join it (pyqtgraph's addLegend does the same)
        self._legend_preferred = "top-right"  # where the legend goes when the curves leave room there
        self._legend_at = "top-right"  # or "below": under the plot, when every place covers a curve
        self._legend_columns = 1
        self._placing = False
        # the legend's entries when no place inside the view is free: a row of the plot's own layout
        # (in the layout only while shown: an empty legend still has a minimum height)
        self._below_legend = QuietLegend(labelTextSize="8pt")
        self._below_legend.setParentItem(self.plot_item)
        self._below_legend.setVisible(False)
        # placed once the curves and the layout have settled (every change asks; one placement runs)
        self._legend_timer = QTimer(self)
        self._legend_timer.setSingleShot(True)
        self._legend_timer.setInterval(0)
        self._legend_timer.timeout.connect(self._place_legend_now)
        self.plot_item.getViewBox().sigResized.connect(self._place_legend_where_free)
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

    def place_legend(self, corner: str) -> None:
        """Prefer ``corner`` ("top-left", "top-center", "top-right", "center-left", "center-right",
        "bottom-left", "bottom-center", "bottom-right") for the legend. Whenever the curves or the
        plot's size change, the legend goes to the first of that corner, the other corners and the edge
        centres where it covers no curve, or, if it covers a curve everywhere, where it covers least
        (:func:`vm_studio.gui.legend_placement.best_corner`)."""
        if corner not in CORNERS:
            raise ValueError(f"unknown legend place {corner!r}; one of {', '.join(CORNERS)}")
        self._legend_preferred = corner
        if self._legend_at != "below":
            self._anchor_legend(corner)
        self._place_legend_where_free()

    def update_legend_place(self) -> None:
        """Place the legend again (after its entries were changed directly, not by :meth:`set_curves`
        or :meth:`add_curve`)."""
        self._place_legend_where_free()

    def legend_place(self) -> str:
        """Where the legend is now: one of the places :meth:`place_legend` names, or "below"."""
        return self._legend_at

    def _anchor_legend(self, corner: str) -> None:
        if self.legend is None:
            return
        vertical, horizontal = corner.split("-")
        x = {"left": 0.0, "center": 0.5, "right": 1.0}[horizontal]
        y = {"top": 0.0, "center": 0.5, "bottom": 1.0}[vertical]
        offset = ({0.0: 10, 0.5: 0, 1.0: -10}[x], {0.0: 10, 0.5: 0, 1.0: -10}[y])
        self.legend.anchor(itemPos=(x, y), parentPos=(x, y), offset=offset)
        self._legend_at = corner

    def _place_legend_where_free(self, *_args: object) -> None:
        """Ask for the legend's placement (:meth:`_place_legend_now`) when the event loop is next idle."""
        if self.legend is not None and not self._placing:
            self._legend_timer.start()

    def _place_legend_now(self) -> None:
        """Move the legend where it covers no point of the visible curves (in pixels of the current
        view), or, if every place inside covers some, under the plot (a row below the x axis), where
        it covers nothing."""
        legend = self.legend
        if legend is None or self._placing:
            return
        if not legend.items:
            if self._legend_at == "below":
                self._legend_inside(self._legend_preferred)
            return
        vb = self.plot_item.getViewBox()
        box = vb.boundingRect()
        width, height = box.width(), box.height()
        (x0, x1), (y0, y1) = vb.viewRange()
        if width <= 1 or height <= 1 or not x1 > x0 or not y1 > y0:
            return
        self._placing = True
        try:
            if self._legend_at == "below":  # the view it would have with the legend back inside
                height += self.plot_item.layout.rowMaximumHeight(_LEGEND_ROW)
            legend.layout.activate()
            size = legend.boundingRect()
            curves = []
            for item in self.plot_item.listDataItems():
                if not item.isVisible():
                    continue
                x, y = item.getData()
                if x is None or y is None or len(x) == 0:
                    continue
                px = (np.asarray(x, dtype=float) - x0) * (width / (x1 - x0))
                py = (y1 - np.asarray(y, dtype=float)) * (height / (y1 - y0))
                curves.append((px, py))
            view = (0.0, 0.0, width, height)
            corner = best_corner(view, (size.width(), size.height()), curves, self._legend_preferred)
            fits = size.width() <= width - 2 * MARGIN_PX and size.height() <= height - 2 * MARGIN_PX
            rect = legend_rect(corner, view, (size.width(), size.height()))
            if self._legend_at == "below":  # back inside only with room to spare (no flip-flop)
                pad = _LEGEND_HYSTERESIS_PX
                rect = (rect[0] - pad, rect[1] - pad, rect[2] + pad, rect[3] + pad)
            if (not fits or points_inside(rect, curves)) and self._room_below(width, height):
                self._legend_below(width)
            else:
                self._legend_inside(corner)
        finally:
            self._placing = False

    def _room_below(self, width: float, height: float) -> bool:
        """Whether the plot, ``height`` pixels high with the legend inside, can give the legend a row
        under it (laid out for ``width``) and keep its y-axis label whole; a small plot keeps the legend
        inside, where it covers least."""
        row = self._fill_below(width)
        label = self.plot_item.getAxis("left").label
        needed = label.boundingRect().width() if label.isVisible() else 0.0  # the rotated text's length
        return height - row >= needed + 4.0

    def _fill_below(self, width: float) -> float:
        """Give the legend under the plot the entries of the one inside, in as many columns as fit in
        ``width`` pixels (one row if they fit); returns its height in pixels."""
        legend, below = self.legend, self._below_legend
        wanted = [(sample.item, label.text) for sample, label in legend.items] if legend is not None else []
        if [(sample.item, label.text) for sample, label in below.items] != wanted:
            below.clear()
            for item, text in wanted:
                below.addItem(item, text)
        columns = max(1, len(wanted))
        below.setColumnCount(columns)
        below.layout.activate()
        while columns > 1 and below.layout.preferredWidth() > width:
            columns -= 1
            below.setColumnCount(columns)
            below.layout.activate()
        return float(below.layout.preferredHeight())

    def _legend_inside(self, corner: str) -> None:
        legend = self.legend
        if legend is None:
            return
        if self._legend_at == "below":
            self.plot_item.layout.removeItem(self._below_legend)
            self.plot_item.layout.setRowMinimumHeight(_LEGEND_ROW, 0)
            self.plot_item.layout.setRowMaximumHeight(_LEGEND_ROW, 0)
            legend.setColumnCount(self._legend_columns)
            legend.setVisible(True)
            self._legend_at = ""
        self._below_legend.clear()  # an empty legend takes no room in the plot's layout
        self._below_legend.setVisible(False)
        if corner != self._legend_at:
            self._anchor_legend(corner)

    def _legend_below(self, width: float) -> None:
        """Show the entries in the row under the plot (a second legend, laid out by the plot) and hide
        the one inside."""
        legend = self.legend
        if legend is None:
            return
        height = self._fill_below(width)
        if self._legend_at != "below":
            self.plot_item.layout.addItem(self._below_legend, _LEGEND_ROW, 1)
        self.plot_item.layout.setRowMinimumHeight(_LEGEND_ROW, height)
        self.plot_item.layout.setRowMaximumHeight(_LEGEND_ROW, height)
        self._below_legend.setVisible(True)
        legend.setVisible(False)
        self._legend_at = "below"

    def set_legend_columns(self, columns: int) -> None:
        """Lay the legend entries out in ``columns`` columns (short names side by side keep the legend
        low on a small plot)."""
        self._legend_columns = columns
        if self.legend is not None and self._legend_at != "below":
            self.legend.setColumnCount(columns)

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

    def legend_entries(self) -> list[tuple[pg.PlotDataItem, str]]:
        """(curve item, legend text) of every legend entry, in order."""
        if self.legend is None:
            return []
        return [(sample.item, label.text) for sample, label in self.legend.items]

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

    def _sync_legend(self, wanted: list[tuple[pg.PlotDataItem, str]], restyled: set[int]) -> bool:
        """Make the legend list ``wanted`` (item, text) in order; True if it changed. The samples of
        the items in ``restyled`` (ids) are redrawn with their new pens."""
        legend = self.legend
        if legend is None:
            return False
        present = legend.items
        if [sample.item for sample, _ in present] == [item for item, _ in wanted]:
            resized = False
            for (sample, label), (_item, text) in zip(present, wanted, strict=True):
                if label.text != text:
                    label.setText(text)
                    resized = True
                if id(sample.item) in restyled:
                    sample.update()  # its line follows the item's pen
            if resized:
                legend.updateSize()
            return resized
        legend.clear()
        for item, text in wanted:
            legend.addItem(item, text)
        return True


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
