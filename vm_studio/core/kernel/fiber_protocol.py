"""Isolated-fibre protocol: one unit of one fibre type with the fascicle length prescribed."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._jit import (
    jit,
)
from ..elements import (
    af_power,
    fpe1,
    fpe2,
    fv,
    yield_target,
)
from .layout import (
    MODE_DIRECT,
    T_AF,
    T_AS1,
    T_AV0,
    T_AV1,
    T_AV2,
    T_BETA,
    T_BV,
    T_CV0,
    T_CV1,
    T_CY,
    T_NF0,
    T_NF1,
    T_OMEGA,
    T_RHO,
    T_SAG_ON,
    T_TL,
    T_TY,
    T_VMAX,
    T_VY,
    T_YIELD_ON,
)
from .units_rk4 import (
    _advance_unit,
    _substeps,
)


@jit
def run_fiber(
    times_s: NDArray[np.float64],
    f_env: NDArray[np.float64],
    length_l0: NDArray[np.float64],
    velocity: NDArray[np.float64],
    tpar: NDArray[np.float64],
    gpar: NDArray[np.float64],
    lmax_l0: float,
    out: NDArray[np.float64],
) -> None:
    """Isolated-fibre protocol: one unit of type row 0 of tpar, prescribed L(t) (linear between samples),
    V and f_env right-continuous. gpar = (eta, c1, k1, lr1, c2, k2, lr2). Fills out[n, 15] = t, f_env,
    L, V, f_int, f_eff, L_eff, S, Y, Af, FL, FV, FPE1, FPE2, force (the columns of core.FIBER_COLUMNS)."""
    ti = 0
    fint = 0.0
    feff = 0.0
    leff = length_l0[0]
    sag = tpar[ti, T_AS1] if tpar[ti, T_SAG_ON] != 0.0 else 1.0
    y = 1.0
    af_value = 0.0
    n = times_s.shape[0]
    for k in range(n):
        l_k = length_l0[k]
        v_k = velocity[k]
        z = af_power(feff, leff, y, sag, tpar[ti, T_AF], tpar[ti, T_NF0], tpar[ti, T_NF1])
        af_value = 1.0 - math.exp(-z)
        lb = l_k ** tpar[ti, T_BETA]
        f_l = math.exp(-(abs((lb - 1.0) / tpar[ti, T_OMEGA]) ** tpar[ti, T_RHO]))
        f_v = fv(
            v_k,
            l_k,
            tpar[ti, T_VMAX],
            tpar[ti, T_CV0],
            tpar[ti, T_CV1],
            tpar[ti, T_AV0],
            tpar[ti, T_AV1],
            tpar[ti, T_AV2],
            tpar[ti, T_BV],
        )
        p1 = fpe1(l_k, v_k, lmax_l0, gpar[1], gpar[2], gpar[3], gpar[0])
        p2 = fpe2(l_k, gpar[4], gpar[5], gpar[6])
        out[k, 0] = times_s[k]
        out[k, 1] = f_env[k]
        out[k, 2] = l_k
        out[k, 3] = v_k
        out[k, 4] = fint
        out[k, 5] = feff
        out[k, 6] = leff
        out[k, 7] = sag
        out[k, 8] = y
        out[k, 9] = af_value
        out[k, 10] = f_l
        out[k, 11] = f_v
        out[k, 12] = p1
        out[k, 13] = p2
        out[k, 14] = af_value * (f_l * f_v + p2) + p1
        if k == n - 1:
            break
        dt = times_s[k + 1] - times_s[k]
        lslope = (length_l0[k + 1] - l_k) / dt
        if tpar[ti, T_YIELD_ON] != 0.0:
            ytgt = yield_target(v_k, tpar[ti, T_CY], tpar[ti, T_VY])
            ehalf = math.exp(-0.5 * dt / tpar[ti, T_TY])
        else:
            ytgt = 1.0
            ehalf = 1.0
        n_sub = _substeps(dt, l_k, length_l0[k + 1], leff, af_value, tpar[ti, T_TL])
        fint, feff, leff, sag = _advance_unit(
            dt,
            n_sub,
            MODE_DIRECT,
            f_env[k],
            0.0,
            0.0,
            0.0,
            0.0,
            l_k,
            lslope,
            ytgt,
            y,
            ehalf,
            tpar[ti, T_TY],
            tpar,
            ti,
            True,
            fint,
            feff,
            leff,
            sag,
        )
        y = ytgt + (y - ytgt) * (ehalf * ehalf)
