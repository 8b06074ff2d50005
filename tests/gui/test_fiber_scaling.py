"""The auto-scaling dialogs of the fibre-type editor (spec 2.1-2.3), accepted and declined through the real
dialog buttons, checked against the worked numbers of spec 8.5; each applied choice is one undo step."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from PySide6.QtCore import Qt

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fiber_fixtures import answer_dialog, copy_db, edit_global, edit_type_value, make_editor

from vm_studio.model import commands, storage
from vm_studio.model.fibertypes import FiberType

TIME_CONSTANTS = ("tf1_ms", "tf2_ms", "tf3_ms", "tf4_ms")
SS, S, F = 0, 1, 2


@pytest.fixture
def feline_path(tmp_path):
    return copy_db(tmp_path, "feline.yaml")


@pytest.fixture
def feline(qtbot, feline_path):
    return make_editor(qtbot, feline_path)


def differences(db, reference):
    """(type index or None, key) of every value that differs between two databases."""
    found = {(None, k) for k in reference.globals if db.globals[k] != reference.globals[k]}
    for i, (a, b) in enumerate(zip(db.types, reference.types, strict=True)):
        found |= {(i, k) for k in b.values if a[k] != b[k]}
    return found


def undo_all_equals_file(editor, path):
    stack = editor.document.undo_stack
    while stack.canUndo():
        stack.undo()
    return editor.db.content_equal(storage.load_fiber_db(path)) and not editor.document.dirty


# -- sarcomere length (spec 2.1) ----------------------------------------------------------------------
def test_sarcomere_length_accept_scales_fl_and_pe2(qtbot, feline, feline_path):
    edit_global(qtbot, feline, "sarcomere_length_um", "2.7")
    dialog = feline.scaling_dialog
    assert dialog is not None and feline.db.globals["sarcomere_length_um"] == 2.4  # nothing until answered
    assert dialog.option_buttons[0].text().startswith("Scale FL and PE2 for all fibres")
    rows = {
        (dialog.table.item(r, 0).text(), dialog.table.item(r, 1).text()): (
            dialog.table.item(r, 2).text(),
            dialog.table.item(r, 3).text(),
        )
        for r in range(dialog.table.rowCount())
    }
    assert rows[("SS", "ω")][0] == "1.26" and rows[("SS", "ω")][1].startswith("1.12435")
    assert rows[("all (global)", "Lr2 (L0)")][0] == "0.79"
    answer_dialog(qtbot, feline, 0)
    db = feline.db
    assert db.globals["sarcomere_length_um"] == 2.7
    assert round(db.types[SS]["omega"], 6) == 1.124355
    assert round(db.types[F]["omega"], 6) == 0.746328
    assert round(db.globals["lr2"], 6) == 0.702222
    assert round(db.globals["k2"], 4) == -21.0375
    assert db.globals["c2"] == -0.02 and db.types[SS]["beta"] == 2.3  # not scaled
    assert feline.document.undo_stack.count() == 1
    assert undo_all_equals_file(feline, feline_path)


def test_sarcomere_length_decline_changes_only_the_cell(qtbot, feline, feline_path):
    edit_global(qtbot, feline, "sarcomere_length_um", "2.7")
    answer_dialog(qtbot, feline, 2)  # "don't scale"
    assert feline.db.types[SS]["omega"] == 1.26
    assert differences(feline.db, storage.load_fiber_db(feline_path)) == {(None, "sarcomere_length_um")}
    assert feline.document.undo_stack.count() == 1
    assert undo_all_equals_file(feline, feline_path)


def test_sarcomere_length_cancel_changes_nothing(qtbot, feline, feline_path):
    edit_global(qtbot, feline, "sarcomere_length_um", "2.7")
    answer_dialog(qtbot, feline, None)
    assert feline.db.content_equal(storage.load_fiber_db(feline_path))
    assert feline.document.undo_stack.count() == 0


def test_sarcomere_length_corrected_derivative_option(qtbot, feline):
    edit_global(qtbot, feline, "sarcomere_length_um", "2.7")
    answer_dialog(qtbot, feline, 1)
    omega = feline.db.types[SS]["omega"]
    assert omega != 1.26 and round(omega, 6) != 1.124355


# -- V0.5 (spec 2.2) ----------------------------------------------------------------------------------
def test_v_half_fv_only(qtbot, feline, feline_path):
    file = storage.load_fiber_db(feline_path)
    edit_type_value(qtbot, feline, "v_half_l0_per_s", SS, "-1")
    assert [b.text() for b in feline.scaling_dialog.option_buttons][:2] == [
        "Scale f0.5 and time constants as well",
        "FV and energy rates only",
    ]
    answer_dialog(qtbot, feline, 1)
    ss = feline.db.types[SS]
    assert ss["v_half_l0_per_s"] == -1.0
    assert ss["vmax_l0_per_s"] == pytest.approx(-7.879976, abs=5e-5)  # spec 8.5 (stored V0.5 -0.515228)
    assert ss["bv_l0_per_s"] == pytest.approx(0.349359, abs=5e-6)
    assert ss["f_half_pps"] == file.types[SS]["f_half_pps"]
    assert [ss[k] for k in TIME_CONSTANTS] == [file.types[SS][k] for k in TIME_CONSTANTS]
    energy = {k for k in ("ch0", "ch3") if file.types[SS][k] != 0}  # scaled with V0.5 (spec 2.2, 2.5)
    expected = {"v_half_l0_per_s", "vmax_l0_per_s", "bv_l0_per_s", *energy}
    assert {k for _i, k in differences(feline.db, file)} == expected
    assert undo_all_equals_file(feline, feline_path)


def test_v_half_with_f_half_and_time_constants(qtbot, feline, feline_path):
    file = storage.load_fiber_db(feline_path).types[F]
    edit_type_value(qtbot, feline, "v_half_l0_per_s", F, "-1.67")
    answer_dialog(qtbot, feline, 0)
    ft = feline.db.types[F]
    r = 1.67 / -file["v_half_l0_per_s"]
    assert ft["vmax_l0_per_s"] == pytest.approx(-9.15176, abs=2e-4)  # spec 8.5
    assert ft["bv_l0_per_s"] == pytest.approx(0.686382, abs=2e-5)
    assert ft["f_half_pps"] == pytest.approx(file["f_half_pps"] * r, rel=1e-12)
    for key in TIME_CONSTANTS:
        assert ft[key] == pytest.approx(file[key] / r, rel=1e-12)
    assert feline.document.undo_stack.count() == 1
    assert undo_all_equals_file(feline, feline_path)


def test_v_half_decline(qtbot, feline, feline_path):
    edit_type_value(qtbot, feline, "v_half_l0_per_s", F, "-1.67")
    answer_dialog(qtbot, feline, 2)
    assert differences(feline.db, storage.load_fiber_db(feline_path)) == {(F, "v_half_l0_per_s")}


# -- f0.5 (spec 2.3) ----------------------------------------------------------------------------------
def test_f_half_time_constants_only(qtbot, feline, feline_path):
    edit_type_value(qtbot, feline, "f_half_pps", F, "20")
    answer_dialog(qtbot, feline, 1)
    ft = feline.db.types[F]
    assert [round(ft[k], 9) for k in TIME_CONSTANTS] == [20.57, 13.6, 28.22, 15.13]  # spec 8.5
    file = storage.load_fiber_db(feline_path)
    assert {k for _i, k in differences(feline.db, file)} == {"f_half_pps", *TIME_CONSTANTS}
    assert undo_all_equals_file(feline, feline_path)


def test_f_half_reproduces_the_erratum_time_constants(qtbot, feline):
    assert feline.db.types[SS]["f_half_pps"] == 8.5
    edit_type_value(qtbot, feline, "f_half_pps", SS, "12")
    answer_dialog(qtbot, feline, 1)
    ss = feline.db.types[SS]
    assert [round(ss[k], 4) for k in TIME_CONSTANTS] == [34.2833, 22.6667, 47.0333, 25.2167]


def test_f_half_with_v_half(qtbot, feline, feline_path):
    file = storage.load_fiber_db(feline_path).types[F]
    edit_type_value(qtbot, feline, "f_half_pps", F, "20")
    answer_dialog(qtbot, feline, 0)
    ft = feline.db.types[F]
    r = 20 / 34
    assert ft["v_half_l0_per_s"] == pytest.approx(file["v_half_l0_per_s"] * r, rel=1e-12)
    assert ft["vmax_l0_per_s"] == pytest.approx(file["vmax_l0_per_s"] * r, rel=1e-12)
    assert ft["tf1_ms"] == pytest.approx(20.57, rel=1e-12)


def test_f_half_decline(qtbot, feline, feline_path):
    edit_type_value(qtbot, feline, "f_half_pps", F, "20")
    answer_dialog(qtbot, feline, 2)
    assert differences(feline.db, storage.load_fiber_db(feline_path)) == {(F, "f_half_pps")}
    assert feline.document.undo_stack.count() == 1


def test_no_dialog_when_the_old_value_is_zero(qtbot, feline):
    feline.document.push(commands.InsertType(feline.db, 3, FiberType.blank()))
    edit_type_value(qtbot, feline, "name", 3, "new")
    edit_type_value(qtbot, feline, "f_half_pps", 3, "10")
    assert feline.scaling_dialog is None
    assert feline.db.types[3]["f_half_pps"] == 10.0
    assert feline.db.types[3]["tf1_ms"] == 0.0


def test_help_button_opens_the_scaling_page(qtbot, feline):
    from vm_studio.gui import help_viewer

    edit_type_value(qtbot, feline, "f_half_pps", F, "20")
    qtbot.waitUntil(
        lambda: feline.scaling_dialog is not None and feline.scaling_dialog.isVisible(), timeout=2000
    )
    qtbot.mouseClick(feline.scaling_dialog.help_button, Qt.MouseButton.LeftButton)
    viewer = help_viewer._viewer
    assert viewer is not None and viewer.current_page == "scaling.md"
    assert "scal" in viewer.browser.toPlainText().lower()
    # at the f0.5 section, not the top of the page
    assert viewer.current_anchor == "f05-one-fibre-type"
    assert viewer.browser.textCursor().block().text() == "f0.5 (one fibre type)"
    assert feline.scaling_dialog is not None  # help does not close the question
    answer_dialog(qtbot, feline, None)
    viewer.close()
