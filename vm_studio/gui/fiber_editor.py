"""The fibre-type editor (BuildFiberTypes, spec 1.4 and 2).

A researcher sees each fibre type as a column, edits it like a spreadsheet and sees what the change does
to the fibre's force. Two sheets - the first level (name, rank, V0.5, f0.5, fmin, fmax, comments, with the
global sarcomere length, specific tension and viscosity beside it) and the coefficients of every element
(with the global FPE1/FPE2/FSE coefficients) - and below them the live curves and a protocol lab of
isolated-fibre experiments (:class:`~vm_studio.gui.protocol_lab.ProtocolLab`).

No model logic here: values are parsed by :func:`vm_studio.model.schema.parse_value`, scaling comes
from :mod:`vm_studio.model.scaling`, validation from :mod:`vm_studio.model.validation`, and every edit
is a command of :mod:`vm_studio.model.commands` pushed on the document's undo stack.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from PySide6.QtCore import QEvent, QMimeData, QObject, Qt, QTimer, Signal
from PySide6.QtGui import QAction, QGuiApplication, QKeySequence
from PySide6.QtWidgets import (
    QAbstractItemView,
    QDialog,
    QDialogButtonBox,
    QFileDialog,
    QGroupBox,
    QHeaderView,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QMenu,
    QMessageBox,
    QPlainTextEdit,
    QSplitter,
    QTableView,
    QTabWidget,
    QVBoxLayout,
    QWidget,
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
    import_rescale_request,
    sarcomere_length_request,
    v_half_request,
)
from vm_studio.gui.user_text import for_users
from vm_studio.gui.validation_panel import ValidationPanel
from vm_studio.model import commands, schema, storage
from vm_studio.model.errors import VMFileError
from vm_studio.model.fibertypes import FiberType

#: Index of the issue list among the sheets (First level, Coefficients, Issues).
ISSUES_TAB = 2

#: Clipboard format carrying whole fibre types with every coefficient (STYLE.md habit 7).
FIBER_TYPES_MIME = "application/x-vm-studio-fiber-types"
#: Text that marks VM Studio clipboard content pasted as plain text.
CLIPBOARD_MARKER = getattr(storage, "CLIPBOARD_FORMAT", "vm-studio-clipboard")

#: ``chooser(request) -> option index or None`` answers a scaling question without a dialog (tests,
#: scripting). None = show the dialog.
ScalingChooser = Callable[[ScalingRequest], int | None]


def unique_name(base: str, existing: Sequence[str]) -> str:
    """``base`` or ``base_2``, ``base_3``... whichever is not in ``existing``."""
    base = base or "type"
    if base not in existing:
        return base
    n = 2
    while f"{base}_{n}" in existing:
        n += 1
    return f"{base}_{n}"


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


class _FocusOutFilter(QObject):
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


class FiberEditor(QWidget):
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
        self.comments_edit.installEventFilter(_FocusOutFilter(self.commit_comments, self))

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
        previous = getattr(self, "_attached_db", None)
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
        location = getattr(issue, "location", {}) or {}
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
        message = for_users(message)
        self.last_error = message
        self.status_message.emit(message)
        if self.show_message_boxes:
            box = QMessageBox(QMessageBox.Icon.Warning, title, message, QMessageBox.StandardButton.Ok, self)
            box.setObjectName("refusal_box")
            box.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
            self.message_box = box
            box.open()

    def _status(self, message: str) -> None:
        self.status_message.emit(for_users(message))

    # ------------------------------------------------------------------------------------------------
    # cell edits
    # ------------------------------------------------------------------------------------------------
    def parse_entry(self, key: str, text: Any) -> Any:
        """Typed value of an entry (``ValueError`` with a message if it is not acceptable).

        V0.5 is a shortening velocity and must be negative; a positive entry is refused with a message
        that names the negative value meant (the sign is never changed silently).
        """
        if key == "v_half_l0_per_s" and isinstance(text, str):
            stripped = text.strip()
            try:
                positive = float(stripped) > 0
            except ValueError:
                positive = False
            if positive:
                raise ValueError(
                    f"V0.5 is a shortening velocity and must be negative (L0/s): {stripped} is not "
                    f"accepted. Did you mean -{stripped.lstrip('+')}?"
                )
        group = "global" if key in schema.GLOBALS else None
        return schema.parse_value(key, text, group)

    def request_edit(self, type_index: int | None, key: str, text: Any) -> bool:
        """Handle an edited cell: parse, check, ask the scaling question, push the command.

        Returns True when the value was changed now (False when refused, unchanged, or deferred to a
        scaling dialog, which pushes the command itself).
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
        if key == "name" and type_index is not None:
            if not value:
                self.refuse("A fibre type needs a name (empty names are not allowed)")
                return False
            if any(ft["name"] == value for i, ft in enumerate(db.types) if i != type_index):
                self.refuse(f"A fibre type named {value!r} exists already; names must be unique")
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
        self.push(self._single_edit(type_index, key, value))
        return True

    def _single_edit(self, type_index: int | None, key: str, value: Any) -> Any:
        """The command for one cell (SetTypeValue recomputes V0.5 after an FV edit itself, spec 2.5)."""
        if type_index is None:
            return commands.SetGlobal(self.db, key, value)
        return commands.SetTypeValue(self.db, type_index, key, value)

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
            self.refuse(str(getattr(self.document, "last_refusal", "") or "the edit was refused"))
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

    def _insert_position(self) -> int:
        selected = self.selected_type_indices()
        if selected:
            return selected[0]
        current = self.current_view().currentIndex()
        return current.column() if current.isValid() else len(self.db.types)

    # ------------------------------------------------------------------------------------------------
    # Edit menu (dev-contracts "Editor widgets")
    # ------------------------------------------------------------------------------------------------
    def _selection_tsv(self) -> str:
        view = self.current_view()
        indexes = view.selectionModel().selectedIndexes()
        if not indexes:
            return ""
        rows = sorted({i.row() for i in indexes})
        columns = sorted({i.column() for i in indexes})
        model = view.model()
        chosen = {(i.row(), i.column()) for i in indexes}
        lines = []
        for r in rows:
            if model.key_at(r) is None:
                continue
            cells = []
            for c in columns:
                text = model.data(model.index(r, c), Qt.ItemDataRole.EditRole) if (r, c) in chosen else ""
                cells.append(str(text).replace("\t", " ").replace("\n", " "))
            lines.append("\t".join(cells))
        return "\n".join(lines)

    def edit_copy(self) -> None:
        """Copy the selected cells as tab-separated text; whole columns also as fibre types."""
        if self.db is None:
            return
        tsv = self._selection_tsv()
        columns = self.fully_selected_columns()
        types = [self.db.types[c] for c in columns]
        mime = (
            fiber_types_to_mime(types, self.db.globals["sarcomere_length_um"], tsv) if types else QMimeData()
        )
        if not types:
            mime.setText(tsv)
        QGuiApplication.clipboard().setMimeData(mime)
        if types:
            self._status(f"Copied fibre type(s) {', '.join(ft['name'] for ft in types)}")
        else:
            self._status("Copied cells")

    def edit_cut(self) -> None:
        """Copy the selected fibre types and delete them (cells: copy only)."""
        if self.db is None:
            return
        self.edit_copy()
        if self.fully_selected_columns():
            self.delete_types(self.fully_selected_columns(), text="Cut fibre types")

    def edit_paste(self) -> None:
        """Paste fibre types (VM Studio clipboard) before the current column, or tab-separated cells."""
        if self.db is None:
            return
        mime = QGuiApplication.clipboard().mimeData()
        found = fiber_types_from_mime(mime)
        if found is not None:
            types, source_um = found
            self.insert_fiber_types(types, self._insert_position(), source_um, text="Paste fibre types")
            return
        text = mime.text() if mime is not None else ""
        if text:
            self.paste_text(text)

    def paste_text(self, text: str) -> bool:
        """Paste tab-separated text (from a spreadsheet) into the current sheet at the current cell.

        All cells are parsed first; if any is refused nothing changes. The whole paste is one undo step.
        """
        view = self.current_view()
        model = view.model()
        start = view.currentIndex()
        if not start.isValid():
            indexes = view.selectionModel().selectedIndexes()
            start = min(indexes, key=lambda i: (i.row(), i.column())) if indexes else model.index(0, 0)
        grid = [line.split("\t") for line in text.rstrip("\n").split("\n")]
        edits: list[tuple[int, str, Any]] = []
        row = start.row()
        names = list(self.db.names())
        for line in grid:
            while model.key_at(row) is None and row < model.rowCount():
                row += 1  # skip group title rows
            key = model.key_at(row)
            if key is None:
                break
            for offset, cell in enumerate(line):
                column = start.column() + offset
                if column >= model.columnCount():
                    break
                try:
                    value = self.parse_entry(key, cell)
                except ValueError as exc:
                    self.refuse(f"Paste refused (row {param_name(key)}, column {column + 1}): {exc}")
                    return False
                if key == "name":
                    if not value:
                        self.refuse("Paste refused: empty fibre-type name")
                        return False
                    names[column] = value
                edits.append((column, key, value))
            row += 1
        if len(set(names)) != len(names):
            self.refuse("Paste refused: fibre-type names would not be unique")
            return False
        cmds = [
            commands.SetTypeValue(self.db, column, key, value)
            for column, key, value in edits
            if self.db.types[column][key] != value
        ]
        if not cmds:
            return False
        self.push(commands.Macro(f"Paste {len(cmds)} values", cmds))
        self._status(f"Pasted {len(cmds)} values")
        return True

    def edit_insert(self) -> None:
        """Insert a new fibre type (human S defaults, spec 1.3) before the current column."""
        if self.db is None:
            return
        index = self._insert_position()
        ft = FiberType.new_default(unique_name("new_type", self.db.names()))
        self.push(commands.InsertType(self.db, index, ft))
        self.select_types([index])
        self._status(f"Inserted fibre type {ft['name']}")

    def edit_delete(self) -> None:
        """Delete the selected fibre-type columns with all their coefficients."""
        if self.db is None:
            return
        self.delete_types(self.selected_type_indices())

    def delete_types(self, indices: Sequence[int], text: str = "Delete fibre types") -> None:
        if not indices:
            self._status("Select the fibre-type columns to delete")
            return
        names = [self.db.types[i]["name"] for i in indices]
        if not self._confirm_delete(names):
            self._status("Nothing deleted")
            return
        cmds = [commands.RemoveType(self.db, i) for i in sorted(indices, reverse=True)]
        self.push(cmds[0] if len(cmds) == 1 else commands.Macro(text, cmds))
        self._status(f"Deleted fibre type(s) {', '.join(names)}")

    def _confirm_delete(self, names: Sequence[str]) -> bool:
        """True when no muscle uses the types ``names``, or the user agrees to delete them anyway."""
        if self.type_users is None:
            return True
        used = {name: self.type_users(name) for name in names}
        used = {name: muscles for name, muscles in used.items() if muscles}
        if not used:
            return True
        lines = []
        for name, muscles in used.items():
            listing = ", ".join(muscles[:6]) + (f" and {len(muscles) - 6} more" if len(muscles) > 6 else "")
            lines.append(
                f"  • {name}: used by {len(muscles)} muscle{'s' if len(muscles) != 1 else ''} ({listing})"
            )
        message = (
            "These fibre types are used by muscles of the open muscle database:\n"
            + "\n".join(lines)
            + "\n\nDelete them anyway? Those muscles then refer to a missing fibre type (an error in "
            "their Issues list) until you undo or link another type."
        )
        return bool(self.confirm("Delete fibre types in use?", message))

    def _qt_confirm(self, title: str, message: str) -> bool:
        answer = QMessageBox.question(
            self,
            title,
            message,
            QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.No,
            QMessageBox.StandardButton.No,
        )
        return answer == QMessageBox.StandardButton.Yes

    def edit_move(self, offset: int) -> None:
        """Move the selected columns ``offset`` places (negative = left)."""
        if self.db is None or offset == 0:
            return
        indices = self.selected_type_indices()
        if not indices:
            return
        n = len(self.db.types)
        if min(indices) + offset < 0 or max(indices) + offset >= n:
            return
        order = sorted(indices, reverse=offset > 0)
        cmds = [commands.MoveType(self.db, i, i + offset) for i in order]
        self.push(cmds[0] if len(cmds) == 1 else commands.Macro("Move fibre types", cmds))
        self.select_types([i + offset for i in indices])

    # ------------------------------------------------------------------------------------------------
    # inserting types from elsewhere (paste, import)
    # ------------------------------------------------------------------------------------------------
    def insert_fiber_types(
        self, types: Sequence[FiberType], index: int, source_um: float | None, text: str
    ) -> None:
        """Insert copies of ``types`` at ``index`` as one undo step, renaming clashes and offering the
        FL rescale of spec 2.1 when the source sarcomere length differs."""
        copies = []
        names = list(self.db.names())
        renamed = []
        for ft in types:
            copy = ft.copy()
            new_name = unique_name(copy["name"], names)
            if new_name != copy["name"]:
                renamed.append(f"{copy['name']} → {new_name}")
                copy["name"] = new_name
            names.append(new_name)
            copies.append(copy)

        def finish(option: Any) -> None:
            if option is None:
                self._status(f"{text}: cancelled")
                return
            if option.scales:
                for copy, changes in zip(copies, option.changes, strict=True):
                    for key, _old, new in changes:
                        copy[key] = new
            cmds = [commands.InsertType(self.db, index + k, copy) for k, copy in enumerate(copies)]
            self.push(cmds[0] if len(cmds) == 1 else commands.Macro(text, cmds))
            self.select_types(list(range(index, index + len(copies))))
            note = f" (renamed {', '.join(renamed)})" if renamed else ""
            scaled = " with FL rescaled" if option.scales else ""
            self._status(f"{text}: {', '.join(c['name'] for c in copies)}{scaled}{note}")

        request = None
        if source_um is not None:
            request = import_rescale_request(
                copies, float(source_um), float(self.db.globals["sarcomere_length_um"])
            )
        if request is None:
            from vm_studio.gui.scaling_dialogs import ScalingOption

            finish(ScalingOption("unchanged", [[] for _ in copies], [], False))
        else:
            self.ask_scaling(request, finish)

    def import_from_file(self, path: str | Path | None = None, names: Sequence[str] | None = None) -> None:
        """Import fibre types from another database file (File dialog / type list when not given)."""
        if self.db is None:
            return
        if path is None:
            chosen, _ = QFileDialog.getOpenFileName(
                self,
                "Import fibre types from",
                str(self._browse_dir()),
                "VM Studio fibre-type database (*.yaml *.yml)",
            )
            if not chosen:
                return
            path = chosen
        try:
            other = storage.load_fiber_db(path)
        except Exception as exc:  # VMFileError or OSError: show what is wrong, change nothing
            self.refuse(str(exc), title="Cannot import")
            return
        if not other.types:
            self.refuse(f"{Path(path).name} has no fibre types", title="Cannot import")
            return
        source_um = other.globals["sarcomere_length_um"]

        def do_import(selected: Sequence[str]) -> None:
            types = [other.type_by_name(n) for n in selected]
            if types:
                self.insert_fiber_types(
                    types, len(self.db.types), source_um, text=f"Import from {Path(path).name}"
                )

        if names is not None:
            do_import(names)
            return
        dialog = ImportTypesDialog(Path(path).name, other.names(), self)
        dialog.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        self.import_dialog = dialog
        dialog.accepted.connect(lambda: do_import(dialog.checked_names()))
        dialog.open()

    def _browse_dir(self) -> Path:
        if self.document is not None and self.document.path is not None:
            return Path(self.document.path).parent
        from vm_studio.data import databases_dir

        return databases_dir()

    # ------------------------------------------------------------------------------------------------
    # menus
    # ------------------------------------------------------------------------------------------------
    def extra_menus(self) -> list[QMenu]:
        """The "Fibre types" menu (import, sheets, checks) for the main window's menu bar."""
        if self._menus is None:
            menu = QMenu("F&ibre types", self)
            self.import_action = QAction("&Import fibre types from file…", self)
            self.import_action.setShortcut(QKeySequence("Ctrl+I"))
            self.import_action.triggered.connect(lambda: self.import_from_file())
            menu.addAction(self.import_action)
            menu.addSeparator()
            show_first = QAction("Show &first level", self, shortcut=QKeySequence("Ctrl+1"))
            show_first.triggered.connect(lambda: self.sheets.setCurrentIndex(0))
            show_coefficients = QAction("Show &coefficients", self, shortcut=QKeySequence("Ctrl+2"))
            show_coefficients.triggered.connect(lambda: self.sheets.setCurrentIndex(1))
            menu.addAction(show_first)
            menu.addAction(show_coefficients)
            menu.addSeparator()
            check = QAction("Check the database", self)
            check.triggered.connect(self.show_issues)
            menu.addAction(check)
            self._menus = [menu]
        return self._menus

    def show_issues(self) -> None:
        issues = self.validate()
        text = (
            "No problems found."
            if not issues
            else "\n".join(f"{i.severity}: {for_users(i.message)}" for i in issues)
        )
        box = QMessageBox(
            QMessageBox.Icon.Information,
            "Fibre-type database check",
            text,
            QMessageBox.StandardButton.Ok,
            self,
        )
        box.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        box.open()
        self._status(f"{len(issues)} problem(s) found" if issues else "No problems found")


def param_name(key: str) -> str:
    try:
        return schema.PARAMS[key].symbol
    except KeyError:
        return key
