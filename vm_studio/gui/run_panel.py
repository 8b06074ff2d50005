"""The run panel of the muscle editor: simulate the selected muscle with the user's input traces.

Left, the inputs: activation, path length and (FES recruitment) stimulus traces
(:class:`~vm_studio.gui.trace_editor.TraceEditor`), the duration and step, the integration scheme and
the input interpolation. Right, the results: tendon force (N, and F0 on the right axis), fascicle length
(L0) and velocity (L0/s), the chosen input, and each motor unit's Af and f_env. The muscle is what the
block export and ``vm-studio simulate`` would run: refused while it has validation errors (the messages
are shown), compiled by :func:`vm_studio.model.compile.compile_muscle` and simulated by
:class:`vm_studio.core.MuscleBlock` off the GUI thread, with a progress bar and Cancel. Every plot exports
as CSV, PNG and SVG; "Export traces…" writes every trace of the run in one CSV (units in the header).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QFileDialog,
    QFormLayout,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QProgressBar,
    QPushButton,
    QScrollArea,
    QSplitter,
    QVBoxLayout,
    QWidget,
)

from vm_studio.gui.plot_exports import add_svg_button
from vm_studio.gui.plot_panel import ElidedLabel, PlotPanel
from vm_studio.gui.trace_editor import TraceEditor
from vm_studio.gui.worker import LatestJobRunner
from vm_studio.model import run_traces as rt

SCHEMES = {
    "auto": "auto (error controlled)",
    "ros2": "ros2",
    "ros2_resolved": "ros2_resolved",
    "sdirk2": "sdirk2",
}
INTERPOLATIONS = {"linear": "linear between samples", "hold": "hold each sample (FMI)"}
#: Tops of the Af axis (Af <= 1) and of the f_env axis (relative to its largest value): room for the
#: legend above the curves.
AF_AXIS_TOP = 1.35
F_ENV_HEADROOM = 1.6
INPUT_CHOICES = {"activation": "activation", "path_length_m": "path length", "stimulus_pps": "stimulus"}


def ask_traces_path(parent: QWidget | None, suggestion: str) -> str | None:
    """Where to write the traces CSV, or None (tests monkeypatch this)."""
    path, _ = QFileDialog.getSaveFileName(parent, "Export the run's traces", suggestion, "CSV (*.csv)")
    return path or None


def reference_path_m(muscle: Any) -> float:
    """The path length (m) at which the fascicles are near L0 when the tendon carries F0."""
    path_cm = muscle.l0_cm + muscle.l0t_cm
    if muscle.path_lmax_cm > 0:
        path_cm = min(path_cm, muscle.path_lmax_cm)
    return round(path_cm / 100.0, 6)


class RunPanel(QWidget):
    """Run the selected muscle with typed or loaded traces and show every output.

    Signals
    -------
    status_message(str)
        Refusals and run summaries for the status bar.
    run_finished(object)
        The :class:`~vm_studio.model.run_traces.RunOutcome` after it was drawn (or a cancelled one).
    """

    status_message = Signal(str)
    run_finished = Signal(object)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._document: Any = None
        self._row: int | None = None
        self._path_edited = False
        self.last_outcome: rt.RunOutcome | None = None
        self._pending_request: rt.RunRequest | None = None
        self._inputs_of_last_run: rt.RunRequest | None = None
        self.last_message = ""
        self.progress = rt.RunProgress()

        self.muscle_label = ElidedLabel("Select a muscle")
        self.activation_editor = TraceEditor(
            rt.ACTIVATION, rt.shape("step", before=0.0, after=1.0, at_s=0.1), self._preview_times
        )
        self.path_editor = TraceEditor(rt.PATH_LENGTH, rt.constant(0.1), self._preview_times)
        self.stimulus_editor = TraceEditor(rt.STIMULUS, rt.constant(40.0), self._preview_times)
        self.editors = (self.activation_editor, self.path_editor, self.stimulus_editor)
        for editor in self.editors:
            editor.changed.connect(lambda _s, e=editor: self._on_trace_changed(e))
            editor.refused.connect(self._refuse)
        self.duration_spin = QDoubleSpinBox(
            decimals=3, minimum=0.001, maximum=10000.0, value=1.0, suffix=" s"
        )
        self.dt_spin = QDoubleSpinBox(decimals=6, minimum=1e-6, maximum=1e-2, value=1e-3, suffix=" s")
        self.dt_spin.setSingleStep(1e-4)
        for spin in (self.duration_spin, self.dt_spin):
            spin.setKeyboardTracking(False)
            spin.valueChanged.connect(lambda _v: self.draw_input())
        self.scheme_combo = QComboBox()
        for key, label in SCHEMES.items():
            self.scheme_combo.addItem(label, key)
        self.interpolation_combo = QComboBox()
        for key, label in INTERPOLATIONS.items():
            self.interpolation_combo.addItem(label, key)
        self.run_button = QPushButton("Run")
        self.run_button.setToolTip("Simulate the selected muscle with these inputs")
        self.run_button.clicked.connect(lambda: self.run())
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setEnabled(False)
        self.cancel_button.clicked.connect(self.cancel)
        self.export_button = QPushButton("Export traces…")
        self.export_button.setToolTip("Every trace of the last run in one CSV file (units in the header)")
        self.export_button.setEnabled(False)
        self.export_button.clicked.connect(lambda: self.export_traces())
        self.progress_bar = QProgressBar(minimum=0, maximum=1000, textVisible=False)
        self.progress_bar.setMaximumHeight(8)
        self.progress_bar.setVisible(False)
        self.message_label = QLabel("")
        self.message_label.setWordWrap(True)

        self.input_combo = QComboBox()
        for key, label in INPUT_CHOICES.items():
            self.input_combo.addItem(label, key)
        self.input_combo.setToolTip("Which input the plot shows (before a run: the traces as entered)")
        self.input_combo.currentIndexChanged.connect(lambda _i: self._on_input_choice())
        form = QFormLayout()
        form.setContentsMargins(0, 0, 0, 0)
        form.addRow("Duration", self.duration_spin)
        form.addRow("Step dt", self.dt_spin)
        form.addRow("Scheme", self.scheme_combo)
        form.addRow("Inputs", self.interpolation_combo)
        form.addRow("Plot input", self.input_combo)
        buttons = QHBoxLayout()
        buttons.setContentsMargins(2, 0, 2, 0)
        buttons.addWidget(self.run_button)
        buttons.addWidget(self.cancel_button)
        inputs = QWidget()
        column = QVBoxLayout(inputs)
        column.setContentsMargins(2, 2, 2, 2)
        column.setSpacing(4)
        for editor in self.editors:
            column.addWidget(editor)
        column.addLayout(form)
        column.addStretch(1)
        scroll = QScrollArea()
        scroll.setWidget(inputs)
        scroll.setWidgetResizable(True)
        scroll.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        # Run, Cancel and the messages stay in view above and below the scrolling inputs
        left = QWidget()
        left.setMinimumWidth(240)
        left_layout = QVBoxLayout(left)
        left_layout.setContentsMargins(0, 0, 0, 0)
        left_layout.setSpacing(3)
        left_layout.addWidget(self.muscle_label)
        left_layout.addLayout(buttons)
        left_layout.addWidget(self.progress_bar)
        left_layout.addWidget(scroll, 1)
        left_layout.addWidget(self.export_button)
        left_layout.addWidget(self.message_label)

        self.force_plot = PlotPanel("Tendon force", "time", "s", "force", "N")
        self.length_plot = PlotPanel("Fascicle length", "time", "s", "length", "L0")
        self.velocity_plot = PlotPanel("Fascicle velocity (> 0 lengthening)", "time", "s", "velocity", "L0/s")
        self.input_plot = PlotPanel("Input", "time", "s", "activation", "")
        self.af_plot = PlotPanel("Af per unit", "time", "s", "Af", "")
        self.fenv_plot = PlotPanel("f_env per unit", "time", "s", "f_env", "f0.5")
        self.plots = [
            self.force_plot,
            self.length_plot,
            self.velocity_plot,
            self.input_plot,
            self.af_plot,
            self.fenv_plot,
        ]
        for plot in self.plots:
            plot.setMinimumSize(180, 100)
            plot.plot_item.setDownsampling(auto=True, mode="peak")
            plot.plot_item.setClipToView(True)
            add_svg_button(plot)
        for plot in (self.af_plot, self.fenv_plot):
            plot.place_legend("top-left")  # units are recruited after t = 0: the top left stays free
            plot.set_legend_columns(2)
        grid_widget = QWidget()
        grid = QGridLayout(grid_widget)
        grid.setContentsMargins(0, 0, 0, 0)
        grid.setSpacing(6)
        for n, plot in enumerate(self.plots):
            grid.addWidget(plot, n // 3, n % 3)
        self.splitter = QSplitter(Qt.Orientation.Horizontal)
        self.splitter.addWidget(left)
        self.splitter.addWidget(grid_widget)
        self.splitter.setStretchFactor(0, 0)
        self.splitter.setStretchFactor(1, 1)
        self.splitter.setSizes([260, 1000])
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self.splitter)

        self.runner = LatestJobRunner(self)
        self.runner.finished.connect(self._on_finished)
        self.runner.failed.connect(self._on_failed)
        self._progress_timer = QTimer(self, interval=100)
        self._progress_timer.timeout.connect(self._show_progress)
        self._update_mode()
        self.draw_input()

    # -- target ----------------------------------------------------------------------------------------
    def set_muscle(self, document: Any, row: int | None) -> None:
        """Run muscle ``row`` of ``document`` from now on; the last results stay until the next run."""
        self._document = document
        changed = row != self._row
        self._row = row
        muscle = self.muscle()
        if muscle is None:
            self.muscle_label.set_full_text("Select a muscle to run")
        else:
            if changed and not self._path_edited:
                self.path_editor.set_spec(rt.constant(reference_path_m(muscle)))
                self._path_edited = False
            self._show_muscle_label()
        self._update_mode()

    def muscle(self) -> Any:
        db = self._document.db if self._document is not None else None
        if db is None or self._row is None or not 0 <= self._row < len(db.muscles):
            return None
        return db.muscles[self._row]

    def is_fes(self) -> bool:
        db = self._document.db if self._document is not None else None
        return db is not None and db.recruitment_mode == "fes"

    def _show_muscle_label(self) -> None:
        muscle = self.muscle()
        if muscle is None:
            return
        text = f"Run {muscle.name}"
        tip = ""
        try:
            from vm_studio.model.compile import compile_muscle

            params = compile_muscle(self._document.db, self._row)
            low, high = params.path_length_range_m
            text += f" (F0 {params.f0_n:.4g} N)"
            tip = f"Path length accepted: {low:.4g} … {high:.4g} m"
        except Exception:  # an invalid muscle: Run says why
            pass
        self.muscle_label.set_full_text(text, tip)

    def _update_mode(self) -> None:
        fes = self.is_fes()
        self.stimulus_editor.setVisible(fes)
        view = self.input_combo.view()
        index = self.input_combo.findData("stimulus_pps")
        view.setRowHidden(index, not fes)
        if not fes and self.input_combo.currentData() == "stimulus_pps":
            self.input_combo.setCurrentIndex(0)

    # -- inputs ----------------------------------------------------------------------------------------
    def request(self) -> rt.RunRequest:
        """The run the panel would start now."""
        return rt.RunRequest(
            duration_s=self.duration_spin.value(),
            dt_s=self.dt_spin.value(),
            scheme=self.scheme_combo.currentData(),
            interpolation=self.interpolation_combo.currentData(),
            activation=self.activation_editor.spec,
            path_length=self.path_editor.spec,
            stimulus=self.stimulus_editor.spec if self.is_fes() else None,
        )

    def _preview_times(self) -> np.ndarray:
        """A grid over the run for checking and drawing the traces (at most ~20,000 samples)."""
        duration = self.duration_spin.value()
        n = int(min(max(duration / self.dt_spin.value(), 1), 20_000))
        return np.linspace(0.0, duration, n + 1)

    def _on_trace_changed(self, editor: TraceEditor) -> None:
        if editor is self.path_editor:
            self._path_edited = True
        self.message_label.setText("")
        self.draw_input()

    def _on_input_choice(self) -> None:
        if self.last_outcome is not None and self._inputs_of_last_run == self.request():
            self._draw_run_input(self.last_outcome)
        else:
            self.draw_input()

    def draw_input(self) -> None:
        """Show the chosen input: the last run's samples, or the traces as entered before a run."""
        key = self.input_combo.currentData()
        quantity = {
            "activation": rt.ACTIVATION,
            "path_length_m": rt.PATH_LENGTH,
            "stimulus_pps": rt.STIMULUS,
        }[key]
        editor = {"activation": self.activation_editor, "path_length_m": self.path_editor}.get(
            key, self.stimulus_editor
        )
        self.input_plot.clear()
        self.input_plot.plot_item.setLabel("left", quantity.label, units=quantity.unit or None)
        t = self._preview_times()
        self._single(self.input_plot, t, editor.spec.evaluate(t), f"{quantity.label} (entered)", 7)
        self.input_plot.set_title(f"Input: {quantity.label}", editor.spec.describe(quantity.unit))

    # -- running ---------------------------------------------------------------------------------------
    def run(self) -> bool:
        """Check the muscle and the traces, then start the run (False, with a message, if refused)."""
        if self.runner.is_busy():
            return False
        muscle = self.muscle()
        if muscle is None:
            return self._refuse("Select a muscle to run")
        from vm_studio.model import validation
        from vm_studio.model.compile import compile_muscle

        errors = validation.muscle_errors_for(self._document.db, self._row)
        if errors:
            listed = "; ".join(e.message for e in errors[:3])
            more = f" (and {len(errors) - 3} more)" if len(errors) > 3 else ""
            return self._refuse(f"{muscle.name} cannot be run until its errors are fixed: {listed}{more}")
        try:
            params = compile_muscle(self._document.db, self._row)
        except Exception as exc:  # a compile refusal is shown, never raised into Qt
            return self._refuse(f"{muscle.name} cannot be run: {exc!s}")
        request = self.request()
        try:
            request.signals(request.times(), params.path_length_range_m)
        except ValueError as exc:
            return self._refuse(str(exc))
        self.progress = rt.RunProgress()
        self._pending_request = request
        self.runner.submit(rt.run_muscle, params, request, self.progress)
        self._set_running(True)
        return True

    def cancel(self) -> None:
        """Stop the running simulation at its next piece; the plots keep the previous run."""
        self.progress.cancel_requested = True

    def _set_running(self, running: bool) -> None:
        self.run_button.setEnabled(not running)
        self.cancel_button.setEnabled(running)
        self.progress_bar.setValue(0)
        self.progress_bar.setVisible(running)
        if running:
            self.message_label.setStyleSheet("")
            self.message_label.setText("running…")
            self._progress_timer.start()
        else:
            self._progress_timer.stop()

    def _show_progress(self) -> None:
        self.progress_bar.setValue(int(1000 * self.progress.fraction))

    def _on_failed(self, message: str) -> None:
        self._set_running(False)
        first = message.strip().splitlines()[0] if message.strip() else "the run failed"
        self._refuse(f"The run failed: {first}")

    def _on_finished(self, outcome: rt.RunOutcome) -> None:
        self._set_running(False)
        if outcome.cancelled_at_s is not None:
            self._say(f"Run cancelled at t = {outcome.cancelled_at_s:.4g} s; the plots show the previous run")
            self.run_finished.emit(outcome)
            return
        self.last_outcome = outcome
        self._inputs_of_last_run = self._pending_request
        self.export_button.setEnabled(True)
        self.draw_outcome(outcome)
        self._say(
            f"{outcome.muscle}: {outcome.time_s[-1]:.4g} s in {outcome.elapsed_s:.2g} s "
            f"(scheme {outcome.scheme}, inputs {outcome.interpolation}); peak force "
            f"{float(np.max(outcome.force_n)):.4g} N"
        )
        self.run_finished.emit(outcome)

    # -- drawing ---------------------------------------------------------------------------------------
    def draw_outcome(self, outcome: rt.RunOutcome) -> None:
        t = outcome.time_s
        name = outcome.muscle
        for plot in self.plots:
            plot.clear()
        tip = f"{name}: {t[-1]:.4g} s, scheme {outcome.scheme}, inputs {outcome.interpolation}"
        for plot in self.plots:
            plot.set_title(plot.title, tip)
        self._single(self.force_plot, t, outcome.force_n, "force", 0)
        right = self.force_plot.plot_item.getAxis("right")
        self.force_plot.plot_item.showAxis("right")
        right.setLabel("force", units="F0")
        right.setScale(1.0 / outcome.f0_n if outcome.f0_n > 0 else 1.0)
        self._single(self.length_plot, t, outcome.fascicle_length_l0, "fascicle length", 2)
        self._single(self.velocity_plot, t, outcome.fascicle_velocity_l0_per_s, "fascicle velocity", 3)
        self._draw_units(self.af_plot, t, outcome.af, outcome.unit_labels)
        self._draw_units(self.fenv_plot, t, outcome.f_env, outcome.unit_labels)
        # headroom above the curves for the legend (Af <= 1; f_env up to its largest value)
        self.af_plot.plot_item.setYRange(0.0, AF_AXIS_TOP, padding=0.02)
        top = float(np.max(outcome.f_env)) if outcome.f_env.size else 1.0
        self.fenv_plot.plot_item.setYRange(0.0, max(top, 0.1) * F_ENV_HEADROOM, padding=0.02)
        self._draw_run_input(outcome)

    def _draw_run_input(self, outcome: rt.RunOutcome) -> None:
        """The chosen input as the block used it (activation and stimulus after saturation)."""
        key = self.input_combo.currentData()
        used = {"activation": outcome.activation, "path_length_m": outcome.path_length_m}.get(
            key, outcome.stimulus_pps
        )
        if used is None:
            self.draw_input()
            return
        self.input_plot.clear()
        self._single(self.input_plot, outcome.time_s, used, f"{INPUT_CHOICES[key]} (run)", 0)
        self.input_plot.set_title(f"Input: {INPUT_CHOICES[key]}", "as the block used it")

    @staticmethod
    def _single(plot: PlotPanel, x: np.ndarray, y: np.ndarray, name: str, color: int) -> None:
        """One named curve (named in the CSV export) without a legend entry: the axis says what it is."""
        item = plot.add_curve(x, y, name, color)
        if plot.legend is not None:
            plot.legend.removeItem(item)
        plot.update_legend_place()

    @staticmethod
    def _draw_units(plot: PlotPanel, t: np.ndarray, values: np.ndarray, labels: list[str]) -> None:
        """One curve per unit, coloured by fibre type; the legend names each type once."""
        types = list(dict.fromkeys(label.rstrip("0123456789") for label in labels))
        counts = {name: sum(1 for x in labels if x.rstrip("0123456789") == name) for name in types}
        for k, label in enumerate(labels):
            type_name = label.rstrip("0123456789")
            item = plot.add_curve(t, values[:, k], label, types.index(type_name))
            if plot.legend is None:
                continue
            plot.legend.removeItem(item)
            if label == f"{type_name}1":
                plot.legend.addItem(item, f"{type_name} ({counts[type_name]} units)")
        plot.update_legend_place()

    # -- export ----------------------------------------------------------------------------------------
    def export_traces(self, path: str | Path | None = None) -> bool:
        """Write the last run's traces (CSV, units in the header); asks for the file when ``path`` is None."""
        if self.last_outcome is None:
            return self._refuse("Run first: there are no traces to export")
        if path is None:
            path = ask_traces_path(self, f"{self.last_outcome.muscle}_run.csv")
            if not path:
                return False
        try:
            self.last_outcome.write_csv(path)
        except OSError as exc:
            return self._refuse(f"Could not write {path}: {exc.strerror or exc}")
        self._say(f"Wrote the traces to {path}")
        return True

    # -- messages --------------------------------------------------------------------------------------
    def _refuse(self, message: str) -> bool:
        self.last_message = message
        self.message_label.setStyleSheet("color: #b00020")
        self.message_label.setText(message)
        self.status_message.emit(message)
        return False

    def _say(self, message: str) -> None:
        self.last_message = message
        self.message_label.setStyleSheet("color: #444")
        self.message_label.setText(message)
        self.status_message.emit(message)


__all__ = ["RunPanel", "ask_traces_path", "reference_path_m"]
