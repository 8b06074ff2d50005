"""Paper Fig. 6 for the selected muscle with 2, 5 and 10 motor units per fibre type, side by side.

Each plot is the muscle with every fibre type split into n units (its fraction kept, the units sized by
the type's apportioning method; manual sizes become the default method), recruited naturally: the
PCSA-weighted firing frequency Σ p·f_env/fmax and the recruited PCSA against the activation U. With many
units the effective activation grows faster than linearly in U; "Input √U" adds the same muscle driven by
√U (dashed), which is close to linear. The muscle itself is not changed.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QCheckBox, QHBoxLayout, QLabel, QVBoxLayout, QWidget

from vm_studio.gui.plot_exports import add_svg_button
from vm_studio.gui.plot_panel import PlotPanel
from vm_studio.model import recruitment
from vm_studio.model.apportion import apportion

UNIT_COUNTS = (2, 5, 10)


def with_unit_count(muscle: Any, fiber_db: Any, n_units: int) -> Any:
    """A copy of ``muscle`` with every fibre type in ``n_units`` units (fractions kept)."""
    copy = muscle.copy()
    for name, c in copy.composition.items():
        method = "default" if c.method == "manual" else c.method
        rank = int(fiber_db.type_by_name(name).values["rank"])
        c.unit_pcsa = apportion(c.fraction, n_units, rank, method, c.geometric_g, [])
        c.n_units = n_units
        c.method = method
    return copy


def effective_activation(muscle: Any, fiber_db: Any, u: np.ndarray, sqrt_input: bool = False) -> dict:
    """Σ p·f_env/fmax and the recruited PCSA at activations ``u`` (natural recruitment); with
    ``sqrt_input`` the units see √U instead of U."""
    drive = np.sqrt(np.clip(u, 0.0, None)) if sqrt_input else np.asarray(u, dtype=float)
    effective = np.zeros_like(drive)
    recruited = np.zeros_like(drive)
    for info in recruitment.recruitment_order(muscle, fiber_db, "natural"):
        ft = fiber_db.type_by_name(info.type_name)
        fmin, fmax = float(ft["fmin_f05"]), float(ft["fmax_f05"])
        f_env = np.asarray(
            recruitment.frequency_envelope(drive, float(info.threshold), fmin, fmax), dtype=float
        )
        recruited += float(info.pcsa) * (f_env > 0)
        if fmax > 0:
            effective += float(info.pcsa) * f_env / fmax
    return {"effective": effective, "recruited": recruited}


class UnitCountFigure(QWidget):
    """Three Fig. 6 plots (2, 5, 10 units per fibre type) of the selected muscle."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._document: Any = None
        self._row: int | None = None
        self._stale = True
        self.sqrt_box = QCheckBox("Input √U (dashed)")
        self.sqrt_box.setToolTip("Also drive the units with √U instead of U: nearly linear with many units")
        self.sqrt_box.setChecked(True)
        self.sqrt_box.toggled.connect(lambda _c: self.redraw())
        self.note = QLabel("")
        self.plots: dict[int, PlotPanel] = {}
        row = QHBoxLayout()
        for n in UNIT_COUNTS:
            panel = PlotPanel(f"{n} units per type", "activation U", "", "Σ p·f_env / fmax", "")
            panel.setMinimumSize(200, 140)
            panel.place_legend("top-left")
            add_svg_button(panel)
            self.plots[n] = panel
            row.addWidget(panel)
        top = QHBoxLayout()
        top.addWidget(self.note, 1)
        top.addWidget(self.sqrt_box)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addLayout(top)
        layout.addLayout(row, 1)

    def set_muscle(self, document: Any, row: int | None) -> None:
        self._document, self._row = document, row
        if self.isVisible():
            self.redraw()
        else:
            self._stale = True

    def showEvent(self, event) -> None:
        super().showEvent(event)
        if self._stale:
            self.redraw()

    def curves(self, n_units: int, sqrt_input: bool) -> dict:
        """The plotted data of ``n_units`` units per type (for the plots and tests)."""
        db = self._document.db
        muscle = with_unit_count(db.muscles[self._row], db.fiber_db, n_units)
        u = np.linspace(0.0, 1.0, 501)
        return {"u": u, **effective_activation(muscle, db.fiber_db, u, sqrt_input)}

    def redraw(self) -> None:
        self._stale = False
        for panel in self.plots.values():
            panel.clear()
        db = self._document.db if self._document is not None else None
        if db is None or self._row is None or not 0 <= self._row < len(db.muscles):
            self.note.setText("Select a muscle")
            return
        muscle = db.muscles[self._row]
        mode = db.recruitment_mode
        extra = "" if mode in ("natural", "natural_no_leff") else " (shown with natural recruitment)"
        self.note.setText(f"{muscle.name}: each fibre type split into n units, fractions kept{extra}")
        for n, panel in self.plots.items():
            try:
                data = self.curves(n, False)
                root = self.curves(n, True) if self.sqrt_box.isChecked() else None
            except (ValueError, KeyError, ZeroDivisionError) as exc:
                panel.set_title(f"{n} units per type: {exc}", error=True)
                continue
            panel.set_title(f"{n} units per type")
            panel.add_curve(data["u"], data["effective"], "input U", 0)
            if root is not None:
                panel.add_curve(root["u"], root["effective"], "input √U", 2, Qt.PenStyle.DashLine)
            panel.add_curve([0.0, 1.0], [0.0, 1.0], "identity", 7, Qt.PenStyle.DotLine)


__all__ = ["UNIT_COUNTS", "UnitCountFigure", "effective_activation", "with_unit_count"]
