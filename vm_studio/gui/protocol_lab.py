"""The protocol lab of the fibre-type editor: isolated-fibre experiments with editable settings.

One experiment at a time (tetanus, twitch, sag, yield, force-length, force-velocity; see
:mod:`vm_studio.model.protocols`), for the fibre types selected in the sheets (all when none is). Its
settings are generated from the experiment's :class:`~vm_studio.model.protocols.Setting` table; a
change, or an edit of the database, reruns it off the GUI thread (coalesced, and only while the lab is
shown). Each experiment has its own plot (CSV, PNG and SVG export) and a line of its numbers.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QScrollArea,
    QSizePolicy,
    QSplitter,
    QStackedWidget,
    QVBoxLayout,
    QWidget,
)

from vm_studio.gui.plot_exports import add_svg_button
from vm_studio.gui.plot_panel import ElidedLabel, PlotPanel
from vm_studio.gui.worker import LatestJobRunner
from vm_studio.model import protocols as pr

STYLES = (Qt.PenStyle.SolidLine, Qt.PenStyle.DashLine, Qt.PenStyle.DotLine, Qt.PenStyle.DashDotLine)
DELAY_MS = 80


class ProtocolLab(QWidget):
    """Isolated-fibre experiments of the shown fibre types.

    Signals
    -------
    computed(object)
        The :class:`~vm_studio.model.protocols.LabResult` after it was drawn.
    status_message(str)
        Refused settings and failed runs.
    """

    computed = Signal(object)
    status_message = Signal(str)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.db: Any = None
        self.selected: list[int] = []
        self.settings: dict[str, dict[str, Any]] = {k: pr.default_settings(k) for k in pr.EXPERIMENTS}
        self.last_result: pr.LabResult | None = None
        self.last_error = ""
        self._stale = False

        self.experiment_combo = QComboBox()
        for key, experiment in pr.EXPERIMENTS.items():
            self.experiment_combo.addItem(experiment.label, key)
        self.experiment_combo.currentIndexChanged.connect(self._on_experiment)
        self.dt_spin = QDoubleSpinBox(decimals=3, minimum=0.01, maximum=5.0, value=0.5, suffix=" ms")
        self.dt_spin.setToolTip("Integration step of the experiments")
        self.lmax_spin = QDoubleSpinBox(decimals=3, minimum=1.0, maximum=3.0, singleStep=0.05, value=1.3)
        self.lmax_spin.setSuffix(" L0")
        self.lmax_spin.setToolTip("Fascicle Lmax (in L0), which scales the passive force FPE1")
        for spin in (self.dt_spin, self.lmax_spin):
            spin.setKeyboardTracking(False)
            spin.valueChanged.connect(lambda _v: self.schedule())
        self.showing_label = ElidedLabel("", bold=False)
        self.busy_label = QLabel("")
        self.busy_label.setStyleSheet("color: #666")
        self.message_label = QLabel("")
        self.message_label.setWordWrap(True)
        self.message_label.setStyleSheet("color: #b00020")

        self.pages = QStackedWidget()
        self.inputs: dict[str, dict[str, QWidget]] = {}
        for key, experiment in pr.EXPERIMENTS.items():
            page = QWidget()
            form = QFormLayout(page)
            form.setContentsMargins(0, 0, 0, 0)
            self.inputs[key] = {}
            for setting in experiment.settings:
                widget = self._setting_widget(key, setting)
                form.addRow(f"{setting.label}", widget)
                self.inputs[key][setting.key] = widget
            self.pages.addWidget(page)
        left = QWidget()
        column = QVBoxLayout(left)
        column.setContentsMargins(2, 2, 2, 2)
        column.addWidget(self.experiment_combo)
        column.addWidget(self.pages)
        general = QFormLayout()
        general.addRow("step", self.dt_spin)
        general.addRow("fascicle Lmax", self.lmax_spin)
        column.addLayout(general)
        column.addWidget(self.message_label)
        column.addStretch(1)
        scroll = QScrollArea()
        scroll.setWidget(left)
        scroll.setWidgetResizable(True)
        scroll.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        scroll.setMinimumWidth(230)

        self.plots: dict[str, PlotPanel] = {}
        self.plot_stack = QStackedWidget()
        for key, experiment in pr.EXPERIMENTS.items():
            panel = PlotPanel(experiment.label, "time", "s", "force", "F0")
            panel.setMinimumSize(240, 140)
            add_svg_button(panel)
            panel.set_legend_columns(3)
            self.plots[key] = panel
            self.plot_stack.addWidget(panel)
        self.plots["force_velocity"].place_legend("top-right")
        self.plots["force_length"].place_legend("top-left")
        self.summary_label = ElidedLabel("", bold=False)
        right = QWidget()
        right_layout = QVBoxLayout(right)
        right_layout.setContentsMargins(0, 0, 0, 0)
        top = QHBoxLayout()
        top.addWidget(self.showing_label, 1)
        top.addWidget(self.busy_label)
        right_layout.addLayout(top)
        right_layout.addWidget(self.plot_stack, 1)
        right_layout.addWidget(self.summary_label)
        self.splitter = QSplitter(Qt.Orientation.Horizontal)
        self.splitter.addWidget(scroll)
        self.splitter.addWidget(right)
        self.splitter.setStretchFactor(1, 1)
        self.splitter.setSizes([270, 1000])
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.splitter)

        self.runner = LatestJobRunner(self)
        self.runner.finished.connect(self._draw)
        self.runner.failed.connect(self._failed)
        self.runner.busy.connect(lambda busy: self.busy_label.setText("simulating…" if busy else ""))
        self._timer = QTimer(self, singleShot=True, interval=DELAY_MS)
        self._timer.timeout.connect(self.compute_now)
        self._on_experiment(0)

    # -- settings --------------------------------------------------------------------------------------
    def _setting_widget(self, key: str, setting: pr.Setting) -> QWidget:
        if setting.is_list:
            edit = QLineEdit(", ".join(f"{v:g}" for v in setting.default))
            edit.setToolTip(f"Values separated by commas, each in [{setting.low:g}, {setting.high:g}]")
            edit.editingFinished.connect(lambda k=key, s=setting: self._on_list(k, s))
            return edit
        spin = QDoubleSpinBox(decimals=setting.decimals, minimum=setting.low, maximum=setting.high)
        spin.setValue(float(setting.default))
        if setting.unit:
            spin.setSuffix(f" {setting.unit}")
        spin.setKeyboardTracking(False)
        spin.valueChanged.connect(lambda v, k=key, s=setting: self.set_setting(k, s.key, v))
        return spin

    def current_experiment(self) -> str:
        return self.experiment_combo.currentData()

    def set_experiment(self, key: str) -> None:
        self.experiment_combo.setCurrentIndex(self.experiment_combo.findData(key))

    def set_setting(self, experiment: str, key: str, value: Any) -> bool:
        """Set one setting (a number, or text / a sequence for a list setting); False if refused."""
        setting = next(s for s in pr.EXPERIMENTS[experiment].settings if s.key == key)
        try:
            if setting.is_list:
                text = value if isinstance(value, str) else ", ".join(f"{v:g}" for v in value)
                parsed: Any = setting.parse_list(text)
            else:
                parsed = float(value)
                if not setting.low <= parsed <= setting.high:
                    raise ValueError(f"{setting.label} must lie in [{setting.low:g}, {setting.high:g}]")
                if setting.decimals == 0:
                    parsed = round(parsed)
        except ValueError as exc:
            self._show_setting(experiment, setting)
            self.message_label.setText(f"Refused: {exc}")
            self.status_message.emit(f"Refused: {exc}")
            return False
        self.message_label.setText("")
        if parsed == self.settings[experiment][key]:
            return True
        self.settings[experiment][key] = parsed
        self._show_setting(experiment, setting)
        if experiment == self.current_experiment():
            self.schedule()
        return True

    def _on_list(self, experiment: str, setting: pr.Setting) -> None:
        self.set_setting(experiment, setting.key, self.inputs[experiment][setting.key].text())

    def _show_setting(self, experiment: str, setting: pr.Setting) -> None:
        widget = self.inputs[experiment][setting.key]
        value = self.settings[experiment][setting.key]
        widget.blockSignals(True)
        if isinstance(widget, QLineEdit):
            widget.setText(", ".join(f"{v:g}" for v in value))
        else:
            widget.setValue(float(value))
        widget.blockSignals(False)

    def _on_experiment(self, index: int) -> None:
        for n in range(self.pages.count()):  # the form is as tall as the shown experiment's settings
            policy = QSizePolicy.Policy.Preferred if n == index else QSizePolicy.Policy.Ignored
            self.pages.widget(n).setSizePolicy(policy, policy)
        self.pages.setCurrentIndex(index)
        self.plot_stack.setCurrentIndex(index)
        self.message_label.setText("")
        self.schedule()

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
        return [i for i in self.selected if i < n] or list(range(n))

    def _on_event(self, _event: Any) -> None:
        self.schedule()

    def schedule(self) -> None:
        """Rerun shortly (coalesced); while hidden, when shown again."""
        if not self.isVisible():
            self._stale = True
            return
        self._timer.start()

    def showEvent(self, event) -> None:
        super().showEvent(event)
        if self._stale or self.last_result is None:
            self._stale = False
            self._timer.start()

    # -- running ---------------------------------------------------------------------------------------
    def compute_now(self) -> bool:
        """Run the current experiment now (off the GUI thread); False if there is nothing to run."""
        self._timer.stop()
        if self.db is None or not self.db.types:
            self.plots[self.current_experiment()].clear()
            return False
        shown = self.shown_types()
        names = [self.db.types[i]["name"] or f"type {i + 1}" for i in shown]
        self.showing_label.set_full_text("Showing: " + ", ".join(names))
        key = self.current_experiment()
        from vm_studio.model import validation

        problems = validation.fiber_errors_for(self.db, [self.db.types[i]["name"] for i in shown])
        if problems:  # what runs is what `vm-studio fiber-test` accepts
            listed = "; ".join(p.message for p in problems[:3])
            self._failed(f"fix the errors first: {listed}")
            return False
        self.runner.submit(
            pr.run_experiment,
            self.db.copy(),
            shown,
            key,
            dict(self.settings[key]),
            self.dt_spin.value() / 1000.0,
            self.lmax_spin.value(),
        )
        return True

    def _draw(self, result: pr.LabResult) -> None:
        self.last_result = result
        self.last_error = ""
        panel = self.plots[result.experiment]
        panel.clear()
        panel.set_title(result.title)
        panel.plot_item.setLabel("bottom", result.x_label, units=result.x_units or None)
        panel.plot_item.setLabel("left", result.y_label, units=result.y_units or None)
        for curve in result.curves:
            item = panel.add_curve(
                curve.x, curve.y, curve.name, curve.color, STYLES[curve.style % len(STYLES)]
            )
            if not curve.legend and panel.legend is not None:
                panel.legend.removeItem(item)
            elif result.experiment in ("force_length", "force_velocity") and panel.legend is not None:
                label = panel.legend.getLabel(item)
                if label is not None and curve.name != "passive":
                    label.setText(curve.name.split(" ")[0])
        panel.update_legend_place()
        self.summary_label.set_full_text(result.summary_text(), result.summary_text())
        self.computed.emit(result)

    def _failed(self, message: str) -> None:
        first = message.strip().splitlines()[0] if message.strip() else "failed"
        self.last_error = first
        self.plots[self.current_experiment()].clear()
        self.plots[self.current_experiment()].set_title(f"Not run: {self.last_error}", error=True)
        self.summary_label.set_full_text("")
        self.status_message.emit(f"Protocol lab: {self.last_error}")


__all__ = ["ProtocolLab"]
