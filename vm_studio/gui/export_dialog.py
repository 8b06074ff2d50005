"""The export dialog: which muscles, which format, which folder, and what was written.

Every muscle of the database is listed with a check box (all checked when the dialog opens). The format
is a standalone Python block package (:func:`vm_studio.export.package.export_blocks`; an existing
VM Studio export is rebuilt in place with :func:`~vm_studio.export.package.update_export` after asking)
or one FMI 2.0 co-simulation FMU per muscle (:func:`vm_studio.export.fmu.export_fmus`, offered only when
``pythonfmu`` is importable; existing FMUs of these muscles are replaced only after asking). After an
export the dialog lists every path written; a refusal is shown in the dialog and writes nothing. The
export runs off the GUI thread (the dialog is window-modal, so the database cannot change meanwhile).

Questions go through :attr:`ExportDialog.ask_replace` and :attr:`ExportDialog.ask_folder` (replaceable
callables) so tests drive the dialog without modal boxes.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QApplication,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QListWidget,
    QListWidgetItem,
    QMessageBox,
    QPlainTextEdit,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from vm_studio.gui.worker import LatestJobRunner

PYTHON_PACKAGE = "package"
FMU = "fmu"
FORMAT_LABELS = {PYTHON_PACKAGE: "Python block package", FMU: "FMU (FMI 2.0 co-simulation), one per muscle"}


def fmu_available() -> bool:
    """True when FMUs can be built (the optional ``pythonfmu`` package is importable)."""
    try:
        return importlib.util.find_spec("pythonfmu") is not None
    except (ImportError, ValueError):
        return False


@dataclass
class ExportOutcome:
    """What one export wrote: ``paths`` (files and folders), a one-line ``summary`` and ``warnings``."""

    ok: bool
    summary: str
    paths: list[Path] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    def text(self) -> str:
        lines = [self.summary]
        if self.paths:
            lines += ["", "Written:"] + [f"  {p}" for p in self.paths]
        if self.warnings:
            lines += ["", "Warnings:"] + [f"  {w}" for w in self.warnings]
        return "\n".join(lines)


def _refusal(what: str, exc: Exception) -> ExportOutcome:
    # only ExportError has problems; the OSError, ValueError and ImportError that reach here have none
    problems = [str(p) for p in (getattr(exc, "problems", None) or [])]
    detail = [p for p in problems[:10] if p not in str(exc)]
    summary = f"{what} refused, nothing written: {exc}"
    return ExportOutcome(False, summary, warnings=detail)


def export_package(db: Any, folder: str | Path, names: Sequence[str], rebuild: bool = False) -> ExportOutcome:
    """Export ``names`` of ``db`` as a Python block package in ``folder`` (or rebuild it in place)."""
    from vm_studio.export import ExportError, export_blocks, update_export

    folder = Path(folder)
    what = "Rebuild" if rebuild else "Export"
    try:
        report = (update_export if rebuild else export_blocks)(db, folder, list(names))
    except (ExportError, OSError, ValueError) as exc:
        return _refusal(what, exc)
    root = Path(report.output_dir or folder)
    changed = [*report.added, *report.replaced]
    paths = [root] + [root / f"{report.modules[n]}.py" for n in changed if n in report.modules]
    if rebuild:
        summary = (
            f"Rebuilt {root}: added {len(report.added)}, replaced {len(report.replaced)}, "
            f"unchanged {len(report.unchanged)}, left alone {len(report.left_alone)}"
        )
    else:
        summary = f"Exported {len(changed)} block(s) as the package {root.name} in {root.parent}"
    return ExportOutcome(True, summary, paths, list(report.warnings))


def export_fmu_files(db: Any, folder: str | Path, names: Sequence[str], replace: bool) -> ExportOutcome:
    """Write one FMU per muscle of ``names`` into ``folder`` (existing ones only with ``replace``)."""
    from vm_studio.export import ExportError

    try:
        from vm_studio.export.fmu import export_fmus
    except ImportError as exc:
        return ExportOutcome(False, f"FMU export is not available: {exc}")
    try:
        written = export_fmus(db, folder, list(names), replace=replace)
    except (ExportError, OSError, ValueError, ImportError) as exc:
        return _refusal("FMU export", exc)
    paths = [Path(p) for p in written]
    return ExportOutcome(True, f"Wrote {len(paths)} FMU(s) to {Path(folder)}", paths)


def existing_fmus(folder: str | Path, names: Sequence[str]) -> list[Path]:
    """The FMU files of ``names`` that exist in ``folder`` already."""
    from vm_studio.export.naming import module_name

    return [
        Path(folder) / f"{module_name(n)}.fmu"
        for n in names
        if (Path(folder) / f"{module_name(n)}.fmu").exists()
    ]


def _qt_ask_replace(parent: QWidget, title: str, message: str) -> bool:
    answer = QMessageBox.question(
        parent,
        title,
        message,
        QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.No,
        QMessageBox.StandardButton.No,
    )
    return answer == QMessageBox.StandardButton.Yes


class ExportDialog(QDialog):
    """Choose muscles, format and folder; export; show what was written.

    Signals
    -------
    exported(object)
        The :class:`ExportOutcome` of each export attempt (successful or refused).
    """

    exported = Signal(object)

    def __init__(
        self,
        db: Any,
        start_dir: str = "",
        fmt: str = PYTHON_PACKAGE,
        preselected: Sequence[str] | None = None,
        parent: QWidget | None = None,
    ) -> None:
        super().__init__(parent)
        self.setWindowTitle("Export muscles")
        self.db = db
        self.last_outcome: ExportOutcome | None = None
        self.ask_replace: Callable[[str, str], bool] = lambda title, msg: _qt_ask_replace(self, title, msg)
        self.ask_folder: Callable[[str, str], str | None] = self._qt_ask_folder

        self.muscle_list = QListWidget()
        chosen = set(preselected) if preselected is not None else None
        for muscle in db.muscles:
            item = QListWidgetItem(muscle.name)
            item.setFlags(item.flags() | Qt.ItemFlag.ItemIsUserCheckable)
            checked = chosen is None or muscle.name in chosen
            item.setCheckState(Qt.CheckState.Checked if checked else Qt.CheckState.Unchecked)
            self.muscle_list.addItem(item)
        self.muscle_list.itemChanged.connect(lambda _item: self._update_state())
        self.all_button = QPushButton("All")
        self.none_button = QPushButton("None")
        self.all_button.clicked.connect(lambda: self.set_all_checked(True))
        self.none_button.clicked.connect(lambda: self.set_all_checked(False))

        self.format_combo = QComboBox()
        for key, label in FORMAT_LABELS.items():
            self.format_combo.addItem(label, key)
        if not fmu_available():
            index = self.format_combo.findData(FMU)
            item = self.format_combo.model().item(index)
            item.setEnabled(False)
            item.setToolTip("Needs the optional pythonfmu package (pip install 'vm-studio[fmu]')")
            fmt = PYTHON_PACKAGE
        self.format_combo.setCurrentIndex(max(self.format_combo.findData(fmt), 0))
        self.format_combo.currentIndexChanged.connect(lambda _i: self._update_state())

        self.folder_edit = QLineEdit()
        self.folder_edit.setPlaceholderText("folder")
        self.folder_edit.textChanged.connect(lambda _t: self._update_state())
        self._start_dir = start_dir
        self.browse_button = QPushButton("Browse…")
        self.browse_button.clicked.connect(self._browse)
        self.folder_hint = QLabel("")
        self.folder_hint.setWordWrap(True)
        self.folder_hint.setStyleSheet("color: #555")

        self.summary = QPlainTextEdit()
        self.summary.setReadOnly(True)
        self.summary.setPlaceholderText("What was written appears here.")
        self.summary.setMinimumHeight(110)

        self.buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        self.export_button = self.buttons.addButton("Export", QDialogButtonBox.ButtonRole.ActionRole)
        self.export_button.setDefault(True)
        self.export_button.clicked.connect(self.start_export)
        self.buttons.rejected.connect(self.reject)
        self.runner = LatestJobRunner(self)
        self.runner.finished.connect(self._on_finished)
        self.runner.failed.connect(self._on_failed)
        self.runner.busy.connect(self._on_busy)

        checks = QHBoxLayout()
        checks.addWidget(QLabel("Muscles to export:"), 1)
        checks.addWidget(self.all_button)
        checks.addWidget(self.none_button)
        folder_row = QHBoxLayout()
        folder_row.addWidget(self.folder_edit, 1)
        folder_row.addWidget(self.browse_button)
        form = QFormLayout()
        form.addRow("Format:", self.format_combo)
        form.addRow("Folder:", folder_row)
        form.addRow("", self.folder_hint)
        layout = QVBoxLayout(self)
        layout.addLayout(checks)
        layout.addWidget(self.muscle_list, 1)
        layout.addLayout(form)
        layout.addWidget(self.summary)
        layout.addWidget(self.buttons)
        self.resize(560, 560)
        self._update_state()

    # -- state ---------------------------------------------------------------------------------------------
    def format(self) -> str:
        return str(self.format_combo.currentData())

    def set_format(self, fmt: str) -> None:
        index = self.format_combo.findData(fmt)
        if index >= 0 and self.format_combo.model().item(index).isEnabled():
            self.format_combo.setCurrentIndex(index)

    def checked_names(self) -> list[str]:
        """Names of the checked muscles, in database order."""
        return [
            self.muscle_list.item(i).text()
            for i in range(self.muscle_list.count())
            if self.muscle_list.item(i).checkState() == Qt.CheckState.Checked
        ]

    def set_checked(self, names: Sequence[str]) -> None:
        wanted = set(names)
        for i in range(self.muscle_list.count()):
            item = self.muscle_list.item(i)
            item.setCheckState(Qt.CheckState.Checked if item.text() in wanted else Qt.CheckState.Unchecked)

    def set_all_checked(self, checked: bool) -> None:
        self.set_checked([m.name for m in self.db.muscles] if checked else [])

    def set_folder(self, folder: str | Path) -> None:
        self.folder_edit.setText(str(folder))

    def folder(self) -> Path | None:
        text = self.folder_edit.text().strip()
        return Path(text).expanduser() if text else None

    def _update_state(self) -> None:
        if self.format() == FMU:
            hint = "One <module>.fmu per muscle is written into this folder (created if missing)."
        else:
            hint = (
                "A new or empty folder; its name is the Python package name (a Python identifier). "
                "An existing VM Studio export can be rebuilt in place."
            )
        self.folder_hint.setText(hint)
        self.export_button.setEnabled(bool(self.checked_names()) and self.folder() is not None)

    def _qt_ask_folder(self, fmt: str, start: str) -> str | None:
        if fmt == FMU:
            return QFileDialog.getExistingDirectory(self, "Folder for the FMUs", start) or None
        path, _ = QFileDialog.getSaveFileName(
            self, "Package folder (its name is the package name)", start, "Folder (*)"
        )
        return path or None

    def _browse(self) -> None:
        start = str(self.folder() or self._start_dir)
        chosen = self.ask_folder(self.format(), start)
        if chosen:
            self.set_folder(chosen)

    # -- export --------------------------------------------------------------------------------------------
    def start_export(self) -> bool:
        """Export the checked muscles off the GUI thread (questions are asked first, here); the result
        arrives as :attr:`exported`. False when nothing was started (cancelled, nothing chosen)."""
        names, folder = self.checked_names(), self.folder()
        if not names or folder is None or self.runner.is_busy():
            return False
        job = self._prepare(names, folder)
        if job is None:
            return False
        self.summary.setPlainText(f"Exporting {len(names)} muscle(s) to {folder}…")
        self.runner.submit(job)
        return True

    def run_export(self) -> ExportOutcome | None:
        """:meth:`start_export` and wait for its outcome (None when nothing was started)."""
        self.last_outcome = None
        if not self.start_export():
            return None
        self.runner.wait(600000)
        return self.last_outcome

    def _on_busy(self, busy: bool) -> None:
        for widget in (self.export_button, self.browse_button, self.format_combo, self.muscle_list):
            widget.setEnabled(not busy)
        if busy:
            QApplication.setOverrideCursor(Qt.CursorShape.BusyCursor)
        else:
            QApplication.restoreOverrideCursor()
            self._update_state()

    def _on_finished(self, outcome: ExportOutcome) -> None:
        self.last_outcome = outcome
        self.summary.setPlainText(outcome.text())
        self.exported.emit(outcome)

    def _on_failed(self, message: str) -> None:
        first = message.strip().splitlines()[0] if message.strip() else "unknown error"
        self._on_finished(ExportOutcome(False, f"Export failed: {first}"))

    def _prepare(self, names: list[str], folder: Path) -> Callable[[], ExportOutcome] | None:
        """Ask what must be asked (replace FMUs, rebuild an export) and return the export to run."""
        db = self.db
        if self.format() == FMU:
            existing = existing_fmus(folder, names)
            replace = False
            if existing:
                listing = "\n".join(str(p) for p in existing[:10])
                more = f"\n… and {len(existing) - 10} more" if len(existing) > 10 else ""
                replace = self.ask_replace(
                    "Replace FMUs?",
                    f"{len(existing)} of these FMUs exist in {folder} already:\n{listing}{more}\n\n"
                    "Replace them?",
                )
                if not replace:
                    self.summary.setPlainText("Nothing written: the existing FMUs were kept.")
                    return None
            return lambda: export_fmu_files(db, folder, names, replace)
        from vm_studio.export.package import is_export

        rebuild = False
        if folder.is_dir() and is_export(folder):
            rebuild = self.ask_replace(
                "Rebuild the export?",
                f"{folder} is a VM Studio export already. Rebuild the blocks of the checked muscles in "
                "place? (Other blocks and your own files there are left alone.)",
            )
            if not rebuild:
                self.summary.setPlainText("Nothing written: choose a new or empty folder.")
                return None
        return lambda: export_package(db, folder, names, rebuild=rebuild)

    def done(self, result: int) -> None:
        """Closing waits for an export that is running (its files are written completely or not)."""
        if self.runner.is_busy():
            self.runner.wait(600000)
        super().done(result)


__all__ = [
    "FMU",
    "PYTHON_PACKAGE",
    "ExportDialog",
    "ExportOutcome",
    "export_fmu_files",
    "export_package",
    "fmu_available",
]
