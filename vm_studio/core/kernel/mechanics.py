"""Mechanics of the half-mass (spec 5.3): sub-step criteria, the residual and Newton stage solve of "sdirk2",
and the force pairs (value, slope) the Rosenbrock stages use.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._jit import (
    jit,
    jit_inline,
)
from ..elements import (
    fpe1,
    fpe1_slope,
    fpe2,
    fpe2_slope,
    fse,
    fse_slope,
    fv_slopes,
)
from ..vmath import (
    vexp,
    vlog,
)
from .common import (
    _stopped,
)
from .constants import (
    MECH_MAX_SUBSTEPS,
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
    T_AV0,
    T_AV1,
    T_AV2,
    T_BETA,
    T_BV,
    T_CV0,
    T_CV1,
    T_OMEGA,
    T_RHO,
    T_VMAX,
    Y_A,
    Y_ANEW,
)


@jit_inline
def _mech_substeps(dt: float, jl: float, jv: float, omega_h: float, zeta_max: float) -> int:
    """Number of mechanics sub-steps of a step dt, from the mechanics Jacobian [[0, 1], [jl, jv]]
    (jl = K dG/dL, jv = K dG/dV, 1/s^2 and 1/s) of the previous step's end state: the tendon-mass
    oscillation omega = sqrt(-jl) is resolved (omega h <= omega_h) while its damping ratio
    -jv / (2 omega) is below zeta_max (MECH_ZETA_MAX; infinite: always); an overdamped fast mode is
    left to L-stability."""
    if not jl < 0.0:
        return 1
    omega = math.sqrt(-jl)
    if -jv >= 2.0 * zeta_max * omega:
        return 1
    x = omega * dt / omega_h
    if x <= 1.0:
        return 1
    if x >= MECH_MAX_SUBSTEPS:
        return MECH_MAX_SUBSTEPS
    return int(x) + 1


@jit_inline
def _mech_substeps_resolved(dt: float, jl: float, jv: float, rho_h: float) -> int:
    """Number of mechanics sub-steps of a "ros2_resolved" step dt: both modes of the mechanics Jacobian
    [[0, 1], [jl, jv]] resolved, rho(J) h <= rho_h with rho the spectral radius (sqrt(-jl) for the
    underdamped tendon-mass oscillation; (|jv| + sqrt(jv^2 + 4 jl))/2, the fast decay, when overdamped).
    The damping rate matters on its own in slack-tendon phases of very stiff tendons: with jv dt ~ 0.3
    (pectoralis_major_clavicular, K eta = 289/s) a single step per ms made velocity errors of ~1e-3 L0/s
    per step in the bounces and left ~1e-4 L0/s at the release, which a long free flight turns into a
    shifted tendon impact (2.9 % F0 in a passive stretch, tests/core/test_stiff_tendon_impacts.py)."""
    disc = jv * jv + 4.0 * jl
    rho = math.sqrt(-jl) if disc < 0.0 else 0.5 * (abs(jv) + math.sqrt(disc))
    x = rho * dt / rho_h
    if not x > 1.0:  # also NaN
        return 1
    if x >= MECH_MAX_SUBSTEPS:
        return MECH_MAX_SUBSTEPS
    return int(x) + 1


@jit
def mechanics_residual(
    m: int,
    l_l0: float,
    v_l0_per_s: float,
    path_m: float,
    w_prev: float,
    w_new: float,
    mpar: NDArray[np.float64],
    tpar: NDArray[np.float64],
    tstate: NDArray[np.float64],
    t_lo: int,
    t_hi: int,
) -> tuple[float, float, float, float, float]:
    """Net force on the half-mass G = FSE - FCE (F0) and its partials dG/dL, dG/dV (spec 1.2, 5.3-5.4).

    A_t = w_prev A_t(step start) + w_new A_t(step end). Returns (G, dG/dL, dG/dV, FSE, FCE).
    """
    l0 = mpar[m, M_L0]
    l0t = mpar[m, M_L0T]
    lt = (path_m - l_l0 * l0) / l0t
    f_se = fse(lt, mpar[m, M_CT], mpar[m, M_KT], mpar[m, M_LRT])
    f_se_l = -fse_slope(lt, mpar[m, M_CT], mpar[m, M_KT], mpar[m, M_LRT]) * l0 / l0t
    lmax = mpar[m, M_LMAX]
    raw = fpe1(l_l0, v_l0_per_s, lmax, mpar[m, M_C1], mpar[m, M_K1], mpar[m, M_LR1], mpar[m, M_ETA])
    raw_l = fpe1_slope(l_l0, lmax, mpar[m, M_C1], mpar[m, M_K1], mpar[m, M_LR1])
    raw_v = mpar[m, M_ETA]
    # FPE2 and FL of a length below the fascicle's stop (a Newton iterate) are those at the stop (_stopped)
    l_el = _stopped(l_l0)
    p2 = fpe2(l_el, mpar[m, M_C2], mpar[m, M_K2], mpar[m, M_LR2])
    p2_l = fpe2_slope(l_el, mpar[m, M_C2], mpar[m, M_K2], mpar[m, M_LR2]) if l_l0 == l_el else 0.0
    for ti in range(t_lo, t_hi):
        a = w_prev * tstate[ti, Y_A] + w_new * tstate[ti, Y_ANEW]
        if a == 0.0:
            continue
        # FL and its slope together (spec 1.1 item 4)
        lb = l_el ** tpar[ti, T_BETA]
        x = (lb - 1.0) / tpar[ti, T_OMEGA]
        ax = abs(x)
        rho = tpar[ti, T_RHO]
        if ax > 0.0 and l_l0 == l_el:
            axr = ax**rho
            f_l = math.exp(-axr)
            sign = 1.0 if x > 0.0 else -1.0
            f_l_l = -f_l * rho * (axr / ax) * sign * tpar[ti, T_BETA] * (lb / l_el) / tpar[ti, T_OMEGA]
        elif ax > 0.0:
            f_l = math.exp(-(ax**rho))
            f_l_l = 0.0
        else:
            f_l = 1.0
            f_l_l = 0.0
        f_v, f_v_v, f_v_l = fv_slopes(
            v_l0_per_s,
            l_l0,
            tpar[ti, T_VMAX],
            tpar[ti, T_CV0],
            tpar[ti, T_CV1],
            tpar[ti, T_AV0],
            tpar[ti, T_AV1],
            tpar[ti, T_AV2],
            tpar[ti, T_BV],
        )
        raw += a * (f_l * f_v + p2)
        raw_l += a * (f_l_l * f_v + f_l * f_v_l + p2_l)
        raw_v += a * f_l * f_v_v
    if raw < 0.0:  # F_CE = max(0, ...) (spec 1.2)
        raw = 0.0
        raw_l = 0.0
        raw_v = 0.0
    return f_se - raw, f_se_l - raw_l, -raw_v, f_se, raw


@jit
def _solve_stage(
    m: int,
    lc: float,
    vc: float,
    gdt: float,
    path_m: float,
    w_prev: float,
    w_new: float,
    v_guess: float,
    mpar: NDArray[np.float64],
    tpar: NDArray[np.float64],
    tstate: NDArray[np.float64],
    t_lo: int,
    t_hi: int,
) -> float:
    """Solve V = vc + gdt K G(lc + gdt V, V) for V (Newton, bracketed). Returns V."""
    k = mpar[m, M_K]
    v = v_guess
    lo = -math.inf
    hi = math.inf
    for _ in range(60):
        g, g_l, g_v, _fse, _fce = mechanics_residual(
            m, lc + gdt * v, v, path_m, w_prev, w_new, mpar, tpar, tstate, t_lo, t_hi
        )
        r = v - vc - gdt * k * g
        if r == 0.0:
            return v
        if r > 0.0:
            hi = v
        else:
            lo = v
        dr = 1.0 - gdt * k * (g_l * gdt + g_v)
        v_new = v - r / dr if dr > 0.0 else math.nan
        if not (v_new > lo and v_new < hi):
            if math.isinf(lo) or math.isinf(hi):
                step = abs(r) + 1e-3 * (1.0 + abs(v))
                v_new = v - step if r > 0.0 else v + step
            else:
                v_new = 0.5 * (lo + hi)
        if abs(v_new - v) <= 1e-13 * (1.0 + abs(v)):
            return v_new
        v = v_new
    return v


@jit_inline
def _fpe2_pair(l_l0: float, c2: float, k2: float, lr2: float) -> tuple[float, float]:
    """(FPE2, dFPE2/dL) = min(0, c2 (exp(k2 (L - Lr2)) - 1)) (spec 1.1 item 3) without the exp where
    the clip applies (c2 (e^x - 1) < 0 needs c2 and x of opposite signs)."""
    x = k2 * (l_l0 - lr2)
    if (c2 < 0.0 and x > 0.0) or (c2 > 0.0 and x < 0.0):
        e = math.exp(x)
        return c2 * (e - 1.0), c2 * k2 * e
    return 0.0, 0.0


@jit_inline
def _vfl_pair(l_l0: float, omega: float, beta: float, rho: float) -> tuple[float, float]:
    """(FL, dFL/dL) of spec 1.1 item 4 with L^beta = exp(beta ln L) and |x|^rho = exp(rho ln |x|), in
    vmath's exp and log with selects only, so that a loop over fibre types vectorises; L > 0."""
    lb = vexp(beta * vlog(l_l0))
    x = (lb - 1.0) / omega
    flat = x == 0.0  # L = 1 exactly: FL = 1 at its maximum
    xs = 1.0 if flat else x
    axr = vexp(rho * vlog(abs(xs)))
    f_l = vexp(-axr)
    f_l_l = -(f_l * rho * axr * beta * lb) / (xs * l_l0 * omega)
    return (1.0 if flat else f_l), (0.0 if flat else f_l_l)


@jit_inline
def _vsoftplus_logistic(x: float) -> tuple[float, float]:
    """(softplus(x), logistic(x)) = (ln(1 + e^x), 1 / (1 + e^-x)) in vmath's exp and log with selects
    only, so that a loop over muscles vectorises. With e = e^-|x| and u = 1 + e rounded,
    ln(1 + e) = ln u + (e - (u - 1)) / u (u - 1 is exact; the correction restores the rounding of u, so
    the result keeps ~1 ulp also where e << 1 and u = 1)."""
    e = vexp(-abs(x))
    u = 1.0 + e
    inv = 1.0 / u
    l1p = vlog(u) + (e - (u - 1.0)) * inv
    pos = x > 0.0
    return (x + l1p if pos else l1p), (inv if pos else e * inv)


@jit_inline
def _fv_slopes(
    v: float, l_l0: float, vmax: float, cv0: float, cv1: float, av0: float, av1: float, av2: float, bv: float
) -> tuple[float, float, float]:
    """(FV, dFV/dV, dFV/dL) of spec 1.1 item 5, as elements.fv_slopes with one division."""
    if v <= 0.0:
        num = vmax - v
        c = cv0 + cv1 * l_l0
        inv = 1.0 / (vmax + c * v)
        f_v = num * inv
        return f_v, (-1.0 - f_v * c) * inv, -f_v * cv1 * v * inv
    a = av0 + av1 * l_l0 + av2 * l_l0 * l_l0
    inv = 1.0 / (bv + v)
    return (bv - a * v) * inv, -bv * (a + 1.0) * inv * inv, -(av1 + 2.0 * av2 * l_l0) * v * inv


@jit_inline
def _fv_branch(
    lengthening: bool,
    v: float,
    l_l0: float,
    vmax: float,
    cv0: float,
    cv1: float,
    av0: float,
    av1: float,
    av2: float,
    bv: float,
) -> float:
    """FV (spec 1.1 item 5) on a GIVEN branch, continued past V = 0 (the branch is held fixed within a
    ROS2 step, so the stage function is smooth); V is clamped half way to the branch's pole."""
    if lengthening:
        if v < -0.5 * bv:
            v = -0.5 * bv
        return (bv - (av0 + av1 * l_l0 + av2 * l_l0 * l_l0) * v) / (bv + v)
    c = cv0 + cv1 * l_l0
    if c > 0.0 and v > -0.5 * vmax / c:
        v = -0.5 * vmax / c
    return (vmax - v) / (vmax + c * v)
