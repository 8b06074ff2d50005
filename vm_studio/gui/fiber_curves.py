"""Live curves of the fibre-type editor (spec 1.1).

Static curves - FL, FV at L = 0.8/1.0/1.2, FPE1/FPE2 (with an Lmax control), FSE, Af against f_eff
at several L_eff - are cheap numpy and are redrawn synchronously ~50 ms after the last edit. The
isolated-fibre protocol (isometric tetanus at fmin..fmax, a twitch-like pulse, sag at constant
frequency) is run by the core (:func:`vm_studio.core.fiber.simulate_fiber`) off the GUI thread through
a :class:`~vm_studio.gui.worker.LatestJobRunner`. Every plot is a :class:`PlotPanel` (CSV/PNG export).

The equations are the core's (:mod:`vm_studio.core.curves`); this module only samples and draws them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QVBoxLayout,
    QWidget,
)

from vm_studio.gui.plot_panel import PlotPanel
from vm_studio.gui.user_text import for_users
from vm_studio.gui.worker import LatestJobRunner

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


# -- protocol runs (worker thread) ---------------------------------------------------------------------
@dataclass
class ProtocolTrace:
    """One curve of a protocol run."""

    name: str
    color: int
    style: Qt.PenStyle
    time_s: np.ndarray
    force_f0: np.ndarray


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
    fiber_db: Any, type_indices: Sequence[int], protocol: str, lmax_l0: float
) -> list[ProtocolTrace]:
    """Run ``protocol`` for each listed fibre type of ``fiber_db`` (a private copy) with the core."""
    from vm_studio.core.fiber import simulate_fiber
    from vm_studio.model.compile import compile_fiber

    traces = []
    for n, index in enumerate(type_indices):
        ft = fiber_db.types[index]
        params = compile_fiber(fiber_db, index, lmax_l0)
        for k, (label, t, f_env) in enumerate(protocol_inputs(protocol, ft)):
            result = simulate_fiber(params, t, f_env, np.ones_like(t), np.zeros_like(t))
            name = ft["name"] or f"type {index + 1}"
            traces.append(ProtocolTrace(f"{name} {label}", n, STYLES[k % len(STYLES)], t, _force_of(result)))
    return traces


class FiberCurvesPanel(QWidget):
    """The live plots for the selected fibre types (all types when none is selected)."""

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
        self.protocol_combo.currentIndexChanged.connect(lambda _i: self.schedule())
        self.busy_label = QLabel("")
        self.busy_label.setStyleSheet("color: #666")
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

        self.runner = LatestJobRunner(self)
        self.runner.finished.connect(self._draw_protocol)
        self.runner.failed.connect(self._protocol_failed)
        self.runner.busy.connect(lambda busy: self.busy_label.setText("simulating…" if busy else ""))
        self.protocol_error = ""
        self._timer = QTimer(self, singleShot=True, interval=50)
        self._timer.timeout.connect(self.redraw)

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
        """Redraw ~50 ms from now (a burst of edits costs one redraw)."""
        self._timer.start()

    # -- drawing ---------------------------------------------------------------------------------------
    def redraw(self) -> None:
        """Redraw the static curves now and ask the worker for the protocol run."""
        self._timer.stop()
        for plot in self.plots[:-1]:
            plot.clear()
        db = self.db
        if db is None:
            self.protocol_plot.clear()
            self.redrawn.emit()
            return
        shown = self.shown_types()
        names = [db.types[i]["name"] or f"type {i + 1}" for i in shown]
        self.showing_label.setText("Showing: " + (", ".join(names) if names else "no fibre types"))
        L = np.linspace(0.4, 1.8, 281)
        with np.errstate(all="ignore"):
            self._draw_static(db, shown, names, L)
        self.redrawn.emit()
        self.request_protocol()

    def _draw_static(self, db: Any, shown: list[int], names: list[str], L: np.ndarray) -> None:
        for n, i in enumerate(shown):
            ft = db.types[i]
            name = names[n]
            try:
                self.fl_plot.add_curve(L, fl_curve(L, ft), name, n)
                vmax = float(ft["vmax_l0_per_s"])
                if vmax < 0:
                    V = np.linspace(vmax, -0.5 * vmax, 241)
                    for length, style in FV_LENGTHS:
                        item = self.fv_plot.add_curve(
                            V, fv_curve(V, length, ft), f"{name} L={length:g}", n, style
                        )
                        self._legend_once(self.fv_plot, item, name, length == 1.0)
                f = np.linspace(0.0, 3.0, 241)
                for length, style in AF_LENGTHS:
                    item = self.af_plot.add_curve(
                        f, af_curve(f, length, ft), f"{name} L_eff={length:g}", n, style
                    )
                    self._legend_once(self.af_plot, item, name, length == 1.0)
            except (ValueError, ZeroDivisionError, FloatingPointError, OverflowError):
                continue  # invalid coefficients: validation colours the cells; skip this type's curves
        g = db.globals
        lmax = self.lmax_spin.value()
        try:
            L_pe = np.linspace(0.5, 1.8, 261)  # FPE2 dives steeply below 0.5 L0 and would hide FPE1
            self.pe_plot.add_curve(L_pe, fpe1_curve(L_pe, lmax, g), f"FPE1 (Lmax={lmax:g})", 7)
            self.pe_plot.add_curve(L_pe, fpe2_curve(L_pe, g), "FPE2", 1, Qt.PenStyle.DashLine)
            LT = np.linspace(0.94, 1.04, 201)
            self.fse_plot.add_curve(LT, fse_curve(LT, g), "FSE", 7)
        except (ValueError, ZeroDivisionError, FloatingPointError, OverflowError):
            pass

    @staticmethod
    def _legend_once(plot: PlotPanel, item: Any, label: str, keep: bool) -> None:
        """One legend entry per fibre type (the solid L = 1 curve); the curve keeps its full name for CSV."""
        if plot.legend is None:
            return
        plot.legend.removeItem(item)
        if keep:
            plot.legend.addItem(item, label)

    def current_protocol(self) -> str:
        return self.protocol_combo.currentData()

    def request_protocol(self) -> None:
        if self.db is None or not self.db.types:
            self.protocol_plot.clear()
            return
        self.runner.submit(
            run_protocol, self.db.copy(), self.shown_types(), self.current_protocol(), self.lmax_spin.value()
        )

    def _draw_protocol(self, traces: list[ProtocolTrace]) -> None:
        self.protocol_error = ""
        self.protocol_plot.clear()
        self.protocol_plot.set_title(
            f"Isolated fibre (L = 1): {SHORT_TITLES[self.current_protocol()]}",
            PROTOCOLS.get(self.current_protocol(), ""),
        )
        seen: set[int] = set()
        for trace in traces:
            item = self.protocol_plot.add_curve(
                trace.time_s, trace.force_f0, trace.name, trace.color, trace.style
            )
            self._legend_once(
                self.protocol_plot,
                item,
                trace.name.rsplit(" ", 2)[0]
                if self.current_protocol() == "tetanus"
                else trace.name.split(" ")[0],
                trace.color not in seen,
            )
            seen.add(trace.color)
        self.protocol_drawn.emit()

    def _protocol_failed(self, message: str) -> None:
        self.protocol_error = message
        self.protocol_plot.clear()
        first = message.strip().splitlines()[0] if message.strip() else "failed"
        self.protocol_plot.set_title(f"Isolated fibre ({for_users(first)})", error=True)
        self.protocol_drawn.emit()
