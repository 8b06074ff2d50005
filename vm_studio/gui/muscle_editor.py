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
The Edit- and Model-menu actions are :class:`~vm_studio.gui.muscle_editor_actions.MuscleEditActions`,
the export actions :class:`~vm_studio.gui.muscle_editor_export.MuscleExportActions`; questions to the
user are the ``ask_*`` functions of :mod:`vm_studio.gui.muscle_questions`, which tests monkeypatch.
"""

from __future__ import annotations

import contextlib
from typing import Any

from PySide6.QtCore import QItemSelectionModel, QModelIndex, Qt, Signal
from PySide6.QtWidgets import (
    QAbstractItemView,
    QComboBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QMenu,
    QPushButton,
    QSplitter,
    QTableView,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from vm_studio.gui.export_dialog import ExportDialog
from vm_studio.gui.muscle_editor_actions import MUSCLE_MIME, RECRUITMENT_LABELS, MuscleEditActions
from vm_studio.gui.muscle_editor_export import MuscleExportActions
from vm_studio.gui.muscle_force_plots import MuscleForcePlots
from vm_studio.gui.muscle_notes import NotesPanel
from vm_studio.gui.muscle_table_model import COMPOSITION_PREFIX, MuscleTableModel, push_checked
from vm_studio.gui.pcsa_editor import PcsaEditor
from vm_studio.gui.plot_panel import ElidedLabel
from vm_studio.gui.run_panel import RunPanel
from vm_studio.gui.unit_count_figure import UnitCountFigure
from vm_studio.gui.validation_panel import ValidationPanel
from vm_studio.model import commands


class MuscleEditor(MuscleEditActions, MuscleExportActions, QWidget):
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
            str(db.fiber_db.path or db.fiber_db_path),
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
        self.message_label.setText(f"Refused: {message}")
        self.status_message.emit(f"Refused: {message}")

    def _say(self, message: str) -> None:
        self.message_label.setText("")
        self.status_message.emit(message)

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
            loc = issue.location
            same = loc.get("row") == row if loc.get("row") is not None else loc.get("muscle") == name
            if same and loc.get("type"):
                result[str(loc["type"])] = f"{issue.severity}: {issue.message}"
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
        loc = issue.location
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


__all__ = ["MUSCLE_MIME", "RECRUITMENT_LABELS", "MuscleEditor", "NotesPanel"]
