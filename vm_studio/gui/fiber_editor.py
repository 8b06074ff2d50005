"""The fibre-type editor (BuildFiberTypes, spec 1.4 and 2).

A researcher sees each fibre type as a column, edits it like a spreadsheet and sees what the change does
to the fibre's force. Two sheets - the first level (name, rank, V0.5, f0.5, fmin, fmax, comments, with the
global sarcomere length, specific tension and viscosity beside it) and the coefficients of every element
(with the global FPE1/FPE2/FSE coefficients) - and below them the live curves and a protocol lab of
isolated-fibre experiments (:class:`~vm_studio.gui.protocol_lab.ProtocolLab`).

No model logic here: entries are parsed by :func:`vm_studio.model.edits.parse_fiber_entry`, scaling
comes from :mod:`vm_studio.model.scaling`, validation from :mod:`vm_studio.model.validation`, and every
edit is a command of :mod:`vm_studio.model.commands` pushed on the document's undo stack. The Edit-menu
and menu actions are :class:`~vm_studio.gui.fiber_editor_actions.FiberEditActions`; the sheet view,
the import dialog and the clipboard data are in :mod:`vm_studio.gui.fiber_editor_widgets`.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Sequence
from typing import Any

from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QDialog,
    QGroupBox,
    QMenu,
    QMessageBox,
    QPlainTextEdit,
    QSplitter,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from vm_studio.gui.fiber_editor_actions import FiberEditActions
from vm_studio.gui.fiber_editor_widgets import (
    CLIPBOARD_MARKER,
    FIBER_TYPES_MIME,
    FocusOutFilter,
    ImportTypesDialog,
    SheetView,
    fiber_types_from_mime,
    fiber_types_to_mime,
)
from vm_studio.gui.fiber_table_models import (
    FiberTypeSheetModel,
    GlobalsModel,
    coefficient_global_rows,
    coefficient_rows,
    first_level_global_rows,
    first_level_rows,
)
from vm_studio.gui.help_viewer import show_help
from vm_studio.gui.scaling_dialogs import (
    ScalingDialog,
    ScalingRequest,
    f_half_request,
    sarcomere_length_request,
    v_half_request,
)
from vm_studio.gui.validation_panel import ValidationPanel
from vm_studio.model import commands, edits

#: Index of the issue list among the sheets (First level, Coefficients, Issues).
ISSUES_TAB = 2

#: ``chooser(request) -> option index or None`` answers a scaling question without a dialog (tests,
#: scripting). None = show the dialog.
ScalingChooser = Callable[[ScalingRequest], int | None]


class FiberEditor(FiberEditActions, QWidget):
    """The fibre-type editor widget (one tab of the main window).

    Attributes
    ----------
    document : FiberDocument or None
        The open fibre-type database.
    scaling_chooser : callable or None
        If set, answers scaling questions instead of the dialog (``request -> option index | None``).
    scaling_dialog : ScalingDialog or None
        The scaling dialog currently open (non-modal ``open()``), for tests.
    last_error : str
        The last refusal message (also shown in a message box and the status bar).
    type_users : callable or None
        ``name -> list of muscle names`` using that fibre type (set by the main window for the muscle
        database linked to this fibre-type database); deleting a used type asks first.
    confirm : callable
        ``(title, message) -> bool``, the Yes/No question (default No) before deleting used types.
    """

    status_message = Signal(str)
    #: The fibre types the curves show changed (list of column indices).
    selection_changed = Signal(list)

    def __init__(self, document: Any = None, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.document: Any = None
        self._attached_db: Any = None
        self.scaling_chooser: ScalingChooser | None = None
        self.scaling_dialog: ScalingDialog | None = None
        self.import_dialog: ImportTypesDialog | None = None
        self.message_box: QMessageBox | None = None
        self.show_message_boxes = True
        self.last_error = ""
        self.type_users: Callable[[str], list[str]] | None = None
        self.confirm: Callable[[str, str], bool] = self._qt_confirm
        self.issues: list[Any] = []

        self.first_level_model = FiberTypeSheetModel(first_level_rows(), parent=self)
        self.coefficient_model = FiberTypeSheetModel(coefficient_rows(), parent=self)
        self.globals_model = GlobalsModel(first_level_global_rows(), parent=self)
        self.coefficient_globals_model = GlobalsModel(coefficient_global_rows(), parent=self)
        self.models = [
            self.first_level_model,
            self.coefficient_model,
            self.globals_model,
            self.coefficient_globals_model,
        ]
        for model in self.models:
            model.edit_handler = self.request_edit

        self.first_level_view = SheetView()
        self.first_level_view.setObjectName("first_level_sheet")
        self.first_level_view.setModel(self.first_level_model)
        self.coefficient_view = SheetView()
        self.coefficient_view.setObjectName("coefficient_sheet")
        self.coefficient_view.setModel(self.coefficient_model)
        self.globals_view = SheetView()
        self.globals_view.setObjectName("globals_sheet")
        self.globals_view.setModel(self.globals_model)
        self.coefficient_globals_view = SheetView()
        self.coefficient_globals_view.setObjectName("coefficient_globals_sheet")
        self.coefficient_globals_view.setModel(self.coefficient_globals_model)
        for view in (self.globals_view, self.coefficient_globals_view):
            view.horizontalHeader().setStretchLastSection(True)
            view.verticalHeader().setMinimumWidth(190)
        self.first_level_view.horizontalHeader().setDefaultSectionSize(190)
        self.type_views = [self.first_level_view, self.coefficient_view]

        self.comments_edit = QPlainTextEdit()
        self.comments_edit.setObjectName("database_comments")
        self.comments_edit.setPlaceholderText("Comments on this database (sources, changes)…")
        self.comments_edit.setMinimumHeight(30)  # the sheets keep their room in a 700 px window
        self.comments_edit.installEventFilter(FocusOutFilter(self.commit_comments, self))

        # the comments box names itself (placeholder, tooltip): no label row, so the sheets keep their
        # room above the curves and the protocol lab in a 700 px window
        self.comments_edit.setToolTip("Comments on this database (sources, changes)")
        first_globals = QGroupBox("Database (all fibre types) and its comments")
        box = QVBoxLayout(first_globals)
        box.addWidget(self.globals_view, 0)
        box.addWidget(self.comments_edit, 1)
        self.globals_view.setVerticalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self.globals_view.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self.globals_view.setFixedHeight(24 * (len(self.globals_model.rows) + 1) + 6)
        first_page = QSplitter(Qt.Orientation.Horizontal)
        first_page.addWidget(self.first_level_view)
        first_page.addWidget(first_globals)
        first_page.setStretchFactor(0, 3)
        first_page.setStretchFactor(1, 2)

        coefficient_globals = QGroupBox("Global coefficients (FPE1, FPE2, FSE)")
        box = QVBoxLayout(coefficient_globals)
        box.addWidget(self.coefficient_globals_view)
        coefficient_page = QSplitter(Qt.Orientation.Horizontal)
        coefficient_page.addWidget(self.coefficient_view)
        coefficient_page.addWidget(coefficient_globals)
        coefficient_page.setStretchFactor(0, 3)
        coefficient_page.setStretchFactor(1, 2)

        self.sheets = QTabWidget()
        self.sheets.setObjectName("fiber_sheets")
        self.sheets.addTab(first_page, "First level")
        self.sheets.addTab(coefficient_page, "Coefficients")
        self.validation_panel = ValidationPanel(
            ready_text="No issues: every value is inside its valid and physiological range.",
            goto_tip="Show the cell",
        )
        self.validation_panel.setObjectName("fiber_issues")
        self.validation_panel.fix_chosen.connect(self.apply_fix)
        self.validation_panel.issue_activated.connect(self.go_to_issue)
        self.sheets.addTab(self.validation_panel, "Issues")
        self.sheets.currentChanged.connect(lambda _i: self._emit_selection())

        from vm_studio.gui.fiber_curves import FiberCurvesPanel
        from vm_studio.gui.protocol_lab import ProtocolLab

        self.curves = FiberCurvesPanel(self)
        self.lab = ProtocolLab(self)
        self.lab.status_message.connect(self.status_message)
        self.lower_tabs = QTabWidget()
        self.lower_tabs.setObjectName("fiber_lower_tabs")
        self.lower_tabs.addTab(self.curves, "Curves")
        self.lower_tabs.addTab(self.lab, "Protocol lab")
        self.lower_tabs.setTabToolTip(
            1, "Isolated-fibre experiments with editable settings (tetanus, twitch, sag, yield, FL, FV)"
        )
        self.splitter = QSplitter(Qt.Orientation.Vertical)
        self.splitter.addWidget(self.sheets)
        self.splitter.addWidget(self.lower_tabs)
        self.splitter.setStretchFactor(0, 4)
        self.splitter.setStretchFactor(1, 5)
        self.splitter.setSizes([430, 540])
        layout = QVBoxLayout(self)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.addWidget(self.splitter)

        for view in self.type_views:
            view.selectionModel().selectionChanged.connect(lambda *_a: self._emit_selection())
        self.selection_changed.connect(self.curves.set_selected_types)
        self.selection_changed.connect(self.lab.set_selected_types)

        self._validate_timer = QTimer(self, singleShot=True, interval=50)
        self._validate_timer.timeout.connect(self.validate)
        self._menus: list[QMenu] | None = None
        if document is not None:
            self.set_document(document)

    # ------------------------------------------------------------------------------------------------
    # document
    # ------------------------------------------------------------------------------------------------
    @property
    def db(self) -> Any:
        return None if self.document is None else self.document.db

    def set_document(self, document: Any) -> None:
        """Show ``document`` (a ``FiberDocument``); the previous one is left alone."""
        if self.document is not None:
            with contextlib.suppress(RuntimeError, TypeError):
                self.document.replaced.disconnect(self._on_replaced)
        self.document = document
        if document is not None:
            document.replaced.connect(self._on_replaced)
        self._attach(self.db)

    def _on_replaced(self) -> None:
        self._attach(self.db)

    def _attach(self, db: Any) -> None:
        previous = self._attached_db
        if previous is not None:
            previous.events.disconnect(self._on_db_event)
        self._attached_db = db
        for model in self.models:
            model.set_database(db)
        if db is not None:
            db.events.connect(self._on_db_event)
        self.comments_edit.setPlainText("" if db is None else str(db.globals.get("comments", "")))
        self.curves.set_database(db)
        self.lab.set_database(db)
        self.validate()
        self._emit_selection()

    def _on_db_event(self, event: Any) -> None:
        if event.kind == "global_changed" and event.key in (None, "comments"):
            text = str(self.db.globals.get("comments", ""))
            if text != self.comments_edit.toPlainText():
                self.comments_edit.setPlainText(text)
        if event.kind in ("inserted", "removed", "moved", "reset"):
            self._emit_selection()
        self._validate_timer.start()

    # ------------------------------------------------------------------------------------------------
    # validation
    # ------------------------------------------------------------------------------------------------
    def validate(self) -> list[Any]:
        """Run the domain validation and colour the cells it names."""
        self.issues = []
        if self.db is not None:
            try:
                from vm_studio.model import validation

                self.issues = list(validation.validate_fiber_db(self.db))
            except ImportError:
                self.issues = []
        for model in self.models:
            model.set_issues(self.issues)
        self.validation_panel.set_issues(self.issues)
        n = len(self.issues)
        self.sheets.setTabText(ISSUES_TAB, f"Issues ({n})" if n else "Issues")
        return self.issues

    def apply_fix(self, issue: Any, fix: Any) -> None:
        """Apply a validation fix (one undoable command); a fix that cannot apply is refused."""
        try:
            self.push(fix.make_command())
        except ValueError as exc:
            self.refuse(str(exc), "Fix not applied")

    def go_to_issue(self, issue: Any) -> None:
        """Show the sheet and select the cell an issue names (a fibre type's value or a global)."""
        location = issue.location
        key = location.get("field")
        if "global" in location:
            for sheet, (model, view) in enumerate(
                (
                    (self.globals_model, self.globals_view),
                    (self.coefficient_globals_model, self.coefficient_globals_view),
                )
            ):
                if model.row_of(key) >= 0:
                    self.sheets.setCurrentIndex(sheet)
                    view.setCurrentIndex(model.index(model.row_of(key), 0))
                    view.setFocus()
                    return
            return
        column = location.get("index")
        if column is None or self.db is None or not 0 <= int(column) < len(self.db.types):
            return
        for sheet, model in enumerate((self.first_level_model, self.coefficient_model)):
            if key is not None and model.row_of(key) >= 0:
                self.sheets.setCurrentIndex(sheet)
                view = self.type_views[sheet]
                view.setCurrentIndex(model.index(model.row_of(key), int(column)))
                view.setFocus()
                return

    # ------------------------------------------------------------------------------------------------
    # messages
    # ------------------------------------------------------------------------------------------------
    def refuse(self, message: str, title: str = "Value not accepted") -> None:
        """Tell the user an entry was refused (the old value stays)."""
        self.last_error = message
        self.status_message.emit(message)
        if self.show_message_boxes:
            box = QMessageBox(QMessageBox.Icon.Warning, title, message, QMessageBox.StandardButton.Ok, self)
            box.setObjectName("refusal_box")
            box.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
            self.message_box = box
            box.open()

    def _status(self, message: str) -> None:
        self.status_message.emit(message)

    # ------------------------------------------------------------------------------------------------
    # cell edits
    # ------------------------------------------------------------------------------------------------
    def parse_entry(self, key: str, text: Any) -> Any:
        """Typed value of an entry (``ValueError`` with a message if it is not acceptable).

        The rules of :func:`vm_studio.model.edits.parse_fiber_entry`: a positive V0.5 is refused with a
        message that names the negative value meant (the sign is never changed silently).
        """
        return edits.parse_fiber_entry(key, text)

    def request_edit(self, type_index: int | None, key: str, text: Any) -> bool:
        """Handle an edited cell: parse, check, ask the scaling question, push the command.

        Returns True when the value was changed now (False when refused, unchanged, or deferred to a
        scaling dialog, which pushes the command itself). A fibre-type name must be non-empty and
        unique: the command refuses it otherwise (spec 2.5).
        """
        db = self.db
        if db is None:
            return False
        try:
            value = self.parse_entry(key, text)
        except ValueError as exc:
            self.refuse(str(exc))
            return False
        old = db.globals[key] if type_index is None else db.types[type_index][key]
        if value == old and type(value) is type(old):
            return False
        request = None
        if type_index is None and key == "sarcomere_length_um":
            request = sarcomere_length_request(db, value)
        elif key == "v_half_l0_per_s":
            request = v_half_request(db, type_index, value)
        elif key == "f_half_pps":
            request = f_half_request(db, type_index, value)
        if request is not None:
            self.ask_scaling(request, lambda option: self._apply_scaling(option, type_index, key, value))
            return False
        return bool(self.push(self._single_edit(type_index, key, value)))

    def _single_edit(self, type_index: int | None, key: str, value: Any) -> Any:
        """The command for one cell (:func:`vm_studio.model.edits.fiber_cell_command`)."""
        return edits.fiber_cell_command(self.db, type_index, key, value)

    def _apply_scaling(self, option: Any, type_index: int | None, key: str, value: Any) -> None:
        if option is None:
            self._status("Edit cancelled; nothing changed")
            return
        if option.scales:
            self.push(commands.ApplyChanges(self.db, option.changes, text=f"Auto-scale: {option.label}"))
            self._status(f"Scaled {len(option.changes)} values in one step")
        else:
            self.push(self._single_edit(type_index, key, value))

    def ask_scaling(self, request: ScalingRequest, done: Callable[[Any], None]) -> None:
        """Ask a scaling question; ``done(option or None)`` is called with the answer.

        With :attr:`scaling_chooser` set the answer is immediate; otherwise a :class:`ScalingDialog` is
        opened non-modally (``open()``) and ``done`` runs when it closes.
        """
        if self.scaling_chooser is not None:
            choice = self.scaling_chooser(request)
            done(None if choice is None else request.options[choice])
            return
        dialog = ScalingDialog(request, self)
        dialog.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        dialog.help_requested.connect(lambda: show_help("scaling.md", self, anchor=request.help_anchor))
        self.scaling_dialog = dialog

        def finished(result: int) -> None:
            self.scaling_dialog = None
            done(dialog.selected_option() if result == QDialog.DialogCode.Accepted else None)

        dialog.finished.connect(finished)
        dialog.open()

    def push(self, command: Any) -> bool:
        """Apply ``command`` as one undoable edit; a command the model refuses changes nothing and
        its reason is shown (returns False)."""
        if self.document.push(command) is False:
            self.refuse(self.document.last_refusal or "the edit was refused")
            return False
        return True

    def commit_comments(self) -> None:
        """Store the database comments box (one undoable edit)."""
        if self.db is None:
            return
        text = self.comments_edit.toPlainText()
        if text != self.db.globals.get("comments", ""):
            self.push(commands.SetGlobal(self.db, "comments", text))

    # ------------------------------------------------------------------------------------------------
    # selection
    # ------------------------------------------------------------------------------------------------
    def current_view(self) -> SheetView:
        return (
            self.type_views[self.sheets.currentIndex()]
            if self.sheets.currentIndex() < 2
            else self.first_level_view
        )

    def selected_type_indices(self) -> list[int]:
        """Columns with a selected cell in the current sheet (sorted)."""
        view = self.current_view()
        columns = {index.column() for index in view.selectionModel().selectedIndexes()}
        n = len(self.db.types) if self.db is not None else 0
        return sorted(c for c in columns if c < n)

    def fully_selected_columns(self) -> list[int]:
        view = self.current_view()
        model = view.model()
        return [c for c in range(model.columnCount()) if view.selectionModel().isColumnSelected(c)]

    def select_types(self, indices: Sequence[int]) -> None:
        """Select whole columns ``indices`` in the current sheet."""
        view = self.current_view()
        view.clearSelection()
        selection = view.selectionModel()
        from PySide6.QtCore import QItemSelection, QItemSelectionModel

        items = QItemSelection()
        model = view.model()
        for c in indices:
            if 0 <= c < model.columnCount():
                items.select(model.index(0, c), model.index(model.rowCount() - 1, c))
        selection.select(items, QItemSelectionModel.SelectionFlag.Select)
        if indices:
            selection.setCurrentIndex(model.index(0, indices[0]), QItemSelectionModel.SelectionFlag.NoUpdate)

    def _emit_selection(self) -> None:
        self.selection_changed.emit(self.selected_type_indices() if self.db is not None else [])


__all__ = [
    "CLIPBOARD_MARKER",
    "FIBER_TYPES_MIME",
    "ISSUES_TAB",
    "FiberEditor",
    "ImportTypesDialog",
    "ScalingChooser",
    "SheetView",
    "fiber_types_from_mime",
    "fiber_types_to_mime",
]
