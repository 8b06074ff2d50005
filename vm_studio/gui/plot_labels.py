"""One-line labels of the plot panels and the status bar: :class:`ElidedLabel` (a title that shortens
itself with "…") and :class:`BusyLabel` (a fixed-size "computing…" note).

Neither label's text ever changes its size hint beyond its full text, so updating a label never widens
the window or pushes the buttons beside it off the panel.
"""

from __future__ import annotations

from PySide6.QtCore import QSize, Qt
from PySide6.QtGui import QFontMetrics, QPalette
from PySide6.QtWidgets import QLabel, QSizePolicy, QWidget

from vm_studio.gui.theme import severity_colour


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
        if (text, tooltip, error) == (self._full, self._tip, self._error) and self.text():
            return
        self._full, self._tip = text, tooltip
        if error != self._error:
            self._error = error
            self.setStyleSheet(f"color: {severity_colour('error', self.palette()).name()}" if error else "")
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


class BusyLabel(QLabel):
    """A one-line status label ("computing…") of fixed size, in the palette's placeholder colour.

    Its size never follows its text, so changing the text repaints the label only: it never asks the
    window to lay itself out again (which would repaint every plot). Longer text is shortened with "…"
    (full in the tooltip).
    """

    def __init__(self, widest: str = "computing…", parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setForegroundRole(QPalette.ColorRole.PlaceholderText)
        metrics = QFontMetrics(self.font())
        self.setFixedSize(metrics.horizontalAdvance(widest) + 8, metrics.height() + 4)
        self.setAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
        self._full = ""

    def full_text(self) -> str:
        return self._full

    def setText(self, text: str) -> None:
        if text == self._full:
            return
        self._full = text
        shown = QFontMetrics(self.font()).elidedText(text, Qt.TextElideMode.ElideRight, self.width() - 4)
        super().setText(shown)
        self.setToolTip(text if shown != text else "")


__all__ = ["BusyLabel", "ElidedLabel"]
