"""Validation shown inline in the muscle editor, with Virtual Muscle's fixes as undoable one-click commands
(spec 3.4)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from PySide6.QtCore import Qt

from vm_studio.gui.document import MuscleDocument
from vm_studio.gui.muscle_editor import MuscleEditor
from vm_studio.gui.muscle_table_model import ERROR_BRUSH, WARNING_BRUSH
from vm_studio.gui.pcsa_editor import HEADER_ROWS
from vm_studio.model import storage
from vm_studio.model.muscles import Muscle, MuscleDatabase, TypeComposition

DATABASES = Path(__file__).resolve().parents[2] / "databases"


def muscle(
    name: str,
    s: TypeComposition | None = None,
    f: TypeComposition | None = None,
    ur: float = 0.8,
    mass: float = 100.0,
) -> Muscle:
    comp = {}
    if s is not None:
        comp["S"] = s
    if f is not None:
        comp["F"] = f
    return Muscle(name, mass, 10.0, 20.0, 32.0, ur, comp, "")


def default_s(fraction: float = 0.6) -> TypeComposition:
    return TypeComposition(fraction, 5, [fraction * w / 25 for w in (3, 4, 5, 6, 7)], "default")


def default_f(fraction: float = 0.4) -> TypeComposition:
    return TypeComposition(fraction, 2, [fraction * 4 / 9, fraction * 5 / 9], "default")


@pytest.fixture
def make_editor(qtbot, tmp_path: Path):
    shutil.copy(DATABASES / "human.yaml", tmp_path / "human.yaml")

    def make(*muscles: Muscle) -> MuscleEditor:
        fiber_db = storage.load_fiber_db(tmp_path / "human.yaml")
        db = MuscleDatabase(fiber_db, "human.yaml", list(muscles))
        editor = MuscleEditor(MuscleDocument(db, tmp_path / "muscles.yaml"))
        qtbot.addWidget(editor)
        editor.resize(1200, 800)
        return editor

    return make


def issue_index(editor: MuscleEditor, text: str) -> int:
    for n, issue in enumerate(editor.validation_panel.issues):
        if text in issue.message:
            return n
    raise AssertionError(
        f"no issue containing {text!r}: {[i.message for i in editor.validation_panel.issues]}"
    )


def click_fix(editor: MuscleEditor, issue_text: str, label_start: str) -> None:
    n = issue_index(editor, issue_text)
    buttons = editor.validation_panel.buttons(n)
    button = next(b for b in buttons if b.text().startswith(label_start))
    button.click()


def background(editor: MuscleEditor, row: int, key: str):
    return editor.table_model.data(editor.index_of(row, key), Qt.ItemDataRole.BackgroundRole)


def test_valid_database_has_no_issues(make_editor) -> None:
    editor = make_editor(muscle("ok", default_s(), default_f()))
    assert editor.validation_panel.issues == []
    assert "No issues" in editor.validation_panel.summary.text()
    assert editor.tabs.tabText(2) == "Issues"


def test_fractions_not_summing_to_one_rescale_and_accept(make_editor) -> None:
    editor = make_editor(muscle("m", default_s(0.6), default_f(0.3)))
    db = editor.document.db
    n = issue_index(editor, "fractions sum to 0.9")
    assert editor.validation_panel.fix_labels(n) == [
        "Rescale all fractions and unit PCSAs by 1/total",
        "Accept as is",
    ]
    assert background(editor, 0, "composition:S") is WARNING_BRUSH
    assert editor.tabs.tabText(2) == "Issues (1)"
    click_fix(editor, "fractions sum to", "Rescale all fractions")
    comp = db.muscles[0].composition
    assert comp["S"].fraction == pytest.approx(2 / 3) and comp["F"].fraction == pytest.approx(1 / 3)
    assert sum(comp["S"].unit_pcsa) + sum(comp["F"].unit_pcsa) == pytest.approx(1.0)
    assert editor.validation_panel.issues == []
    assert background(editor, 0, "composition:S") is None
    editor.document.undo_stack.undo()
    assert db.muscles[0].total_fraction() == pytest.approx(0.9)
    assert background(editor, 0, "composition:S") is WARNING_BRUSH
    editor.document.undo_stack.redo()
    assert db.muscles[0].total_fraction() == pytest.approx(1.0)
    editor.document.undo_stack.undo()
    click_fix(editor, "fractions sum to", "Accept")
    assert db.muscles[0].total_fraction() == pytest.approx(0.9)  # accepted as is
    assert editor.document.undo_stack.count() == 1


def test_unit_sum_mismatch_rescale_units_or_accept(make_editor) -> None:
    s = TypeComposition(0.6, 5, [0.05, 0.1, 0.1, 0.1, 0.15], "manual")  # sums to 0.5
    editor = make_editor(muscle("m", s, default_f()))
    db = editor.document.db
    n = issue_index(editor, "unit PCSAs sum to 0.5")
    assert editor.validation_panel.fix_labels(n) == [
        "Rescale the units keeping their ratios",
        "Accept: set the type fraction to the unit sum",
    ]
    # shown inline: the S cell of the sheet and the S composition cell of the PCSA editor
    assert background(editor, 0, "composition:S") is WARNING_BRUSH
    pm = editor.pcsa_editor.model
    assert pm.data(pm.index(0, 2 * pm.type_names.index("S")), Qt.ItemDataRole.BackgroundRole) is WARNING_BRUSH
    click_fix(editor, "unit PCSAs sum to", "Rescale the units")
    assert db.muscles[0].composition["S"].unit_pcsa == pytest.approx([0.06, 0.12, 0.12, 0.12, 0.18])
    assert db.muscles[0].composition["S"].fraction == 0.6
    editor.document.undo_stack.undo()
    assert db.muscles[0].composition["S"].unit_pcsa == [0.05, 0.1, 0.1, 0.1, 0.15]
    click_fix(editor, "unit PCSAs sum to", "Accept")
    assert db.muscles[0].composition["S"].fraction == pytest.approx(0.5)
    assert db.muscles[0].composition["S"].unit_pcsa == [0.05, 0.1, 0.1, 0.1, 0.15]
    # the accepted fractions now sum to 0.9: the next issue offers its fixes
    assert "fractions sum to 0.9" in " ".join(i.message for i in editor.validation_panel.issues)
    editor.document.undo_stack.undo()
    assert db.muscles[0].composition["S"].fraction == 0.6


def test_zero_unit_warning_and_readjust(make_editor) -> None:
    editor = make_editor(muscle("m", default_s(), default_f()), muscle("n", default_s(), default_f()))
    editor.select_muscle(1)
    pm = editor.pcsa_editor.model
    s = 2 * pm.type_names.index("S")
    assert pm.setData(pm.index(HEADER_ROWS + 2, s), "0", Qt.ItemDataRole.EditRole)
    n = issue_index(editor, "have PCSA 0")
    assert pm.data(pm.index(HEADER_ROWS + 2, s), Qt.ItemDataRole.BackgroundRole) is WARNING_BRUSH
    # "readjust": go to the muscle and its motor units
    editor.select_muscle(0)
    editor.tabs.setCurrentIndex(1)
    editor.validation_panel.issue_activated.emit(editor.validation_panel.issues[n])
    assert editor.current_row() == 1
    assert editor.tabs.currentWidget() is editor.pcsa_editor
    editor.document.undo_stack.undo()
    assert all("PCSA 0" not in i.message for i in editor.validation_panel.issues)


def test_ur_error_fix_and_error_colours(make_editor) -> None:
    editor = make_editor(
        muscle("m", default_s(), default_f(), ur=1.0), muscle("zero", default_s(), default_f(), mass=0.0)
    )
    db = editor.document.db
    assert background(editor, 0, "ur") is ERROR_BRUSH
    assert background(editor, 1, "mass_g") is ERROR_BRUSH
    assert "error" in editor.table_model.data(editor.index_of(1, "mass_g"), Qt.ItemDataRole.ToolTipRole)
    click_fix(editor, "Ur must be in", "Set Ur to 0.8")
    assert db.muscles[0].ur == 0.8
    assert background(editor, 0, "ur") is None
    # an error without a fix is fixed by editing the cell
    assert editor.set_cell(1, "mass_g", "50")
    assert background(editor, 1, "mass_g") is None
    assert editor.validation_panel.issues == []
    editor.document.undo_stack.undo()
    editor.document.undo_stack.undo()
    assert db.muscles[0].ur == 1.0 and db.muscles[1].mass_g == 0.0


def test_unknown_fibre_type_fix(make_editor) -> None:
    m = muscle("m", default_s(0.6), default_f(0.4))
    m.composition["X"] = TypeComposition(0.0, 1, [0.0], "default")
    editor = make_editor(m)
    click_fix(editor, "which is not in the fibre-type database", "Remove X")
    assert "X" not in editor.document.db.muscles[0].composition
    editor.document.undo_stack.undo()
    assert "X" in editor.document.db.muscles[0].composition


def test_run_validation_action_shows_the_list(make_editor, qtbot) -> None:
    editor = make_editor(muscle("", default_s(), default_f()))
    editor.tabs.setCurrentIndex(0)
    with qtbot.waitSignal(editor.status_message, timeout=1000) as blocker:
        editor.validate_action.trigger()
    assert blocker.args[0].startswith("Validation: 1 error")
    assert editor.tabs.currentWidget() is editor.validation_panel
    assert background(editor, 0, "name") is ERROR_BRUSH
