"""Sampled curves and isolated-fibre protocol inputs of one fibre type (spec 1.1), Qt-free.

The curves (FL, FV, FPE1, FPE2, FSE, Af) are the core's equations (:mod:`vm_studio.core.curves`)
evaluated on numpy arrays of a fibre type's coefficients or the database's global ones; the sample
ranges the fibre-type editor plots them over are the ``*_L0``, ``*_L0T`` and ``*_F05`` constants.
:func:`protocol_inputs` gives the excitation of the isolated-fibre protocols (tetanus, twitch-like pulse,
sag) that :func:`vm_studio.core.fiber.simulate_fiber` runs, and :func:`force_of` reads its force.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from vm_studio.core import curves
from vm_studio.model.fibertypes import FiberType

#: Sample points (start, stop, count) of the static curves.
FL_LENGTHS_L0 = (0.4, 1.8, 281)
PE_LENGTHS_L0 = (0.5, 1.8, 261)  # FPE2 dives steeply below 0.5 L0 and would hide FPE1
FSE_LENGTHS_L0T = (0.94, 1.04, 201)
AF_FREQUENCIES_F05 = (0.0, 3.0, 241)


def fl_curve(L: np.ndarray, ft: FiberType) -> np.ndarray:
    """FL(L) of fibre type ``ft`` at lengths ``L`` (L0)."""
    values: np.ndarray = np.asarray(curves.fl(L, ft["omega"], ft["beta"], ft["rho"]), dtype=float)
    return values


def fv_curve(V: np.ndarray, L: float, ft: FiberType) -> np.ndarray:
    """FV(V, L) of fibre type ``ft`` at velocities ``V`` (L0/s) and length ``L`` (L0)."""
    values: np.ndarray = np.asarray(
        curves.fv(
            V,
            L,
            ft["vmax_l0_per_s"],
            ft["cv0"],
            ft["cv1"],
            ft["av0"],
            ft["av1"],
            ft["av2"],
            ft["bv_l0_per_s"],
        ),
        dtype=float,
    ) * np.ones_like(V)
    return values


def af_curve(f_eff: np.ndarray, l_eff: float, ft: FiberType) -> np.ndarray:
    """Af(f_eff, L_eff) of fibre type ``ft`` at frequencies ``f_eff`` (f0.5), no yield or sag."""
    values: np.ndarray = np.asarray(
        curves.af(f_eff, l_eff, ft["af"], ft["nf0"], ft["nf1"]), dtype=float
    ) * np.ones_like(f_eff)
    return values


def fpe1_curve(L: np.ndarray, lmax_l0: float, g: Mapping[str, Any]) -> np.ndarray:
    """FPE1(L, V = 0) (F0) at lengths ``L`` for fascicle Lmax ``lmax_l0``, from the globals ``g``."""
    values: np.ndarray = np.asarray(
        curves.fpe1(L, 0.0, lmax_l0, g["c1"], g["k1"], g["lr1"], g["viscosity_f0_s_per_l0"]), dtype=float
    ) * np.ones_like(L)
    return values


def fpe2_curve(L: np.ndarray, g: Mapping[str, Any]) -> np.ndarray:
    """FPE2(L) (F0) at lengths ``L``, from the globals ``g``."""
    values: np.ndarray = np.asarray(curves.fpe2(L, g["c2"], g["k2"], g["lr2"]), dtype=float) * np.ones_like(L)
    return values


def fse_curve(LT: np.ndarray, g: Mapping[str, Any]) -> np.ndarray:
    """FSE(LT) (F0) at tendon lengths ``LT`` (L0T), from the globals ``g``."""
    values: np.ndarray = np.asarray(curves.fse(LT, g["ct"], g["kt"], g["lrt"]), dtype=float) * np.ones_like(
        LT
    )
    return values


def force_of(result: Mapping[str, Any]) -> np.ndarray:
    """The force trace (F0) of a :func:`~vm_studio.core.fiber.simulate_fiber` result."""
    for key in ("force_F0", "force_f0", "force"):
        if key in result:
            return np.asarray(result[key], dtype=float)
    raise KeyError(f"simulate_fiber returned no force (keys: {', '.join(result)})")


def protocol_inputs(
    protocol: str, ft: FiberType, dt_s: float = 1e-3
) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(label, times_s, f_env_f05) inputs of a protocol for one fibre type (at L = 1, V = 0)."""
    fmin, fmax = float(ft["fmin_f05"]), float(ft["fmax_f05"])
    if protocol == "tetanus":
        t = np.arange(0.0, 1.2 + dt_s / 2, dt_s)
        levels = np.unique(np.round(np.linspace(fmin, fmax, 4), 6)) if fmax > fmin else np.array([fmax])
        return [(f"{f:g} f0.5", t, np.where(t < 0.8, f, 0.0)) for f in levels]
    if protocol == "twitch":
        t = np.arange(0.0, 0.6 + dt_s / 2, dt_s)
        return [("pulse", t, np.where(t < 0.025, fmax, 0.0))]
    if protocol == "sag":
        t = np.arange(0.0, 1.5 + dt_s / 2, dt_s)
        return [("1 f0.5", t, np.ones_like(t))]
    raise ValueError(f"unknown protocol {protocol!r}")


__all__ = [
    "AF_FREQUENCIES_F05",
    "FL_LENGTHS_L0",
    "FSE_LENGTHS_L0T",
    "PE_LENGTHS_L0",
    "af_curve",
    "fl_curve",
    "force_of",
    "fpe1_curve",
    "fpe2_curve",
    "fse_curve",
    "protocol_inputs",
]
