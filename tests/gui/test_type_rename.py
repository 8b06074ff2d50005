"""Renaming a fibre type in the fibre-type editor renames it in the open muscle database, marks the muscle
file unsaved, and both files saved together reload consistently; undo of a rename restores every
composition exactly. Edits in the editors are atomic: a refused edit (or auto-scaling choice outside the
rule's domain, spec 2.1) changes nothing and is not pushed onto the undo stack."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fiber_fixtures import copy_all, edit_type_value, temp_settings

from vm_studio.gui.main_window import MainWindow
from vm_studio.model import storage, validation


def test_rename_in_fibre_editor_follows_into_muscles(qtbot, tmp_path):
    folder = copy_all(tmp_path)
    win = MainWindow(settings=temp_settings(tmp_path))
    win.fiber_editor.show_message_boxes = False
    win.ask_unsaved = lambda docs: "discard"
    qtbot.addWidget(win)
    win.show()
    assert win.open_muscle_db(folder / "human_arm.yaml")
    muscles = win.muscle_document
    win.tabs.setCurrentIndex(0)
    column = win.fiber_document.db.type_index("S")
    edit_type_value(qtbot, win.fiber_editor, "name", column, "slow")
    assert win.fiber_document.db.types[column].name == "slow"
    assert all("S" not in m.composition for m in muscles.db.muscles)
    assert muscles.dirty and win.fiber_document.dirty
    assert win.save_document(win.fiber_document) and win.save_document(muscles)
    assert not muscles.dirty
    reloaded = storage.load_muscle_db(folder / "human_arm.yaml")
    assert reloaded.fiber_db.names() == ["SS", "slow", "F"]
    assert not [i for i in validation.validate_muscle_db(reloaded) if i.severity == "error"]
    saved = muscles.db.muscles[0].composition["slow"]
    assert reloaded.muscles[0].composition["slow"].fraction == saved.fraction
    win.fiber_editor.curves.runner.wait()


def _compositions(mdb):
    return [(m.name, list(m.composition)) for m in mdb.muscles]


def test_rename_and_undo_in_the_fibre_editor_restore_every_composition(qtbot, tmp_path):
    """Delete SS, rename S onto the name SS left in compositions, undo both: every muscle is as loaded,
    the muscle file is no longer unsaved, and redo gives the renamed state again."""
    from vm_studio.gui.document import FiberDocument, MuscleDocument
    from vm_studio.model import commands

    folder = copy_all(tmp_path)
    muscles = MuscleDocument.open(folder / "feline_hindlimb.yaml")
    fibres = FiberDocument(muscles.db.fiber_db, folder / "feline.yaml")
    fdb, mdb = fibres.db, muscles.db
    start = (_compositions(mdb), storage.dumps_muscle_db(mdb), storage.dumps_fiber_db(fdb))
    dirty = []
    muscles.dirty_changed.connect(dirty.append)
    assert fibres.push(commands.RemoveType(fdb, fdb.type_index("SS")))
    assert fibres.push(commands.SetTypeValue(fdb, fdb.type_index("S"), "name", "SS"))
    renamed = _compositions(mdb)
    assert all(names[0] == "SS" for _muscle, names in renamed)
    assert muscles.dirty and dirty[-1] is True
    fibres.undo_stack.undo()
    fibres.undo_stack.undo()
    assert (_compositions(mdb), storage.dumps_muscle_db(mdb), storage.dumps_fiber_db(fdb)) == start
    assert not muscles.dirty and dirty[-1] is False
    fibres.undo_stack.redo()
    fibres.undo_stack.redo()
    assert _compositions(mdb) == renamed


def test_a_refused_edit_is_not_pushed_and_changes_nothing(qtbot, tmp_path):
    from vm_studio.gui.document import FiberDocument, MuscleDocument
    from vm_studio.model import commands

    folder = copy_all(tmp_path)
    muscles = MuscleDocument.open(folder / "feline_hindlimb.yaml")
    fibres = FiberDocument(muscles.db.fiber_db, folder / "feline.yaml")
    fdb, mdb = fibres.db, muscles.db
    before = storage.dumps_muscle_db(mdb), storage.dumps_fiber_db(fdb)
    refused = []
    fibres.edit_refused.connect(refused.append)
    macro = commands.Macro(
        "Paste",
        [
            commands.SetTypeValue(fdb, 1, "name", "slow"),
            commands.SetTypeValue(fdb, 0, "omega", 2.0),
            commands.SetTypeValue(fdb, 2, "tf1_ms", -5.0),
        ],
    )
    assert not fibres.push(macro)
    assert fibres.undo_stack.count() == 0 and not fibres.dirty
    assert refused and "step 3 of 3" in refused[-1] and fibres.last_refusal == refused[-1]
    assert (storage.dumps_muscle_db(mdb), storage.dumps_fiber_db(fdb)) == before
    # a recorded macro with a refused step is rolled back as a whole
    fibres.begin_macro("Several")
    assert fibres.push(commands.SetTypeValue(fdb, 1, "name", "slow"))
    assert not fibres.push(commands.SetTypeValue(fdb, 0, "name", "F"))
    assert not fibres.push(commands.SetTypeValue(fdb, 0, "omega", 2.0))  # the macro is refused already
    assert not fibres.end_macro()
    assert fibres.undo_stack.count() == 0
    assert (storage.dumps_muscle_db(mdb), storage.dumps_fiber_db(fdb)) == before
    fibres.begin_macro("Two")
    assert fibres.push(commands.SetTypeValue(fdb, 1, "name", "slow"))
    assert fibres.push(commands.SetTypeValue(fdb, 0, "omega", 2.0))
    assert fibres.end_macro() and fibres.undo_stack.count() == 1
    fibres.undo_stack.undo()
    assert (storage.dumps_muscle_db(mdb), storage.dumps_fiber_db(fdb)) == before


def test_a_redo_refused_after_an_outside_change_is_dropped_not_raised(qtbot, tmp_path):
    from vm_studio.gui.document import FiberDocument
    from vm_studio.model import commands

    folder = copy_all(tmp_path)
    fibres = FiberDocument.open(folder / "feline.yaml")
    fdb = fibres.db
    refused = []
    fibres.edit_refused.connect(refused.append)
    assert fibres.push(commands.SetTypeValue(fdb, 1, "name", "slow"))
    fibres.undo_stack.undo()
    fdb.set_type_value(0, "name", "slow")  # outside this stack: "slow" is taken now
    fibres.undo_stack.redo()
    assert fdb.names() == ["slow", "S", "F"]
    assert fibres.undo_stack.count() == 0 and "exists already" in refused[-1]


def test_scaling_choices_outside_the_rule_domain_are_disabled_and_refused(qtbot, tmp_path):
    """Legal FL coefficients with ω·q > 1 (ρ 40, ω 7.5): the ω rescale of spec 2.1 has no real value, so
    both scaling choices are disabled with the reason, and applying one anyway changes nothing."""
    from vm_studio.gui.document import FiberDocument
    from vm_studio.gui.scaling_dialogs import ScalingDialog, sarcomere_length_request
    from vm_studio.model import commands

    folder = copy_all(tmp_path)
    fibres = FiberDocument.open(folder / "feline.yaml")
    fdb = fibres.db
    assert fibres.push(commands.SetTypeValue(fdb, 0, "rho", 40.0))
    assert fibres.push(commands.SetTypeValue(fdb, 0, "omega", 7.5))
    request = sarcomere_length_request(fdb, 2.7)
    assert [o.problem is not None for o in request.options] == [True, True, False]
    assert "1 − ω·q > 0" in request.options[0].problem and "'SS'" in request.options[0].problem
    assert request.default == 2
    dialog = ScalingDialog(request)
    qtbot.addWidget(dialog)
    assert not dialog.option_buttons[0].isEnabled() and dialog.option_buttons[2].isChecked()
    assert "ρ = 40" in dialog.option_buttons[0].toolTip() and dialog.problem_label.text()
    dialog.select(0)
    assert not dialog.apply_button.isEnabled()
    dialog.choose(0)
    assert dialog.result() != dialog.DialogCode.Accepted
    before = storage.dumps_fiber_db(fdb)
    count = fibres.undo_stack.count()
    assert not fibres.push(commands.ApplyChanges(fdb, request.options[0].changes))
    assert storage.dumps_fiber_db(fdb) == before and fibres.undo_stack.count() == count
    assert fibres.push(commands.ApplyChanges(fdb, request.options[2].changes))  # length only
    assert fdb.globals["sarcomere_length_um"] == 2.7


def test_scaling_choices_with_results_out_of_bounds_are_disabled(qtbot, tmp_path):
    """V0.5 -0.515 -> -1000 L0/s: r = 1941 takes Vmax to -7880, outside [-1000, 0) (spec 1.4 bounds)."""
    from vm_studio.gui.scaling_dialogs import v_half_request

    folder = copy_all(tmp_path)
    fdb = storage.load_fiber_db(folder / "feline.yaml")
    request = v_half_request(fdb, 0, -1000.0)
    assert [o.problem is not None for o in request.options] == [True, True, False]
    assert "Vmax of fibre type 'SS' out of bounds" in request.options[1].problem
    assert request.default == 2
    assert v_half_request(fdb, 0, -0.6).options[0].problem is None
