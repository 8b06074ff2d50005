"""Qt-free spreadsheet copy and paste of the two sheets: tab-separated text as data, pastes as commands.

The spreadsheet language of the clipboard (STYLE.md habit 7; the VM Studio language, whole fibre types
or muscles, is :mod:`vm_studio.model.storage`'s clipboard format). The guarantees:

- **Blocks.** :func:`parse_block` reads tab-separated lines (``\\n``, ``\\r\\n`` or ``\\r``) into rows
  of cell texts, dropping blank lines at the end; rows may be ragged. :func:`format_block` writes rows
  back, each cell on one line (tabs and line breaks inside a cell become spaces).
- **A paste is one step or nothing.** :func:`fiber_paste` and :func:`muscle_paste` parse every cell
  first, with the editors' rules (:func:`vm_studio.model.edits.parse_fiber_entry`, the muscle sheet's
  cell commands, :func:`vm_studio.model.schema.parse_value`); a bad cell raises :class:`PasteError`
  naming the cell, and nothing changes. Otherwise they return one
  :class:`~vm_studio.model.commands.Macro` over the cells whose value changes (its undo restores every
  old value), or None when no value would change.
- **Edges.** Cells past the last column are dropped; derived (read-only) cells of the muscle sheet are
  skipped; rows past the last fibre-type row are dropped, rows past the last muscle become new muscles
  (spec 3.5 paste) with the database's default apportioning (spec 3.3) and unique names.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from vm_studio.model import commands, edits, schema, storage
from vm_studio.model import muscles as muscles_mod
from vm_studio.model.commands import Command
from vm_studio.model.fibertypes import FiberTypeDatabase
from vm_studio.model.muscles import Muscle, MuscleDatabase

#: Key prefix of the muscle sheet's fibre-type columns (``composition:<type name>``, as domain events).
COMPOSITION_PREFIX = muscles_mod.composition_key("")


class PasteError(ValueError):
    """A paste refused because of one cell; ``str(error)`` is the user message. Nothing changed."""


# ----------------------------------------------------------------------------------- text blocks
def parse_block(text: str) -> list[list[str]]:
    """Rows of cell texts of tab-separated ``text``; blank lines at the end are dropped.

    Any line break (``\\n``, ``\\r\\n``, ``\\r``) ends a row; rows keep their own lengths (ragged).
    """
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    grid = [line.split("\t") for line in lines]
    while grid and all(not cell.strip() for cell in grid[-1]):
        grid.pop()
    return grid


def block_cell(text: Any) -> str:
    """``text`` as one spreadsheet cell: tabs and line breaks become spaces."""
    return str(text).replace("\t", " ").replace("\r", " ").replace("\n", " ")


def format_block(rows: Iterable[Iterable[Any]]) -> str:
    """Tab-separated lines of ``rows`` (no line break after the last)."""
    return "\n".join("\t".join(block_cell(cell) for cell in row) for row in rows)


def selection_block(
    chosen: Collection[tuple[int, int]],
    text: Callable[[int, int], Any],
    skip_row: Callable[[int], bool] = lambda _row: False,
) -> str:
    """The block of the selected cells ``chosen`` (row, column) of a sheet, as :func:`format_block`.

    The block spans the selected rows and columns; cells inside it not selected are empty, rows for
    which ``skip_row`` is true (group titles) are left out.
    """
    if not chosen:
        return ""
    rows = sorted({r for r, _ in chosen})
    columns = sorted({c for _, c in chosen})
    return format_block(
        [text(r, c) if (r, c) in chosen else "" for c in columns] for r in rows if not skip_row(r)
    )


def without_header(grid: list[list[str]], header_names: Collection[str]) -> list[list[str]]:
    """``grid`` without its first row when that row's first cell is one of ``header_names``."""
    if grid and grid[0] and grid[0][0].strip() in header_names:
        return grid[1:]
    return grid


@dataclass(frozen=True)
class BlockRow:
    """One row of a pasted block placed on a sheet: its sheet row and (sheet column, text) cells."""

    row: int
    cells: list[tuple[int, str]]


def place_block(
    grid: Sequence[Sequence[str]],
    start_row: int,
    start_column: int,
    n_rows: int,
    n_columns: int,
    skip_row: Callable[[int], bool] = lambda _row: False,
    keep_rows_past_end: bool = False,
) -> list[BlockRow]:
    """Where the cells of ``grid`` land with its first cell at (``start_row``, ``start_column``).

    Cells past the last column (``n_columns``) are dropped. Sheet rows for which ``skip_row`` is true
    are passed over (the block continues below them). Rows past the last row (``n_rows``) are dropped,
    or kept (numbered on) when ``keep_rows_past_end``.
    """
    placed: list[BlockRow] = []
    row = start_row
    for line in grid:
        while row < n_rows and skip_row(row):
            row += 1
        if row >= n_rows and not keep_rows_past_end:
            break
        cells = [(start_column + k, cell) for k, cell in enumerate(line) if start_column + k < n_columns]
        placed.append(BlockRow(row, cells))
        row += 1
    return placed


# ----------------------------------------------------------------------------------- fibre types
def param_symbol(key: str) -> str:
    """The schema symbol of ``key`` (the row header of the fibre-type sheets), or the key itself."""
    try:
        return schema.PARAMS[key].symbol
    except KeyError:
        return key


def fiber_paste(
    db: FiberTypeDatabase,
    row_keys: Sequence[str | None],
    grid: Sequence[Sequence[str]],
    start_row: int,
    start_column: int,
    parse: Callable[[str, str], Any] = edits.parse_fiber_entry,
) -> Command | None:
    """The command pasting ``grid`` on a fibre-type sheet (rows ``row_keys``, a column per type).

    ``row_keys`` are the sheet's parameter keys, None for a group title row (passed over). Every cell
    is parsed with ``parse`` (the fibre-type editor's entry rules); names must stay non-empty and
    unique (spec 2.5).

    Raises
    ------
    PasteError
        A cell is not acceptable (the message names its row and column), a name would be empty or two
        types would share a name.
    """
    n_rows = len(row_keys)
    placed = place_block(
        grid, start_row, start_column, n_rows, len(db.types), skip_row=lambda r: row_keys[r] is None
    )
    names = list(db.names())
    values: list[tuple[int, str, Any]] = []
    for block_row in placed:
        key = row_keys[block_row.row]
        assert key is not None  # title rows are passed over
        for column, cell in block_row.cells:
            try:
                value = parse(key, cell)
            except ValueError as exc:
                raise PasteError(
                    f"Paste refused (row {param_symbol(key)}, column {column + 1}): {exc}"
                ) from None
            if key == "name":
                if not value:
                    raise PasteError("Paste refused: empty fibre-type name")
                names[column] = value
            values.append((column, key, value))
    if len(set(names)) != len(names):
        raise PasteError("Paste refused: fibre-type names would not be unique")
    steps: list[Command] = [
        commands.SetTypeValue(db, column, key, value)
        for column, key, value in values
        if db.types[column][key] != value
    ]
    return commands.Macro(f"Paste {len(steps)} values", steps) if steps else None


# ----------------------------------------------------------------------------------- muscles
class MuscleSheet(Protocol):
    """The muscle sheet as a paste sees it (``vm_studio.gui.muscle_table_model.MuscleTableModel``)."""

    def column_keys(self) -> list[str]:
        """Column keys: muscle values, derived values, ``composition:<type>`` columns."""
        ...

    def edit_text(self, row: int, key: str) -> str:
        """The full-precision text of a cell."""
        ...

    def make_set_command(self, row: int, key: str, text: Any) -> Command:
        """The command entering ``text`` in a cell (``ValueError`` with a message if not acceptable)."""
        ...


def muscle_mapping_from_cells(
    db: MuscleDatabase,
    cells: Iterable[tuple[str, str]],
    read_only: Collection[str],
    label: Callable[[str], str],
    where: str,
) -> dict[str, Any]:
    """The file-format mapping of a new muscle from (column key, text) cells (spec 3.5 paste).

    A blank muscle's values, overwritten by each non-empty cell (a name cell even when empty); read-only
    columns are skipped. An "x/n" cell with units gives the type ``x`` of the PCSA in ``n`` units,
    apportioned with the database's default method (spec 3.3).

    Raises
    ------
    ValueError
        A cell is not acceptable; the message starts with ``where`` (the row) and ``label(key)``.
    """
    mapping: dict[str, Any] = Muscle.blank().to_dict()
    composition: dict[str, Any] = {}
    method_entry: dict[str, Any] = {"method": db.default_apportion}
    if db.default_apportion == "geometric":
        method_entry["geometric_g"] = db.default_geometric_g
    for key, cell in cells:
        if key in read_only or (not cell.strip() and key != "name"):
            continue
        try:
            if key.startswith(COMPOSITION_PREFIX):
                fraction, n_units = muscles_mod.parse_composition_cell(cell)
                if n_units:
                    composition[key[len(COMPOSITION_PREFIX) :]] = {
                        "fraction": fraction,
                        "n_units": n_units,
                        **method_entry,
                    }
            else:
                mapping[key] = schema.parse_value(key, cell, "muscle")
        except ValueError as exc:
            raise ValueError(f"{where}, {label(key)}: {exc}") from None
    mapping["composition"] = composition
    return mapping


def muscle_paste(
    db: MuscleDatabase,
    sheet: MuscleSheet,
    grid: Sequence[Sequence[str]],
    start_row: int,
    start_column: int,
    read_only: Collection[str],
    label: Callable[[str], str],
) -> Command | None:
    """The command pasting ``grid`` on the muscle sheet with its first cell at (row, column).

    Cells of existing muscles are entered with ``sheet.make_set_command`` (those equal to the cell's
    text are left alone); rows past the last muscle become new muscles (:func:`muscle_mapping_from_cells`,
    names made unique with :func:`vm_studio.model.edits.unique_name`). Read-only columns (``read_only``)
    are skipped; ``label(key)`` names a column in messages.

    Raises
    ------
    PasteError
        A cell is not acceptable; the message names its row and column.
    """
    keys = sheet.column_keys()
    n_rows = len(db.muscles)
    steps: list[Command] = []
    new_mappings: list[dict[str, Any]] = []
    try:
        for block_row in place_block(
            grid, start_row, start_column, n_rows, len(keys), keep_rows_past_end=True
        ):
            row = block_row.row
            cells = [(keys[column], cell) for column, cell in block_row.cells]
            if row >= n_rows:
                new_mappings.append(muscle_mapping_from_cells(db, cells, read_only, label, f"row {row + 1}"))
                continue
            for key, cell in cells:
                if key in read_only or cell.strip() == sheet.edit_text(row, key):
                    continue
                try:
                    steps.append(sheet.make_set_command(row, key, cell))
                except ValueError as exc:
                    raise ValueError(f"row {row + 1}, {label(key)}: {exc}") from None
    except ValueError as exc:
        raise PasteError(f"paste refused, nothing changed - {exc}") from None
    taken = {m.name for m in db.muscles}
    for k, mapping in enumerate(new_mappings):
        mapping["name"] = edits.unique_name(mapping["name"], taken)
        taken.add(mapping["name"])
        try:
            muscle = storage.muscle_from_mapping(mapping, db.fiber_db)
        except ValueError as exc:
            raise PasteError(f"paste refused, nothing changed - row {n_rows + k + 1}: {exc}") from None
        steps.append(commands.InsertMuscle(db, n_rows + k, muscle))
    return commands.Macro(f"Paste {len(grid)} row(s)", steps) if steps else None


__all__ = [
    "COMPOSITION_PREFIX",
    "BlockRow",
    "MuscleSheet",
    "PasteError",
    "block_cell",
    "fiber_paste",
    "format_block",
    "muscle_mapping_from_cells",
    "muscle_paste",
    "param_symbol",
    "parse_block",
    "place_block",
    "selection_block",
    "without_header",
]
