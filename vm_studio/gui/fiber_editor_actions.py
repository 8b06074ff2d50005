"""The Edit and "Fibre types" menu actions of the fibre-type editor (spec 1.4, 2.1).

:class:`FiberEditActions` is a part of :class:`~vm_studio.gui.fiber_editor.FiberEditor` (its base
class): copy, cut, paste, insert, delete and move of fibre-type columns (docs/dev-contracts.md,
"Editor widgets and the main window"), inserting types pasted or imported from another database, and
the editor's own menu. What an edit means comes from :mod:`vm_studio.model.edits` and
:mod:`vm_studio.model.clipboard`; each edit is one command pushed on the document's undo stack.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from PySide6.QtCore import QMimeData, Qt
from PySide6.QtGui import QAction, QGuiApplication, QKeySequence
from PySide6.QtWidgets import QFileDialog, QMenu, QMessageBox

from vm_studio.gui.fiber_editor_widgets import ImportTypesDialog, fiber_types_from_mime, fiber_types_to_mime
from vm_studio.gui.scaling_dialogs import ScalingOption, import_rescale_request
from vm_studio.model import clipboard, edits, storage
from vm_studio.model.fibertypes import FiberType


class FiberEditActions:
    """Edit-menu and menu actions of the fibre-type editor (mixed into ``FiberEditor``).

    Uses the editor's ``db``, ``document``, ``current_view``, ``selected_type_indices``,
    ``fully_selected_columns``, ``select_types``, ``push``, ``refuse``, ``_status``, ``ask_scaling``,
    ``type_users``, ``confirm``, ``sheets`` and ``validate``.
    """

    _menus: list[QMenu] | None

    def _insert_position(self: Any) -> int:
        selected = self.selected_type_indices()
        if selected:
            return int(selected[0])
        current = self.current_view().currentIndex()
        return current.column() if current.isValid() else len(self.db.types)

    # -- Edit menu (dev-contracts "Editor widgets") -------------------------------------------------
    def _selection_tsv(self: Any) -> str:
        view = self.current_view()
        model = view.model()
        chosen = {(i.row(), i.column()) for i in view.selectionModel().selectedIndexes()}
        return clipboard.selection_block(
            chosen,
            lambda r, c: model.data(model.index(r, c), Qt.ItemDataRole.EditRole),
            skip_row=lambda r: model.key_at(r) is None,
        )

    def edit_copy(self: Any) -> None:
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

    def edit_cut(self: Any) -> None:
        """Copy the selected fibre types and delete them (cells: copy only)."""
        if self.db is None:
            return
        self.edit_copy()
        if self.fully_selected_columns():
            self.delete_types(self.fully_selected_columns(), text="Cut fibre types")

    def edit_paste(self: Any) -> None:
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

    def paste_text(self: Any, text: str) -> bool:
        """Paste tab-separated text (from a spreadsheet) into the current sheet at the current cell.

        All cells are parsed first (:func:`vm_studio.model.clipboard.fiber_paste`); if any is refused
        nothing changes. The whole paste is one undo step.
        """
        view = self.current_view()
        model = view.model()
        start = view.currentIndex()
        if not start.isValid():
            indexes = view.selectionModel().selectedIndexes()
            start = min(indexes, key=lambda i: (i.row(), i.column())) if indexes else model.index(0, 0)
        row_keys = [model.key_at(r) for r in range(model.rowCount())]
        try:
            command = clipboard.fiber_paste(
                self.db, row_keys, clipboard.parse_block(text), start.row(), start.column(), self.parse_entry
            )
        except clipboard.PasteError as exc:
            self.refuse(str(exc))
            return False
        if command is None:
            return False
        self.push(command)
        self._status(f"Pasted {len(command.commands)} values")
        return True

    def edit_insert(self: Any) -> None:
        """Insert a new fibre type (human S defaults, spec 1.3) before the current column."""
        if self.db is None:
            return
        index = self._insert_position()
        ft = edits.new_fiber_type(self.db)
        self.push(edits.insert_fiber_types(self.db, [ft], index, "Insert fibre type"))
        self.select_types([index])
        self._status(f"Inserted fibre type {ft['name']}")

    def edit_delete(self: Any) -> None:
        """Delete the selected fibre-type columns with all their coefficients."""
        if self.db is None:
            return
        self.delete_types(self.selected_type_indices())

    def delete_types(self: Any, indices: Sequence[int], text: str = "Delete fibre types") -> None:
        """Delete the columns ``indices`` as one undo step, asking first when muscles use them."""
        if not indices:
            self._status("Select the fibre-type columns to delete")
            return
        names = [self.db.types[i]["name"] for i in indices]
        if not self._confirm_delete(names):
            self._status("Nothing deleted")
            return
        self.push(edits.delete_fiber_types(self.db, indices, text))
        self._status(f"Deleted fibre type(s) {', '.join(names)}")

    def _confirm_delete(self: Any, names: Sequence[str]) -> bool:
        """True when no muscle uses the types ``names``, or the user agrees to delete them anyway."""
        if self.type_users is None:
            return True
        used = edits.types_in_use(names, self.type_users)
        if not used:
            return True
        return bool(self.confirm("Delete fibre types in use?", edits.delete_used_types_question(used)))

    def _qt_confirm(self: Any, title: str, message: str) -> bool:
        answer = QMessageBox.question(
            self,
            title,
            message,
            QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.No,
            QMessageBox.StandardButton.No,
        )
        return bool(answer == QMessageBox.StandardButton.Yes)

    def edit_move(self: Any, offset: int) -> None:
        """Move the selected columns ``offset`` places (negative = left)."""
        if self.db is None or offset == 0:
            return
        indices = self.selected_type_indices()
        command = edits.move_fiber_types(self.db, indices, offset)
        if command is None:
            return
        self.push(command)
        self.select_types([i + offset for i in indices])

    # -- inserting types from elsewhere (paste, import) ---------------------------------------------
    def insert_fiber_types(
        self: Any, types: Sequence[FiberType], index: int, source_um: float | None, text: str
    ) -> None:
        """Insert copies of ``types`` at ``index`` as one undo step, renaming clashes and offering the
        FL rescale of spec 2.1 when the source sarcomere length differs."""
        copies = edits.fiber_type_copies(types, self.db)

        def finish(option: Any) -> None:
            if option is None:
                self._status(f"{text}: cancelled")
                return
            if option.scales:
                for copy, changes in zip(copies.items, option.changes, strict=True):
                    for key, _old, new in changes:
                        copy[key] = new
            self.push(edits.insert_fiber_types(self.db, copies.items, index, text))
            self.select_types(list(range(index, index + len(copies.items))))
            note = f" ({copies.renamed_note('renamed ')})" if copies.renamed else ""
            scaled = " with FL rescaled" if option.scales else ""
            self._status(f"{text}: {', '.join(c['name'] for c in copies.items)}{scaled}{note}")

        request = None
        if source_um is not None:
            request = import_rescale_request(
                copies.items, float(source_um), float(self.db.globals["sarcomere_length_um"])
            )
        if request is None:
            finish(ScalingOption("unchanged", [[] for _ in copies.items], [], False))
        else:
            self.ask_scaling(request, finish)

    def import_from_file(
        self: Any, path: str | Path | None = None, names: Sequence[str] | None = None
    ) -> None:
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
        source_name = Path(path).name

        def do_import(selected: Sequence[str]) -> None:
            types = [other.type_by_name(n) for n in selected]
            if types:
                self.insert_fiber_types(
                    types, len(self.db.types), source_um, text=f"Import from {source_name}"
                )

        if names is not None:
            do_import(names)
            return
        dialog = ImportTypesDialog(source_name, other.names(), self)
        dialog.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        self.import_dialog = dialog
        dialog.accepted.connect(lambda: do_import(dialog.checked_names()))
        dialog.open()

    def _browse_dir(self: Any) -> Path:
        if self.document is not None and self.document.path is not None:
            return Path(self.document.path).parent
        from vm_studio.data import databases_dir

        return databases_dir()

    # -- menus --------------------------------------------------------------------------------------
    def extra_menus(self: Any) -> list[QMenu]:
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

    def show_issues(self: Any) -> None:
        """Run the validation and show its issues in a message box (and a count in the status bar)."""
        issues = self.validate()
        text = "No problems found." if not issues else "\n".join(f"{i.severity}: {i.message}" for i in issues)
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


__all__ = ["FiberEditActions"]
