"""Qt table model of the motor-unit PCSA editor of one muscle (spec 3.3, 4.1-4.4; paper Fig. 5B).

One pair of columns per fibre type of the linked database (recruitment-rank order): the unit sizes
(fractional PCSA of the *whole muscle*) and each unit's recruitment threshold. Rows: the type's "x/n"
composition (editable, same parser as the muscle sheet), its apportioning method (read-only), then the
units top-down in recruitment order. What a cell shows and the command an entry becomes come from
:mod:`vm_studio.model.muscle_sheet`; thresholds from :mod:`vm_studio.model.recruitment_figures`. Every
edit is one domain command pushed on the document's undo stack; a refused entry changes nothing.
"""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import QAbstractTableModel, QModelIndex, QObject, QPersistentModelIndex, Qt, Signal

from vm_studio.gui.muscle_table_model import DERIVED_BRUSH, ERROR_BRUSH, WARNING_BRUSH, push_entry
from vm_studio.gui.theme import CELL_BRUSHES
from vm_studio.model import commands, muscle_sheet
from vm_studio.model.muscle_sheet import (
    composition_edit_text,
    composition_text,
    format_number,
    parse_composition,
    types_in_rank_order,
)
from vm_studio.model.recruitment_figures import unit_thresholds

HEADER_ROWS = 2  # "PCSA/# units", "Apportioning method"


class PcsaTableModel(QAbstractTableModel):
    """Unit sizes and thresholds of one muscle (rows: composition, method, units; 2 columns per type)."""

    edit_refused = Signal(str)

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._document: Any = None
        self._row: int | None = None
        self._types: list[str] = []
        self._thresholds: dict[tuple[str, int], float] = {}
        self._n_unit_rows = 0
        self._issues: dict[str, str] = {}

    # -- wiring -------------------------------------------------------------------------------------------
    @property
    def db(self) -> Any:
        return self._document.db if self._document is not None else None

    @property
    def muscle_row(self) -> int | None:
        return self._row

    def set_target(self, document: Any, row: int | None) -> None:
        same = document is self._document and row == self._row
        self._document = document
        db = self.db
        self._row = row if db is not None and row is not None and 0 <= row < len(db.muscles) else None
        if not same:
            self.beginResetModel()
            self._types, self._thresholds, self._n_unit_rows = [], {}, 0
            self.endResetModel()
        self.refresh()

    def refresh(self) -> None:
        """Re-read types, units and thresholds (after any domain change).

        When the table keeps its shape (same types, same number of unit rows) only ``dataChanged`` is
        emitted, so the selection (the types chosen for distribution) survives edits.
        """
        db = self.db
        if db is None or self._row is None or self._row >= len(db.muscles):
            types: list[str] = []
            thresholds: dict[tuple[str, int], float] = {}
            n_rows = 0
            self._row = None
        else:
            types = types_in_rank_order(db.fiber_db)
            muscle = db.muscles[self._row]
            n_rows = max(
                [len(c.unit_pcsa) for c in muscle.composition.values()]
                + [int(c.n_units) for c in muscle.composition.values()]
                + [0]
            )
            try:
                thresholds = unit_thresholds(db, self._row)
            except (ValueError, ZeroDivisionError, ArithmeticError, KeyError):
                thresholds = {}
        same_shape = types == self._types and n_rows == self._n_unit_rows and self._row is not None
        if same_shape:
            self._thresholds = thresholds
            if self.rowCount() and self.columnCount():
                self.dataChanged.emit(
                    self.index(0, 0), self.index(self.rowCount() - 1, self.columnCount() - 1)
                )
            return
        self.beginResetModel()
        self._types, self._thresholds, self._n_unit_rows = types, thresholds, n_rows
        self.endResetModel()

    def set_issues(self, issues_by_type: dict[str, str]) -> None:
        self._issues = dict(issues_by_type)
        if self.rowCount() and self.columnCount():
            self.dataChanged.emit(self.index(0, 0), self.index(self.rowCount() - 1, self.columnCount() - 1))

    @property
    def type_names(self) -> list[str]:
        return list(self._types)

    def type_of_column(self, column: int) -> str:
        return self._types[column // 2]

    def composition(self, type_name: str) -> Any:
        return self.db.muscles[self._row].composition.get(type_name)

    # -- shape --------------------------------------------------------------------------------------------
    def rowCount(self, parent: QModelIndex | QPersistentModelIndex = QModelIndex()) -> int:  # noqa: B008
        if parent.isValid() or self._row is None:
            return 0
        return HEADER_ROWS + self._n_unit_rows

    def columnCount(self, parent: QModelIndex | QPersistentModelIndex = QModelIndex()) -> int:  # noqa: B008
        if parent.isValid() or self._row is None:
            return 0
        return 2 * len(self._types)

    def headerData(self, section: int, orientation: Qt.Orientation, role: int = Qt.ItemDataRole.DisplayRole):
        if role not in (Qt.ItemDataRole.DisplayRole, Qt.ItemDataRole.ToolTipRole):
            return None
        if orientation == Qt.Orientation.Horizontal:
            if not 0 <= section < self.columnCount():
                return None
            name = self.type_of_column(section)
            if section % 2 == 0:
                if role == Qt.ItemDataRole.ToolTipRole:
                    return f"{name}: unit PCSA as a fraction of the whole-muscle PCSA"
                return f"{name}: unit PCSA\n(fraction of muscle)"
            if role == Qt.ItemDataRole.ToolTipRole:
                return (
                    f"{name}: recruitment threshold (activation U) - Ur x cumulative PCSA including the "
                    "unit, in recruitment order (FES mode: the cumulative PCSA itself)"
                )
            return f"{name}: threshold\n(activation U)"
        if section == 0:
            return "PCSA/# units"
        if section == 1:
            return "Apportioning method"
        return f"Unit #{section - HEADER_ROWS + 1}"

    def flags(self, index: QModelIndex | QPersistentModelIndex) -> Qt.ItemFlag:
        if not index.isValid():
            return Qt.ItemFlag.NoItemFlags
        base = Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable
        if index.column() % 2 == 1 or index.row() == 1:
            return base
        if index.row() == 0:
            return base | Qt.ItemFlag.ItemIsEditable
        comp = self.composition(self.type_of_column(index.column()))
        unit = index.row() - HEADER_ROWS
        if comp is not None and unit < int(comp.n_units):
            return base | Qt.ItemFlag.ItemIsEditable
        return base

    # -- values -------------------------------------------------------------------------------------------
    def unit_pcsa(self, type_name: str, unit_index: int) -> float | None:
        comp = self.composition(type_name)
        if comp is None or unit_index >= len(comp.unit_pcsa) or unit_index >= int(comp.n_units):
            return None
        return float(comp.unit_pcsa[unit_index])

    def threshold(self, type_name: str, unit_index: int) -> float | None:
        return self._thresholds.get((type_name, unit_index))

    def _text(self, row: int, column: int, edit: bool) -> str:
        name = self.type_of_column(column)
        comp = self.composition(name)
        if column % 2 == 1:
            if row < HEADER_ROWS:
                return ""
            value = self.threshold(name, row - HEADER_ROWS)
            return "" if value is None else (repr(value) if edit else format_number(value, 6))
        if row == 0:
            return composition_edit_text(comp) if edit else composition_text(comp)
        if row == 1:
            return muscle_sheet.method_text(comp)
        value = self.unit_pcsa(name, row - HEADER_ROWS)
        if value is None:
            return ""
        return repr(value) if edit else format_number(value, 6)

    def data(self, index: QModelIndex | QPersistentModelIndex, role: int = Qt.ItemDataRole.DisplayRole):
        if not index.isValid() or self._row is None or self._row >= len(self.db.muscles):
            return None
        row, column = index.row(), index.column()
        if role == Qt.ItemDataRole.DisplayRole:
            return self._text(row, column, edit=False)
        if role == Qt.ItemDataRole.EditRole:
            return self._text(row, column, edit=True)
        if role == Qt.ItemDataRole.ToolTipRole:
            tip = self._text(row, column, edit=True)
            issue = self._issues.get(self.type_of_column(column))
            if issue and column % 2 == 0 and row == 0:
                tip = f"{tip}\n{issue}"
            return tip
        if role == Qt.ItemDataRole.BackgroundRole:
            CELL_BRUSHES.follow_palette()
            if column % 2 == 1 or row == 1:
                return DERIVED_BRUSH
            issue = self._issues.get(self.type_of_column(column))
            if issue and row == 0:
                return ERROR_BRUSH if issue.startswith("error") else WARNING_BRUSH
            if row >= HEADER_ROWS and self.unit_pcsa(self.type_of_column(column), row - HEADER_ROWS) == 0.0:
                return WARNING_BRUSH
            return None
        if role == Qt.ItemDataRole.ForegroundRole and (column % 2 == 1 or row == 1):
            return CELL_BRUSHES.follow_palette().derived_text
        if role == Qt.ItemDataRole.TextAlignmentRole:
            return int(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
        return None

    def setData(
        self, index: QModelIndex | QPersistentModelIndex, value: Any, role: int = Qt.ItemDataRole.EditRole
    ):
        if role != Qt.ItemDataRole.EditRole or not index.isValid() or self._row is None:
            return False
        if not self.flags(index) & Qt.ItemFlag.ItemIsEditable:
            return False
        row, column = index.row(), index.column()
        if str(value) == self._text(row, column, edit=True):
            return False
        name = self.type_of_column(column)
        where = f"{name}, {self.headerData(row, Qt.Orientation.Vertical)}"
        return push_entry(
            self._document, lambda: self.make_command(row, name, value), where, self.edit_refused
        )

    def make_command(self, row: int, type_name: str, text: Any) -> Any:
        """The domain command for an edit of the PCSA column of ``type_name`` (raises ValueError)."""
        db, muscle_row = self.db, self._row
        if row == 0:
            fraction, n_units = parse_composition(str(text))
            return commands.SetComposition(db, muscle_row, type_name, fraction, n_units)
        return muscle_sheet.unit_pcsa_command(db, muscle_row, type_name, row - HEADER_ROWS, text)


__all__ = ["HEADER_ROWS", "PcsaTableModel"]
