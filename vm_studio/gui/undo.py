"""Bridge between the Qt-free domain commands (``vm_studio.model.commands``) and ``QUndoStack``.

Every edit in the editors is a domain command with ``apply()`` / ``revert()`` / ``text``; the GUI pushes
it wrapped in :class:`DomainUndoCommand`, so undo/redo covers everything (STYLE.md habit 3).
:meth:`vm_studio.gui.document.Document.push` applies the command *before* it is pushed, so a refused edit
never reaches the stack.
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtGui import QUndoCommand

from vm_studio.model.commands import REFUSALS, Command, refusal_message


class DomainUndoCommand(QUndoCommand):
    """A ``QUndoCommand`` that runs a domain command.

    Parameters
    ----------
    command
        Object with ``apply()``, ``revert()`` and a ``text`` attribute (vm_studio.model.commands).
    already_applied
        True when the domain change has been made already (the first ``redo`` then does nothing).
    on_refused
        Called with the message if a later redo is refused (possible only when another document changed
        what the command relies on). Domain commands are all-or-nothing, so the model is unchanged; the
        command is then marked obsolete and the stack drops it instead of raising out of Qt.
    """

    def __init__(
        self,
        command: Command,
        already_applied: bool = False,
        on_refused: Callable[[str], None] | None = None,
    ) -> None:
        super().__init__(command.text)
        self.command = command
        self._skip_first_redo = already_applied
        self._on_refused = on_refused

    def redo(self) -> None:
        if self._skip_first_redo:
            self._skip_first_redo = False
            return
        try:
            self.command.apply()
        except REFUSALS as exc:
            self.setObsolete(True)
            if self._on_refused is not None:
                self._on_refused(f"Redo of {self.text()!r} refused: {refusal_message(exc)}")

    def undo(self) -> None:
        self.command.revert()
