"""The shipped databases are read-only templates: Save asks for a user file, Save As starts outside the
shipped folder, the unsaved-changes prompt does not default to Save for them, saving a muscle database
offers to save its edited fibre-type database first, the link is written sensibly, and Save all."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from PySide6.QtWidgets import QMessageBox

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fiber_fixtures import copy_all, edit_type_value, temp_settings

from vm_studio.gui import document as document_mod
from vm_studio.gui import main_window as main_window_mod
from vm_studio.gui.main_window import MainWindow
from vm_studio.model import storage


@pytest.fixture
def shipped(tmp_path, monkeypatch) -> Path:
    """A stand-in for the installed databases folder (copies), so a failing test cannot touch the real
    one."""
    folder = tmp_path / "installed" / "databases"
    folder.mkdir(parents=True)
    copy_all(folder)
    monkeypatch.setattr(document_mod, "SHIPPED_DIR", folder)
    monkeypatch.setattr(main_window_mod, "DEFAULT_FIBER_DB", folder / "human.yaml")
    monkeypatch.setattr(main_window_mod, "DEFAULT_MUSCLE_DB", folder / "human_arm.yaml")
    return folder


@pytest.fixture
def user_dir(tmp_path) -> Path:
    folder = tmp_path / "home" / "models"
    folder.mkdir(parents=True)
    return folder


@pytest.fixture
def window(qtbot, tmp_path, shipped, monkeypatch):
    monkeypatch.setattr(main_window_mod, "home_dir", lambda: tmp_path / "home")
    win = MainWindow(settings=temp_settings(tmp_path))
    win.fiber_editor.show_message_boxes = False
    win.ask_unsaved = lambda docs: "discard"
    qtbot.addWidget(win)
    win.show()
    win.open_initial()
    yield win
    win.ask_unsaved = lambda docs: "discard"
    win.fiber_editor.curves.runner.wait()


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_the_default_start_opens_the_shipped_files_as_templates(window, shipped):
    assert window.fiber_document.path == shipped / "human.yaml"
    assert window.fiber_document.is_template and window.muscle_document.is_template


def test_first_save_of_a_shipped_database_asks_where(qtbot, window, shipped, user_dir):
    before = snapshot(shipped)
    edit_type_value(qtbot, window.fiber_editor, "fmin_f05", 1, "0.6")
    asked = []

    def ask(document):
        asked.append(document)
        return str(user_dir / "my_types.yaml")

    window.ask_save_path = ask
    window.tabs.setCurrentWidget(window.fiber_editor)
    assert window.save_current()
    assert asked == [window.fiber_document]
    assert snapshot(shipped) == before  # nothing written into the shipped folder
    assert window.fiber_document.path == user_dir / "my_types.yaml"
    assert not window.fiber_document.is_template
    assert storage.load_fiber_db(user_dir / "my_types.yaml").types[1]["fmin_f05"] == 0.6
    # the next Save writes to the user's file without asking
    edit_type_value(qtbot, window.fiber_editor, "fmin_f05", 1, "0.55")
    window.ask_save_path = lambda document: pytest.fail("should not ask again")
    assert window.save_current()
    assert storage.load_fiber_db(user_dir / "my_types.yaml").types[1]["fmin_f05"] == 0.55


def test_save_refuses_a_file_in_the_shipped_folder(qtbot, window, shipped):
    before = snapshot(shipped)
    edit_type_value(qtbot, window.fiber_editor, "fmin_f05", 1, "0.6")
    window.tabs.setCurrentWidget(window.fiber_editor)
    window.ask_save_path = lambda document: str(shipped / "human.yaml")
    assert not window.save_current()
    assert not window.save_current_as(shipped / "other.yaml")
    assert snapshot(shipped) == before
    assert "shipped" in window.last_error
    assert window.fiber_document.dirty


def test_save_as_starts_in_the_home_or_the_last_user_folder(qtbot, window, shipped, user_dir, tmp_path):
    start = Path(window.save_start_path(window.fiber_document))
    assert shipped not in start.parents and start != shipped
    assert start.parent == tmp_path / "home"
    assert start.name == "human.yaml"  # the template's name is offered
    edit_type_value(qtbot, window.fiber_editor, "fmin_f05", 1, "0.6")
    window.tabs.setCurrentWidget(window.fiber_editor)
    assert window.save_current_as(user_dir / "mine.yaml")
    # the muscle database (still the template) now starts in the folder last used
    assert Path(window.save_start_path(window.muscle_document)).parent == user_dir


def test_unsaved_prompt_defaults_to_cancel_for_a_shipped_file(qtbot, window, user_dir):
    edit_type_value(qtbot, window.fiber_editor, "fmin_f05", 1, "0.6")
    box = main_window_mod.unsaved_changes_box(window, [window.fiber_document])
    qtbot.addWidget(box)
    assert box.defaultButton() is box.button(QMessageBox.StandardButton.Cancel)
    assert "template" in box.text().lower() or "shipped" in box.text().lower()
    window.tabs.setCurrentWidget(window.fiber_editor)
    assert window.save_current_as(user_dir / "mine.yaml")
    edit_type_value(qtbot, window.fiber_editor, "fmin_f05", 1, "0.65")
    box = main_window_mod.unsaved_changes_box(window, [window.fiber_document])
    qtbot.addWidget(box)
    assert box.defaultButton() is box.button(QMessageBox.StandardButton.Save)


@pytest.mark.parametrize("answer", ["save", "skip", "cancel"])
def test_saving_muscles_offers_to_save_the_edited_fibre_types_first(qtbot, window, shipped, user_dir, answer):
    before = snapshot(shipped)
    edit_type_value(qtbot, window.fiber_editor, "fmin_f05", 1, "0.6")
    window.tabs.setCurrentWidget(window.muscle_editor)
    window.muscle_editor.set_cell(0, "ur", "0.7")
    offered = []

    def ask_linked(muscle_doc, fiber_doc):
        offered.append((muscle_doc, fiber_doc))
        return answer

    paths = {"fibre-type database": user_dir / "types.yaml", "muscle database": user_dir / "arm.yaml"}
    window.ask_save_linked = ask_linked
    window.ask_save_path = lambda document: str(paths[document.kind])
    saved = window.save_current()
    assert offered == [(window.muscle_document, window.fiber_document)]
    assert snapshot(shipped) == before
    if answer == "cancel":
        assert not saved and window.muscle_document.dirty and window.fiber_document.dirty
        return
    assert saved
    text = (user_dir / "arm.yaml").read_text()
    reloaded = storage.load_muscle_db(user_dir / "arm.yaml")
    if answer == "save":
        assert not window.fiber_document.dirty
        assert "fiber_type_database: types.yaml" in text  # short link beside it: relative
        assert reloaded.fiber_db.types[1]["fmin_f05"] == 0.6
    else:
        assert window.fiber_document.dirty
        # the shipped file is not a relative climb: the link is absolute
        assert f"fiber_type_database: {(shipped / 'human.yaml').resolve().as_posix()}" in text
        assert reloaded.fiber_db.types[1]["fmin_f05"] == 0.5


def test_fiber_link_rules(tmp_path, shipped):
    link = document_mod.fiber_link
    user = tmp_path / "home" / "a" / "b"
    assert link(user / "types.yaml", user / "arm.yaml") == "types.yaml"
    assert link(user.parent / "types.yaml", user / "arm.yaml") == "../types.yaml"
    deep = tmp_path / "x" / "y" / "z" / "types.yaml"
    assert link(deep, user / "c" / "d" / "arm.yaml") == deep.resolve().as_posix()
    assert link(shipped / "human.yaml", user / "arm.yaml") == (shipped / "human.yaml").resolve().as_posix()
    assert link(shipped / "human.yaml", shipped / "human_arm.yaml") == "human.yaml"


def test_save_all_saves_both(qtbot, window, shipped, user_dir):
    before = snapshot(shipped)
    edit_type_value(qtbot, window.fiber_editor, "fmin_f05", 1, "0.6")
    window.muscle_editor.set_cell(0, "ur", "0.7")
    paths = {"fibre-type database": user_dir / "types.yaml", "muscle database": user_dir / "arm.yaml"}
    window.ask_save_path = lambda document: str(paths[document.kind])
    window.ask_save_linked = lambda *_: pytest.fail("Save all saves the fibre types anyway")
    assert window.save_all_action.isEnabled()
    window.save_all_action.trigger()
    assert not window.fiber_document.dirty and not window.muscle_document.dirty
    assert snapshot(shipped) == before
    reloaded = storage.load_muscle_db(user_dir / "arm.yaml")
    assert reloaded.muscles[0].ur == 0.7 and reloaded.fiber_db.types[1]["fmin_f05"] == 0.6


def test_saving_the_fibre_types_elsewhere_relinks_the_muscle_database(qtbot, window, user_dir):
    folder = user_dir / "mine"
    folder.mkdir()
    copy_all(folder)
    assert window.open_muscle_db(folder / "human_arm.yaml")
    assert not window.muscle_document.dirty and not window.muscle_document.is_template
    window.tabs.setCurrentWidget(window.fiber_editor)
    other = user_dir / "types"
    other.mkdir()
    assert window.save_current_as(other / "human_v2.yaml")
    # the open muscle database now links the new file, as an unsaved (undoable) change
    assert window.muscle_document.dirty
    assert window.muscle_document.db.fiber_db_path == "../types/human_v2.yaml"
    window.tabs.setCurrentWidget(window.muscle_editor)
    assert window.save_current()
    assert (
        storage.load_muscle_db(folder / "human_arm.yaml").fiber_db.path.resolve()
        == (other / "human_v2.yaml").resolve()
    )


def test_closing_saves_a_muscle_file_whose_fibre_types_moved(qtbot, window, shipped, user_dir):
    text = (shipped / "human_arm.yaml").read_text()
    link = (shipped / "human.yaml").resolve().as_posix()
    arm = user_dir / "arm.yaml"
    arm.write_text(text.replace("fiber_type_database: human.yaml", f"fiber_type_database: {link}"))
    assert window.open_muscle_db(arm)
    assert window.fiber_document.is_template and not window.muscle_document.dirty
    window.tabs.setCurrentWidget(window.fiber_editor)
    edit_type_value(qtbot, window.fiber_editor, "fmin_f05", 1, "0.6")
    window.ask_unsaved = lambda documents: "save"
    window.ask_save_path = lambda document: str(user_dir / "types.yaml")
    before = snapshot(shipped)
    assert window.close()
    assert snapshot(shipped) == before
    # the muscle file follows its fibre types to their new file
    assert "fiber_type_database: types.yaml" in arm.read_text()
    assert storage.load_muscle_db(arm).fiber_db.types[1]["fmin_f05"] == 0.6
