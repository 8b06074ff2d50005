"""Scheme "auto": error control on the Rosenbrock family (save/restore, error indicator, refinement in equal
sub-steps).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._jit import (
    jit,
    jit_inline,
)
from .constants import (
    AUTO_CLIP_DAMPING_H,
    AUTO_CLIP_MIN_V,
    AUTO_MAX_SUBSTEPS,
    AUTO_SLACK_F0,
    AUTO_TOL_F0,
    AUTO_TOL_L0,
    AUTO_TOL_STEP_S,
    AUTO_TOL_V,
    AUTO_TOL_V_RESOLVED,
    AUTO_TOL_V_SLACK,
    AUTO_TRIGGER,
    AUTO_UNIT_LENGTH_GAIN_F0_PER_L0,
    AUTO_UNLOADING_F0,
    AUTO_UNLOADING_MIN_V,
    IMPLAUSIBLE_FACTOR,
    IMPLAUSIBLE_G_F0,
)
from .layout import (
    M_K,
    M_L0,
    M_L0T,
    N_MSTATE_SAVED,
    N_TSTATE_SAVED,
    N_USTATE,
    S_ERR_L,
    S_ERR_V,
    S_FCE_F0,
    S_FORCE_F0,
    S_FSE_LT,
    S_G,
    S_GV,
    S_L,
    S_NMECH,
    S_NSUB,
    S_PPREV,
    S_SAVE,
    S_STIMPREV,
    S_UPREV,
    S_V,
    SCHEME_AUTO_RESOLVED,
    SCHEME_AUTO_ROS2,
    SCHEME_ROS2,
    X_AF,
    X_AFPREV,
    X_SAVE,
    Y_SAVE,
)
from .ros2 import (
    _ros2_step,
)

#: S_NSUB of a muscle whose step :func:`_mark_refinements` found is to be redone (until
#: :func:`_refine_muscle` sets it to its sub-step count).
REFINE_PENDING = -1.0


@jit_inline
def _is_auto(code: int) -> bool:
    return code >= SCHEME_AUTO_ROS2  # SCHEME_AUTO_ROS2 or SCHEME_AUTO_RESOLVED


@jit_inline
def _is_resolved(code: int) -> bool:
    """True for a muscle that "auto" runs with "ros2_resolved" (its velocity tolerance, :func:`_tol_v`)."""
    return code == SCHEME_AUTO_RESOLVED


@jit
def _save_batch(
    tstart: NDArray[np.int64],
    ustart: NDArray[np.int64],
    mstate: NDArray[np.float64],
    ustate: NDArray[np.float64],
    tstate: NDArray[np.float64],
) -> None:
    """Copy every muscle's state (and caches) into its save columns, whatever its scheme (only the
    Rosenbrock family reads them back, :func:`_restore_muscle`). The unit columns are copied as whole
    contiguous columns over all units (rows of the transposed Fortran array), which compiles to vector
    copies (a copy per muscle runs over ~10 units at a time: 8 % of an 8 x 10 "auto" step, measured)."""
    n_m = mstate.shape[0]
    for m in range(n_m):
        for j in range(N_MSTATE_SAVED):
            mstate[m, S_SAVE + j] = mstate[m, j]
    ut = ustate.T
    ku_hi = ustart[n_m]
    for j in range(N_USTATE):
        src = ut[j, 0:ku_hi]
        dst = ut[X_SAVE + j, 0:ku_hi]
        for i in range(ku_hi):
            dst[i] = src[i]
    for ti in range(tstart[n_m]):
        for j in range(N_TSTATE_SAVED):
            tstate[ti, Y_SAVE + j] = tstate[ti, j]


@jit
def _restore_muscle(
    m: int,
    tstart: NDArray[np.int64],
    ustart: NDArray[np.int64],
    mstate: NDArray[np.float64],
    ustate: NDArray[np.float64],
    tstate: NDArray[np.float64],
) -> None:
    """Muscle m's state (and caches) back from its save columns (:func:`_save_batch`)."""
    for j in range(N_MSTATE_SAVED):
        mstate[m, j] = mstate[m, S_SAVE + j]
    for j in range(N_USTATE):
        for ku in range(ustart[m], ustart[m + 1]):
            ustate[ku, j] = ustate[ku, X_SAVE + j]
    for ti in range(tstart[m], tstart[m + 1]):
        for j in range(N_TSTATE_SAVED):
            tstate[ti, j] = tstate[ti, Y_SAVE + j]


@jit_inline
def _tol_scale(dt: float) -> float:
    """The factor on the local tolerances of a step dt: dt / AUTO_TOL_STEP_S below AUTO_TOL_STEP_S (an
    error per unit step, so that smaller steps are no less accurate over a trace), 1 above."""
    if dt < AUTO_TOL_STEP_S:
        return dt / AUTO_TOL_STEP_S
    return 1.0


@jit_inline
def _slack(f_new: float, f_start: float, v_new: float, v_start: float) -> bool:
    """True if the tendon force (F0) was below AUTO_SLACK_F0 at the start or the end of the step, or below
    AUTO_UNLOADING_F0 there with the fascicle faster than AUTO_UNLOADING_MIN_V (L0/s) at either end."""
    f_low = min(f_new, f_start)
    if f_low < AUTO_SLACK_F0:
        return True
    if f_low >= AUTO_UNLOADING_F0:
        return False
    return max(abs(v_new), abs(v_start)) > AUTO_UNLOADING_MIN_V


@jit_inline
def _tol_v(slack: bool, resolved: bool) -> float:
    """The velocity tolerance of a step: AUTO_TOL_V (AUTO_TOL_V_RESOLVED for a muscle that "auto" runs with
    "ros2_resolved"), or AUTO_TOL_V_SLACK when the tendon is slack (``slack``: :func:`_slack`). With the
    tendon slack, nothing pulls a velocity error back: a free flight carries it into a length error and a
    shifted tendon impact."""
    if slack:
        return AUTO_TOL_V_SLACK
    return AUTO_TOL_V_RESOLVED if resolved else AUTO_TOL_V


@jit_inline
def _clip_switch_in_motion(fce_new: float, fce_start: float, v_new: float, v_start: float) -> bool:
    """True if the CE force's clip at 0 (F_CE = max(0, ...), spec 1.2) engaged or released inside the step
    (CE force fce_start -> fce_new, F0) while the fascicle was moving (|V| above AUTO_CLIP_MIN_V at either
    end): a kink in the forces that the embedded estimate does not see. On a free fascicle (tendon slack)
    a 1 ms step across it missed V by 2e-3 L0/s, which the free flight after it kept; with the tendon
    barely taut (campaign m0026, 0.002 F0 at the switch) a 1 ms step missed V by 1.3e-3 L0/s and the
    impact 34 ms later by 0.16 % F0 (0.053 % with the switch refined). At rest the switch changes nothing
    that matters, and the switch is rare on a moving fascicle: the benchmark batches run at the same
    speed."""
    if (fce_new > 0.0) == (fce_start > 0.0):
        return False
    return abs(v_new) > AUTO_CLIP_MIN_V or abs(v_start) > AUTO_CLIP_MIN_V


@jit_inline
def _flight_v_error(k_dt: float, g_start: float, g_new: float, v_new: float, v_start: float) -> float:
    """A second estimate (L0/s) of the velocity error of a step with the tendon slack (spec 5.3: dV/dt =
    K G; ``k_dt`` = K dt, G from g_start to g_new, F0), the larger of: the step's velocity change against
    the trapezoidal rule on K G at its two ends; and, where G keeps its sign, the trapezoidal rule
    against G decaying exponentially between the ends (K dt times the difference of their arithmetic and
    logarithmic means). A fascicle flying off a slack tendon feels the tendon's force fall by orders of
    magnitude inside one step, where the embedded estimate underrates the miss: a light muscle at 1.4
    L0/s, force 4e-6 -> 1e-7 F0 in 1 ms, missed V by 3.4e-4 L0/s with an embedded estimate of 2.5e-5
    (campaign m0204); one at 1.5 L0/s, 1.4e-6 -> 2.5e-7 F0, by 7.2e-5 with 5.9e-5 (m0072), as the
    trapezoidal rule did; each error flew on into the impact. Where an active CE's FV damps the fascicle
    (K |dG/dV| dt >> 1) the ends' values are a poor quadrature and the estimate overrates: it refines 210
    instead of 115 of the 3000 steps of the stored slack-tendon case, whose errors stay the same; slack
    phases only, so gentle inputs never pay."""
    e: float = abs(v_new - v_start - k_dt * 0.5 * (g_start + g_new))
    if g_start * g_new > 0.0 and g_start != g_new:
        log_mean = (g_start - g_new) / math.log(g_start / g_new)
        e_exp = k_dt * abs(0.5 * (g_start + g_new) - log_mean)
        if e_exp > e:
            e = e_exp
    return e


@jit_inline
def _step_error(
    dt: float,
    resolved: bool,
    slack: bool,
    k_t: float,
    err_l: float,
    err_v: float,
    miss: float,
    e_flight: float,
) -> float:
    """Error indicator of a step just taken, in units of the local tolerances (above AUTO_TRIGGER, or NaN,
    the step is redone by :func:`_refine_muscle`). From the ROS2 embedded estimates ``err_l`` (L0) and
    ``err_v`` (L0/s), the force error that the length error makes through the tendon (``k_t``: its
    stiffness at the new state, F0 per L0) and, for the motor units (advanced with L extrapolated by the
    start velocity), the length that extrapolation missed (``miss`` = |L_new - L_n - V_n dt|, L0), times
    the units' length sensitivity (AUTO_UNIT_LENGTH_GAIN_F0_PER_L0, or the tendon stiffness if smaller);
    over AUTO_TOL_F0, AUTO_TOL_L0 (the length estimate, plus the miss while the tendon is ``slack``,
    :func:`_slack`) and :func:`_tol_v` (the velocity estimate, while the tendon is slack at least
    ``e_flight``, :func:`_flight_v_error`; ``resolved``: the muscle runs as "auto" on "ros2_resolved"),
    each times :func:`_tol_scale`."""
    k_u = k_t if k_t < AUTO_UNIT_LENGTH_GAIN_F0_PER_L0 else AUTO_UNIT_LENGTH_GAIN_F0_PER_L0
    e: float = (err_l * k_t + miss * k_u) / AUTO_TOL_F0
    # with the tendon slack nothing weighs the miss above (k_t ~ 0) although the units' force error then
    # accelerates a free fascicle: the miss counts as a length error there
    e_len = (err_l + miss) / AUTO_TOL_L0 if slack else err_l / AUTO_TOL_L0
    e_v = err_v
    # the embedded estimate underrates a tendon force decaying by orders of magnitude inside the step
    if slack and e_flight > e_v:
        e_v = e_flight
    e_vel = e_v / _tol_v(slack, resolved)
    if e_len > e:
        e = e_len
    if e_vel > e:
        e = e_vel
    return e / _tol_scale(dt)


@jit_inline
def _implausible(
    dt: float,
    k: float,
    f_new: float,
    l_new: float,
    v_new: float,
    v_start: float,
    g_start: float,
    g_new: float,
) -> bool:
    """True if a step just taken cannot be a solution: a non-finite force, length or velocity, or a
    velocity change that the forces at the two ends of the step cannot have made, |V_new - V_n| >
    IMPLAUSIBLE_FACTOR K dt (|G_n| + |G_new| + IMPLAUSIBLE_G_F0) (spec 5.3: dV/dt = K G). A Rosenbrock
    step whose path moves the tendon from taut to far past slack inside the step (a path jump of a large
    fraction of L0T) linearises FSE across its knee and can end there, thousands of L0/s off; such a
    step is redone in sub-steps (:func:`_refine_muscle`) whatever the scheme. Never the case in a step
    of the normal regime (the stored hard cases, every scheme)."""
    if not (f_new - f_new == 0.0 and l_new - l_new == 0.0 and v_new - v_new == 0.0):  # NaN or infinite
        return True
    g_span = abs(g_start) + abs(g_new) + IMPLAUSIBLE_G_F0
    return abs(v_new - v_start) > IMPLAUSIBLE_FACTOR * k * dt * g_span


@jit
def _refine_muscle(
    m: int,
    dt: float,
    u1: float,
    p1_m: float,
    s1_pps: float,
    schemes: NDArray[np.int64],
    sub_in: NDArray[np.float64],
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
    """Redo muscle m's step dt (its state at the step start in the save columns) in 2 n, 4 n, 8 n, ...
    equal sub-steps of the same scheme (n = the mechanics sub-steps the single step took, S_NMECH; across
    the CE force's clip, doubled until h K |dG/dV| <= AUTO_CLIP_DAMPING_H, campaign m0027: a light muscle
    whose viscosity damps at K eta = 3.8e4/s missed V by 4.5e-4 L0/s with 2 and 4 sub-steps alike), inputs
    linear over the step, until two successive results differ by at most the local tolerances in force
    (AUTO_TOL_F0), length (AUTO_TOL_L0) and velocity (:func:`_tol_v`), each times :func:`_tol_scale`, or
    AUTO_MAX_SUBSTEPS is reached; the last result stands. The single step's result is in mstate on
    entry. X_AFPREV (Af one step back, for the mid-step extrapolation) is set to Af a sub-step back at
    the start, and to Af at the step start after the last sub-step."""
    f_prev = mstate[m, S_FORCE_F0]
    l_prev = mstate[m, S_L]
    v_prev = mstate[m, S_V]
    scale = _tol_scale(dt)
    tol_f = AUTO_TOL_F0 * scale
    tol_l = AUTO_TOL_L0 * scale
    slack = _slack(mstate[m, S_FORCE_F0], mstate[m, S_SAVE + S_FORCE_F0], v_prev, mstate[m, S_SAVE + S_V])
    tol_v = _tol_v(slack, _is_resolved(schemes[m])) * scale
    u0 = mstate[m, S_SAVE + S_UPREV]
    p0 = mstate[m, S_SAVE + S_PPREV]
    s0 = mstate[m, S_SAVE + S_STIMPREV]
    # the first try is finer than the single step's mechanics: had that step n_mech mechanics sub-steps,
    # n_mech refined sub-steps would repeat its mechanics and agree with it whatever its error
    n_sub = 2 * int(mstate[m, S_NMECH])
    if n_sub < 2:
        n_sub = 2
    if _clip_switch_in_motion(
        mstate[m, S_FCE_F0], mstate[m, S_SAVE + S_FCE_F0], v_prev, mstate[m, S_SAVE + S_V]
    ):
        # The CE's damping K dG/dV (viscosity, FV) vanishes at the clip: an L-stable step that damps it with
        # the start's Jacobian misses V by an amount that does not shrink while h K |dG/dV| >> 1, so two
        # such refinements agree while both are wrong. The sub-steps start from the resolved rate.
        rate = mpar[m, M_K] * max(abs(mstate[m, S_GV]), abs(mstate[m, S_SAVE + S_GV])) * dt
        while n_sub < AUTO_MAX_SUBSTEPS and rate > AUTO_CLIP_DAMPING_H * n_sub:
            n_sub *= 2
    if n_sub > AUTO_MAX_SUBSTEPS:
        n_sub = AUTO_MAX_SUBSTEPS
    while True:
        _restore_muscle(m, tstart, ustart, mstate, ustate, tstate)
        inv_n = 1.0 / n_sub
        for ku in range(ustart[m], ustart[m + 1]):
            af_n = ustate[ku, X_AF]
            ustate[ku, X_AFPREV] = af_n - (af_n - ustate[ku, X_AFPREV]) * inv_n
        h = dt * inv_n
        for j in range(n_sub):
            if j == n_sub - 1:
                sub_in[0, m] = u1
                sub_in[1, m] = p1_m
                sub_in[2, m] = s1_pps
            else:
                frac = (j + 1.0) * inv_n
                sub_in[0, m] = u0 + frac * (u1 - u0)
                sub_in[1, m] = p0 + frac * (p1_m - p0)
                sub_in[2, m] = s0 + frac * (s1_pps - s0)
            _ros2_step(
                0, h, sub_in[0:1], sub_in[1:2], sub_in[2:3], False, schemes, m, m + 1,
                mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate,
            )  # fmt: skip
        d_f = abs(mstate[m, S_FORCE_F0] - f_prev) / tol_f
        d_l = abs(mstate[m, S_L] - l_prev) / tol_l
        d_v = abs(mstate[m, S_V] - v_prev) / tol_v
        if (d_f <= 1.0 and d_l <= 1.0 and d_v <= 1.0) or n_sub >= AUTO_MAX_SUBSTEPS:
            break
        f_prev = mstate[m, S_FORCE_F0]
        l_prev = mstate[m, S_L]
        v_prev = mstate[m, S_V]
        n_sub *= 2
    for ku in range(ustart[m], ustart[m + 1]):
        ustate[ku, X_AFPREV] = ustate[ku, X_SAVE + X_AF]
    mstate[m, S_NSUB] = n_sub


# One call per step, no calls inside and scalar helpers only: numba then drops the reference counts of
# its array arguments (each an atomic operation; a call per muscle with array-taking helpers inlined
# costs ~10 per muscle and step, ~7 % of an 8 x 10 step, measured).
@jit
def _mark_refinements(
    dt: float, schemes: NDArray[np.int64], mpar: NDArray[np.float64], mstate: NDArray[np.float64]
) -> None:
    """Set S_NSUB to REFINE_PENDING on every muscle whose step just taken is to be redone by
    :func:`_refine_muscle`: an "auto" muscle whose error indicator (:func:`_step_error`) exceeds
    AUTO_TRIGGER (or is NaN), or a muscle of any Rosenbrock-family scheme whose step is
    :func:`_implausible`. An "auto" muscle that is not redone gets S_NSUB = 1; other muscles keep it."""
    for m in range(mstate.shape[0]):
        code = schemes[m]
        if code < SCHEME_ROS2:
            continue
        f_new = mstate[m, S_FORCE_F0]
        l_new = mstate[m, S_L]
        v_new = mstate[m, S_V]
        g_new = mstate[m, S_G]
        v_start = mstate[m, S_SAVE + S_V]
        g_start = mstate[m, S_SAVE + S_G]
        k = mpar[m, M_K]
        if _is_auto(code):
            mstate[m, S_NSUB] = 1.0
            if _clip_switch_in_motion(mstate[m, S_FCE_F0], mstate[m, S_SAVE + S_FCE_F0], v_new, v_start):
                mstate[m, S_NSUB] = REFINE_PENDING
                continue
            slack = _slack(f_new, mstate[m, S_SAVE + S_FORCE_F0], v_new, v_start)
            # the tendon stiffness at the new state, F0 per L0: dFSE/dLT as the step's end evaluated it
            # (the value elements.fse_slope gives there, the same operations)
            k_t = mstate[m, S_FSE_LT] * mpar[m, M_L0] / mpar[m, M_L0T]
            miss = abs(l_new - mstate[m, S_SAVE + S_L] - v_start * dt)
            e_flight = _flight_v_error(k * dt, g_start, g_new, v_new, v_start) if slack else 0.0
            e = _step_error(
                dt, _is_resolved(code), slack, k_t, mstate[m, S_ERR_L], mstate[m, S_ERR_V], miss, e_flight
            )
            if not e <= AUTO_TRIGGER:  # NaN too
                mstate[m, S_NSUB] = REFINE_PENDING
                continue
        if _implausible(dt, k, f_new, l_new, v_new, v_start, g_start, g_new):
            mstate[m, S_NSUB] = REFINE_PENDING


@jit
def _advance_ros2_family(
    n: int,
    dt: float,
    act: NDArray[np.float64],
    path: NDArray[np.float64],
    stim: NDArray[np.float64],
    schemes: NDArray[np.int64],
    sub_in: NDArray[np.float64],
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
    """One step dt of every muscle of the Rosenbrock family, inputs in row n: the start state saved
    (:func:`_save_batch`), one vectorised :func:`_ros2_step` for all of them; then each muscle that
    :func:`_mark_refinements` marks (an "auto" muscle whose error indicator :func:`_step_error` exceeds
    AUTO_TRIGGER, or whose CE clip switched in motion; a muscle of any of these schemes whose step is
    :func:`_implausible`) is redone by :func:`_refine_muscle`. Each muscle's result depends on its own
    inputs and state only (batch = single, bit for bit). run_batch and step_batch pass it views that
    hold no references (_jit.unowned)."""
    n_m = mpar.shape[0]
    _save_batch(tstart, ustart, mstate, ustate, tstate)
    _ros2_step(
        n, dt, act, path, stim, False, schemes, 0, n_m,
        mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate,
    )  # fmt: skip
    _mark_refinements(dt, schemes, mpar, mstate)
    for m in range(n_m):
        if mstate[m, S_NSUB] == REFINE_PENDING:
            _refine_muscle(
                m, dt, act[n, m], path[n, m], stim[n, m], schemes, sub_in,
                mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate,
            )  # fmt: skip
