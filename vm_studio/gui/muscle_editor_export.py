"""The export actions of the muscle editor: block packages, rebuilds and FMUs (docs/using-muscles.md).

:class:`MuscleExportActions` is a part of :class:`~vm_studio.gui.muscle_editor.MuscleEditor` (its
base class). The exporters (:mod:`vm_studio.export`) do the work; a refusal (validation errors, folder
problems, the optional ``fmu`` extra missing) is shown in the editor's message line, never raised.
Folders are asked with the ``ask_*`` functions of :mod:`vm_studio.gui.muscle_questions`, starting in
the muscle file's folder - never in the shipped databases folder.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from PySide6.QtCore import Qt

from vm_studio.gui import muscle_questions as questions
from vm_studio.gui.document import is_shipped
from vm_studio.gui.export_dialog import PYTHON_PACKAGE, ExportDialog


class MuscleExportActions:
    """Export actions of the muscle editor (mixed into ``MuscleEditor``).

    Uses the editor's ``_db``, ``_document``, ``selected_rows``, ``export_dialog``, ``status_message``,
    ``_say`` and ``_refuse``.
    """

    def _start_dir(self: Any) -> str:
        path = self._document.path if self._document is not None else None
        return str(Path(path).parent) if path else ""

    def _user_start_dir(self: Any) -> str:
        """Where to start choosing a folder to write into: the muscle file's folder, or the home folder
        when that is the shipped databases folder (never written) or there is no file."""
        start = self._start_dir()
        return str(Path.home()) if not start or is_shipped(start) else start

    def _export_names(self: Any) -> list[str] | None:
        return [self._db.muscles[r].name for r in self.selected_rows()] or None

    def _run_export(self: Any, what: str, fn, output_dir) -> bool:
        """Run one exporter call; its refusal (validation errors, folder problems) is shown, not raised."""
        from vm_studio.export import ExportError

        if self._db is None:
            return False
        try:
            result = fn(self._db, output_dir, self._export_names())
        except ExportError as exc:
            problems = exc.problems
            detail = "; ".join(str(p) for p in problems[:5])
            extra = f" ({detail})" if detail and detail not in str(exc) else ""
            self._refuse(f"{what} refused: {exc}{extra}")
            return False
        except (OSError, ValueError, ImportError) as exc:
            self._refuse(f"{what} failed: {exc}")
            return False
        if hasattr(result, "added"):  # an ExportReport
            summary = (
                f"added {len(result.added)}, replaced {len(result.replaced)}, "
                f"unchanged {len(result.unchanged)}, left alone {len(result.left_alone)}"
            )
        else:  # a list of written files (FMUs)
            summary = f"{len(result)} file(s): {', '.join(Path(p).name for p in result)}"
        self._say(f"{what} to {output_dir}: {summary}")
        return True

    def open_export_dialog(self: Any, fmt: str = PYTHON_PACKAGE) -> ExportDialog | None:
        """Show the export dialog (every muscle listed and checked, format ``fmt``); returns it."""
        if self._db is None:
            return None
        if self.export_dialog is not None:
            self.export_dialog.close()
        dialog = ExportDialog(self._db, self._user_start_dir(), fmt, parent=self)
        dialog.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        dialog.exported.connect(lambda outcome: self.status_message.emit(outcome.summary))
        dialog.destroyed.connect(lambda *_: setattr(self, "export_dialog", None))
        self.export_dialog = dialog
        dialog.open()
        return dialog

    def export_blocks(self: Any, output_dir: str | os.PathLike | None = None) -> bool:
        """Export the selected muscles (all when none is selected) as a block package."""
        from vm_studio.export import export_blocks

        output_dir = output_dir or questions.ask_export_dir(self, self._user_start_dir())
        return bool(output_dir) and self._run_export("Export", export_blocks, output_dir)

    def rebuild_export(self: Any, output_dir: str | os.PathLike | None = None) -> bool:
        """Rebuild an existing export in place: blocks named like the selected (or all) muscles are replaced,
        every other block and file is left alone."""
        from vm_studio.export import update_export

        output_dir = output_dir or questions.ask_existing_dir(
            self, "Rebuild an existing VM Studio export", self._user_start_dir()
        )
        return bool(output_dir) and self._run_export("Rebuild", update_export, output_dir)

    def export_fmus(
        self: Any, output_dir: str | os.PathLike | None = None, replace: bool | None = None
    ) -> bool:
        """Write one FMI 2.0 co-simulation FMU per selected (or every) muscle.

        FMUs of these muscles already in the folder are replaced only when ``replace`` is True; None asks
        (a Yes/No question naming them)."""
        try:
            from vm_studio.export.fmu import export_fmus
            from vm_studio.export.naming import module_name
        except ImportError as exc:  # pythonfmu is the optional `fmu` extra
            self._refuse(f"FMU export needs the fmu extra (pip install 'vm-studio[fmu]'): {exc}")
            return False
        output_dir = output_dir or questions.ask_existing_dir(
            self, "Folder for the FMUs", self._user_start_dir()
        )
        if not output_dir or self._db is None:
            return False
        names = self._export_names() or [m.name for m in self._db.muscles]
        existing = [
            f"{module_name(n)}.fmu" for n in names if (Path(output_dir) / f"{module_name(n)}.fmu").exists()
        ]
        if existing and replace is None:
            from PySide6.QtWidgets import QMessageBox

            answer = QMessageBox.question(
                self,
                "Replace FMUs?",
                f"{len(existing)} FMU(s) exist in {output_dir} already:\n"
                + "\n".join(existing[:10])
                + "\n\nReplace them?",
            )
            replace = answer == QMessageBox.StandardButton.Yes
            if not replace:
                return False

        def run(db, folder, selected):
            return export_fmus(db, folder, selected, replace=bool(replace))

        return self._run_export("FMU export", run, output_dir)


__all__ = ["MuscleExportActions"]
