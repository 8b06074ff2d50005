"""File actions of the main window: open, new, save, save as, save all, and the recent-files menu.

:class:`MainWindowFiles` is a part of :class:`~vm_studio.gui.main_window.MainWindow` (its base class).
Questions that would block go through the window's replaceable callables (``ask_unsaved``,
``ask_save_path``, ``ask_open_path``, ``ask_save_linked``); the modal Qt versions are here. A shipped
template's first save asks for a new file, and no save ever writes into the shipped databases folder.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from PySide6.QtWidgets import QFileDialog, QMessageBox, QWidget

from vm_studio.data import databases_dir
from vm_studio.gui.document import Document, FiberDocument, MuscleDocument, fiber_link, is_shipped
from vm_studio.model.fibertypes import FiberTypeDatabase

#: Folder of the shipped databases.
DATABASES_DIR = databases_dir()
MAX_RECENT = 8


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


class MainWindowFiles:
    """Open / new / save / recent-files actions of the main window (mixed into ``MainWindow``).

    Uses the window's ``fiber_document``, ``muscle_document``, ``fiber_editor``, ``muscle_editor``,
    ``tabs``, ``settings``, ``recent_menu``, ``ask_*`` callables, ``current_document``, ``user_dir``,
    ``set_fiber_document``, ``set_muscle_document``, ``show_status``, ``_error``, ``update_title`` and
    ``_update_save_all``.
    """

    # -- open and new --------------------------------------------------------------------------------
    def _read_document(
        self: Any, document_class: type[Document], kind: str, path: str | Path | None, drops: list[Any]
    ) -> tuple[Any, str | Path] | None:
        """Read the ``kind`` database at ``path`` (asked for when None) once the unsaved ``drops`` may go:
        (document, path), or None when cancelled or unreadable (the error is shown)."""
        if path is None:
            path = self.ask_open_path(kind)
            if not path:
                return None
        if not self._confirm(drops):
            return None
        try:
            document = document_class.open(path, self)
        except Exception as exc:
            what = "fibre-type" if kind == "fiber" else "muscle"
            self._error(f"Cannot open the {what} database", str(exc))
            return None
        return document, path

    def open_fiber_db(self: Any, path: str | Path | None = None) -> bool:
        """Open a fibre-type database into the fibre-type tab (asks about unsaved edits first)."""
        read = self._read_document(FiberDocument, "fiber", path, [self.fiber_document])
        if read is None:
            return False
        document, path = read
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

    def open_muscle_db(self: Any, path: str | Path | None = None) -> bool:
        """Open a muscle database; the fibre-type tab then shows its linked fibre-type database."""
        read = self._read_document(
            MuscleDocument, "muscle", path, [self.muscle_document, self.fiber_document]
        )
        if read is None:
            return False
        document, path = read
        fiber_db = document.db.fiber_db
        fiber_path = fiber_db.path
        if fiber_path is None and document.db.fiber_db_path:
            fiber_path = (Path(path).parent / document.db.fiber_db_path).resolve()
        self.set_fiber_document(FiberDocument(fiber_db, fiber_path, self))
        self.set_muscle_document(document)
        self.add_recent("muscle", path)
        self.show_status(f"Opened {path} (fibre types from {Path(fiber_path).name if fiber_path else '?'})")
        if self.muscle_editor is not None:
            self.tabs.setCurrentWidget(self.muscle_editor)
        return True

    def new_document(self: Any) -> None:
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

    # -- save ----------------------------------------------------------------------------------------
    def save_document(
        self: Any, document: Document, path: str | Path | None = None, ask_linked: bool = True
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

    def _linked_fiber_document(self: Any, muscle_document: MuscleDocument) -> FiberDocument | None:
        fiber = self.fiber_document
        return fiber if fiber.db is muscle_document.db.fiber_db else None

    def _offer_linked_save(self: Any, muscle_document: MuscleDocument) -> bool:
        """Before a muscle save: offer to save its unsaved fibre-type database; False to stop."""
        fiber = self._linked_fiber_document(muscle_document)
        if fiber is None or not fiber.dirty:
            return True
        answer = self.ask_save_linked(muscle_document, fiber)
        if answer == "save":
            return self.save_document(fiber)
        return answer == "skip"

    def _relink_muscles(self: Any, fiber_document: FiberDocument) -> None:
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

    def save_current(self: Any) -> bool:
        document = self.current_document()
        return False if document is None else self.save_document(document)

    def save_current_as(self: Any, path: str | Path | None = None) -> bool:
        document = self.current_document()
        if document is None:
            return False
        if path is None:
            path = self.ask_save_path(document)
            if not path:
                return False
        return self.save_document(document, path)

    def save_all(self: Any) -> bool:
        """Save every open database with unsaved edits (fibre types first); False if one was not saved."""
        documents = [d for d in (self.fiber_document, self.muscle_document) if d is not None and d.dirty]
        ok = self._save_in_order(documents)
        self._update_save_all()
        return ok

    def _confirm(self: Any, documents: Sequence[Document | None]) -> bool:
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

    def _save_in_order(self: Any, documents: Sequence[Document]) -> bool:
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

    # -- file names (replaceable for tests) ----------------------------------------------------------
    def _start_dir(self: Any) -> str:
        document = self.current_document()
        if document is not None and document.path is not None:
            return str(Path(document.path).parent)
        return str(DATABASES_DIR)

    def save_start_path(self: Any, document: Document) -> str:
        """Where the Save As dialog starts for ``document``: its own file, unless that is a shipped
        template or there is none; then the template's (or a default) name in :meth:`user_dir`."""
        if document.path is not None and not document.is_template:
            return str(document.path)
        name = document.path.name if document.path is not None else "untitled.yaml"
        return str(self.user_dir() / name)

    def _qt_ask_save_path(self: Any, document: Document) -> str | None:
        start = self.save_start_path(document)
        path, _ = QFileDialog.getSaveFileName(self, f"Save {document.kind} as", start, document.file_filter)
        if path and not Path(path).suffix:
            path += ".yaml"
        return path or None

    def _qt_ask_open_path(self: Any, kind: str) -> str | None:
        label = FiberDocument.file_filter if kind == "fiber" else MuscleDocument.file_filter
        title = "Open fibre-type database" if kind == "fiber" else "Open muscle database"
        path, _ = QFileDialog.getOpenFileName(self, title, self._start_dir(), label)
        return path or None

    # -- recent files --------------------------------------------------------------------------------
    def recent_files(self: Any, kind: str) -> list[str]:
        value = self.settings.value(f"recent/{kind}", [])
        if isinstance(value, str):
            value = [value]
        return [str(v) for v in (value or [])]

    def add_recent(self: Any, kind: str, path: str | Path) -> None:
        entry = str(Path(path).resolve())
        files = [f for f in self.recent_files(kind) if f != entry]
        self.settings.setValue(f"recent/{kind}", [entry, *files][:MAX_RECENT])
        self.settings.sync()

    def _fill_recent_menu(self: Any) -> None:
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
