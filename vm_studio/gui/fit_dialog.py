"""The editors' "Fit to data…" dialog (docs/fitting.md "In the editors").

Fits the current fibre type (fibre-type editor, isolated-fibre recordings) or the current muscle (muscle
editor, whole-muscle recordings) of the databases being edited, saved or not:

- **Recordings**: CSV files with the unit in every column name, read by the fit file's reader; each
  shows its rows, columns and time span; a bad file is refused with the reader's one-line message and
  nothing else changes.
- **Parameters**: the names fit files accept (:func:`vm_studio.study.fit_setup.fiber_candidates`,
  :func:`~vm_studio.study.fit_setup.muscle_candidates`), tied ones marked, each with a tick box and an
  editable start (the editor's value), lower and upper bound; a bad entry is refused with a message and
  the old value stays.
- **Fit** runs :func:`vm_studio.study.fit.fit_to_data` off the GUI thread on a small LocalCluster
  (workers) or a scheduler's cluster, with the evaluations, the cost, the best cost and the elapsed time;
  **Cancel** stops it and keeps the best point (``should_stop``).
- The result (:class:`~vm_studio.gui.fit_results_view.FitResultsView`); **Apply** writes the estimates
  into the editor's database as one undo step (``ApplyChanges`` for fibre types, ``ReplaceMuscle`` for a
  muscle); **Save report…** writes the CLI's output folder.

The dialog is window-modal, so the document cannot be replaced while it is open. File and folder
questions go through :attr:`FitDialog.ask_open_paths` and :attr:`FitDialog.ask_report_dir` (replaceable
callables), and ``client`` runs the fit on a given Dask client, so tests need no modal boxes or cluster.
The recordings and parameter table are :class:`~vm_studio.gui.fit_dialog_inputs.FitInputs`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QAbstractItemView,
    QDialog,
    QFileDialog,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QProgressBar,
    QPushButton,
    QSpinBox,
    QSplitter,
    QVBoxLayout,
    QWidget,
)

from vm_studio.gui.fit_dialog_inputs import PARAMETER_HEADERS, RECORDING_HEADERS, VALUE_COLUMNS, FitInputs
from vm_studio.gui.fit_results_view import FitResultsView, number, read_only_table
from vm_studio.gui.theme import severity_colour
from vm_studio.gui.worker import LatestJobRunner
from vm_studio.model import commands
from vm_studio.study import fit_setup
from vm_studio.study.fitfile import REQUIRED

#: Default number of local Dask workers (a small cluster: it starts in a few seconds).
DEFAULT_WORKERS = 2


class FitDialog(FitInputs, QDialog):
    """Fit one fibre type or muscle of ``document`` to recordings.

    Parameters
    ----------
    document
        The editor's ``FiberDocument`` (``kind`` "fiber") or ``MuscleDocument`` (``kind`` "muscle").
    target
        The fibre type's or the muscle's name.
    client
        A Dask client to run on (default: a LocalCluster of the chosen size, or the scheduler typed in).

    Signals
    -------
    fit_done(object)
        The :class:`~vm_studio.study.fit_setup.FitOutcome` of each fit (after it is shown).
    """

    fit_done = Signal(object)

    def __init__(
        self, document: Any, kind: str, target: str, parent: QWidget | None = None, client: Any = None
    ) -> None:
        super().__init__(parent)
        self.document, self.kind, self.target, self.client = document, kind, target, client
        what = "fibre type" if kind == "fiber" else "muscle"
        self.setWindowTitle(f"Fit {what} {target} to data")
        self.setWindowModality(Qt.WindowModality.WindowModal)
        self.ask_open_paths: Callable[[], list[str]] = self._qt_ask_open_paths
        self.ask_report_dir: Callable[[], str | None] = self._qt_ask_report_dir
        self.recordings: list[fit_setup.Recording] = []
        self.fit: Any = None
        self.result: Any = None
        self.started_utc = ""
        self.last_message = ""
        self.control = fit_setup.FitControl()
        self._t0 = 0.0
        self._running = False
        self._applied = False

        db = document.db
        if kind == "fiber":
            self.candidates = fit_setup.fiber_candidates(db, target)
        else:
            self.candidates = fit_setup.muscle_candidates(db, target)
        columns = ", ".join(REQUIRED[kind])
        extra = "weight optional" if kind == "fiber" else "activation and/or stimulus_pps; weight optional"
        name = document.display_name() + (" (unsaved edits included)" if document.dirty else "")
        self.header = QLabel(
            f"Estimate parameters of {what} <b>{target}</b> of {name} from "
            f"{'isolated-fibre' if kind == 'fiber' else 'whole-muscle'} recordings: CSV with the columns "
            f"<tt>{columns}</tt> ({extra})."
        )
        self.header.setWordWrap(True)

        self.recording_table = read_only_table(RECORDING_HEADERS, 3)
        self.recording_table.setMinimumHeight(96)
        self.add_button = QPushButton("Add recordings…")
        self.add_button.clicked.connect(lambda: self.add_recordings(self.ask_open_paths()))
        self.remove_button = QPushButton("Remove")
        self.remove_button.clicked.connect(self.remove_selected_recordings)
        recordings_box = QGroupBox("Recordings")
        box = QVBoxLayout(recordings_box)
        box.addWidget(self.recording_table, 1)
        row = QHBoxLayout()
        row.addWidget(self.add_button)
        row.addWidget(self.remove_button)
        row.addStretch(1)
        box.addLayout(row)

        self.parameter_table = read_only_table(PARAMETER_HEADERS, 1)
        self.parameter_table.setEditTriggers(
            QAbstractItemView.EditTrigger.DoubleClicked
            | QAbstractItemView.EditTrigger.EditKeyPressed
            | QAbstractItemView.EditTrigger.AnyKeyPressed
        )
        self._rows: list[fit_setup.Candidate | None] = []
        self._values: dict[int, list[float]] = {}
        self._fill_parameters()
        self.parameter_table.itemChanged.connect(self._on_parameter_edited)
        parameters_box = QGroupBox("Parameters to estimate (double-click a number to edit it)")
        QVBoxLayout(parameters_box).addWidget(self.parameter_table)

        self.workers_spin = QSpinBox(minimum=1, maximum=256, value=DEFAULT_WORKERS)
        self.workers_spin.setToolTip("Worker processes of the local Dask cluster started for the fit")
        self.scheduler_edit = QLineEdit()
        self.scheduler_edit.setPlaceholderText("empty: a local cluster")
        self.scheduler_edit.setToolTip("Address of a running Dask scheduler, e.g. tcp://host:8786")
        self.evaluations_spin = QSpinBox(minimum=1, maximum=100_000, value=200)
        self.evaluations_spin.setToolTip("Trial points per start (the Jacobian's are not counted)")
        self.starts_spin = QSpinBox(minimum=1, maximum=100, value=1)
        self.starts_spin.setToolTip(
            "Starts: the start values, then points of a Latin hypercube over the bounds"
        )
        self.fit_button = QPushButton("Fit")
        self.fit_button.setDefault(True)
        self.fit_button.clicked.connect(self.start_fit)
        self.cancel_button = QPushButton("Cancel fit")
        self.cancel_button.setToolTip("Stop the fit after the current evaluations; the best point is kept")
        self.cancel_button.setEnabled(False)
        self.cancel_button.clicked.connect(self.cancel_fit)
        self.progress_bar = QProgressBar()
        self.progress_bar.setRange(0, 0)
        self.progress_bar.setMaximumHeight(10)
        self.progress_bar.setTextVisible(False)
        self.progress_bar.setVisible(False)
        self.progress_label = QLabel("")
        run_box = QGroupBox("Run")
        grid = QGridLayout(run_box)
        grid.addWidget(QLabel("Workers:"), 0, 0)
        grid.addWidget(self.workers_spin, 0, 1)
        grid.addWidget(QLabel("Scheduler:"), 0, 2)
        grid.addWidget(self.scheduler_edit, 0, 3)
        grid.addWidget(QLabel("Max evaluations:"), 1, 0)
        grid.addWidget(self.evaluations_spin, 1, 1)
        grid.addWidget(QLabel("Starts:"), 1, 2)
        buttons = QHBoxLayout()
        buttons.addWidget(self.starts_spin)
        buttons.addStretch(1)
        buttons.addWidget(self.fit_button)
        buttons.addWidget(self.cancel_button)
        grid.addLayout(buttons, 1, 3)
        grid.addWidget(self.progress_bar, 2, 0, 1, 4)
        grid.addWidget(self.progress_label, 3, 0, 1, 4)
        grid.setColumnStretch(3, 1)
        self.message_label = QLabel("")
        self.message_label.setWordWrap(True)
        self.message_label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)

        left = QWidget()
        left_layout = QVBoxLayout(left)
        left_layout.setContentsMargins(0, 0, 0, 0)
        left_layout.addWidget(self.header)
        left_layout.addWidget(recordings_box, 2)
        left_layout.addWidget(parameters_box, 5)
        left_layout.addWidget(run_box)
        left_layout.addWidget(self.message_label)
        self.results = FitResultsView()
        self.splitter = QSplitter(Qt.Orientation.Horizontal)
        self.splitter.addWidget(left)
        self.splitter.addWidget(self.results)
        self.splitter.setChildrenCollapsible(False)
        self.splitter.setSizes([480, 600])

        self.apply_button = QPushButton("Apply")
        self.apply_button.setToolTip("Write the estimates into the database being edited (one undo step)")
        self.apply_button.clicked.connect(self.apply_estimates)
        self.report_button = QPushButton("Save report…")
        self.report_button.setToolTip(
            "Write report.md, estimates, plots and fitted databases to a new folder"
        )
        self.report_button.clicked.connect(lambda: self.save_report())
        self.close_button = QPushButton("Close")
        self.close_button.clicked.connect(self.reject)
        bottom = QHBoxLayout()
        bottom.addStretch(1)
        for button in (self.report_button, self.apply_button, self.close_button):
            bottom.addWidget(button)
        layout = QVBoxLayout(self)
        layout.addWidget(self.splitter, 1)
        layout.addLayout(bottom)

        self.runner = LatestJobRunner(self)
        self.runner.finished.connect(self._on_fit_finished)
        self.report_runner = LatestJobRunner(self)
        self.report_runner.finished.connect(self._on_report_written)
        self.report_runner.failed.connect(
            lambda text: self.say(f"Report not written: {text.splitlines()[0]}", True)
        )
        self._progress_timer = QTimer(self, interval=200)
        self._progress_timer.timeout.connect(self._show_progress)
        self._update_buttons()
        self.resize(1120, 740)

    # -- building ---------------------------------------------------------------------------------------
    # -- running ----------------------------------------------------------------------------------------
    def start_fit(self) -> bool:
        """Build the fit from the editor's databases as they are now and start it (False, with a message,
        if refused)."""
        if self._running:
            return False
        db = self.document.db
        fiber_db = db if self.kind == "fiber" else db.fiber_db
        try:
            self.fit = fit_setup.build_fit(
                self.kind,
                self.target,
                fiber_db,
                None if self.kind == "fiber" else db,
                self.recordings,
                self.choices(),
                fiber_db_path=fiber_db.path,
                muscle_db_path=None if self.kind == "fiber" else self.document.path,
                max_evaluations=self.evaluations_spin.value(),
            )
        except (ValueError, KeyError) as exc:
            self.say(f"Cannot fit: {str(exc).strip(chr(39))}", error=True)
            return False
        from vm_studio.study.fit_output import now

        self.started_utc = now()
        self.result, self._applied = None, False
        self.control = fit_setup.FitControl()
        scheduler = self.scheduler_edit.text().strip() or None
        options = {"client": self.client, "scheduler": scheduler, "starts": self.starts_spin.value()}
        options["workers"] = self.workers_spin.value()
        self._t0 = time.monotonic()
        self.runner.submit(fit_setup.run_fit, self.fit, self.control, **options)
        # a dialog deleted under a running fit (its window closed) stops the fit, so no thread outlives it
        self.destroyed.connect(lambda *_, control=self.control: setattr(control, "stop", True))
        self._set_running(True)
        where = (
            "the given client" if self.client else scheduler or f"{self.workers_spin.value()} local workers"
        )
        self.say(
            f"Fitting {len(self.fit.parameters)} parameter(s) to {self.fit.n_residuals} samples on {where}…"
        )
        return True

    def cancel_fit(self) -> None:
        """Stop the fit after its current evaluation round; the best point so far is shown."""
        self.control.stop = True
        self.cancel_button.setEnabled(False)
        self.progress_label.setText(self.progress_label.text() + " — stopping…")

    def _set_running(self, running: bool) -> None:
        self._running = running
        for widget in (self.fit_button, self.add_button, self.remove_button, self.parameter_table):
            widget.setEnabled(not running)
        self.cancel_button.setEnabled(running)
        self.progress_bar.setVisible(running)
        if running:
            self.progress_label.setText("starting the Dask cluster…" if self.client is None else "starting…")
            self._progress_timer.start()
        else:
            self._progress_timer.stop()
        self._update_buttons()

    def _show_progress(self) -> None:
        p = self.control.progress
        if p is None:
            return
        elapsed = time.monotonic() - self._t0
        start = f" · start {p.start}/{p.n_starts}" if p.n_starts > 1 else ""
        text = (
            f"{p.evaluations} evaluations · last cost {number(p.cost)} · best {number(p.best_cost)}"
            f" · {elapsed:.1f} s{start}"
        )
        self.progress_label.setText(text + (" — stopping…" if self.control.stop else ""))

    def _on_fit_finished(self, outcome: fit_setup.FitOutcome) -> None:
        self._show_progress()
        self._set_running(False)
        if outcome.result is None:
            self.results.clear("No result.")
            self.say(f"The fit stopped without a result: {outcome.error}", error=True)
        else:
            self.result = outcome.result
            self.results.show_result(self.fit, self.result)
            elapsed = time.monotonic() - self._t0
            self.say(f"Fit finished in {elapsed:.1f} s ({self.result.status}). Apply writes the estimates.")
        self._update_buttons()
        self.fit_done.emit(outcome)

    def wait(self, timeout_ms: int = 120000) -> bool:
        """Process events until the fit (and a report being written) is done (tests)."""
        return self.runner.wait(timeout_ms) and self.report_runner.wait(timeout_ms)

    # -- results ----------------------------------------------------------------------------------------
    def apply_estimates(self) -> bool:
        """Write the estimates into the editor's database as one undo step (False, with a message, if the
        database refuses them: nothing changes then)."""
        if self.result is None or self.fit is None:
            return False
        db = self.document.db
        names = ", ".join(p.name.split(".", 1)[-1] for p in self.fit.parameters)
        text = f"Fit to data: {names}"
        try:
            if self.kind == "fiber":
                command: Any = commands.ApplyChanges(
                    db, fit_setup.fiber_changes(db, self.fit, self.result.estimate), text
                )
            else:
                row, muscle = fit_setup.fitted_muscle(db, self.fit, self.result.estimate)
                command = commands.ReplaceMuscle(db, row, muscle, text)
        except (ValueError, KeyError) as exc:
            self.say(f"Not applied: {exc!s}", error=True)
            return False
        if not self.document.push(command):
            self.say(f"Not applied: {self.document.last_refusal or 'refused'}", error=True)
            return False
        values = ", ".join(
            f"{p.name} = {number(v, 6)}"
            for p, v in zip(self.fit.parameters, self.result.estimate, strict=True)
        )
        self.say(f"Applied {values} (Edit > Undo restores the previous values)")
        self._applied = True
        self._update_buttons()
        return True

    def save_report(self, folder: str | Path | None = None) -> bool:
        """Write the CLI's output folder (report.md, estimates.csv, plots, fitted databases) off the GUI
        thread; a folder holding a fit already is refused."""
        if self.result is None:
            return False
        folder = folder or self.ask_report_dir()
        if not folder:
            return False
        self.report_button.setEnabled(False)
        self.report_runner.submit(fit_setup.write_report, folder, self.fit, self.result, self.started_utc)
        self.say(f"Writing the report to {folder}…")
        return True

    def _on_report_written(self, outcome: fit_setup.FitOutcome) -> None:
        self.report_button.setEnabled(True)
        if outcome.error:
            self.say(f"Report not written: {outcome.error}", error=True)
        else:
            self.say("Wrote " + "; ".join(outcome.result))

    # -- state and messages -----------------------------------------------------------------------------
    def _update_buttons(self) -> None:
        running = self._running
        has_result = self.result is not None
        self.fit_button.setEnabled(not running and bool(self.recordings))
        self.fit_button.setToolTip("" if self.recordings else "Add a recording first")
        self.apply_button.setEnabled(has_result and not running and not self._applied)
        self.apply_button.setText("Applied" if self._applied and has_result else "Apply")
        self.report_button.setEnabled(has_result and not running)
        self.remove_button.setEnabled(not running and bool(self.recordings))

    def say(self, text: str, error: bool = False) -> None:
        self.last_message = text
        colour = severity_colour("error", self.palette()).name() if error else ""
        self.message_label.setStyleSheet(f"color: {colour}" if colour else "")
        self.message_label.setText(text)

    def _qt_ask_open_paths(self) -> list[str]:
        paths, _ = QFileDialog.getOpenFileNames(
            self, "Load recordings", "", "CSV recordings (*.csv);;All files (*)"
        )
        return list(paths)

    def _qt_ask_report_dir(self) -> str | None:
        folder = QFileDialog.getExistingDirectory(self, "Folder for the fit report (a new, empty one)")
        return folder or None

    def reject(self) -> None:
        """Close; a running fit is asked to stop (its result is dropped)."""
        self.control.stop = True
        super().reject()


__all__ = ["DEFAULT_WORKERS", "PARAMETER_HEADERS", "RECORDING_HEADERS", "VALUE_COLUMNS", "FitDialog"]
