"""The muscle editor (BuildMuscles, spec 3): the "Muscles" tab of the main window.

Layout: a top bar (linked fibre-type database with "Change…", recruitment mode), the muscle sheet
(:class:`~vm_studio.gui.muscle_table_model.MuscleTableModel`), an inline message line for refused
entries, and below it tabs for the selected muscle's motor units (:class:`PcsaEditor`), its live force
(:class:`MuscleForcePlots`), the validation issues (:class:`ValidationPanel`) and a run panel that
simulates it with the user's input traces (:class:`RunPanel`), and paper Fig. 6 for 2, 5 and 10 units
per fibre type (:class:`UnitCountFigure`).

Implements the editor-widget interface of docs/dev-contracts.md ("Editor widgets and the main
window"): ``document``, ``set_document``, ``edit_cut/copy/paste/insert/delete/move``, ``extra_menus``
and ``status_message``. Every edit is one domain command (or one macro) on the document's undo stack.
Questions to the user go through module-level ``ask_*`` functions that tests monkeypatch.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import Any

from PySide6.QtCore import QItemSelectionModel, QMimeData, QModelIndex, Qt, Signal
from PySide6.QtGui import QAction, QActionGroup, QGuiApplication
from PySide6.QtWidgets import (
    QAbstractItemView,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFileDialog,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QMenu,
    QPlainTextEdit,
    QPushButton,
    QSplitter,
    QTableView,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from vm_studio.gui.document import fiber_link, is_shipped
from vm_studio.gui.export_dialog import FMU, PYTHON_PACKAGE, ExportDialog
from vm_studio.gui.muscle_force_plots import MuscleForcePlots
from vm_studio.gui.muscle_table_model import (
    COMPOSITION_PREFIX,
    DERIVED_KEYS,
    MuscleTableModel,
    header_text,
    push_checked,
)
from vm_studio.gui.pcsa_editor import PcsaEditor, ask_geometric_g
from vm_studio.gui.plot_panel import ElidedLabel
from vm_studio.gui.retarget_dialog import ask_type_mapping
from vm_studio.gui.run_panel import RunPanel
from vm_studio.gui.unit_count_figure import UnitCountFigure
from vm_studio.gui.user_text import for_users
from vm_studio.gui.validation_panel import ValidationPanel
from vm_studio.model import commands, schema, storage
from vm_studio.model import muscles as muscles_mod

#: Clipboard format carrying whole muscles between open databases (STYLE.md habit 7).
MUSCLE_MIME = "application/x-vm-studio-muscles"

RECRUITMENT_LABELS = {
    "natural": "Natural (VM 3.1.5, with L_eff)",
    "natural_no_leff": "Natural, no L_eff (VM 4.0 discrete)",
    "natural_continuous": "Natural continuous (VM 4.0)",
    "fes": "Intramuscular FES",
}
DISTRIBUTE_LABELS = {
    "default": "Different sizes (default algorithm)",
    "geometric": "Different sizes (geometric)…",
    "equal": "Equal sizes",
}


# -- questions (tests monkeypatch these) ---------------------------------------------------------------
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


def unique_name(wanted: str, taken: set[str]) -> str:
    """``wanted``, or ``wanted_2``, ``wanted_3``… if taken (muscle names are unique, spec 3.4)."""
    base = wanted or "muscle"
    if base not in taken:
        return base
    n = 2
    while f"{base}_{n}" in taken:
        n += 1
    return f"{base}_{n}"


def ask_export_dir(parent: QWidget | None, start_dir: str = "") -> str | None:
    """A new (or empty) folder for an exported block package; its name must be a Python identifier."""
    path, _ = QFileDialog.getSaveFileName(
        parent, "Export blocks as a package folder (its name is the package name)", start_dir, "Folder (*)"
    )
    return path or None


def ask_existing_dir(parent: QWidget | None, title: str, start_dir: str = "") -> str | None:
    """An existing folder (an export to rebuild, or where to write FMUs)."""
    return QFileDialog.getExistingDirectory(parent, title, start_dir) or None


class NotesPanel(QWidget):
    """Free-text comments of the database and of the selected muscle, applied with a button each."""

    database_comments_edited = Signal(str)
    muscle_comments_edited = Signal(str)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.database_text = QPlainTextEdit()
        self.muscle_text = QPlainTextEdit()
        self.muscle_label = QLabel("Muscle comments")
        self.apply_database = QPushButton("Apply")
        self.apply_muscle = QPushButton("Apply")
        self.apply_database.clicked.connect(
            lambda: self.database_comments_edited.emit(self.database_text.toPlainText())
        )
        self.apply_muscle.clicked.connect(
            lambda: self.muscle_comments_edited.emit(self.muscle_text.toPlainText())
        )
        layout = QHBoxLayout(self)
        for label, text, button in (
            (QLabel("Database comments"), self.database_text, self.apply_database),
            (self.muscle_label, self.muscle_text, self.apply_muscle),
        ):
            column = QVBoxLayout()
            row = QHBoxLayout()
            row.addWidget(label, 1)
            row.addWidget(button)
            column.addLayout(row)
            column.addWidget(text, 1)
            layout.addLayout(column, 1)

    def show_texts(self, database: str | None, muscle_name: str | None, muscle: str | None) -> None:
        if database is not None and database != self.database_text.toPlainText():
            self.database_text.setPlainText(database)
        self.muscle_label.setText(f"Comments of {muscle_name}" if muscle_name else "Muscle comments")
        self.muscle_text.setEnabled(muscle is not None)
        self.apply_muscle.setEnabled(muscle is not None)
        if (muscle or "") != self.muscle_text.toPlainText():
            self.muscle_text.setPlainText(muscle or "")


class MuscleEditor(QWidget):
    """The muscle-database editor widget (one per main window).

    Signals
    -------
    status_message(str)
        Short messages for the status bar (refused entries, applied fixes, distribution, ...).
    fiber_database_changed(object)
        The muscle database was linked to another fibre-type database (spec 3.5); the argument is the
        new ``FiberTypeDatabase`` (also ``document.db.fiber_db``). The main window can show it in the
        fibre-type editor.
    """

    status_message = Signal(str)
    fiber_database_changed = Signal(object)

    def __init__(self, document: Any = None, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._document: Any = None
        self._db: Any = None
        self._fiber_db: Any = None
        self.issues: list[Any] = []
        self._syncing = False

        # top bar
        # a long (absolute) link is shortened in the middle, never widening the window
        self.fiber_label = ElidedLabel(
            "Fibre-type database: –", bold=False, mode=Qt.TextElideMode.ElideMiddle
        )
        self.change_fiber_button = QPushButton("Change…")
        self.change_fiber_button.setToolTip("Link another fibre-type database, mapping the types in use")
        self.change_fiber_button.clicked.connect(lambda: self.change_fiber_database())
        self.mode_combo = QComboBox()
        for mode, label in RECRUITMENT_LABELS.items():
            self.mode_combo.addItem(label, mode)
        self.mode_combo.setToolTip(
            "Recruitment strategy of every block built from this database (Help > Recruitment)"
        )
        self.mode_combo.currentIndexChanged.connect(self._on_mode_combo)
        top = QHBoxLayout()
        top.addWidget(self.fiber_label, 1)
        top.addWidget(self.change_fiber_button)
        top.addSpacing(16)
        top.addWidget(QLabel("Recruitment:"))
        top.addWidget(self.mode_combo)

        # muscle sheet
        self.table_model = MuscleTableModel(parent=self)
        self.table_model.edit_refused.connect(self._on_refused)
        self.table = QTableView()
        self.table.setModel(self.table_model)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectItems)
        self.table.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.table.setAlternatingRowColors(False)
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Interactive)
        self.table.horizontalHeader().setDefaultSectionSize(96)
        self.table.horizontalHeader().setMinimumHeight(40)
        self.table.verticalHeader().setDefaultSectionSize(22)
        self.table.selectionModel().currentRowChanged.connect(lambda *_: self._sync_selected_muscle())
        self.message_label = QLabel("")
        self.message_label.setStyleSheet("color: #b00020")
        self.message_label.setWordWrap(True)

        # detail tabs
        self.pcsa_editor = PcsaEditor()
        self.pcsa_editor.status_message.connect(self.status_message)
        self.pcsa_editor.edit_refused.connect(self._on_refused)
        self.force_plots = MuscleForcePlots()
        self.force_plots.status_message.connect(self.status_message)
        self.validation_panel = ValidationPanel()
        self.validation_panel.fix_chosen.connect(self.apply_fix)
        self.validation_panel.issue_activated.connect(self.go_to_issue)
        self.tabs = QTabWidget()
        self.tabs.addTab(self.pcsa_editor, "Motor units (PCSA)")
        self.tabs.addTab(self.force_plots, "Force")
        self.tabs.addTab(self.validation_panel, "Issues")
        self.run_panel = RunPanel()
        self.run_panel.status_message.connect(self.status_message)
        self.tabs.addTab(self.run_panel, "Run")
        self.tabs.setTabToolTip(
            self.tabs.indexOf(self.run_panel), "Simulate the selected muscle with your own input traces"
        )
        self.unit_count_figure = UnitCountFigure()
        self.tabs.addTab(self.unit_count_figure, "Units 2/5/10")
        self.tabs.setTabToolTip(
            self.tabs.indexOf(self.unit_count_figure),
            "Paper Fig. 6 with 2, 5 and 10 units per fibre type, and the √U input",
        )
        self.notes = NotesPanel()
        self.notes.database_comments_edited.connect(self.set_database_comments)
        self.notes.muscle_comments_edited.connect(self.set_muscle_comments)
        self.tabs.addTab(self.notes, "Notes")

        sheet = QWidget()
        sheet_layout = QVBoxLayout(sheet)
        sheet_layout.setContentsMargins(0, 0, 0, 0)
        sheet_layout.addWidget(self.table, 1)
        sheet_layout.addWidget(self.message_label)
        self.splitter = QSplitter(Qt.Orientation.Vertical)
        self.splitter.addWidget(sheet)
        self.splitter.addWidget(self.tabs)
        self.splitter.setStretchFactor(0, 2)
        self.splitter.setStretchFactor(1, 3)
        self._initial_split_done = False
        layout = QVBoxLayout(self)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.addLayout(top)
        layout.addWidget(self.splitter, 1)

        self.export_dialog: ExportDialog | None = None
        self._build_menu()
        if document is not None:
            self.set_document(document)

    # == editor interface (dev-contracts) ==================================================================
    @property
    def document(self) -> Any:
        return self._document

    def set_document(self, document: Any) -> None:
        """Show ``document`` (a ``MuscleDocument``); follows ``document.replaced``."""
        if self._document is not None:
            with contextlib.suppress(RuntimeError, TypeError):
                self._document.replaced.disconnect(self._on_replaced)
        self._document = document
        self.table_model.set_document(document)
        if document is not None:
            document.replaced.connect(self._on_replaced)
        self._attach(document.db if document is not None else None)

    def showEvent(self, event) -> None:
        """On first show, give the muscle sheet ~40 % of the height (the plots' size hints would take it)."""
        super().showEvent(event)
        if not self._initial_split_done and self.height() > 200:
            self._initial_split_done = True
            total = max(self.splitter.height(), 1)
            self.splitter.setSizes([int(total * 0.4), total - int(total * 0.4)])

    def extra_menus(self) -> list[QMenu]:
        """The "Model" menu (recruitment mode, distribute units, validation, export)."""
        return [self.model_menu]

    # == wiring =============================================================================================
    def _on_replaced(self) -> None:
        self._attach(self._document.db)

    def _attach(self, db: Any) -> None:
        if self._db is not None:
            self._db.events.disconnect(self._on_db_event)
        self._set_fiber_db(None)
        self._db = db
        self.validation_panel.set_database(db)
        if db is not None:
            db.events.connect(self._on_db_event)
            self._set_fiber_db(db.fiber_db)
            if self.table_model.rowCount():
                self.table.setCurrentIndex(self.table_model.index(0, 0))
        self._refresh_all()
        self.table.resizeColumnsToContents()

    def _set_fiber_db(self, fiber_db: Any) -> None:
        if self._fiber_db is not None:
            self._fiber_db.events.disconnect(self._on_fiber_event)
        self._fiber_db = fiber_db
        if fiber_db is not None:
            fiber_db.events.connect(self._on_fiber_event)

    def _on_db_event(self, event: Any) -> None:
        if self._db is not None and self._db.fiber_db is not self._fiber_db:
            self._set_fiber_db(self._db.fiber_db)
            self.fiber_database_changed.emit(self._db.fiber_db)
            self.table.resizeColumnsToContents()
        self.message_label.setText("")
        self._restore_current_row()
        self._refresh_all()

    def _restore_current_row(self) -> None:
        """After a model reset (retarget, undo of one) keep the muscle that was selected."""
        last = self.pcsa_editor.muscle_row
        if self.current_row() is None and last is not None and 0 <= last < self.table_model.rowCount():
            self.table.setCurrentIndex(self.table_model.index(last, 0))

    def _on_fiber_event(self, _event: Any) -> None:
        self._restore_current_row()
        self._refresh_all()

    def _refresh_all(self) -> None:
        """Bring every view up to date with the domain (after any change)."""
        db = self._db
        self._update_top_bar()
        self._update_actions()
        self.run_validation(show=False)
        self._sync_selected_muscle(force=True)
        if db is not None and self.table_model.columnCount():
            self.table.resizeColumnToContents(0)

    def _sync_selected_muscle(self, force: bool = False) -> None:
        row = self.current_row()
        if not force and row == self.pcsa_editor.muscle_row:
            return
        self.pcsa_editor.set_muscle(self._document, row)
        self.pcsa_editor.set_issues(self._type_issues(row))
        self.force_plots.set_muscle(self._document, row)
        self.run_panel.set_muscle(self._document, row)
        self.unit_count_figure.set_muscle(self._document, row)
        self.notes.show_texts(
            self._db.comments if self._db is not None else None,
            self._db.muscles[row].name if row is not None else None,
            self._db.muscles[row].comments if row is not None else None,
        )

    def refresh_top_bar(self) -> None:
        """Show the current fibre-type link and recruitment mode (e.g. after a save re-derived the link)."""
        self._update_top_bar()

    def _update_top_bar(self) -> None:
        db = self._db
        if db is None:
            self.fiber_label.set_full_text("Fibre-type database: –")
            return
        names = ", ".join(db.type_columns()) or "no types"
        self.fiber_label.set_full_text(
            f"Fibre-type database: {db.fiber_db_path or '(unsaved)'} ({names})",
            str(getattr(db.fiber_db, "path", "") or db.fiber_db_path),
        )
        self._syncing = True
        try:
            i = self.mode_combo.findData(db.recruitment_mode)
            self.mode_combo.setCurrentIndex(max(i, 0))
            for action in self.mode_actions.actions():
                action.setChecked(action.data() == db.recruitment_mode)
        finally:
            self._syncing = False

    # == messages ===========================================================================================
    def _on_refused(self, message: str) -> None:
        message = for_users(message)
        self.message_label.setText(f"Refused: {message}")
        self.status_message.emit(f"Refused: {message}")

    def _say(self, message: str) -> None:
        self.message_label.setText("")
        self.status_message.emit(for_users(message))

    def _refuse(self, message: str) -> None:
        self._on_refused(message)

    # == selection helpers ==================================================================================
    def current_row(self) -> int | None:
        index = self.table.currentIndex()
        if self._db is None or not index.isValid() or not 0 <= index.row() < len(self._db.muscles):
            return None
        return index.row()

    def selected_rows(self) -> list[int]:
        """Rows with at least one selected cell (the current row when nothing is selected)."""
        rows = sorted({i.row() for i in self.table.selectionModel().selectedIndexes()})
        if not rows and self.current_row() is not None:
            rows = [self.current_row()]
        return [r for r in rows if self._db is not None and 0 <= r < len(self._db.muscles)]

    def select_rows(self, rows: list[int]) -> None:
        """Select whole rows (and make the first current)."""
        sm = self.table.selectionModel()
        sm.clearSelection()
        n_cols = self.table_model.columnCount()
        for n, row in enumerate(rows):
            if not 0 <= row < self.table_model.rowCount():
                continue
            flags = QItemSelectionModel.SelectionFlag.Select | QItemSelectionModel.SelectionFlag.Rows
            if n == 0:
                self.table.setCurrentIndex(self.table_model.index(row, 0))
            sm.select(self.table_model.index(row, 0), flags)
        if n_cols == 0:
            return
        self._sync_selected_muscle()

    def select_muscle(self, row: int) -> None:
        self.select_rows([row])

    def _push(self, command: Any) -> bool:
        """Apply and push a domain command; a refusal of the domain becomes a message (nothing changes)."""
        problem = push_checked(self._document, command)
        if problem is not None:
            self._refuse(problem)
            return False
        self.message_label.setText("")
        return True

    # == Edit menu ==========================================================================================
    def edit_copy(self) -> bool:
        """Copy the selected muscles: tab-separated text (spreadsheets) and whole muscles (VM Studio)."""
        rows = self.selected_rows()
        if not rows:
            self._say("Nothing to copy: select muscles first")
            return False
        keys = self.table_model.column_keys()
        lines = ["\t".join(header_text(k).replace("\n", " ") for k in keys)]
        for row in rows:
            lines.append("\t".join(self.table_model.edit_text(row, k) for k in keys))
        mime = QMimeData()
        mime.setText("\n".join(lines) + "\n")
        payload = storage.dumps_muscles([self._db.muscles[r] for r in rows])
        mime.setData(MUSCLE_MIME, payload.encode("utf-8"))
        QGuiApplication.clipboard().setMimeData(mime)
        self._say(f"Copied {len(rows)} muscle(s)")
        return True

    def edit_cut(self) -> bool:
        rows = self.selected_rows()
        if not rows or not self.edit_copy():
            return False
        return self._remove_rows(rows, "Cut muscles")

    def edit_delete(self) -> bool:
        rows = self.selected_rows()
        if not rows:
            self._say("Nothing to delete: select muscles first")
            return False
        return self._remove_rows(rows, "Delete muscles")

    def _remove_rows(self, rows: list[int], text: str) -> bool:
        cmds = [commands.RemoveMuscle(self._db, r) for r in sorted(rows, reverse=True)]
        if not self._push(commands.Macro(f"{text} ({len(rows)})", cmds)):
            return False
        if self._db.muscles:
            self.select_rows([min(rows[0], len(self._db.muscles) - 1)])
        self._say(f"{text}: {len(rows)} row(s)")
        return True

    def _insert_position(self) -> int:
        row = self.current_row()
        return len(self._db.muscles) if row is None else row

    def edit_insert(self) -> bool:
        """Insert a blank muscle (spec 3.1) above the current row (at the end when none)."""
        if self._db is None:
            return False
        at = self._insert_position()
        muscle = muscles_mod.Muscle.blank()
        muscle.name = unique_name("new_muscle", {m.name for m in self._db.muscles})
        if not self._push(commands.InsertMuscle(self._db, at, muscle)):
            return False
        self.select_rows([at])
        self._say(f"Inserted muscle {muscle.name!r} at row {at + 1}")
        return True

    def edit_move(self, offset: int) -> bool:
        """Move the selected rows up (offset < 0) or down by ``offset`` rows (one undo step)."""
        rows = self.selected_rows()
        if not rows or offset == 0:
            return False
        n = len(self._db.muscles)
        if rows[0] + offset < 0 or rows[-1] + offset >= n:
            self._say("Cannot move past the first or last row")
            return False
        order = sorted(rows, reverse=offset > 0)
        cmds = [commands.MoveMuscle(self._db, r, r + offset) for r in order]
        if not self._push(commands.Macro("Move muscles", cmds)):
            return False
        self.select_rows([r + offset for r in rows])
        return True

    def edit_paste(self) -> bool:
        """Paste whole muscles (VM Studio format) above the current row, or tab-separated cells at the
        current cell (rows past the end become new muscles). One undo step; a bad cell refuses all."""
        if self._db is None:
            return False
        mime = QGuiApplication.clipboard().mimeData()
        text = mime.text() if mime is not None else ""
        payload = None
        if mime is not None and mime.hasFormat(MUSCLE_MIME):
            payload = bytes(mime.data(MUSCLE_MIME)).decode("utf-8")
        elif text.lstrip().startswith("format:"):
            payload = text  # VM Studio clipboard text pasted from elsewhere
        if payload is not None:
            try:
                muscles = storage.loads_muscles(payload, self._db.fiber_db)
            except ValueError as exc:
                self._refuse(f"the clipboard does not hold readable muscles: {exc}")
                return False
            return self.insert_muscles(muscles, self._insert_position(), "Paste muscles")
        if not text.strip():
            self._say("The clipboard is empty")
            return False
        return self.paste_text(text)

    # == multi-row helpers ==================================================================================
    def insert_muscles(self, muscles: list[Any], at: int, text: str) -> bool:
        """Insert copies of ``muscles`` at row ``at`` (names made unique), one undo step."""
        taken = {m.name for m in self._db.muscles}
        renamed, cmds = [], []
        for k, m in enumerate(muscles):
            m = m.copy()
            new = unique_name(m.name, taken)
            if new != m.name:
                renamed.append(f"{m.name} → {new}")
                m.name = new
            taken.add(new)
            cmds.append(commands.InsertMuscle(self._db, at + k, m))
        if not cmds or not self._push(commands.Macro(f"{text} ({len(cmds)})", cmds)):
            return False
        self.select_rows(list(range(at, at + len(cmds))))
        unknown = sorted({t for m in muscles for t in m.composition if t not in self._db.fiber_db.names()})
        note = f"{text}: {len(cmds)} muscle(s)"
        if renamed:
            note += "; renamed " + ", ".join(renamed)
        if unknown:
            note += f"; fibre types not in this database: {', '.join(unknown)} (see Issues)"
        self._say(note)
        return True

    def paste_text(self, text: str) -> bool:
        """Paste a tab-separated block at the current cell (spec 3.5 paste; spreadsheets)."""
        grid = [line.split("\t") for line in text.replace("\r\n", "\n").replace("\r", "\n").split("\n")]
        while grid and all(not c.strip() for c in grid[-1]):
            grid.pop()
        keys = self.table_model.column_keys()
        headers = [header_text(k).replace("\n", " ") for k in keys]
        if grid and grid[0] and grid[0][0].strip() in (headers[0], "name", "Muscle name"):
            grid = grid[1:]  # a header line (ours or a spreadsheet's)
        if not grid:
            return False
        index = self.table.currentIndex()
        n_rows = len(self._db.muscles)
        if index.isValid():
            row0, col0 = index.row(), index.column()
        else:
            row0, col0 = n_rows, 0
        cmds: list[Any] = []
        new_muscles: list[dict[str, Any]] = []
        try:
            for r, cells in enumerate(grid):
                row = row0 + r
                if row < n_rows:
                    for c, cell in enumerate(cells):
                        col = col0 + c
                        if col >= len(keys):
                            break
                        key = keys[col]
                        if key in DERIVED_KEYS or cell.strip() == self.table_model.edit_text(row, key):
                            continue
                        try:
                            cmds.append(self.table_model.make_set_command(row, key, cell))
                        except ValueError as exc:
                            raise ValueError(f"row {row + 1}, {header_text(key)}: {exc}") from None
                else:
                    new_muscles.append(self._muscle_dict_from_cells(row, col0, cells, keys))
        except ValueError as exc:
            self._refuse(f"paste refused, nothing changed - {exc}")
            return False
        if new_muscles:
            taken = {m.name for m in self._db.muscles}
            for k, d in enumerate(new_muscles):
                d["name"] = unique_name(d["name"] or "muscle", taken)
                taken.add(d["name"])
                try:
                    muscle = storage.muscle_from_mapping(d, self._db.fiber_db)
                except ValueError as exc:
                    self._refuse(f"paste refused, nothing changed - row {n_rows + k + 1}: {exc}")
                    return False
                cmds.append(commands.InsertMuscle(self._db, n_rows + k, muscle))
        if not cmds:
            self._say("Nothing to paste (the values are the same)")
            return False
        if not self._push(commands.Macro(f"Paste {len(grid)} row(s)", cmds)):
            return False
        self._say(f"Pasted {len(grid)} row(s)")
        return True

    def _muscle_dict_from_cells(
        self, row: int, col0: int, cells: list[str], keys: list[str]
    ) -> dict[str, Any]:
        blank = muscles_mod.Muscle.blank()
        d: dict[str, Any] = blank.to_dict()
        composition: dict[str, Any] = {}
        for c, cell in enumerate(cells):
            col = col0 + c
            if col >= len(keys):
                break
            key = keys[col]
            if key in DERIVED_KEYS or (not cell.strip() and key != "name"):
                continue
            where = f"row {row + 1}, {header_text(key)}"
            try:
                if key.startswith(COMPOSITION_PREFIX):
                    fraction, n_units = muscles_mod.parse_composition_cell(cell)
                    if n_units:
                        composition[key[len(COMPOSITION_PREFIX) :]] = {
                            "fraction": fraction,
                            "n_units": n_units,
                            "method": self._db.default_apportion,
                            **(
                                {"geometric_g": self._db.default_geometric_g}
                                if self._db.default_apportion == "geometric"
                                else {}
                            ),
                        }
                else:
                    d[key] = schema.parse_value(key, cell, "muscle")
            except ValueError as exc:
                raise ValueError(f"{where}: {exc}") from None
        d["composition"] = composition
        return d

    # == import / fibre-type database =======================================================================
    def _start_dir(self) -> str:
        path = getattr(self._document, "path", None)
        return str(Path(path).parent) if path else ""

    def _user_start_dir(self) -> str:
        """Where to start choosing a folder to write into: the muscle file's folder, or the home folder
        when that is the shipped databases folder (never written) or there is no file."""
        start = self._start_dir()
        return str(Path.home()) if not start or is_shipped(start) else start

    def import_muscles(self, path: str | os.PathLike | None = None, names: list[str] | None = None) -> bool:
        """Copy muscles from another muscle database file (spec 3.5 import), one undo step."""
        if self._db is None:
            return False
        if path is None:
            path = ask_muscle_db_path(self, self._start_dir())
            if not path:
                return False
        try:
            other = storage.load_muscle_db(path)
        except (OSError, ValueError) as exc:
            self._refuse(f"cannot import from {path}: {exc}")
            return False
        available = [m.name for m in other.muscles]
        if names is None:
            names = ask_import_names(self, available)
            if names is None:
                return False
        chosen = [other.muscles[available.index(n)] for n in names if n in available]
        if not chosen:
            self._say("No muscles imported")
            return False
        return self.insert_muscles(chosen, len(self._db.muscles), "Import muscles")

    def relative_fiber_path(self, path: str | os.PathLike) -> str:
        """How this muscle file links ``path`` (:func:`~vm_studio.gui.document.fiber_link`: relative when
        short, absolute otherwise); absolute while the muscle database has no file."""
        doc_path = getattr(self._document, "path", None)
        if doc_path:
            return fiber_link(path, doc_path)
        return Path(path).resolve().as_posix()

    def change_fiber_database(
        self, path: str | os.PathLike | None = None, mapping: dict[str, str] | None = None
    ) -> bool:
        """Link another fibre-type database (spec 3.5), asking the type mapping; one undo step."""
        if self._db is None:
            return False
        if path is None:
            path = ask_fiber_db_path(self, self._start_dir())
            if not path:
                return False
        try:
            new_db = storage.load_fiber_db(path)
        except (OSError, ValueError) as exc:
            self._refuse(f"cannot load the fibre-type database {path}: {exc}")
            return False
        if mapping is None:
            mapping = ask_type_mapping(self, self._db, new_db, Path(path).name)
            if mapping is None:
                self._say("Fibre-type database unchanged (cancelled)")
                return False
        command = commands.Retarget(self._db, new_db, self.relative_fiber_path(path), mapping)
        if not self._push(command):
            return False
        self._say(f"Linked fibre-type database {Path(path).name}")
        return True

    # == Model menu =========================================================================================
    def _build_menu(self) -> None:
        self.model_menu = QMenu("&Model", self)
        mode_menu = self.model_menu.addMenu("Recruitment mode")
        self.mode_actions = QActionGroup(self)
        self.mode_actions.setExclusive(True)
        for mode, label in RECRUITMENT_LABELS.items():
            action = QAction(label, self, checkable=True)
            action.setData(mode)
            action.triggered.connect(lambda _=False, m=mode: self.set_recruitment_mode(m))
            self.mode_actions.addAction(action)
            mode_menu.addAction(action)
        dist_menu = self.model_menu.addMenu("Distribute units of selected muscles")
        self.distribute_actions: dict[str, QAction] = {}
        for method, label in DISTRIBUTE_LABELS.items():
            action = QAction(label, self)
            action.triggered.connect(lambda _=False, m=method: self.distribute_selected(m))
            dist_menu.addAction(action)
            self.distribute_actions[method] = action
        self.model_menu.addSeparator()
        self.validate_action = QAction("Run validation", self)
        self.validate_action.triggered.connect(lambda: self.run_validation(show=True))
        self.model_menu.addAction(self.validate_action)
        self.import_action = QAction("Import muscles from another database…", self)
        self.import_action.triggered.connect(lambda: self.import_muscles())
        self.model_menu.addAction(self.import_action)
        self.change_fiber_action = QAction("Link another fibre-type database…", self)
        self.change_fiber_action.triggered.connect(lambda: self.change_fiber_database())
        self.model_menu.addAction(self.change_fiber_action)
        self.model_menu.addSeparator()
        self.export_action = QAction("Export blocks…", self)
        self.export_action.setToolTip(
            "Export muscles (chosen in a list, all checked) as a Python block package or as FMUs"
        )
        self.export_action.triggered.connect(lambda: self.open_export_dialog(PYTHON_PACKAGE))
        self.model_menu.addAction(self.export_action)
        self.rebuild_action = QAction("Rebuild existing export…", self)
        self.rebuild_action.setToolTip(
            "Replace the blocks of the same names in an existing export; other blocks and files stay"
        )
        self.rebuild_action.triggered.connect(lambda: self.rebuild_export())
        self.model_menu.addAction(self.rebuild_action)
        self.fmu_action = QAction("Export FMUs…", self)
        self.fmu_action.setToolTip("Write one FMI 2.0 co-simulation FMU per muscle (chosen in a list)")
        self.fmu_action.triggered.connect(lambda: self.open_export_dialog(FMU))
        self.model_menu.addAction(self.fmu_action)
        self._update_actions()

    def _update_actions(self) -> None:
        has_db = self._db is not None
        for action in [
            *self.distribute_actions.values(),
            self.validate_action,
            self.import_action,
            self.change_fiber_action,
            self.export_action,
            self.rebuild_action,
            self.fmu_action,
        ]:
            action.setEnabled(has_db)

    def _on_mode_combo(self, _index: int) -> None:
        if self._syncing:
            return
        mode = self.mode_combo.currentData()
        if mode:
            self.set_recruitment_mode(mode)

    def set_recruitment_mode(self, mode: str) -> bool:
        """Set the muscle database's recruitment mode (spec 4, 6) - one undo step."""
        if self._db is None or mode == self._db.recruitment_mode:
            return False
        ok = self._push(commands.SetDatabaseField(self._db, "recruitment_mode", mode))
        if ok:
            self._say(f"Recruitment mode: {RECRUITMENT_LABELS.get(mode, mode)}")
        else:
            self._update_top_bar()
        return ok

    def distribute_selected(self, method: str, g: float | None = None) -> bool:
        """Re-apportion every type of the selected muscles (spec 3.3); if all muscles are selected, the
        method also becomes the database default for new entries. One undo step."""
        rows = self.selected_rows()
        if not rows:
            self._say("Select the muscles to distribute first")
            return False
        if method == "geometric" and g is None:
            g = ask_geometric(self)
            if g is None:
                return False
        if method == "geometric" and not (g is not None and g > 0):
            self._refuse(f"g must be > 0, got {g}")
            return False
        cmds: list[Any] = [commands.Redistribute(self._db, r, None, method, g) for r in rows]
        if len(rows) == len(self._db.muscles):
            if method == "geometric":
                cmds.append(commands.SetDatabaseField(self._db, "default_geometric_g", g))
            cmds.append(commands.SetDatabaseField(self._db, "default_apportion", method))
        if not self._push(commands.Macro(f"Distribute units ({method})", cmds)):
            return False
        self._say(f"Distributed the units of {len(rows)} muscle(s): {method}")
        return True

    def _export_names(self) -> list[str] | None:
        return [self._db.muscles[r].name for r in self.selected_rows()] or None

    def _run_export(self, what: str, fn, output_dir) -> bool:
        """Run one exporter call; its refusal (validation errors, folder problems) is shown, not raised."""
        from vm_studio.export import ExportError

        if self._db is None:
            return False
        try:
            result = fn(self._db, output_dir, self._export_names())
        except ExportError as exc:
            problems = getattr(exc, "problems", None) or []
            detail = "; ".join(str(p) for p in problems[:5])
            extra = f" ({detail})" if detail and detail not in str(exc) else ""
            self._refuse(f"{what} refused: {exc}{extra}")
            return False
        except (OSError, ValueError, ImportError) as exc:
            self._refuse(f"{what} failed: {exc}")
            return False
        if hasattr(result, "added"):  # an ExportReport
            summary = (
                f"added {len(result.added)}, replaced {len(result.replaced)}, "
                f"unchanged {len(result.unchanged)}, left alone {len(result.left_alone)}"
            )
        else:  # a list of written files (FMUs)
            summary = f"{len(result)} file(s): {', '.join(Path(p).name for p in result)}"
        self._say(f"{what} to {output_dir}: {summary}")
        return True

    def open_export_dialog(self, fmt: str = PYTHON_PACKAGE) -> ExportDialog | None:
        """Show the export dialog (every muscle listed and checked, format ``fmt``); returns it."""
        if self._db is None:
            return None
        if self.export_dialog is not None:
            self.export_dialog.close()
        dialog = ExportDialog(self._db, self._user_start_dir(), fmt, parent=self)
        dialog.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        dialog.exported.connect(lambda outcome: self.status_message.emit(outcome.summary))
        dialog.destroyed.connect(lambda *_: setattr(self, "export_dialog", None))
        self.export_dialog = dialog
        dialog.open()
        return dialog

    def export_blocks(self, output_dir: str | os.PathLike | None = None) -> bool:
        """Export the selected muscles (all when none is selected) as a block package."""
        from vm_studio.export import export_blocks

        output_dir = output_dir or ask_export_dir(self, self._user_start_dir())
        return bool(output_dir) and self._run_export("Export", export_blocks, output_dir)

    def rebuild_export(self, output_dir: str | os.PathLike | None = None) -> bool:
        """Rebuild an existing export in place: blocks named like the selected (or all) muscles are replaced,
        every other block and file is left alone."""
        from vm_studio.export import update_export

        output_dir = output_dir or ask_existing_dir(
            self, "Rebuild an existing VM Studio export", self._user_start_dir()
        )
        return bool(output_dir) and self._run_export("Rebuild", update_export, output_dir)

    def export_fmus(self, output_dir: str | os.PathLike | None = None, replace: bool | None = None) -> bool:
        """Write one FMI 2.0 co-simulation FMU per selected (or every) muscle.

        FMUs of these muscles already in the folder are replaced only when ``replace`` is True; None asks
        (a Yes/No question naming them)."""
        try:
            from vm_studio.export.fmu import export_fmus
            from vm_studio.export.naming import module_name
        except ImportError as exc:  # pythonfmu is the optional `fmu` extra
            self._refuse(f"FMU export needs the fmu extra (pip install 'vm-studio[fmu]'): {exc}")
            return False
        output_dir = output_dir or ask_existing_dir(self, "Folder for the FMUs", self._user_start_dir())
        if not output_dir or self._db is None:
            return False
        names = self._export_names() or [m.name for m in self._db.muscles]
        existing = [
            f"{module_name(n)}.fmu" for n in names if (Path(output_dir) / f"{module_name(n)}.fmu").exists()
        ]
        if existing and replace is None:
            from PySide6.QtWidgets import QMessageBox

            answer = QMessageBox.question(
                self,
                "Replace FMUs?",
                f"{len(existing)} FMU(s) exist in {output_dir} already:\n"
                + "\n".join(existing[:10])
                + "\n\nReplace them?",
            )
            replace = answer == QMessageBox.StandardButton.Yes
            if not replace:
                return False

        def run(db, folder, selected):
            return export_fmus(db, folder, selected, replace=bool(replace))

        return self._run_export("FMU export", run, output_dir)

    # == validation =========================================================================================
    def run_validation(self, show: bool = True) -> list[Any]:
        """Validate the database (spec 3.4), colour cells and list the issues; ``show`` opens the list."""
        from vm_studio.model import validation

        if self._db is None:
            self.issues = []
        else:
            try:
                self.issues = list(validation.validate_muscle_db(self._db))
            except Exception as exc:  # a validator bug must not break editing
                self.issues = []
                self.status_message.emit(f"Validation failed: {exc}")
        self.table_model.set_issues(self.issues)
        self.validation_panel.set_issues(self.issues)
        n_err = sum(1 for i in self.issues if i.severity == "error")
        self.tabs.setTabText(self.tabs.indexOf(self.validation_panel), self.validation_panel.tab_title())
        self.pcsa_editor.set_issues(self._type_issues(self.current_row()))
        if show:
            self.tabs.setCurrentWidget(self.validation_panel)
            self.status_message.emit(
                f"Validation: {n_err} error(s), {len(self.issues) - n_err} warning(s)"
                if self.issues
                else "Validation: no issues"
            )
        return self.issues

    def _type_issues(self, row: int | None) -> dict[str, str]:
        if row is None or self._db is None or row >= len(self._db.muscles):
            return {}
        name = self._db.muscles[row].name
        result: dict[str, str] = {}
        for issue in self.issues:
            loc = getattr(issue, "location", {}) or {}
            same = loc.get("row") == row if loc.get("row") is not None else loc.get("muscle") == name
            if same and loc.get("type"):
                result[str(loc["type"])] = f"{issue.severity}: {for_users(issue.message)}"
        return result

    def apply_fix(self, issue: Any, fix: Any) -> bool:
        """Apply one of an issue's fixes as an undoable command (spec 3.4)."""
        try:
            command = fix.make_command()
        except (ValueError, KeyError) as exc:
            self._refuse(f"cannot apply {fix.label!r}: {exc}")
            return False
        if command is None:
            return False
        if not self._push(command):
            return False
        self._say(f"Applied fix: {fix.label}")
        return True

    def go_to_issue(self, issue: Any) -> None:
        """Select the muscle (and cell) an issue is about - Virtual Muscle's "edit manually"."""
        loc = getattr(issue, "location", {}) or {}
        if self._db is None:
            return
        row = loc.get("row")
        if row is None:
            try:
                row = self._db.muscle_index(str(loc.get("muscle")))
            except KeyError:
                return
        if not 0 <= int(row) < len(self._db.muscles):
            return
        row = int(row)
        key = f"{COMPOSITION_PREFIX}{loc['type']}" if loc.get("type") else (loc.get("field") or "name")
        if key == "composition":
            types = self.table_model.type_names
            key = f"{COMPOSITION_PREFIX}{types[0]}" if types else "name"
        try:
            col = self.table_model.column_of(key)
        except ValueError:
            col = 0
        self.table.setCurrentIndex(self.table_model.index(row, col))
        self._sync_selected_muscle()
        if loc.get("type"):
            self.tabs.setCurrentWidget(self.pcsa_editor)

    # == comments ==========================================================================================
    def set_database_comments(self, text: str) -> bool:
        """Set the muscle database's free-text comments (one undo step)."""
        if self._db is None or text == self._db.comments:
            return False
        return self._push(commands.SetDatabaseField(self._db, "comments", text))

    def set_muscle_comments(self, text: str) -> bool:
        """Set the selected muscle's comments (e.g. the source of its numbers; one undo step)."""
        row = self.current_row()
        if row is None or text == self._db.muscles[row].comments:
            return False
        return self._push(commands.SetMuscleValue(self._db, row, "comments", text))

    # == conveniences for tests and scripts =================================================================
    def index_of(self, row: int, key: str) -> QModelIndex:
        return self.table_model.index(row, self.table_model.column_of(key))

    def set_cell(self, row: int, key: str, text: str) -> bool:
        """Enter ``text`` in a cell as the user would (through the Qt model's setData)."""
        return self.table_model.setData(self.index_of(row, key), text, Qt.ItemDataRole.EditRole)

    def cell_text(self, row: int, key: str) -> str:
        return self.table_model.data(self.index_of(row, key), Qt.ItemDataRole.DisplayRole)


__all__ = [
    "MUSCLE_MIME",
    "MuscleEditor",
    "ask_fiber_db_path",
    "ask_import_names",
    "ask_muscle_db_path",
    "unique_name",
]
