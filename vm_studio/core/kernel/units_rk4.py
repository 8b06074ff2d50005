"""Motor-unit states advanced with classical RK4 (scheme "sdirk2"; spec 1.1 items 6-8, 10)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._jit import (
    jit,
)
from ..elements import (
    af_power,
)
from .common import (
    _f_env,
    _stopped,
)
from .constants import (
    _MAX_SUBSTEPS,
)
from .layout import (
    T_AF,
    T_AS1,
    T_AS2,
    T_NF0,
    T_NF1,
    T_SAG_ON,
    T_TF1,
    T_TF2,
    T_TF3,
    T_TF4,
    T_TL,
    T_TS,
)


@jit
def _unit_rates(
    fenv: float,
    l_l0: float,
    y: float,
    fint: float,
    feff: float,
    leff: float,
    sag: float,
    tpar: NDArray[np.float64],
    ti: int,
    use_leff: bool,
    inv_h: float,
) -> tuple[float, float, float, float]:
    """Time derivatives of (f_int, f_eff, L_eff, S) of one unit (spec 1.1 items 6-8, 10) for an RK4
    (sub-)step of length 1/inv_h.

    The L_eff rate is limited to |L - L_eff| inv_h: it exceeds that only where explicit RK4 is unstable
    (local rate 3 (L - L_eff)^2 / tau times h above 3; RK4's stability limit is 2.79), i.e. when even
    _MAX_SUBSTEPS sub-steps leave L_eff's time constant TL (1 - Af) far below the sub-step (Af within
    ~1e-7 of 1 and a length gap of a fraction of L0); L_eff then follows L within the sub-step instead of
    diverging. Never active in a resolved step."""
    lf = leff if use_leff else l_l0
    z = af_power(feff, lf, y, sag, tpar[ti, T_AF], tpar[ti, T_NF0], tpar[ti, T_NF1])
    one_minus_af = math.exp(-z)
    if fint >= feff:  # rising: both stages share the branch's Tf (spec 1.1 item 10)
        tf = tpar[ti, T_TF1] * l_l0 * l_l0 + tpar[ti, T_TF2] * fenv
    else:
        tf = (tpar[ti, T_TF3] + tpar[ti, T_TF4] * (1.0 - one_minus_af)) / _stopped(l_l0)
    inv_tf = 1.0 / tf
    dfint = (fenv - fint) * inv_tf
    dfeff = (fint - feff) * inv_tf
    dleff = 0.0
    if use_leff:
        gap = l_l0 - leff
        dleff = gap * gap * gap / (tpar[ti, T_TL] * one_minus_af)
        limit = abs(gap) * inv_h
        if dleff > limit:
            dleff = limit
        elif dleff < -limit:
            dleff = -limit
    dsag = 0.0
    if tpar[ti, T_SAG_ON] != 0.0:
        target = tpar[ti, T_AS1] if feff < 0.1 else tpar[ti, T_AS2]
        dsag = (target - sag) / tpar[ti, T_TS]
    return dfint, dfeff, dleff, dsag


@jit
def _advance_unit(
    dt: float,
    n_sub: int,
    mode: int,
    u0: float,
    du: float,
    s0: float,
    ds: float,
    threshold: float,
    l0: float,
    lslope: float,
    ytgt: float,
    yn: float,
    ehalf: float,
    ty: float,
    tpar: NDArray[np.float64],
    ti: int,
    use_leff: bool,
    fint: float,
    feff: float,
    leff: float,
    sag: float,
) -> tuple[float, float, float, float]:
    """RK4 over [0, dt] in n_sub equal sub-steps; inputs u(t) = u0 + du t, stim s0 + ds t,
    L(t) = l0 + lslope t, Y(t) = ytgt + (yn - ytgt) exp(-t/TY). Returns the new (f_int, f_eff, L_eff, S)."""
    h = dt / n_sub
    inv_h = 1.0 / h
    eh = ehalf
    if n_sub > 1 and ty > 0.0:
        eh = math.exp(-0.5 * h / ty)
    ecur = 1.0
    half = 0.5 * h
    for k in range(n_sub):
        ta = k * h
        tm = ta + half
        tb = ta + h
        ya = ytgt + (yn - ytgt) * ecur
        ym = ytgt + (yn - ytgt) * (ecur * eh)
        yb = ytgt + (yn - ytgt) * (ecur * eh * eh)
        la = l0 + lslope * ta
        lm = l0 + lslope * tm
        lb = l0 + lslope * tb
        fa = _f_env(mode, u0 + du * ta, s0 + ds * ta, threshold, tpar, ti)
        fm = _f_env(mode, u0 + du * tm, s0 + ds * tm, threshold, tpar, ti)
        fb = _f_env(mode, u0 + du * tb, s0 + ds * tb, threshold, tpar, ti)
        a1, b1, c1, d1 = _unit_rates(fa, la, ya, fint, feff, leff, sag, tpar, ti, use_leff, inv_h)
        a2, b2, c2, d2 = _unit_rates(
            fm,
            lm,
            ym,
            fint + half * a1,
            feff + half * b1,
            leff + half * c1,
            sag + half * d1,
            tpar,
            ti,
            use_leff,
            inv_h,
        )
        a3, b3, c3, d3 = _unit_rates(
            fm,
            lm,
            ym,
            fint + half * a2,
            feff + half * b2,
            leff + half * c2,
            sag + half * d2,
            tpar,
            ti,
            use_leff,
            inv_h,
        )
        a4, b4, c4, d4 = _unit_rates(
            fb, lb, yb, fint + h * a3, feff + h * b3, leff + h * c3, sag + h * d3, tpar, ti, use_leff, inv_h
        )
        sixth = h / 6.0
        fint = fint + sixth * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        feff = feff + sixth * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        leff = leff + sixth * (c1 + 2.0 * c2 + 2.0 * c3 + c4)
        sag = sag + sixth * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
        ecur = ecur * eh * eh
    return fint, feff, leff, sag


@jit
def _substeps(dt: float, l_a: float, l_b: float, leff: float, af_value: float, tl: float) -> int:
    """Number of RK4 sub-steps that keeps the L_eff equation's local rate times h below 1."""
    gap = max(abs(l_a - leff), abs(l_b - leff))
    one_minus_af = 1.0 - af_value
    if one_minus_af < 1e-300:
        one_minus_af = 1e-300
    rate_dt = 3.0 * gap * gap / (tl * one_minus_af) * dt
    if rate_dt <= 1.0:
        return 1
    if rate_dt > _MAX_SUBSTEPS:
        return _MAX_SUBSTEPS
    return int(rate_dt) + 1
