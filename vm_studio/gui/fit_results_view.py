"""The result side of the "Fit to data…" dialog (docs/fitting.md "In the editors").

Shows a :class:`~vm_studio.study.fit.FitResult`: the status line, one row per parameter (start,
estimate ± standard error, 95 % interval, each with its unit), a warning naming the parameters the data
cannot identify (with the reason, docs/fitting.md "Identifiability"), RMSE (F0) and R² per experiment,
and a plot of the measured and fitted force over time (a :class:`~vm_studio.gui.plot_panel.PlotPanel`, so
it exports as CSV and PNG and follows the palette).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QAbstractItemView,
    QHeaderView,
    QLabel,
    QSplitter,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from vm_studio.gui.plot_panel import NEUTRAL, Curve, PlotPanel
from vm_studio.gui.theme import severity_colour
from vm_studio.study.fit_setup import parameter_label

ESTIMATE_HEADERS = ("Parameter", "Unit", "Start", "Estimate", "± SE", "95 % interval")
EXPERIMENT_HEADERS = ("Experiment", "Samples", "RMSE (F0)", "RMSE (N)", "R²")
PLOT_TITLE = "Measured (dotted) and fitted force"
#: Height of one legend row on screen (px), for the room kept above the curves.
LEGEND_ROW_PX = 21


def number(x: Any, digits: int = 4) -> str:
    """``x`` at ``digits`` significant digits; "n/a" for a missing or NaN value, "∞" for infinity."""
    if x is None:
        return "n/a"
    x = float(x)
    if math.isnan(x):
        return "n/a"
    if math.isinf(x):
        return "∞" if x > 0 else "-∞"
    return f"{x:.{digits}g}"


def at(x: Any, standard_error: float | None) -> str:
    """``x`` to the decimal of the standard error's second significant digit (so an estimate and its
    interval show what the data determine); 4 significant digits without a finite, positive error."""
    if standard_error is None or not math.isfinite(standard_error) or standard_error <= 0:
        return number(x)
    decimals = min(max(1 - math.floor(math.log10(standard_error)), 0), 10)
    return f"{float(x):.{decimals}f}"


def status_text(result: Any) -> str:
    """One line: the status, evaluations, cost and, when there are none, why there are no intervals."""
    text = {
        "converged": "Converged",
        "max_evaluations": "Stopped at the evaluation budget",
        "cancelled": "Cancelled: the best point so far is shown",
    }.get(result.status, result.status)
    text += f" after {result.evaluations} evaluations; cost ½Σr² = {number(result.cost)}"
    text += f" ({result.n_residuals} samples)"
    if result.statistics is None:
        text += "; no intervals (the Jacobian at this point is not known)"
    return text


def _item(text: str, tip: str = "", align_right: bool = False) -> QTableWidgetItem:
    item = QTableWidgetItem(text)
    item.setFlags(Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable)
    if tip:
        item.setToolTip(tip)
    if align_right:
        item.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
    return item


def read_only_table(headers: Sequence[str], stretch: int = 0) -> QTableWidget:
    """A read-only table without row numbers whose column ``stretch`` takes the free width (its text
    elided), the others their contents' width."""
    table = QTableWidget(0, len(headers))
    table.setHorizontalHeaderLabels(list(headers))
    table.verticalHeader().setVisible(False)
    table.verticalHeader().setDefaultSectionSize(22)
    table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
    table.setTextElideMode(Qt.TextElideMode.ElideRight)
    header = table.horizontalHeader()
    header.setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
    header.setSectionResizeMode(stretch, QHeaderView.ResizeMode.Stretch)
    return table


class FitResultsView(QWidget):
    """Estimates, identifiability warning, scores per experiment and the force plot of one fit."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.status_label = QLabel("No fit yet: load recordings, tick parameters and press Fit.")
        self.status_label.setWordWrap(True)
        self.estimates = read_only_table(ESTIMATE_HEADERS)
        self.warning_label = QLabel("")
        self.warning_label.setWordWrap(True)
        self.warning_label.setVisible(False)
        self.experiments = read_only_table(EXPERIMENT_HEADERS)
        self.plot = PlotPanel(PLOT_TITLE, "time", "s", "force", "F0")
        self.plot.place_legend("top-right")
        tables = QWidget()
        tables_layout = QVBoxLayout(tables)
        tables_layout.setContentsMargins(0, 0, 0, 0)
        tables_layout.addWidget(self.estimates, 5)
        tables_layout.addWidget(self.warning_label)
        tables_layout.addWidget(self.experiments, 3)
        self.splitter = QSplitter(Qt.Orientation.Vertical)
        self.splitter.addWidget(tables)
        self.splitter.addWidget(self.plot)
        self.splitter.setStretchFactor(0, 1)
        self.splitter.setStretchFactor(1, 1)
        self.splitter.setChildrenCollapsible(False)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.status_label)
        layout.addWidget(self.splitter, 1)

    def clear(self, message: str = "") -> None:
        self.status_label.setText(message)
        self.estimates.setRowCount(0)
        self.experiments.setRowCount(0)
        self.warning_label.setVisible(False)
        self.plot.clear()

    def show_result(self, fit: Any, result: Any) -> None:
        """Fill every part from ``result`` of ``fit`` (a :class:`~vm_studio.study.fitfile.Fit`)."""
        self.status_label.setText(status_text(result))
        se = result.standard_error
        ci = result.ci95
        self.estimates.setRowCount(len(fit.parameters))
        for j, p in enumerate(fit.parameters):
            tip = f"{p.name}: start {number(p.start, 6)}, bounds [{number(p.lower, 6)}, {number(p.upper, 6)}]"
            error = None if se is None else float(se[j])
            interval = "n/a" if ci is None else f"{at(ci[j, 0], error)} to {at(ci[j, 1], error)}"
            cells = (
                _item(parameter_label(p.name), tip),
                _item(p.unit or "–"),
                _item(number(p.start), align_right=True),
                _item(at(result.estimate[j], error), f"{float(result.estimate[j])!r}", True),
                _item("n/a" if se is None else number(se[j], 2), align_right=True),
                _item(interval, align_right=True),
            )
            for k, cell in enumerate(cells):
                self.estimates.setItem(j, k, cell)
        self._show_warning(result)
        self.experiments.setRowCount(len(result.experiments))
        # RMSE in the recording's unit only when it is not F0 already (whole muscles: N)
        units = {x["unit"] for x in result.experiments}
        self.experiments.setColumnHidden(3, units == {"F0"})
        header = f"RMSE ({units.pop()})" if len(units) == 1 else "RMSE"
        self.experiments.setHorizontalHeaderItem(3, QTableWidgetItem(header))
        for i, x in enumerate(result.experiments):
            cells = (
                _item(x["name"], x["data"]),
                _item(str(x["samples"]), align_right=True),
                _item(number(x["rmse_f0"], 3), align_right=True),
                _item(number(x["rmse"], 3), f"{number(x['rmse'], 6)} {x['unit']}", True),
                _item(number(x["r2"], 4), align_right=True),
            )
            for k, cell in enumerate(cells):
                self.experiments.setItem(i, k, cell)
        self._plot(fit, result)

    def _show_warning(self, result: Any) -> None:
        stats = result.statistics or {}
        reasons = stats.get("unidentifiable_reason", {})
        lines = [f"{name} ({reasons.get(name, 'see the report')})" for name in result.unidentifiable]
        correlated = [f"{a} and {b} (r = {r:+.3f})" for a, b, r in stats.get("strongly_correlated", [])]
        text = ""
        if lines:
            text = "Not identifiable from these data: " + "; ".join(lines) + "."
        if correlated:
            text += (" " if text else "") + "Strongly correlated: " + "; ".join(correlated) + "."
        colour = severity_colour("warning", self.palette()).name()
        self.warning_label.setStyleSheet(f"color: {colour}")
        self.warning_label.setText(text)
        self.warning_label.setVisible(bool(text))

    def _plot(self, fit: Any, result: Any) -> None:
        unit = fit.experiments[0].force_unit if fit.experiments else "F0"
        self.plot.plot_item.setLabel("left", "force", units=unit)
        curves = []
        for k, (e, force) in enumerate(zip(fit.experiments, result.forces, strict=True)):
            t = e.columns["time_s"]
            measured = np.where(e.used, e.force, np.nan)
            legend = "measured" if k == 0 else None
            curves.append(
                Curve(t, measured, f"{e.name} measured ({unit})", NEUTRAL, Qt.PenStyle.DotLine, legend)
            )
            curves.append(Curve(t, force, f"{e.name} fitted ({unit})", k % NEUTRAL, legend=e.name))
        self.plot.set_curves(curves)
        # room above the curves for the legend: "measured" and one entry per experiment
        n = len(fit.experiments)
        entry_px = 44 + 7 * max([len("measured"), *(len(e.name) for e in fit.experiments)])
        fit_in = int((self.plot.plot_item.vb.width() - 30) // entry_px)
        columns = max(1, min(3, fit_in, math.ceil((n + 1) / 2)))
        rows = math.ceil((n + 1) / columns)
        self.plot.set_legend_columns(columns)
        values = np.concatenate([np.asarray(c.y, dtype=float) for c in curves]) if curves else np.zeros(1)
        low, high = float(np.nanmin(values)), float(np.nanmax(values))
        span = max(high - low, 1e-9)
        legend_px = rows * LEGEND_ROW_PX + 28
        share = min(0.5, legend_px / max(self.plot.plot_item.vb.height(), 120.0))
        self.plot.plot_item.setYRange(low, high + span * share / (1.0 - share), padding=0.02)
        self.plot.plot_item.enableAutoRange(axis="x")
        self.plot.set_title(PLOT_TITLE, f"{len(fit.experiments)} experiment(s); force in {unit}")
