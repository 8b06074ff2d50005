"""Scalar helpers shared by the schemes: the fascicle's hard stop, firing envelope, logistic, exp(-r), the
continuous-mode activation filter.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._jit import (
    jit,
    jit_inline,
)
from ..elements import RECRUITMENT_FLOOR
from ..ranges import (
    FASCICLE_LENGTH_MIN_L0,
)
from .constants import (
    TAU_UEFF_FALL_S,
    TAU_UEFF_RISE_S,
)
from .layout import (
    MODE_DIRECT,
    MODE_FES,
    T_FHALF,
    T_FMAX,
    T_FMIN,
    U_THRESHOLD,
    X_AF,
    Y_ANEW,
)


@jit_inline
def _stopped(l_l0: float) -> float:
    """max(L, FASCICLE_LENGTH_MIN_L0): a fascicle length no shorter than the fascicle's hard stop
    (ranges.FASCICLE_LENGTH_MIN_L0). The state never lies below it; extrapolated lengths inside a step and
    Newton iterates may, and the element functions that divide by L or raise it to a power (FL, FPE2,
    Tf of the falling branch, nf) take the stop's value there instead of a non-finite one. The identity
    at every length of the normal regime."""
    return l_l0 if l_l0 > FASCICLE_LENGTH_MIN_L0 else FASCICLE_LENGTH_MIN_L0


@jit
def _f_env(
    mode: int, u: float, stim_pps: float, threshold: float, tpar: NDArray[np.float64], ti: int
) -> float:
    """Firing frequency of a unit in f0.5 (spec 4.4 natural, 4.5 FES, or given directly)."""
    if mode == MODE_DIRECT:
        return u
    if mode == MODE_FES:
        if u >= threshold:
            return stim_pps / tpar[ti, T_FHALF]  # type: ignore[no-any-return]  # an element of a float64 array is typed Any
        return 0.0
    on = threshold if threshold > RECRUITMENT_FLOOR else RECRUITMENT_FLOOR
    if u < on:
        return 0.0
    fmin = tpar[ti, T_FMIN]
    return fmin + (tpar[ti, T_FMAX] - fmin) * (u - threshold) / (1.0 - threshold)  # type: ignore[no-any-return]  # an element of a float64 array is typed Any


@jit_inline
def _stop_fascicle(l_l0: float, v: float) -> tuple[float, float]:
    """The fascicle's hard stop (ranges.FASCICLE_LENGTH_MIN_L0) for a step that ends at L below it: the
    step ends at the stop, moving outward or at rest (V = max(V, 0)), an inelastic stop. Returns (L, V).
    Reached only with the CE force clipped at 0 (spec 1.2) and the tendon slack, where nothing else in the
    model would stop the fascicle before zero length."""
    return FASCICLE_LENGTH_MIN_L0, (v if v > 0.0 else 0.0)


# ----------------------------------------------------------------------------------------------------
@jit_inline
def _logistic(x: float) -> float:
    """logistic(x) = 1 / (1 + e^-x), as elements.logistic (same operations), inlined: a call from the
    step's loop over muscles costs more than the function."""
    if x >= 0.0:
        return 1.0 / (1.0 + math.exp(-x))
    e = math.exp(x)
    return e / (1.0 + e)


@jit_inline
def _exp_neg_taylor(r: float) -> float:
    """exp(-r) for 0 <= r <= 1/16: degree-7 Taylor polynomial (relative error < 6e-15)."""
    c = 1.0 / 120.0 - r * (1.0 / 720.0 - r * (1.0 / 5040.0))
    return 1.0 - r * (1.0 - r * (0.5 - r * (1.0 / 6.0 - r * (1.0 / 24.0 - r * c))))


@jit_inline
def _exp_neg(r: float) -> float:
    """exp(-r) for r >= 0: :func:`_exp_neg_taylor` for r <= 1/16, else math.exp (only the scalar unit
    path gets there). r = dt/Tf is in (0.005, 0.05) at dt = 1 ms."""
    if r <= 0.0625:
        return _exp_neg_taylor(r)
    return math.exp(-r)


@jit_inline
def _ueff_rk4(ueff: float, u0: float, u1: float, dt: float) -> float:
    """Natural-continuous activation filter U_eff (spec 6) over one step, classical RK4 with the
    activation linear from u0 to u1; rising/falling time constants TAU_UEFF_RISE_S / _FALL_S."""
    half = 0.5 * dt
    um = 0.5 * (u0 + u1)
    k1 = (u0 - ueff) / (TAU_UEFF_RISE_S if u0 >= ueff else TAU_UEFF_FALL_S)
    y2 = ueff + half * k1
    k2 = (um - y2) / (TAU_UEFF_RISE_S if um >= y2 else TAU_UEFF_FALL_S)
    y3 = ueff + half * k2
    k3 = (um - y3) / (TAU_UEFF_RISE_S if um >= y3 else TAU_UEFF_FALL_S)
    y4 = ueff + dt * k3
    k4 = (u1 - y4) / (TAU_UEFF_RISE_S if u1 >= y4 else TAU_UEFF_FALL_S)
    return ueff + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@jit
def _continuous_activations(
    m: int,
    ueff: float,
    upar: NDArray[np.float64],
    utype: NDArray[np.int64],
    ustart: NDArray[np.int64],
    ustate: NDArray[np.float64],
    tstate: NDArray[np.float64],
) -> None:
    """Natural-continuous mode (spec 6): adds to Y_ANEW the per-type activations A_t = U_eff sum_u w_u Af_u,
    w_u = (U_eff - theta_u)+ / sum_s (U_eff - theta_s)+ over the muscle's units (both schemes; a call
    with arrays, made only in this mode)."""
    weight_sum = 0.0
    for ku in range(ustart[m], ustart[m + 1]):
        excess = ueff - upar[ku, U_THRESHOLD]
        if excess > 0.0:
            weight_sum += excess
    denominator = weight_sum if weight_sum > 0.0 else 1.0
    for ku in range(ustart[m], ustart[m + 1]):
        excess = ueff - upar[ku, U_THRESHOLD]
        if excess > 0.0:
            tstate[utype[ku], Y_ANEW] += ueff * excess / denominator * ustate[ku, X_AF]
