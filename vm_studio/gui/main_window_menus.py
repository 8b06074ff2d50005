"""Actions, menus and toolbar of the main window, with its Fit and Help wiring.

:class:`MainWindowMenus` is a part of :class:`~vm_studio.gui.main_window.MainWindow` (its base class):
the File / Edit / Fit / Help menus and the toolbar, Edit actions routed to the current editor, the undo
and redo actions of the window's undo group (toolbar labels elided to :data:`TOOLBAR_LABEL_CHARS`), the
"Fit to data…" action kept in step with the current fibre type or muscle (docs/fitting.md "In the
editors"), and the help screens and About box.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from PySide6.QtCore import Qt
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QMenu, QMessageBox, QStyle, QToolBar, QWidget

import vm_studio
from vm_studio.gui.document import Document
from vm_studio.gui.help_viewer import show_help

#: Longest toolbar label of the undo/redo actions (characters, "…" included).
TOOLBAR_LABEL_CHARS = 22


def elide(text: str, limit: int) -> str:
    """``text`` cut to at most ``limit`` characters, ending in "…" when cut."""
    return text if len(text) <= limit else text[: max(limit - 1, 0)].rstrip() + "…"


class MainWindowMenus:
    """Actions, menus, toolbar, Fit and Help of the main window (mixed into ``MainWindow``).

    Uses the window's ``undo_group``, ``fiber_editor``, ``muscle_editor``, ``fiber_document``,
    ``muscle_document``, ``current_editor``, ``show_status`` and the file actions of
    :class:`~vm_studio.gui.main_window_files.MainWindowFiles`.
    """

    # -- actions and menus ---------------------------------------------------------------------------

    def _action(
        self: Any, text: str, slot: Callable[[], Any], shortcut: Any = None, icon: Any = None, tip: str = ""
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

    def _make_actions(self: Any) -> None:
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

    def _make_menus(self: Any) -> None:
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

    def _make_toolbar(self: Any) -> None:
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

    # -- fitting (docs/fitting.md "In the editors") ---------------------------------------------------
    def _watch_fit_context(self: Any) -> None:
        """Keep the Fit action's state with the editors' current fibre type / muscle."""
        self.fiber_editor.selection_changed.connect(lambda *_: self._update_fit_action())
        table = self.muscle_editor.table
        if table.selectionModel() is not None:
            table.selectionModel().currentRowChanged.connect(lambda *_: self._update_fit_action())

    def fit_target(self: Any) -> tuple[str, Document, str] | str:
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

    def _update_fit_action(self: Any) -> None:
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

    def open_fit_dialog(self: Any) -> Any:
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

    # -- help and about ------------------------------------------------------------------------------
    def open_help(self: Any, page: str = "index.md") -> Any:
        return show_help(page, self)

    def show_about(self: Any) -> None:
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
