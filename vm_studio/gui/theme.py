"""Colours derived from the application palette, so a dark palette gives dark cells and plots.

Table cells (derived, error, warning, group rows) and plots (background, axes, text) take their colours
from :func:`QGuiApplication.palette`: each is the palette's base colour tinted towards a hue (or towards
the text colour), so the text drawn on it keeps the palette's contrast. On the default light palette the
tints are the familiar pale grey, red and yellow.

:data:`CELL_BRUSHES` holds one :class:`QBrush` per cell role; table models return these objects and
call :meth:`CellBrushes.follow_palette` first, which recolours them in place when the palette changed.
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtGui import QBrush, QColor, QGuiApplication, QPalette

#: Hues that tint the base colour, and how strongly (0 = base, 1 = hue).
ERROR_HUE, ERROR_TINT = QColor("#e00000"), 0.28
WARNING_HUE, WARNING_TINT = QColor("#f0b400"), 0.34
GROUP_HUE, GROUP_TINT = QColor("#4a6fa5"), 0.15
#: Derived (read-only) cells: the base moved this far towards the text colour, their text this far back.
DERIVED_TINT, DERIVED_TEXT_TINT = 0.10, 0.30


def blend(a: QColor, b: QColor, t: float) -> QColor:
    """The colour ``t`` of the way from ``a`` to ``b`` (0 <= t <= 1), opaque."""
    return QColor(
        round(a.red() + (b.red() - a.red()) * t),
        round(a.green() + (b.green() - a.green()) * t),
        round(a.blue() + (b.blue() - a.blue()) * t),
    )


def application_palette() -> QPalette:
    """The application palette (Qt's default palette before a QGuiApplication exists)."""
    return QGuiApplication.palette() if QGuiApplication.instance() is not None else QPalette()


def is_dark(palette: QPalette | None = None) -> bool:
    """True when the palette's base (cell and plot background) colour is dark."""
    palette = palette or application_palette()
    return palette.color(QPalette.ColorRole.Base).lightnessF() < 0.5


def base_colour(palette: QPalette | None = None) -> QColor:
    return QColor((palette or application_palette()).color(QPalette.ColorRole.Base))


def text_colour(palette: QPalette | None = None) -> QColor:
    return QColor((palette or application_palette()).color(QPalette.ColorRole.Text))


def derived_background(palette: QPalette | None = None) -> QColor:
    return blend(base_colour(palette), text_colour(palette), DERIVED_TINT)


def derived_text(palette: QPalette | None = None) -> QColor:
    return blend(text_colour(palette), base_colour(palette), DERIVED_TEXT_TINT)


def error_background(palette: QPalette | None = None) -> QColor:
    return blend(base_colour(palette), ERROR_HUE, ERROR_TINT)


def warning_background(palette: QPalette | None = None) -> QColor:
    return blend(base_colour(palette), WARNING_HUE, WARNING_TINT)


def group_background(palette: QPalette | None = None) -> QColor:
    return blend(base_colour(palette), GROUP_HUE, GROUP_TINT)


def severity_colour(severity: str, palette: QPalette | None = None) -> QColor:
    """Text colour of an issue's severity ("error", "warning", "accepted", other) readable on the
    palette's base."""
    text = text_colour(palette)
    if severity == "accepted":
        return derived_text(palette)
    hue = {"error": QColor("#c00020"), "warning": QColor("#a06a00")}.get(severity)
    if hue is None:
        return text
    if is_dark(palette):
        return blend(hue, QColor("white"), 0.45)
    return hue


class CellBrushes:
    """One brush per cell role, recoloured in place from the application palette.

    The brush objects never change identity, so a model may hand them out (and tests may compare
    them); :meth:`follow_palette` is cheap when the palette did not change.
    """

    def __init__(self) -> None:
        self.derived = QBrush(Qt.BrushStyle.SolidPattern)
        self.derived_text = QBrush(Qt.BrushStyle.SolidPattern)
        self.error = QBrush(Qt.BrushStyle.SolidPattern)
        self.warning = QBrush(Qt.BrushStyle.SolidPattern)
        self.group = QBrush(Qt.BrushStyle.SolidPattern)
        self._palette_key: int | None = None

    def follow_palette(self) -> CellBrushes:
        """Recolour the brushes if the application palette changed since the last call; returns self."""
        palette = application_palette()
        key = palette.cacheKey()
        if key != self._palette_key:
            self._palette_key = key
            self.derived.setColor(derived_background(palette))
            self.derived_text.setColor(derived_text(palette))
            self.error.setColor(error_background(palette))
            self.warning.setColor(warning_background(palette))
            self.group.setColor(group_background(palette))
        return self


#: The cell brushes of every table model.
CELL_BRUSHES = CellBrushes()
