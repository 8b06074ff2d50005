"""Motor-unit PCSA editor of one muscle (spec 3.3, 4.1-4.4; paper Fig. 5B, Fig. 2, Fig. 6).

One pair of columns per fibre type of the linked database (recruitment-rank order): the unit sizes
(fractional PCSA of the *whole muscle*) and each unit's recruitment threshold. Rows: the type's "x/n"
composition (editable, same parser as the muscle sheet), its apportioning method (read-only), then the
units top-down in recruitment order. Editing a unit size marks the muscle "manual" (spec 3.3).
Automatic distribution: default / geometric (asks for g) / equal, for the selected types (all when none
is selected).

Below the table: the firing-frequency envelope of every unit against activation U (Fig. 2) and the
PCSA-weighted effective activation against U (Fig. 6), recomputed off the GUI thread whenever the muscle
changes and updated in place (not while the editor is hidden). Thresholds and envelopes come from
:mod:`vm_studio.model.recruitment` (through :mod:`vm_studio.model.recruitment_figures`); the table is
:class:`~vm_studio.gui.pcsa_table_model.PcsaTableModel`.
"""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QAbstractItemView,
    QHBoxLayout,
    QHeaderView,
    QInputDialog,
    QLabel,
    QPushButton,
    QSplitter,
    QTableView,
    QVBoxLayout,
    QWidget,
)

from vm_studio.gui.muscle_table_model import COMPOSITION_PREFIX, push_checked
from vm_studio.gui.pcsa_table_model import HEADER_ROWS, PcsaTableModel
from vm_studio.gui.plot_panel import NEUTRAL, Curve, PlotPanel, would_be_seen
from vm_studio.gui.worker import LatestJobRunner, NextPassTimer
from vm_studio.model import commands
from vm_studio.model.recruitment_figures import NATURAL_MODES, recruitment_plot_data, unit_thresholds


def ask_geometric_g(parent: QWidget | None, initial: float = 0.5) -> float | None:
    """Ask for the fractional size increase g > 0 of geometric apportioning (spec 3.3, 4.1).

    Returns None when cancelled. Tests monkeypatch this function.
    """
    value, ok = QInputDialog.getDouble(
        parent,
        "Geometric unit sizes",
        "Fractional increase g of each unit over the previous one (g > 0):",
        initial,
        1e-6,
        100.0,
        4,
    )
    return float(value) if ok else None


def legend_top_left(panel: PlotPanel) -> None:
    """Prefer the top-left corner for the plot legend (where recruitment curves leave room)."""
    panel.place_legend("top-left")


def _plot_job(generation: int, muscle: Any, fiber_db: Any, mode: str) -> tuple[int, dict[str, Any]]:
    return generation, recruitment_plot_data(muscle, fiber_db, mode)


class PcsaEditor(QWidget):
    """The distribute window of one muscle (spec 3.3) with the recruitment plots (paper Figs. 2, 6).

    Signals
    -------
    status_message(str)
        Distribution results and plot problems, for the status bar.
    edit_refused(str)
        An entry or a distribution was refused (the message says why); nothing changed.
    """

    status_message = Signal(str)
    edit_refused = Signal(str)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._document: Any = None
        self.model = PcsaTableModel(self)
        self.model.edit_refused.connect(self.edit_refused)
        self.title = QLabel("<b>Motor units</b> - select a muscle")
        self.default_button = QPushButton(
            "Default sizes", toolTip="Units grow linearly with rank + index (Help > Recruitment)"
        )
        self.geometric_button = QPushButton("Geometric…", toolTip="Each unit (1 + g) times the previous one")
        self.equal_button = QPushButton("Equal sizes", toolTip="x / n for every unit")
        for button, method in (
            (self.default_button, "default"),
            (self.geometric_button, "geometric"),
            (self.equal_button, "equal"),
        ):
            button.clicked.connect(lambda _=False, m=method: self.distribute(m))
        self.table = QTableView()
        self.table.setModel(self.model)
        self.table.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Interactive)
        self.table.horizontalHeader().setDefaultSectionSize(118)
        self.table.verticalHeader().setDefaultSectionSize(22)
        self.envelope_plot = PlotPanel(
            "Firing frequency of each unit (Fig. 2)", "activation U", "", "f_env", "f0.5"
        )
        self.activation_plot = PlotPanel(
            "Effective activation (Fig. 6)", "activation U", "", "Σ p·f_env / fmax", ""
        )
        for panel in (self.envelope_plot, self.activation_plot):
            panel.setMinimumHeight(180)
            legend_top_left(panel)

        buttons = QHBoxLayout()
        buttons.addWidget(self.title, 1)
        buttons.addWidget(QLabel("Distribute selected types:"))
        buttons.addWidget(self.default_button)
        buttons.addWidget(self.geometric_button)
        buttons.addWidget(self.equal_button)
        top = QWidget()
        top_layout = QVBoxLayout(top)
        top_layout.setContentsMargins(0, 0, 0, 0)
        top_layout.addLayout(buttons)
        top_layout.addWidget(self.table, 1)
        plots = QSplitter(Qt.Orientation.Horizontal)
        plots.addWidget(self.envelope_plot)
        plots.addWidget(self.activation_plot)
        splitter = QSplitter(Qt.Orientation.Vertical)
        splitter.addWidget(top)
        splitter.addWidget(plots)
        splitter.setStretchFactor(0, 1)
        splitter.setStretchFactor(1, 1)
        splitter.setSizes([300, 300])
        self.splitter = splitter
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(splitter)
        self._plot_timer = NextPassTimer(self)
        self._plot_timer.timeout.connect(self._request_plots)
        self.plot_runner = LatestJobRunner(self)
        self.plot_runner.finished.connect(self._on_plot_result)
        self.plot_runner.failed.connect(self._on_plot_failed)
        #: Requests made so far; a result is drawn only if no newer request was made since.
        self._plot_generation = 0
        self._plots_stale = False
        self._labelled_mode: str | None = None
        self._set_enabled(False)

    # -- target ---------------------------------------------------------------------------------------------
    @property
    def muscle_row(self) -> int | None:
        return self.model.muscle_row

    def set_muscle(self, document: Any, row: int | None) -> None:
        """Show muscle ``row`` of ``document`` (None: nothing)."""
        self._document = document
        self.model.set_target(document, row)
        self._after_refresh()

    def refresh(self) -> None:
        """Re-read the muscle after a domain change (sizes, composition, types, mode)."""
        self.model.refresh()
        self._after_refresh()

    def _after_refresh(self) -> None:
        row = self.model.muscle_row
        db = self.model.db
        if row is None or db is None:
            self.title.setText("<b>Motor units</b> - select a muscle")
            self._set_enabled(False)
            self._plot_timer.stop()
            self._plot_generation += 1
            self.envelope_plot.set_curves([])
            self.activation_plot.set_curves([])
            return
        muscle = db.muscles[row]
        self.title.setText(f"<b>Motor units of {muscle.name or '(unnamed)'}</b> (recruited top-down)")
        self._set_enabled(True)
        self.schedule_plots()

    def set_issues(self, issues_by_type: dict[str, str]) -> None:
        self.model.set_issues(issues_by_type)

    def _set_enabled(self, enabled: bool) -> None:
        for w in (self.default_button, self.geometric_button, self.equal_button):
            w.setEnabled(enabled)

    # -- distribution ---------------------------------------------------------------------------------------
    def selected_types(self) -> list[str]:
        """Types whose columns are selected (all types with units when none is)."""
        cols = {i.column() for i in self.table.selectionModel().selectedIndexes()}
        names = self.model.type_names
        chosen = [names[c // 2] for c in sorted(cols) if c // 2 < len(names)]
        return list(dict.fromkeys(chosen))

    def distribute(self, method: str, g: float | None = None) -> bool:
        """Redistribute the selected types' units with ``method`` (one undo step). Asks g for geometric."""
        row = self.model.muscle_row
        if row is None or self._document is None:
            return False
        if method == "geometric" and g is None:
            g = ask_geometric_g(self)
            if g is None:
                return False
            if not g > 0:
                self.edit_refused.emit(f"g must be > 0, got {g}")
                return False
        present = self._document.db.muscles[row].composition
        types = [t for t in self.selected_types() if t in present] or None
        command = commands.Redistribute(self._document.db, row, types, method, g)
        problem = push_checked(self._document, command)
        if problem is not None:
            self.edit_refused.emit(problem)
            return False
        which = ", ".join(types) if types else "all types"
        self.status_message.emit(f"Distributed the units of {which}: {method}")
        return True

    # -- plots ----------------------------------------------------------------------------------------------
    def plot_data(self) -> dict[str, Any]:
        """What the Fig. 2 and Fig. 6 plots show now (see :func:`recruitment_plot_data`)."""
        db, row = self.model.db, self.model.muscle_row
        return recruitment_plot_data(db.muscles[row], db.fiber_db, db.recruitment_mode)

    def schedule_plots(self) -> None:
        """Ask for new plots at the next turn of the event loop (computed off the GUI thread; the changes
        of one turn cost one request, a newer request supersedes an older one). While the editor is
        hidden, only note that the plots are out of date; they catch up when it is shown."""
        self._plot_generation += 1
        if not would_be_seen(self):
            self._plots_stale = True
            self._plot_timer.stop()
            return
        self._plot_timer.start()

    def plots_updating(self) -> bool:
        """True while a plot request is waiting for the next pass of the event loop or the worker."""
        return self._plot_timer.isActive() or self.plot_runner.is_busy()

    def plots_stale(self) -> bool:
        """True while the editor is hidden and its plots are out of date."""
        return self._plots_stale

    def showEvent(self, event) -> None:
        super().showEvent(event)
        if self._plots_stale:
            self._plots_stale = False
            self._plot_timer.start()

    def _request_plots(self) -> None:
        self._plot_timer.stop()
        self._plots_stale = False
        db, row = self.model.db, self.model.muscle_row
        if row is None or db is None:
            return
        self._plot_generation += 1
        self.plot_runner.submit(
            _plot_job,
            self._plot_generation,
            db.muscles[row].copy(),
            db.fiber_db.copy(),
            db.recruitment_mode,
        )

    def _on_plot_result(self, result: tuple[int, dict[str, Any]]) -> None:
        generation, data = result
        if generation == self._plot_generation and self.model.muscle_row is not None:
            self._draw_plots(data)

    def _on_plot_failed(self, message: str) -> None:
        first = message.strip().splitlines()[0] if message.strip() else "failed"
        self.status_message.emit(f"Cannot plot the recruitment of this muscle: {first}")

    def redraw_plots(self) -> None:
        """Compute and draw the Fig. 2 and Fig. 6 plots now, on the calling thread (what they show
        follows the recruitment mode)."""
        self._plot_timer.stop()
        self._plots_stale = False
        self._plot_generation += 1
        if self.model.muscle_row is None or self.model.db is None:
            return
        try:
            data = self.plot_data()
        except (ValueError, ZeroDivisionError, ArithmeticError, KeyError) as exc:
            self.status_message.emit(f"Cannot plot the recruitment of this muscle: {exc}")
            return
        self._draw_plots(data)

    def _draw_plots(self, data: dict[str, Any]) -> None:
        """Update the plots in place from :func:`recruitment_plot_data`'s ``data``."""
        mode = data["mode"]
        u = data["u"]
        # one colour per fibre type (units of a type share it); the legend names each type once
        type_names = list(dict.fromkeys(t for t, _ in data["curve_types"]))
        counts = {t: sum(1 for tt, _ in data["curve_types"] if tt == t) for t in type_names}
        envelope: list[Curve] = []
        for (name, f_env), (type_name, first) in zip(data["curves"], data["curve_types"], strict=True):
            if not first:
                legend = None
            elif mode == "natural_continuous":
                legend = ""
            else:
                n = counts[type_name]
                legend = f"{type_name} ({n} unit{'s' if n != 1 else ''})"
            envelope.append(Curve(u, f_env, name, type_names.index(type_name), legend=legend))
        identity = Curve([0.0, 1.0], [0.0, 1.0], "identity", NEUTRAL, Qt.PenStyle.DotLine)
        if mode == "natural_continuous":
            activation = [Curve(u, w, name, k) for k, (name, w) in enumerate(data["weights"])]
        elif mode == "fes":
            activation = [Curve(u, data["recruited"], "recruited PCSA", 1), identity]
        else:
            activation = [
                Curve(u, data["effective"], "Σ p·f_env/fmax", 0),
                Curve(u, data["recruited"], "recruited PCSA", 1, Qt.PenStyle.DashLine),
                identity,
            ]
        self.envelope_plot.set_curves(envelope)
        self.activation_plot.set_curves(activation)
        self._label_plots(mode)

    def _label_plots(self, mode: str) -> None:
        """Titles and axis labels that say what the plots show in ``mode`` (set when the mode changes;
        the FES note is shown in the empty envelope plot)."""
        envelope, activation = self.envelope_plot, self.activation_plot
        if mode == "fes":
            envelope.show_note(
                "Does not apply to FES: every recruited unit fires at the stimulus frequency "
                "(second input, pps), independent of the activation."
            )
        if mode == self._labelled_mode:
            return
        self._labelled_mode = mode
        if mode == "fes":
            envelope.set_title(
                "Firing frequency (Fig. 2): does not apply to FES",
                "Every recruited unit fires at the stimulus frequency, whatever the activation",
            )
            activation.set_title("Recruited PCSA, FES order (Fig. 6)")
            activation.plot_item.setLabel("bottom", "recruitment level (stimulus amplitude)")
            activation.plot_item.setLabel("left", "recruited PCSA")
        elif mode == "natural_continuous":
            envelope.set_title("Firing frequency per type, natural continuous (Fig. 2)")
            activation.set_title("Type weights w_t, natural continuous (U_eff = U held)")
            activation.plot_item.setLabel("bottom", "activation U")
            activation.plot_item.setLabel("left", "weight w_t")
        else:
            envelope.set_title(envelope.title)
            activation.set_title(activation.title)
            activation.plot_item.setLabel("bottom", "activation U")
            activation.plot_item.setLabel("left", "Σ p·f_env / fmax")


__all__ = [
    "COMPOSITION_PREFIX",
    "HEADER_ROWS",
    "NATURAL_MODES",
    "PcsaEditor",
    "PcsaTableModel",
    "ask_geometric_g",
    "recruitment_plot_data",
    "unit_thresholds",
]
