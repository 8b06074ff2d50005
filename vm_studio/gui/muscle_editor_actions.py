"""The Edit and "Model" menu actions of the muscle editor (BuildMuscles, spec 3.3-3.5).

:class:`MuscleEditActions` is a part of :class:`~vm_studio.gui.muscle_editor.MuscleEditor` (its base
class): copy, cut, paste, insert, delete and move of muscle rows (docs/dev-contracts.md, "Editor
widgets and the main window"), importing muscles, linking another fibre-type database, the recruitment
mode and the distribution of units. What an edit means comes from :mod:`vm_studio.model.edits` and
:mod:`vm_studio.model.clipboard`; each edit is one command (or macro) on the document's undo stack.
Questions to the user are the ``ask_*`` functions of :mod:`vm_studio.gui.muscle_questions`.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from PySide6.QtCore import QMimeData
from PySide6.QtGui import QAction, QActionGroup, QGuiApplication
from PySide6.QtWidgets import QMenu

from vm_studio.gui import muscle_questions as questions
from vm_studio.gui.document import fiber_link
from vm_studio.gui.export_dialog import FMU, PYTHON_PACKAGE
from vm_studio.gui.muscle_table_model import DERIVED_KEYS, header_text
from vm_studio.model import clipboard, commands, edits, storage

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


def copy_header_names() -> tuple[str, ...]:
    """First cells that mark a pasted header line (ours, or a spreadsheet's)."""
    return (header_text("name").replace("\n", " "), "name", "Muscle name")


class MuscleEditActions:
    """Edit-menu and Model-menu actions of the muscle editor (mixed into ``MuscleEditor``).

    Uses the editor's ``_db``, ``_document``, ``table``, ``table_model``, ``selected_rows``,
    ``current_row``, ``select_rows``, ``_push``, ``_say``, ``_refuse``, ``_start_dir`` and the Model
    menu's export actions (:class:`~vm_studio.gui.muscle_editor_export.MuscleExportActions`).
    """

    # -- Edit menu ----------------------------------------------------------------------------------
    def edit_copy(self: Any) -> bool:
        """Copy the selected muscles: tab-separated text (spreadsheets) and whole muscles (VM Studio)."""
        rows = self.selected_rows()
        if not rows:
            self._say("Nothing to copy: select muscles first")
            return False
        keys = self.table_model.column_keys()
        block = [[header_text(k) for k in keys]]
        block += [[self.table_model.edit_text(row, k) for k in keys] for row in rows]
        mime = QMimeData()
        mime.setText(clipboard.format_block(block) + "\n")
        payload = storage.dumps_muscles([self._db.muscles[r] for r in rows])
        mime.setData(MUSCLE_MIME, payload.encode("utf-8"))
        QGuiApplication.clipboard().setMimeData(mime)
        self._say(f"Copied {len(rows)} muscle(s)")
        return True

    def edit_cut(self: Any) -> bool:
        rows = self.selected_rows()
        if not rows or not self.edit_copy():
            return False
        return bool(self._remove_rows(rows, "Cut muscles"))

    def edit_delete(self: Any) -> bool:
        rows = self.selected_rows()
        if not rows:
            self._say("Nothing to delete: select muscles first")
            return False
        return bool(self._remove_rows(rows, "Delete muscles"))

    def _remove_rows(self: Any, rows: list[int], text: str) -> bool:
        if not self._push(edits.delete_muscles(self._db, rows, text)):
            return False
        if self._db.muscles:
            self.select_rows([min(rows[0], len(self._db.muscles) - 1)])
        self._say(f"{text}: {len(rows)} row(s)")
        return True

    def _insert_position(self: Any) -> int:
        row = self.current_row()
        return len(self._db.muscles) if row is None else int(row)

    def edit_insert(self: Any) -> bool:
        """Insert a blank muscle (spec 3.1) above the current row (at the end when none)."""
        if self._db is None:
            return False
        at = self._insert_position()
        muscle = edits.new_muscle(self._db)
        if not self._push(commands.InsertMuscle(self._db, at, muscle)):
            return False
        self.select_rows([at])
        self._say(f"Inserted muscle {muscle.name!r} at row {at + 1}")
        return True

    def edit_move(self: Any, offset: int) -> bool:
        """Move the selected rows up (offset < 0) or down by ``offset`` rows (one undo step)."""
        rows = self.selected_rows()
        if not rows or offset == 0:
            return False
        command = edits.move_muscles(self._db, rows, offset)
        if command is None:
            self._say("Cannot move past the first or last row")
            return False
        if not self._push(command):
            return False
        self.select_rows([r + offset for r in rows])
        return True

    def edit_paste(self: Any) -> bool:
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
            return bool(self.insert_muscles(muscles, self._insert_position(), "Paste muscles"))
        if not text.strip():
            self._say("The clipboard is empty")
            return False
        return bool(self.paste_text(text))

    # -- multi-row helpers --------------------------------------------------------------------------
    def insert_muscles(self: Any, muscles: list[Any], at: int, text: str) -> bool:
        """Insert copies of ``muscles`` at row ``at`` (names made unique), one undo step."""
        copies = edits.muscle_copies(muscles, self._db)
        if not copies.items or not self._push(edits.insert_muscles(self._db, copies.items, at, text)):
            return False
        self.select_rows(list(range(at, at + len(copies.items))))
        unknown = edits.unknown_types(muscles, self._db.fiber_db)
        note = f"{text}: {len(copies.items)} muscle(s)" + copies.renamed_note("; renamed ")
        if unknown:
            note += f"; fibre types not in this database: {', '.join(unknown)} (see Issues)"
        self._say(note)
        return True

    def paste_text(self: Any, text: str) -> bool:
        """Paste a tab-separated block at the current cell (spec 3.5 paste; spreadsheets), through
        :func:`vm_studio.model.clipboard.muscle_paste`: one undo step, or nothing and a message."""
        grid = clipboard.without_header(clipboard.parse_block(text), copy_header_names())
        if not grid:
            return False
        index = self.table.currentIndex()
        if index.isValid():
            row0, col0 = index.row(), index.column()
        else:
            row0, col0 = len(self._db.muscles), 0
        try:
            command = clipboard.muscle_paste(
                self._db, self.table_model, grid, row0, col0, DERIVED_KEYS, header_text
            )
        except clipboard.PasteError as exc:
            self._refuse(str(exc))
            return False
        if command is None:
            self._say("Nothing to paste (the values are the same)")
            return False
        if not self._push(command):
            return False
        self._say(f"Pasted {len(grid)} row(s)")
        return True

    # -- import / fibre-type database ---------------------------------------------------------------
    def import_muscles(
        self: Any, path: str | os.PathLike | None = None, names: list[str] | None = None
    ) -> bool:
        """Copy muscles from another muscle database file (spec 3.5 import), one undo step."""
        if self._db is None:
            return False
        if path is None:
            path = questions.ask_muscle_db_path(self, self._start_dir())
            if not path:
                return False
        try:
            other = storage.load_muscle_db(path)
        except (OSError, ValueError) as exc:
            self._refuse(f"cannot import from {path}: {exc}")
            return False
        available = [m.name for m in other.muscles]
        if names is None:
            names = questions.ask_import_names(self, available)
            if names is None:
                return False
        chosen = [other.muscles[available.index(n)] for n in names if n in available]
        if not chosen:
            self._say("No muscles imported")
            return False
        return bool(self.insert_muscles(chosen, len(self._db.muscles), "Import muscles"))

    def relative_fiber_path(self: Any, path: str | os.PathLike) -> str:
        """How this muscle file links ``path`` (:func:`~vm_studio.gui.document.fiber_link`: relative when
        short, absolute otherwise); absolute while the muscle database has no file."""
        doc_path = self._document.path if self._document is not None else None
        if doc_path:
            return fiber_link(path, doc_path)
        return Path(path).resolve().as_posix()

    def change_fiber_database(
        self: Any, path: str | os.PathLike | None = None, mapping: dict[str, str] | None = None
    ) -> bool:
        """Link another fibre-type database (spec 3.5), asking the type mapping; one undo step."""
        if self._db is None:
            return False
        if path is None:
            path = questions.ask_fiber_db_path(self, self._start_dir())
            if not path:
                return False
        try:
            new_db = storage.load_fiber_db(path)
        except (OSError, ValueError) as exc:
            self._refuse(f"cannot load the fibre-type database {path}: {exc}")
            return False
        if mapping is None:
            mapping = questions.ask_type_mapping(self, self._db, new_db, Path(path).name)
            if mapping is None:
                self._say("Fibre-type database unchanged (cancelled)")
                return False
        command = commands.Retarget(self._db, new_db, self.relative_fiber_path(path), mapping)
        if not self._push(command):
            return False
        self._say(f"Linked fibre-type database {Path(path).name}")
        return True

    # -- Model menu ---------------------------------------------------------------------------------
    def _build_menu(self: Any) -> None:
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

    def _update_actions(self: Any) -> None:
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

    def _on_mode_combo(self: Any, _index: int) -> None:
        if self._syncing:
            return
        mode = self.mode_combo.currentData()
        if mode:
            self.set_recruitment_mode(mode)

    def set_recruitment_mode(self: Any, mode: str) -> bool:
        """Set the muscle database's recruitment mode (spec 4, 6) - one undo step."""
        if self._db is None or mode == self._db.recruitment_mode:
            return False
        ok = bool(self._push(commands.SetDatabaseField(self._db, "recruitment_mode", mode)))
        if ok:
            self._say(f"Recruitment mode: {RECRUITMENT_LABELS.get(mode, mode)}")
        else:
            self._update_top_bar()
        return ok

    def distribute_selected(self: Any, method: str, g: float | None = None) -> bool:
        """Re-apportion every type of the selected muscles (spec 3.3); if all muscles are selected, the
        method also becomes the database default for new entries (:func:`vm_studio.model.edits.
        distribute_units`). One undo step."""
        rows = self.selected_rows()
        if not rows:
            self._say("Select the muscles to distribute first")
            return False
        if method == "geometric" and g is None:
            g = questions.ask_geometric(self)
            if g is None:
                return False
        try:
            command = edits.distribute_units(self._db, rows, method, g)
        except ValueError as exc:
            self._refuse(str(exc))
            return False
        if not self._push(command):
            return False
        self._say(f"Distributed the units of {len(rows)} muscle(s): {method}")
        return True


__all__ = ["DISTRIBUTE_LABELS", "MUSCLE_MIME", "RECRUITMENT_LABELS", "MuscleEditActions", "copy_header_names"]
