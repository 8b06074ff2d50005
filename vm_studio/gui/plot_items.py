"""The pieces every plot is drawn with: the curve colours, axes whose tick labels are never SI-prefixed,
curve pens, the :class:`Curve` a plot is given and the :class:`CurveItem` that shows it.

:data:`PALETTE` is colour-blind friendly (Okabe-Ito); its :data:`NEUTRAL` entry is drawn in the
palette's text colour when one is given (black on a light palette).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtGui import QColor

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
    """One curve of a :class:`~vm_studio.gui.plot_panel.PlotPanel`.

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


class CurveItem(pg.PlotDataItem):
    """A curve item that remembers its pen's look, so an unchanged pen is never set again."""

    pen_key: tuple | None = None


__all__ = ["NEUTRAL", "PALETTE", "Curve", "CurveItem", "LiteralUnitsAxis", "curve_pen", "literal_axes"]
