"""The export dialog: every muscle listed and checked, the format, the folder, a summary of the paths
written; an existing FMU is replaced only when the user agrees."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from vm_studio.gui import export_dialog as dialog_mod
from vm_studio.gui import muscle_questions as questions_mod
from vm_studio.gui.document import MuscleDocument
from vm_studio.gui.muscle_editor import MuscleEditor

DATABASES = Path(__file__).resolve().parents[2] / "databases"


@pytest.fixture
def editor(qtbot, tmp_path: Path, monkeypatch) -> MuscleEditor:
    for name in ("human.yaml", "human_arm.yaml"):
        shutil.copy(DATABASES / name, tmp_path / name)
    monkeypatch.setattr(questions_mod, "ask_export_dir", lambda *a, **k: pytest.fail("no folder question"))
    monkeypatch.setattr(questions_mod, "ask_existing_dir", lambda *a, **k: pytest.fail("no folder question"))
    widget = MuscleEditor(MuscleDocument.open(tmp_path / "human_arm.yaml"))
    qtbot.addWidget(widget)
    widget.show()
    return widget


def test_export_action_lists_every_muscle_checked(editor: MuscleEditor, qtbot, tmp_path: Path) -> None:
    editor.select_muscle(3)  # a current row must not narrow the export
    editor.export_action.trigger()
    dialog = editor.export_dialog
    assert dialog is not None and dialog.isVisible()
    names = [m.name for m in editor.document.db.muscles]
    assert dialog.muscle_list.count() == len(names) == 12
    assert dialog.checked_names() == names
    assert dialog.format() == dialog_mod.PYTHON_PACKAGE
    assert not dialog.export_button.isEnabled()  # no folder yet
    # export three muscles as a package; the summary names every path written
    chosen = names[:3]
    dialog.set_checked(chosen)
    out = tmp_path / "arm_blocks"
    dialog.set_folder(out)
    assert dialog.export_button.isEnabled()
    with qtbot.waitSignal(dialog.exported, timeout=120000) as blocker:
        dialog.export_button.click()
    outcome = blocker.args[0]
    assert outcome.ok, outcome.text()
    written = sorted(p.name for p in out.glob("*.py") if not p.name.startswith("_"))
    from vm_studio.export.naming import module_name

    assert written == sorted(f"{module_name(n)}.py" for n in chosen)
    text = dialog.summary.toPlainText()
    assert str(out) in text
    for n in chosen:
        assert str(out / f"{module_name(n)}.py") in text
    assert all(p.exists() for p in outcome.paths)


def test_export_never_starts_in_the_shipped_folder(qtbot, monkeypatch, tmp_path: Path) -> None:
    from vm_studio.gui import document as document_mod

    shipped = tmp_path / "installed"
    shipped.mkdir()
    for name in ("human.yaml", "human_arm.yaml"):
        shutil.copy(DATABASES / name, shipped / name)
    monkeypatch.setattr(document_mod, "SHIPPED_DIR", shipped)
    widget = MuscleEditor(MuscleDocument.open(shipped / "human_arm.yaml"))
    qtbot.addWidget(widget)
    dialog = widget.open_export_dialog()
    asked = []
    dialog.ask_folder = lambda fmt, start: asked.append(start) or None
    dialog.browse_button.click()
    assert asked and not Path(asked[0]).resolve().is_relative_to(shipped.resolve())


def test_export_refusal_is_shown_in_the_dialog(editor: MuscleEditor, tmp_path: Path) -> None:
    dialog = editor.open_export_dialog()
    dialog.set_folder(tmp_path / "not-an-identifier")
    outcome = dialog.run_export()
    assert outcome is not None and not outcome.ok
    assert "refused" in dialog.summary.toPlainText()
    assert not (tmp_path / "not-an-identifier").exists()


def test_select_none_disables_export(editor: MuscleEditor, tmp_path: Path) -> None:
    dialog = editor.open_export_dialog()
    dialog.set_folder(tmp_path / "blocks")
    dialog.none_button.click()
    assert dialog.checked_names() == [] and not dialog.export_button.isEnabled()
    dialog.all_button.click()
    assert len(dialog.checked_names()) == 12 and dialog.export_button.isEnabled()


def test_fmu_format_only_when_pythonfmu_is_importable(editor: MuscleEditor, monkeypatch) -> None:
    monkeypatch.setattr(dialog_mod, "fmu_available", lambda: False)
    dialog = editor.open_export_dialog(dialog_mod.FMU)
    assert dialog.format() == dialog_mod.PYTHON_PACKAGE
    fmu_item = dialog.format_combo.model().item(dialog.format_combo.findData(dialog_mod.FMU))
    assert not fmu_item.isEnabled()


@pytest.mark.skipif(not dialog_mod.fmu_available(), reason="pythonfmu is not installed")
def test_existing_fmu_is_replaced_only_when_the_user_agrees(editor: MuscleEditor, tmp_path: Path) -> None:
    editor.fmu_action.trigger()
    dialog = editor.export_dialog
    assert dialog.format() == dialog_mod.FMU
    dialog.set_checked(["anconeus"])
    out = tmp_path / "fmus"
    dialog.set_folder(out)
    asked: list[str] = []
    dialog.ask_replace = lambda title, message: asked.append(message) or False
    outcome = dialog.run_export()
    assert outcome.ok and asked == []
    fmu = out / "anconeus.fmu"
    assert outcome.paths == [fmu] and str(fmu) in dialog.summary.toPlainText()
    built = fmu.stat().st_mtime_ns
    assert dialog.run_export() is None  # declined: nothing written
    assert len(asked) == 1 and "anconeus.fmu" in asked[0] and fmu.stat().st_mtime_ns == built
    dialog.ask_replace = lambda title, message: True
    outcome = dialog.run_export()
    assert outcome.ok and fmu.stat().st_mtime_ns > built
