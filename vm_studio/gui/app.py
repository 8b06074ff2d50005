"""Start the VM Studio desktop application (``vm-studio``, ``vm-studio gui [FIBER_DB] [MUSCLE_DB]``).

With no file named, the shipped human databases open: ``databases/human.yaml`` (fibre types) and
``databases/human_arm.yaml`` (muscles, linked to human.yaml).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence

os.environ.setdefault("PYQTGRAPH_QT_LIB", "PySide6")

from PySide6.QtWidgets import QApplication

from vm_studio.data import databases_dir
from vm_studio.gui.main_window import MainWindow

#: Folder of the shipped databases (package data; ``<repo>/databases`` in a checkout).
DATABASES_DIR = databases_dir()

__all__ = ["DATABASES_DIR", "MainWindow", "application", "main", "run"]


def application(argv: Sequence[str] | None = None) -> QApplication:
    """The running ``QApplication``, created if needed."""
    app = QApplication.instance()
    if app is None:
        app = QApplication(list(argv) if argv is not None else sys.argv[:1])
        app.setApplicationName("VM Studio")
        app.setOrganizationName("vm-studio")
    return app  # type: ignore[return-value]


def run(
    fiber_db_path: str | os.PathLike | None = None, muscle_db_path: str | os.PathLike | None = None
) -> int:
    """Open the main window on the given databases (or the shipped defaults) and run the event loop.

    Returns the application's exit code.
    """
    app = application()
    window = MainWindow()
    window.open_initial(fiber_db_path, muscle_db_path)
    window.show()
    return app.exec()


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m vm_studio.gui.app [FIBER_DB] [MUSCLE_DB]``."""
    args = list(sys.argv[1:] if argv is None else argv)
    fiber = args[0] if len(args) > 0 else None
    muscle = args[1] if len(args) > 1 else None
    return run(fiber, muscle)


if __name__ == "__main__":
    sys.exit(main())
