"""Live curves of the fibre-type editor (spec 1.1).

Static curves - FL, FV at L = 0.8/1.0/1.2, FPE1/FPE2 (with an Lmax control), FSE, Af against f_eff
at several L_eff - and the isolated-fibre protocol (isometric tetanus at fmin..fmax, a twitch-like
pulse, sag at constant frequency, run by the core) come from :mod:`vm_studio.gui.fiber_curve_data`
(:func:`static_curves`, :func:`run_protocol`, re-exported here). Both are computed off the GUI thread,
each through a :class:`~vm_studio.gui.worker.LatestJobRunner`, and drawn in place. Every plot is a
:class:`PlotPanel` (CSV/PNG export).

The equations are the core's (:mod:`vm_studio.core.curves`); this module only asks for and draws them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from PySide6.QtCore import Signal
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QVBoxLayout,
    QWidget,
)

from vm_studio.gui.fiber_curve_data import (
    AF_LENGTHS,
    FV_LENGTHS,
    STYLES,
    ProtocolTrace,
    StaticCurves,
    protocol_curves,
    run_protocol,
    static_curves,
    type_label,
)
from vm_studio.gui.plot_panel import BusyLabel, PlotPanel, would_be_seen
from vm_studio.gui.worker import LatestJobRunner, NextPassTimer
from vm_studio.model.fiber_samples import (
    af_curve,
    fl_curve,
    fpe1_curve,
    fpe2_curve,
    fse_curve,
    fv_curve,
    protocol_inputs,
)

PROTOCOLS = {
    "tetanus": "Isometric tetanus, fmin … fmax (solid, dashed, dotted, dash-dot)",
    "twitch": "Twitch-like pulse (fmax for 25 ms)",
    "sag": "Sag at constant frequency (f_env = 1 f0.5)",
}

SHORT_TITLES = {"tetanus": "tetanus at fmin … fmax", "twitch": "twitch-like pulse", "sag": "sag at 1 f0.5"}


def _static_job(generation: int, db: Any, shown: list[int], lmax_l0: float) -> tuple[int, StaticCurves]:
    return generation, static_curves(db, shown, lmax_l0)


def _protocol_job(
    generation: int,
    db: Any,
    shown: list[int],
    protocol: str,
    lmax_l0: float,
    superseded: Callable[[], bool] | None = None,
) -> tuple[int, str, list[ProtocolTrace]]:
    return generation, protocol, run_protocol(db, shown, protocol, lmax_l0, superseded)


class FiberCurvesPanel(QWidget):
    """The live plots for the selected fibre types (all types when none is selected).

    Every change (an edit, the selection, Lmax, the protocol) asks for new curves at the next turn of
    the event loop: the static curves and the protocol run are computed off the GUI thread on a private
    copy of the database, each in a :class:`LatestJobRunner` (a newer request supersedes an older one;
    a superseded protocol run stops early), and drawn in place. While the panel is hidden nothing is
    computed; it catches up when shown. :meth:`redraw` draws the static curves at once instead.
    """

    #: Emitted after the static curves were redrawn (for tests).
    redrawn = Signal()
    #: Emitted after a protocol result was drawn.
    protocol_drawn = Signal()

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.db: Any = None
        self.selected: list[int] = []
        self.fl_plot = PlotPanel("Force-length FL", "L", "L0", "FL", "F0")
        self.fv_plot = PlotPanel("Force-velocity FV at L = 0.8 / 1.0 / 1.2", "V", "L0/s", "FV", "F0")
        self.pe_plot = PlotPanel("Passive FPE1 (V = 0) and FPE2", "L", "L0", "F", "F0")
        self.fse_plot = PlotPanel("Series elastic FSE", "LT", "L0T", "FSE", "F0")
        self.af_plot = PlotPanel("Activation Af at L_eff = 0.8 / 1.0 / 1.2", "f_eff", "f0.5", "Af", "")
        self.protocol_plot = PlotPanel("Isolated fibre (L = 1)", "time", "s", "force", "F0")
        self.plots = [
            self.fl_plot,
            self.fv_plot,
            self.pe_plot,
            self.fse_plot,
            self.af_plot,
            self.protocol_plot,
        ]
        for plot in self.plots:
            plot.setMinimumSize(220, 140)
        # legends where the curves leave room: rising curves keep the top left free
        for plot in (self.fv_plot, self.pe_plot, self.fse_plot):
            plot.place_legend("top-left")
        self.af_plot.place_legend("bottom-right")
        self.fl_plot.place_legend("bottom-center")  # under the FL peak
        for plot in (self.fl_plot, self.fv_plot, self.af_plot, self.protocol_plot):
            plot.set_legend_columns(3)  # one entry per fibre type, short names

        self.lmax_spin = QDoubleSpinBox(decimals=3, minimum=1.0, maximum=3.0, singleStep=0.05, value=1.3)
        self.lmax_spin.setSuffix(" L0")
        self.lmax_spin.setToolTip("Fascicle Lmax (in L0) used for FPE1 and the protocol run")
        self.lmax_spin.valueChanged.connect(lambda _v: self.schedule())
        self.protocol_combo = QComboBox()
        for key, label in PROTOCOLS.items():
            self.protocol_combo.addItem(label, key)
        self.protocol_combo.currentIndexChanged.connect(lambda _i: self.schedule_protocol())
        self.busy_label = BusyLabel("simulating…")
        controls = QHBoxLayout()
        controls.setContentsMargins(2, 0, 2, 0)
        controls.addWidget(QLabel("Fascicle Lmax:"))
        controls.addWidget(self.lmax_spin)
        controls.addSpacing(16)
        controls.addWidget(QLabel("Protocol:"))
        controls.addWidget(self.protocol_combo)
        controls.addSpacing(16)
        self.showing_label = QLabel("")
        controls.addWidget(self.showing_label)
        controls.addStretch(1)
        controls.addWidget(self.busy_label)

        grid = QGridLayout()
        grid.setSpacing(6)
        for n, plot in enumerate(self.plots):
            grid.addWidget(plot, n // 3, n % 3)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addLayout(controls)
        layout.addLayout(grid, 1)

        #: Protocol runs (core simulations).
        self.runner = LatestJobRunner(self)
        self.runner.finished.connect(self._on_protocol_result)
        self.runner.failed.connect(self._protocol_failed)
        self.runner.busy.connect(lambda busy: self.busy_label.setText("simulating…" if busy else ""))
        #: The static curves.
        self.static_runner = LatestJobRunner(self)
        self.static_runner.finished.connect(self._on_static_result)
        self.static_runner.failed.connect(self._static_failed)
        self.protocol_error = ""
        self.static_error = ""
        #: Requests made so far; a result is drawn only if no newer request was made since.
        self._static_generation = 0
        self._protocol_generation = 0
        self._stale = False
        self._want_static = False
        self._timer = NextPassTimer(self)
        self._timer.timeout.connect(self.update_now)

    # -- inputs ----------------------------------------------------------------------------------------
    def set_database(self, db: Any) -> None:
        if self.db is not None:
            self.db.events.disconnect(self._on_event)
        self.db = db
        if db is not None:
            db.events.connect(self._on_event)
        self.selected = []
        self.schedule()

    def set_selected_types(self, indices: Sequence[int]) -> None:
        indices = list(indices)
        if indices != self.selected:
            self.selected = indices
            self.schedule()

    def shown_types(self) -> list[int]:
        if self.db is None:
            return []
        n = len(self.db.types)
        chosen = [i for i in self.selected if i < n]
        return chosen or list(range(n))

    def _on_event(self, _event: Any) -> None:
        self.schedule()

    def schedule(self) -> None:
        """Ask for new curves at the next pass of the event loop (the changes of one turn cost one
        request); while the panel is hidden, only note that it is out of date. Results of earlier
        requests still running are not drawn."""
        self._static_generation += 1
        self._want_static = True
        self.schedule_protocol()

    def schedule_protocol(self) -> None:
        """As :meth:`schedule`, for the protocol run only (the static curves do not depend on it)."""
        self._protocol_generation += 1
        if not would_be_seen(self):
            self._stale = True
            self._timer.stop()
            return
        self._timer.start()

    def is_updating(self) -> bool:
        """True while a request is waiting for the next pass of the event loop or a worker."""
        return self._timer.isActive() or self.static_runner.is_busy() or self.runner.is_busy()

    def is_stale(self) -> bool:
        """True while the panel is hidden and out of date (it recomputes when shown)."""
        return self._stale

    def showEvent(self, event) -> None:
        super().showEvent(event)
        if self._stale:
            self._stale = False
            self._want_static = True
            self._timer.start()

    def wait(self, timeout_ms: int = 30000) -> bool:
        """Process events until the pending curves are computed and drawn (tests, shutdown)."""
        if self._timer.isActive():
            self.update_now()
        return self.static_runner.wait(timeout_ms) and self.runner.wait(timeout_ms)

    # -- drawing ---------------------------------------------------------------------------------------
    def update_now(self) -> None:
        """Ask the workers for the static curves (if they are out of date) and the protocol run of the
        current state."""
        self._timer.stop()
        self._stale = False
        static, self._want_static = self._want_static, False
        db = self.db
        if db is None or not db.types:
            self._draw_empty()
            return
        shown = self.shown_types()
        snapshot = db.copy()
        if static:
            self._show_names(shown)
            self._static_generation += 1
            self.static_runner.submit(
                _static_job, self._static_generation, snapshot, shown, self.lmax_spin.value()
            )
        self._request_protocol(snapshot, shown)

    def redraw(self) -> None:
        """Draw the static curves now (on the calling thread) and ask the worker for the protocol run."""
        self._timer.stop()
        self._stale = False
        self._want_static = False
        db = self.db
        if db is None or not db.types:
            self._draw_empty()
            return
        shown = self.shown_types()
        self._show_names(shown)
        self._static_generation += 1
        self._draw_static(static_curves(db, shown, self.lmax_spin.value()))
        self._request_protocol(db.copy(), shown)

    def _show_names(self, shown: list[int]) -> None:
        names = [type_label(self.db, i) for i in shown]
        text = "Showing: " + (", ".join(names) if names else "no fibre types")
        if self.showing_label.text() != text:
            self.showing_label.setText(text)

    def _draw_empty(self) -> None:
        self._static_generation += 1
        self._protocol_generation += 1
        self.static_runner.cancel()
        self.runner.cancel()
        for plot in self.plots:
            plot.set_curves([])
        self.redrawn.emit()

    def _on_static_result(self, result: tuple[int, StaticCurves]) -> None:
        generation, curves = result
        if generation == self._static_generation:
            self.static_error = ""
            self._draw_static(curves)

    def _static_failed(self, message: str) -> None:
        self.static_error = message

    def _draw_static(self, curves: StaticCurves) -> None:
        self.fl_plot.set_curves(curves.fl)
        self.fv_plot.set_curves(curves.fv)
        self.pe_plot.set_curves(curves.pe)
        self.fse_plot.set_curves(curves.fse)
        self.af_plot.set_curves(curves.af)
        self.redrawn.emit()

    def current_protocol(self) -> str:
        return self.protocol_combo.currentData()

    def request_protocol(self) -> None:
        """Ask the worker for the protocol run of the current state."""
        if self.db is None or not self.db.types:
            self._protocol_generation += 1
            self.runner.cancel()
            self.protocol_plot.set_curves([])
            return
        self._request_protocol(self.db.copy(), self.shown_types())

    def _request_protocol(self, snapshot: Any, shown: list[int]) -> None:
        self._protocol_generation += 1
        self.runner.submit_cancellable(
            _protocol_job,
            self._protocol_generation,
            snapshot,
            shown,
            self.current_protocol(),
            self.lmax_spin.value(),
        )

    def _on_protocol_result(self, result: tuple[int, str, list[ProtocolTrace]]) -> None:
        generation, protocol, traces = result
        if generation != self._protocol_generation:
            return
        self.protocol_error = ""
        self.protocol_plot.set_title(
            f"Isolated fibre (L = 1): {SHORT_TITLES[protocol]}", PROTOCOLS.get(protocol, "")
        )
        self.protocol_plot.set_curves(protocol_curves(traces))
        self.protocol_drawn.emit()

    def _protocol_failed(self, message: str) -> None:
        self.protocol_error = message
        self.protocol_plot.set_curves([])
        first = message.strip().splitlines()[0] if message.strip() else "failed"
        self.protocol_plot.set_title(f"Isolated fibre ({first})", error=True)
        self.protocol_drawn.emit()


__all__ = [
    "AF_LENGTHS",
    "FV_LENGTHS",
    "PROTOCOLS",
    "SHORT_TITLES",
    "STYLES",
    "FiberCurvesPanel",
    "ProtocolTrace",
    "StaticCurves",
    "af_curve",
    "fl_curve",
    "fpe1_curve",
    "fpe2_curve",
    "fse_curve",
    "fv_curve",
    "protocol_curves",
    "protocol_inputs",
    "run_protocol",
    "static_curves",
    "type_label",
]
