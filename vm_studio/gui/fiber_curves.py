"""Live curves of the fibre-type editor (spec 1.1).

Static curves - FL, FV at L = 0.8/1.0/1.2, FPE1/FPE2 (with an Lmax control), FSE, Af against f_eff
at several L_eff - are sampled with numpy (:func:`static_curves`); the isolated-fibre protocol
(isometric tetanus at fmin..fmax, a twitch-like pulse, sag at constant frequency) is run by the core
(:func:`vm_studio.core.fiber.simulate_fiber`). Both are computed off the GUI thread, each through a
:class:`~vm_studio.gui.worker.LatestJobRunner`, and drawn in place. Every plot is a :class:`PlotPanel`
(CSV/PNG export).

The equations are the core's (:mod:`vm_studio.core.curves`); this module only samples and draws them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QVBoxLayout,
    QWidget,
)

from vm_studio.gui.plot_panel import NEUTRAL, BusyLabel, Curve, PlotPanel, would_be_seen
from vm_studio.gui.user_text import for_users
from vm_studio.gui.worker import JobCancelledError, LatestJobRunner, NextPassTimer

#: Lengths (L0) at which FV is drawn, with their line styles.
FV_LENGTHS = ((0.8, Qt.PenStyle.DashLine), (1.0, Qt.PenStyle.SolidLine), (1.2, Qt.PenStyle.DotLine))
#: Effective lengths (L0) at which Af is drawn.
AF_LENGTHS = FV_LENGTHS
STYLES = (Qt.PenStyle.SolidLine, Qt.PenStyle.DashLine, Qt.PenStyle.DotLine, Qt.PenStyle.DashDotLine)

PROTOCOLS = {
    "tetanus": "Isometric tetanus, fmin … fmax (solid, dashed, dotted, dash-dot)",
    "twitch": "Twitch-like pulse (fmax for 25 ms)",
    "sag": "Sag at constant frequency (f_env = 1 f0.5)",
}

SHORT_TITLES = {"tetanus": "tetanus at fmin … fmax", "twitch": "twitch-like pulse", "sag": "sag at 1 f0.5"}


# -- the core's static curves, vectorised --------------------------------------------------------------
def _curve(name: str) -> Any:
    """``vm_studio.core.curves.<name>``, or the scalar element vectorised if curves.py is absent."""
    try:
        from vm_studio.core import curves

        return getattr(curves, name)
    except (ImportError, AttributeError):
        raise


def fl_curve(L: np.ndarray, ft: Any) -> np.ndarray:
    return np.asarray(_curve("fl")(L, ft["omega"], ft["beta"], ft["rho"]), dtype=float)


def fv_curve(V: np.ndarray, L: float, ft: Any) -> np.ndarray:
    return np.asarray(
        _curve("fv")(
            V,
            L,
            ft["vmax_l0_per_s"],
            ft["cv0"],
            ft["cv1"],
            ft["av0"],
            ft["av1"],
            ft["av2"],
            ft["bv_l0_per_s"],
        ),
        dtype=float,
    ) * np.ones_like(V)


def af_curve(f_eff: np.ndarray, l_eff: float, ft: Any) -> np.ndarray:
    return np.asarray(_curve("af")(f_eff, l_eff, ft["af"], ft["nf0"], ft["nf1"]), dtype=float) * np.ones_like(
        f_eff
    )


def fpe1_curve(L: np.ndarray, lmax_l0: float, g: dict) -> np.ndarray:
    return np.asarray(
        _curve("fpe1")(L, 0.0, lmax_l0, g["c1"], g["k1"], g["lr1"], g["viscosity_f0_s_per_l0"]), dtype=float
    ) * np.ones_like(L)


def fpe2_curve(L: np.ndarray, g: dict) -> np.ndarray:
    return np.asarray(_curve("fpe2")(L, g["c2"], g["k2"], g["lr2"]), dtype=float) * np.ones_like(L)


def fse_curve(LT: np.ndarray, g: dict) -> np.ndarray:
    return np.asarray(_curve("fse")(LT, g["ct"], g["kt"], g["lrt"]), dtype=float) * np.ones_like(LT)


# -- the static plots' curves (worker thread, or the GUI thread for an immediate redraw) ---------------
#: Sample points of the static curves.
FL_LENGTHS_L0 = (0.4, 1.8, 281)
PE_LENGTHS_L0 = (0.5, 1.8, 261)  # FPE2 dives steeply below 0.5 L0 and would hide FPE1
FSE_LENGTHS_L0T = (0.94, 1.04, 201)
AF_FREQUENCIES_F05 = (0.0, 3.0, 241)


@dataclass
class StaticCurves:
    """The curves of the five static plots for one state of the database."""

    fl: list[Curve] = field(default_factory=list)
    fv: list[Curve] = field(default_factory=list)
    pe: list[Curve] = field(default_factory=list)
    fse: list[Curve] = field(default_factory=list)
    af: list[Curve] = field(default_factory=list)


def type_label(db: Any, index: int) -> str:
    """The name shown for fibre type ``index`` (its column number when unnamed)."""
    return db.types[index]["name"] or f"type {index + 1}"


def static_curves(db: Any, shown: Sequence[int], lmax_l0: float) -> StaticCurves:
    """FL, FV, FPE1/FPE2, FSE and Af curves of the listed fibre types of ``db`` (pure numpy; reads ``db``
    only, so a private copy may be handed to a worker thread).

    One legend entry per fibre type (its solid L = 1 curve for FV and Af); every curve keeps its full
    name for the CSV export. A type whose coefficients cannot be evaluated is left out (validation
    colours its cells).
    """
    out = StaticCurves()
    L = np.linspace(*FL_LENGTHS_L0)
    f = np.linspace(*AF_FREQUENCIES_F05)
    with np.errstate(all="ignore"):
        for n, i in enumerate(shown):
            ft = db.types[i]
            name = type_label(db, i)
            try:
                fl = [Curve(L, fl_curve(L, ft), name, n)]
                fv = []
                vmax = float(ft["vmax_l0_per_s"])
                if vmax < 0:
                    V = np.linspace(vmax, -0.5 * vmax, 241)
                    for length, style in FV_LENGTHS:
                        legend = name if length == 1.0 else None
                        fv.append(Curve(V, fv_curve(V, length, ft), f"{name} L={length:g}", n, style, legend))
                af = []
                for length, style in AF_LENGTHS:
                    legend = name if length == 1.0 else None
                    af.append(Curve(f, af_curve(f, length, ft), f"{name} L_eff={length:g}", n, style, legend))
            except (ValueError, ZeroDivisionError, FloatingPointError, OverflowError):
                continue
            out.fl += fl
            out.fv += fv
            out.af += af
        g = db.globals
        try:
            L_pe = np.linspace(*PE_LENGTHS_L0)
            LT = np.linspace(*FSE_LENGTHS_L0T)
            pe = [
                Curve(L_pe, fpe1_curve(L_pe, lmax_l0, g), f"FPE1 (Lmax={lmax_l0:g})", NEUTRAL),
                Curve(L_pe, fpe2_curve(L_pe, g), "FPE2", 1, Qt.PenStyle.DashLine),
            ]
            fse = [Curve(LT, fse_curve(LT, g), "FSE", NEUTRAL)]
        except (ValueError, ZeroDivisionError, FloatingPointError, OverflowError):
            pe, fse = [], []
        out.pe, out.fse = pe, fse
    return out


# -- protocol runs (worker thread) ---------------------------------------------------------------------
@dataclass
class ProtocolTrace:
    """One curve of a protocol run."""

    name: str
    color: int
    style: Qt.PenStyle
    time_s: np.ndarray
    force_f0: np.ndarray
    type_name: str = ""


def _force_of(result: Any) -> np.ndarray:
    for key in ("force_F0", "force_f0", "force"):
        if key in result:
            return np.asarray(result[key], dtype=float)
    raise KeyError(f"simulate_fiber returned no force (keys: {', '.join(result)})")


def protocol_inputs(protocol: str, ft: Any, dt_s: float = 1e-3) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(label, times_s, f_env_f05) inputs of a protocol for one fibre type (at L = 1, V = 0)."""
    fmin, fmax = float(ft["fmin_f05"]), float(ft["fmax_f05"])
    if protocol == "tetanus":
        t = np.arange(0.0, 1.2 + dt_s / 2, dt_s)
        levels = np.unique(np.round(np.linspace(fmin, fmax, 4), 6)) if fmax > fmin else np.array([fmax])
        return [(f"{f:g} f0.5", t, np.where(t < 0.8, f, 0.0)) for f in levels]
    if protocol == "twitch":
        t = np.arange(0.0, 0.6 + dt_s / 2, dt_s)
        return [("pulse", t, np.where(t < 0.025, fmax, 0.0))]
    if protocol == "sag":
        t = np.arange(0.0, 1.5 + dt_s / 2, dt_s)
        return [("1 f0.5", t, np.ones_like(t))]
    raise ValueError(f"unknown protocol {protocol!r}")


def run_protocol(
    fiber_db: Any,
    type_indices: Sequence[int],
    protocol: str,
    lmax_l0: float,
    superseded: Callable[[], bool] | None = None,
) -> list[ProtocolTrace]:
    """Run ``protocol`` for each listed fibre type of ``fiber_db`` (a private copy) with the core.

    ``superseded`` (from :meth:`LatestJobRunner.submit_cancellable`) is polled between runs; once it
    returns True the run stops with :class:`JobCancelledError`.
    """
    from vm_studio.core.fiber import simulate_fiber
    from vm_studio.model.compile import compile_fiber

    traces = []
    for n, index in enumerate(type_indices):
        ft = fiber_db.types[index]
        params = compile_fiber(fiber_db, index, lmax_l0)
        for k, (label, t, f_env) in enumerate(protocol_inputs(protocol, ft)):
            if superseded is not None and superseded():
                raise JobCancelledError
            result = simulate_fiber(params, t, f_env, np.ones_like(t), np.zeros_like(t))
            name = type_label(fiber_db, index)
            traces.append(
                ProtocolTrace(f"{name} {label}", n, STYLES[k % len(STYLES)], t, _force_of(result), name)
            )
    return traces


def protocol_curves(traces: Sequence[ProtocolTrace]) -> list[Curve]:
    """The protocol plot's curves: one legend entry per fibre type (its first trace)."""
    seen: set[int] = set()
    curves = []
    for trace in traces:
        legend = (trace.type_name or trace.name) if trace.color not in seen else None
        seen.add(trace.color)
        curves.append(Curve(trace.time_s, trace.force_f0, trace.name, trace.color, trace.style, legend))
    return curves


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
        self.protocol_plot.set_title(f"Isolated fibre ({for_users(first)})", error=True)
        self.protocol_drawn.emit()
