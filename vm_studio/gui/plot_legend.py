"""The legend of a :class:`~vm_studio.gui.plot_panel.PlotPanel` and where it sits (:class:`PlotLegend`,
mixed into the panel).

The legend lists the named curves. Whenever the curves or the plot's size change it moves, once the
event loop is idle, to the first of the preferred place, the other corners and the edge centres where it
covers no point of the visible curves (:func:`vm_studio.gui.legend_placement.best_corner`). When it
does not fit inside or every place inside covers some, its entries go to a row under the plot, unless
the plot is too small to give up that row; then the legend stays inside, where it covers least.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QTimer

from vm_studio.gui.legend_placement import CORNERS, MARGIN_PX, best_corner, legend_rect, points_inside

#: The PlotItem layout row under the bottom axis (rows 0-3: title, top axis, view, bottom axis).
_LEGEND_ROW = 4
#: A legend under the plot goes back inside only where this many pixels around it are free as well.
_LEGEND_HYSTERESIS_PX = 6.0


class QuietLegend(pg.LegendItem):
    """A legend that draws nothing (not even its frame) while it has no entries."""

    def paint(self, p, *args) -> None:
        if self.items:
            super().paint(p, *args)


class PlotLegend:
    """The legend of a plot panel, its placement and its entries (mixed into ``PlotPanel``).

    Uses the panel's ``plot_item``.
    """

    plot_item: pg.PlotItem
    legend: QuietLegend
    _below_legend: QuietLegend
    _legend_timer: QTimer
    _legend_preferred: str
    _legend_at: str
    _legend_columns: int
    _placing: bool

    def _make_legend(self: Any) -> None:
        """Create :attr:`legend` (inside the view, top right) and the row under the plot that takes its
        entries when no place inside is free; the legend is placed again whenever the view is resized."""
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

    def legend_entries(self) -> list[tuple[pg.PlotDataItem, str]]:
        """(curve item, legend text) of every legend entry, in order."""
        if self.legend is None:
            return []
        return [(sample.item, label.text) for sample, label in self.legend.items]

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


__all__ = ["PlotLegend", "QuietLegend"]
