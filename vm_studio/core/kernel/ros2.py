"""Scheme "ros2" / "ros2_resolved": one step of every Rosenbrock-family muscle of a batch; mechanics caches
(prime) and input jumps.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._jit import (
    jit,
    jit_inline,
)
from ..ranges import (
    FASCICLE_LENGTH_MIN_L0,
)
from ..vmath import (
    vexp,
)
from .common import (
    _continuous_activations,
    _f_env,
    _logistic,
    _stop_fascicle,
    _stopped,
    _ueff_rk4,
)
from .constants import (
    GAMMA_ROS2,
    GAMMA_ROS2_RESOLVED,
    LANES_MIN_MUSCLES,
    MECH_ZETA_MAX,
    ROS2_OMEGA_H,
    ROS2_RESOLVED_OMEGA_H,
)
from .layout import (
    M_C1,
    M_C2,
    M_CT,
    M_ETA,
    M_K,
    M_K1,
    M_K2,
    M_KT,
    M_L0,
    M_L0T,
    M_LMAX,
    M_LR1,
    M_LR2,
    M_LRT,
    M_MODE,
    MODE_CONTINUOUS,
    MODE_FES,
    MODE_NATURAL,
    S_ERR_L,
    S_ERR_V,
    S_FCE_F0,
    S_FORCE_F0,
    S_FSE_LT,
    S_G,
    S_GL,
    S_GP,
    S_GV,
    S_L,
    S_NMECH,
    S_P1,
    S_P1L,
    S_P1LL,
    S_PPREV,
    S_STIMPREV,
    S_UEFF,
    S_UPREV,
    S_V,
    SCHEME_AUTO_RESOLVED,
    SCHEME_ROS2,
    SCHEME_ROS2_RESOLVED,
    T_AS1,
    T_AS2,
    T_AV0,
    T_AV1,
    T_AV2,
    T_BETA,
    T_BV,
    T_CV0,
    T_CV1,
    T_CY,
    T_FMIN,
    T_OMEGA,
    T_RHO,
    T_SAG_ON,
    T_TF1,
    T_TF2,
    T_TF3,
    T_TF4,
    T_TL,
    T_TS,
    T_TY,
    T_VMAX,
    T_VY,
    T_YIELD_ON,
    U_FSLOPE,
    U_INV_FHALF,
    U_PCSA,
    U_THRESHOLD,
    X_AF,
    X_AFPREV,
    X_FEFF,
    X_FENV,
    X_FINT,
    X_IN_ESAG,
    X_IN_L,
    X_IN_MODE,
    X_IN_S0,
    X_IN_S1,
    X_IN_STEP,
    X_IN_U0,
    X_IN_U1,
    X_IN_V,
    X_IN_YEND,
    X_LEFF,
    X_ML_CLIP,
    X_ML_DL,
    X_ML_DV,
    X_ML_FT,
    X_ML_L,
    X_ML_LG,
    X_ML_LG1,
    X_ML_NSUB,
    X_ML_ON,
    X_ML_PRE,
    X_ML_SP,
    X_ML_SP1,
    X_ML_SP2,
    X_ML_V,
    X_ML_X1,
    X_ML_XSE,
    X_ML_XSE2,
    X_SAG,
    X_SLOW,
    X_TL_BETA,
    X_TL_FL,
    X_TL_FLL,
    X_TL_L,
    X_TL_OMEGA,
    X_TL_RHO,
    X_YIELD,
    Y_A,
    Y_ANEW,
    Y_ASUB,
    Y_DT,
    Y_EHALF,
    Y_ESAG,
    Y_FL,
    Y_FLL,
    Y_GA,
    Y_TARGET,
    Y_YIELD,
)
from .mechanics import (
    _fpe2_pair,
    _fv_branch,
    _fv_slopes,
    _mech_substeps,
    _mech_substeps_resolved,
    _vfl_pair,
    _vsoftplus_logistic,
)
from .units_exp import (
    _advance_unit_exp,
    _advance_units_vectorised,
    _af_vectorised,
)

# Speed layout (docs/numerics.md, "Speed layout of the ros2 step"): the helpers called inside the unit
# loops take and return scalars only; the unit phases and the lanes' loops take the arrays once per
# step; the inlined mechanics helpers that take arrays (_substep_start, _ros2_stage2, _se_argument) are
# given the step's arguments, which the entry points pass as unowned views (no reference counting).


@jit_inline
def _yield_target(v_l0_per_s: float, cy: float, vy: float) -> float:
    """The yield target 1 - cY (1 - exp(-|V|/VY)) (spec 1.1 item 9) with the libm-free exp (vmath)."""
    return 1.0 - cy * (1.0 - vexp(-abs(v_l0_per_s) / vy))


@jit_inline
def _substep_start(tstate: NDArray[np.float64], t_lo: int, t_hi: int, last: bool, frac: float) -> float:
    """A_t at the end of a mechanics sub-step into Y_ASUB (linear over the step from Y_A to Y_ANEW, frac
    of the way; exactly Y_ANEW on the last), and sum over the types of Y_GA (Y_ANEW - Y_A), the CE force's
    change with A_t over the step at fixed (L, V) (F0)."""
    ga_dot = 0.0
    for ti in range(t_lo, t_hi):
        a_0 = tstate[ti, Y_A]
        a_1 = tstate[ti, Y_ANEW]
        tstate[ti, Y_ASUB] = a_1 if last else a_0 + frac * (a_1 - a_0)
        ga_dot += tstate[ti, Y_GA] * (a_1 - a_0)
    return ga_dot


@jit_inline
def _ros2_stage1(
    h: float, gh: float, ft: float, k_g_n: float, jl: float, jv: float, l_s: float, v_s: float
) -> tuple[float, float, float, float, float]:
    """The first ROS2 stage of a mechanics sub-step h from (l_s, v_s): W = I - gamma h J,
    J = [[0, 1], [jl, jv]] (gh = gamma h), K G = k_g_n and d(K G)/dt = ft at the start. Returns
    (1/det W, k1 in V, k1 in L, and the second stage's point L2 = l_s + h k1l, V2 = v_s + h k1v)."""
    inv_det = 1.0 / (1.0 - gh * jv - gh * gh * jl)
    k1v = (k_g_n + gh * ft + gh * jl * v_s) * inv_det
    k1l = v_s + gh * k1v
    return inv_det, k1v, k1l, l_s + h * k1l, v_s + h * k1v


@jit_inline
def _ros2_stage2(
    h: float,
    gh: float,
    ft: float,
    jl: float,
    l_s: float,
    v_s: float,
    lengthening: bool,
    inv_det: float,
    k1v: float,
    k1l: float,
    l2: float,
    v2: float,
    sp2: float,
    m: int,
    mpar: NDArray[np.float64],
    mstate: NDArray[np.float64],
    tpar: NDArray[np.float64],
    tstate: NDArray[np.float64],
    t_lo: int,
    t_hi: int,
) -> tuple[float, float, float, float, bool]:
    """The second ROS2 stage of muscle m after :func:`_ros2_stage1`, and the sub-step's result. The stage
    is at the END of the sub-step (path p_end, A_t = Y_ASUB) with FV on the branch ``lengthening``; there
    FSE (cT kT sp2, sp2 the softplus of its argument at L2 and p_end), FPE2 and FV are exact, FL (linear)
    and FPE1 (quadratic) Taylor-expanded about the cached length S_L (|dL| ~ |V| h; error below O(h^3)).
    Returns (L, V) at the sub-step's end (the fascicle's hard stop applied), the embedded error
    estimate (ROS2 minus y_s + h k1) in L and V, and whether the CE force was positive at the stage."""
    k = mpar[m, M_K]
    f_se2 = mpar[m, M_CT] * mpar[m, M_KT] * sp2
    dl = l2 - mstate[m, S_L]
    raw2 = mstate[m, S_P1] + dl * (mstate[m, S_P1L] + 0.5 * dl * mstate[m, S_P1LL]) + mpar[m, M_ETA] * v2
    p2s, _p2s_l = _fpe2_pair(_stopped(l2), mpar[m, M_C2], mpar[m, M_K2], mpar[m, M_LR2])  # may pass the stop
    for ti in range(t_lo, t_hi):
        a = tstate[ti, Y_ASUB]
        if a == 0.0:
            continue
        f_v = _fv_branch(
            lengthening, v2, l2, tpar[ti, T_VMAX], tpar[ti, T_CV0], tpar[ti, T_CV1],
            tpar[ti, T_AV0], tpar[ti, T_AV1], tpar[ti, T_AV2], tpar[ti, T_BV],
        )  # fmt: skip
        raw2 += a * ((tstate[ti, Y_FL] + tstate[ti, Y_FLL] * dl) * f_v + p2s)
    stage_on = raw2 > 0.0
    if raw2 < 0.0:
        raw2 = 0.0
    r_l = v2 - 2.0 * k1l
    k2v = (k * (f_se2 - raw2) - 2.0 * k1v - gh * ft + gh * jl * r_l) * inv_det
    k2l = r_l + gh * k2v
    l_new = l_s + h * (1.5 * k1l + 0.5 * k2l)
    v_new = v_s + h * (1.5 * k1v + 0.5 * k2v)
    d_l = 0.5 * h * (k1l + k2l)  # ROS2 minus the embedded y_s + h k1
    d_v = 0.5 * h * (k1v + k2v)
    if l_new < FASCICLE_LENGTH_MIN_L0:  # the fascicle's hard stop (_stop_fascicle)
        l_new, v_new = _stop_fascicle(l_new, v_new)
    return l_new, v_new, d_l, d_v, stage_on


@jit_inline
def _se_argument(p_m: float, l_l0: float, m: int, mpar: NDArray[np.float64]) -> float:
    """FSE's softplus argument (LT - LrT) / kT at path p_m (m) and fascicle length l_l0 (L0) of muscle m
    (spec 1.1 item 1, LT = (P - L L0) / L0T)."""
    return ((p_m - l_l0 * mpar[m, M_L0]) / mpar[m, M_L0T] - mpar[m, M_LRT]) / mpar[m, M_KT]  # type: ignore[no-any-return]  # an element of a float64 array is typed Any


# A redone attempt (pass (e) of _ros2_step) evaluates its stages and end point in place through these
# compiled functions, each a call: rare, and the step's code stays smaller than with them inlined.
@jit
def _ros2_stages(
    h: float,
    gh: float,
    ft: float,
    k_g_n: float,
    jl: float,
    jv: float,
    l_s: float,
    v_s: float,
    lengthening: bool,
    p_end: float,
    m: int,
    mpar: NDArray[np.float64],
    mstate: NDArray[np.float64],
    tpar: NDArray[np.float64],
    tstate: NDArray[np.float64],
    t_lo: int,
    t_hi: int,
) -> tuple[float, float, float, float, bool]:
    """Both ROS2 stages of a mechanics sub-step (:func:`_ros2_stage1`, :func:`_ros2_stage2`), the FSE
    softplus of the second evaluated in place (bit for bit its lane value)."""
    inv_det, k1v, k1l, l2, v2 = _ros2_stage1(h, gh, ft, k_g_n, jl, jv, l_s, v_s)
    sp2, _lg2 = _vsoftplus_logistic(_se_argument(p_end, l2, m, mpar))
    return _ros2_stage2(
        h, gh, ft, jl, l_s, v_s, lengthening, inv_det, k1v, k1l, l2, v2, sp2, m, mpar, mstate, tpar, tstate,
        t_lo, t_hi,
    )  # fmt: skip


@jit
def _end_softplus_call(x_se: float, x1: float) -> tuple[float, float, float, float]:
    """:func:`_vsoftplus_logistic` of the FSE and FPE1 arguments at an end point, as a call."""
    sp, lg = _vsoftplus_logistic(x_se)
    sp1, lg1 = _vsoftplus_logistic(x1)
    return sp, lg, sp1, lg1


@jit
def _vfl_pair_call(l_l0: float, omega: float, beta: float, rho: float) -> tuple[float, float]:
    """:func:`mechanics._vfl_pair` as a call."""
    return _vfl_pair(l_l0, omega, beta, rho)


# Compiled as its own function, not inlined: called once per round; inlined, the lanes' vectorised
# exp/log made the kernel's cold compile 145 s instead of 108 s (benchmarks/compile_time.py).
@jit
def _stage_lanes(ustate: NDArray[np.float64], m_lo: int, m_hi: int) -> None:
    """The second stage's FSE softplus of the lanes (see :func:`_ros2_step`): X_ML_SP2 from X_ML_XSE2
    for the muscle rows m_lo..m_hi-1, in a loop over contiguous columns that vectorises."""
    ut = ustate.T
    c_x = ut[X_ML_XSE2, m_lo:m_hi]
    c_sp = ut[X_ML_SP2, m_lo:m_hi]
    for j in range(m_hi - m_lo):
        sp, _lg = _vsoftplus_logistic(c_x[j])
        c_sp[j] = sp


# Compiled as its own function, not inlined: called once per round; inlined, the lanes' vectorised
# exp/log made the kernel's cold compile 145 s instead of 108 s (benchmarks/compile_time.py).
@jit
def _end_lanes(ustate: NDArray[np.float64], m_lo: int, m_hi: int, ty_lo: int, ty_hi: int) -> None:
    """The end-point transcendentals of the lanes (see :func:`_ros2_step`): softplus and logistic of
    X_ML_XSE and X_ML_X1 for the muscle rows m_lo..m_hi-1, FL and its slope at X_TL_L for the type rows
    ty_lo..ty_hi-1, in loops over contiguous columns (1-D views of the Fortran-ordered ustate, as in
    :func:`units_exp._advance_units_vectorised`) that vectorise."""
    ut = ustate.T
    c_xse = ut[X_ML_XSE, m_lo:m_hi]
    c_x1 = ut[X_ML_X1, m_lo:m_hi]
    c_sp = ut[X_ML_SP, m_lo:m_hi]
    c_lg = ut[X_ML_LG, m_lo:m_hi]
    c_sp1 = ut[X_ML_SP1, m_lo:m_hi]
    c_lg1 = ut[X_ML_LG1, m_lo:m_hi]
    for j in range(m_hi - m_lo):
        sp, lg = _vsoftplus_logistic(c_xse[j])
        sp1, lg1 = _vsoftplus_logistic(c_x1[j])
        c_sp[j] = sp
        c_lg[j] = lg
        c_sp1[j] = sp1
        c_lg1[j] = lg1
    c_l = ut[X_TL_L, ty_lo:ty_hi]
    c_om = ut[X_TL_OMEGA, ty_lo:ty_hi]
    c_be = ut[X_TL_BETA, ty_lo:ty_hi]
    c_rh = ut[X_TL_RHO, ty_lo:ty_hi]
    c_fl = ut[X_TL_FL, ty_lo:ty_hi]
    c_fll = ut[X_TL_FLL, ty_lo:ty_hi]
    for j in range(ty_hi - ty_lo):
        f_l, f_l_l = _vfl_pair(c_l[j], c_om[j], c_be[j], c_rh[j])
        c_fl[j] = f_l
        c_fll[j] = f_l_l


@jit
def _ros2_step(  # noqa: C901, PLR0915 - one compiled function per batch step, measured (docstring)
    n: int,
    dt: float,
    act: NDArray[np.float64],
    path: NDArray[np.float64],
    stim: NDArray[np.float64],
    prime: bool,
    schemes: NDArray[np.int64],
    m_lo: int,
    m_hi: int,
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
    """Schemes "ros2" and "ros2_resolved" (see the module docstring): advance every muscle m in
    m_lo..m_hi-1 whose scheme schemes[m] is of the Rosenbrock family (>= SCHEME_ROS2; the "auto" codes
    step on their base) by dt to the end-of-step inputs in row n of the [time, muscle] arrays act,
    path (m) and stim (pulses/s). Units of other muscles are not touched (their X_IN_STEP is 0), so a
    range of one muscle advances that muscle alone, with the arithmetic of a whole-batch call.

    With ``prime`` set, nothing is advanced: the mechanics caches (G and its partials, the Taylor data of
    FPE1 and FL) are filled for the current state, path S_PPREV and A_t = Y_A (after a reset), for EVERY
    muscle whatever its scheme ("sdirk2" muscles use S_GL / S_GV for their first sub-step count).

    One compiled function per batch step on purpose (measured): the unit phases run over all units of
    the batch in vectorisable loops, and every helper inside the unit loops takes and returns scalars
    only (array-taking helpers there cost reference-count atomics per call, 42 % of the step time when
    they were used); the mechanics' exp and log run in vectorised loops over the lanes, muscle and
    type rows of ustate (docs/numerics.md, speed layout of the "ros2" step)."""
    inv_dt = 1.0 / dt
    if not prime:
        # Motor units in phases over ALL units of the batch, so that the loops vectorise: (1) per muscle,
        # the per-type factors and the muscle's inputs broadcast to its units' X_IN_* columns; (2) the
        # common case of every unit (_advance_units_vectorised); (3) the few units flagged X_SLOW (a
        # recruitment, rise/fall or sag switch inside the step) again from their unchanged state with the
        # full _advance_unit_exp; (4) Af of every unit. Each unit's result is that of _advance_unit_exp.
        for m in range(m_lo, m_hi):
            if schemes[m] < SCHEME_ROS2:
                for ku in range(ustart[m], ustart[m + 1]):
                    ustate[ku, X_IN_STEP] = 0.0
                continue
            u0 = mstate[m, S_UPREV]
            u1 = act[n, m]
            s0 = mstate[m, S_STIMPREV]
            s1_pps = stim[n, m]
            v_n = mstate[m, S_V]
            mode = int(mpar[m, M_MODE])
            for ti in range(tstart[m], tstart[m + 1]):
                # per-type decay factors, recomputed when dt changes by more than the rounding jitter of
                # a time grid (a 1e-9 relative dt error is 1e-11 in Y and S)
                if abs(tstate[ti, Y_DT] - dt) > 1e-9 * dt:
                    tstate[ti, Y_DT] = dt
                    on_y = tpar[ti, T_YIELD_ON] != 0.0
                    tstate[ti, Y_EHALF] = math.exp(-0.5 * dt / tpar[ti, T_TY]) if on_y else 1.0
                    on_s = tpar[ti, T_SAG_ON] != 0.0
                    tstate[ti, Y_ESAG] = math.exp(-dt / tpar[ti, T_TS]) if on_s else 1.0
                tstate[ti, Y_ANEW] = 0.0  # Y_TARGET: the yield target at V_n (set at the previous step's end)
            if mode == MODE_CONTINUOUS:
                mstate[m, S_UEFF] = _ueff_rk4(mstate[m, S_UEFF], u0, u1, dt)
            l_n = mstate[m, S_L]
            for ku in range(ustart[m], ustart[m + 1]):
                ti = utype[ku]
                ustate[ku, X_IN_U0] = u0
                ustate[ku, X_IN_U1] = u1
                ustate[ku, X_IN_S0] = s0
                ustate[ku, X_IN_S1] = s1_pps
                ustate[ku, X_IN_L] = l_n
                ustate[ku, X_IN_V] = v_n
                ustate[ku, X_IN_MODE] = mode
                ustate[ku, X_IN_STEP] = 1.0
                ustate[ku, X_IN_ESAG] = tstate[ti, Y_ESAG]
                eh = tstate[ti, Y_EHALF]
                y_t = tstate[ti, Y_TARGET]
                ustate[ku, X_IN_YEND] = y_t + (tstate[ti, Y_YIELD] - y_t) * (eh * eh)
        ku_lo = ustart[m_lo]
        ku_hi = ustart[m_hi]
        _advance_units_vectorised(dt, inv_dt, upar, ustate, ku_lo, ku_hi)
        for ku in range(ku_lo, ku_hi):
            if ustate[ku, X_SLOW] == 0.0:
                continue
            ti = utype[ku]
            mode = int(ustate[ku, X_IN_MODE])
            use_leff = mode in (MODE_NATURAL, MODE_FES)
            l_n = ustate[ku, X_IN_L]
            v_n = ustate[ku, X_IN_V]
            af_n = ustate[ku, X_AF]
            fint, feff, leff, sag, f_end = _advance_unit_exp(
                dt, inv_dt, mode, ustate[ku, X_IN_U0], ustate[ku, X_IN_U1], ustate[ku, X_IN_S0],
                ustate[ku, X_IN_S1], upar[ku, U_THRESHOLD], upar[ku, U_FSLOPE], l_n, v_n, use_leff,
                ustate[ku, X_FINT], ustate[ku, X_FEFF], ustate[ku, X_LEFF], ustate[ku, X_SAG],
                af_n, ustate[ku, X_AFPREV], ustate[ku, X_IN_ESAG],
                tpar[ti, T_TF1], tpar[ti, T_TF2], tpar[ti, T_TF3], tpar[ti, T_TF4], tpar[ti, T_FMIN],
                upar[ku, U_INV_FHALF], tpar[ti, T_TL], tpar[ti, T_AS1], tpar[ti, T_AS2], tpar[ti, T_TS],
                tpar[ti, T_SAG_ON],
            )  # fmt: skip
            if not use_leff:
                leff = _stopped(l_n + v_n * dt)  # VM 4.0 modes: nf uses the predicted end-of-step length
            ustate[ku, X_FINT] = fint
            ustate[ku, X_FEFF] = feff
            ustate[ku, X_LEFF] = leff
            ustate[ku, X_SAG] = sag
            ustate[ku, X_AFPREV] = af_n
            ustate[ku, X_FENV] = f_end
            ustate[ku, X_YIELD] = ustate[ku, X_IN_YEND]
        _af_vectorised(upar, ustate, ku_lo, ku_hi)
    # Mechanics, in rounds over the mechanics sub-steps so that the transcendentals of the stages and
    # end points run in loops over contiguous lanes (ustate's X_ML_* rows are muscles, X_TL_* rows fibre
    # types). Pass (1), per muscle: A_t at the step end, the sub-step count n_sub (lane X_ML_NSUB; 0: the
    # muscle is not advanced here). Then round j = 0, 1, ... for the muscles with n_sub > j: (a) per
    # muscle, the first ROS2 stage of sub-step j; (b) over the lanes, the second stage's FSE softplus;
    # (c) per muscle, the second stage and the sub-step's end point; (d) over the lanes, the end point's
    # FSE / FPE1 softplus and logistic and each type's FL and slope; (e) per muscle, the rest of the end
    # evaluation (FV, G and its partials, the caches, the error estimate), a redone attempt (its values
    # evaluated in place, bit for bit those a lane would give) and, after the last sub-step, the step's
    # end. Priming is one round of (d)-(e) at the current state.
    n_rounds = 1 if prime else 0
    for m in range(m_lo, m_hi):
        t_lo = tstart[m]
        t_hi = tstart[m + 1]
        ustate[m, X_ML_PRE] = 0.0
        ustate[m, X_ML_NSUB] = 0.0
        # every lane computed in a round holds a valid argument (finite; L > 0), also for a muscle
        # that takes no part in it: plain Python would raise on a division by zero
        ustate[m, X_ML_XSE2] = 0.0
        ustate[m, X_ML_XSE] = 0.0
        ustate[m, X_ML_X1] = 0.0
        for ti in range(t_lo, t_hi):
            ustate[ti, X_TL_L] = 1.0
            ustate[ti, X_TL_OMEGA] = tpar[ti, T_OMEGA]
            ustate[ti, X_TL_BETA] = tpar[ti, T_BETA]
            ustate[ti, X_TL_RHO] = tpar[ti, T_RHO]
        if prime:
            v_n = mstate[m, S_V]
            for ti in range(t_lo, t_hi):
                tstate[ti, Y_ANEW] = tstate[ti, Y_A]
                on_y = tpar[ti, T_YIELD_ON] != 0.0
                tstate[ti, Y_TARGET] = _yield_target(v_n, tpar[ti, T_CY], tpar[ti, T_VY]) if on_y else 1.0
            ustate[m, X_ML_NSUB] = 1.0
            ustate[m, X_ML_CLIP] = 1.0 if mstate[m, S_FCE_F0] <= 0.0 else 0.0
            continue
        if schemes[m] < SCHEME_ROS2:
            continue
        resolved = schemes[m] == SCHEME_ROS2_RESOLVED or schemes[m] == SCHEME_AUTO_RESOLVED
        l_n = mstate[m, S_L]
        v_n = mstate[m, S_V]
        k = mpar[m, M_K]
        l0 = mpar[m, M_L0]
        l0t = mpar[m, M_L0T]
        p1_m = path[n, m]
        mode = int(mpar[m, M_MODE])
        if mode == MODE_CONTINUOUS:
            _continuous_activations(m, mstate[m, S_UEFF], upar, utype, ustart, ustate, tstate)
        else:
            # A_t = sum of PCSA x Af over the type's units, in unit order, accumulated in a register
            # over each run of units of one type: the same additions as one += per unit, without a
            # store-to-load chain through memory from each unit to the next
            ti_run = -1
            a_run = 0.0
            for ku in range(ustart[m], ustart[m + 1]):
                ti = utype[ku]
                if ti != ti_run:
                    if ti_run >= 0:
                        tstate[ti_run, Y_ANEW] = a_run
                    ti_run = ti
                    a_run = tstate[ti, Y_ANEW]
                a_run += upar[ku, U_PCSA] * ustate[ku, X_AF]
            if ti_run >= 0:
                tstate[ti_run, Y_ANEW] = a_run
        l_end = l_n + v_n * dt
        # Sub-steps: an underdamped, unresolved tendon-mass mode (the sub-stepping criterion of
        # "sdirk2" with omega h <= ROS2_OMEGA_H, and the tendon stiffness at the predicted step end if
        # stiffer) gets n_mech ROS2 sub-steps instead of one step (whose error constant is large there).
        jl_pred = -k * (mpar[m, M_CT] * _logistic(_se_argument(p1_m, l_end, m, mpar))) * l0  # = fse_slope
        jl_pred /= l0t
        jl_prev = k * mstate[m, S_GL]
        jl_min = jl_prev if jl_prev < jl_pred else jl_pred
        if resolved:
            n_mech = _mech_substeps_resolved(dt, jl_min, k * mstate[m, S_GV], ROS2_RESOLVED_OMEGA_H)
        else:
            n_mech = _mech_substeps(dt, jl_min, k * mstate[m, S_GV], ROS2_OMEGA_H, MECH_ZETA_MAX)
        n_sub = n_mech if n_mech > 1 else 1
        mstate[m, S_NMECH] = n_sub
        ustate[m, X_ML_NSUB] = n_sub
        ustate[m, X_ML_CLIP] = 1.0 if mstate[m, S_FCE_F0] <= 0.0 else 0.0  # F_CE clipped at 0 at the start
        mstate[m, S_ERR_L] = 0.0
        mstate[m, S_ERR_V] = 0.0
        if n_sub > n_rounds:
            n_rounds = n_sub
    j = 0
    while j < n_rounds:
        # (a) the first stage; muscles without a sub-step j keep their lanes' values (ignored); the
        # round's lanes span the muscles r_lo..r_hi-1 from the first to the last that take part. Fewer
        # than LANES_MIN_MUSCLES with a sub-step after this one: (e) advances them to their step's end
        # in place (the same bits), and this is the last round.
        r_lo = m_hi
        r_hi = m_lo
        n_next = 0
        for m in range(m_lo, m_hi):
            n_sub = int(ustate[m, X_ML_NSUB])
            ustate[m, X_ML_PRE] = 1.0 if j < n_sub else 0.0
            if n_sub > j + 1:
                n_next += 1
            if j >= n_sub:
                continue
            if m < r_lo:
                r_lo = m
            r_hi = m + 1
            if prime:  # the caches at A_t = Y_A (= Y_ANEW, pass 1)
                _substep_start(tstate, tstart[m], tstart[m + 1], True, 1.0)
                continue
            resolved = schemes[m] == SCHEME_ROS2_RESOLVED or schemes[m] == SCHEME_AUTO_RESOLVED
            k = mpar[m, M_K]
            p0 = mstate[m, S_PPREV]
            p1_m = path[n, m]
            last = j == n_sub - 1
            frac = (j + 1.0) / n_sub
            p_end = p1_m if last else p0 + frac * (p1_m - p0)
            h = dt / n_sub
            gh = (GAMMA_ROS2_RESOLVED if resolved else GAMMA_ROS2) * h
            ga_dot = _substep_start(tstate, tstart[m], tstart[m + 1], last, frac)
            ft = k * (mstate[m, S_GP] * (p1_m - p0) - ga_dot) * inv_dt  # d(K G)/dt at fixed (L, V)
            _i, _k1v, _k1l, l2, _v2 = _ros2_stage1(
                h, gh, ft, k * mstate[m, S_G], k * mstate[m, S_GL], k * mstate[m, S_GV], mstate[m, S_L],
                mstate[m, S_V],
            )  # fmt: skip
            ustate[m, X_ML_FT] = ft
            ustate[m, X_ML_XSE2] = _se_argument(p_end, l2, m, mpar)
        # (b)
        if not prime:
            _stage_lanes(ustate, r_lo, r_hi)
        # (c) the second stage and the end point
        for m in range(r_lo, r_hi):
            if ustate[m, X_ML_PRE] == 0.0:
                continue
            l_s = mstate[m, S_L]
            v_s = mstate[m, S_V]
            if prime:
                l_new = l_s
                v_new = v_s
                d_l = 0.0
                d_v = 0.0
                stage_on = False
                p_end = mstate[m, S_PPREV]
            else:
                n_sub = int(ustate[m, X_ML_NSUB])
                resolved = schemes[m] == SCHEME_ROS2_RESOLVED or schemes[m] == SCHEME_AUTO_RESOLVED
                k = mpar[m, M_K]
                p0 = mstate[m, S_PPREV]
                p1_m = path[n, m]
                last = j == n_sub - 1
                frac = (j + 1.0) / n_sub
                p_end = p1_m if last else p0 + frac * (p1_m - p0)
                h = dt / n_sub
                gh = (GAMMA_ROS2_RESOLVED if resolved else GAMMA_ROS2) * h
                ft = ustate[m, X_ML_FT]
                jl = k * mstate[m, S_GL]
                jv = k * mstate[m, S_GV]
                inv_det, k1v, k1l, l2, v2 = _ros2_stage1(h, gh, ft, k * mstate[m, S_G], jl, jv, l_s, v_s)
                l_new, v_new, d_l, d_v, stage_on = _ros2_stage2(
                    h, gh, ft, jl, l_s, v_s, v_s > 0.0, inv_det, k1v, k1l, l2, v2, ustate[m, X_ML_SP2], m,
                    mpar, mstate, tpar, tstate, tstart[m], tstart[m + 1],
                )  # fmt: skip
            ustate[m, X_ML_L] = l_new
            ustate[m, X_ML_V] = v_new
            ustate[m, X_ML_DL] = d_l
            ustate[m, X_ML_DV] = d_v
            ustate[m, X_ML_ON] = 1.0 if stage_on else 0.0
            ustate[m, X_ML_XSE] = _se_argument(p_end, l_new, m, mpar)
            ustate[m, X_ML_X1] = (l_new / mpar[m, M_LMAX] - mpar[m, M_LR1]) / mpar[m, M_K1]
            for ti in range(tstart[m], tstart[m + 1]):
                ustate[ti, X_TL_L] = l_new
        # (d) lanes of muscles without a sub-step j hold stale but finite values (computed, not used)
        if r_lo < r_hi:
            _end_lanes(ustate, r_lo, r_hi, tstart[r_lo], tstart[r_hi])
        # (e)
        for m in range(r_lo, r_hi):
            if ustate[m, X_ML_PRE] == 0.0:
                continue
            n_sub = int(ustate[m, X_ML_NSUB])
            resolved = schemes[m] == SCHEME_ROS2_RESOLVED or schemes[m] == SCHEME_AUTO_RESOLVED
            t_lo = tstart[m]
            t_hi = tstart[m + 1]
            k = mpar[m, M_K]
            l0 = mpar[m, M_L0]
            l0t = mpar[m, M_L0T]
            eta = mpar[m, M_ETA]
            lmax = mpar[m, M_LMAX]
            c1 = mpar[m, M_C1]
            k1 = mpar[m, M_K1]
            lr1 = mpar[m, M_LR1]
            c2 = mpar[m, M_C2]
            k2 = mpar[m, M_K2]
            lr2 = mpar[m, M_LR2]
            ct = mpar[m, M_CT]
            kt = mpar[m, M_KT]
            p0 = mstate[m, S_PPREV]
            jj = j
            while True:
                last = jj == n_sub - 1
                in_lanes = jj == j
                if prime:
                    p1_m = p0
                    p_end = p0
                    ft = 0.0
                else:
                    p1_m = path[n, m]
                    frac = (jj + 1.0) / n_sub
                    p_end = p1_m if last else p0 + frac * (p1_m - p0)
                    if in_lanes:
                        ft = ustate[m, X_ML_FT]
                    else:  # a sub-step after the last round, in place (pass (a)'s arithmetic)
                        ga_dot = _substep_start(tstate, t_lo, t_hi, last, frac)
                        ft = k * (mstate[m, S_GP] * (p1_m - p0) - ga_dot) * inv_dt
                h = dt / n_sub
                gh = (GAMMA_ROS2_RESOLVED if resolved else GAMMA_ROS2) * h
                l_s = mstate[m, S_L]  # the sub-step's start (the caches refer to it)
                v_s = mstate[m, S_V]
                k_g_n = k * mstate[m, S_G]
                jl = k * mstate[m, S_GL]
                jv = k * mstate[m, S_GV]
                lengthening = v_s > 0.0
                clipped = ustate[m, X_ML_CLIP] != 0.0  # F_CE clipped at 0 at the sub-step's start
                l_new = l_s
                v_new = v_s
                f_se = 0.0
                f_se_lt = 0.0
                raw = 0.0
                clipped_end = clipped
                for attempt in range(2):
                    if attempt == 0 and in_lanes:  # the lanes' end point
                        l_new = ustate[m, X_ML_L]
                        v_new = ustate[m, X_ML_V]
                        d_l = ustate[m, X_ML_DL]
                        d_v = ustate[m, X_ML_DV]
                        stage_on = ustate[m, X_ML_ON] != 0.0
                        sp = ustate[m, X_ML_SP]
                        lg = ustate[m, X_ML_LG]
                        sp1 = ustate[m, X_ML_SP1]
                        lg1 = ustate[m, X_ML_LG1]
                    else:  # redone (below): in place
                        l_new, v_new, d_l, d_v, stage_on = _ros2_stages(
                            h, gh, ft, k_g_n, jl, jv, l_s, v_s, lengthening, p_end, m, mpar, mstate, tpar,
                            tstate, t_lo, t_hi,
                        )  # fmt: skip
                        sp, lg, sp1, lg1 = _end_softplus_call(
                            _se_argument(p_end, l_new, m, mpar), (l_new / lmax - lr1) / k1
                        )
                    # G = FSE - FCE and its partials at the new state (path p_end, A_t = Y_ASUB); caches the
                    # Taylor data of FPE1 (elastic part) and FL, and dFCE/dA_t = FL FV + FPE2 (0 if FCE
                    # clipped)
                    f_se = ct * kt * sp
                    f_se_lt = ct * lg
                    raw = c1 * k1 * sp1
                    raw_l = c1 * lg1 / lmax
                    mstate[m, S_P1] = raw
                    mstate[m, S_P1L] = raw_l
                    mstate[m, S_P1LL] = raw_l * (1.0 - lg1) / (k1 * lmax)
                    mstate[m, S_L] = l_new  # the Taylor data refer to this length
                    raw += eta * v_new
                    raw_v = eta
                    p2, p2_l = _fpe2_pair(l_new, c2, k2, lr2)
                    for ti in range(t_lo, t_hi):
                        if attempt == 0 and in_lanes:
                            f_l = ustate[ti, X_TL_FL]
                            f_l_l = ustate[ti, X_TL_FLL]
                        else:
                            f_l, f_l_l = _vfl_pair_call(
                                l_new, tpar[ti, T_OMEGA], tpar[ti, T_BETA], tpar[ti, T_RHO]
                            )
                        f_v, f_v_v, f_v_l = _fv_slopes(
                            v_new, l_new, tpar[ti, T_VMAX], tpar[ti, T_CV0], tpar[ti, T_CV1], tpar[ti, T_AV0],
                            tpar[ti, T_AV1], tpar[ti, T_AV2], tpar[ti, T_BV],
                        )  # fmt: skip
                        ga = f_l * f_v + p2
                        tstate[ti, Y_GA] = ga
                        tstate[ti, Y_FL] = f_l
                        tstate[ti, Y_FLL] = f_l_l
                        a = tstate[ti, Y_ASUB]
                        raw += a * ga
                        raw_l += a * (f_l_l * f_v + f_l * f_v_l + p2_l)
                        raw_v += a * f_l * f_v_v
                    # the Jacobian with the CE's force unclipped (for a sub-step where the CE engages, below)
                    jl_on = k * (-f_se_lt * l0 / l0t - raw_l)
                    jv_on = -k * raw_v
                    clipped_end = raw < 0.0
                    if clipped_end:  # F_CE = max(0, ...) (spec 1.2)
                        raw = 0.0
                        raw_l = 0.0
                        raw_v = 0.0
                        for ti in range(t_lo, t_hi):
                            tstate[ti, Y_GA] = 0.0
                    mstate[m, S_G] = f_se - raw
                    mstate[m, S_GL] = -f_se_lt * l0 / l0t - raw_l
                    mstate[m, S_GV] = -raw_v
                    mstate[m, S_GP] = f_se_lt / l0t
                    fv_switch = (v_new > 0.0) != lengthening
                    engages = clipped and stage_on
                    if not prime and attempt == 0 and (fv_switch or engages):
                        # The FV branch switched inside the sub-step (the FV slope jumps up to ~2x at V = 0):
                        # it is redone on the end point's branch with the Jacobian of the tentative end point
                        # (the start J of the other branch can underestimate the stiffness beyond what ROS2
                        # tolerates). Rare: a few steps per path reversal; local error O(h^2) there. A
                        # sub-step that starts with F_CE clipped and meets it positive at its second stage
                        # (the CE engages) is redone with the Jacobian of the unclipped CE at the tentative
                        # end: the start's J has none of the CE's damping K dG/dV, which the stage then meets
                        # explicitly, in effect (a fascicle shortening onto an FV-limited CE force of ~0 with
                        # h K |dG/dV| >> 1 chattered across the clip). ROS2 is of order 2 for any W.
                        if engages:
                            jl = jl_on
                            jv = jv_on
                        else:
                            jl = k * mstate[m, S_GL]
                            jv = k * mstate[m, S_GV]
                        if fv_switch:
                            lengthening = not lengthening
                        continue
                    if not prime:
                        mstate[m, S_ERR_L] += abs(d_l)
                        mstate[m, S_ERR_V] += abs(d_v)
                    break
                ustate[m, X_ML_CLIP] = 1.0 if clipped_end else 0.0
                if prime:
                    for ti in range(t_lo, t_hi):
                        tstate[ti, Y_A] = tstate[ti, Y_ANEW]
                    break
                mstate[m, S_V] = v_new  # (S_L = l_new above) the next sub-step's start
                if not last:
                    if n_next >= LANES_MIN_MUSCLES:
                        break  # the next sub-step in the next round
                    jj += 1
                    continue
                for ti in range(t_lo, t_hi):
                    tstate[ti, Y_A] = tstate[ti, Y_ANEW]
                # yield (spec 1.1 item 9): the exact decay over the step towards the mean of the targets at
                # V_n and V_new (second order in dt; with the target of V_n alone, a first-order lag of Y, and
                # so of Af, behind a changing velocity); the target at V_new is the next step's Y_TARGET; the
                # units' copies (reported, and overwritten by the next step's prediction before its Af) get
                # the state
                for ti in range(t_lo, t_hi):
                    if tpar[ti, T_YIELD_ON] != 0.0:
                        target_new = _yield_target(v_new, tpar[ti, T_CY], tpar[ti, T_VY])
                        eh = tstate[ti, Y_EHALF]
                        y_t = 0.5 * (tstate[ti, Y_TARGET] + target_new)
                        tstate[ti, Y_YIELD] = y_t + (tstate[ti, Y_YIELD] - y_t) * (eh * eh)
                        tstate[ti, Y_TARGET] = target_new
                for ku in range(ustart[m], ustart[m + 1]):
                    # the state (Af above used the V_n decay)
                    ustate[ku, X_YIELD] = tstate[utype[ku], Y_YIELD]
                mstate[m, S_UPREV] = act[n, m]
                mstate[m, S_PPREV] = p1_m
                mstate[m, S_STIMPREV] = stim[n, m]
                mstate[m, S_FORCE_F0] = f_se
                mstate[m, S_FSE_LT] = f_se_lt
                mstate[m, S_FCE_F0] = raw
                break
        if n_next < LANES_MIN_MUSCLES:
            break
        j += 1


@jit
def prime_batch(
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
    """Fill the mechanics caches (G and partials, Taylor data) for the current state after a reset."""
    dummy = np.zeros((1, mpar.shape[0]))
    schemes = np.full(mpar.shape[0], SCHEME_ROS2, dtype=np.int64)
    _ros2_step(
        0, 1.0, dummy, dummy, dummy, True, schemes, 0, mpar.shape[0],
        mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate,
    )  # fmt: skip


@jit
def jump_inputs(
    u: NDArray[np.float64],
    p_m: NDArray[np.float64],
    s_pps: NDArray[np.float64],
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
    """The inputs of every muscle jump, at the current time, to the per-muscle values u (activation,
    saturated), p_m (path, m) and s_pps (stimulus, pulses/s, saturated): the next step starts from them
    instead of from the last step's end-of-step inputs, so a step to the same values holds them over the
    step (zero-order hold, the FMI 2.0 co-simulation convention). The mechanics caches are refilled for
    the new path (:func:`prime_batch`) and each unit's f_env is the new inputs' envelope; the states (L,
    V, the motor units, the last step's outputs) do not change. Jumping to the last step's inputs changes
    nothing a following Rosenbrock-family step reads."""
    for m in range(mpar.shape[0]):
        mstate[m, S_UPREV] = u[m]
        mstate[m, S_PPREV] = p_m[m]
        mstate[m, S_STIMPREV] = s_pps[m]
        mode = int(mpar[m, M_MODE])
        for ku in range(ustart[m], ustart[m + 1]):
            ustate[ku, X_FENV] = _f_env(mode, u[m], s_pps[m], upar[ku, U_THRESHOLD], tpar, utype[ku])
    prime_batch(mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate)
