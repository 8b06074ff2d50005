"""What the fibre-type editor's live plots draw (spec 1.1): the static curves and the protocol runs.

:func:`static_curves` samples FL, FV at L = 0.8/1.0/1.2, FPE1/FPE2, FSE and Af at several L_eff with
:mod:`vm_studio.model.fiber_samples`; :func:`run_protocol` runs the isolated-fibre protocols with the
core (:func:`vm_studio.core.fiber.simulate_fiber`) and :func:`protocol_curves` turns the traces into
curves. Every function reads its arguments only, so a private copy of the database may be handed to a
worker thread.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from PySide6.QtCore import Qt

from vm_studio.gui.plot_panel import NEUTRAL, Curve
from vm_studio.gui.worker import JobCancelledError
from vm_studio.model.fiber_samples import (
    AF_FREQUENCIES_F05,
    FL_LENGTHS_L0,
    FSE_LENGTHS_L0T,
    PE_LENGTHS_L0,
    af_curve,
    fl_curve,
    force_of,
    fpe1_curve,
    fpe2_curve,
    fse_curve,
    fv_curve,
    protocol_inputs,
)

#: Lengths (L0) at which FV is drawn, with their line styles.
FV_LENGTHS = ((0.8, Qt.PenStyle.DashLine), (1.0, Qt.PenStyle.SolidLine), (1.2, Qt.PenStyle.DotLine))
#: Effective lengths (L0) at which Af is drawn.
AF_LENGTHS = FV_LENGTHS
STYLES = (Qt.PenStyle.SolidLine, Qt.PenStyle.DashLine, Qt.PenStyle.DotLine, Qt.PenStyle.DashDotLine)


@dataclass
class StaticCurves:
    """The curves of the five static plots for one state of the database."""

    fl: list[Curve] = field(default_factory=list)
    fv: list[Curve] = field(default_factory=list)
    pe: list[Curve] = field(default_factory=list)
    fse: list[Curve] = field(default_factory=list)
    af: list[Curve] = field(default_factory=list)


def type_label(db: Any, index: int) -> str:
    """The name shown for fibre type ``index`` (its column number when unnamed)."""
    return db.types[index]["name"] or f"type {index + 1}"


def static_curves(db: Any, shown: Sequence[int], lmax_l0: float) -> StaticCurves:
    """FL, FV, FPE1/FPE2, FSE and Af curves of the listed fibre types of ``db`` (pure numpy; reads ``db``
    only, so a private copy may be handed to a worker thread).

    One legend entry per fibre type (its solid L = 1 curve for FV and Af); every curve keeps its full
    name for the CSV export. A type whose coefficients cannot be evaluated is left out (validation
    colours its cells).
    """
    out = StaticCurves()
    L = np.linspace(*FL_LENGTHS_L0)
    f = np.linspace(*AF_FREQUENCIES_F05)
    with np.errstate(all="ignore"):
        for n, i in enumerate(shown):
            ft = db.types[i]
            name = type_label(db, i)
            try:
                fl = [Curve(L, fl_curve(L, ft), name, n)]
                fv = []
                vmax = float(ft["vmax_l0_per_s"])
                if vmax < 0:
                    V = np.linspace(vmax, -0.5 * vmax, 241)
                    for length, style in FV_LENGTHS:
                        legend = name if length == 1.0 else None
                        fv.append(Curve(V, fv_curve(V, length, ft), f"{name} L={length:g}", n, style, legend))
                af = []
                for length, style in AF_LENGTHS:
                    legend = name if length == 1.0 else None
                    af.append(Curve(f, af_curve(f, length, ft), f"{name} L_eff={length:g}", n, style, legend))
            except (ValueError, ZeroDivisionError, FloatingPointError, OverflowError):
                continue
            out.fl += fl
            out.fv += fv
            out.af += af
        g = db.globals
        try:
            L_pe = np.linspace(*PE_LENGTHS_L0)
            LT = np.linspace(*FSE_LENGTHS_L0T)
            pe = [
                Curve(L_pe, fpe1_curve(L_pe, lmax_l0, g), f"FPE1 (Lmax={lmax_l0:g})", NEUTRAL),
                Curve(L_pe, fpe2_curve(L_pe, g), "FPE2", 1, Qt.PenStyle.DashLine),
            ]
            fse = [Curve(LT, fse_curve(LT, g), "FSE", NEUTRAL)]
        except (ValueError, ZeroDivisionError, FloatingPointError, OverflowError):
            pe, fse = [], []
        out.pe, out.fse = pe, fse
    return out


# -- protocol runs (worker thread) ---------------------------------------------------------------------
@dataclass
class ProtocolTrace:
    """One curve of a protocol run."""

    name: str
    color: int
    style: Qt.PenStyle
    time_s: np.ndarray
    force_f0: np.ndarray
    type_name: str = ""


def run_protocol(
    fiber_db: Any,
    type_indices: Sequence[int],
    protocol: str,
    lmax_l0: float,
    superseded: Callable[[], bool] | None = None,
) -> list[ProtocolTrace]:
    """Run ``protocol`` for each listed fibre type of ``fiber_db`` (a private copy) with the core.

    ``superseded`` (from :meth:`LatestJobRunner.submit_cancellable`) is polled between runs; once it
    returns True the run stops with :class:`JobCancelledError`.
    """
    from vm_studio.core.fiber import simulate_fiber
    from vm_studio.model.compile import compile_fiber

    traces = []
    for n, index in enumerate(type_indices):
        ft = fiber_db.types[index]
        params = compile_fiber(fiber_db, index, lmax_l0)
        for k, (label, t, f_env) in enumerate(protocol_inputs(protocol, ft)):
            if superseded is not None and superseded():
                raise JobCancelledError
            result = simulate_fiber(params, t, f_env, np.ones_like(t), np.zeros_like(t))
            name = type_label(fiber_db, index)
            traces.append(
                ProtocolTrace(f"{name} {label}", n, STYLES[k % len(STYLES)], t, force_of(result), name)
            )
    return traces


def protocol_curves(traces: Sequence[ProtocolTrace]) -> list[Curve]:
    """The protocol plot's curves: one legend entry per fibre type (its first trace)."""
    seen: set[int] = set()
    curves = []
    for trace in traces:
        legend = (trace.type_name or trace.name) if trace.color not in seen else None
        seen.add(trace.color)
        curves.append(Curve(trace.time_s, trace.force_f0, trace.name, trace.color, trace.style, legend))
    return curves


__all__ = [
    "AF_LENGTHS",
    "FV_LENGTHS",
    "STYLES",
    "ProtocolTrace",
    "StaticCurves",
    "protocol_curves",
    "run_protocol",
    "static_curves",
    "type_label",
]
