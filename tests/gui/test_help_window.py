"""The help window belongs to the main window: Quit with it open ends the process, and the scaling
dialog's Help opens the page at the right section."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fiber_fixtures import temp_settings

from vm_studio.gui import help_viewer
from vm_studio.gui.main_window import MainWindow

QUIT_WITH_HELP_OPEN = textwrap.dedent(
    """
    import sys
    from PySide6.QtCore import QSettings, QTimer
    from vm_studio.gui.app import application
    from vm_studio.gui.main_window import MainWindow

    app = application()
    window = MainWindow(QSettings(sys.argv[1], QSettings.Format.IniFormat))
    window.show()
    viewer = window.open_help("parameters.md")
    assert viewer.isVisible()
    QTimer.singleShot(300, window.quit_action.trigger)
    code = app.exec()
    print("event loop ended", code, flush=True)
    """
)


def test_quit_with_the_help_window_open_ends_the_process(tmp_path: Path) -> None:
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen", PYQTGRAPH_QT_LIB="PySide6")
    try:
        result = subprocess.run(
            [sys.executable, "-c", QUIT_WITH_HELP_OPEN, str(tmp_path / "settings.ini")],
            env=env,
            capture_output=True,
            text=True,
            timeout=60,
            check=False,
        )
    except subprocess.TimeoutExpired as exc:  # the event loop kept running after Quit
        raise AssertionError(f"the process did not end after Quit:\n{exc.stdout}\n{exc.stderr}") from None
    assert "event loop ended 0" in result.stdout, result.stderr
    assert result.returncode == 0, result.stderr


def test_help_window_closes_with_the_main_window(qtbot, tmp_path: Path) -> None:
    window = MainWindow(settings=temp_settings(tmp_path))
    window.ask_unsaved = lambda docs: "discard"
    qtbot.addWidget(window)
    window.show()
    viewer = window.open_help("index.md")
    assert viewer.isVisible()
    assert viewer.window() is viewer and viewer.parentWidget() is window  # its own window, owned
    assert window.close()
    assert not viewer.isVisible()
    window.fiber_editor.curves.runner.wait()


def test_help_opens_at_an_anchor(qtbot, tmp_path: Path) -> None:
    window = MainWindow(settings=temp_settings(tmp_path))
    qtbot.addWidget(window)
    window.show()
    viewer = help_viewer.show_help("scaling.md", window, anchor="v05")
    assert viewer.current_page == "scaling.md"
    assert viewer.current_anchor == "v05-one-fibre-type"  # the first heading whose slug starts so
    assert viewer.browser.textCursor().block().text() == "V0.5 (one fibre type)"
    assert "v05-follows-the-fv-coefficients" in viewer.section_slugs()
    qtbot.waitUntil(lambda: viewer.browser.verticalScrollBar().value() > 0, timeout=2000)  # scrolled
    viewer.close()
    window.fiber_editor.curves.runner.wait()
