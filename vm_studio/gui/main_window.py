"""The VM Studio main window: one tab per editor, File / Edit / Help menus, toolbar, status bar.

The window owns the documents (dev-contracts "Editor widgets and the main window"): the fibre-type
database (:class:`FiberDocument`) and the muscle database (:class:`MuscleDocument`). When a muscle
database is opened, the fibre-type editor shows the muscle database's own fibre-type database object
(``muscle_db.fiber_db``), so fibre-type edits reach the muscle sheet's derived columns.

Questions that would block (unsaved changes, file names) go through small replaceable callables
(:attr:`MainWindow.ask_unsaved`, :attr:`MainWindow.ask_save_path`, :attr:`MainWindow.ask_open_path`,
:attr:`MainWindow.ask_save_linked`) so that tests drive the window without modal dialogs.

The shipped databases open as templates (:attr:`Document.is_template`): their first Save asks for a new
file, no save ever writes into the shipped folder, and Save As starts in the user's last folder (or home).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import shiboken6
from PySide6.QtCore import QSettings, Qt
from PySide6.QtGui import QAction, QCloseEvent, QKeySequence, QUndoGroup
from PySide6.QtWidgets import (
    QFileDialog,
    QMainWindow,
    QMenu,
    QMessageBox,
    QStyle,
    QTabWidget,
    QToolBar,
    QWidget,
)

import vm_studio
from vm_studio.data import databases_dir
from vm_studio.gui.document import Document, FiberDocument, MuscleDocument, fiber_link, is_shipped
from vm_studio.gui.fiber_editor import FiberEditor
from vm_studio.gui.help_viewer import current_viewer, show_help
from vm_studio.gui.muscle_editor import MuscleEditor
from vm_studio.gui.plot_panel import ElidedLabel
from vm_studio.gui.user_text import for_users
from vm_studio.model.fibertypes import FiberTypeDatabase

APP_NAME = "VM Studio"
#: Folder of the shipped databases.
DATABASES_DIR = databases_dir()
DEFAULT_FIBER_DB = DATABASES_DIR / "human.yaml"
DEFAULT_MUSCLE_DB = DATABASES_DIR / "human_arm.yaml"
MAX_RECENT = 8
#: Widest the status bar's file name may get (px); the status messages keep the rest.
PATH_LABEL_WIDTH = 420
#: Longest toolbar label of the undo/redo actions (characters, "…" included).
TOOLBAR_LABEL_CHARS = 22


def elide(text: str, limit: int) -> str:
    """``text`` cut to at most ``limit`` characters, ending in "…" when cut."""
    return text if len(text) <= limit else text[: max(limit - 1, 0)].rstrip() + "…"


def home_dir() -> Path:
    """The user's home folder (where Save As starts for a shipped template before any save)."""
    return Path.home()


def unsaved_changes_box(parent: QWidget | None, documents: Sequence[Document]) -> QMessageBox:
    """The Save / Discard / Cancel question listing every unsaved document.

    "Save" is the default button only when no listed document is a shipped template (saving one asks
    for a new file); otherwise "Cancel" is, so Enter never starts writing.
    """
    names = "\n".join(
        f"  • {d.display_name()} ({d.kind}{', shipped template' if d.is_template else ''})" for d in documents
    )
    note = (
        "\n\nShipped templates are not overwritten: saving one asks for a new file."
        if any(d.is_template for d in documents)
        else ""
    )
    box = QMessageBox(
        QMessageBox.Icon.Warning,
        "Unsaved changes",
        f"These databases have unsaved changes:\n{names}\n\nSave them before closing?{note}",
        QMessageBox.StandardButton.Save
        | QMessageBox.StandardButton.Discard
        | QMessageBox.StandardButton.Cancel,
        parent,
    )
    template = any(d.is_template for d in documents)
    box.setDefaultButton(QMessageBox.StandardButton.Cancel if template else QMessageBox.StandardButton.Save)
    box.setEscapeButton(QMessageBox.StandardButton.Cancel)
    return box


def _qt_ask_unsaved(parent: QWidget, documents: Sequence[Document]) -> str:
    """Modal Save / Discard / Cancel question; "save", "discard" or "cancel"."""
    answer = unsaved_changes_box(parent, documents).exec()
    return {
        QMessageBox.StandardButton.Save: "save",
        QMessageBox.StandardButton.Discard: "discard",
    }.get(QMessageBox.StandardButton(answer), "cancel")


def _qt_ask_save_linked(parent: QWidget, muscle_doc: Document, fiber_doc: Document) -> str:
    """Modal question before saving a muscle database whose fibre-type database has unsaved edits:
    "save" (save the fibre types first), "skip" (save only the muscles) or "cancel"."""
    box = QMessageBox(
        QMessageBox.Icon.Question,
        "Unsaved fibre types",
        f"{muscle_doc.display_name()} uses the fibre-type database {fiber_doc.display_name()}, "
        "which has unsaved changes.\n\nSave the fibre types first? (Otherwise the saved muscle database "
        "links the fibre-type file as it is on disk.)",
        QMessageBox.StandardButton.Save | QMessageBox.StandardButton.No | QMessageBox.StandardButton.Cancel,
        parent,
    )
    box.button(QMessageBox.StandardButton.Save).setText("Save fibre types first")
    box.button(QMessageBox.StandardButton.No).setText("Save muscles only")
    box.setDefaultButton(QMessageBox.StandardButton.Save)
    box.setEscapeButton(QMessageBox.StandardButton.Cancel)
    answer = QMessageBox.StandardButton(box.exec())
    return {QMessageBox.StandardButton.Save: "save", QMessageBox.StandardButton.No: "skip"}.get(
        answer, "cancel"
    )


class MainWindow(QMainWindow):
    """The main window.

    Parameters
    ----------
    settings
        Where recent files are kept (default: the user's VM Studio settings).
    """

    def __init__(self, settings: QSettings | None = None, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.settings = settings if settings is not None else QSettings("vm-studio", APP_NAME)
        self.ask_unsaved: Callable[[Sequence[Document]], str] = lambda docs: _qt_ask_unsaved(self, docs)
        self.ask_save_path: Callable[[Document], str | None] = self._qt_ask_save_path
        self.ask_open_path: Callable[[str], str | None] = self._qt_ask_open_path
        self.ask_save_linked: Callable[[Document, Document], str] = lambda m, f: _qt_ask_save_linked(
            self, m, f
        )
        self.last_error = ""
        self.resize(1480, 940)

        self.undo_group = QUndoGroup(self)
        self.fiber_document: FiberDocument = FiberDocument(FiberTypeDatabase(), None, self)
        self.muscle_document: MuscleDocument | None = None

        self.fiber_editor = FiberEditor(self.fiber_document)
        self.fiber_editor.status_message.connect(self.show_status)
        self.fiber_editor.type_users = self.muscles_using_type
        self.muscle_editor = MuscleEditor()
        self.tabs = QTabWidget()
        self.tabs.setObjectName("editor_tabs")
        self.tabs.setDocumentMode(True)
        self.tabs.addTab(self.fiber_editor, "Fibre types")
        self.tabs.addTab(self.muscle_editor, "Muscles")
        self.muscle_editor.status_message.connect(self.show_status)
        self.muscle_editor.fiber_database_changed.connect(self._on_muscle_fiber_db_changed)
        self.setCentralWidget(self.tabs)
        self._watch_document(self.fiber_document)

        self._make_actions()
        self._make_menus()
        self._make_toolbar()
        self.path_label = ElidedLabel("", bold=False, mode=Qt.TextElideMode.ElideMiddle)
        self.path_label.setMaximumWidth(PATH_LABEL_WIDTH)
        self.statusBar().addPermanentWidget(self.path_label, 1)
        self.tabs.currentChanged.connect(self._on_tab_changed)
        self.fit_dialog: Any = None
        self._watch_fit_context()
        self._on_tab_changed(self.tabs.currentIndex())

    # ------------------------------------------------------------------------------------------------
    # actions and menus
    # ------------------------------------------------------------------------------------------------
    def _action(
        self, text: str, slot: Callable[[], Any], shortcut: Any = None, icon: Any = None, tip: str = ""
    ) -> QAction:
        action = QAction(text, self)
        if icon is not None:
            action.setIcon(self.style().standardIcon(icon))
        if shortcut is not None:
            action.setShortcut(QKeySequence(shortcut))
        if tip:
            action.setStatusTip(tip)
            action.setToolTip(tip)
        action.triggered.connect(lambda _checked=False: slot())
        return action

    def _make_actions(self) -> None:
        sp = QStyle.StandardPixmap
        key = QKeySequence.StandardKey
        self.new_action = self._action(
            "&New", self.new_document, key.New, sp.SP_FileIcon, "New database of the current tab's kind"
        )
        self.open_fiber_action = self._action(
            "&Open fibre-type database…",
            lambda: self.open_fiber_db(),
            key.Open,
            sp.SP_DialogOpenButton,
            "Open a fibre-type database",
        )
        self.open_muscle_action = self._action(
            "Open &muscle database…",
            lambda: self.open_muscle_db(),
            "Ctrl+Shift+O",
            sp.SP_DirOpenIcon,
            "Open a muscle database (and its fibre-type database)",
        )
        self.save_action = self._action(
            "&Save", self.save_current, key.Save, sp.SP_DialogSaveButton, "Save the current tab's database"
        )
        self.save_as_action = self._action("Save &As…", lambda: self.save_current_as(), key.SaveAs)
        self.save_all_action = self._action(
            "Save a&ll",
            self.save_all,
            "Ctrl+Alt+S",
            tip="Save the fibre-type database and the muscle database",
        )
        self.quit_action = self._action("&Quit", self.close, key.Quit)
        self.undo_action = self.undo_group.createUndoAction(self, "&Undo")
        self.undo_action.setShortcut(QKeySequence(key.Undo))
        self.undo_action.setIcon(self.style().standardIcon(sp.SP_ArrowBack))
        self.redo_action = self.undo_group.createRedoAction(self, "&Redo")
        self.redo_action.setShortcut(QKeySequence(key.Redo))
        self.redo_action.setIcon(self.style().standardIcon(sp.SP_ArrowForward))
        self.undo_group.undoTextChanged.connect(lambda text: self._label_step(self.undo_action, "Undo", text))
        self.undo_group.redoTextChanged.connect(lambda text: self._label_step(self.redo_action, "Redo", text))
        self._label_step(self.undo_action, "Undo", "")
        self._label_step(self.redo_action, "Redo", "")
        self.cut_action = self._action(
            "Cu&t", lambda: self._route("edit_cut"), key.Cut, tip="Cut the selected fibre types / cells"
        )
        self.copy_action = self._action(
            "&Copy",
            lambda: self._route("edit_copy"),
            key.Copy,
            tip="Copy (tab-separated text and whole fibre types)",
        )
        self.paste_action = self._action(
            "&Paste",
            lambda: self._route("edit_paste"),
            key.Paste,
            tip="Paste fibre types or tab-separated cells",
        )
        self.insert_action = self._action(
            "&Insert", lambda: self._route("edit_insert"), "Ctrl+Shift+I", tip="Insert a new column / row"
        )
        self.delete_action = self._action(
            "&Delete",
            lambda: self._route("edit_delete"),
            "Ctrl+Del",
            sp.SP_TrashIcon,
            "Delete the selected columns / rows",
        )
        self.move_left_action = self._action(
            "Move &left / up",
            lambda: self._route("edit_move", -1),
            "Ctrl+Shift+Left",
            sp.SP_ArrowLeft,
            "Move the selection left / up",
        )
        self.move_right_action = self._action(
            "Move &right / down",
            lambda: self._route("edit_move", 1),
            "Ctrl+Shift+Right",
            sp.SP_ArrowRight,
            "Move the selection right / down",
        )
        self.fit_action = self._action(
            "Fit to &data…",
            self.open_fit_dialog,
            "Ctrl+Shift+F",
            tip="Estimate the current fibre type's or muscle's parameters from recordings",
        )
        self.help_action = self._action(
            "VM Studio &help",
            lambda: self.open_help("index.md"),
            key.HelpContents,
            sp.SP_DialogHelpButton,
            "Open the help screens",
        )

    @staticmethod
    def _label_step(action: QAction, verb: str, text: str) -> None:
        """Toolbar label of an undo/redo action: the verb and the step's text elided to
        :data:`TOOLBAR_LABEL_CHARS`; the menu keeps the whole text and the tooltip says it all."""
        full = f"{verb} {text}".strip()
        action.setIconText(elide(full, TOOLBAR_LABEL_CHARS))
        action.setToolTip(full if text else f"{verb} (nothing to {verb.lower()})")

    def _make_menus(self) -> None:
        bar = self.menuBar()
        file_menu = bar.addMenu("&File")
        file_menu.addAction(self.new_action)
        file_menu.addAction(self.open_fiber_action)
        file_menu.addAction(self.open_muscle_action)
        self.recent_menu = QMenu("Open &recent", self)
        self.recent_menu.aboutToShow.connect(self._fill_recent_menu)
        file_menu.addMenu(self.recent_menu)
        file_menu.addSeparator()
        file_menu.addAction(self.save_action)
        file_menu.addAction(self.save_as_action)
        file_menu.addAction(self.save_all_action)
        file_menu.addSeparator()
        file_menu.addAction(self.quit_action)
        self._fill_recent_menu()

        edit_menu = bar.addMenu("&Edit")
        for action in (
            self.undo_action,
            self.redo_action,
            None,
            self.cut_action,
            self.copy_action,
            self.paste_action,
            None,
            self.insert_action,
            self.delete_action,
            self.move_left_action,
            self.move_right_action,
        ):
            if action is None:
                edit_menu.addSeparator()
            else:
                edit_menu.addAction(action)

        self.editor_menus: list[tuple[QWidget, list[QMenu]]] = []
        for editor in (self.fiber_editor, self.muscle_editor):
            if editor is not None and hasattr(editor, "extra_menus"):
                menus = list(editor.extra_menus())
                for menu in menus:
                    bar.addMenu(menu)
                self.editor_menus.append((editor, menus))

        self.fit_menu = bar.addMenu("Fi&t")
        self.fit_menu.setToolTipsVisible(True)
        self.fit_menu.addAction(self.fit_action)
        self.fit_menu.aboutToShow.connect(self._update_fit_action)

        help_menu = bar.addMenu("&Help")
        help_menu.addAction(self.help_action)
        for page, title in (
            ("parameters.md", "&Parameters"),
            ("scaling.md", "&Scaling rules"),
            ("recruitment.md", "&Recruitment"),
            ("databases.md", "Shipped &databases"),
            ("model.md", "The &model"),
        ):
            help_menu.addAction(self._action(title, lambda p=page: self.open_help(p)))
        help_menu.addAction(self._action("&Fitting to data", lambda: self.open_help("fitting.md")))
        help_menu.addSeparator()
        help_menu.addAction(self._action("&About VM Studio", self.show_about))

    def _make_toolbar(self) -> None:
        toolbar = QToolBar("Main")
        toolbar.setObjectName("main_toolbar")
        toolbar.setToolButtonStyle(Qt.ToolButtonStyle.ToolButtonTextBesideIcon)
        toolbar.setMovable(False)
        for action in (
            self.new_action,
            self.open_fiber_action,
            self.open_muscle_action,
            self.save_action,
            None,
            self.undo_action,
            self.redo_action,
            None,
            self.insert_action,
            self.delete_action,
            self.move_left_action,
            self.move_right_action,
            None,
            self.help_action,
        ):
            if action is None:
                toolbar.addSeparator()
            else:
                toolbar.addAction(action)
        self.addToolBar(toolbar)
        self.toolbar = toolbar

    # ------------------------------------------------------------------------------------------------
    # current tab
    # ------------------------------------------------------------------------------------------------
    def current_editor(self) -> Any:
        widget = self.tabs.currentWidget()
        return widget if widget in (self.fiber_editor, self.muscle_editor) else None

    def current_document(self) -> Document | None:
        if self.tabs.currentWidget() is self.fiber_editor:
            return self.fiber_document
        if self.muscle_editor is not None and self.tabs.currentWidget() is self.muscle_editor:
            return self.muscle_document
        return None

    def _route(self, method: str, *args: Any) -> None:
        editor = self.current_editor()
        if editor is not None and hasattr(editor, method):
            getattr(editor, method)(*args)

    def _on_tab_changed(self, _index: int) -> None:
        editor = self.current_editor()
        for owner, menus in self.editor_menus:
            for menu in menus:
                menu.menuAction().setVisible(owner is editor)
        document = self.current_document()
        self.undo_group.setActiveStack(document.undo_stack if document is not None else None)
        has_editor = editor is not None
        for action in (
            self.cut_action,
            self.copy_action,
            self.paste_action,
            self.insert_action,
            self.delete_action,
            self.move_left_action,
            self.move_right_action,
            self.save_action,
            self.save_as_action,
        ):
            action.setEnabled(
                has_editor and (document is not None or action not in (self.save_action, self.save_as_action))
            )
        self._update_save_all()
        self._update_fit_action()
        self.update_title()

    def _update_save_all(self) -> None:
        self.save_all_action.setEnabled(
            any(d is not None and d.dirty for d in (self.fiber_document, self.muscle_document))
        )

    # ------------------------------------------------------------------------------------------------
    # fitting (docs/fitting.md "In the editors")
    # ------------------------------------------------------------------------------------------------
    def _watch_fit_context(self) -> None:
        """Keep the Fit action's state with the editors' current fibre type / muscle."""
        selection = getattr(self.fiber_editor, "selection_changed", None)
        if selection is not None:
            selection.connect(lambda *_: self._update_fit_action())
        table = getattr(self.muscle_editor, "table", None)
        if table is not None and table.selectionModel() is not None:
            table.selectionModel().currentRowChanged.connect(lambda *_: self._update_fit_action())

    def fit_target(self) -> tuple[str, Document, str] | str:
        """(kind, document, name) of what "Fit to data…" fits now, or why there is nothing to fit: the
        current tab's fibre type (the first selected column, else the current one) or muscle."""
        editor = self.current_editor()
        if editor is None:
            return "Open a fibre-type or muscle editor tab first"
        if editor is self.fiber_editor:
            db = self.fiber_document.db
            columns = list(editor.selected_type_indices())
            if not columns:
                current = editor.current_view().currentIndex()
                columns = [current.column()] if current.isValid() else []
            columns = [c for c in columns if 0 <= c < len(db.types)]
            if not columns:
                return "Select a fibre type (a column of the sheet) to fit"
            name = db.types[columns[0]].name
            return ("fiber", self.fiber_document, name) if name else "Name the fibre type before fitting it"
        document = self.muscle_document
        row = editor.current_row() if document is not None else None
        if document is None or row is None:
            return "Select a muscle (a row of the sheet) to fit"
        name = document.db.muscles[row].name
        if not name or sum(m.name == name for m in document.db.muscles) != 1:
            return "The muscle to fit needs a unique name"
        return "muscle", document, name

    def _update_fit_action(self) -> None:
        if not hasattr(self, "fit_action"):
            return
        target = self.fit_target()
        ok = not isinstance(target, str)
        self.fit_action.setEnabled(ok)
        if isinstance(target, str):
            tip = target
        else:
            what = "fibre type" if target[0] == "fiber" else "muscle"
            tip = f"Estimate parameters of {what} {target[2]} from recordings"
        self.fit_action.setToolTip(tip)
        self.fit_action.setStatusTip(tip)

    def open_fit_dialog(self) -> Any:
        """Open the "Fit to data…" dialog for the current tab's fibre type or muscle (None, with a status
        message, when nothing is selected)."""
        from vm_studio.gui.fit_dialog import FitDialog

        target = self.fit_target()
        if isinstance(target, str):
            self.show_status(target)
            return None
        kind, document, name = target
        dialog = FitDialog(document, kind, name, self)
        dialog.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        dialog.resize(min(1120, max(self.width() - 40, 800)), min(740, max(self.height() - 40, 560)))
        dialog.finished.connect(lambda _result: setattr(self, "fit_dialog", None))
        self.fit_dialog = dialog
        dialog.open()
        return dialog

    # ------------------------------------------------------------------------------------------------
    # documents
    # ------------------------------------------------------------------------------------------------
    def _watch_document(self, document: Document) -> None:
        self.undo_group.addStack(document.undo_stack)
        document.dirty_changed.connect(self._on_document_state)
        document.path_changed.connect(self._on_document_state)
        document.undo_stack.indexChanged.connect(self._on_document_state)

    def _drop_document(self, document: Document | None) -> None:
        if document is not None:
            self.undo_group.removeStack(document.undo_stack)
            document.deleteLater()

    def _on_document_state(self, *_args: Any) -> None:
        if shiboken6.isValid(self) and shiboken6.isValid(self.tabs):
            self._update_save_all()
            self.update_title()

    def update_title(self) -> None:
        document = self.current_document()
        if document is None:
            self.setWindowTitle(APP_NAME)
            self.path_label.set_full_text("") if hasattr(self, "path_label") else None
            return
        mark = "*" if document.dirty else ""
        template = " (shipped template)" if document.is_template else ""
        self.setWindowTitle(f"{APP_NAME} — {document.display_name()}{template}{mark}")
        if hasattr(self, "path_label"):
            if document.is_template:
                self.path_label.set_full_text(
                    f"Shipped template {document.path.name}: Save asks for a new file", str(document.path)
                )
            else:
                text = str(document.path) if document.path else "not saved yet"
                self.path_label.set_full_text(text, text)

    def show_status(self, message: str) -> None:
        self.statusBar().showMessage(for_users(message), 10000)

    def _error(self, title: str, message: str) -> None:
        message = for_users(message)
        self.last_error = message
        self.show_status(message.splitlines()[0] if message else title)
        box = QMessageBox(QMessageBox.Icon.Critical, title, message, QMessageBox.StandardButton.Ok, self)
        box.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        box.open()

    def _confirm(self, documents: Sequence[Document | None]) -> bool:
        """Ask about unsaved ``documents``; True when it is fine to drop them."""
        dirty = [d for d in documents if d is not None and d.dirty]
        if not dirty:
            return True
        answer = self.ask_unsaved(dirty)
        if answer == "discard":
            return True
        if answer == "save":
            return self._save_in_order(dirty)
        return False

    def _save_in_order(self, documents: Sequence[Document]) -> bool:
        """Save fibre-type databases before muscle databases (the muscle file links the saved one).

        A muscle database whose link changed because its fibre-type database was saved to a new file
        is saved as well, so the files on disk stay linked.
        """
        ordered = sorted(documents, key=lambda d: not isinstance(d, FiberDocument))
        for document in ordered:
            if document.dirty and not self.save_document(document, ask_linked=False):
                return False
        muscle = self.muscle_document
        relinked = muscle is not None and muscle not in ordered and muscle.dirty
        if relinked and any(isinstance(d, FiberDocument) and d.db is muscle.db.fiber_db for d in ordered):
            return self.save_document(muscle, ask_linked=False)
        return True

    def set_fiber_document(self, document: FiberDocument) -> None:
        old = self.fiber_document
        self.fiber_document = document
        self._watch_document(document)
        self.fiber_editor.set_document(document)
        if old is not document:
            self._drop_document(old)
        self._on_tab_changed(self.tabs.currentIndex())

    def set_muscle_document(self, document: MuscleDocument | None) -> None:
        old = self.muscle_document
        self.muscle_document = document
        if document is not None:
            self._watch_document(document)
        if self.muscle_editor is not None and hasattr(self.muscle_editor, "set_document"):
            self.muscle_editor.set_document(document)
        if old is not None and old is not document:
            self._drop_document(old)
        self._on_tab_changed(self.tabs.currentIndex())

    def muscles_using_type(self, type_name: str) -> list[str]:
        """Names of the muscles of the open muscle database that use fibre type ``type_name``, when that
        database is linked to the fibre-type database being edited."""
        muscle = self.muscle_document
        if muscle is None or muscle.db.fiber_db is not self.fiber_document.db:
            return []
        return [
            m.name
            for m in muscle.db.muscles
            if type_name in m.composition
            and (m.composition[type_name].n_units > 0 or m.composition[type_name].fraction > 0)
        ]

    def _on_muscle_fiber_db_changed(self, fiber_db: Any) -> None:
        """The muscle database was linked to another fibre-type database (spec 3.5): show that one."""
        if fiber_db is self.fiber_document.db:
            return
        path = getattr(fiber_db, "path", None)
        if path is None and self.muscle_document is not None and self.muscle_document.path is not None:
            path = (Path(self.muscle_document.path).parent / self.muscle_document.db.fiber_db_path).resolve()
        if self.fiber_document.dirty:
            self.show_status(
                f"{self.fiber_document.display_name()} has unsaved changes and is no longer shown"
            )
        self.set_fiber_document(FiberDocument(fiber_db, path, self))

    def open_fiber_db(self, path: str | Path | None = None) -> bool:
        """Open a fibre-type database into the fibre-type tab (asks about unsaved edits first)."""
        if path is None:
            path = self.ask_open_path("fiber")
            if not path:
                return False
        if not self._confirm([self.fiber_document]):
            return False
        try:
            document = FiberDocument.open(path, self)
        except Exception as exc:
            self._error("Cannot open the fibre-type database", str(exc))
            return False
        self.set_fiber_document(document)
        self.add_recent("fiber", path)
        linked = self.muscle_document is not None and self.muscle_document.db.fiber_db is document.db
        if self.muscle_document is not None and not linked:
            self.show_status(
                f"Opened {Path(path).name}; the open muscle database keeps using its own fibre-type database"
            )
        else:
            self.show_status(f"Opened {path}")
        self.tabs.setCurrentWidget(self.fiber_editor)
        return True

    def open_muscle_db(self, path: str | Path | None = None) -> bool:
        """Open a muscle database; the fibre-type tab then shows its linked fibre-type database."""
        if path is None:
            path = self.ask_open_path("muscle")
            if not path:
                return False
        if not self._confirm([self.muscle_document, self.fiber_document]):
            return False
        try:
            document = MuscleDocument.open(path, self)
        except Exception as exc:
            self._error("Cannot open the muscle database", str(exc))
            return False
        fiber_db = document.db.fiber_db
        fiber_path = getattr(fiber_db, "path", None)
        if fiber_path is None and document.db.fiber_db_path:
            fiber_path = (Path(path).parent / document.db.fiber_db_path).resolve()
        self.set_fiber_document(FiberDocument(fiber_db, fiber_path, self))
        self.set_muscle_document(document)
        self.add_recent("muscle", path)
        self.show_status(f"Opened {path} (fibre types from {Path(fiber_path).name if fiber_path else '?'})")
        if self.muscle_editor is not None:
            self.tabs.setCurrentWidget(self.muscle_editor)
        return True

    def open_initial(
        self, fiber_db_path: str | Path | None = None, muscle_db_path: str | Path | None = None
    ) -> None:
        """Open what ``vm-studio gui [FIBER_DB] [MUSCLE_DB]`` names, or the shipped human databases."""
        if fiber_db_path is None and muscle_db_path is None:
            fiber_db_path = DEFAULT_FIBER_DB if DEFAULT_FIBER_DB.is_file() else None
            muscle_db_path = DEFAULT_MUSCLE_DB if DEFAULT_MUSCLE_DB.is_file() else None
        if muscle_db_path is not None:
            self.open_muscle_db(muscle_db_path)
        linked = self.fiber_document.path
        if fiber_db_path is not None and (
            linked is None or Path(linked).resolve() != Path(fiber_db_path).resolve()
        ):
            self.open_fiber_db(fiber_db_path)
        self.tabs.setCurrentWidget(self.fiber_editor)

    def new_document(self) -> None:
        """New database of the current tab's kind."""
        if self.tabs.currentWidget() is self.fiber_editor:
            if not self._confirm([self.fiber_document]):
                return
            self.set_fiber_document(FiberDocument(FiberTypeDatabase(), None, self))
            self.show_status("New fibre-type database (Insert adds a fibre type)")
            return
        if self.muscle_editor is None:
            return
        if not self._confirm([self.muscle_document]):
            return
        from vm_studio.model.muscles import MuscleDatabase

        fiber_path = self.fiber_document.path
        db = MuscleDatabase(self.fiber_document.db, fiber_db_path=fiber_path.name if fiber_path else "")
        self.set_muscle_document(MuscleDocument(db, None, self))
        self.show_status("New muscle database using the open fibre-type database")

    def save_document(
        self, document: Document, path: str | Path | None = None, ask_linked: bool = True
    ) -> bool:
        """Save ``document`` (to ``path``, its own path, or one asked for); False if not saved.

        A shipped template (or a document without a file) asks for a path; a path in the shipped
        databases folder is refused. Saving the muscle database whose linked fibre-type database has
        unsaved edits first offers to save that one (``ask_linked``).
        """
        if path is None and (document.path is None or document.is_template):
            path = self.ask_save_path(document)
            if not path:
                return False
        target = Path(path) if path else document.path
        if is_shipped(target):
            self._error(
                "Save refused",
                f"{target} is in the shipped databases folder; the shipped databases are read-only "
                "templates. Save under another folder (File > Save As).",
            )
            return False
        if ask_linked and isinstance(document, MuscleDocument) and not self._offer_linked_save(document):
            return False
        try:
            saved = document.save(path)
        except Exception as exc:
            self._error("Save failed", f"Could not save {document.display_name()}:\n{exc}")
            return False
        kind = "fiber" if isinstance(document, FiberDocument) else "muscle"
        self.add_recent(kind, saved)
        self.settings.setValue("paths/last_dir", str(Path(saved).resolve().parent))
        if isinstance(document, FiberDocument):
            self._relink_muscles(document)
        elif hasattr(self.muscle_editor, "refresh_top_bar"):
            self.muscle_editor.refresh_top_bar()
        self.show_status(f"Saved {saved}")
        self.update_title()
        return True

    def _linked_fiber_document(self, muscle_document: Document) -> FiberDocument | None:
        fiber = self.fiber_document
        return fiber if fiber.db is getattr(muscle_document.db, "fiber_db", None) else None

    def _offer_linked_save(self, muscle_document: Document) -> bool:
        """Before a muscle save: offer to save its unsaved fibre-type database; False to stop."""
        fiber = self._linked_fiber_document(muscle_document)
        if fiber is None or not fiber.dirty:
            return True
        answer = self.ask_save_linked(muscle_document, fiber)
        if answer == "save":
            return self.save_document(fiber)
        return answer == "skip"

    def _relink_muscles(self, fiber_document: FiberDocument) -> None:
        """After the linked fibre-type database moved to another file, the muscle database's link
        changes too (an undoable edit, so the muscle file is marked unsaved)."""
        from vm_studio.model import commands

        muscle = self.muscle_document
        if muscle is None or muscle.db.fiber_db is not fiber_document.db or fiber_document.path is None:
            return
        if muscle.path is None or muscle.is_template:
            return  # its first save asks for a file and writes the link then
        link = fiber_link(fiber_document.path, muscle.path)
        if link != muscle.db.fiber_db_path:
            muscle.push(commands.SetDatabaseField(muscle.db, "fiber_db_path", link))

    def save_current(self) -> bool:
        document = self.current_document()
        return False if document is None else self.save_document(document)

    def save_current_as(self, path: str | Path | None = None) -> bool:
        document = self.current_document()
        if document is None:
            return False
        if path is None:
            path = self.ask_save_path(document)
            if not path:
                return False
        return self.save_document(document, path)

    def save_all(self) -> bool:
        """Save every open database with unsaved edits (fibre types first); False if one was not saved."""
        documents = [d for d in (self.fiber_document, self.muscle_document) if d is not None and d.dirty]
        ok = self._save_in_order(documents)
        self._update_save_all()
        return ok

    # ------------------------------------------------------------------------------------------------
    # file names (replaceable for tests)
    # ------------------------------------------------------------------------------------------------
    def _start_dir(self) -> str:
        document = self.current_document()
        if document is not None and document.path is not None:
            return str(Path(document.path).parent)
        return str(DATABASES_DIR)

    def user_dir(self) -> Path:
        """The folder the user last saved into (never the shipped folder), else the home folder."""
        last = self.settings.value("paths/last_dir", "")
        if last and Path(str(last)).is_dir() and not is_shipped(str(last)):
            return Path(str(last))
        return home_dir()

    def save_start_path(self, document: Document) -> str:
        """Where the Save As dialog starts for ``document``: its own file, unless that is a shipped
        template or there is none; then the template's (or a default) name in :meth:`user_dir`."""
        if document.path is not None and not document.is_template:
            return str(document.path)
        name = document.path.name if document.path is not None else "untitled.yaml"
        return str(self.user_dir() / name)

    def _qt_ask_save_path(self, document: Document) -> str | None:
        start = self.save_start_path(document)
        path, _ = QFileDialog.getSaveFileName(self, f"Save {document.kind} as", start, document.file_filter)
        if path and not Path(path).suffix:
            path += ".yaml"
        return path or None

    def _qt_ask_open_path(self, kind: str) -> str | None:
        label = FiberDocument.file_filter if kind == "fiber" else MuscleDocument.file_filter
        title = "Open fibre-type database" if kind == "fiber" else "Open muscle database"
        path, _ = QFileDialog.getOpenFileName(self, title, self._start_dir(), label)
        return path or None

    # ------------------------------------------------------------------------------------------------
    # recent files
    # ------------------------------------------------------------------------------------------------
    def recent_files(self, kind: str) -> list[str]:
        value = self.settings.value(f"recent/{kind}", [])
        if isinstance(value, str):
            value = [value]
        return [str(v) for v in (value or [])]

    def add_recent(self, kind: str, path: str | Path) -> None:
        entry = str(Path(path).resolve())
        files = [f for f in self.recent_files(kind) if f != entry]
        self.settings.setValue(f"recent/{kind}", [entry, *files][:MAX_RECENT])
        self.settings.sync()

    def _fill_recent_menu(self) -> None:
        self.recent_menu.clear()
        any_entry = False
        for kind, label, opener in (
            ("fiber", "fibre types", self.open_fiber_db),
            ("muscle", "muscles", self.open_muscle_db),
        ):
            for entry in self.recent_files(kind):
                action = self.recent_menu.addAction(f"{Path(entry).name}  ({label})  —  {Path(entry).parent}")
                action.triggered.connect(lambda _c=False, p=entry, o=opener: o(p))
                any_entry = True
        if not any_entry:
            self.recent_menu.addAction("(no recent files)").setEnabled(False)

    # ------------------------------------------------------------------------------------------------
    # help, about, close
    # ------------------------------------------------------------------------------------------------
    def open_help(self, page: str = "index.md") -> Any:
        return show_help(page, self)

    def show_about(self) -> None:
        box = QMessageBox(
            QMessageBox.Icon.Information,
            "About VM Studio",
            f"VM Studio {vm_studio.__version__}\n\nA re-creation of Virtual Muscle "
            "(Cheng, Brown & Loeb 2000, "
            "J Neurosci Methods 101:117-130) for motor-control research.",
            QMessageBox.StandardButton.Ok,
            self,
        )
        box.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        box.open()

    def closeEvent(self, event: QCloseEvent) -> None:
        if self._confirm([self.fiber_document, self.muscle_document]):
            self.fiber_editor.curves.runner.wait(5000)
            viewer = current_viewer()
            if viewer is not None and viewer.parentWidget() is self:
                viewer.close()
            event.accept()
        else:
            event.ignore()
