"""The main window: opening the shipped databases, title with the unsaved mark, Edit menu routing,
save / save as / recent files, the close prompt, help."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fiber_fixtures import copy_all, copy_db, edit_type_value, temp_settings

from vm_studio.gui.main_window import MainWindow
from vm_studio.model import storage


@pytest.fixture
def window(qtbot, tmp_path):
    win = MainWindow(settings=temp_settings(tmp_path))
    win.fiber_editor.show_message_boxes = False
    win.ask_unsaved = lambda docs: "discard"  # never a modal question in a test
    qtbot.addWidget(win)
    win.show()
    yield win
    win.ask_unsaved = lambda docs: "discard"
    win.fiber_editor.curves.runner.wait()


def test_opens_the_shipped_human_databases(window):
    window.open_initial()
    assert window.fiber_document.path.name == "human.yaml"
    assert window.fiber_document.db.names() == ["SS", "S", "F"]
    # the shipped files open as templates (Save asks for a new file)
    assert window.windowTitle() == "VM Studio — human.yaml (shipped template)"
    assert window.tabs.tabText(0) == "Fibre types" and window.tabs.tabText(1) == "Muscles"
    if window.muscle_document is not None:
        assert window.muscle_document.path.name == "human_arm.yaml"
        # the fibre-type editor shows the muscle database's own fibre-type database (dev-contracts)
        assert window.fiber_document.db is window.muscle_document.db.fiber_db


def test_title_marks_unsaved_changes_and_undo_clears_it(qtbot, window, tmp_path):
    path = copy_db(tmp_path, "human.yaml")
    assert window.open_fiber_db(path)
    edit_type_value(qtbot, window.fiber_editor, "fmax_f05", 0, "2.2")
    assert window.windowTitle() == "VM Studio — human.yaml*"
    assert window.undo_action.isEnabled()
    window.undo_action.trigger()
    assert window.windowTitle() == "VM Studio — human.yaml"
    window.redo_action.trigger()
    assert window.fiber_document.db.types[0]["fmax_f05"] == 2.2


def test_edit_menu_routes_to_the_current_editor(qtbot, window, tmp_path):
    window.open_fiber_db(copy_db(tmp_path, "human.yaml"))
    editor = window.fiber_editor
    editor.sheets.setCurrentIndex(0)
    editor.first_level_view.selectColumn(2)
    window.copy_action.trigger()
    editor.first_level_view.clearSelection()
    editor.first_level_view.setCurrentIndex(editor.first_level_model.index(0, 0))
    window.paste_action.trigger()
    assert window.fiber_document.db.names() == ["F_2", "SS", "S", "F"]
    window.insert_action.trigger()
    assert len(window.fiber_document.db.types) == 5
    window.delete_action.trigger()
    assert window.fiber_document.db.names() == ["F_2", "SS", "S", "F"]
    editor.select_types([0])
    window.move_right_action.trigger()
    assert window.fiber_document.db.names() == ["SS", "F_2", "S", "F"]
    while window.undo_action.isEnabled():
        window.undo_action.trigger()
    assert window.fiber_document.db.names() == ["SS", "S", "F"]
    assert not window.fiber_document.dirty


def test_save_as_and_reload_equal_and_recent_files(qtbot, window, tmp_path):
    window.open_fiber_db(copy_db(tmp_path, "feline.yaml"))
    edit_type_value(qtbot, window.fiber_editor, "comments", 1, "saved by the window test")
    target = tmp_path / "out" / "mine.yaml"
    target.parent.mkdir()
    window.ask_save_path = lambda doc: str(target)
    assert window.save_current_as()
    assert window.windowTitle() == "VM Studio — mine.yaml"
    assert storage.load_fiber_db(target).content_equal(window.fiber_document.db)
    assert window.recent_files("fiber")[0] == str(target.resolve())
    window._fill_recent_menu()
    assert any("mine.yaml" in a.text() for a in window.recent_menu.actions())


def test_open_refuses_a_broken_file_and_keeps_the_open_one(window, tmp_path):
    window.open_fiber_db(copy_db(tmp_path, "human.yaml"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: vm-studio-fiber-types\nversion: 1\nfiber_types: 3\n")
    assert not window.open_fiber_db(bad)
    assert "bad.yaml" in window.last_error
    assert window.fiber_document.path.name == "human.yaml"


@pytest.mark.parametrize(("answer", "closes"), [("cancel", False), ("discard", True), ("save", True)])
def test_closing_with_unsaved_edits_asks(qtbot, window, tmp_path, answer, closes):
    folder = copy_all(tmp_path)
    window.open_initial(folder / "human.yaml", folder / "human_arm.yaml")
    edit_type_value(qtbot, window.fiber_editor, "fmin_f05", 1, "0.6")
    asked = []

    def ask(documents):
        asked.append([d.display_name() for d in documents])
        return answer

    window.ask_unsaved = ask
    assert window.close() is closes
    assert asked == [["human.yaml"]]
    saved = storage.load_fiber_db(folder / "human.yaml").types[1]["fmin_f05"]
    assert saved == (0.6 if answer == "save" else 0.5)


def test_close_without_edits_does_not_ask(window, tmp_path):
    window.open_fiber_db(copy_db(tmp_path, "human.yaml"))
    window.ask_unsaved = lambda docs: pytest.fail("should not ask")
    assert window.close()


def test_new_database_and_help(qtbot, window):
    window.open_initial()
    window.tabs.setCurrentWidget(window.fiber_editor)
    window.new_action.trigger()
    assert window.fiber_document.db.types == [] and window.fiber_document.path is None
    assert window.windowTitle().startswith("VM Studio — untitled")
    viewer = window.open_help("parameters.md")
    assert viewer.isVisible() and viewer.current_page == "parameters.md"
    assert "ω" in viewer.browser.toPlainText() or "omega" in viewer.browser.toPlainText().lower()
    viewer.open_page("index.md")
    viewer.back()
    assert viewer.current_page == "parameters.md"
    viewer.close()


def test_app_locates_the_shipped_databases():
    from vm_studio.gui import app

    assert (app.DATABASES_DIR / "human.yaml").is_file()
    assert (app.DATABASES_DIR / "human_arm.yaml").is_file()
    assert callable(app.run)
