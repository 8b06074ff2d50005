"""Flatten BlockParameters into the kernel's arrays (column layout: kernel/layout.py)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from . import kernel as kern
from .parameters import BlockParameters

_COLUMN = kern.layout.columns()
#: tpar column -> BlockParameters type key, and mpar column -> BlockParameters field or global key: the
#: copied columns of the layout table (kernel.layout.TABLE; "=" columns are computed below).
_TYPE_COLUMNS = {key: _COLUMN[col] for col, key in kern.layout.sources("tpar").items() if key != "="}
_MUSCLE_COLUMNS = {key: _COLUMN[col] for col, key in kern.layout.sources("mpar").items() if key != "="}


def type_rows(get: Callable[[str], NDArray[np.float64]], n: int) -> NDArray[np.float64]:
    """tpar rows for n fibre types; ``get(key)`` returns an array of n values."""
    tpar = np.zeros((n, kern.N_TPAR))
    for key, col in _TYPE_COLUMNS.items():
        tpar[:, col] = get(key)
    # spec 1.1 items 8-9: the sag element is omitted (S = 1) when aS1 = aS2, yield when cY = 0
    tpar[:, kern.T_SAG_ON] = (np.asarray(get("as1")) != np.asarray(get("as2"))).astype(float)
    tpar[:, kern.T_YIELD_ON] = (np.asarray(get("cy")) != 0.0).astype(float)
    return tpar


def muscle_row(p: BlockParameters) -> NDArray[np.float64]:
    """mpar row of one muscle."""
    g = p.globals
    row = np.zeros(kern.N_MPAR)
    for key, col in _MUSCLE_COLUMNS.items():
        row[col] = g[key] if key in g else getattr(p, key)
    row[kern.M_MODE] = kern.MODE_CODES[p.recruitment_mode]
    # dV/dt [L0/s^2] = K * (FSE - FCE) [F0] with K = F0 / (m_eff L0) (spec 5.3)
    row[kern.M_K] = p.f0_n / (p.moving_mass_kg * p.l0_m)
    return row


class Packed:
    """Kernel arrays for a list of muscles (parameters only; the state lives in the block/batch)."""

    def __init__(self, params_list: list[BlockParameters]) -> None:
        if not params_list:
            raise ValueError("a batch needs at least one muscle")
        for p in params_list:
            if not isinstance(p, BlockParameters):
                raise TypeError(f"expected BlockParameters, got {type(p).__name__}")
        self.params = list(params_list)
        n_m = len(self.params)
        self.mpar = np.ascontiguousarray(np.stack([muscle_row(p) for p in self.params]))
        self.tstart = np.zeros(n_m + 1, dtype=np.int64)
        self.ustart = np.zeros(n_m + 1, dtype=np.int64)
        tpars, upars, utypes = [], [], []
        for m, p in enumerate(self.params):
            self.tstart[m + 1] = self.tstart[m] + p.n_types
            self.ustart[m + 1] = self.ustart[m] + p.n_units
            tpars.append(type_rows(lambda k, p=p: p.types[k], p.n_types))  # type: ignore[misc]  # mypy infers no lambda with a default
            u = np.zeros((p.n_units, kern.N_UPAR))
            u[:, kern.U_PCSA] = p.units["unit_pcsa_fraction"]
            u[:, kern.U_THRESHOLD] = p.units["unit_threshold"]
            span = np.asarray(p.types["fmax_f05"], dtype=float) - np.asarray(p.types["fmin_f05"], dtype=float)
            gap = 1.0 - u[:, kern.U_THRESHOLD]
            safe = np.where(gap > 0.0, gap, 1.0)
            u[:, kern.U_FSLOPE] = np.where(gap > 0.0, span[p.units["unit_type_index"]] / safe, 0.0)
            for ucol, tcol in kern.UNIT_TYPE_COLUMNS:
                u[:, ucol] = tpars[-1][p.units["unit_type_index"], tcol]
            u[:, kern.U_INV_FHALF] = 1.0 / tpars[-1][p.units["unit_type_index"], kern.T_FHALF]
            upars.append(u)
            utypes.append(p.units["unit_type_index"].astype(np.int64) + self.tstart[m])
        self.tpar = np.ascontiguousarray(np.concatenate(tpars))
        n_units = int(self.ustart[-1])
        # columns contiguous (kernel.UNIT_TYPE_COLUMNS); kernel.unit_rows rows, the padding zero
        self.upar = np.zeros((kern.unit_rows(n_units, int(self.tstart[-1])), kern.N_UPAR), order="F")
        self.upar[:n_units] = np.concatenate(upars)
        self.utype = np.ascontiguousarray(np.concatenate(utypes)).astype(np.int64)
        self.n_muscles = n_m
        self.n_types = int(self.tstart[-1])
        self.n_units = int(self.ustart[-1])
