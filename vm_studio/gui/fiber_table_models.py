"""Qt table models over a fibre-type database (spec 1.4 first level, spec 1.1/1.3 coefficients).

Small adapters in the glue/napari manner: they read the domain object, turn its change events into Qt
model signals, and hand edits back to an *edit handler* (the editor, which parses, asks the scaling
questions and pushes undoable commands). Every row comes from the parameter schema
(:mod:`vm_studio.model.schema`): header with symbol and unit, tooltip with the description, the spec
section and the full value. Numbers are shown at human precision (5 significant digits) and edited at
full ``repr`` precision, right-aligned (Orange3 habit).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from PySide6.QtCore import QAbstractTableModel, QModelIndex, QPersistentModelIndex, Qt
from PySide6.QtGui import QFont

from vm_studio.gui.theme import CELL_BRUSHES
from vm_studio.model import schema
from vm_studio.model.validation import Issue

#: Global parameters shown beside the first-level sheet (the rest are on the coefficient sheet).
FIRST_LEVEL_GLOBALS = ("sarcomere_length_um", "specific_tension_n_per_cm2", "viscosity_f0_s_per_l0")

#: Display names of the coefficient groups (spec 1.1 elements).
ELEMENT_TITLES = {
    "FL": "Force-length (FL)",
    "FV": "Force-velocity (FV)",
    "Af": "Activation-frequency (Af)",
    "L_eff": "Effective length (L_eff)",
    "sag": "Sag",
    "yield": "Yield",
    "rise/fall": "Rise / fall of activation",
    "energy": "Energy (not used by the dynamics)",
    "FPE1": "Parallel elastic 1 (FPE1)",
    "FPE2": "Parallel elastic 2 (FPE2)",
    "FSE": "Series elastic (FSE)",
    "general": "General",
}

#: Cell colours, derived from the application palette (dark palettes give dark cells).
ERROR_BRUSH = CELL_BRUSHES.error
WARNING_BRUSH = CELL_BRUSHES.warning
GROUP_BRUSH = CELL_BRUSHES.group

#: The invalid (root) index, used as the default parent.
_ROOT = QModelIndex()

EditHandler = Callable[[int | None, str, Any], bool]


# -- formatting (shared with the dialogs) -------------------------------------------------------------
#: Significant digits of a number shown in a cell or a dialog (the full value is edited and copied).
DISPLAY_DIGITS = 6


def format_short(value: Any, digits: int = DISPLAY_DIGITS) -> str:
    """Human precision: ``digits`` significant digits for floats, as-is for ints and text."""
    if isinstance(value, bool) or value is None:
        return "" if value is None else str(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        text = f"{value:.{digits}g}"
        return "0" if text == "-0" else text
    return str(value)


def format_full(value: Any) -> str:
    """Full precision (``repr`` of floats: the value round-trips exactly)."""
    if isinstance(value, float):
        text = repr(value)
        return text[:-2] if text.endswith(".0") and "e" not in text else text
    return "" if value is None else str(value)


def param(key: str) -> schema.Param:
    """The schema entry of ``key``."""
    return schema.PARAMS[key]


def unit_text(key: str) -> str:
    unit = param(key).unit
    return "" if unit in ("-", "1") else unit


def param_label(key: str) -> str:
    """Row header: symbol and unit, e.g. ``V0.5 (L0/s)``."""
    try:
        p = param(key)
    except KeyError:
        return key
    symbol = p.symbol or key
    unit = unit_text(key)
    return f"{symbol} ({unit})" if unit else symbol


def param_tooltip(key: str, value: Any = None, extra: Sequence[str] = ()) -> str:
    """Tooltip: symbol, unit, description, bounds, YAML key, full value and any validation messages."""
    try:
        p = param(key)
    except KeyError:
        return key
    lines = [f"<b>{p.symbol or key}</b>" + (f" [{unit_text(key)}]" if unit_text(key) else "")]
    description = p.description
    if description:
        lines.append(description)
    valid = p.valid_text()  # the schema's one wording of the valid range
    if valid:
        lines.append("valid: " + valid)
    lines.append(f"key <code>{key}</code>")
    if value is not None and value != "":
        lines.append(f"value: <code>{format_full(value)}</code>")
    for message in extra:
        lines.append(f"<span style='color:#a00000'>⚠ {message}</span>")
    return "<br>".join(lines)


def issue_index(issues: Sequence[Issue]) -> dict[tuple[str | None, str | None], list[Issue]]:
    """Validation issues keyed by (fibre-type name or None for globals, field key or None)."""
    found: dict[tuple[str | None, str | None], list[Issue]] = {}
    for issue in issues:
        location = issue.location or {}
        found.setdefault((location.get("type"), location.get("field")), []).append(issue)
    return found


# -- rows ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SheetRow:
    """A row of a sheet: a parameter (``key``) or a group title (``key`` None)."""

    key: str | None
    title: str = ""

    @property
    def is_group(self) -> bool:
        return self.key is None


def first_level_rows() -> list[SheetRow]:
    return [SheetRow(p.key) for p in schema.FIRST_LEVEL]


def grouped_rows(params: Sequence[Any]) -> list[SheetRow]:
    """Rows for ``params`` with a title row before each element group (schema order)."""
    rows: list[SheetRow] = []
    element = object()
    for p in params:
        if p.element != element:
            element = p.element
            rows.append(SheetRow(None, ELEMENT_TITLES.get(p.element, str(p.element))))
        rows.append(SheetRow(p.key))
    return rows


def coefficient_rows() -> list[SheetRow]:
    return grouped_rows(schema.COEFFICIENTS)


def first_level_global_rows() -> list[SheetRow]:
    return [SheetRow(k) for k in FIRST_LEVEL_GLOBALS if k in schema.PARAMS]


def coefficient_global_rows() -> list[SheetRow]:
    params = [p for p in schema.GLOBALS if p.kind != "str" and p.key not in FIRST_LEVEL_GLOBALS]
    return grouped_rows(params)


# -- models --------------------------------------------------------------------------------------------
class _SheetModel(QAbstractTableModel):
    """Common parts: the database, the rows, validation colours, the edit handler."""

    def __init__(self, rows: list[SheetRow], db: Any = None, parent=None) -> None:
        super().__init__(parent)
        self.rows = rows
        self.db: Any = None
        self.edit_handler: EditHandler | None = None
        self._issues: dict[tuple[str | None, str | None], list[Issue]] = {}
        if db is not None:
            self.set_database(db)

    # database -----------------------------------------------------------------------------------------
    def set_database(self, db: Any) -> None:
        self.beginResetModel()
        if self.db is not None:
            self.db.events.disconnect(self._on_event)
        self.db = db
        if db is not None:
            db.events.connect(self._on_event)
        self.endResetModel()

    def detach(self) -> None:
        if self.db is not None:
            self.db.events.disconnect(self._on_event)
            self.db = None

    def set_issues(self, issues: Sequence[Issue]) -> None:
        """Colour the cells named by validation issues."""
        self._issues = issue_index(issues)
        if self.rowCount() and self.columnCount():
            self.dataChanged.emit(
                self.index(0, 0),
                self.index(self.rowCount() - 1, self.columnCount() - 1),
                [Qt.ItemDataRole.BackgroundRole, Qt.ItemDataRole.ToolTipRole],
            )

    def row_of(self, key: str) -> int:
        for n, row in enumerate(self.rows):
            if row.key == key:
                return n
        return -1

    def key_at(self, row: int) -> str | None:
        return self.rows[row].key if 0 <= row < len(self.rows) else None

    def rowCount(self, parent: QModelIndex | QPersistentModelIndex = _ROOT) -> int:
        return 0 if parent.isValid() or self.db is None else len(self.rows)

    # to implement: value(row, column), type_name(column), type_index(column)
    def value(self, row: int, column: int) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    def cell_type(self, column: int) -> tuple[int | None, str | None]:  # pragma: no cover - abstract
        raise NotImplementedError

    def _issues_at(self, row: int, column: int) -> list[Issue]:
        key = self.rows[row].key
        _, type_name = self.cell_type(column)
        return self._issues.get((type_name, key), [])

    def data(
        self, index: QModelIndex | QPersistentModelIndex, role: int = Qt.ItemDataRole.DisplayRole
    ) -> Any:
        if not index.isValid() or self.db is None:
            return None
        row, column = index.row(), index.column()
        if row >= len(self.rows) or column >= self.columnCount():
            return None
        sheet_row = self.rows[row]
        if sheet_row.is_group:
            if role == Qt.ItemDataRole.BackgroundRole:
                return CELL_BRUSHES.follow_palette().group
            return None
        key = sheet_row.key
        value = self.value(row, column)
        kind = param(key).kind
        if role == Qt.ItemDataRole.DisplayRole:
            return format_short(value)
        if role == Qt.ItemDataRole.EditRole:
            return format_full(value)
        if role == Qt.ItemDataRole.ToolTipRole:
            messages = [i.message for i in self._issues_at(row, column)]
            return param_tooltip(key, value, messages)
        if role == Qt.ItemDataRole.TextAlignmentRole:
            if kind == "str":
                return int(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignVCenter)
            return int(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
        if role == Qt.ItemDataRole.BackgroundRole:
            CELL_BRUSHES.follow_palette()
            issues = self._issues_at(row, column)
            if any(i.severity == "error" for i in issues):
                return ERROR_BRUSH
            if issues:
                return WARNING_BRUSH
        if role == Qt.ItemDataRole.UserRole:
            return value
        return None

    def flags(self, index: QModelIndex | QPersistentModelIndex) -> Qt.ItemFlag:
        if not index.isValid():
            return Qt.ItemFlag.NoItemFlags
        if self.rows[index.row()].is_group:
            return Qt.ItemFlag.ItemIsEnabled
        return Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable | Qt.ItemFlag.ItemIsEditable

    def setData(
        self, index: QModelIndex | QPersistentModelIndex, value: Any, role: int = Qt.ItemDataRole.EditRole
    ) -> bool:
        if role != Qt.ItemDataRole.EditRole or not index.isValid() or self.db is None:
            return False
        key = self.rows[index.row()].key
        if key is None:
            return False
        type_index, _ = self.cell_type(index.column())
        if self.edit_handler is not None:
            return bool(self.edit_handler(type_index, key, value))
        parsed = schema.parse_value(key, value)  # no handler: direct edit (used in model tests)
        if type_index is None:
            self.db.set_global(key, parsed)
        else:
            self.db.set_type_value(type_index, key, parsed)
        return True

    def headerData(
        self, section: int, orientation: Qt.Orientation, role: int = Qt.ItemDataRole.DisplayRole
    ) -> Any:
        if orientation == Qt.Orientation.Vertical and 0 <= section < len(self.rows):
            sheet_row = self.rows[section]
            if role == Qt.ItemDataRole.DisplayRole:
                return sheet_row.title if sheet_row.is_group else param_label(sheet_row.key)
            if role == Qt.ItemDataRole.ToolTipRole and not sheet_row.is_group:
                return param_tooltip(sheet_row.key)
            if role == Qt.ItemDataRole.FontRole and sheet_row.is_group:
                font = QFont()
                font.setBold(True)
                return font
            if role == Qt.ItemDataRole.TextAlignmentRole:
                return int(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignVCenter)
        return None

    # events -------------------------------------------------------------------------------------------
    def _on_event(self, event: Any) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    def _all_changed(self) -> None:
        if self.rowCount() and self.columnCount():
            self.dataChanged.emit(self.index(0, 0), self.index(self.rowCount() - 1, self.columnCount() - 1))


class FiberTypeSheetModel(_SheetModel):
    """Columns = fibre types (header = name), rows = ``rows`` (first-level or coefficient keys)."""

    def columnCount(self, parent: QModelIndex | QPersistentModelIndex = _ROOT) -> int:
        return 0 if parent.isValid() or self.db is None else len(self.db.types)

    def value(self, row: int, column: int) -> Any:
        return self.db.types[column][self.rows[row].key]

    def cell_type(self, column: int) -> tuple[int | None, str | None]:
        if self.db is None or column >= len(self.db.types):
            return column, None
        return column, self.db.types[column]["name"]

    def headerData(
        self, section: int, orientation: Qt.Orientation, role: int = Qt.ItemDataRole.DisplayRole
    ) -> Any:
        if orientation == Qt.Orientation.Horizontal:
            if self.db is None or section >= len(self.db.types):
                return None
            name = self.db.types[section]["name"]
            if role == Qt.ItemDataRole.DisplayRole:
                return name if name else f"(type {section + 1})"
            if role == Qt.ItemDataRole.ToolTipRole:
                comment = self.db.types[section]["comments"]
                return f"<b>{name or '(no name)'}</b> — column {section + 1}<br>{comment}"
            if role == Qt.ItemDataRole.FontRole:
                font = QFont()
                font.setBold(True)
                return font
            return None
        return super().headerData(section, orientation, role)

    def _on_event(self, event: Any) -> None:
        kind = event.kind
        if kind == "inserted":
            self.beginInsertColumns(QModelIndex(), event.index, event.index + event.count - 1)
            self.endInsertColumns()
        elif kind == "removed":
            self.beginRemoveColumns(QModelIndex(), event.index, event.index + event.count - 1)
            self.endRemoveColumns()
        elif kind in ("moved", "reset"):
            self.beginResetModel()
            self.endResetModel()
        elif kind == "changed":
            column = event.index
            if column is None or column >= self.columnCount():
                self._all_changed()
                return
            row = self.row_of(event.key) if event.key else -1
            if row >= 0:
                self.dataChanged.emit(self.index(row, column), self.index(row, column))
            else:
                self.dataChanged.emit(self.index(0, column), self.index(self.rowCount() - 1, column))
            if event.key in (None, "name", "comments"):
                self.headerDataChanged.emit(Qt.Orientation.Horizontal, column, column)


class GlobalsModel(_SheetModel):
    """One column of database-wide parameters (``rows`` from the globals of the schema)."""

    def columnCount(self, parent: QModelIndex | QPersistentModelIndex = _ROOT) -> int:
        return 0 if parent.isValid() or self.db is None else 1

    def value(self, row: int, column: int) -> Any:
        return self.db.globals[self.rows[row].key]

    def cell_type(self, column: int) -> tuple[int | None, str | None]:
        return None, None

    def headerData(
        self, section: int, orientation: Qt.Orientation, role: int = Qt.ItemDataRole.DisplayRole
    ) -> Any:
        if orientation == Qt.Orientation.Horizontal:
            return "Value" if role == Qt.ItemDataRole.DisplayRole else None
        return super().headerData(section, orientation, role)

    def _on_event(self, event: Any) -> None:
        if event.kind == "global_changed":
            row = self.row_of(event.key) if event.key else -1
            if row >= 0:
                self.dataChanged.emit(self.index(row, 0), self.index(row, 0))
            else:
                self._all_changed()
        elif event.kind == "reset":
            self.beginResetModel()
            self.endResetModel()
