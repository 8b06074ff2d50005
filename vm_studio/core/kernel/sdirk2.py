"""Scheme "sdirk2": RK4 motor units and Newton-iterated SDIRK2 mechanics, one muscle per call."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._jit import (
    jit,
)
from ..elements import (
    af_power,
    fse_slope,
    yield_target,
)
from ..ranges import (
    FASCICLE_LENGTH_MIN_L0,
)
from .common import (
    _continuous_activations,
    _f_env,
    _stop_fascicle,
    _stopped,
    _ueff_rk4,
)
from .constants import (
    GAMMA,
    MECH_OMEGA_H,
    MECH_ZETA_MAX,
)
from .layout import (
    M_CT,
    M_K,
    M_KT,
    M_L0,
    M_L0T,
    M_LRT,
    M_MODE,
    MODE_CONTINUOUS,
    MODE_FES,
    MODE_NATURAL,
    S_FCE_F0,
    S_FORCE_F0,
    S_GL,
    S_GV,
    S_L,
    S_PPREV,
    S_STIMPREV,
    S_UEFF,
    S_UPREV,
    S_V,
    T_AF,
    T_CY,
    T_NF0,
    T_NF1,
    T_TL,
    T_TY,
    T_VY,
    T_YIELD_ON,
    U_PCSA,
    U_THRESHOLD,
    X_AF,
    X_FEFF,
    X_FENV,
    X_FINT,
    X_LEFF,
    X_SAG,
    X_YIELD,
    Y_A,
    Y_ANEW,
    Y_EHALF,
    Y_TARGET,
    Y_YIELD,
)
from .mechanics import (
    _mech_substeps,
    _solve_stage,
    mechanics_residual,
)
from .units_rk4 import (
    _advance_unit,
    _substeps,
)


# Not inlined: one call per muscle step, and inlining it lengthened the cold compile
# (docs/numerics.md, "Compile time").
@jit
def _sdirk2_steps(
    m: int,
    n: int,
    h_total: float,
    f_a: float,
    f_b: float,
    l_l0: float,
    v: float,
    p0: float,
    p1_m: float,
    mpar: NDArray[np.float64],
    tpar: NDArray[np.float64],
    tstate: NDArray[np.float64],
    t_lo: int,
    t_hi: int,
) -> tuple[float, float]:
    """n equal SDIRK2 steps over the fraction [f_a, f_b] of the step (length h_total): path and A_t
    interpolated linearly between step start (p0, Y_A) and end (p1_m, Y_ANEW). Returns (L, V)."""
    h = h_total / n
    gdt = GAMMA * h
    for j in range(n):
        f_stage = f_a + (f_b - f_a) * (j + GAMMA) / n
        v1 = _solve_stage(
            m,
            l_l0,
            v,
            gdt,
            p0 + f_stage * (p1_m - p0),
            1.0 - f_stage,
            f_stage,
            v,
            mpar,
            tpar,
            tstate,
            t_lo,
            t_hi,
        )
        lc = l_l0 + (1.0 - GAMMA) * h * v1
        vc = v + (1.0 - GAMMA) / GAMMA * (v1 - v)
        f_end = f_a + (f_b - f_a) * (j + 1.0) / n
        p_end = p1_m if f_end == 1.0 else p0 + f_end * (p1_m - p0)
        v = _solve_stage(m, lc, vc, gdt, p_end, 1.0 - f_end, f_end, v1, mpar, tpar, tstate, t_lo, t_hi)
        l_l0 = lc + gdt * v
        if l_l0 < FASCICLE_LENGTH_MIN_L0:  # the fascicle's hard stop (_stop_fascicle)
            l_l0, v = _stop_fascicle(l_l0, v)
    return l_l0, v


@jit
def _step_muscle_implicit(
    m: int,
    dt: float,
    u1: float,
    p1_m: float,
    s1_pps: float,
    mpar: NDArray[np.float64],
    tpar: NDArray[np.float64],
    upar: NDArray[np.float64],
    utype: NDArray[np.int64],
    tstart: NDArray[np.int64],
    ustart: NDArray[np.int64],
    mstate: NDArray[np.float64],
    ustate: NDArray[np.float64],
    tstate: NDArray[np.float64],
) -> None:
    """Scheme "sdirk2": one step dt of muscle m, RK4 motor units + Newton-iterated SDIRK2 mechanics, to
    the end-of-step inputs (u1, p1_m, s1_pps), linear from the last tick's.

    One function per step on purpose: helpers take and return scalars, since an array handed to a
    compiled helper costs reference-count atomics per call (docs/numerics.md, speed layout)."""
    l_n = mstate[m, S_L]
    v_n = mstate[m, S_V]
    u0 = mstate[m, S_UPREV]
    p0 = mstate[m, S_PPREV]
    s0 = mstate[m, S_STIMPREV]
    mode = int(mpar[m, M_MODE])
    use_leff = mode in (MODE_NATURAL, MODE_FES)
    du = (u1 - u0) / dt
    ds = (s1_pps - s0) / dt
    t_lo = tstart[m]
    t_hi = tstart[m + 1]
    # Yield depends only on V, so one state per fibre type (3.1.5) equals one per unit (4.0). Spec 6 says
    # VM 4.0 hard-codes TY = 200 ms and ignores cY <= 0.001; VM Studio uses the database TY and cY != 0
    # in every mode (identical for the shipped databases, TY = 200 ms), so editing TY is never ignored.
    for ti in range(t_lo, t_hi):
        if tpar[ti, T_YIELD_ON] != 0.0:
            tstate[ti, Y_TARGET] = yield_target(v_n, tpar[ti, T_CY], tpar[ti, T_VY])
            tstate[ti, Y_EHALF] = math.exp(-0.5 * dt / tpar[ti, T_TY])
        else:
            tstate[ti, Y_TARGET] = 1.0
            tstate[ti, Y_EHALF] = 1.0
        tstate[ti, Y_ANEW] = 0.0
    # natural-continuous activation filter (spec 6), RK4 with the interpolated activation
    ueff = mstate[m, S_UEFF]
    if mode == MODE_CONTINUOUS:
        ueff = _ueff_rk4(ueff, u0, u1, dt)
        mstate[m, S_UEFF] = ueff
    l_end = l_n + v_n * dt
    for ku in range(ustart[m], ustart[m + 1]):
        ti = utype[ku]
        fint = ustate[ku, X_FINT]
        feff = ustate[ku, X_FEFF]
        leff = ustate[ku, X_LEFF]
        sag = ustate[ku, X_SAG]
        threshold = upar[ku, U_THRESHOLD]
        n_sub = 1
        if use_leff:
            n_sub = _substeps(dt, l_n, l_end, leff, ustate[ku, X_AF], tpar[ti, T_TL])
        yn = tstate[ti, Y_YIELD]
        fint, feff, leff, sag = _advance_unit(
            dt,
            n_sub,
            mode,
            u0,
            du,
            s0,
            ds,
            threshold,
            l_n,
            v_n,
            tstate[ti, Y_TARGET],
            yn,
            tstate[ti, Y_EHALF],
            tpar[ti, T_TY],
            tpar,
            ti,
            use_leff,
            fint,
            feff,
            leff,
            sag,
        )
        eh = tstate[ti, Y_EHALF]
        y_end = tstate[ti, Y_TARGET] + (yn - tstate[ti, Y_TARGET]) * (eh * eh)
        if not use_leff:
            leff = _stopped(l_end)  # VM 4.0 modes: nf uses the (predicted end-of-step) fascicle length
        z = af_power(feff, leff, y_end, sag, tpar[ti, T_AF], tpar[ti, T_NF0], tpar[ti, T_NF1])
        af_value = 1.0 - math.exp(-z)
        ustate[ku, X_FINT] = fint
        ustate[ku, X_FEFF] = feff
        ustate[ku, X_LEFF] = leff
        ustate[ku, X_SAG] = sag
        ustate[ku, X_AF] = af_value
        ustate[ku, X_FENV] = _f_env(mode, u1, s1_pps, threshold, tpar, ti)
        ustate[ku, X_YIELD] = y_end
        if mode != MODE_CONTINUOUS:
            tstate[ti, Y_ANEW] += upar[ku, U_PCSA] * af_value
    if mode == MODE_CONTINUOUS:
        _continuous_activations(m, ueff, upar, utype, ustart, ustate, tstate)
    # SDIRK2 mechanics (spec 5.3) in n_mech sub-steps with the path at the end of the step
    k = mpar[m, M_K]
    # stiffness: the previous step's end state, or the tendon at the predicted end of this step if stiffer
    # (a slack tendon pulled taut within the step)
    lt_end = (p1_m - l_end * mpar[m, M_L0]) / mpar[m, M_L0T]
    jl_pred = (
        -k * fse_slope(lt_end, mpar[m, M_CT], mpar[m, M_KT], mpar[m, M_LRT]) * mpar[m, M_L0] / mpar[m, M_L0T]
    )
    jl = k * mstate[m, S_GL]
    if jl_pred < jl:
        jl = jl_pred
    n_mech = _mech_substeps(dt, jl, k * mstate[m, S_GV], MECH_OMEGA_H, MECH_ZETA_MAX)
    l_new, v_new = _sdirk2_steps(m, n_mech, dt, 0.0, 1.0, l_n, v_n, p0, p1_m, mpar, tpar, tstate, t_lo, t_hi)
    _g, _gl, _gv, f_se, f_ce = mechanics_residual(
        m, l_new, v_new, p1_m, 0.0, 1.0, mpar, tpar, tstate, t_lo, t_hi
    )
    # yield: the exact decay towards the mean of the targets at V_n and V_new (second order in dt, as in
    # the "ros2" family); the units' Af above used the target at V_n
    for ti in range(t_lo, t_hi):
        if tpar[ti, T_YIELD_ON] != 0.0:
            eh = tstate[ti, Y_EHALF]
            y_t = 0.5 * (tstate[ti, Y_TARGET] + yield_target(v_new, tpar[ti, T_CY], tpar[ti, T_VY]))
            tstate[ti, Y_YIELD] = y_t + (tstate[ti, Y_YIELD] - y_t) * (eh * eh)
    for ku in range(ustart[m], ustart[m + 1]):
        ustate[ku, X_YIELD] = tstate[utype[ku], Y_YIELD]
    mstate[m, S_GL] = _gl  # the stiffness of the end state decides the next step's mechanics sub-steps
    mstate[m, S_GV] = _gv
    mstate[m, S_L] = l_new
    mstate[m, S_V] = v_new
    mstate[m, S_UPREV] = u1
    mstate[m, S_PPREV] = p1_m
    mstate[m, S_STIMPREV] = s1_pps
    mstate[m, S_FORCE_F0] = f_se
    mstate[m, S_FCE_F0] = f_ce
    for ti in range(t_lo, t_hi):
        tstate[ti, Y_A] = tstate[ti, Y_ANEW]
