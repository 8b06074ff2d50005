"""The VM Studio main window: one tab per editor, File / Edit / Fit / Help menus, toolbar, status bar.

The window owns the documents (dev-contracts "Editor widgets and the main window"): the fibre-type
database (:class:`FiberDocument`) and the muscle database (:class:`MuscleDocument`). When a muscle
database is opened, the fibre-type editor shows the muscle database's own fibre-type database object
(``muscle_db.fiber_db``), so fibre-type edits reach the muscle sheet's derived columns.

Questions that would block (unsaved changes, file names) go through small replaceable callables
(:attr:`MainWindow.ask_unsaved`, :attr:`MainWindow.ask_save_path`, :attr:`MainWindow.ask_open_path`,
:attr:`MainWindow.ask_save_linked`) so that tests drive the window without modal dialogs.

The shipped databases open as templates (:attr:`Document.is_template`): their first Save asks for a new
file, no save ever writes into the shipped folder, and Save As starts in the user's last folder (or home).

The window's parts: the file actions and recent files (:mod:`vm_studio.gui.main_window_files`), and the
actions, menus, toolbar, Fit and Help wiring (:mod:`vm_studio.gui.main_window_menus`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import shiboken6
from PySide6.QtCore import QSettings, Qt
from PySide6.QtGui import QCloseEvent, QUndoGroup
from PySide6.QtWidgets import QMainWindow, QMessageBox, QTabWidget, QWidget

from vm_studio.gui.document import Document, FiberDocument, MuscleDocument, is_shipped
from vm_studio.gui.fiber_editor import FiberEditor
from vm_studio.gui.help_viewer import current_viewer
from vm_studio.gui.main_window_files import (
    DATABASES_DIR,
    MAX_RECENT,
    MainWindowFiles,
    _qt_ask_save_linked,
    _qt_ask_unsaved,
    unsaved_changes_box,
)
from vm_studio.gui.main_window_menus import TOOLBAR_LABEL_CHARS, MainWindowMenus, elide
from vm_studio.gui.muscle_editor import MuscleEditor
from vm_studio.gui.plot_labels import ElidedLabel
from vm_studio.model import edits
from vm_studio.model.fibertypes import FiberTypeDatabase

APP_NAME = "VM Studio"
DEFAULT_FIBER_DB = DATABASES_DIR / "human.yaml"
DEFAULT_MUSCLE_DB = DATABASES_DIR / "human_arm.yaml"
#: Widest the status bar's file name may get (px); the status messages keep the rest.
PATH_LABEL_WIDTH = 420


def home_dir() -> Path:
    """The user's home folder (where Save As starts for a shipped template before any save)."""
    return Path.home()


class MainWindow(MainWindowMenus, MainWindowFiles, QMainWindow):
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
        self.statusBar().showMessage(message, 10000)

    def _error(self, title: str, message: str) -> None:
        self.last_error = message
        self.show_status(message.splitlines()[0] if message else title)
        box = QMessageBox(QMessageBox.Icon.Critical, title, message, QMessageBox.StandardButton.Ok, self)
        box.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        box.open()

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
        return edits.muscles_using_type(muscle.db, type_name)

    def _on_muscle_fiber_db_changed(self, fiber_db: FiberTypeDatabase) -> None:
        """The muscle database was linked to another fibre-type database (spec 3.5): show that one."""
        if fiber_db is self.fiber_document.db:
            return
        path = fiber_db.path
        if path is None and self.muscle_document is not None and self.muscle_document.path is not None:
            path = (Path(self.muscle_document.path).parent / self.muscle_document.db.fiber_db_path).resolve()
        if self.fiber_document.dirty:
            self.show_status(
                f"{self.fiber_document.display_name()} has unsaved changes and is no longer shown"
            )
        self.set_fiber_document(FiberDocument(fiber_db, path, self))

    # ------------------------------------------------------------------------------------------------
    # opening at start-up, folders, close
    # ------------------------------------------------------------------------------------------------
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

    def user_dir(self) -> Path:
        """The folder the user last saved into (never the shipped folder), else the home folder."""
        last = self.settings.value("paths/last_dir", "")
        if last and Path(str(last)).is_dir() and not is_shipped(str(last)):
            return Path(str(last))
        return home_dir()

    def closeEvent(self, event: QCloseEvent) -> None:
        if self._confirm([self.fiber_document, self.muscle_document]):
            self.fiber_editor.curves.runner.wait(5000)
            viewer = current_viewer()
            if viewer is not None and viewer.parentWidget() is self:
                viewer.close()
            event.accept()
        else:
            event.ignore()


__all__ = [
    "APP_NAME",
    "DATABASES_DIR",
    "DEFAULT_FIBER_DB",
    "DEFAULT_MUSCLE_DB",
    "MAX_RECENT",
    "PATH_LABEL_WIDTH",
    "TOOLBAR_LABEL_CHARS",
    "MainWindow",
    "elide",
    "home_dir",
    "unsaved_changes_box",
]
