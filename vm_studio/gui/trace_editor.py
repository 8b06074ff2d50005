"""Editor of one input trace of the run panel: a number, a step, a ramp, a sine, or a CSV file.

The fields are generated from :data:`~vm_studio.model.run_traces.SHAPE_PARAMS`. An entry is checked
when it is committed (Enter or leaving the field): a value that is not a number, a shape that does not
describe a trace, or values outside the quantity's accepted range are refused with a message, and the
editor goes back to the last accepted trace. Choosing "CSV file" asks for a ``time_s,value`` file; a
file that cannot be read is refused the same way.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from PySide6.QtCore import Signal
from PySide6.QtWidgets import (
    QComboBox,
    QFileDialog,
    QGridLayout,
    QGroupBox,
    QLabel,
    QLineEdit,
    QPushButton,
    QSizePolicy,
    QStackedWidget,
    QVBoxLayout,
    QWidget,
)

from vm_studio.model.run_traces import SHAPE_PARAMS, SHAPES, Quantity, TraceSpec, load_csv_trace, shape


def ask_csv_path(parent: QWidget | None, what: str) -> str | None:
    """A ``time_s,value`` CSV file to load as the ``what`` trace, or None (tests monkeypatch this)."""
    path, _ = QFileDialog.getOpenFileName(
        parent, f"Load the {what} trace (CSV with the header time_s,value)", "", "CSV (*.csv);;All files (*)"
    )
    return path or None


def shape_defaults(name: str, quantity: Quantity, base: float) -> dict[str, float]:
    """Starting parameters of shape ``name`` for ``quantity`` around the current value ``base``."""
    if quantity.key == "activation":
        return {p.key: p.default for p in SHAPE_PARAMS[name]}
    if quantity.key == "stimulus_pps":
        top = 40.0
        return {
            "constant": {"value": base},
            "step": {"before": 0.0, "after": top, "at_s": 0.1},
            "ramp": {"start_value": 0.0, "end_value": top, "start_s": 0.1, "end_s": 0.5},
            "sine": {"offset": top / 2, "amplitude": top / 2, "frequency_hz": 2.0, "phase_deg": -90.0},
            "csv": {},
        }[name]
    return {  # path length: small excursions about the current length
        "constant": {"value": base},
        "step": {"before": base, "after": round(base * 1.05, 6), "at_s": 0.1},
        "ramp": {"start_value": base, "end_value": round(base * 1.1, 6), "start_s": 0.1, "end_s": 0.5},
        "sine": {"offset": base, "amplitude": round(base * 0.05, 6), "frequency_hz": 1.0, "phase_deg": 0.0},
        "csv": {},
    }[name]


class TraceEditor(QGroupBox):
    """Edits one :class:`TraceSpec` of ``quantity``; ``times`` gives the run's time grid for the checks.

    Signals
    -------
    changed(object)
        A new trace was accepted (the :class:`TraceSpec`).
    refused(str)
        An entry or a file was refused (the message says why); the trace is unchanged.
    """

    changed = Signal(object)
    refused = Signal(str)

    def __init__(
        self,
        quantity: Quantity,
        initial: TraceSpec,
        times: Callable[[], np.ndarray],
        parent: QWidget | None = None,
    ) -> None:
        unit = f" ({quantity.unit})" if quantity.unit else " (0 … 1)"
        super().__init__(f"{quantity.label.capitalize()}{unit}", parent)
        self.quantity = quantity
        self._times = times
        self._spec = initial
        self.shape_combo = QComboBox()
        for key, label in SHAPES.items():
            self.shape_combo.addItem(label, key)
        self.shape_combo.activated.connect(lambda _i: self._on_shape_chosen())
        self.pages = QStackedWidget()
        self.fields: dict[str, dict[str, QLineEdit]] = {}
        for name, params in SHAPE_PARAMS.items():
            page = QWidget()
            grid = QGridLayout(page)
            grid.setContentsMargins(0, 0, 0, 0)
            grid.setVerticalSpacing(2)
            self.fields[name] = {}
            for n, p in enumerate(params):
                edit = QLineEdit()
                edit.setMinimumWidth(50)
                edit.editingFinished.connect(lambda s=name, k=p.key: self._on_field(s, k))
                unit_text = quantity.unit if p.unit == "value" else p.unit
                grid.addWidget(QLabel(p.label), n, 0)
                grid.addWidget(edit, n, 1)
                grid.addWidget(QLabel(unit_text), n, 2)
                self.fields[name][p.key] = edit
            if name == "csv":
                self.csv_label = QLabel("")
                self.csv_label.setWordWrap(True)
                self.csv_button = QPushButton("Load CSV…")
                self.csv_button.setToolTip("A file with the header time_s,value (linear between rows)")
                self.csv_button.clicked.connect(lambda: self.load_csv())
                grid.addWidget(self.csv_label, 0, 0)
                grid.addWidget(self.csv_button, 1, 0)
            self.pages.addWidget(page)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(6, 4, 6, 4)
        layout.setSpacing(2)
        layout.addWidget(self.shape_combo)
        layout.addWidget(self.pages)
        self._show(initial)

    # -- state -----------------------------------------------------------------------------------------
    @property
    def spec(self) -> TraceSpec:
        """The last accepted trace."""
        return self._spec

    def set_spec(self, spec: TraceSpec) -> bool:
        """Accept ``spec`` if it passes the checks (else refuse it, keeping the old one)."""
        problem = self._problem(spec)
        if problem is not None:
            self._refuse(problem)
            return False
        self._spec = spec
        self._show(spec)
        self.changed.emit(spec)
        return True

    def enter(self, key: str, text: str) -> bool:
        """Type ``text`` into the field ``key`` of the current shape and commit it (as the user would)."""
        edit = self.fields[self._spec.shape][key]
        edit.setText(text)
        return self._on_field(self._spec.shape, key)

    def load_csv(self, path: str | None = None) -> bool:
        """Load a ``time_s,value`` file as the trace (asks for it when ``path`` is None)."""
        if path is None:
            path = ask_csv_path(self, self.quantity.label)
            if not path:
                self._show(self._spec)
                return False
        try:
            spec = load_csv_trace(path, self.quantity)
        except ValueError as exc:
            self._refuse(str(exc))
            return False
        return self.set_spec(spec)

    # -- checks ----------------------------------------------------------------------------------------
    def _problem(self, spec: TraceSpec) -> str | None:
        try:
            spec.check_shape()
            times = self._times()
            self.quantity.check(spec.evaluate(times), times)
        except ValueError as exc:
            return (
                f"{self.quantity.label}: {exc}" if not str(exc).startswith(self.quantity.label) else str(exc)
            )
        return None

    def _refuse(self, message: str) -> None:
        self._show(self._spec)
        self.refused.emit(f"{message}; kept {self._spec.describe(self.quantity.unit)}")

    # -- widgets ---------------------------------------------------------------------------------------
    def _show(self, spec: TraceSpec) -> None:
        self.shape_combo.setCurrentIndex(self.shape_combo.findData(spec.shape))
        current = list(SHAPES).index(spec.shape)
        for n in range(self.pages.count()):  # the stack is as tall as the shown page only
            policy = QSizePolicy.Policy.Preferred if n == current else QSizePolicy.Policy.Ignored
            self.pages.widget(n).setSizePolicy(policy, policy)
        self.pages.setCurrentIndex(current)
        for p in SHAPE_PARAMS[spec.shape]:
            self.fields[spec.shape][p.key].setText(f"{spec.param(p.key):.10g}")
        if spec.shape == "csv":
            self.csv_label.setText(spec.describe())
            self.csv_label.setToolTip(spec.csv_path)
        self.setToolTip(spec.describe(self.quantity.unit))

    def _on_shape_chosen(self) -> None:
        name = self.shape_combo.currentData()
        if name == self._spec.shape:
            return
        if name == "csv":
            self.load_csv()
            return
        base = float(self._spec.evaluate(np.array([0.0]))[0])
        self.set_spec(shape(name, **shape_defaults(name, self.quantity, base)))

    def _on_field(self, shape_name: str, key: str) -> bool:
        if shape_name != self._spec.shape:
            return False
        text = self.fields[shape_name][key].text().strip()
        try:
            value = float(text)
        except ValueError:
            label = next(p.label for p in SHAPE_PARAMS[shape_name] if p.key == key)
            self._refuse(f"{self.quantity.label}: {label} must be a number, got {text!r}")
            return False
        if value == self._spec.param(key):
            return True
        params = {p.key: self._spec.param(p.key) for p in SHAPE_PARAMS[shape_name]}
        params[key] = value
        return self.set_spec(TraceSpec(shape_name, params))


__all__ = ["TraceEditor", "ask_csv_path", "shape_defaults"]
