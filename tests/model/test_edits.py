"""The editors' rules as data (vm_studio.model.edits): unique names, the V0.5 sign rule, and row or
column edits as one undoable command each."""

from __future__ import annotations

import pytest

from vm_studio.model import commands, edits
from vm_studio.model.commands import EditError, History
from vm_studio.model.muscles import Muscle


# ----------------------------------------------------------------------------------- names
@pytest.mark.parametrize(
    ("wanted", "taken", "expected"),
    [
        ("S", {"SS", "F"}, "S"),
        ("S", {"S"}, "S_2"),
        ("S", {"S", "S_2", "S_3"}, "S_4"),
        ("", {"muscle"}, "muscle_2"),
        ("", set(), "muscle"),
    ],
)
def test_unique_name_is_never_taken(wanted, taken, expected):
    assert edits.unique_name(wanted, taken) == expected
    assert expected not in taken


def test_unique_name_of_an_empty_type_name():
    assert edits.unique_name("", ["type"], edits.EMPTY_TYPE_NAME) == "type_2"


def test_copies_are_renamed_against_the_database_and_each_other(human_db, muscle_db):
    copies = edits.fiber_type_copies([human_db.types[1], human_db.types[1]], human_db)
    assert [ft["name"] for ft in copies.items] == ["S_2", "S_3"]
    assert copies.renamed == ["S → S_2", "S → S_3"]
    assert copies.items[0] is not human_db.types[1] and human_db.types[1]["name"] == "S"
    assert copies.renamed_note("; renamed ") == "; renamed S → S_2, S → S_3"
    muscles = edits.muscle_copies([muscle_db.muscles[0], Muscle("fresh")], muscle_db)
    assert [m.name for m in muscles.items] == ["m100_2", "fresh"] and muscles.renamed == ["m100 → m100_2"]
    assert edits.Copies().renamed_note("renamed ") == ""


def test_new_items_have_unique_names(human_db, muscle_db):
    first = edits.new_fiber_type(human_db)
    assert first["name"] == "new_type"
    human_db.insert_type(0, first)
    assert edits.new_fiber_type(human_db)["name"] == "new_type_2"
    muscle = edits.new_muscle(muscle_db)
    assert muscle.name == "new_muscle" and muscle.mass_g == 0.0 and muscle.composition == {}


# ----------------------------------------------------------------------------------- V0.5 sign
@pytest.mark.parametrize(("text", "meant"), [("1.2", "-1.2"), (" +0.5 ", "-0.5"), ("3e-1", "-3e-1")])
def test_a_positive_v_half_is_refused_naming_the_negative_value(text, meant):
    with pytest.raises(ValueError, match="must be negative") as refused:
        edits.parse_fiber_entry("v_half_l0_per_s", text)
    assert f"Did you mean {meant}?" in str(refused.value)


def test_a_negative_v_half_and_other_entries_are_parsed_by_the_schema():
    assert edits.parse_fiber_entry("v_half_l0_per_s", "-1.2") == -1.2
    assert edits.parse_fiber_entry("v_half_l0_per_s", -0.5) == -0.5  # a number, not typed text
    assert edits.parse_fiber_entry("f_half_pps", "8") == 8.0  # f0.5 is positive
    assert edits.parse_fiber_entry("sarcomere_length_um", "2.4") == 2.4  # a global
    with pytest.raises(ValueError, match="must be a number"):
        edits.parse_fiber_entry("v_half_l0_per_s", "fast")


def test_cell_commands_set_a_global_or_a_type_value(human_db):
    edits.fiber_cell_command(human_db, None, "sarcomere_length_um", 2.5).apply()
    edits.fiber_cell_command(human_db, 0, "fmin_f05", 0.4).apply()
    assert human_db.globals["sarcomere_length_um"] == 2.5 and human_db.types[0]["fmin_f05"] == 0.4


def test_a_type_name_must_be_unique_and_non_empty(human_db):
    for name in ("S", ""):
        with pytest.raises(EditError, match="name"):
            edits.fiber_cell_command(human_db, 0, "name", name).apply()
    assert human_db.names() == ["SS", "S", "F"]


# ----------------------------------------------------------------------------------- fibre types
def test_insert_delete_and_move_types_are_one_step_each(human_db):
    before = human_db.copy()
    history = History()
    copies = edits.fiber_type_copies(human_db.types[:2], human_db)
    history.do(edits.insert_fiber_types(human_db, copies.items, 1, "Paste fibre types"))
    assert human_db.names() == ["SS", "SS_2", "S_2", "S", "F"]
    history.do(edits.delete_fiber_types(human_db, [1, 2]))
    assert human_db.names() == ["SS", "S", "F"]
    move = edits.move_fiber_types(human_db, [0, 1], +1)
    assert move is not None
    history.do(move)
    assert human_db.names() == ["F", "SS", "S"]
    assert edits.move_fiber_types(human_db, [1, 2], +1) is None  # past the last column
    assert edits.move_fiber_types(human_db, [0], -1) is None
    assert edits.move_fiber_types(human_db, [], 1) is None
    for _ in range(3):
        history.undo()
    assert human_db.content_equal(before)


def test_one_column_is_one_plain_command(human_db):
    assert isinstance(edits.delete_fiber_types(human_db, [2]), commands.RemoveType)
    assert isinstance(
        edits.insert_fiber_types(human_db, [edits.new_fiber_type(human_db)], 0, "x"), commands.InsertType
    )


def test_deleting_types_in_use_asks_naming_the_consequence():
    users = {"S": ["biceps", "triceps"], "F": [f"m{i}" for i in range(8)], "SS": []}
    used = edits.types_in_use(["SS", "S", "F"], lambda name: users[name])
    assert used == {"S": ["biceps", "triceps"], "F": users["F"]}
    question = edits.delete_used_types_question(used)
    assert "S: used by 2 muscles (biceps, triceps)" in question
    assert "F: used by 8 muscles (m0, m1, m2, m3, m4, m5 and 2 more)" in question
    assert "missing fibre type" in question
    assert "1 muscle (" in edits.delete_used_types_question({"S": ["biceps"]})


# ----------------------------------------------------------------------------------- muscles
def test_insert_delete_and_move_muscles_are_one_step_each(muscle_db):
    before = muscle_db.copy()
    history = History()
    copies = edits.muscle_copies(muscle_db.muscles[:1], muscle_db)
    history.do(edits.insert_muscles(muscle_db, copies.items, 0, "Paste muscles"))
    assert [m.name for m in muscle_db.muscles] == ["m100_2", "m100", "m250", "m150"]
    delete = edits.delete_muscles(muscle_db, [0, 2], "Delete muscles")
    assert delete.text == "Delete muscles (2)"
    history.do(delete)
    assert [m.name for m in muscle_db.muscles] == ["m100", "m150"]
    move = edits.move_muscles(muscle_db, [0], +1)
    assert move is not None
    history.do(move)
    assert [m.name for m in muscle_db.muscles] == ["m150", "m100"]
    assert edits.move_muscles(muscle_db, [1], +1) is None
    for _ in range(3):
        history.undo()
    assert muscle_db.content_equal(before)


def test_unknown_types_of_pasted_muscles(muscle_db):
    stranger = Muscle("x")
    stranger.composition = dict(muscle_db.muscles[0].composition)
    stranger.composition["Q"] = stranger.composition.pop("S")
    assert edits.unknown_types([muscle_db.muscles[0], stranger], muscle_db.fiber_db) == ["Q"]


def test_distributing_all_muscles_sets_the_database_default(muscle_db):
    history = History()
    history.do(edits.distribute_units(muscle_db, [0], "equal"))
    assert muscle_db.muscles[0].composition["S"].unit_pcsa == pytest.approx([0.12] * 5)
    assert muscle_db.default_apportion == "default"  # not every muscle
    history.do(edits.distribute_units(muscle_db, [0, 1, 2], "geometric", 0.5))
    assert (muscle_db.default_apportion, muscle_db.default_geometric_g) == ("geometric", 0.5)
    history.undo()
    assert muscle_db.default_apportion == "default"
    for g in (None, 0.0, -1.0):
        with pytest.raises(ValueError, match="g must be > 0"):
            edits.distribute_units(muscle_db, [0], "geometric", g)
