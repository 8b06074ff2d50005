"""Isolated-fibre protocol: one motor unit of one fibre type, fascicle length prescribed.

This is the experiment the fibre-type editor plots: isometric tetanus, twitch, isovelocity ramps,
sag, yield. Force (F0) = Af (FL FV + FPE2) + FPE1 (spec 1.1-1.2 with p = 1).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import kernel as kern
from .pack import type_rows
from .parameters import FiberParameters

__all__ = ["FIBER_COLUMNS", "simulate_fiber"]

#: Output keys (and CSV columns of ``vm-studio fiber-test``), in order.
FIBER_COLUMNS = (
    "time_s",
    "f_env",
    "L",
    "V",
    "f_int",
    "f_eff",
    "L_eff",
    "S",
    "Y",
    "Af",
    "FL",
    "FV",
    "FPE1",
    "FPE2",
    "force_F0",
)


def _vector(name: str, value: ArrayLike, n: int) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    arr = arr.reshape(-1)
    if arr.shape[0] != n:
        raise ValueError(f"{name} must be a number or have one value per time ({n}), got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains non-finite values")
    return np.ascontiguousarray(arr)


def simulate_fiber(
    fiber_params: FiberParameters,
    times_s: ArrayLike,
    f_env_f05: ArrayLike,
    length_l0: ArrayLike,
    velocity_l0_per_s: ArrayLike | None = None,
) -> dict[str, NDArray[np.float64]]:
    """Run the isolated-fibre protocol.

    Parameters
    ----------
    fiber_params : FiberParameters
        The fibre type (time constants in s) and the database globals; ``lmax_l0`` scales FPE1.
    times_s : array
        Strictly increasing sample times in s; the integration step is the sample spacing.
    f_env_f05 : float or array
        Firing frequency in f0.5 units; right-continuous (f_env[k] holds on [t_k, t_k+1)).
    length_l0 : float or array
        Fascicle length in L0, linear between samples.
    velocity_l0_per_s : float or array, optional
        Fascicle velocity in L0/s, right-continuous; default: the slope of the length on the
        following interval (last sample: the previous interval's slope).

    Returns
    -------
    dict of numpy arrays keyed by :data:`FIBER_COLUMNS`.

    Notes
    -----
    Starts from rest: f_int = f_eff = 0, L_eff = L(0), S = aS1 (S = 1 if aS1 = aS2), Y = 1. The unit
    states are advanced with the same RK4 code as the musculotendon block (vm_studio.core.kernel).
    """
    if not isinstance(fiber_params, FiberParameters):
        raise TypeError(f"simulate_fiber needs FiberParameters, got {type(fiber_params).__name__}")
    times = np.ascontiguousarray(np.asarray(times_s, dtype=np.float64).reshape(-1))
    n = times.shape[0]
    if n < 1 or not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0.0):
        raise ValueError("times_s must be a non-empty, strictly increasing array of finite times in s")
    f_env = _vector("f_env_f05", f_env_f05, n)
    if np.any(f_env < 0.0):
        raise ValueError("f_env_f05 must be >= 0")
    length = _vector("length_l0", length_l0, n)
    if np.any(length <= 0.0):
        raise ValueError("length_l0 must be > 0")
    if velocity_l0_per_s is None:
        if n > 1:
            slope = np.diff(length) / np.diff(times)
            velocity = np.ascontiguousarray(np.append(slope, slope[-1]))
        else:
            velocity = np.zeros(1)
    else:
        velocity = _vector("velocity_l0_per_s", velocity_l0_per_s, n)
    c = fiber_params.coefficients
    tpar = np.ascontiguousarray(type_rows(lambda k: np.array([c[k]]), 1))
    g = fiber_params.globals
    gpar = np.array([g["viscosity_f0_s_per_l0"], g["c1"], g["k1"], g["lr1"], g["c2"], g["k2"], g["lr2"]])
    out = np.zeros((n, len(FIBER_COLUMNS)))
    kern.run_fiber(times, f_env, length, velocity, tpar, gpar, float(fiber_params.lmax_l0), out)
    return {name: out[:, i].copy() for i, name in enumerate(FIBER_COLUMNS)}
