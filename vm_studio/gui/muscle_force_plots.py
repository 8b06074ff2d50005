"""Live force of the selected muscle, computed by the core off the GUI thread.

Three plots, each a :class:`PlotPanel` (CSV / PNG export):

1. isometric force against a slow activation ramp U = 0 -> 1 at a chosen path length;
2. a tetanus at U = 1 and the twitch-like response to a short U = 1 pulse, against time;
3. steady isometric force against path length: total at U = 1, passive at U = 0 and their difference.

The muscle is compiled on the GUI thread (``vm_studio.model.compile.compile_muscle``; quick, and it reads
the database while nobody edits it); the simulations run in a :class:`LatestJobRunner`: the changes of
one turn of the event loop cost one request, a newer request supersedes an older one (a superseded run
stops between its simulations), and the curves are updated in place. While the plots are hidden nothing
is computed; they catch up when shown. Block ports are SI (spec Decision 7): path length in m, force in
N; the plots show force in N with F0 on the right axis and path length in cm.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QDoubleSpinBox,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QVBoxLayout,
    QWidget,
)

from vm_studio.gui.plot_panel import BusyLabel, Curve, PlotPanel, would_be_seen
from vm_studio.gui.worker import JobCancelledError, LatestJobRunner, NextPassTimer

DT_S = 1e-3


@dataclass
class ForceSettings:
    """What to simulate. Lengths in cm (editor units); converted to m for the core's ports."""

    path_length_cm: float
    path_lmax_cm: float
    l0_cm: float
    l0t_cm: float
    f0_n: float
    stimulus_pps: float | None = None
    ramp_duration_s: float = 2.0
    tetanus_on_s: float = 0.05
    tetanus_off_s: float = 0.55
    tetanus_end_s: float = 0.9
    twitch_pulse_s: float = 0.01
    n_lengths: int = 11
    hold_s: float = 0.35


@dataclass
class ForceResult:
    """Plot data (SI inside, cm for path length) and the settings it came from."""

    settings: ForceSettings
    ramp_activation: np.ndarray
    ramp_force_n: np.ndarray
    time_s: np.ndarray
    tetanus_force_n: np.ndarray
    twitch_force_n: np.ndarray
    path_cm: np.ndarray
    total_force_n: np.ndarray
    passive_force_n: np.ndarray
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def active_force_n(self) -> np.ndarray:
        return self.total_force_n - self.passive_force_n


def _simulate(
    params: Any,
    times_s: np.ndarray,
    activation: np.ndarray,
    path_m: np.ndarray | float,
    stimulus_pps: float | None,
    n_runs: int = 1,
) -> np.ndarray:
    """Tendon force (N) of ``n_runs`` runs of one muscle side by side, as one batch of the core
    (:class:`vm_studio.core.MuscleBatch`; each run is an independent copy of the block).

    ``activation`` and ``path_m`` are one value per time (shared) or one column per run; the result has
    one column per run. The same numbers as one :class:`~vm_studio.core.MuscleBlock` per run.
    """
    from vm_studio.core import MuscleBatch

    batch = MuscleBatch([params] * n_runs, dt=DT_S)
    stimulus = None if stimulus_pps is None else float(stimulus_pps)
    result = batch.simulate(times_s, activation, path_m, stimulus_pps=stimulus)
    return np.asarray(result.force_n, dtype=float)


def compute_force_curves(
    params: Any, settings: ForceSettings, superseded: Callable[[], bool] | None = None
) -> ForceResult:
    """Run the three protocols (called in the worker thread; pure numpy + core).

    ``superseded`` (from :meth:`LatestJobRunner.submit_cancellable`) is polled between simulations;
    once it returns True the run stops with :class:`JobCancelledError`.
    """
    s = settings
    path_m = s.path_length_cm / 100.0
    stim = s.stimulus_pps

    def check() -> None:
        if superseded is not None and superseded():
            raise JobCancelledError

    # 1. slow activation ramp 0 -> 1 at a fixed path length
    t_ramp = np.arange(0.0, s.ramp_duration_s + DT_S / 2, DT_S)
    u_ramp = t_ramp / s.ramp_duration_s
    f_ramp = _simulate(params, t_ramp, u_ramp, path_m, stim)[:, 0]
    check()

    # 2. tetanus at U = 1 and a twitch-like short pulse, side by side
    t = np.arange(0.0, s.tetanus_end_s + DT_S / 2, DT_S)
    u_tet = ((t >= s.tetanus_on_s) & (t < s.tetanus_off_s)).astype(float)
    u_twitch = ((t >= s.tetanus_on_s) & (t < s.tetanus_on_s + s.twitch_pulse_s)).astype(float)
    pair = _simulate(params, t, np.stack([u_tet, u_twitch], axis=1), path_m, stim, n_runs=2)
    f_tet, f_twitch = pair[:, 0], pair[:, 1]
    check()

    # 3. steady isometric force against path length (U = 1 held, and passive U = 0), one run per length
    shortest = s.l0t_cm * 0.95 + 0.5 * s.l0_cm
    paths = np.linspace(min(shortest, s.path_lmax_cm * 0.99), s.path_lmax_cm, s.n_lengths)
    t_hold = np.arange(0.0, s.hold_s + DT_S / 2, DT_S)
    u_hold = np.clip(t_hold / 0.05, 0.0, 1.0)
    n = len(paths)
    held_paths_m = np.tile(paths / 100.0, (len(t_hold), 1))
    u_held = np.repeat(u_hold[:, None], n, axis=1)
    total = _simulate(params, t_hold, u_held, held_paths_m, stim, n_runs=n)[-1]
    check()
    passive = _simulate(params, t_hold[:3], np.zeros((3, n)), held_paths_m[:3], stim, n_runs=n)[-1]
    return ForceResult(
        settings=s,
        ramp_activation=u_ramp,
        ramp_force_n=f_ramp,
        time_s=t,
        tetanus_force_n=f_tet,
        twitch_force_n=f_twitch,
        path_cm=paths,
        total_force_n=np.asarray(total, dtype=float),
        passive_force_n=np.asarray(passive, dtype=float),
    )


def _force_job(
    generation: int, params: Any, settings: ForceSettings, superseded: Callable[[], bool] | None = None
) -> tuple[int, ForceResult]:
    return generation, compute_force_curves(params, settings, superseded)


def _add_f0_axis(panel: PlotPanel, f0_n: float) -> None:
    """Show a right axis in units of F0 (same curves, scale 1/F0; tick labels never SI-prefixed)."""
    item = panel.plot_item
    axis = item.getAxis("right")
    if axis.labelUnits != "F0":
        item.showAxis("right")
        axis.setLabel("force", units="F0")
    axis.setScale(1.0 / f0_n if f0_n and math.isfinite(f0_n) and f0_n > 0 else 1.0)


class MuscleForcePlots(QWidget):
    """Force plots of one muscle, recomputed (debounced, off-thread) whenever it changes.

    Signals
    -------
    status_message(str)
        Problems (muscle cannot be compiled, simulation failed) and "computing…" notes.
    computed(object)
        The new :class:`ForceResult` after it was drawn.
    """

    status_message = Signal(str)
    computed = Signal(object)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._document: Any = None
        self._row: int | None = None
        self.last_result: ForceResult | None = None
        self.last_error: str | None = None
        self._stale = False
        #: Requests made so far; a result is drawn only if no newer request was made since.
        self._generation = 0
        self.runner = LatestJobRunner(self)
        self.runner.finished.connect(self._on_finished)
        self.runner.failed.connect(self._on_failed)
        self.runner.busy.connect(self._on_busy)
        self._timer = NextPassTimer(self)
        self._timer.timeout.connect(self.compute_now)

        self.auto_path = QCheckBox("auto (L0 + L0T)", checked=True)
        self.auto_path.setToolTip("Path length where the fascicles are near L0 when the tendon carries F0")
        self.path_spin = QDoubleSpinBox(
            decimals=3, minimum=0.001, maximum=10000.0, singleStep=0.5, suffix=" cm"
        )
        self.path_spin.setEnabled(False)
        self.path_spin.setKeyboardTracking(False)
        self.stim_spin = QDoubleSpinBox(decimals=1, minimum=0.0, maximum=1000.0, value=40.0, suffix=" pps")
        self.stim_spin.setToolTip(
            "Stimulus frequency of intramuscular FES (every recruited unit fires at this rate)"
        )
        self.stim_label = QLabel("FES stimulus:")
        self.busy_label = BusyLabel("computing…")
        self.note_label = QLabel("")  # why there is no plot (rare: its relayout does not matter)
        self.auto_path.toggled.connect(self._on_auto_toggled)
        self.path_spin.valueChanged.connect(lambda _v: self.schedule())
        self.stim_spin.valueChanged.connect(lambda _v: self.schedule())

        self.ramp_plot = PlotPanel("Isometric force, slow activation ramp", "activation U", "", "force", "N")
        self.time_plot = PlotPanel("Tetanus (U = 1) and twitch-like pulse", "time", "s", "force", "N")
        self.length_plot = PlotPanel("Isometric force against path length", "path length", "cm", "force", "N")
        for panel in (self.ramp_plot, self.length_plot):
            panel.place_legend("top-left")
        self.time_plot.place_legend("center-right")  # after the tetanus, beside its decay

        controls = QHBoxLayout()
        controls.addWidget(QLabel("Path length (cm):"))
        controls.addWidget(self.path_spin)
        controls.addWidget(self.auto_path)
        controls.addSpacing(12)
        controls.addWidget(self.stim_label)
        controls.addWidget(self.stim_spin)
        controls.addStretch(1)
        controls.addWidget(self.note_label)
        controls.addWidget(self.busy_label)
        grid = QGridLayout()
        grid.addWidget(self.ramp_plot, 0, 0)
        grid.addWidget(self.time_plot, 0, 1)
        grid.addWidget(self.length_plot, 0, 2)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addLayout(controls)
        layout.addLayout(grid, 1)
        self._update_stim_visibility()

    # -- target ---------------------------------------------------------------------------------------------
    def set_muscle(self, document: Any, row: int | None) -> None:
        self._document = document
        self._row = row
        self._update_stim_visibility()
        self.schedule()

    def _update_stim_visibility(self) -> None:
        db = self._document.db if self._document is not None else None
        fes = db is not None and db.recruitment_mode == "fes"
        self.stim_label.setVisible(fes)
        self.stim_spin.setVisible(fes)

    def _on_auto_toggled(self, checked: bool) -> None:
        self.path_spin.setEnabled(not checked)
        self.schedule()

    def schedule(self) -> None:
        """Ask for a recomputation at the next turn of the event loop (the changes of one turn cost one
        run; results of earlier requests still running are not drawn).

        While the plots are hidden (another tab is shown) nothing is computed; the plots are brought up
        to date when they are shown again.
        """
        self._update_stim_visibility()
        self._generation += 1
        if not would_be_seen(self):
            self._stale = True
            self._timer.stop()
            return
        self._timer.start()

    def is_updating(self) -> bool:
        """True while a request is waiting for the next pass of the event loop or the worker."""
        return self._timer.isActive() or self.runner.is_busy()

    def is_stale(self) -> bool:
        """True while the plots are hidden and out of date (they recompute when shown)."""
        return self._stale

    def showEvent(self, event) -> None:
        super().showEvent(event)
        if self._stale:
            self._stale = False
            self._timer.start()

    # -- computing ------------------------------------------------------------------------------------------
    def settings(self) -> ForceSettings | None:
        db, row = (self._document.db if self._document else None), self._row
        if db is None or row is None or not 0 <= row < len(db.muscles):
            return None
        from vm_studio.model import derived

        m = db.muscles[row]
        f0 = derived.f0_n(m, db.fiber_db)
        if self.auto_path.isChecked():
            path = min(m.l0_cm + m.l0t_cm, m.path_lmax_cm) if m.path_lmax_cm > 0 else m.l0_cm + m.l0t_cm
            self.path_spin.blockSignals(True)
            self.path_spin.setValue(path)
            self.path_spin.blockSignals(False)
        else:
            path = self.path_spin.value()
        stim = self.stim_spin.value() if db.recruitment_mode == "fes" else None
        return ForceSettings(
            path_length_cm=float(path),
            path_lmax_cm=float(m.path_lmax_cm),
            l0_cm=float(m.l0_cm),
            l0t_cm=float(m.l0t_cm),
            f0_n=float(f0),
            stimulus_pps=stim,
        )

    def compute_now(self) -> bool:
        """Compile the muscle and submit the simulations (returns False if it cannot be compiled)."""
        self._timer.stop()
        self._stale = False
        self._generation += 1
        settings = self.settings()
        if settings is None:
            self._clear()
            return False
        try:
            from vm_studio.model.compile import compile_muscle

            params = compile_muscle(self._document.db, self._row)
        except Exception as exc:  # any domain/compile refusal is shown, never raised into Qt
            self.last_error = str(exc)
            self._clear(f"No force plot: {exc}")
            return False
        self.runner.submit_cancellable(_force_job, self._generation, params, settings)
        return True

    def _on_busy(self, busy: bool) -> None:
        self.busy_label.setText("computing…" if busy else "")

    def _on_failed(self, message: str) -> None:
        self.last_error = message.splitlines()[0] if message else "simulation failed"
        self.status_message.emit(f"Force simulation failed: {self.last_error}")

    def _clear(self, note: str = "") -> None:
        self.runner.cancel()
        for panel in (self.ramp_plot, self.time_plot, self.length_plot):
            panel.set_curves([])
        if self.note_label.text() != note:
            self.note_label.setText(note)
        if note:
            self.status_message.emit(note)

    def _on_finished(self, job_result: tuple[int, ForceResult]) -> None:
        generation, result = job_result
        if generation != self._generation:
            return
        self.last_result = result
        self.last_error = None
        if self.note_label.text():
            self.note_label.setText("")
        s = result.settings
        self.ramp_plot.set_title(
            f"Isometric force, U ramp 0→1 ({s.ramp_duration_s:g} s), path {s.path_length_cm:.4g} cm"
        )
        self.ramp_plot.set_curves([Curve(result.ramp_activation, result.ramp_force_n, "force", 0)])
        self.time_plot.set_curves(
            [
                Curve(result.time_s, result.tetanus_force_n, "tetanus U = 1", 0),
                Curve(result.time_s, result.twitch_force_n, f"pulse {s.twitch_pulse_s * 1000:g} ms", 1),
            ]
        )
        self.length_plot.set_curves(
            [
                Curve(result.path_cm, result.total_force_n, "total (U = 1)", 0),
                Curve(result.path_cm, result.active_force_n, "active", 2, Qt.PenStyle.DashLine),
                Curve(result.path_cm, result.passive_force_n, "passive (U = 0)", 1),
            ]
        )
        for panel in (self.ramp_plot, self.time_plot, self.length_plot):
            _add_f0_axis(panel, s.f0_n)
        self.computed.emit(result)
