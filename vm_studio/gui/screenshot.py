"""Save screenshots of the main window on the shipped databases (for the README and the screenshot test).

Usage: ``python -m vm_studio.gui.screenshot OUT_DIR`` under a real display (e.g. ``xvfb-run -a``).
Shows each tab (fibre types: first level and coefficients; muscles), a scaling dialog and the help
window, waits for the live plots, and writes PNG files via ``QWidget.grab``; then both editors, the
protocol lab and the run panel at 1600 × 1000 and 1024 × 700
(:func:`vm_studio.gui.editor_screenshots.take_size_screenshots`).
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("PYQTGRAPH_QT_LIB", "PySide6")

from PySide6.QtCore import QSettings
from PySide6.QtWidgets import QApplication, QWidget

WINDOW_SIZE = (1600, 1000)


def _settle(app: QApplication, seconds: float = 0.3) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        app.processEvents()
        time.sleep(0.01)


def _save(widget: QWidget, path: Path) -> Path:
    if not widget.grab().save(str(path), "PNG"):
        raise OSError(f"could not write {path}")
    print(path)
    return path


def take_screenshots(out_dir: str | os.PathLike) -> list[Path]:
    """Open the main window on the shipped databases and save one PNG per view into ``out_dir``."""
    from vm_studio.gui.app import application
    from vm_studio.gui.fiber_editor import FiberEditor
    from vm_studio.gui.help_viewer import show_help
    from vm_studio.gui.main_window import MainWindow
    from vm_studio.gui.scaling_dialogs import ScalingDialog, f_half_request

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    app = application()
    # the window's settings (recent files, geometry) go to a scratch file, never into ``out_dir``
    scratch = tempfile.TemporaryDirectory(prefix="vm-studio-screenshots-")
    settings = QSettings(str(Path(scratch.name) / "settings.ini"), QSettings.Format.IniFormat)
    window = MainWindow(settings=settings)
    window.ask_unsaved = lambda _docs: "discard"
    window.open_initial()
    window.resize(*WINDOW_SIZE)
    window.show()
    window.raise_()
    editor: FiberEditor = window.fiber_editor
    curves = editor.curves

    def wait_for_plots() -> None:
        _settle(app, 0.2)
        curves.redraw()
        curves.runner.wait(20000)
        _settle(app, 0.5)

    saved = []
    window.tabs.setCurrentWidget(editor)
    editor.sheets.setCurrentIndex(0)
    wait_for_plots()
    saved.append(_save(window, out / "fiber_types_first_level.png"))

    editor.sheets.setCurrentIndex(1)
    editor.select_types([1, 2] if len(editor.db.types) > 2 else [0])
    curves.protocol_combo.setCurrentIndex(2)
    wait_for_plots()
    saved.append(_save(window, out / "fiber_types_coefficients.png"))
    editor.select_types([])
    curves.protocol_combo.setCurrentIndex(0)

    if window.muscle_editor is not None:
        window.tabs.setCurrentWidget(window.muscle_editor)
        _settle(app, 1.0)
        saved.append(_save(window, out / "muscles.png"))
        window.tabs.setCurrentWidget(editor)

    if editor.db.types:
        index = 1 if len(editor.db.types) > 1 else 0
        request = f_half_request(editor.db, index, float(editor.db.types[index]["f_half_pps"]) * 1.5)
        if request is not None:
            dialog = ScalingDialog(request, window)
            dialog.show()
            _settle(app, 0.3)
            saved.append(_save(dialog, out / "scaling_dialog.png"))
            dialog.reject()

    viewer = show_help("scaling.md")
    viewer.resize(1000, 700)
    _settle(app, 0.3)
    saved.append(_save(viewer, out / "help.png"))
    viewer.close()
    window.close()
    _settle(app, 0.1)
    settings.sync()
    scratch.cleanup()
    from vm_studio.gui.editor_screenshots import take_size_screenshots

    saved += take_size_screenshots(out)
    return saved


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m vm_studio.gui.screenshot OUT_DIR", file=sys.stderr)
        return 2
    take_screenshots(args[0])
    return 0


if __name__ == "__main__":
    sys.exit(main())
