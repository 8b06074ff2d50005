"""The inputs of the "Fit to data…" dialog: its recordings and its table of parameters to estimate.

:class:`FitInputs` is a part of :class:`~vm_studio.gui.fit_dialog.FitDialog` (its base class). A
recording is read by the fit file's reader (:func:`vm_studio.study.fit_setup.load_recording`); a bad
file is refused with the reader's one-line message and nothing of that request is added. The parameter
table lists the candidates grouped, each with a tick box and an editable start, lower and upper bound;
an entry :func:`~vm_studio.study.fit_setup.check_choice` refuses is refused with a message and the old
value stays.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from PySide6.QtCore import Qt
from PySide6.QtGui import QFont
from PySide6.QtWidgets import QTableWidgetItem

from vm_studio.gui.fit_results_view import number
from vm_studio.study import fit_setup

PARAMETER_HEADERS = ("Fit", "Parameter", "Unit", "Start", "Lower", "Upper")
RECORDING_HEADERS = ("File", "Rows", "Time span (s)", "Columns")
#: Columns of the parameter table holding the start, lower and upper bound.
VALUE_COLUMNS = {3: 0, 4: 1, 5: 2}


class FitInputs:
    """Recordings and parameter choices of the fit dialog (mixed into ``FitDialog``).

    Uses the dialog's ``kind``, ``candidates``, ``recordings``, ``recording_table``,
    ``parameter_table``, ``_rows``, ``_values``, ``say`` and ``_update_buttons``.
    """

    def _fill_parameters(self: Any) -> None:
        table = self.parameter_table
        group = None
        bold = QFont()
        bold.setBold(True)
        for c in self.candidates:
            if c.group != group:
                group = c.group
                row = table.rowCount()
                table.insertRow(row)
                item = QTableWidgetItem(group)
                item.setFlags(Qt.ItemFlag.ItemIsEnabled)
                item.setFont(bold)
                table.setItem(row, 0, item)
                table.setSpan(row, 0, 1, len(PARAMETER_HEADERS))
                self._rows.append(None)
            row = table.rowCount()
            table.insertRow(row)
            self._rows.append(c)
            self._values[row] = [c.start, c.lower, c.upper]
            tick = QTableWidgetItem()
            tick.setFlags(Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsUserCheckable)
            tick.setCheckState(Qt.CheckState.Unchecked)
            table.setItem(row, 0, tick)
            label = f"{c.label} (tied)" if c.tied or c.balance else c.label
            tip = "\n".join(t for t in (c.name, c.description, c.note) if t)
            for column, text in ((1, label), (2, c.unit or "–")):
                item = QTableWidgetItem(text)
                item.setFlags(Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable)
                item.setToolTip(tip)
                table.setItem(row, column, item)
            for column, value in zip(VALUE_COLUMNS, self._values[row], strict=True):
                item = QTableWidgetItem(number(value, 6))
                item.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
                item.setToolTip(f"{c.name}: {PARAMETER_HEADERS[column].lower()} ({c.unit or 'no unit'})")
                table.setItem(row, column, item)

    # -- recordings -------------------------------------------------------------------------------------
    def add_recordings(self: Any, paths: Sequence[str | Path]) -> bool:
        """Read and list ``paths``; the first bad file is refused with the reader's message and nothing
        of this call is added. True when every file was added."""
        read = []
        for path in paths:
            try:
                read.append(fit_setup.load_recording(path, self.kind))
            except ValueError as exc:
                self.say(f"Recording refused: {exc}", error=True)
                return False
        for rec in read:
            self.recordings.append(rec)
            row = self.recording_table.rowCount()
            self.recording_table.insertRow(row)
            t0, t1 = rec.time_span_s
            cells = (rec.path.name, str(rec.rows), f"{t0:.4g} to {t1:.4g}", ", ".join(rec.column_names))
            for column, text in enumerate(cells):
                item = QTableWidgetItem(text)
                item.setFlags(Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable)
                item.setToolTip(f"{rec.path}\n{rec.summary()}")
                self.recording_table.setItem(row, column, item)
        if read:
            self.say(f"Read {'; '.join(f'{r.path.name}: {r.summary()}' for r in read)}")
        self._update_buttons()
        return True

    def remove_selected_recordings(self: Any) -> None:
        rows = sorted({i.row() for i in self.recording_table.selectedIndexes()}, reverse=True)
        for row in rows:
            self.recording_table.removeRow(row)
            del self.recordings[row]
        self._update_buttons()

    # -- parameters -------------------------------------------------------------------------------------
    def row_of(self: Any, name: str) -> int:
        return next(i for i, c in enumerate(self._rows) if c is not None and c.name == name)

    def set_ticked(self: Any, names: Sequence[str]) -> None:
        for row, c in enumerate(self._rows):
            if c is not None:
                state = Qt.CheckState.Checked if c.name in names else Qt.CheckState.Unchecked
                self.parameter_table.item(row, 0).setCheckState(state)

    def choices(self: Any) -> list[fit_setup.Choice]:
        """The ticked parameters with their start and bounds."""
        out = []
        for row, c in enumerate(self._rows):
            if c is not None and self.parameter_table.item(row, 0).checkState() == Qt.CheckState.Checked:
                start, lower, upper = self._values[row]
                out.append(fit_setup.Choice(c, start, lower, upper))
        return out

    def _on_parameter_edited(self: Any, item: QTableWidgetItem) -> None:
        row, column = item.row(), item.column()
        c = self._rows[row] if row < len(self._rows) else None
        if c is None or column not in VALUE_COLUMNS:
            self._update_buttons()
            return
        values = list(self._values[row])
        text = item.text().strip()
        try:
            values[VALUE_COLUMNS[column]] = float(text)
            fit_setup.check_choice(c, *values)
        except ValueError as exc:
            problem = (
                str(exc) if text and "could not convert" not in str(exc) else f"{text!r} is not a number"
            )
            self.say(f"Not accepted, the old value is kept: {problem}", error=True)
        else:
            self._values[row] = values
            self.say("")
        self.parameter_table.blockSignals(True)
        item.setText(number(self._values[row][VALUE_COLUMNS[column]], 6))
        self.parameter_table.blockSignals(False)


__all__ = ["PARAMETER_HEADERS", "RECORDING_HEADERS", "VALUE_COLUMNS", "FitInputs"]
