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
:mod:`vm_studio.model.recruitment`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from PySide6.QtCore import (
    QAbstractTableModel,
    QModelIndex,
    QObject,
    QPersistentModelIndex,
    Qt,
    Signal,
)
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

from vm_studio.gui.muscle_table_model import (
    COMPOSITION_PREFIX,
    DERIVED_BRUSH,
    ERROR_BRUSH,
    WARNING_BRUSH,
    composition_edit_text,
    composition_text,
    format_number,
    parse_composition,
    push_checked,
    types_in_rank_order,
)
from vm_studio.gui.plot_panel import NEUTRAL, Curve, PlotPanel, would_be_seen
from vm_studio.gui.theme import CELL_BRUSHES
from vm_studio.gui.worker import LatestJobRunner, NextPassTimer
from vm_studio.model import commands, recruitment

HEADER_ROWS = 2  # "PCSA/# units", "Apportioning method"
NATURAL_MODES = ("natural", "natural_no_leff")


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
    """Put the plot legend in the top-left corner (where recruitment curves leave room)."""
    if panel.legend is not None:
        panel.legend.anchor(itemPos=(0, 0), parentPos=(0, 0), offset=(10, 10))


def unit_thresholds(muscle_db: Any, row: int, mode: str | None = None) -> dict[tuple[str, int], float]:
    """Recruitment threshold per (type name, unit index) from the domain (spec 4.3 / 4.5)."""
    muscle = muscle_db.muscles[row]
    mode = mode or getattr(muscle_db, "recruitment_mode", "natural")
    result: dict[tuple[str, int], float] = {}
    for info in recruitment.recruitment_order(muscle, muscle_db.fiber_db, mode):
        result[(str(info.type_name), int(info.unit_index))] = float(info.threshold)
    return result


def recruitment_plot_data(muscle: Any, fiber_db: Any, mode: str) -> dict[str, Any]:
    """What the Fig. 2 and Fig. 6 plots show for ``muscle`` in recruitment ``mode`` (reads its arguments
    only, so private copies may be handed to a worker thread).

    - natural modes: each unit's firing-frequency envelope against U (thresholds Ur x cumulative
      PCSA) and the PCSA-weighted effective activation;
    - natural continuous: one lumped unit per type (its envelope from the exclusive type threshold)
      and the type weights w_t at a held activation (U_eff = U);
    - FES: no U-driven envelope (every recruited unit fires at the stimulus frequency); the
      recruited PCSA against the recruitment level, in the FES order.
    """
    order_mode = mode if mode in (*NATURAL_MODES, "natural_continuous", "fes") else "natural"
    order = recruitment.recruitment_order(muscle, fiber_db, order_mode)
    thresholds = [float(u.threshold) for u in order]
    u = np.unique(
        np.concatenate(
            [
                np.linspace(0.0, 1.0, 401),
                np.clip(np.array([*thresholds, 0.001]) - 1e-9, 0, 1),
                np.clip(np.array([*thresholds, 0.001]), 0, 1),
            ]
        )
    )
    curves = []
    curve_types: list[tuple[str, bool]] = []
    total = np.zeros_like(u)
    recruited = np.zeros_like(u)
    for info in order:
        ft = fiber_db.type_by_name(info.type_name)
        fmin, fmax = float(ft["fmin_f05"]), float(ft["fmax_f05"])
        recruited += float(info.pcsa) * (u >= float(info.threshold))
        if order_mode == "fes":
            continue
        f_env = np.asarray(recruitment.frequency_envelope(u, float(info.threshold), fmin, fmax), dtype=float)
        label = str(info.type_name) if order_mode == "natural_continuous" else ""
        curves.append((label or f"{info.type_name}{int(info.unit_index) + 1}", f_env))
        curve_types.append((str(info.type_name), all(t != info.type_name for t, _ in curve_types)))
        if fmax > 0:
            total += float(info.pcsa) * f_env / fmax
    weights: list[tuple[str, np.ndarray]] = []
    if order_mode == "natural_continuous" and order:
        w = np.array([recruitment.continuous_weights(float(x), np.array(thresholds)) for x in u])
        weights = [(f"w {info.type_name}", w[:, k]) for k, info in enumerate(order)]
    return {
        "mode": order_mode,
        "u": u,
        "curves": curves,
        "curve_types": curve_types,
        "effective": total,
        "recruited": recruited,
        "weights": weights,
        "thresholds": thresholds,
    }


def _plot_job(generation: int, muscle: Any, fiber_db: Any, mode: str) -> tuple[int, dict[str, Any]]:
    return generation, recruitment_plot_data(muscle, fiber_db, mode)


class PcsaTableModel(QAbstractTableModel):
    """Unit sizes and thresholds of one muscle (rows: composition, method, units; 2 columns per type)."""

    edit_refused = Signal(str)

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._document: Any = None
        self._row: int | None = None
        self._types: list[str] = []
        self._thresholds: dict[tuple[str, int], float] = {}
        self._n_unit_rows = 0
        self._issues: dict[str, str] = {}

    # -- wiring -------------------------------------------------------------------------------------------
    @property
    def db(self) -> Any:
        return self._document.db if self._document is not None else None

    @property
    def muscle_row(self) -> int | None:
        return self._row

    def set_target(self, document: Any, row: int | None) -> None:
        same = document is self._document and row == self._row
        self._document = document
        db = self.db
        self._row = row if db is not None and row is not None and 0 <= row < len(db.muscles) else None
        if not same:
            self.beginResetModel()
            self._types, self._thresholds, self._n_unit_rows = [], {}, 0
            self.endResetModel()
        self.refresh()

    def refresh(self) -> None:
        """Re-read types, units and thresholds (after any domain change).

        When the table keeps its shape (same types, same number of unit rows) only ``dataChanged`` is
        emitted, so the selection (the types chosen for distribution) survives edits.
        """
        db = self.db
        if db is None or self._row is None or self._row >= len(db.muscles):
            types: list[str] = []
            thresholds: dict[tuple[str, int], float] = {}
            n_rows = 0
            self._row = None
        else:
            types = types_in_rank_order(db.fiber_db)
            muscle = db.muscles[self._row]
            n_rows = max(
                [len(c.unit_pcsa) for c in muscle.composition.values()]
                + [int(c.n_units) for c in muscle.composition.values()]
                + [0]
            )
            try:
                thresholds = unit_thresholds(db, self._row)
            except (ValueError, ZeroDivisionError, ArithmeticError, KeyError):
                thresholds = {}
        same_shape = types == self._types and n_rows == self._n_unit_rows and self._row is not None
        if same_shape:
            self._thresholds = thresholds
            if self.rowCount() and self.columnCount():
                self.dataChanged.emit(
                    self.index(0, 0), self.index(self.rowCount() - 1, self.columnCount() - 1)
                )
            return
        self.beginResetModel()
        self._types, self._thresholds, self._n_unit_rows = types, thresholds, n_rows
        self.endResetModel()

    def set_issues(self, issues_by_type: dict[str, str]) -> None:
        self._issues = dict(issues_by_type)
        if self.rowCount() and self.columnCount():
            self.dataChanged.emit(self.index(0, 0), self.index(self.rowCount() - 1, self.columnCount() - 1))

    @property
    def type_names(self) -> list[str]:
        return list(self._types)

    def type_of_column(self, column: int) -> str:
        return self._types[column // 2]

    def composition(self, type_name: str) -> Any:
        return self.db.muscles[self._row].composition.get(type_name)

    # -- shape --------------------------------------------------------------------------------------------
    def rowCount(self, parent: QModelIndex | QPersistentModelIndex = QModelIndex()) -> int:  # noqa: B008
        if parent.isValid() or self._row is None:
            return 0
        return HEADER_ROWS + self._n_unit_rows

    def columnCount(self, parent: QModelIndex | QPersistentModelIndex = QModelIndex()) -> int:  # noqa: B008
        if parent.isValid() or self._row is None:
            return 0
        return 2 * len(self._types)

    def headerData(self, section: int, orientation: Qt.Orientation, role: int = Qt.ItemDataRole.DisplayRole):
        if role not in (Qt.ItemDataRole.DisplayRole, Qt.ItemDataRole.ToolTipRole):
            return None
        if orientation == Qt.Orientation.Horizontal:
            if not 0 <= section < self.columnCount():
                return None
            name = self.type_of_column(section)
            if section % 2 == 0:
                if role == Qt.ItemDataRole.ToolTipRole:
                    return f"{name}: unit PCSA as a fraction of the whole-muscle PCSA"
                return f"{name}: unit PCSA\n(fraction of muscle)"
            if role == Qt.ItemDataRole.ToolTipRole:
                return (
                    f"{name}: recruitment threshold (activation U) - Ur x cumulative PCSA including the "
                    "unit, in recruitment order (FES mode: the cumulative PCSA itself)"
                )
            return f"{name}: threshold\n(activation U)"
        if section == 0:
            return "PCSA/# units"
        if section == 1:
            return "Apportioning method"
        return f"Unit #{section - HEADER_ROWS + 1}"

    def flags(self, index: QModelIndex | QPersistentModelIndex) -> Qt.ItemFlag:
        if not index.isValid():
            return Qt.ItemFlag.NoItemFlags
        base = Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable
        if index.column() % 2 == 1 or index.row() == 1:
            return base
        if index.row() == 0:
            return base | Qt.ItemFlag.ItemIsEditable
        comp = self.composition(self.type_of_column(index.column()))
        unit = index.row() - HEADER_ROWS
        if comp is not None and unit < int(comp.n_units):
            return base | Qt.ItemFlag.ItemIsEditable
        return base

    # -- values -------------------------------------------------------------------------------------------
    def unit_pcsa(self, type_name: str, unit_index: int) -> float | None:
        comp = self.composition(type_name)
        if comp is None or unit_index >= len(comp.unit_pcsa) or unit_index >= int(comp.n_units):
            return None
        return float(comp.unit_pcsa[unit_index])

    def threshold(self, type_name: str, unit_index: int) -> float | None:
        return self._thresholds.get((type_name, unit_index))

    def _text(self, row: int, column: int, edit: bool) -> str:
        name = self.type_of_column(column)
        comp = self.composition(name)
        if column % 2 == 1:
            if row < HEADER_ROWS:
                return ""
            value = self.threshold(name, row - HEADER_ROWS)
            return "" if value is None else (repr(value) if edit else format_number(value, 6))
        if row == 0:
            return composition_edit_text(comp) if edit else composition_text(comp)
        if row == 1:
            if comp is None or int(comp.n_units) == 0:
                return ""
            method = str(comp.method)
            if method == "geometric" and comp.geometric_g is not None:
                return f"{format_number(float(comp.geometric_g), 4)}-geometric"
            return method
        value = self.unit_pcsa(name, row - HEADER_ROWS)
        if value is None:
            return ""
        return repr(value) if edit else format_number(value, 6)

    def data(self, index: QModelIndex | QPersistentModelIndex, role: int = Qt.ItemDataRole.DisplayRole):
        if not index.isValid() or self._row is None or self._row >= len(self.db.muscles):
            return None
        row, column = index.row(), index.column()
        if role == Qt.ItemDataRole.DisplayRole:
            return self._text(row, column, edit=False)
        if role == Qt.ItemDataRole.EditRole:
            return self._text(row, column, edit=True)
        if role == Qt.ItemDataRole.ToolTipRole:
            tip = self._text(row, column, edit=True)
            issue = self._issues.get(self.type_of_column(column))
            if issue and column % 2 == 0 and row == 0:
                tip = f"{tip}\n{issue}"
            return tip
        if role == Qt.ItemDataRole.BackgroundRole:
            CELL_BRUSHES.follow_palette()
            if column % 2 == 1 or row == 1:
                return DERIVED_BRUSH
            issue = self._issues.get(self.type_of_column(column))
            if issue and row == 0:
                return ERROR_BRUSH if issue.startswith("error") else WARNING_BRUSH
            if row >= HEADER_ROWS and self.unit_pcsa(self.type_of_column(column), row - HEADER_ROWS) == 0.0:
                return WARNING_BRUSH
            return None
        if role == Qt.ItemDataRole.ForegroundRole and (column % 2 == 1 or row == 1):
            return CELL_BRUSHES.follow_palette().derived_text
        if role == Qt.ItemDataRole.TextAlignmentRole:
            return int(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
        return None

    def setData(
        self, index: QModelIndex | QPersistentModelIndex, value: Any, role: int = Qt.ItemDataRole.EditRole
    ):
        if role != Qt.ItemDataRole.EditRole or not index.isValid() or self._row is None:
            return False
        if not self.flags(index) & Qt.ItemFlag.ItemIsEditable:
            return False
        row, column = index.row(), index.column()
        if str(value) == self._text(row, column, edit=True):
            return False
        name = self.type_of_column(column)
        try:
            command = self.make_command(row, name, value)
        except ValueError as exc:
            self.edit_refused.emit(f"{name}, {self.headerData(row, Qt.Orientation.Vertical)}: {exc}")
            return False
        problem = push_checked(self._document, command)
        if problem is not None:
            self.edit_refused.emit(f"{name}, {self.headerData(row, Qt.Orientation.Vertical)}: {problem}")
            return False
        return True

    def make_command(self, row: int, type_name: str, text: Any) -> Any:
        """The domain command for an edit of the PCSA column of ``type_name`` (raises ValueError)."""
        db, muscle_row = self.db, self._row
        if row == 0:
            fraction, n_units = parse_composition(str(text))
            return commands.SetComposition(db, muscle_row, type_name, fraction, n_units)
        try:
            number = float(str(text).strip())
        except ValueError:
            raise ValueError(
                f"a unit PCSA must be a number (fraction of the muscle PCSA), got {text!r}"
            ) from None
        if not math.isfinite(number) or number < 0:
            raise ValueError(f"a unit PCSA must be a finite number >= 0, got {text!r}")
        return commands.SetUnitPcsa(db, muscle_row, type_name, row - HEADER_ROWS, number)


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
        return recruitment_plot_data(db.muscles[row], db.fiber_db, getattr(db, "recruitment_mode", "natural"))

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
            getattr(db, "recruitment_mode", "natural"),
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
    "PcsaEditor",
    "PcsaTableModel",
    "ask_geometric_g",
    "recruitment_plot_data",
    "unit_thresholds",
]
