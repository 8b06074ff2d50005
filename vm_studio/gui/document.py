"""Open documents: a database, its file, and its undo stack.

A :class:`Document` owns one domain database (fibre types or muscles), the path it was loaded from,
and one ``QUndoStack``. Edits go through :meth:`Document.push` with a domain command, so every edit can
be undone. "Unsaved" is the undo stack's clean state, so undoing back to the saved state clears it.

Atomic edits: :meth:`Document.push` applies the command first and puts it on the stack only if it
succeeded. Domain commands are all-or-nothing (``vm_studio.model.commands``), so a refused edit leaves the
database exactly as it was and the stack unchanged; the refusal is reported through
:attr:`Document.edit_refused` and the return value. :meth:`begin_macro` / :meth:`end_macro` group pushes
into one domain :class:`~vm_studio.model.commands.Macro` with the same guarantee.

Shipped databases are templates: a document whose file lies in the shipped databases folder
(:data:`SHIPPED_DIR`) reports :attr:`Document.is_template`; the main window never saves into that folder.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QUndoStack

from vm_studio.data import databases_dir
from vm_studio.gui.undo import DomainUndoCommand
from vm_studio.model import storage
from vm_studio.model.commands import REFUSALS, Macro, refusal_message
from vm_studio.model.fibertypes import FiberTypeDatabase
from vm_studio.model.muscles import MuscleDatabase

#: Folder of the shipped databases: read-only templates, never written by the editors.
SHIPPED_DIR: Path = databases_dir()
#: A relative fibre-type link climbs at most this many folders ("../../x.yaml" is 2).
MAX_LINK_CLIMB = 2


def is_shipped(path: str | os.PathLike | None) -> bool:
    """True when ``path`` lies in (or is) the shipped databases folder."""
    if path is None:
        return False
    try:
        target = Path(path).resolve()
        shipped = Path(SHIPPED_DIR).resolve()
    except OSError:
        return False
    return target == shipped or shipped in target.parents


def fiber_link(fiber_path: str | os.PathLike, muscle_path: str | os.PathLike) -> str:
    """How a muscle database file at ``muscle_path`` names its fibre-type database at ``fiber_path``.

    Relative (POSIX separators) when the relative path climbs at most :data:`MAX_LINK_CLIMB` folders and
    does not lead from a user folder into the shipped databases folder; otherwise the absolute path, so
    the link does not break when either file is moved within its own folder tree.
    """
    fiber = Path(fiber_path).resolve()
    muscle_dir = Path(muscle_path).resolve().parent
    if is_shipped(fiber) and not is_shipped(muscle_dir):
        return fiber.as_posix()
    try:
        relative = Path(os.path.relpath(fiber, muscle_dir))
    except ValueError:  # another drive (Windows)
        return fiber.as_posix()
    if sum(1 for part in relative.parts if part == "..") > MAX_LINK_CLIMB:
        return fiber.as_posix()
    return relative.as_posix()


class Document(QObject):
    """One open database.

    Signals
    -------
    dirty_changed(bool)
        The unsaved-changes state changed.
    path_changed(object)
        The file path changed (Save As); the new ``Path`` or None.
    replaced()
        ``db`` was replaced by another object (New / Open into this document).
    edit_refused(str)
        An edit was refused (the message says why); nothing changed and nothing was pushed.
    """

    dirty_changed = Signal(bool)
    path_changed = Signal(object)
    replaced = Signal()
    edit_refused = Signal(str)

    kind = "database"
    file_filter = "VM Studio database (*.yaml *.yml)"

    def __init__(self, db: Any, path: str | Path | None = None, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.db = db
        self.path: Path | None = Path(path) if path else None
        self.undo_stack = QUndoStack(self)
        # A bound slot (not a lambda) so Qt drops the connection when this document is destroyed.
        self.undo_stack.cleanChanged.connect(self._on_clean_changed)
        self.last_refusal: str | None = None
        self._macro: tuple[str, list[Any]] | None = None
        self._macro_failed = False
        # MuscleDatabase has unsaved_type_renames; FiberTypeDatabase has none
        self._renames_unsaved = bool(getattr(db, "unsaved_type_renames", False))
        self._watch(db)

    def _on_clean_changed(self, _clean: bool) -> None:
        self.dirty_changed.emit(self.dirty)

    def _watch(self, db: FiberTypeDatabase | MuscleDatabase) -> None:
        """Follow changes made outside this document's undo stack (e.g. a fibre-type rename that renames
        the compositions of a muscle database)."""
        db.events.connect(self._on_db_event)

    def _unwatch(self, db: FiberTypeDatabase | MuscleDatabase) -> None:
        db.events.disconnect(self._on_db_event)

    def _on_db_event(self, _event: Any) -> None:
        renames = bool(getattr(self.db, "unsaved_type_renames", False))  # MuscleDatabase only
        if renames != self._renames_unsaved:  # a rename (or its undo) in another document
            self._renames_unsaved = renames
            try:
                self.dirty_changed.emit(self.dirty)
            except RuntimeError:  # the Qt side of this document is gone: stop listening
                self._unwatch(self.db)

    # -- editing ---------------------------------------------------------------------------------------
    def push(self, command: Any, already_applied: bool = False) -> bool:
        """Apply a domain command and put it on the undo stack as one step.

        The command is applied first (unless ``already_applied``); if the domain refuses it
        (``EditError`` or another refusal), the database is unchanged (commands are all-or-nothing),
        nothing is pushed, :attr:`last_refusal` holds the message and :attr:`edit_refused` is emitted.

        Returns
        -------
        bool
            True when the edit was made and pushed.
        """
        if self._macro is not None and self._macro_failed:
            return False  # the macro is refused already: nothing more is applied
        if not already_applied:
            try:
                command.apply()
            except REFUSALS as exc:
                self._refuse(refusal_message(exc))
                return False
        self.last_refusal = None
        if self._macro is not None:
            self._macro[1].append(command)
            return True
        self.undo_stack.push(DomainUndoCommand(command, already_applied=True, on_refused=self._refuse))
        return True

    def _refuse(self, message: str) -> None:
        self.last_refusal = message
        if self._macro is not None:
            self._macro_failed = True
        self.edit_refused.emit(message)

    def begin_macro(self, text: str) -> None:
        """Collect the following pushes into one undo step (all or nothing, see :meth:`end_macro`)."""
        if self._macro is not None:
            raise RuntimeError("a macro is being recorded already")
        self._macro = (text, [])
        self._macro_failed = False

    def end_macro(self) -> bool:
        """Push the collected commands as one :class:`~vm_studio.model.commands.Macro`.

        If any push since :meth:`begin_macro` was refused, the commands applied are reverted (in reverse
        order) and nothing is pushed: the database is as it was before the macro. Returns True when the
        macro was pushed (or was empty).
        """
        if self._macro is None:
            raise RuntimeError("end_macro without begin_macro")
        (text, done), failed = self._macro, self._macro_failed
        self._macro, self._macro_failed = None, False
        if failed:
            for command in reversed(done):
                command.revert()
            return False
        if done:
            macro = DomainUndoCommand(Macro(text, done), already_applied=True, on_refused=self._refuse)
            self.undo_stack.push(macro)
        return True

    @property
    def dirty(self) -> bool:
        """True when there are edits not saved to :attr:`path`."""
        return (
            not self.undo_stack.isClean()
            or (self.path is None and self.undo_stack.count() > 0)
            or bool(getattr(self.db, "unsaved_type_renames", False))  # MuscleDatabase only
        )

    def display_name(self) -> str:
        return self.path.name if self.path else f"untitled {self.kind}"

    @property
    def is_template(self) -> bool:
        """True when the file is one of the shipped databases (saved only under another name)."""
        return is_shipped(self.path)

    # -- files -----------------------------------------------------------------------------------------
    def _save_to(self, path: Path) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    def save(self, path: str | Path | None = None) -> Path:
        """Save atomically to ``path`` (or the current path) and mark the document clean."""
        target = Path(path) if path else self.path
        if target is None:
            raise ValueError("no file name given")
        self._save_to(target)
        if hasattr(self.db, "unsaved_type_renames"):
            self.db.unsaved_type_renames = False
            self._renames_unsaved = False
        changed = target != self.path
        self.path = target
        if hasattr(self.db, "path"):
            self.db.path = target
        self.undo_stack.setClean()
        self.dirty_changed.emit(False)
        if changed:
            self.path_changed.emit(target)
        return target

    def replace(self, db: Any, path: str | Path | None) -> None:
        """Put another database into this document (clears the undo history)."""
        self._unwatch(self.db)
        self.db = db
        self._renames_unsaved = bool(getattr(db, "unsaved_type_renames", False))  # MuscleDatabase only
        self._watch(db)
        self.path = Path(path) if path else None
        self.undo_stack.clear()
        self.undo_stack.setClean()
        self.replaced.emit()
        self.path_changed.emit(self.path)
        self.dirty_changed.emit(False)


class FiberDocument(Document):
    """An open fibre-type database (``vm_studio.model.fibertypes.FiberTypeDatabase``)."""

    kind = "fibre-type database"
    file_filter = "VM Studio fibre-type database (*.yaml *.yml)"

    @classmethod
    def open(cls, path: str | Path, parent: QObject | None = None) -> FiberDocument:
        return cls(storage.load_fiber_db(path), path, parent)

    def _save_to(self, path: Path) -> None:
        storage.save_fiber_db(self.db, path)


class MuscleDocument(Document):
    """An open muscle database (``vm_studio.model.muscles.MuscleDatabase``)."""

    kind = "muscle database"
    file_filter = "VM Studio muscle database (*.yaml *.yml)"

    @classmethod
    def open(cls, path: str | Path, parent: QObject | None = None) -> MuscleDocument:
        return cls(storage.load_muscle_db(path), path, parent)

    def _save_to(self, path: Path) -> None:
        """Write atomically; the fibre-type link is re-derived for ``path`` by :func:`fiber_link`.

        A failed save changes nothing, not even the link.
        """
        previous = self.db.fiber_db_path
        fiber_path = self.db.fiber_db.path
        if fiber_path is not None:
            self.db.fiber_db_path = fiber_link(fiber_path, path)
        try:
            storage.atomic_write_text(path, storage.dumps_muscle_db(self.db))
        except BaseException:
            self.db.fiber_db_path = previous
            raise
        self.db.path = Path(path).resolve()
