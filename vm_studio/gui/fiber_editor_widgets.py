"""Widgets and clipboard data of the fibre-type editor (BuildFiberTypes, spec 1.4 and 2).

The sheet view, the import dialog, the focus-out hook of the comments box, and the clipboard data that
carries whole fibre types with every coefficient between two open databases (STYLE.md habit 7; the
text itself is :mod:`vm_studio.model.storage`'s clipboard format).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from PySide6.QtCore import QEvent, QMimeData, QObject, Qt
from PySide6.QtWidgets import (
    QAbstractItemView,
    QDialog,
    QDialogButtonBox,
    QHeaderView,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QTableView,
    QVBoxLayout,
    QWidget,
)

from vm_studio.model import storage
from vm_studio.model.errors import VMFileError
from vm_studio.model.fibertypes import FiberType

#: Clipboard format carrying whole fibre types with every coefficient (STYLE.md habit 7).
FIBER_TYPES_MIME = "application/x-vm-studio-fiber-types"
#: Text that marks VM Studio clipboard content pasted as plain text.
CLIPBOARD_MARKER = storage.CLIPBOARD_FORMAT


def fiber_types_to_mime(types: Sequence[FiberType], sarcomere_length_um: float, tsv: str) -> QMimeData:
    """Clipboard data: the VM Studio clipboard text (every value, storage format) and tab-separated text."""
    mime = QMimeData()
    payload = storage.dumps_fiber_types(types, sarcomere_length_um)
    mime.setData(FIBER_TYPES_MIME, payload.encode("utf-8"))
    mime.setText(tsv or payload)
    return mime


def fiber_types_from_mime(mime: QMimeData | None) -> tuple[list[FiberType], float | None] | None:
    """Fibre types (and their source sarcomere length) from clipboard data, or None.

    Accepts the VM Studio format, also as plain text (pasted from a text editor or another program).
    """
    if mime is None:
        return None
    if mime.hasFormat(FIBER_TYPES_MIME):
        text = bytes(mime.data(FIBER_TYPES_MIME)).decode("utf-8")
    elif mime.hasText() and CLIPBOARD_MARKER in mime.text():
        text = mime.text()
    else:
        return None
    try:
        content = storage.loads_clipboard(text)
    except VMFileError:
        return None
    if content.kind != "fiber_types":
        return None
    return list(content.items), content.sarcomere_length_um


class FocusOutFilter(QObject):
    """Calls ``callback`` when the watched widget loses the keyboard focus."""

    def __init__(self, callback: Callable[[], None], parent: QObject) -> None:
        super().__init__(parent)
        self.callback = callback

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:
        if event.type() == QEvent.Type.FocusOut:
            self.callback()
        return False


class SheetView(QTableView):
    """A spreadsheet-like view: select cells or whole columns, type to edit, Enter moves down."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.setEditTriggers(
            QAbstractItemView.EditTrigger.DoubleClicked
            | QAbstractItemView.EditTrigger.EditKeyPressed
            | QAbstractItemView.EditTrigger.AnyKeyPressed
        )
        self.setAlternatingRowColors(False)
        self.setWordWrap(False)
        self.horizontalHeader().setDefaultSectionSize(118)
        self.horizontalHeader().setMinimumSectionSize(80)
        self.verticalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Fixed)
        self.verticalHeader().setDefaultSectionSize(24)
        self.verticalHeader().setMinimumWidth(150)


class ImportTypesDialog(QDialog):
    """Pick the fibre types to import from another database (all checked by default)."""

    def __init__(self, source_name: str, names: Sequence[str], parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle(f"Import fibre types from {source_name}")
        layout = QVBoxLayout(self)
        layout.addWidget(QLabel("Fibre types to import (with all their coefficients):"))
        self.list = QListWidget()
        for name in names:
            item = QListWidgetItem(name)
            item.setFlags(item.flags() | Qt.ItemFlag.ItemIsUserCheckable)
            item.setCheckState(Qt.CheckState.Checked)
            self.list.addItem(item)
        layout.addWidget(self.list)
        buttons = QDialogButtonBox(
            QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel
        )
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        layout.addWidget(buttons)

    def checked_names(self) -> list[str]:
        return [
            self.list.item(i).text()
            for i in range(self.list.count())
            if self.list.item(i).checkState() == Qt.CheckState.Checked
        ]


__all__ = [
    "CLIPBOARD_MARKER",
    "FIBER_TYPES_MIME",
    "FocusOutFilter",
    "ImportTypesDialog",
    "SheetView",
    "fiber_types_from_mime",
    "fiber_types_to_mime",
]
