"""Screenshots of the main window at the README's two window sizes (1600 × 1000 and 1024 × 700).

For each size: the fibre-type editor (first level and its curves), its protocol lab (a force-length
experiment), the muscle editor (motor units) and the run panel after a run. Called by
``python -m vm_studio.gui.screenshot OUT_DIR`` (under a real display, e.g. ``xvfb-run -a``);
``python -m vm_studio.gui.editor_screenshots OUT_DIR`` runs it alone.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from PySide6.QtCore import QSettings
from PySide6.QtWidgets import QApplication, QWidget

SIZES = ((1600, 1000), (1024, 700))
VIEWS = ("fiber_editor", "protocol_lab", "muscle_editor", "run_panel")


def screenshot_names() -> list[str]:
    """The files :func:`take_size_screenshots` writes."""
    return [f"{view}_{w}x{h}.png" for w, h in SIZES for view in VIEWS]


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


def _demo_run(panel) -> None:
    """A contraction with a stretch: activation ramp, path sine about the reference length."""
    from vm_studio.model import run_traces as rt

    base = panel.path_editor.spec.param("value")
    panel.activation_editor.set_spec(rt.shape("ramp", start_value=0.0, end_value=0.7, start_s=0.1, end_s=0.5))
    panel.path_editor.set_spec(
        rt.shape("sine", offset=base, amplitude=round(base * 0.03, 5), frequency_hz=2.0, phase_deg=0.0)
    )
    panel.duration_spin.setValue(1.5)


def take_size_screenshots(out_dir: str | Path, muscle: str = "brachialis") -> list[Path]:
    """Open the main window on the shipped databases and save :func:`screenshot_names` into ``out_dir``."""
    from vm_studio.gui.app import application
    from vm_studio.gui.main_window import MainWindow

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    app = application()
    # the window's settings (recent files, geometry) go to a scratch file, never into ``out_dir``
    scratch = tempfile.TemporaryDirectory(prefix="vm-studio-screenshots-")
    settings = QSettings(str(Path(scratch.name) / "settings.ini"), QSettings.Format.IniFormat)
    window = MainWindow(settings=settings)
    window.ask_unsaved = lambda _docs: "discard"
    window.open_initial()
    window.show()
    fiber = window.fiber_editor
    muscles = window.muscle_editor
    saved: list[Path] = []
    run_panel = muscles.run_panel
    muscles.select_muscle(muscles.document.db.muscle_index(muscle))
    _demo_run(run_panel)
    for width, height in SIZES:
        window.resize(width, height)
        suffix = f"{width}x{height}"
        _settle(app, 0.4)

        window.tabs.setCurrentWidget(fiber)
        fiber.sheets.setCurrentIndex(0)
        fiber.select_types([])
        fiber.lower_tabs.setCurrentWidget(fiber.curves)
        fiber.splitter.setSizes([int(height * 0.35), int(height * 0.65)])
        _settle(app, 0.2)
        fiber.curves.redraw()
        fiber.curves.runner.wait(30000)
        _settle(app, 0.5)
        saved.append(_save(window, out / f"fiber_editor_{suffix}.png"))

        fiber.lower_tabs.setCurrentWidget(fiber.lab)
        fiber.lab.set_experiment("force_length")
        fiber.lab.compute_now()
        fiber.lab.runner.wait(60000)
        _settle(app, 0.5)
        saved.append(_save(window, out / f"protocol_lab_{suffix}.png"))
        fiber.lower_tabs.setCurrentWidget(fiber.curves)

        window.tabs.setCurrentWidget(muscles)
        muscles.tabs.setCurrentWidget(muscles.pcsa_editor)
        muscles.splitter.setSizes([int(height * 0.33), int(height * 0.67)])
        muscles.pcsa_editor.redraw_plots()
        _settle(app, 0.6)
        saved.append(_save(window, out / f"muscle_editor_{suffix}.png"))

        muscles.tabs.setCurrentWidget(run_panel)
        muscles.splitter.setSizes([int(height * 0.22), int(height * 0.78)])
        _settle(app, 0.2)
        run_panel.run()
        run_panel.runner.wait(120000)
        _settle(app, 0.6)
        saved.append(_save(window, out / f"run_panel_{suffix}.png"))
    window.close()
    _settle(app, 0.1)
    settings.sync()
    scratch.cleanup()
    return saved


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m vm_studio.gui.editor_screenshots OUT_DIR", file=sys.stderr)
        return 2
    take_size_screenshots(args[0])
    return 0


if __name__ == "__main__":
    sys.exit(main())
