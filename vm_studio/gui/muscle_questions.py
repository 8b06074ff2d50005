"""Questions the muscle editor asks the user (spec 3.5 import and link, spec 3.3 distribution, export).

Each question is a module-level ``ask_*`` function returning the answer or None when cancelled; the
editor looks them up here at each call, so tests and scripts answer them by monkeypatching this module.
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QDialog,
    QDialogButtonBox,
    QFileDialog,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QVBoxLayout,
    QWidget,
)

from vm_studio.gui.pcsa_editor import ask_geometric_g
from vm_studio.gui.retarget_dialog import ask_type_mapping


def ask_fiber_db_path(parent: QWidget | None, start_dir: str = "") -> str | None:
    """File name of a fibre-type database to link, or None."""
    path, _ = QFileDialog.getOpenFileName(
        parent, "Link a fibre-type database", start_dir, "VM Studio fibre-type database (*.yaml *.yml)"
    )
    return path or None


def ask_muscle_db_path(parent: QWidget | None, start_dir: str = "") -> str | None:
    """File name of a muscle database to import muscles from, or None."""
    path, _ = QFileDialog.getOpenFileName(
        parent, "Import muscles from", start_dir, "VM Studio muscle database (*.yaml *.yml)"
    )
    return path or None


def ask_import_names(parent: QWidget | None, names: list[str]) -> list[str] | None:
    """Which of ``names`` to import (all checked initially); None if cancelled."""
    dialog = QDialog(parent)
    dialog.setWindowTitle("Import muscles")
    listing = QListWidget()
    for name in names:
        item = QListWidgetItem(name)
        item.setFlags(item.flags() | Qt.ItemFlag.ItemIsUserCheckable)
        item.setCheckState(Qt.CheckState.Checked)
        listing.addItem(item)
    buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
    buttons.accepted.connect(dialog.accept)
    buttons.rejected.connect(dialog.reject)
    layout = QVBoxLayout(dialog)
    layout.addWidget(QLabel("Muscles to import (copied with every value and unit size):"))
    layout.addWidget(listing)
    layout.addWidget(buttons)
    if dialog.exec() != QDialog.DialogCode.Accepted:
        return None
    return [
        listing.item(i).text()
        for i in range(listing.count())
        if listing.item(i).checkState() == Qt.CheckState.Checked
    ]


def ask_geometric(parent: QWidget | None) -> float | None:
    """g for geometric distribution (delegates to the PCSA editor's question)."""
    return ask_geometric_g(parent)


def ask_export_dir(parent: QWidget | None, start_dir: str = "") -> str | None:
    """A new (or empty) folder for an exported block package; its name must be a Python identifier."""
    path, _ = QFileDialog.getSaveFileName(
        parent, "Export blocks as a package folder (its name is the package name)", start_dir, "Folder (*)"
    )
    return path or None


def ask_existing_dir(parent: QWidget | None, title: str, start_dir: str = "") -> str | None:
    """An existing folder (an export to rebuild, or where to write FMUs)."""
    return QFileDialog.getExistingDirectory(parent, title, start_dir) or None


__all__ = [
    "ask_existing_dir",
    "ask_export_dir",
    "ask_fiber_db_path",
    "ask_geometric",
    "ask_import_names",
    "ask_muscle_db_path",
    "ask_type_mapping",
]
