"""The fibre-type editor driven through its real widgets: sheets, cell edits, refusals,
undo/redo back to the file's values, columns, clipboard, import, save/reload."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from PySide6.QtCore import QItemSelectionModel, Qt
from PySide6.QtGui import QGuiApplication

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fiber_fixtures import (
    answer_dialog,
    cell_index,
    copy_db,
    edit_global,
    edit_type_value,
    make_editor,
)

from vm_studio.gui.fiber_table_models import ERROR_BRUSH, WARNING_BRUSH
from vm_studio.model import commands, storage
from vm_studio.model.fibertypes import FiberType


@pytest.fixture
def human_path(tmp_path):
    return copy_db(tmp_path, "human.yaml")


@pytest.fixture
def feline_path(tmp_path):
    return copy_db(tmp_path, "feline.yaml")


@pytest.fixture
def human(qtbot, human_path):
    return make_editor(qtbot, human_path)


@pytest.fixture
def feline(qtbot, feline_path):
    return make_editor(qtbot, feline_path)


def file_db(path):
    return storage.load_fiber_db(path)


# -- the sheets --------------------------------------------------------------------------------------
def test_first_level_sheet_is_generated_from_the_schema(human):
    model = human.first_level_model
    assert [model.headerData(c, Qt.Orientation.Horizontal) for c in range(model.columnCount())] == [
        "SS",
        "S",
        "F",
    ]
    headers = [model.headerData(r, Qt.Orientation.Vertical) for r in range(model.rowCount())]
    assert headers == [
        "Name",
        "Recruitment rank",
        "V0.5 (L0/s)",
        "f0.5 (pps)",
        "fmin (f0.5)",
        "fmax (f0.5)",
        "Comments",
    ]
    f_half = cell_index(model, "f_half_pps", 1)
    assert model.data(f_half) == "12"
    assert model.data(f_half, Qt.ItemDataRole.EditRole) == "12"
    tooltip = model.data(f_half, Qt.ItemDataRole.ToolTipRole)
    assert "half-maximal" in tooltip and "f_half_pps" in tooltip and "pps" in tooltip
    assert "spec" not in tooltip  # users do not have the specification
    assert model.data(f_half, Qt.ItemDataRole.TextAlignmentRole) & int(Qt.AlignmentFlag.AlignRight)
    globals_headers = [
        human.globals_model.headerData(r, Qt.Orientation.Vertical)
        for r in range(human.globals_model.rowCount())
    ]
    assert globals_headers[0].startswith("Optimal sarcomere length (µm)")
    assert any("N/cm²" in h for h in globals_headers) and any("η" in h for h in globals_headers)


def test_values_shown_at_human_precision_and_edited_at_full_precision(feline):
    model = feline.first_level_model
    index = cell_index(model, "v_half_l0_per_s", 0)
    full = feline.db.types[0]["v_half_l0_per_s"]
    assert model.data(index) == f"{full:.6g}"
    assert float(model.data(index, Qt.ItemDataRole.EditRole)) == full


def test_coefficient_sheet_groups_every_coefficient_by_element(human):
    from vm_studio.model import schema

    model = human.coefficient_model
    keys = [row.key for row in model.rows if row.key]
    assert keys == list(schema.COEFFICIENTS.keys)
    titles = [row.title for row in model.rows if row.is_group]
    assert titles[0].startswith("Force-length") and any("Yield" in t for t in titles)
    assert model.data(cell_index(model, "omega", 1)) == "1.12"
    assert model.headerData(model.row_of("tf1_ms"), Qt.Orientation.Vertical) == "Tf1 (ms)"
    global_keys = [row.key for row in human.coefficient_globals_model.rows if row.key]
    assert {"c1", "k1", "lr1", "c2", "k2", "lr2", "ct", "kt", "lrt"} <= set(global_keys)


# -- editing, undo -----------------------------------------------------------------------------------
def test_edit_a_cell_then_undo_redo_back_to_the_file(qtbot, human, human_path):
    edit_type_value(qtbot, human, "fmax_f05", 1, "2.5")
    assert human.db.types[1]["fmax_f05"] == 2.5
    assert human.document.dirty
    edit_type_value(qtbot, human, "omega", 2, "0.8")
    assert human.db.types[2]["omega"] == 0.8
    stack = human.document.undo_stack
    assert stack.count() == 2
    stack.undo()
    stack.undo()
    assert human.db.content_equal(file_db(human_path))
    assert not human.document.dirty
    stack.redo()
    assert human.db.types[1]["fmax_f05"] == 2.5


def test_editing_vmax_recomputes_v_half(qtbot, human):
    edit_type_value(qtbot, human, "vmax_l0_per_s", 1, "-9.85")
    assert human.db.types[1]["v_half_l0_per_s"] == pytest.approx(-9.85 / 7.88)
    human.document.undo_stack.undo()
    assert human.db.types[1]["v_half_l0_per_s"] == -1.0


@pytest.mark.parametrize(
    ("key", "column", "text", "message"),
    [
        ("f_half_pps", 1, "twelve", "must be a number"),
        ("f_half_pps", 1, "0", "must be in [0.1, 1000] pps"),
        ("f_half_pps", 1, "-3", "must be in [0.1, 1000] pps"),
        ("name", 1, "F", "unique"),
        ("name", 1, "", "name"),
        ("rank", 0, "1.5", "whole number"),
        ("omega", 0, "abc", "must be a number"),
    ],
)
def test_bad_entries_are_refused_and_the_old_value_stays(
    qtbot, human, human_path, key, column, text, message
):
    before = human.db.types[column][key]
    edit_type_value(qtbot, human, key, column, text)
    assert human.db.types[column][key] == before
    assert message in human.last_error
    assert human.document.undo_stack.count() == 0
    assert human.db.content_equal(file_db(human_path))


def test_refusal_is_shown_in_a_message_box(qtbot, human):
    from PySide6.QtWidgets import QMessageBox

    human.show_message_boxes = True
    messages = []
    human.status_message.connect(messages.append)
    edit_type_value(qtbot, human, "f_half_pps", 0, "fast")
    qtbot.waitUntil(lambda: human.message_box is not None and human.message_box.isVisible(), timeout=2000)
    assert isinstance(human.message_box, QMessageBox)
    assert "f0.5 must be a number" in human.message_box.text()
    assert any("f0.5" in m for m in messages)
    human.message_box.accept()


def test_negative_v_half_is_accepted(qtbot, human):
    human.scaling_chooser = lambda request: len(request.options) - 1  # "don't scale"
    edit_type_value(qtbot, human, "v_half_l0_per_s", 1, "-1.2")
    assert human.db.types[1]["v_half_l0_per_s"] == -1.2


def test_invalid_cells_are_coloured(human):
    human.document.push(commands.SetTypeValue(human.db, 1, "fmin_f05", 3.0))  # fmin > fmax
    issues = human.validate()
    assert issues, "validation should report fmin > fmax"
    model = human.first_level_model
    flagged = [
        (row.key, column)
        for r, row in enumerate(model.rows)
        for column in range(model.columnCount())
        if model.data(model.index(r, column), Qt.ItemDataRole.BackgroundRole) in (ERROR_BRUSH, WARNING_BRUSH)
    ]
    assert any(column == 1 for _key, column in flagged)


def test_database_comments_are_one_undoable_edit(qtbot, human):
    human.comments_edit.setPlainText("changed by a test")
    human.commit_comments()
    assert human.db.globals["comments"] == "changed by a test"
    human.document.undo_stack.undo()
    assert human.comments_edit.toPlainText() == human.db.globals["comments"] != "changed by a test"


# -- columns -----------------------------------------------------------------------------------------
def select_column(editor, column):
    editor.sheets.setCurrentIndex(0)
    view = editor.first_level_view
    view.selectionModel().clearSelection()
    view.selectColumn(column)
    assert editor.selected_type_indices() == [column]


def test_insert_delete_move_columns_with_undo(qtbot, human, human_path):
    select_column(human, 1)
    human.edit_insert()
    assert human.db.names() == ["SS", "new_type", "S", "F"]
    select_column(human, 1)
    human.edit_move(+1)
    assert human.db.names() == ["SS", "S", "new_type", "F"]
    assert human.selected_type_indices() == [2]
    human.edit_delete()
    assert human.db.names() == ["SS", "S", "F"]
    select_column(human, 0)
    human.edit_move(+1)
    assert human.db.names() == ["S", "SS", "F"]
    assert human.first_level_model.headerData(0, Qt.Orientation.Horizontal) == "S"
    stack = human.document.undo_stack
    while stack.canUndo():
        stack.undo()
    assert human.db.content_equal(file_db(human_path))


def test_cut_and_paste_moves_a_type_with_all_coefficients(qtbot, human, human_path):
    original = human.db.types[0].copy()
    select_column(human, 0)
    human.edit_cut()
    assert human.db.names() == ["S", "F"]
    human.first_level_view.selectionModel().clearSelection()
    human.first_level_view.setCurrentIndex(human.first_level_model.index(0, 1))
    human.edit_paste()
    assert human.db.names() == ["S", "SS", "F"]
    assert human.db.types[1] == original  # same sarcomere length: no rescale, every value kept
    stack = human.document.undo_stack
    stack.undo()
    stack.undo()
    assert human.db.content_equal(file_db(human_path))


def test_copy_paste_a_type_between_two_open_databases(qtbot, human, feline):
    # feline (2.4 µm) -> human (2.7 µm): the FL rescale of spec 2.1 is offered
    select_column(feline, 0)
    feline.edit_copy()
    mime = QGuiApplication.clipboard().mimeData()
    assert mime.text().count("\n") >= 5  # tab-separated text for spreadsheets as well
    human.first_level_view.selectionModel().clearSelection()
    human.first_level_view.setCurrentIndex(human.first_level_model.index(0, 3 - 1))
    human.edit_paste()
    dialog = human.scaling_dialog
    assert dialog is not None and "sarcomere" in dialog.request.question
    assert dialog.table.rowCount() == 1 and dialog.table.item(0, 0).text() == "SS_2"
    answer_dialog(qtbot, human, 0)
    assert human.db.names() == ["SS", "S", "SS_2", "F"]
    pasted = human.db.types[2]
    assert round(pasted["omega"], 6) == 1.124355
    assert pasted["tf1_ms"] == feline.db.types[0]["tf1_ms"]
    human.document.undo_stack.undo()
    assert human.db.names() == ["SS", "S", "F"]
    # declining keeps the feline omega
    human.edit_paste()
    answer_dialog(qtbot, human, 1)
    assert human.db.type_by_name("SS_2")["omega"] == 1.26


def test_paste_tab_separated_text_is_one_undo_step(qtbot, human, human_path):
    human.sheets.setCurrentIndex(0)
    model = human.first_level_model
    human.first_level_view.setCurrentIndex(cell_index(model, "fmin_f05", 0))
    QGuiApplication.clipboard().setText("0.4\t0.45\t0.55\n2.5\t2.25\t3\n")
    human.edit_paste()
    assert [ft["fmin_f05"] for ft in human.db.types] == [0.4, 0.45, 0.55]
    assert [ft["fmax_f05"] for ft in human.db.types] == [2.5, 2.25, 3.0]
    assert human.document.undo_stack.count() == 1
    human.document.undo_stack.undo()
    assert human.db.content_equal(file_db(human_path))


def test_paste_of_bad_text_changes_nothing(qtbot, human, human_path):
    human.sheets.setCurrentIndex(0)
    human.first_level_view.setCurrentIndex(cell_index(human.first_level_model, "f_half_pps", 0))
    QGuiApplication.clipboard().setText("7\tquick\t21")
    human.edit_paste()
    assert "Paste refused" in human.last_error and "must be a number" in human.last_error
    assert human.db.content_equal(file_db(human_path))


def test_copy_of_cells_gives_full_precision_text(qtbot, feline):
    feline.sheets.setCurrentIndex(0)
    view, model = feline.first_level_view, feline.first_level_model
    view.selectionModel().select(
        cell_index(model, "v_half_l0_per_s", 0), QItemSelectionModel.SelectionFlag.Select
    )
    view.selectionModel().select(
        cell_index(model, "v_half_l0_per_s", 1), QItemSelectionModel.SelectionFlag.Select
    )
    feline.edit_copy()
    text = QGuiApplication.clipboard().text()
    values = [float(v) for v in text.split("\t")]
    assert values == [feline.db.types[0]["v_half_l0_per_s"], feline.db.types[1]["v_half_l0_per_s"]]


# -- import --------------------------------------------------------------------------------------------
def test_import_from_a_file_offers_the_fl_rescale(qtbot, human, feline_path):
    human.import_from_file(feline_path, names=["F"])
    dialog = human.scaling_dialog
    assert dialog is not None
    assert dialog.option_buttons[0].text().startswith("Scale FL")
    answer_dialog(qtbot, human, 0)
    assert human.db.names() == ["SS", "S", "F", "F_2"]
    assert round(human.db.types[3]["omega"], 6) == 0.746328
    assert human.db.types[3]["vmax_l0_per_s"] == -14.0
    human.document.undo_stack.undo()
    assert human.db.names() == ["SS", "S", "F"]


def test_import_dialog_lists_the_types_of_the_file(qtbot, human, feline_path):
    human.import_from_file(feline_path)
    dialog = human.import_dialog
    qtbot.waitUntil(lambda: dialog.isVisible(), timeout=2000)
    assert [dialog.list.item(i).text() for i in range(dialog.list.count())] == ["SS", "S", "F"]
    dialog.list.item(0).setCheckState(Qt.CheckState.Unchecked)
    dialog.list.item(2).setCheckState(Qt.CheckState.Unchecked)
    dialog.accept()
    answer_dialog(qtbot, human, 1)  # import unchanged
    assert human.db.names() == ["SS", "S", "F", "S_2"]
    assert human.db.types[3] == FiberType(
        {**storage.load_fiber_db(feline_path).types[1].values, "name": "S_2"}
    )


def test_import_of_a_broken_file_is_refused(qtbot, human, tmp_path, human_path):
    bad = tmp_path / "broken.yaml"
    bad.write_text("format: vm-studio-fiber-types\nversion: 1\nglobals: [1, 2\n")
    human.import_from_file(bad, names=["S"])
    assert "broken.yaml" in human.last_error
    assert human.db.content_equal(file_db(human_path))


# -- save ----------------------------------------------------------------------------------------------
def test_save_and_reload_equal(qtbot, human, tmp_path):
    edit_type_value(qtbot, human, "comments", 0, "edited in a test")
    edit_type_value(qtbot, human, "tl_ms", 2, "0.09")
    edit_global(qtbot, human, "c1", "22.5")
    target = tmp_path / "saved.yaml"
    human.document.save(target)
    assert not human.document.dirty
    again = storage.load_fiber_db(target)
    assert again.content_equal(human.db)
    assert again.types[2]["tl_ms"] == 0.09 and again.globals["c1"] == 22.5


# ------------------------------------------------------------------ issue list
def test_issue_list_shows_physiological_warnings_and_goes_to_the_cell(qtbot, human):
    from vm_studio.gui.fiber_editor import ISSUES_TAB

    assert human.sheets.tabText(ISSUES_TAB) == "Issues"
    edit_type_value(qtbot, human, "tf1_ms", 1, "700")  # legal, outside the 1-500 ms range
    qtbot.waitUntil(lambda: human.sheets.tabText(ISSUES_TAB) == "Issues (1)", timeout=3000)
    panel = human.validation_panel
    (issue,) = panel.issues
    assert issue.severity == "warning" and "Tf1 = 700 ms is outside the physiological range 1 to 500 ms" in (
        issue.message
    )
    assert panel.tree.topLevelItem(0).text(2) == issue.message
    human.go_to_issue(issue)
    assert human.sheets.currentIndex() == 1  # the coefficient sheet
    current = human.coefficient_view.currentIndex()
    assert current.column() == 1 and human.coefficient_model.key_at(current.row()) == "tf1_ms"
    human.document.undo_stack.undo()
    qtbot.waitUntil(lambda: human.sheets.tabText(ISSUES_TAB) == "Issues", timeout=3000)
    assert panel.summary.text().startswith("No issues")


def test_issue_fix_from_the_list_is_one_undo_step(qtbot, human):
    human.db.types[1].values["v_half_l0_per_s"] = -0.9  # differs from Vmax/(cV0+cV1+2) = -1.0
    human.validate()
    index = next(i for i, issue in enumerate(human.validation_panel.issues) if "V0.5" in issue.message)
    (button,) = human.validation_panel.buttons(index)
    button.click()
    assert human.db.types[1]["v_half_l0_per_s"] == pytest.approx(-1.0)
    assert human.document.undo_stack.count() == 1
    qtbot.waitUntil(lambda: not human.validation_panel.issues, timeout=3000)
