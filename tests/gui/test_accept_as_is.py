"""Validation in the muscle editor: a fascicle Lmax below 1 L0 is reported (editor and ``vm-studio check``),
and "Accept as is" accepts a warning without an edit: no undo step, no "Applied fix", the warning listed as
accepted and counted nowhere, its cells no longer coloured."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QPushButton

from vm_studio.gui.document import MuscleDocument
from vm_studio.gui.muscle_editor import MuscleEditor
from vm_studio.gui.muscle_table_model import WARNING_BRUSH
from vm_studio.model import commands

DATABASES = Path(__file__).resolve().parents[2] / "databases"


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    for name in ("human.yaml", "human_arm.yaml"):
        shutil.copy(DATABASES / name, tmp_path / name)
    return tmp_path


def open_editor(qtbot, path: Path) -> MuscleEditor:
    editor = MuscleEditor(MuscleDocument.open(path))
    qtbot.addWidget(editor)
    editor.resize(1400, 900)
    editor.show()
    return editor


def issues_about(editor: MuscleEditor, muscle: str, field: str) -> list:
    return [
        i
        for i in editor.validation_panel.issues
        if i.location.get("muscle") == muscle and i.location.get("field") == field
    ]


def background(editor: MuscleEditor, row: int, key: str):
    return editor.table_model.data(editor.index_of(row, key), Qt.ItemDataRole.BackgroundRole)


def test_fascicle_lmax_below_l0_is_reported(qtbot, folder: Path) -> None:
    editor = open_editor(qtbot, folder / "human_arm.yaml")
    row = editor.document.db.muscle_index("anconeus")
    assert not issues_about(editor, "anconeus", "fascicle_lmax_l0")
    assert editor.set_cell(row, "path_lmax_cm", "3")
    assert float(editor.cell_text(row, "fascicle_lmax_l0")) < 1.0
    (issue,) = issues_about(editor, "anconeus", "fascicle_lmax_l0")
    assert issue.severity == "warning" and "Fascicle Lmax" in issue.message
    assert background(editor, row, "fascicle_lmax_l0") is WARNING_BRUSH
    assert editor.document.save()
    # the command line reports it as well
    out = subprocess.run(
        [sys.executable, "-m", "vm_studio.cli", "check", str(folder / "human_arm.yaml")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    lines = [line for line in out.stdout.splitlines() if "anconeus" in line and "Fascicle Lmax" in line]
    assert lines and lines[0].startswith("warning"), out.stdout + out.stderr


def make_fraction_warning(editor: MuscleEditor) -> int:
    """Scale the first muscle's fibre-type fractions to a total of 0.9: a warning with "Accept as is"."""
    db = editor.document.db
    muscle = db.muscles[0].copy()
    for composition in muscle.composition.values():
        composition.fraction *= 0.9
        composition.unit_pcsa = [p * 0.9 for p in composition.unit_pcsa]
    assert editor.document.push(commands.ReplaceMuscle(db, 0, muscle, "test"))
    issues = [i for i in editor.validation_panel.issues if "fractions sum to" in i.message]
    assert len(issues) == 1
    return editor.validation_panel.issues.index(issues[0])


def test_accept_as_is_is_not_an_edit(qtbot, folder: Path) -> None:
    editor = open_editor(qtbot, folder / "human_arm.yaml")
    panel = editor.validation_panel
    n = make_fraction_warning(editor)
    issue = panel.issues[n]
    total_before = len(panel.issues)
    types = editor.table_model.type_names
    coloured = [t for t in types if background(editor, 0, f"composition:{t}") is WARNING_BRUSH]
    assert coloured
    tab = editor.tabs.indexOf(panel)
    assert editor.tabs.tabText(tab) == f"Issues ({total_before})"
    stack = editor.document.undo_stack
    count, index = stack.count(), stack.index()
    messages: list[str] = []
    editor.status_message.connect(messages.append)

    button = next(b for b in panel.buttons(n) if b.text() == "Accept as is")
    button.click()

    assert (stack.count(), stack.index()) == (count, index)  # no undo step
    assert not any("Applied fix" in m for m in messages)
    assert panel.is_accepted(issue)
    assert issue not in panel.open_issues()
    assert "accepted" in panel.summary.text()
    rows = [panel.tree.topLevelItem(k) for k in range(panel.tree.topLevelItemCount())]
    accepted_rows = [r for r in rows if r.data(0, Qt.ItemDataRole.UserRole) == n]
    assert accepted_rows and "accepted" in accepted_rows[0].text(0)
    for t in types:  # the type cells are no longer yellow for this warning
        assert background(editor, 0, f"composition:{t}") is not WARNING_BRUSH
    qtbot.waitUntil(lambda: editor.tabs.tabText(tab) == panel.tab_title(), timeout=2000)
    expected = f"Issues ({total_before - 1})" if total_before > 1 else "Issues"
    assert editor.tabs.tabText(tab) == expected

    # another edit revalidates: the acceptance holds while the warning is the same
    assert editor.set_cell(1, "ur", "0.75")
    assert panel.is_accepted(next(i for i in panel.issues if "fractions sum to" in i.message))
    qtbot.waitUntil(lambda: editor.tabs.tabText(tab) == expected, timeout=2000)
    assert all(background(editor, 0, f"composition:{t}") is not WARNING_BRUSH for t in types)

    # "Warn again" takes the acceptance back
    again = [b for b in panel.tree.findChildren(QPushButton) if b.objectName() == "warn_again_button"]
    assert len(again) == 1
    again[0].click()
    assert not panel.is_accepted(issue)
    assert any(background(editor, 0, f"composition:{t}") is WARNING_BRUSH for t in types)
    qtbot.waitUntil(lambda: editor.tabs.tabText(tab) == f"Issues ({total_before})", timeout=2000)


def test_a_changed_warning_is_new(qtbot, folder: Path) -> None:
    editor = open_editor(qtbot, folder / "human_arm.yaml")
    panel = editor.validation_panel
    n = make_fraction_warning(editor)
    next(b for b in panel.buttons(n) if b.text() == "Accept as is").click()
    db = editor.document.db
    muscle = db.muscles[0].copy()
    first = next(iter(muscle.composition))
    muscle.composition[first].fraction *= 0.5  # another total: another warning
    assert editor.document.push(commands.ReplaceMuscle(db, 0, muscle, "test"))
    warning = next(i for i in panel.issues if "fractions sum to" in i.message)
    assert not panel.is_accepted(warning)
    assert warning in panel.open_issues()
