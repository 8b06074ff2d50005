"""Qt table model of the muscle sheet (spec 3.1, paper Fig. 5A).

One row per muscle of a :class:`vm_studio.model.muscles.MuscleDatabase`. Columns, in Virtual Muscle's
order: name, mass (g), fascicle L0 (cm), PCSA (cm^2, derived), F0 (N, derived), tendon L0T (cm),
path Lmax (cm), fascicle Lmax (L0, derived), Ur, then one "x/n" column per fibre type of the linked
fibre-type database (recruitment-rank order), holding the type's fraction of the muscle's PCSA and its
number of motor units (spec 3.3).

The model is a thin adapter (STYLE.md): columns, values, derived quantities, headers, parsing and the
cells validation issues colour come from :mod:`vm_studio.model.muscle_sheet` (re-exported here); every
edit becomes one domain command pushed on the document's undo stack; domain events (muscle database
*and* its fibre-type database) become Qt signals.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QAbstractTableModel, QModelIndex, QObject, QPersistentModelIndex, Qt, Signal

from vm_studio.gui.theme import CELL_BRUSHES
from vm_studio.gui.validation_panel import accepted_issues
from vm_studio.model import derived, muscle_sheet
from vm_studio.model.events import Event
from vm_studio.model.muscle_sheet import (
    BASE_COLUMNS,
    COMPOSITION_PREFIX,
    DERIVED_KEYS,
    CellIssue,
    column_label,  # noqa: F401 (importable from here, as the sheet's other names)
    composition_edit_text,
    composition_key,
    composition_text,
    format_number,
    header_text,
    parse_composition,  # noqa: F401 (importable from here)
    schema_param,
    types_in_rank_order,
)
from vm_studio.model.muscles import TypeComposition

#: Cell colours, derived from the application palette (dark palettes give dark cells).
DERIVED_BRUSH = CELL_BRUSHES.derived
DERIVED_TEXT_BRUSH = CELL_BRUSHES.derived_text
ERROR_BRUSH = CELL_BRUSHES.error
WARNING_BRUSH = CELL_BRUSHES.warning


def push_checked(document: Any, command: Any) -> str | None:
    """Apply a domain command and put it on ``document``'s undo stack; return the domain's refusal.

    The command is applied first (the domain refuses bad edits before mutating), then pushed as already
    applied, so a refused edit leaves nothing on the stack and nothing changed.
    """
    try:
        command.apply()
    except (ValueError, KeyError, IndexError, TypeError) as exc:
        return str(exc).strip("'\"") or type(exc).__name__
    document.push(command, already_applied=True)
    return None


def push_entry(document: Any, make_command: Callable[[], Any], where: str, refused: Any) -> bool:
    """Make the command of a cell entry (``make_command`` raises ValueError for a bad entry) and push it
    with :func:`push_checked`; True when it was applied. A refusal emits ``"<where>: <why>"`` on the
    ``refused`` signal and changes nothing."""
    try:
        command = make_command()
    except ValueError as exc:
        refused.emit(f"{where}: {exc}")
        return False
    problem = push_checked(document, command)
    if problem is not None:
        refused.emit(f"{where}: {problem}")
        return False
    return True


class MuscleTableModel(QAbstractTableModel):
    """The muscle sheet over a ``MuscleDocument``.

    Signals
    -------
    edit_refused(str)
        A cell entry was refused (bad number, bad "x/n", duplicate name); the old value is kept.
    """

    edit_refused = Signal(str)

    def __init__(self, document: Any = None, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._document: Any = None
        self._db: Any = None
        self._fiber_db: Any = None
        self._type_names: list[str] = []
        self._keys_source: list[str] | None = None
        self._key_tuple: tuple[str, ...] = BASE_COLUMNS
        self._n_rows = 0
        self._cell_issues: dict[tuple[int, str], CellIssue] = {}
        self._all_issues: list[Any] = []
        self._acceptances: Any = None
        if document is not None:
            self.set_document(document)

    # -- document wiring --------------------------------------------------------------------------------
    @property
    def document(self) -> Any:
        return self._document

    @property
    def db(self) -> Any:
        return self._db

    def set_document(self, document: Any) -> None:
        if self._document is not None:
            with contextlib.suppress(RuntimeError, TypeError):
                self._document.replaced.disconnect(self._on_replaced)
        self._document = document
        if document is not None:
            document.replaced.connect(self._on_replaced)
        self._attach(document.db if document is not None else None)

    def _on_replaced(self) -> None:
        self._attach(self._document.db)

    def _attach(self, db: Any) -> None:
        self.beginResetModel()
        if self._db is not None:
            self._db.events.disconnect(self._on_muscle_event)
        self._detach_fiber_db()
        self._db = db
        if db is not None:
            db.events.connect(self._on_muscle_event)
            self._attach_fiber_db(db.fiber_db)
        self._type_names = types_in_rank_order(db.fiber_db) if db is not None else []
        self._n_rows = len(db.muscles) if db is not None else 0
        self.endResetModel()

    def _attach_fiber_db(self, fiber_db: Any) -> None:
        self._fiber_db = fiber_db
        if fiber_db is not None:
            fiber_db.events.connect(self._on_fiber_event)

    def _detach_fiber_db(self) -> None:
        if self._fiber_db is not None:
            with contextlib.suppress(ValueError, KeyError):
                self._fiber_db.events.disconnect(self._on_fiber_event)
        self._fiber_db = None

    def _sync_fiber_db(self) -> bool:
        """Follow ``db.fiber_db`` if it was replaced (retarget, spec 3.5); True when columns changed."""
        if self._db is None:
            return False
        if self._db.fiber_db is not self._fiber_db:
            self._detach_fiber_db()
            self._attach_fiber_db(self._db.fiber_db)
        names = types_in_rank_order(self._db.fiber_db)
        changed = names != self._type_names
        return changed

    def _reset(self) -> None:
        self.beginResetModel()
        self._sync_fiber_db()
        self._type_names = types_in_rank_order(self._db.fiber_db) if self._db is not None else []
        self._n_rows = len(self._db.muscles) if self._db is not None else 0
        self.endResetModel()

    # -- domain events -> Qt signals ---------------------------------------------------------------------
    def _on_muscle_event(self, event: Event) -> None:
        kind = event.kind
        if self._sync_fiber_db() or kind == "reset":
            self._reset()
            return
        n_rows = self._n_rows
        count = max(1, event.count)
        if kind == "inserted" and event.index is not None:
            # The domain has inserted already; the cached row count keeps Qt's view consistent.
            self.beginInsertRows(QModelIndex(), event.index, event.index + count - 1)
            self._n_rows = len(self._db.muscles)
            self.endInsertRows()
        elif kind == "removed" and event.index is not None:
            self.beginRemoveRows(QModelIndex(), event.index, event.index + count - 1)
            self._n_rows = len(self._db.muscles)
            self.endRemoveRows()
        elif kind == "moved" and event.index is not None and event.dest is not None:
            src, dest = int(event.index), int(event.dest)
            # Qt's destination is the row *before which* the moved row lands (in the old numbering).
            qt_dest = dest + 1 if dest > src else dest
            if src != dest and self.beginMoveRows(QModelIndex(), src, src, QModelIndex(), qt_dest):
                self.endMoveRows()
            else:
                self._emit_all_changed()
        elif kind == "moved":
            self._reset()
        elif kind == "changed" and event.index is not None and 0 <= event.index < n_rows:
            self.dataChanged.emit(self.index(event.index, 0), self.index(event.index, self.columnCount() - 1))
        else:
            self._emit_all_changed()

    def _on_fiber_event(self, event: Event) -> None:
        if event.kind in ("inserted", "removed", "moved", "reset"):
            self._reset()
            return
        if event.kind == "changed" and event.key in ("name", "rank"):
            self._reset()
            return
        # specific tension, FPE1, FSE coefficients change F0 / fascicle Lmax of every muscle
        self._emit_all_changed()

    def _emit_all_changed(self) -> None:
        if self.rowCount() and self.columnCount():
            self.dataChanged.emit(self.index(0, 0), self.index(self.rowCount() - 1, self.columnCount() - 1))
        self.headerDataChanged.emit(Qt.Orientation.Horizontal, 0, max(0, self.columnCount() - 1))

    # -- validation colouring ---------------------------------------------------------------------------
    def set_issues(self, issues: list[Any]) -> None:
        """Colour cells from ``validate_muscle_db`` issues (errors red, warnings amber, spec 3.4).

        An issue's location names the row (or muscle), the field and, for compositions, the fibre type;
        a composition issue without a type (fractions not summing to 1) colours every type cell.
        Warnings accepted as is (:func:`~vm_studio.gui.validation_panel.accepted_issues`) colour nothing.
        """
        self._all_issues = list(issues)
        store = accepted_issues(self._db)
        if store is not self._acceptances:
            if self._acceptances is not None:
                self._acceptances.changed.disconnect(self._reapply_issues)
            self._acceptances = store
            if store is not None:
                store.changed.connect(self._reapply_issues)
        if store is not None:
            issues = store.open_issues(self._all_issues)
        self._cell_issues = muscle_sheet.cell_issues(issues, self._db, self._type_names)
        self._emit_all_changed()

    def _reapply_issues(self) -> None:
        self.set_issues(self._all_issues)

    def cell_issue(self, row: int, key: str) -> CellIssue | None:
        return self._cell_issues.get((row, key))

    # -- structure ---------------------------------------------------------------------------------------
    @property
    def type_names(self) -> list[str]:
        return list(self._type_names)

    def _keys(self) -> tuple[str, ...]:
        """The column keys, rebuilt only when the list of fibre types is replaced."""
        if self._keys_source is not self._type_names:
            self._keys_source = self._type_names
            self._key_tuple = BASE_COLUMNS + tuple(composition_key(t) for t in self._type_names)
        return self._key_tuple

    def column_keys(self) -> list[str]:
        return list(self._keys())

    def column_key(self, column: int) -> str:
        return self._keys()[column]

    def column_of(self, key: str) -> int:
        return self._keys().index(key)

    def rowCount(self, parent: QModelIndex | QPersistentModelIndex = QModelIndex()) -> int:  # noqa: B008
        if parent.isValid() or self._db is None:
            return 0
        return self._n_rows

    def columnCount(self, parent: QModelIndex | QPersistentModelIndex = QModelIndex()) -> int:  # noqa: B008
        if parent.isValid() or self._db is None:
            return 0
        return len(BASE_COLUMNS) + len(self._type_names)

    def headerData(self, section: int, orientation: Qt.Orientation, role: int = Qt.ItemDataRole.DisplayRole):
        if orientation == Qt.Orientation.Vertical:
            if role == Qt.ItemDataRole.DisplayRole:
                return str(section + 1)
            return None
        if self._db is None or not 0 <= section < self.columnCount():
            return None
        key = self.column_key(section)
        if role == Qt.ItemDataRole.DisplayRole:
            return (
                header_text(key).replace(" (", "\n(", 1)
                if not key.startswith(COMPOSITION_PREFIX)
                else (header_text(key).replace(": ", ":\n", 1))
            )
        if role == Qt.ItemDataRole.ToolTipRole:
            return self._header_tooltip(key)
        return None

    def _header_tooltip(self, key: str) -> str:
        if key.startswith(COMPOSITION_PREFIX):
            name = key[len(COMPOSITION_PREFIX) :]
            return (
                f"Fibre type {name}: 'x/n' = fraction x of the whole-muscle PCSA and number n of simulated "
                "motor units. Editing re-apportions the units."
            )
        param = schema_param(key)
        text = header_text(key)
        if param is not None:
            text = param.tooltip()
        if key in DERIVED_KEYS:
            text += "\nDerived (read-only), recomputed on every edit."
        return text

    def flags(self, index: QModelIndex | QPersistentModelIndex) -> Qt.ItemFlag:
        if not index.isValid():
            return Qt.ItemFlag.NoItemFlags
        base = Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable
        if self.column_key(index.column()) in DERIVED_KEYS:
            return base
        return base | Qt.ItemFlag.ItemIsEditable

    # -- values ------------------------------------------------------------------------------------------
    def muscle(self, row: int) -> Any:
        return self._db.muscles[row]

    def raw_value(self, row: int, key: str) -> Any:
        """The full-precision value of a cell (derived ones computed by vm_studio.model.derived)."""
        return muscle_sheet.raw_value(self._db, row, key)

    def _safe_raw(self, row: int, key: str) -> Any:
        try:
            return self.raw_value(row, key)
        except (ZeroDivisionError, ValueError, ArithmeticError):
            return float("nan")

    def display_text(self, row: int, key: str) -> str:
        value = self._safe_raw(row, key)
        if key.startswith(COMPOSITION_PREFIX):
            return composition_text(value)
        return format_number(value)

    def edit_text(self, row: int, key: str) -> str:
        """Full-precision text of a cell (edit role, clipboard)."""
        value = self._safe_raw(row, key)
        if key.startswith(COMPOSITION_PREFIX):
            return composition_edit_text(value)
        if isinstance(value, float):
            return repr(value)
        return "" if value is None else str(value)

    def data(self, index: QModelIndex | QPersistentModelIndex, role: int = Qt.ItemDataRole.DisplayRole):
        if not index.isValid() or self._db is None or index.row() >= len(self._db.muscles):
            return None
        row, key = index.row(), self.column_key(index.column())
        if role == Qt.ItemDataRole.DisplayRole:
            return self.display_text(row, key)
        if role == Qt.ItemDataRole.EditRole:
            return self.edit_text(row, key)
        if role == Qt.ItemDataRole.ToolTipRole:
            return self._tooltip(row, key)
        if role == Qt.ItemDataRole.BackgroundRole:
            CELL_BRUSHES.follow_palette()
            issue = self.cell_issue(row, key)
            if issue is not None:
                return ERROR_BRUSH if issue.severity == "error" else WARNING_BRUSH
            if key in DERIVED_KEYS:
                return DERIVED_BRUSH
            return None
        if role == Qt.ItemDataRole.ForegroundRole and key in DERIVED_KEYS:
            return CELL_BRUSHES.follow_palette().derived_text
        if role == Qt.ItemDataRole.TextAlignmentRole:
            if key == "name":
                return int(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignVCenter)
            return int(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
        return None

    def _tooltip(self, row: int, key: str) -> str:
        m = self._db.muscles[row]
        parts: list[str] = []
        if key in DERIVED_KEYS:
            try:
                parts.append(derived.formula_text(key, m, self._db.fiber_db))
            except (ZeroDivisionError, ValueError, ArithmeticError) as exc:
                parts.append(f"cannot compute: {exc}")
        elif key.startswith(COMPOSITION_PREFIX):
            comp: TypeComposition | None = self._safe_raw(row, key)  # raw_value cannot fail here
            if comp is not None and comp.unit_pcsa:
                sizes = ", ".join(format_number(float(p), 4) for p in comp.unit_pcsa)
                parts.append(f"method: {comp.method}; unit PCSA: {sizes}")
            else:
                parts.append("no motor units")
        else:
            parts.append(self.edit_text(row, key))
            if key == "name" and m.comments:
                parts.append(str(m.comments))
        issue = self.cell_issue(row, key)
        if issue is not None:
            parts.append(f"{issue.severity}: {issue.message}")
        return "\n".join(parts)

    # -- editing -----------------------------------------------------------------------------------------
    def make_set_command(self, row: int, key: str, text: Any) -> Any:
        """Parse ``text`` for cell (row, key) and return the domain command (raises ValueError)."""
        return muscle_sheet.set_command(self._db, row, key, text)

    def setData(
        self, index: QModelIndex | QPersistentModelIndex, value: Any, role: int = Qt.ItemDataRole.EditRole
    ):
        if role != Qt.ItemDataRole.EditRole or not index.isValid() or self._document is None:
            return False
        row, key = index.row(), self.column_key(index.column())
        if str(value) == self.edit_text(row, key):
            return False
        where = f"{header_text(key)}, row {row + 1}"
        return push_entry(
            self._document, lambda: self.make_set_command(row, key, value), where, self.edit_refused
        )
