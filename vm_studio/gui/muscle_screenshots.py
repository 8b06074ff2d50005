"""Screenshots of the muscle editor (README pictures, and the Xvfb screenshot test).

``save_muscle_screenshots(out_dir)`` opens the example arm database (``databases/human_arm.yaml``),
selects a muscle, shows the motor-unit PCSA editor with its recruitment plots and the live force plots,
and saves PNGs of the muscle sheet, the PCSA editor, the force plots and the whole editor. The
fibre-type editor's screenshot entry point (``vm_studio/gui/screenshot.py``) calls it when present;
``python -m vm_studio.gui.muscle_screenshots OUT_DIR`` runs it alone.
"""

from __future__ import annotations

import sys
from pathlib import Path

from PySide6.QtCore import QEventLoop, QTimer
from PySide6.QtWidgets import QApplication

from vm_studio.data import databases_dir

DATABASES = databases_dir()


def _settle(app: QApplication, ms: int = 200) -> None:
    """Let Qt lay out and paint (a short event loop)."""
    loop = QEventLoop()
    QTimer.singleShot(ms, loop.quit)
    loop.exec()
    app.processEvents()


def save_muscle_screenshots(
    out_dir: str | Path, muscle_db_path: str | Path | None = None, muscle_name: str | None = "biceps_long"
) -> list[Path]:
    """Save PNGs of the muscle editor into ``out_dir``; returns their paths.

    Files: ``muscle_sheet.png`` (the muscle sheet), ``muscle_pcsa_editor.png`` (motor units with the
    Fig. 2 / Fig. 6 plots), ``muscle_force.png`` (live force plots) and ``muscle_editor.png`` (whole
    editor, PCSA tab).
    """
    from vm_studio.gui.document import MuscleDocument
    from vm_studio.gui.muscle_editor import MuscleEditor

    app = QApplication.instance() or QApplication(sys.argv[:1])
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    document = MuscleDocument.open(muscle_db_path or DATABASES / "human_arm.yaml")
    editor = MuscleEditor(document)
    editor.setWindowTitle("VM Studio - muscles")
    editor.resize(1500, 1000)
    editor.show()
    row = 0
    if muscle_name is not None:
        try:
            row = document.db.muscle_index(muscle_name)
        except KeyError:
            row = 0
    editor.select_muscle(row)
    editor.splitter.setSizes([360, 640])
    editor.pcsa_editor.splitter.setSizes([300, 340])
    editor.tabs.setCurrentWidget(editor.pcsa_editor)
    for c in range(editor.table_model.columnCount()):
        editor.table.resizeColumnToContents(c)
    _settle(app)
    paths: list[Path] = []

    def grab(widget, name: str) -> None:
        path = out / name
        if not widget.grab().save(str(path), "PNG"):
            raise OSError(f"could not write {path}")
        paths.append(path)

    grab(editor.table, "muscle_sheet.png")
    grab(editor.pcsa_editor, "muscle_pcsa_editor.png")
    grab(editor, "muscle_editor.png")
    editor.tabs.setCurrentWidget(editor.force_plots)
    editor.force_plots.compute_now()
    editor.force_plots.runner.wait(60000)
    for _ in range(100):
        if editor.force_plots.last_result is not None or editor.force_plots.last_error is not None:
            break
        _settle(app, 50)
    _settle(app)
    grab(editor.force_plots, "muscle_force.png")
    editor.close()
    return paths


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    out = args[0] if args else "screenshots"
    for path in save_muscle_screenshots(out):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
