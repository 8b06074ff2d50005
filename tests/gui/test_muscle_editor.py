"""pytest-qt tests of the muscle editor on real widgets (spec 3.1-3.5, 4.1-4.4, 8.1, 8.2)."""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import QModelIndex, Qt
from PySide6.QtGui import QGuiApplication

from vm_studio.gui import muscle_questions as questions_mod
from vm_studio.gui import pcsa_editor as pcsa_mod
from vm_studio.gui.document import MuscleDocument
from vm_studio.gui.muscle_editor import MUSCLE_MIME, MuscleEditor
from vm_studio.gui.muscle_table_model import DERIVED_BRUSH, DERIVED_KEYS
from vm_studio.gui.pcsa_editor import HEADER_ROWS
from vm_studio.model import commands, storage
from vm_studio.model.muscles import MuscleDatabase

REPO = Path(__file__).resolve().parents[2]
DATABASES = REPO / "databases"

MORPHOMETRY_8_1 = [
    # mass g, L0 cm, L0T cm, Lpath cm, PCSA cm2, F0 N, fascicle Lmax L0
    (100.0, 10.0, 20.0, 32.0, 9.43396, 300.0, 1.286245),
    (250.0, 12.0, 25.0, 40.0, 19.65409, 625.0, 1.339839),
    (150.0, 6.8, 24.1, 31.8, 20.81021, 661.7647, 1.285185),
]


@pytest.fixture
def dbdir(tmp_path: Path) -> Path:
    for name in ("human.yaml", "human_arm.yaml", "feline.yaml", "feline_hindlimb.yaml"):
        if (DATABASES / name).exists():
            shutil.copy(DATABASES / name, tmp_path / name)
    return tmp_path


def new_document(dbdir: Path, name: str = "new_muscles.yaml") -> MuscleDocument:
    """An empty muscle database linked to (a copy of) the shipped human fibre-type database."""
    fiber_db = storage.load_fiber_db(dbdir / "human.yaml")
    db = MuscleDatabase(fiber_db, "human.yaml", [])
    return MuscleDocument(db, dbdir / name)


@pytest.fixture
def editor(qtbot, dbdir: Path) -> MuscleEditor:
    widget = MuscleEditor(new_document(dbdir))
    qtbot.addWidget(widget)
    widget.resize(1200, 800)
    return widget


def enter_muscle(ed: MuscleEditor, row: int, name: str, mass, l0, l0t, lpath, ur="0.8") -> None:
    for key, text in (
        ("name", name),
        ("mass_g", mass),
        ("l0_cm", l0),
        ("l0t_cm", l0t),
        ("path_lmax_cm", lpath),
        ("ur", ur),
    ):
        ed.set_cell(row, key, str(text))


def add_8_2_muscle(ed: MuscleEditor) -> int:
    """Row 0: 100 g / 10 / 20 / 32 cm, 60 % S in 5 units + 40 % F in 2 units, Ur 0.8 (spec 8.2)."""
    ed.edit_insert()
    enter_muscle(ed, 0, "m82", 100, 10, 20, 32)
    assert ed.set_cell(0, "composition:S", "0.6/5")
    assert ed.set_cell(0, "composition:F", "0.4/2")
    ed.select_muscle(0)
    return 0


def pcsa_column(ed: MuscleEditor, type_name: str) -> int:
    return 2 * ed.pcsa_editor.model.type_names.index(type_name)


def unit_values(ed: MuscleEditor, type_name: str, threshold: bool = False) -> list[float]:
    model = ed.pcsa_editor.model
    col = pcsa_column(ed, type_name) + (1 if threshold else 0)
    out = []
    for r in range(HEADER_ROWS, model.rowCount()):
        text = model.data(model.index(r, col), Qt.ItemDataRole.EditRole)
        if text:
            out.append(float(text))
    return out


# ------------------------------------------------------------------------------------------ sheet
def test_headers_name_their_units(editor: MuscleEditor) -> None:
    model = editor.table_model
    headers = [
        model.headerData(c, Qt.Orientation.Horizontal).replace("\n", " ") for c in range(model.columnCount())
    ]
    assert headers[:9] == [
        "Muscle name",
        "Muscle mass (g)",
        "Fascicle L0 (cm)",
        "Muscle PCSA (cm²)",
        "Muscle F0 (N)",
        "Tendon L0T (cm)",
        "Whole muscle Lmax (cm)",
        "Fascicle Lmax (L0)",
        "Ur (activation)",
    ]
    # one "x/n" column per fibre type of the linked database, in rank order (SS, S, F for human)
    assert headers[9:] == ["SS: fraction/units", "S: fraction/units", "F: fraction/units"]
    assert (
        "Fibre-type database" in editor.fiber_label.full_text()
        and "human.yaml" in editor.fiber_label.full_text()
    )


def append_row(ed: MuscleEditor) -> int:
    """Insert a blank muscle at the end (no current row) and return its row."""
    ed.table.setCurrentIndex(QModelIndex())
    assert ed.edit_insert()
    return len(ed.document.db.muscles) - 1


def test_morphometry_8_1_derived_columns(editor: MuscleEditor) -> None:
    for n, (mass, l0, l0t, lpath, *_ignored) in enumerate(MORPHOMETRY_8_1):
        row = append_row(editor)
        assert row == n
        enter_muscle(editor, row, f"muscle{row}", mass, l0, l0t, lpath)
    model = editor.table_model
    assert [m.name for m in editor.document.db.muscles] == ["muscle0", "muscle1", "muscle2"]
    for r, (mass, l0, _l0t, lpath, pcsa, f0, lmax) in enumerate(MORPHOMETRY_8_1):
        assert float(model.edit_text(r, "pcsa_cm2")) == pytest.approx(pcsa, rel=1e-6)
        assert float(model.edit_text(r, "f0_n")) == pytest.approx(f0, rel=1e-6)
        assert float(model.edit_text(r, "fascicle_lmax_l0")) == pytest.approx(lmax, rel=1e-6)
        for key in DERIVED_KEYS:
            index = editor.index_of(r, key)
            assert not model.flags(index) & Qt.ItemFlag.ItemIsEditable
            assert model.data(index, Qt.ItemDataRole.BackgroundRole) is DERIVED_BRUSH
        tip = model.data(editor.index_of(r, "pcsa_cm2"), Qt.ItemDataRole.ToolTipRole)
        assert "PCSA = mass / (density · L0)" in tip and f"{mass:g} g" in tip and f"{l0:g} cm" in tip
        tip = model.data(editor.index_of(r, "f0_n"), Qt.ItemDataRole.ToolTipRole)
        assert "31.8 N/cm²" in tip
        tip = model.data(editor.index_of(r, "fascicle_lmax_l0"), Qt.ItemDataRole.ToolTipRole)
        assert "0.956877" in tip and f"{lpath:g} cm" in tip
    r0 = 0
    # the first row is displayed at human precision
    r0 = [m.mass_g for m in editor.document.db.muscles].index(100.0)
    assert editor.cell_text(r0, "pcsa_cm2") == "9.43396"
    assert editor.cell_text(r0, "f0_n") == "300"
    # derived cells refuse edits
    assert not model.setData(editor.index_of(r0, "f0_n"), "123", Qt.ItemDataRole.EditRole)


def test_derived_columns_follow_every_edit_and_fiber_db(editor: MuscleEditor, qtbot) -> None:
    editor.edit_insert()
    enter_muscle(editor, 0, "a", 100, 10, 20, 32)
    model = editor.table_model
    with qtbot.waitSignal(model.dataChanged, timeout=1000):
        editor.set_cell(0, "mass_g", "200")
    assert float(model.edit_text(0, "pcsa_cm2")) == pytest.approx(2 * 9.43396, rel=1e-6)
    # a specific-tension edit in the fibre-type database (as the fibre editor does) changes F0
    fdb = editor.document.db.fiber_db
    with qtbot.waitSignal(model.dataChanged, timeout=1000):
        commands.SetGlobal(fdb, "specific_tension_n_per_cm2", 25.0).apply()
    assert float(model.edit_text(0, "f0_n")) == pytest.approx(2 * 9.43396 * 25.0, rel=1e-6)
    # an FPE1 coefficient edit changes fascicle Lmax
    before = float(model.edit_text(0, "fascicle_lmax_l0"))
    commands.SetGlobal(fdb, "c1", 30.0).apply()
    assert float(model.edit_text(0, "fascicle_lmax_l0")) != pytest.approx(before, rel=1e-9)


@pytest.mark.parametrize(
    ("key", "text"),
    [
        ("composition:S", "0.6"),  # not x/n
        ("composition:S", "0.5/0"),  # n = 0 with x != 0
        ("composition:S", "0.5/-1"),  # n negative
        ("composition:S", "0.5/2.5"),  # n not an integer
        ("composition:S", "abc/3"),
        ("mass_g", "heavy"),
        ("mass_g", "-5"),
        ("ur", "1"),  # 0 < Ur < 1 (spec 3.4.6, 7.14)
    ],
)
def test_bad_entries_are_refused_and_nothing_is_lost(
    editor: MuscleEditor, qtbot, key: str, text: str
) -> None:
    add_8_2_muscle(editor)
    stack = editor.document.undo_stack
    before_count = stack.count()
    before = editor.document.db.muscles[0].copy()
    with qtbot.waitSignal(editor.status_message, timeout=1000) as blocker:
        assert not editor.set_cell(0, key, text)
    assert blocker.args[0].startswith("Refused")
    assert "Refused" in editor.message_label.text()
    assert stack.count() == before_count
    assert editor.document.db.muscles[0] == before


def test_duplicate_name_refused(editor: MuscleEditor) -> None:
    editor.edit_insert()
    editor.edit_insert()
    editor.set_cell(0, "name", "biceps")
    assert not editor.set_cell(1, "name", "biceps")
    assert "unique" in editor.message_label.text()


# ------------------------------------------------------------------------------------ PCSA editor
def test_units_and_thresholds_of_spec_8_2(editor: MuscleEditor, qtbot) -> None:
    add_8_2_muscle(editor)
    assert editor.pcsa_editor.muscle_row == 0
    assert unit_values(editor, "S") == pytest.approx([0.072, 0.096, 0.120, 0.144, 0.168], abs=1e-12)
    assert unit_values(editor, "F") == pytest.approx([0.177778, 0.222222], abs=1e-6)
    assert unit_values(editor, "S", threshold=True) == pytest.approx(
        [0.0576, 0.1344, 0.2304, 0.3456, 0.48], abs=1e-9
    )
    assert unit_values(editor, "F", threshold=True) == pytest.approx([0.622222, 0.8], abs=1e-6)
    model = editor.pcsa_editor.model
    s = pcsa_column(editor, "S")
    assert model.data(model.index(0, s)) == "0.6/5"
    assert model.data(model.index(1, s)) == "default"
    assert model.headerData(2, Qt.Orientation.Vertical) == "Unit #1"
    # the Fig. 2 envelope data reproduce the f_env table of spec 8.2 (S1..S5, F1, F2)
    data = editor.pcsa_editor.plot_data()
    expected = {
        0.10: [0.5675, 0, 0, 0, 0, 0, 0],
        0.30: [0.8858, 0.7870, 0.6357, 0, 0, 0, 0],
        0.50: [1.2042, 1.1335, 1.0255, 0.8539, 0.5577, 0, 0],
        0.80: [1.6817, 1.6534, 1.6102, 1.5416, 1.4231, 1.2059, 0.5000],
        1.00: [2, 2, 2, 2, 2, 2, 2],
    }
    assert [name for name, _ in data["curves"]] == ["S1", "S2", "S3", "S4", "S5", "F1", "F2"]
    for u, row in expected.items():
        i = int(np.argmin(abs(data["u"] - u)))
        assert data["u"][i] == pytest.approx(u)
        got = [float(curve[i]) for _, curve in data["curves"]]
        assert got == pytest.approx(row, abs=6e-5)
    assert data["effective"][-1] == pytest.approx(1.0)
    # the plots hold one curve per unit (redrawn shortly after each change)
    qtbot.waitUntil(
        lambda: len(editor.pcsa_editor.envelope_plot.plot_item.listDataItems()) == 7, timeout=2000
    )
    assert len(editor.pcsa_editor.envelope_plot.plot_item.listDataItems()) == 7


def test_edit_unit_marks_muscle_manual_and_undo(editor: MuscleEditor) -> None:
    add_8_2_muscle(editor)
    model = editor.pcsa_editor.model
    s, f = pcsa_column(editor, "S"), pcsa_column(editor, "F")
    assert model.setData(model.index(HEADER_ROWS + 0, s), "0.1", Qt.ItemDataRole.EditRole)
    comp = editor.document.db.muscles[0].composition
    assert comp["S"].unit_pcsa[0] == 0.1
    assert comp["S"].fraction == pytest.approx(0.1 + 0.096 + 0.12 + 0.144 + 0.168)
    assert comp["S"].method == "manual" and comp["F"].method == "manual"
    assert model.data(model.index(1, s)) == "manual" and model.data(model.index(1, f)) == "manual"
    assert editor.cell_text(0, "composition:S").startswith("0.628/5")
    # thresholds follow the new sizes (inclusive cumulative x Ur)
    assert unit_values(editor, "S", threshold=True)[0] == pytest.approx(0.08)
    # refused entries
    assert not model.setData(model.index(HEADER_ROWS + 0, s), "-0.1", Qt.ItemDataRole.EditRole)
    assert not model.setData(model.index(HEADER_ROWS + 0, s), "big", Qt.ItemDataRole.EditRole)
    # units past n are not editable
    assert not model.flags(model.index(HEADER_ROWS + 3, f)) & Qt.ItemFlag.ItemIsEditable
    editor.document.undo_stack.undo()
    comp = editor.document.db.muscles[0].composition
    assert comp["S"].method == "default" and comp["S"].unit_pcsa[0] == pytest.approx(0.072)
    assert unit_values(editor, "S")[0] == pytest.approx(0.072)


def test_composition_edit_in_pcsa_editor(editor: MuscleEditor) -> None:
    add_8_2_muscle(editor)
    model = editor.pcsa_editor.model
    f = pcsa_column(editor, "F")
    assert model.setData(model.index(0, f), "0.4/3", Qt.ItemDataRole.EditRole)
    assert len(unit_values(editor, "F")) == 3
    assert editor.cell_text(0, "composition:F") == "0.4/3"
    assert not model.setData(model.index(0, f), "0.4/0", Qt.ItemDataRole.EditRole)


def test_automatic_distribution_default_geometric_equal(editor: MuscleEditor, monkeypatch) -> None:
    add_8_2_muscle(editor)
    pe = editor.pcsa_editor
    s = pcsa_column(editor, "S")
    pe.table.selectionModel().select(pe.model.index(0, s), pe.table.selectionModel().SelectionFlag.Select)
    asked = []
    monkeypatch.setattr(pcsa_mod, "ask_geometric_g", lambda parent, initial=0.5: asked.append(1) or 0.5)
    pe.geometric_button.click()
    assert asked == [1]
    assert unit_values(editor, "S") == pytest.approx(
        [0.045498, 0.068246, 0.102370, 0.153555, 0.230332], abs=1e-6
    )
    assert unit_values(editor, "F") == pytest.approx([0.177778, 0.222222], abs=1e-6)  # F not selected
    assert pe.model.data(pe.model.index(1, s)) == "0.5-geometric"
    pe.equal_button.click()
    assert unit_values(editor, "S") == pytest.approx([0.12] * 5)
    pe.table.selectionModel().clearSelection()
    pe.equal_button.click()  # no selection: every type
    assert unit_values(editor, "F") == pytest.approx([0.2, 0.2])
    pe.default_button.click()
    assert unit_values(editor, "S") == pytest.approx([0.072, 0.096, 0.120, 0.144, 0.168])
    # cancelled question: nothing happens
    monkeypatch.setattr(pcsa_mod, "ask_geometric_g", lambda parent, initial=0.5: None)
    count = editor.document.undo_stack.count()
    pe.geometric_button.click()
    assert editor.document.undo_stack.count() == count
    # every distribution is one undo step
    editor.document.undo_stack.undo()  # default
    editor.document.undo_stack.undo()  # equal (all)
    assert unit_values(editor, "F") == pytest.approx([0.177778, 0.222222], abs=1e-6)
    assert unit_values(editor, "S") == pytest.approx([0.12] * 5)


def test_model_menu_distributes_selected_muscles(editor: MuscleEditor, monkeypatch) -> None:
    add_8_2_muscle(editor)
    editor.edit_insert()  # a second muscle above (row 0); the 8.2 muscle is now row 1
    editor.set_cell(0, "name", "other")
    editor.set_cell(0, "composition:S", "1/4")
    db = editor.document.db
    editor.select_rows([1])
    editor.distribute_actions["equal"].trigger()
    assert db.muscles[1].composition["S"].unit_pcsa == pytest.approx([0.12] * 5)
    assert db.muscles[0].composition["S"].method == "default"
    assert db.default_apportion == "default"  # not all muscles were selected
    monkeypatch.setattr(questions_mod, "ask_geometric", lambda parent: 0.5)
    editor.select_rows([0, 1])
    editor.distribute_actions["geometric"].trigger()
    assert db.muscles[1].composition["S"].unit_pcsa == pytest.approx(
        [0.045498, 0.068246, 0.102370, 0.153555, 0.230332], abs=1e-6
    )
    assert db.default_apportion == "geometric" and db.default_geometric_g == 0.5  # all selected
    editor.document.undo_stack.undo()
    assert db.default_apportion == "default"
    assert db.muscles[1].composition["S"].unit_pcsa == pytest.approx([0.12] * 5)


def test_model_menu_contents(editor: MuscleEditor) -> None:
    menus = editor.extra_menus()
    assert [m.title().replace("&", "") for m in menus] == ["Model"]
    texts = [a.text() for a in menus[0].actions()]
    for text in ("Run validation", "Export blocks…", "Rebuild existing export…", "Export FMUs…"):
        assert text in texts
        assert next(a for a in menus[0].actions() if a.text() == text).isEnabled()


# ------------------------------------------------------------------------------- recruitment mode
def test_recruitment_mode_selector(editor: MuscleEditor) -> None:
    add_8_2_muscle(editor)
    db = editor.document.db
    assert editor.mode_combo.currentData() == "natural"
    editor.mode_combo.setCurrentIndex(editor.mode_combo.findData("fes"))
    assert db.recruitment_mode == "fes"
    # FES thresholds (spec 4.5): S1 0.072, F1 0.24978, S2 0.34578, S3 0.46578, F2 0.688, S4 0.832, S5 1.0
    assert unit_values(editor, "S", threshold=True) == pytest.approx(
        [0.072, 0.34578, 0.46578, 0.832, 1.0], abs=1e-5
    )
    assert unit_values(editor, "F", threshold=True) == pytest.approx([0.24978, 0.688], abs=1e-5)
    action = next(a for a in editor.mode_actions.actions() if a.data() == "natural_no_leff")
    action.trigger()
    assert db.recruitment_mode == "natural_no_leff"
    assert editor.mode_combo.currentData() == "natural_no_leff"
    editor.document.undo_stack.undo()
    assert db.recruitment_mode == "fes" and editor.mode_combo.currentData() == "fes"
    assert next(a for a in editor.mode_actions.actions() if a.isChecked()).data() == "fes"
    editor.document.undo_stack.undo()
    assert db.recruitment_mode == "natural" and editor.mode_combo.currentData() == "natural"


# ------------------------------------------------------------------------------------------ editing
def test_insert_delete_move_cut_paste_and_undo(editor: MuscleEditor) -> None:
    db = editor.document.db
    for name in ("c", "b", "a"):  # each insert goes above the current row
        editor.edit_insert()
        assert editor.current_row() == 0
        editor.set_cell(0, "name", name)
    assert [m.name for m in db.muscles] == ["a", "b", "c"]
    editor.select_rows([0])
    assert editor.edit_move(+1)
    assert [m.name for m in db.muscles] == ["b", "a", "c"]
    assert editor.selected_rows() == [1]
    assert not editor.edit_move(+5)
    editor.select_rows([2])
    assert editor.edit_cut()
    assert [m.name for m in db.muscles] == ["b", "a"]
    editor.select_rows([0])
    assert editor.edit_paste()  # whole muscle, above the current row
    assert [m.name for m in db.muscles] == ["c", "b", "a"]
    assert editor.edit_paste()  # again: the name is made unique
    assert [m.name for m in db.muscles] == ["c_2", "c", "b", "a"]
    editor.select_rows([1, 2])
    assert editor.edit_delete()
    assert [m.name for m in db.muscles] == ["c_2", "a"]
    editor.document.undo_stack.undo()  # delete of two rows is one step
    assert [m.name for m in db.muscles] == ["c_2", "c", "b", "a"]
    assert editor.table_model.rowCount() == 4
    for _ in range(3):
        editor.document.undo_stack.undo()
    assert [m.name for m in db.muscles] == ["a", "b", "c"] or [m.name for m in db.muscles] == ["b", "a", "c"]


def test_paste_rows_from_a_spreadsheet(editor: MuscleEditor) -> None:
    db = editor.document.db
    text = (
        "Muscle name\tMuscle mass (g)\tFascicle L0 (cm)\tMuscle PCSA (cm²)\tMuscle F0 (N)\tTendon L0T (cm)\t"
        "Whole muscle Lmax (cm)\tFascicle Lmax (L0)\tUr\t"
        "SS: fraction/units\tS: fraction/units\tF: fraction/units\r\n"
        "m1\t100\t10\t\t\t20\t32\t\t0.8\t0/0\t0.6/5\t0.4/2\r\n"
        "m2\t250\t12\t999\t999\t25\t40\t9\t0.7\t\t1/3\t\r\n"
    )
    QGuiApplication.clipboard().setText(text)
    assert editor.edit_paste()
    assert [m.name for m in db.muscles] == ["m1", "m2"]
    assert float(editor.table_model.edit_text(0, "f0_n")) == pytest.approx(300.0)
    assert float(editor.table_model.edit_text(1, "fascicle_lmax_l0")) == pytest.approx(1.339839, rel=1e-6)
    assert db.muscles[0].composition["S"].unit_pcsa == pytest.approx([0.072, 0.096, 0.120, 0.144, 0.168])
    assert db.muscles[1].ur == 0.7 and db.muscles[1].composition["S"].n_units == 3
    assert editor.document.undo_stack.count() == 1  # one macro
    # a block pasted onto existing cells: overwrite mass and L0 of both rows
    editor.table.setCurrentIndex(editor.index_of(0, "mass_g"))
    QGuiApplication.clipboard().setText("200\t20\n300\t30\n")
    assert editor.edit_paste()
    assert (db.muscles[0].mass_g, db.muscles[0].l0_cm, db.muscles[1].mass_g, db.muscles[1].l0_cm) == (
        200.0,
        20.0,
        300.0,
        30.0,
    )
    # one bad cell refuses the whole paste
    QGuiApplication.clipboard().setText("1\t2\n3\tx\n")
    count = editor.document.undo_stack.count()
    assert not editor.edit_paste()
    assert "nothing changed" in editor.message_label.text()
    assert db.muscles[0].mass_g == 200.0 and editor.document.undo_stack.count() == count
    editor.document.undo_stack.undo()
    assert db.muscles[0].mass_g == 100.0
    editor.document.undo_stack.undo()
    assert db.muscles == []


def test_copy_a_muscle_between_two_databases(qtbot, dbdir: Path) -> None:
    source = MuscleEditor(MuscleDocument.open(dbdir / "human_arm.yaml"))
    target = MuscleEditor(new_document(dbdir, "target.yaml"))
    qtbot.addWidget(source)
    qtbot.addWidget(target)
    src_db, dst_db = source.document.db, target.document.db
    row = src_db.muscle_index("biceps_long")
    source.select_rows([row])
    assert source.edit_copy()
    mime = QGuiApplication.clipboard().mimeData()
    assert mime.hasFormat(MUSCLE_MIME) and mime.text().startswith("Muscle name")
    assert target.edit_paste()
    assert len(dst_db.muscles) == 1
    assert dst_db.muscles[0] == src_db.muscles[row]
    assert dst_db.muscles[0] is not src_db.muscles[row]
    assert float(target.table_model.edit_text(0, "f0_n")) == pytest.approx(
        float(source.table_model.edit_text(row, "f0_n"))
    )
    target.document.undo_stack.undo()
    assert dst_db.muscles == []
    target.document.undo_stack.redo()
    assert dst_db.muscles[0].name == "biceps_long"


def test_import_muscles_from_another_database(editor: MuscleEditor, dbdir: Path, monkeypatch) -> None:
    monkeypatch.setattr(
        questions_mod, "ask_muscle_db_path", lambda parent, start="": str(dbdir / "human_arm.yaml")
    )
    monkeypatch.setattr(questions_mod, "ask_import_names", lambda parent, names: names[:2])
    assert editor.import_muscles()
    other = storage.load_muscle_db(dbdir / "human_arm.yaml")
    assert editor.document.db.muscles == other.muscles[:2]
    assert editor.document.undo_stack.count() == 1
    editor.document.undo_stack.undo()
    assert editor.document.db.muscles == []


# --------------------------------------------------------------------------- fibre-type database
def test_change_fiber_database_with_mapping(editor: MuscleEditor, dbdir: Path, qtbot, monkeypatch) -> None:
    add_8_2_muscle(editor)
    # a database whose slow type is called "slow" (rank 2) and which has no "S"
    other = storage.load_fiber_db(dbdir / "human.yaml")
    other.set_type_value(other.type_index("S"), "name", "slow")
    other.set_global("specific_tension_n_per_cm2", 25.0)
    storage.save_fiber_db(other, dbdir / "renamed.yaml")

    # the real dialog, driven without exec(): it asks S -> ?
    from vm_studio.gui.retarget_dialog import RetargetDialog

    dialog = RetargetDialog(editor.document.db, storage.load_fiber_db(dbdir / "renamed.yaml"), "renamed.yaml")
    qtbot.addWidget(dialog)
    assert list(dialog.combos) == ["S"]
    assert "slow" in dialog.targets and "F" not in dialog.targets  # F is used under its own name
    dialog.set_choice("S", "slow")
    assert dialog.mapping() == {"S": "slow"} and dialog.problem_text() == ""

    asked = []
    monkeypatch.setattr(
        questions_mod,
        "ask_type_mapping",
        lambda parent, db, new, name="": asked.append(name) or {"S": "slow"},
    )
    monkeypatch.setattr(
        questions_mod, "ask_fiber_db_path", lambda parent, start="": str(dbdir / "renamed.yaml")
    )
    changed = []
    editor.fiber_database_changed.connect(changed.append)
    before = editor.document.db.muscles[0].copy()
    assert editor.change_fiber_database()
    db = editor.document.db
    assert asked == ["renamed.yaml"]
    assert db.fiber_db_path == "renamed.yaml"
    assert changed and changed[-1] is db.fiber_db
    assert set(db.muscles[0].composition) == {"slow", "F"}
    assert db.muscles[0].composition["slow"].unit_pcsa == before.composition["S"].unit_pcsa
    headers = [
        editor.table_model.headerData(c, Qt.Orientation.Horizontal).replace("\n", " ")
        for c in range(editor.table_model.columnCount())
    ]
    assert "slow: fraction/units" in headers and "S: fraction/units" not in headers
    assert float(editor.table_model.edit_text(0, "f0_n")) == pytest.approx(9.43396 * 25.0, rel=1e-6)
    assert "renamed.yaml" in editor.fiber_label.full_text()
    assert editor.pcsa_editor.model.type_names[:2] == ["SS", "slow"]
    # fibre-type edits of the new database reach the sheet
    db.fiber_db.set_global("specific_tension_n_per_cm2", 30.0)
    assert float(editor.table_model.edit_text(0, "f0_n")) == pytest.approx(9.43396 * 30.0, rel=1e-6)
    db.fiber_db.set_global("specific_tension_n_per_cm2", 25.0)
    # undo restores the old database and composition
    editor.document.undo_stack.undo()
    assert db.fiber_db_path == "human.yaml" and set(db.muscles[0].composition) == {"S", "F"}
    assert float(editor.table_model.edit_text(0, "f0_n")) == pytest.approx(300.0)
    assert changed[-1] is db.fiber_db
    editor.document.undo_stack.redo()
    assert set(db.muscles[0].composition) == {"slow", "F"}
    # cancelling the mapping changes nothing
    monkeypatch.setattr(questions_mod, "ask_type_mapping", lambda parent, db, new, name="": None)
    count = editor.document.undo_stack.count()
    assert not editor.change_fiber_database(dbdir / "human.yaml")
    assert editor.document.undo_stack.count() == count


# ------------------------------------------------------------------------------------- undo / redo
def test_undo_redo_everything(editor: MuscleEditor, monkeypatch) -> None:
    db = editor.document.db
    start = db.copy()
    add_8_2_muscle(editor)
    model = editor.pcsa_editor.model
    model.setData(model.index(HEADER_ROWS + 1, pcsa_column(editor, "S")), "0.2", Qt.ItemDataRole.EditRole)
    editor.pcsa_editor.distribute("equal")
    monkeypatch.setattr(pcsa_mod, "ask_geometric_g", lambda parent, initial=0.5: 0.25)
    editor.pcsa_editor.distribute("geometric")
    editor.set_recruitment_mode("natural_continuous")
    editor.edit_insert()
    editor.set_cell(0, "name", "second")
    editor.select_rows([0])
    editor.edit_move(+1)
    editor.edit_copy()
    editor.edit_paste()
    for issue in editor.run_validation(show=False):
        if issue.fixes:
            editor.apply_fix(issue, issue.fixes[0])
            break
    end = db.copy()
    stack = editor.document.undo_stack
    n = stack.count()
    assert n >= 14
    for _ in range(n):
        stack.undo()
        assert editor.table_model.rowCount() == len(db.muscles)
    assert db.content_equal(start)
    assert editor.table_model.rowCount() == 0
    for _ in range(n):
        stack.redo()
    assert db.content_equal(end)
    assert editor.table_model.rowCount() == len(db.muscles)


def test_set_document_and_replace(editor: MuscleEditor, dbdir: Path) -> None:
    doc = MuscleDocument.open(dbdir / "human_arm.yaml")
    editor.set_document(doc)
    assert editor.document is doc
    assert editor.table_model.rowCount() == len(doc.db.muscles)
    assert editor.pcsa_editor.muscle_row == 0
    doc.replace(new_document(dbdir).db, None)
    assert editor.table_model.rowCount() == 0
    assert editor.pcsa_editor.muscle_row is None


def test_comments_notes_and_name_tooltip(editor: MuscleEditor) -> None:
    add_8_2_muscle(editor)
    db = editor.document.db
    editor.notes.muscle_text.setPlainText("Brown et al. 1996, cat soleus")
    editor.notes.apply_muscle.click()
    assert db.muscles[0].comments == "Brown et al. 1996, cat soleus"
    tip = editor.table_model.data(editor.index_of(0, "name"), Qt.ItemDataRole.ToolTipRole)
    assert "Brown et al. 1996" in tip
    editor.notes.database_text.setPlainText("arm model")
    editor.notes.apply_database.click()
    assert db.comments == "arm model"
    editor.document.undo_stack.undo()
    editor.document.undo_stack.undo()
    assert db.comments == "" and db.muscles[0].comments == ""
    assert editor.notes.muscle_text.toPlainText() == ""


def test_export_and_rebuild_actions(qtbot, dbdir: Path, monkeypatch) -> None:
    ed = MuscleEditor(MuscleDocument.open(dbdir / "human_arm.yaml"))
    qtbot.addWidget(ed)
    ed.select_rows([0, 1])
    out = dbdir / "arm_blocks"
    monkeypatch.setattr(questions_mod, "ask_export_dir", lambda parent, start="": str(out))
    assert ed.export_action.isEnabled()
    with qtbot.waitSignal(ed.status_message, timeout=60000) as blocker:
        ed.export_blocks()  # the selected rows (the menu action opens the export dialog instead)
    assert blocker.args[0] == f"Export to {out}: added 2, replaced 0, unchanged 0, left alone 0"
    first, second = (m.name for m in ed.document.db.muscles[:2])
    assert (out / f"{first}.py").is_file() and (out / f"{second}.py").is_file()
    # a second export into the same, now non-empty folder is refused with a message; nothing changes
    before = sorted(p.name for p in out.iterdir())
    assert not ed.export_blocks(out)
    assert "Export refused" in ed.message_label.text()
    assert sorted(p.name for p in out.iterdir()) == before
    # rebuild in place after an edit of the first muscle's mass: exactly that block is replaced
    (out / "my_notes.txt").write_text("mine")
    old_second = (out / f"{second}.py").read_bytes()
    ed.document.push(commands.SetMuscleValue(ed.document.db, 0, "mass_g", 60.0))
    monkeypatch.setattr(questions_mod, "ask_existing_dir", lambda parent, title, start="": str(out))
    with qtbot.waitSignal(ed.status_message, timeout=60000) as blocker:
        ed.rebuild_action.trigger()
    assert blocker.args[0] == f"Rebuild to {out}: added 0, replaced 1, unchanged 1, left alone 0"
    assert "'moving_mass_kg': 0.03," in (out / f"{first}.py").read_text()  # half of 60 g, in kg
    assert (out / f"{second}.py").read_bytes() == old_second
    assert (out / "my_notes.txt").read_text() == "mine"


def test_fmu_export_asks_before_replacing_existing_fmus(qtbot, dbdir: Path, monkeypatch) -> None:
    from PySide6.QtWidgets import QMessageBox

    ed = MuscleEditor(MuscleDocument.open(dbdir / "human_arm.yaml"))
    qtbot.addWidget(ed)
    row = [m.name for m in ed.document.db.muscles].index("anconeus")
    ed.select_rows([row])
    out = dbdir / "fmus"
    out.mkdir()
    asked = []
    monkeypatch.setattr(
        QMessageBox, "question", lambda *a, **k: asked.append(a) or QMessageBox.StandardButton.No
    )
    assert ed.export_fmus(out)  # nothing there yet: no question
    fmu = out / "anconeus.fmu"
    built = fmu.read_bytes()
    assert asked == []
    assert not ed.export_fmus(out)  # declined: nothing written
    assert len(asked) == 1 and "anconeus.fmu" in asked[0][2] and fmu.read_bytes() == built
    monkeypatch.setattr(QMessageBox, "question", lambda *a, **k: QMessageBox.StandardButton.Yes)
    before = fmu.stat().st_mtime_ns
    time.sleep(0.01)
    assert ed.export_fmus(out)  # accepted: rebuilt in place
    assert fmu.stat().st_mtime_ns > before
