"""Every editor mutation as a command: apply -> revert restores exactly, apply again redoes exactly."""

import copy

import pytest

from vm_studio.model import commands, scaling
from vm_studio.model.fibertypes import FiberType
from vm_studio.model.muscles import Muscle

from .conftest import DATABASES


def _fiber_state(db):
    return copy.deepcopy(db.globals), [ft.copy() for ft in db.types]


def _muscle_state(db):
    return (
        db.fiber_db,
        db.fiber_db_path,
        [m.copy() for m in db.muscles],
        db.comments,
        db.default_apportion,
        db.default_geometric_g,
        db.recruitment_mode,
    )


def _check(make, state, db):
    before = state(db)
    cmd = make()
    cmd.apply()
    after = state(db)
    assert after != before, f"{cmd!r} changed nothing"
    cmd.revert()
    assert state(db) == before
    cmd.apply()
    assert state(db) == after
    cmd.revert()
    assert state(db) == before
    assert cmd.text


FIBER_COMMANDS = {
    "set_type_value": lambda db: commands.SetTypeValue(db, 1, "omega", 1.3),
    "set_vmax_recomputes_v_half": lambda db: commands.SetTypeValue(db, 2, "vmax_l0_per_s", -10.0),
    "set_global": lambda db: commands.SetGlobal(db, "c1", 20.0),
    "set_comments": lambda db: commands.SetDatabaseField(db, "comments", "new text"),
    "insert_blank": lambda db: commands.InsertType(db, 1),
    "insert_type": lambda db: commands.InsertType(db, 3, FiberType.new_default("X")),
    "remove_type": lambda db: commands.RemoveType(db, 0),
    "move_type": lambda db: commands.MoveType(db, 0, 2),
    "replace_type": lambda db: commands.ReplaceType(db, 0, FiberType.new_default("Y")),
    "scale_sl": lambda db: commands.ApplyChanges(db, scaling.scale_sarcomere_length(db, 2.4)),
    "scale_v_half": lambda db: commands.ApplyChanges(db, scaling.scale_v_half(db, 1, -2.0, True)),
    "scale_f_half": lambda db: commands.ApplyChanges(db, scaling.scale_f_half(db, 2, 30.0, True)),
    "macro": lambda db: commands.Macro(
        "two", [commands.SetGlobal(db, "k1", 0.05), commands.RemoveType(db, 2)]
    ),
}


@pytest.mark.parametrize("name", FIBER_COMMANDS)
def test_fiber_commands_apply_revert_apply(human_db, name):
    _check(lambda: FIBER_COMMANDS[name](human_db), _fiber_state, human_db)


def test_recompute_v_half_command(human_db):
    human_db.types[0].values["v_half_l0_per_s"] = -9.0
    _check(lambda: commands.RecomputeVHalf(human_db), _fiber_state, human_db)


def test_import_types_command(human_db, feline_db):
    feline_db.types[2].values["name"] = "Ffel"
    _check(
        lambda: commands.ImportTypes(human_db, feline_db, ["Ffel"], 1, rescale_fl=True),
        _fiber_state,
        human_db,
    )


def test_set_vmax_moves_v_half(human_db):
    commands.SetTypeValue(human_db, 2, "vmax_l0_per_s", -10.96).apply()
    assert human_db.types[2]["v_half_l0_per_s"] == pytest.approx(-2.0, rel=1e-14)


MUSCLE_COMMANDS = {
    "set_value": lambda db: commands.SetMuscleValue(db, 0, "mass_g", 120.0),
    "set_ur": lambda db: commands.SetMuscleValue(db, 0, "ur", 0.6),
    "set_name": lambda db: commands.SetMuscleValue(db, 1, "name", "renamed"),
    "set_composition": lambda db: commands.SetComposition(db, 0, "S", 0.5, 3),
    "clear_composition": lambda db: commands.SetComposition(db, 0, "F", 0, 0),
    "add_type": lambda db: commands.SetComposition(db, 1, "F", 0.2, 2),
    "set_unit_pcsa": lambda db: commands.SetUnitPcsa(db, 0, "S", 1, 0.2),
    "redistribute_geometric": lambda db: commands.Redistribute(db, 0, None, "geometric", 0.5),
    "redistribute_equal_one_type": lambda db: commands.Redistribute(db, 0, ["S"], "equal"),
    "replace_muscle": lambda db: commands.ReplaceMuscle(db, 0, Muscle("new", 1.0, 1.0, 1.0, 3.0)),
    "insert_blank": lambda db: commands.InsertMuscle(db, 1),
    "insert_muscle": lambda db: commands.InsertMuscle(db, 3, Muscle("x", 5.0, 2.0, 3.0, 6.0)),
    "remove_muscle": lambda db: commands.RemoveMuscle(db, 1),
    "move_muscle": lambda db: commands.MoveMuscle(db, 2, 0),
    "field_mode": lambda db: commands.SetDatabaseField(db, "recruitment_mode", "fes"),
    "field_apportion": lambda db: commands.SetDatabaseField(db, "default_apportion", "equal"),
    "field_comments": lambda db: commands.SetDatabaseField(db, "comments", "hello"),
    "macro": lambda db: commands.Macro(
        "paste", [commands.SetMuscleValue(db, 0, "l0_cm", 9.0), commands.SetComposition(db, 2, "SS", 0.7, 4)]
    ),
}


@pytest.mark.parametrize("name", MUSCLE_COMMANDS)
def test_muscle_commands_apply_revert_apply(muscle_db, name):
    _check(lambda: MUSCLE_COMMANDS[name](muscle_db), _muscle_state, muscle_db)


@pytest.mark.parametrize("which", ["fiber", "muscle"])
def test_database_field_reverted_before_it_was_applied_changes_nothing(muscle_db, which):
    db = muscle_db.fiber_db if which == "fiber" else muscle_db
    field_name = "comments" if which == "muscle" else "c1"
    before = _muscle_state(muscle_db)
    commands.SetDatabaseField(db, field_name, "never applied" if which == "muscle" else 20.0).revert()
    assert _muscle_state(muscle_db) == before


def test_revert_restores_manual_units_and_methods(muscle_db):
    muscle_db.set_unit_pcsa(0, "S", 0, 0.01)
    manual = muscle_db.muscles[0].copy()
    assert {c.method for c in manual.composition.values()} == {"manual"}
    cmd = commands.SetComposition(muscle_db, 0, "S", 0.6, 6)
    cmd.apply()
    assert muscle_db.muscles[0].composition["S"].unit_pcsa[5] == 0.0  # grown row is zero, manual rescale
    cmd.revert()
    assert muscle_db.muscles[0] == manual


def test_retarget_command(muscle_db, feline_db):
    from vm_studio.model import storage

    feline = storage.load_fiber_db(DATABASES / "feline.yaml")
    feline.types[1].values["name"] = "S2"  # now feline has SS, S2, F: S is missing
    with pytest.raises(ValueError, match="'S'"):
        commands.Retarget(muscle_db, feline, "feline.yaml", {}).apply()
    with pytest.raises(ValueError, match="several"):
        muscle_db.retarget(feline, "feline.yaml", {"S": "F"})
    _check(lambda: commands.Retarget(muscle_db, feline, "feline.yaml", {"S": "S2"}), _muscle_state, muscle_db)
    commands.Retarget(muscle_db, feline, "feline.yaml", {"S": "S2"}).apply()
    assert set(muscle_db.muscles[0].composition) == {"S2", "F"} and muscle_db.fiber_db is feline
    assert muscle_db.type_columns() == ["SS", "S2", "F"]


def test_failed_command_leaves_no_trace(muscle_db):
    before = _muscle_state(muscle_db)
    with pytest.raises(ValueError):
        commands.SetComposition(muscle_db, 0, "S", 0.5, 0).apply()
    with pytest.raises(ValueError):
        commands.Macro(
            "bad",
            [
                commands.SetMuscleValue(muscle_db, 0, "mass_g", 1.0),
                commands.Redistribute(muscle_db, 0, None, "geometric", None),
            ],
        ).apply()
    assert _muscle_state(muscle_db) == before
