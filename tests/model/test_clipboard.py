"""Spreadsheet copy and paste as data (vm_studio.model.clipboard): blocks, placement on a sheet, and
pastes turned into one undoable command or refused with a message that leaves every old value."""

from __future__ import annotations

from typing import Any

import pytest

from vm_studio.model import clipboard, commands, schema
from vm_studio.model.commands import History
from vm_studio.model.muscles import composition_key, parse_composition_cell

DERIVED = frozenset(schema.DERIVED_COLUMNS.keys)
#: Muscle values with the derived columns among them (the GUI's order differs; the paste follows the keys).
BASE_COLUMNS = (
    *schema.MUSCLE_COLUMNS.keys[:3],
    *schema.DERIVED_COLUMNS.keys,
    *schema.MUSCLE_COLUMNS.keys[3:],
)


class Sheet:
    """A Qt-free muscle sheet with the columns of the GUI's (composition columns in database order)."""

    def __init__(self, db: Any) -> None:
        self.db = db

    def column_keys(self) -> list[str]:
        return [*BASE_COLUMNS, *(composition_key(t) for t in self.db.fiber_db.names())]

    def edit_text(self, row: int, key: str) -> str:
        muscle = self.db.muscles[row]
        if key in DERIVED:
            return "derived"
        if key.startswith(clipboard.COMPOSITION_PREFIX):
            comp = muscle.composition.get(key[len(clipboard.COMPOSITION_PREFIX) :])
            return "0/0" if comp is None else comp.cell_text()
        value = getattr(muscle, key)
        return repr(value) if isinstance(value, float) else str(value)

    def make_set_command(self, row: int, key: str, text: Any) -> commands.Command:
        if key.startswith(clipboard.COMPOSITION_PREFIX):
            fraction, n_units = parse_composition_cell(str(text))
            return commands.SetComposition(
                self.db, row, key[len(clipboard.COMPOSITION_PREFIX) :], fraction, n_units
            )
        return commands.SetMuscleValue(self.db, row, key, schema.parse_value(key, text, "muscle"))


def label(key: str) -> str:
    return f"<{key}>"


def first_level_keys() -> list[str | None]:
    return list(schema.FIRST_LEVEL.keys)


# ----------------------------------------------------------------------------------- blocks
def test_parse_block_reads_any_line_break_and_keeps_ragged_rows():
    assert clipboard.parse_block("1\t2\r\n3\r4\t5\t6\n\n\t\n") == [["1", "2"], ["3"], ["4", "5", "6"]]
    assert clipboard.parse_block("a\n\nb\n") == [["a"], [""], ["b"]]  # a blank line inside stays
    assert clipboard.parse_block("") == []


def test_format_block_keeps_each_cell_on_one_line():
    text = clipboard.format_block([["a\tb", "c\nd"], ["1"]])
    assert text == "a b\tc d\n1"
    assert clipboard.parse_block(text) == [["a b", "c d"], ["1"]]


def test_selection_block_fills_gaps_and_leaves_out_title_rows():
    chosen = {(0, 0), (0, 2), (1, 1), (2, 2)}
    text = clipboard.selection_block(chosen, lambda r, c: f"{r}{c}", skip_row=lambda r: r == 1)
    assert text == "00\t\t02\n\t\t22"
    assert clipboard.selection_block(set(), lambda r, c: "x") == ""


def test_without_header_drops_a_header_line_only():
    grid = [["Muscle name", "Mass (g)"], ["m1", "100"]]
    assert clipboard.without_header(grid, {"Muscle name"}) == [["m1", "100"]]
    assert clipboard.without_header(grid[1:], {"Muscle name"}) == [["m1", "100"]]


def test_place_block_drops_cells_past_the_last_column_and_row():
    placed = clipboard.place_block([["a", "b", "c"], ["d"], ["e"]], 1, 1, n_rows=2, n_columns=3)
    assert placed == [clipboard.BlockRow(1, [(1, "a"), (2, "b")])]  # row 2 and column 3 do not exist
    kept = clipboard.place_block([["a"], ["b"]], 1, 0, n_rows=2, n_columns=1, keep_rows_past_end=True)
    assert [b.row for b in kept] == [1, 2]


def test_place_block_passes_over_skipped_rows():
    placed = clipboard.place_block(
        [["a"], ["b"]], 0, 0, n_rows=4, n_columns=1, skip_row=lambda r: r in (0, 2)
    )
    assert placed == [clipboard.BlockRow(1, [(0, "a")]), clipboard.BlockRow(3, [(0, "b")])]


# ----------------------------------------------------------------------------------- fibre types
def test_fiber_paste_of_a_good_block_is_one_undo_step(human_db):
    before = human_db.copy()
    keys = first_level_keys()
    grid = clipboard.parse_block("0.4\t0.45\t0.55\n2.5\t2.25\t3\n")
    command = clipboard.fiber_paste(human_db, keys, grid, keys.index("fmin_f05"), 0)
    assert isinstance(command, commands.Macro) and len(command.commands) == 6
    history = History()
    history.do(command)
    assert [ft["fmin_f05"] for ft in human_db.types] == [0.4, 0.45, 0.55]
    assert [ft["fmax_f05"] for ft in human_db.types] == [2.5, 2.25, 3.0]
    history.undo()
    assert human_db.content_equal(before) and not history.can_undo


@pytest.mark.parametrize(
    ("key", "text", "message"),
    [
        ("f_half_pps", "7\tquick\t21", r"Paste refused \(row f0.5, column 2\): "),  # text in a numeric cell
        ("f_half_pps", "7\t-3", r"\(row f0.5, column 2\): f0.5 must be in"),  # out of bounds
        ("v_half_l0_per_s", "-1\t1.2", r"column 2\): V0.5 .* must be negative"),  # a positive V0.5
        ("fmin_f05", "0.4\t0.45\t0.5\nabc", r"\(row fmax, column 1\): fmax must be a number"),  # ragged
    ],
)
def test_fiber_paste_refuses_a_bad_cell_and_changes_nothing(human_db, key, text, message):
    before = human_db.copy()
    keys = first_level_keys()
    with pytest.raises(clipboard.PasteError, match=message):
        clipboard.fiber_paste(human_db, keys, clipboard.parse_block(text), keys.index(key), 0)
    assert human_db.content_equal(before)


def test_fiber_paste_drops_what_lies_past_the_last_row_and_column(human_db):
    keys = first_level_keys()
    last = len(keys) - 1  # comments
    grid = [["a", "b", "c", "d", "e"], ["past the last row"]]
    command = clipboard.fiber_paste(human_db, keys, grid, last, 1)
    assert command is not None
    command.apply()
    assert [ft["comments"] for ft in human_db.types][1:] == ["a", "b"]


def test_fiber_paste_passes_over_title_rows(human_db):
    keys: list[str | None] = [None, "fmin_f05", None, "fmax_f05"]
    command = clipboard.fiber_paste(human_db, keys, [["0.4"], ["2.5"]], 0, 0)
    assert command is not None
    command.apply()
    assert (human_db.types[0]["fmin_f05"], human_db.types[0]["fmax_f05"]) == (0.4, 2.5)


def test_fiber_paste_keeps_names_non_empty_and_unique(human_db):
    keys = first_level_keys()
    with pytest.raises(clipboard.PasteError, match="would not be unique"):
        clipboard.fiber_paste(human_db, keys, [["S"]], 0, 0)
    with pytest.raises(clipboard.PasteError, match="empty fibre-type name"):
        clipboard.fiber_paste(human_db, keys, [[""]], 0, 0)
    command = clipboard.fiber_paste(human_db, keys, [["S", "SS"]], 0, 0)  # a swap is fine as a whole
    assert command is not None and len(command.commands) == 2


def test_fiber_paste_of_the_same_values_is_nothing(human_db):
    keys = first_level_keys()
    assert clipboard.fiber_paste(human_db, keys, [["SS", "S", "F"]], 0, 0) is None


# ----------------------------------------------------------------------------------- muscles
def test_muscle_paste_overwrites_cells_skips_derived_ones_and_undoes_in_one_step(muscle_db):
    before = muscle_db.copy()
    sheet = Sheet(muscle_db)
    keys = sheet.column_keys()
    # mass, L0, PCSA (derived: skipped), F0 (derived: skipped) of rows 1-2; row 2 ragged
    grid = clipboard.parse_block("200\t20\t999\t999\n300\n")
    command = clipboard.muscle_paste(muscle_db, sheet, grid, 0, keys.index("mass_g"), DERIVED, label)
    assert command is not None and len(command.commands) == 3
    history = History()
    history.do(command)
    assert (muscle_db.muscles[0].mass_g, muscle_db.muscles[0].l0_cm, muscle_db.muscles[1].mass_g) == (
        200.0,
        20.0,
        300.0,
    )
    assert muscle_db.muscles[1].l0_cm == before.muscles[1].l0_cm
    history.undo()
    assert muscle_db.content_equal(before)


def test_muscle_paste_past_the_last_row_adds_muscles_with_unique_names(muscle_db):
    sheet = Sheet(muscle_db)
    n = len(muscle_db.muscles)
    keys = sheet.column_keys()
    first = {"name": "m100", "mass_g": "100", "l0_cm": "10", "l0t_cm": "20", "path_lmax_cm": "32"}
    first[composition_key("S")] = "1/4"
    second = {"mass_g": "50", "l0_cm": "5", "l0t_cm": "10", "path_lmax_cm": "16"}
    short = keys.index("path_lmax_cm") + 1  # a ragged row: no Ur, no fibre types
    grid = [[first.get(k, "") for k in keys], [second.get(k, "") for k in keys[:short]]]
    command = clipboard.muscle_paste(muscle_db, sheet, grid, n, 0, DERIVED, label)
    assert command is not None
    command.apply()
    added = muscle_db.muscles[n:]
    assert [m.name for m in added] == ["m100_2", "muscle"]
    assert added[0].composition["S"].n_units == 4 and added[0].composition["S"].method == "default"
    assert added[1].composition == {} and added[1].ur == 0.8  # a short row keeps the blank values
    command.revert()
    assert len(muscle_db.muscles) == n


def test_new_muscles_follow_the_default_apportioning(muscle_db):
    muscle_db.set_field("default_apportion", "geometric")
    muscle_db.set_field("default_geometric_g", 0.25)
    mapping = clipboard.muscle_mapping_from_cells(
        muscle_db,
        [("name", "m"), (composition_key("F"), "0.5/3"), ("pcsa_cm2", "x")],
        DERIVED,
        label,
        "row 4",
    )
    assert mapping["composition"] == {
        "F": {"fraction": 0.5, "n_units": 3, "method": "geometric", "geometric_g": 0.25}
    }


@pytest.mark.parametrize(
    ("start_row", "text", "message"),
    [
        (0, "1\tx", r"row 1, <l0_cm>: "),  # text in a numeric cell of an existing muscle
        (3, "m\tmany", r"row 4, <mass_g>: "),  # ... of a new muscle
        (0, "1\t2\n3\t4\n5\t6\n7\tseven", r"row 4, <l0_cm>"),  # the bad cell past the end refuses all
    ],
)
def test_muscle_paste_refuses_a_bad_cell_and_changes_nothing(muscle_db, start_row, text, message):
    before = muscle_db.copy()
    sheet = Sheet(muscle_db)
    column = 0 if start_row == 3 else sheet.column_keys().index("mass_g")
    with pytest.raises(clipboard.PasteError, match="paste refused, nothing changed - " + message):
        clipboard.muscle_paste(
            muscle_db, sheet, clipboard.parse_block(text), start_row, column, DERIVED, label
        )
    assert muscle_db.content_equal(before)


def test_muscle_paste_of_the_same_values_is_nothing(muscle_db):
    sheet = Sheet(muscle_db)
    grid = [[sheet.edit_text(0, "name"), sheet.edit_text(0, "mass_g")]]
    assert clipboard.muscle_paste(muscle_db, sheet, grid, 0, 0, DERIVED, label) is None
