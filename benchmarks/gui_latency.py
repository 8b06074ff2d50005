"""Edit -> repaint latency of the editors' live plots, on real widgets (run by hand under Xvfb).

    xvfb-run -a -s "-screen 0 1920x1200x24" python benchmarks/gui_latency.py [--repeats 30]

The main window opens on temporary copies of the shipped databases at 1600 x 1000. Each interaction is
repeated, alternating between two values so that every repetition is a real change:

- fibre-type first-level edit: fmin of type S (changes the isolated-fibre protocol run);
- fibre-type coefficient edit: omega of type S (changes the FL curve and the protocol run);
- protocol switch: the protocol combo box (tetanus, twitch, sag in turn);
- muscle edit with the motor-unit tab shown: Ur of the first muscle (Fig. 2 / Fig. 6 plots);
- muscle edit with the force tab shown: mass of the first muscle (the three force plots).

A repetition starts just before the edit is made (the model's ``setData``, as the cell delegate does,
or the combo box's ``setCurrentIndex``) and ends when the editor has nothing left to compute and every
plot that received new curves has repainted (timed at the next turn of the event loop after that
paint, so the paint is included). Between repetitions the app is left idle. Prints the median and the
95th percentile per interaction, with the machine load (``/proc/loadavg``) before and after.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

os.environ.setdefault("PYQTGRAPH_QT_LIB", "PySide6")

from PySide6.QtCore import QEvent, QObject, Qt, QTimer
from PySide6.QtWidgets import QApplication

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from vm_studio.gui.plot_panel import PlotPanel  # noqa: E402

TIMEOUT_S = 10.0


def load_average() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "unknown"


class RepaintWatch(QObject):
    """Times the first paint of each watched plot after it received new curves."""

    def __init__(self, panels: list[PlotPanel]) -> None:
        super().__init__()
        self.panels = panels
        self.updated: set[int] = set()
        self.painted: dict[int, float] = {}
        self._viewports = {}
        for n, panel in enumerate(panels):
            viewport = panel.plot_widget.viewport()
            self._viewports[viewport] = n
            viewport.installEventFilter(self)
            panel.curves_set.connect(lambda n=n: self._on_curves(n))

    def _on_curves(self, n: int) -> None:
        self.updated.add(n)
        self.painted.pop(n, None)  # newer curves: wait for their paint

    def reset(self) -> None:
        self.updated.clear()
        self.painted.clear()

    def done(self) -> bool:
        return bool(self.updated) and self.updated <= set(self.painted)

    def finish_time(self) -> float:
        return max(self.painted.values())

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:
        if event.type() == QEvent.Type.Paint:
            n = self._viewports.get(watched)
            if n is not None and n in self.updated and n not in self.painted:
                QTimer.singleShot(0, lambda n=n: self.painted.setdefault(n, time.perf_counter()))
        return False

    def close(self) -> None:
        for viewport in self._viewports:
            viewport.removeEventFilter(self)


def settle(app: QApplication, busy: Callable[[], bool], idle_s: float = 0.15) -> None:
    """Process events until nothing is computing, then idle_s more."""
    deadline = time.monotonic() + TIMEOUT_S
    while busy() and time.monotonic() < deadline:
        app.processEvents()
        time.sleep(0.002)
    end = time.monotonic() + idle_s
    while time.monotonic() < end:
        app.processEvents()
        time.sleep(0.002)


def measure(
    app: QApplication,
    name: str,
    panels: list[PlotPanel],
    edits: list[Callable[[], object]],
    repeats: int,
    busy: Callable[[], bool],
) -> list[float]:
    """Latency (ms) of ``repeats`` edits (cycling through ``edits``) until nothing is computing and
    every plot of ``panels`` that got new curves repainted."""
    watch = RepaintWatch(panels)
    times: list[float] = []
    settle(app, busy)
    for k in range(repeats):
        watch.reset()
        t0 = time.perf_counter()
        edits[k % len(edits)]()
        deadline = time.monotonic() + TIMEOUT_S
        while busy() or not watch.done():
            if time.monotonic() > deadline:
                raise SystemExit(
                    f"{name}: no repaint within {TIMEOUT_S:g} s (repetition {k + 1}; still computing: "
                    f"{busy()}, plots updated {sorted(watch.updated)}, painted {sorted(watch.painted)})"
                )
            app.processEvents()
            time.sleep(0.0005)
        times.append((watch.finish_time() - t0) * 1000.0)
        settle(app, busy)
    watch.close()
    return times


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    position = (len(ordered) - 1) * q
    low = int(position)
    high = min(low + 1, len(ordered) - 1)
    return ordered[low] + (ordered[high] - ordered[low]) * (position - low)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30)
    args = parser.parse_args(argv)

    from vm_studio.gui.app import application
    from vm_studio.gui.main_window import MainWindow

    app = application()
    folder = Path(tempfile.mkdtemp(prefix="vm_studio_latency_"))
    try:
        for name in ("human.yaml", "human_arm.yaml"):
            shutil.copy(REPO / "databases" / name, folder / name)
        window = MainWindow()
        window.open_initial(folder / "human.yaml", folder / "human_arm.yaml")
        window.resize(1600, 1000)
        window.show()
        fiber_editor, muscle_editor = window.fiber_editor, window.muscle_editor
        curves = fiber_editor.curves
        force, pcsa = muscle_editor.force_plots, muscle_editor.pcsa_editor

        def busy() -> bool:
            return curves.is_updating() or force.is_updating() or pcsa.plots_updating()

        load_before = load_average()
        results: list[tuple[str, list[float]]] = []

        # -- fibre-type editor -------------------------------------------------------------------------
        window.tabs.setCurrentWidget(fiber_editor)
        curves.protocol_combo.setCurrentIndex(0)
        curves.wait(60000)  # the first protocol run compiles the core
        fibre_plots = list(curves.plots)
        db = fiber_editor.document.db
        column = [ft["name"] for ft in db.types].index("S")

        def alternating(model, key: str) -> list[Callable[[], object]]:
            index = model.index(model.row_of(key), column)
            value = float(db.types[column][key])
            return [
                lambda: model.setData(index, repr(value * 1.1), Qt.ItemDataRole.EditRole),
                lambda: model.setData(index, repr(value), Qt.ItemDataRole.EditRole),
            ]

        fiber_editor.sheets.setCurrentIndex(0)
        edits = alternating(fiber_editor.first_level_model, "fmin_f05")
        results.append(
            (
                "fibre first-level edit (fmin)",
                measure(app, "fibre edit", fibre_plots, edits, args.repeats, busy),
            )
        )
        fiber_editor.sheets.setCurrentIndex(1)
        edits = alternating(fiber_editor.coefficient_model, "omega")
        results.append(
            (
                "fibre coefficient edit (omega)",
                measure(app, "fibre edit", fibre_plots, edits, args.repeats, busy),
            )
        )
        fiber_editor.sheets.setCurrentIndex(0)
        combo = curves.protocol_combo
        switches = [lambda k=k: combo.setCurrentIndex(k) for k in (1, 2, 0)]
        results.append(
            ("protocol switch", measure(app, "protocol switch", fibre_plots, switches, args.repeats, busy))
        )

        # -- muscle editor -----------------------------------------------------------------------------
        window.tabs.setCurrentWidget(muscle_editor)
        muscle_editor.select_muscle(0)
        muscle = muscle_editor.document.db.muscles[0]
        ur, mass = float(muscle.ur), float(muscle.mass_g)
        muscle_editor.tabs.setCurrentWidget(pcsa)
        edits = [
            lambda: muscle_editor.set_cell(0, "ur", repr(ur * 0.9)),
            lambda: muscle_editor.set_cell(0, "ur", repr(ur)),
        ]
        pcsa_plots = [pcsa.envelope_plot, pcsa.activation_plot]
        results.append(
            (
                "muscle edit (Ur), motor-unit plots",
                measure(app, "muscle edit", pcsa_plots, edits, args.repeats, busy),
            )
        )
        muscle_editor.tabs.setCurrentWidget(force)
        settle(app, busy, 0.5)
        edits = [
            lambda: muscle_editor.set_cell(0, "mass_g", repr(mass * 1.1)),
            lambda: muscle_editor.set_cell(0, "mass_g", repr(mass)),
        ]
        force_plots = [force.ramp_plot, force.time_plot, force.length_plot]
        results.append(
            (
                "muscle edit (mass), force plots",
                measure(app, "muscle edit", force_plots, edits, args.repeats, busy),
            )
        )
        load_after = load_average()

        print(f"edit -> repaint latency, {args.repeats} repetitions each, window 1600 x 1000")
        print(f"load average (1, 5, 15 min): before {load_before}, after {load_after}; {os.cpu_count()} CPUs")
        print(f"{'interaction':40s} {'median ms':>10s} {'p95 ms':>8s} {'min ms':>8s} {'max ms':>8s}")
        for name, times in results:
            print(
                f"{name:40s} {statistics.median(times):10.1f} {percentile(times, 0.95):8.1f} "
                f"{min(times):8.1f} {max(times):8.1f}"
            )
        window.ask_unsaved = lambda *_args: "discard"
        for document in (window.fiber_document, window.muscle_document):
            document.undo_stack.setClean()
        window.close()
        return 0
    finally:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
