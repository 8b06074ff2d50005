"""The fixed-step integration kernel over flat arrays (spec 1, 4, 5; decisions item 8).

One step of length dt advances every muscle of a batch:

1. **Motor-unit states** (f_int, f_eff, L_eff, S per unit; Y per fibre type; U_eff for the continuous
   mode) with classical explicit RK4. The activation (and FES stimulus) is interpolated linearly
   between the previous and the new tick at the RK stage times; the fascicle length is extrapolated
   with the start-of-step velocity, L(t) = L_n + V_n (t - t_n); the yield target uses V_n, so Y is
   advanced with its exact exponential solution. A unit whose L_eff equation is locally stiff
   (rate 3 (L - L_eff)^2 / (TL (1 - Af)) > 1/dt, i.e. large length gaps at high Af) is advanced in
   ``ceil(rate dt)`` RK4 sub-steps, so the scheme stays stable for any length protocol.
2. **Mechanics** (fascicle length L and velocity V of the half-mass, spec 5.3) with the two-stage,
   L-stable, stiffly accurate SDIRK method of order 2 (gamma = 1 - 1/sqrt 2); each stage is a scalar
   Newton solve in V with the analytic Jacobian, safeguarded by bisection. The path length at the
   end of the step is used in the last stage (the first at t_n + gamma dt uses the interpolated path),
   and the per-type activation sums A_t = sum_u p_u Af_u are interpolated between step start and end.
   Mechanics sub-stepping: while the tendon-mass oscillation is underdamped (damping ratio < 1) and
   unresolved (omega dt > MECH_OMEGA_H = 0.2, omega = sqrt(-K dG/dL) from the previous step's end state or
   from the tendon at the predicted step end, whichever is stiffer), the mechanics take
   ceil(omega dt / 0.2) equal SDIRK2 sub-steps (path and A_t interpolated; motor units still once per
   step). Only short-tendon muscles trigger it often (human_arm pectoralis_major_clavicular, L0T 0.3 cm:
   omega dt ~ 6 at 1 ms, ~32 sub-steps). Its error vs Radau at 1 ms is 0.082 % F0 with 0.2 (0.172 % with
   0.5, 0.091 % with 0.25, 0.065 % with 0.1; ~0.05 % is left by the rest of the scheme); the cost is
   ~51 us per step for that muscle (25 us with 0.5).

Scheme ``"ros2"`` (``SCHEME_ROS2``; about 5x faster than the above):

1. **Motor units**, one step: f_env is linear in time while the unit is recruited (a recruitment or
   de-recruitment inside the step splits it at the crossing); with Tf frozen at its mid-step value
   (L from the start-of-step velocity, Af extrapolated from the last two steps) the rise/fall cascade
   is integrated exactly (one exp, by a Taylor polynomial for Tf/dt <= 1/16); a rise/fall flip inside
   the step is located by linear interpolation of f_int - f_eff and the rest is integrated on the other
   branch. Sag and yield are exact exponentials (per-type factors cached per dt; an a_S switch inside the
   step is located linearly). L_eff: Strang splitting of the drift of L and the exact decay
   g / sqrt(1 + 2 g^2 t / tau), tau = TL (1 - Af) frozen (unconditionally stable). Af once per step.
2. **Mechanics**: the 2-stage Rosenbrock method ROS2 (Verwer et al. 1999) with gamma = 1 + 1/sqrt 2
   (L-stable, R(-inf) = 0; robust to a Jacobian that is off by up to ~7x), the exact Jacobian and
   d(K G)/dt (path slope, per-type A slopes) cached from the end of the previous step, the second stage
   at the END of the step (path and A_t at t_n + dt); FL (linear) and FPE1 (quadratic) Taylor-expanded
   in that stage, FV held on the step-start branch; a step whose V changes sign is redone on the end
   branch with the end Jacobian. Two force evaluations per step (one with derivatives).
   Sub-steps: while the tendon-mass mode is underdamped and unresolved (the "sdirk2" criterion above with
   omega h <= ROS2_OMEGA_H = 0.25), the mechanics take that many equal ROS2 sub-steps (path and A_t
   linear over the step, a full force evaluation per sub-step; motor units still once per step).
   test_accuracy_all_muscles at 1 ms: every shipped muscle within 0.1 % F0 (0.015-0.060 %) except
   pectoralis_major_clavicular, 2.9 % F0 (its passive ~1 kHz ringing with V crossing 0 every half
   period; "sdirk2" 0.082 %). Accuracy-test muscle: 0.029 % F0 at 1 ms, 0.012 % at 0.5 ms vs Radau.
   gamma = 1 - 1/sqrt 2 (also L-stable, smaller error constant) diverges on the feline muscles (it
   tolerates only a 17 % Jacobian underestimate). On pectoralis_major_clavicular the error is not a
   resolution problem of the ringing: it stays ~3 % F0 down to dt = 0.125 ms, and with the muscle purely
   passive (the slack tendon snapping taut) it converges at second order but with an error constant
   ~80x that of "sdirk2" (0.8 % F0 at dt = 0.04 ms against 0.01 %).

Scheme ``"ros2_resolved"`` (``SCHEME_ROS2_RESOLVED``): "ros2" with gamma = 1 - 1/sqrt 2 and both modes
of the mechanics always resolved: ceil(rho dt / ROS2_RESOLVED_OMEGA_H) sub-steps (0.1), rho the
spectral radius of the mechanics Jacobian (the tendon-mass frequency, or the fast decay rate when
overdamped; :func:`_mech_substeps_resolved`). On pectoralis_major_clavicular at 1 ms: 0.028 % F0 vs
Radau in test_accuracy_all_muscles ("sdirk2" 0.082 %; 0.078 % while only the oscillation was resolved);
against a fine-step reference 0.06 % in a fast
full-activation shortening by 0.3 L0 ("sdirk2" 0.22 %), 0.06 % in 5 Hz activation bursts (0.17 %), and
0.28 % against Radau in a passive 0.2 L0 stretch at 2 Hz with a free flight and a tendon impact
(tests/core/test_stiff_tendon_impacts.py; "sdirk2" 2.8 %, and 2.9 % here too while only the oscillation
was resolved: the slack-tendon steps at damping rate x dt = 0.29 left a 1e-4 L0/s velocity error that
the free flight turned into a shifted impact); ~16.6 us per step for that muscle ("sdirk2" ~51 us).

Scheme ``"auto"`` (the default of MuscleBatch / MuscleBlock; codes SCHEME_AUTO_ROS2 / SCHEME_AUTO_RESOLVED,
:func:`auto_scheme_codes`): error-controlled steps on a base scheme, "ros2" for every muscle whose tendon
is at most AUTO_ROS2_MAX_TENDON_STIFFNESS_F0_PER_L0 = 300 F0 per L0 of fascicle stiff at high force
(c_T L0/L0T), "ros2_resolved" otherwise (shipped muscles: 28-100 F0/L0, except
pectoralis_major_clavicular, 1336). Every step is first taken once with the base scheme, in the
vectorised batch pass (:func:`_advance_ros2_family`); its error indicator (:func:`_step_error`) combines
the ROS2 embedded estimate (the difference to the first-order solution y_n + h k1, summed over the
mechanics sub-steps) with the fascicle motion the motor-unit update did not foresee (it extrapolates L
with the start velocity: |L_new - L_n - V_n dt|), both as a force through the tendon stiffness at the
new state, and as length and velocity, each over its local tolerance (AUTO_TOL_F0 = 5e-5 F0,
AUTO_TOL_L0 = 2e-5 L0, AUTO_TOL_V = 5e-4 L0/s). Above AUTO_TRIGGER the muscle's step is redone from its
saved state (:func:`_refine_muscle`) in 2, 4, 8, ... equal sub-steps of the base scheme, inputs linear
over the step, until two successive results agree within the local tolerances (or 64 sub-steps); the
outputs stay on the caller's grid. A step that is never refined gives the base scheme's bits. The
decision and the sub-steps of a muscle depend on its own state and inputs only, so a batch gives each
muscle's trace alone bit for bit, and plain Python gives numba's bits.

   Speed: the whole batch step is one compiled function (:func:`_ros2_step`); the motor units run in
   phases over all units of the batch (see the comment at its top) so that the common case and Af are
   two SIMD loops over Fortran-ordered columns (upar holds per-unit copies of the type coefficients,
   ustate scratch columns the broadcast muscle inputs) with libm-free exp/log (:mod:`vmath`); the
   mechanics helpers take scalars only (see the comment above _softplus_logistic). 8 muscles x 10
   units: 8.1-8.5 us per 1 ms step on the benchmark machine (10.8 us with per-unit scalar code and libm;
   benchmarks/throughput.py). By ablation: ~3.6 us the unit phases (~26 ns per unit for the common
   case, ~19 ns for Af), ~3.2 us the mechanics (~0.4 us per muscle, ~18 libm calls: softplus, FL, FV,
   scalar and latency-bound; vmath versions were slower there, unvectorised), ~1.2 us the per-muscle
   setup. LLVM is given two options for these loops (_jit.py): more run-time alias checks before a loop
   and an interleave factor of 2. The common case needs Tf >= 16 dt: at dt of a few ms most recruited
   units take the scalar path after the vector pass (same results, slower).

Guards for the inputs of the defined ranges (:mod:`vm_studio.core.ranges`; each is the identity on
every state of the normal regime, so results there keep their bits):

- the fascicle's hard stop: a (sub-)step of any scheme that would end below FASCICLE_LENGTH_MIN_L0 ends
  at it with V = max(V, 0) (:func:`_stop_fascicle`); extrapolated lengths and Newton iterates below it
  see FL, FPE2, the falling Tf and nf at the stop (:func:`_stopped`);
- a Rosenbrock step that is :func:`_implausible` (non-finite, or a velocity change the forces at its ends
  cannot make: a path jump across the tendon's knee within the step) is redone in sub-steps, whatever the
  scheme;
- "sdirk2": the RK4 L_eff rate is limited to |L - L_eff| / h where RK4 would be unstable
  (:func:`_unit_rates`).

All arrays are float64 (int64 for indices) and modified in place. The code is compiled with numba
when available, otherwise it runs as plain Python (same source, same operation order).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit, jit_inline
from .elements import (
    NF_FLOOR,
    af_power,
    fpe1,
    fpe1_slope,
    fpe2,
    fpe2_slope,
    fse,
    fse_slope,
    fv,
    fv_slopes,
    yield_target,
)
from .ranges import FASCICLE_LENGTH_MIN_L0
from .vmath import vexp, vlog

# --- muscle parameter columns (mpar[m, :])
M_F0, M_L0, M_L0T, M_MASS, M_LMAX, M_ETA = 0, 1, 2, 3, 4, 5
M_C1, M_K1, M_LR1, M_C2, M_K2, M_LR2, M_CT, M_KT, M_LRT = 6, 7, 8, 9, 10, 11, 12, 13, 14
M_MODE, M_K = 15, 16
N_MPAR = 17

# --- fibre-type parameter columns (tpar[t, :])
T_OMEGA, T_BETA, T_RHO = 0, 1, 2
T_VMAX, T_CV0, T_CV1, T_AV0, T_AV1, T_AV2, T_BV = 3, 4, 5, 6, 7, 8, 9
T_AF, T_NF0, T_NF1, T_TL = 10, 11, 12, 13
T_AS1, T_AS2, T_TS, T_CY, T_VY, T_TY = 14, 15, 16, 17, 18, 19
T_TF1, T_TF2, T_TF3, T_TF4 = 20, 21, 22, 23
T_FMIN, T_FMAX, T_FHALF, T_SAG_ON, T_YIELD_ON = 24, 25, 26, 27, 28
N_TPAR = 29

# --- unit parameter columns (upar[u, :]); the type index is the int64 array utype
U_PCSA, U_THRESHOLD = 0, 1
# (fmax - fmin) / (1 - threshold): slope of the natural envelope in f0.5 per unit of U (0 if threshold >= 1)
U_FSLOPE = 2
# copies of the unit's fibre-type coefficients (pack.py; U_INV_FHALF = 1/f0.5 in 1/pps), so that the
# "ros2" unit loops read every operand from a contiguous column (upar is Fortran-ordered) and vectorise
U_TF1, U_TF2, U_TF3, U_TF4, U_FMIN, U_INV_FHALF, U_TL = 3, 4, 5, 6, 7, 8, 9
U_AS1, U_AS2, U_TS, U_SAG_ON, U_AF, U_NF0, U_NF1 = 10, 11, 12, 13, 14, 15, 16
N_UPAR = 17
#: (upar column, tpar column) pairs of those copies
UNIT_TYPE_COLUMNS = (
    (U_TF1, T_TF1), (U_TF2, T_TF2), (U_TF3, T_TF3), (U_TF4, T_TF4), (U_FMIN, T_FMIN), (U_TL, T_TL),
    (U_AS1, T_AS1), (U_AS2, T_AS2), (U_TS, T_TS),
    (U_SAG_ON, T_SAG_ON), (U_AF, T_AF), (U_NF0, T_NF0), (U_NF1, T_NF1),
)  # fmt: skip

# --- muscle state (mstate[m, :])
S_L, S_V, S_UEFF, S_UPREV, S_PPREV, S_STIMPREV, S_FORCE_F0, S_FCE_F0 = 0, 1, 2, 3, 4, 5, 6, 7
# ROS2 cache: net force G = FSE - FCE (F0) at the current state and its partials dG/dL, dG/dV, dG/dP
S_G, S_GL, S_GV, S_GP = 8, 9, 10, 11
# ROS2 cache: passive FPE1 (elastic part) and its first two L-derivatives at the current state
S_P1, S_P1L, S_P1LL = 12, 13, 14
#: Columns 0..N_MSTATE_SAVED-1 are the muscle's state and caches (what a refined step restores).
N_MSTATE_SAVED = 15
# ROS2 embedded error estimate of the last step (sum over its mechanics sub-steps of |y2 - y1|, the
# difference of the 2nd-order result and the embedded 1st-order one y_n + h k1): in L0 and L0/s
S_ERR_L, S_ERR_V = 15, 16
# error control ("auto" muscles): equal sub-steps the last step took (1 = not refined); other Rosenbrock
# muscles: those of the last step redone because it was implausible (_implausible; 0 before any)
S_NSUB = 17
# error control (Rosenbrock schemes): copy of columns 0..N_MSTATE_SAVED-1 at the start of the step
S_SAVE = 18
N_MSTATE = S_SAVE + N_MSTATE_SAVED

# --- unit state (ustate[u, :], Fortran-ordered: a column is contiguous over the units)
X_FINT, X_FEFF, X_LEFF, X_SAG, X_AF, X_FENV, X_YIELD, X_AFPREV = 0, 1, 2, 3, 4, 5, 6, 7
N_USTATE = 8
# "ros2" scratch columns after the state: the inputs of the unit's muscle broadcast to its units for the
# vectorised unit loops (activation and stimulus at step start/end, L_n, V_n, recruitment mode, 1.0 if
# the unit is advanced in this call), its type's sag factor and end-of-step yield, and the slow-path flag
X_IN_U0, X_IN_U1, X_IN_S0, X_IN_S1, X_IN_L, X_IN_V, X_IN_MODE, X_IN_STEP = 8, 9, 10, 11, 12, 13, 14, 15
X_IN_ESAG, X_IN_YEND, X_SLOW = 16, 17, 18
# error control (Rosenbrock schemes): copy of the unit state columns 0..N_USTATE-1 at the start of the step
X_SAVE = 19
N_USTATE_ALL = X_SAVE + N_USTATE

# --- fibre-type state and scratch (tstate[t, :])
Y_YIELD, Y_A, Y_TARGET, Y_EHALF, Y_ANEW = 0, 1, 2, 3, 4
# ROS2: per-type sag decay factor exp(-dt/TS) of the step, and the cached dFCE/dA_t = FL FV + FPE2 (F0)
Y_ESAG, Y_GA = 5, 6
# ROS2 cache: FL and dFL/dL at the current state, and the dt the factors Y_EHALF / Y_ESAG belong to
Y_FL, Y_FLL, Y_DT = 7, 8, 9
# ROS2: A_t at the end of the current mechanics sub-step
Y_ASUB = 10
#: Columns 0..N_TSTATE_SAVED-1 are restored by a refined step.
N_TSTATE_SAVED = 11
# error control (Rosenbrock schemes): copy of columns 0..N_TSTATE_SAVED-1 at the start of the step
Y_SAVE = 11
N_TSTATE = Y_SAVE + N_TSTATE_SAVED

MODE_NATURAL, MODE_NO_LEFF, MODE_CONTINUOUS, MODE_FES, MODE_DIRECT = 0, 1, 2, 3, 4
MODE_CODES = {"natural": 0, "natural_no_leff": 1, "natural_continuous": 2, "fes": 3}

#: Per-muscle scheme codes. Codes >= SCHEME_ROS2 are the Rosenbrock family stepped by _ros2_step, codes
#: below it the Newton-iterated ones stepped by _step_muscle_implicit (step_batch / run_batch test that).
SCHEME_SDIRK2, SCHEME_ROS2, SCHEME_ROS2_RESOLVED = 1, 2, 3
#: Scheme "auto" (error-controlled, see :func:`_advance_ros2_family`) on a "ros2" / "ros2_resolved" base.
SCHEME_AUTO_ROS2, SCHEME_AUTO_RESOLVED = 4, 5
#: Scheme "auto" (the default of MuscleBatch/MuscleBlock): "ros2" for every muscle whose tendon, at high
#: force, is at most this stiff in F0 per L0 of fascicle length (c_T L0 / L0T; 28 to 100 for every shipped
#: muscle but one), "ros2_resolved" for stiffer ones. With a very stiff tendon (pectoralis_major_clavicular,
#: L0T 0.3 cm for L0 14.4 cm: 1336 F0/L0) the force follows the fascicle at ~1000x its own scale and
#: ROS2's large error constant (gamma = 1 + 1/sqrt 2) on the tendon-mass mode costs 2.9 % F0 at 1 ms
#: (test_accuracy_all_muscles); "ros2_resolved" 0.028 %, "sdirk2" 0.082 % at 3x the cost.
AUTO_ROS2_MAX_TENDON_STIFFNESS_F0_PER_L0 = 300.0
#: Scheme "ros2_resolved": ROS2 with gamma = 1 - 1/sqrt 2 (L-stable too, a much smaller error constant) and
#: the mechanics ALWAYS resolved, rho(J) h <= ROS2_RESOLVED_OMEGA_H whatever the damping (the small
#: gamma tolerates only a ~17 % underestimate of the stiffness by the lagged Jacobian, so it is never
#: used on unresolved steps: with the "ros2" sub-step rule it diverged on feline muscles).
GAMMA_ROS2_RESOLVED = 1.0 - math.sqrt(0.5)
ROS2_RESOLVED_OMEGA_H = 0.1
GAMMA = 1.0 - math.sqrt(0.5)
#: ROS2 (Verwer et al. 1999) parameter, L-stable choice.
GAMMA_ROS2 = 1.0 + math.sqrt(0.5)
#: Natural-continuous U_eff filter time constants in s (spec 6): rising, falling.
TAU_UEFF_RISE_S, TAU_UEFF_FALL_S = 0.03, 0.15
_MAX_SUBSTEPS = 4096
#: SDIRK2 mechanics sub-stepping (see :func:`_mech_substeps`): target omega h, damping-ratio limit, cap.
#: 0.2 brings pectoralis_major_clavicular within 0.1 % F0 at 1 ms (0.082 %; 0.172 % with 0.5).
MECH_OMEGA_H = 0.2
#: The same criterion for the "ros2" mechanics sub-steps: omega h <= 0.25 (ROS2 has the larger error
#: constant on the lightly damped oscillation; 0.5 left deltoid_posterior at 0.10 % F0, 0.25 gives 0.06 %).
ROS2_OMEGA_H = 0.25
MECH_ZETA_MAX = 1.0
MECH_MAX_SUBSTEPS = 64
#: Scheme "auto": local tolerances of one step (force in F0, fascicle length in L0, velocity in L0/s)
#: and the most sub-steps a step is split into (:func:`_refine_muscle`).
AUTO_TOL_F0 = 5e-5
AUTO_TOL_L0 = 2e-5
AUTO_TOL_V = 5e-4
AUTO_MAX_SUBSTEPS = 64
AUTO_TRIGGER = 6.0
#: Rosenbrock schemes: a step is redone in sub-steps when its velocity change exceeds IMPLAUSIBLE_FACTOR
#: times what the net forces at its two ends allow, plus IMPLAUSIBLE_G_F0 (F0) for the CE force inside
#: the step (:func:`_implausible`).
IMPLAUSIBLE_FACTOR = 10.0
IMPLAUSIBLE_G_F0 = 2.0


@jit_inline
def _stopped(l_l0):
    """max(L, FASCICLE_LENGTH_MIN_L0): a fascicle length no shorter than the fascicle's hard stop
    (ranges.FASCICLE_LENGTH_MIN_L0). The state never lies below it; extrapolated lengths inside a step and
    Newton iterates may, and the element functions that divide by L or raise it to a power (FL, FPE2,
    Tf of the falling branch, nf) take the stop's value there instead of a non-finite one. The identity
    at every length of the normal regime."""
    return l_l0 if l_l0 > FASCICLE_LENGTH_MIN_L0 else FASCICLE_LENGTH_MIN_L0


@jit
def _f_env(mode, u, stim_pps, threshold, tpar, ti):
    """Firing frequency of a unit in f0.5 (spec 4.4 natural, 4.5 FES, or given directly)."""
    if mode == MODE_DIRECT:
        return u
    if mode == MODE_FES:
        if u >= threshold:
            return stim_pps / tpar[ti, T_FHALF]
        return 0.0
    on = threshold if threshold > 0.001 else 0.001
    if u < on:
        return 0.0
    fmin = tpar[ti, T_FMIN]
    return fmin + (tpar[ti, T_FMAX] - fmin) * (u - threshold) / (1.0 - threshold)


@jit
def _unit_rates(fenv, l_l0, y, fint, feff, leff, sag, tpar, ti, use_leff, inv_h):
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
    dt,
    n_sub,
    mode,
    u0,
    du,
    s0,
    ds,
    threshold,
    l0,
    lslope,
    ytgt,
    yn,
    ehalf,
    ty,
    tpar,
    ti,
    use_leff,
    fint,
    feff,
    leff,
    sag,
):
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
def _substeps(dt, l_a, l_b, leff, af_value, tl):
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


@jit_inline
def _mech_substeps(dt, jl, jv, omega_h, zeta_max):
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
def _mech_substeps_resolved(dt, jl, jv, rho_h):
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
def mechanics_residual(m, l_l0, v_l0_per_s, path_m, w_prev, w_new, mpar, tpar, tstate, t_lo, t_hi):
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
def _solve_stage(m, lc, vc, gdt, path_m, w_prev, w_new, v_guess, mpar, tpar, tstate, t_lo, t_hi):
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
def _stop_fascicle(l_l0, v):
    """The fascicle's hard stop (ranges.FASCICLE_LENGTH_MIN_L0) for a step that ends at L below it: the
    step ends at the stop, moving outward or at rest (V = max(V, 0)), an inelastic stop. Returns (L, V).
    Reached only with the CE force clipped at 0 (spec 1.2) and the tendon slack, where nothing else in the
    model would stop the fascicle before zero length."""
    return FASCICLE_LENGTH_MIN_L0, (v if v > 0.0 else 0.0)


@jit_inline
def _sdirk2_steps(m, n, h_total, f_a, f_b, l_l0, v, p0, p1_m, mpar, tpar, tstate, t_lo, t_hi):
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


# ----------------------------------------------------------------------------------------------------
# Scheme "ros2": exponential motor-unit update + linearly implicit (Rosenbrock) mechanics.
#
# Layout for speed: one compiled function (_ros2_step) advances the whole batch by one step, and every
# helper it calls inside a loop takes and returns scalars only (the two unit phases
# _advance_units_vectorised / _af_vectorised take the arrays, once per step). In numba, an array passed to
# a helper (even an inlined one) costs an atomic reference-count increment and decrement per call unless
# the compiler can prune them; with array-taking helpers in the unit loop these atomics were 42 % of the
# step time (perf: the samples sat in NRT_incref/NRT_decref).


@jit_inline
def _softplus_logistic(x):
    """(softplus(x), logistic(x)) with one exp and one log1p."""
    if x > 0.0:
        e = math.exp(-x)
        return x + math.log1p(e), 1.0 / (1.0 + e)
    e = math.exp(x)
    return math.log1p(e), e / (1.0 + e)


@jit_inline
def _softplus(x):
    """softplus(x) = ln(1 + e^x), as elements.softplus (same operations)."""
    if x > 0.0:
        return x + math.log1p(math.exp(-x))
    return math.log1p(math.exp(x))


@jit_inline
def _exp_neg_taylor(r):
    """exp(-r) for 0 <= r <= 1/16: degree-7 Taylor polynomial (relative error < 6e-15)."""
    c = 1.0 / 120.0 - r * (1.0 / 720.0 - r * (1.0 / 5040.0))
    return 1.0 - r * (1.0 - r * (0.5 - r * (1.0 / 6.0 - r * (1.0 / 24.0 - r * c))))


@jit_inline
def _exp_neg(r):
    """exp(-r) for r >= 0: :func:`_exp_neg_taylor` for r <= 1/16, else math.exp (only the scalar unit
    path gets there). r = dt/Tf is in (0.005, 0.05) at dt = 1 ms."""
    if r <= 0.0625:
        return _exp_neg_taylor(r)
    return math.exp(-r)


@jit_inline
def _cascade_e(x1, x2, fa, fb, inv_h, tf, r, e):
    """:func:`_cascade` given r = h/Tf and e = exp(-r)."""
    a = tf * (fb - fa) * inv_h  # Tf f'
    d1 = x1 - fa + a  # deviations from the particular solution x1p = f - Tf f', x2p = f - 2 Tf f'
    d2 = x2 - fa + 2.0 * a
    return fb - a + d1 * e, fb - 2.0 * a + (d2 + d1 * r) * e


@jit_inline
def _cascade(x1, x2, fa, fb, h, inv_h, tf):
    """Exact solution over h of x1' = (f - x1)/Tf, x2' = (x1 - x2)/Tf for f linear from fa to fb and Tf
    constant (spec 1.1 item 10 with Tf frozen over the piece); inv_h = 1/h."""
    r = h / tf
    return _cascade_e(x1, x2, fa, fb, inv_h, tf, r, _exp_neg(r))


@jit_inline
def _tf_branch(rising, l_l0, f_env, af_value, tf1, tf2, tf3, tf4):
    """Rise/fall time constant Tf (s) of the chosen branch (spec 1.1 item 10); the falling branch divides
    by L taken at least FASCICLE_LENGTH_MIN_L0 (an extrapolated length can pass the fascicle's stop)."""
    if rising:
        return tf1 * l_l0 * l_l0 + tf2 * f_env
    return (tf3 + tf4 * af_value) / _stopped(l_l0)


@jit_inline
def _cascade_piece(ta, tb, inv_hp, fa, fb, fint, feff, l0, lslope, af_mid, tf1, tf2, tf3, tf4):
    """Advance (f_int, f_eff) over [ta, tb] (inv_hp = 1/(tb - ta)) with f_env linear from fa to fb. The
    branch is selected at the start; if f_int - f_eff changes sign over the piece, the crossing time is
    located by linear interpolation and the rest of the piece is integrated with the other branch."""
    hp = tb - ta
    if hp <= 0.0:
        return fint, feff
    if fint == 0.0 and feff == 0.0 and fa == 0.0 and fb == 0.0:
        return fint, feff  # unit at rest
    rising = fint >= feff
    lm = l0 + lslope * (0.5 * (ta + tb))
    tf = _tf_branch(rising, lm, 0.5 * (fa + fb), af_mid, tf1, tf2, tf3, tf4)
    x1, x2 = _cascade(fint, feff, fa, fb, hp, inv_hp, tf)
    if (x1 >= x2) == rising:
        return x1, x2
    d0 = fint - feff
    d1 = x1 - x2
    frac = d0 / (d0 - d1)
    if frac < 0.0:
        frac = 0.0
    elif frac > 1.0:
        frac = 1.0
    tc = ta + frac * hp
    fc = fa + frac * (fb - fa)
    if tc > ta:
        lm = l0 + lslope * (0.5 * (ta + tc))
        tf = _tf_branch(rising, lm, 0.5 * (fa + fc), af_mid, tf1, tf2, tf3, tf4)
        fint, feff = _cascade(fint, feff, fa, fc, tc - ta, 1.0 / (tc - ta), tf)
    if tb > tc:
        lm = l0 + lslope * (0.5 * (tc + tb))
        tf = _tf_branch(not rising, lm, 0.5 * (fc + fb), af_mid, tf1, tf2, tf3, tf4)
        fint, feff = _cascade(fint, feff, fc, fb, tb - tc, 1.0 / (tb - tc), tf)
    return fint, feff


@jit_inline
def _f_on(mode, u, stim_pps, threshold, fslope, fmin, inv_fhalf):
    """f_env of a recruited unit (no threshold test): natural envelope, FES stimulus (times 1/f0.5:
    a division per unit and step less), or direct."""
    if mode == MODE_DIRECT:
        return u
    if mode == MODE_FES:
        return stim_pps * inv_fhalf
    return fmin + fslope * (u - threshold)


@jit_inline
def _advance_leff(h, l0, lslope, leff, inv_tau):
    """L_eff over h for dL_eff/dt = (L - L_eff)^3 / tau with tau frozen and L = l0 + lslope t (spec 1.1
    item 7): Strang splitting of g = L - L_eff into the drift g' = lslope (exact) and the decay
    g' = -g^3/tau (exact: g / sqrt(1 + 2 g^2 t / tau)). Second order, unconditionally stable."""
    g = l0 - leff + 0.5 * h * lslope
    x = 2.0 * g * g * h * inv_tau
    # 1/sqrt(1 + x) by its series for small x (error < 3e-13 relative)
    g = g * (1.0 - x * (0.5 - 0.375 * x)) if x < 1e-4 else g / math.sqrt(1.0 + x)
    g = g + 0.5 * h * lslope
    return l0 + lslope * h - g


@jit_inline
def _af_value(f_eff_f05, l_eff_l0, yield_, sag, af, nf0, nf1):
    """Af = 1 - exp(-z), z = (Y S f_eff/(af nf))^nf, nf = nf0 + nf1 (1/L_eff - 1) floored at NF_FLOOR
    (spec 1.1 item 6): as :func:`elements.af_power`, with a single division; z capped at 700. Branch-free
    and libm-free (vmath), so the loop over the units vectorises."""
    y = yield_ * sag * f_eff_f05
    active = y > 0.0
    num = (nf0 - nf1) * l_eff_l0 + nf1  # nf = num / L_eff
    den = l_eff_l0 * num * af
    inv = 1.0 / (den if active else 1.0)  # a resting unit never divides (plain Python would raise at 0)
    nf = num * num * inv * af
    floored = nf < NF_FLOOR
    base = y / (af * NF_FLOOR) if floored else y * l_eff_l0 * l_eff_l0 * inv  # y / (af nf)
    nf = NF_FLOOR if floored else nf
    # selects, not an early return: a data-dependent exit in the unit loop cost ~13 ns per unit
    z = vexp(nf * vlog(base if active else 1.0))
    z = 700.0 if z > 700.0 else z
    af_value = 1.0 - vexp(-z)
    return af_value if active else 0.0


@jit_inline
def _af_mid(af_n, af_prev):
    """Af at mid-step, extrapolated from the last two steps and clamped to [0, af_n + (1 - af_n)/2]; it
    freezes Tf (fall) and tau of L_eff over the step."""
    af_mid = af_n + 0.5 * (af_n - af_prev)
    if af_mid < 0.0:
        af_mid = 0.0
    elif af_mid > af_n + 0.5 * (1.0 - af_n):
        af_mid = af_n + 0.5 * (1.0 - af_n)
    return af_mid


@jit_inline
def _leff_inv_tau(af_mid, tl):
    """1/tau of the L_eff decay, tau = TL (1 - Af) with 1 - Af floored at 1e-300."""
    om = 1.0 - af_mid
    if om < 1e-300:
        om = 1e-300
    return 1.0 / (tl * om)


@jit_inline
def _envelope_ends(mode, u0, u1, s0, s1, threshold, fslope, fmin, inv_fhalf):
    """f_env of a unit at the start and end of a step (activation u0 -> u1, stimulus s0 -> s1): returns
    (on, on_a, on_b, fa, fb), the recruitment threshold in use (natural modes: at least 0.001), whether
    the unit is recruited at either end, and f_env there (0 when not recruited)."""
    on = threshold
    if mode != MODE_FES and on < 0.001:
        on = 0.001
    on_a = u0 >= on
    on_b = u1 >= on
    fa = _f_on(mode, u0, s0, threshold, fslope, fmin, inv_fhalf) if on_a else 0.0
    fb = _f_on(mode, u1, s1, threshold, fslope, fmin, inv_fhalf) if on_b else 0.0
    return on, on_a, on_b, fa, fb


@jit_inline
def _advance_unit_fast(
    h, inv_h, mode, u0, u1, s0, s1, threshold, fslope, l0, lslope, use_leff,
    fint, feff, leff, sag, af_n, af_prev, esag,
    tf1, tf2, tf3, tf4, fmin, inv_fhalf, tl, as1, as2, ts, sag_on,
):  # fmt: skip
    """The common case of :func:`_advance_unit_exp` with selects only (no data-dependent exit), so that
    the loop over all units vectorises: no recruitment switch, no rise/fall flip and no sag switch
    inside the step, Tf >= 16 h, and not MODE_DIRECT. Returns (f_int, f_eff, L_eff, S, f_env at the end,
    ok); when ok the first five are bit for bit those of _advance_unit_exp (same operations), otherwise
    the unit must take _advance_unit_exp."""
    af_mid = _af_mid(af_n, af_prev)
    # the loop evaluates this for every unit, so no division may trap or warn where the result is not
    # used: TL may be 0 in the no-L_eff modes, Tf 0 for a resting unit with TF1 = 0
    leff_new = _advance_leff(h, l0, lslope, leff, _leff_inv_tau(af_mid, tl if use_leff else 1.0))
    leff = leff_new if use_leff else leff
    _on, on_a, on_b, fa, fb = _envelope_ends(mode, u0, u1, s0, s1, threshold, fslope, fmin, inv_fhalf)
    # _cascade_piece(0, h, ...) without the flip: branch at the start, Tf at mid-step
    rest = fint == 0.0 and feff == 0.0 and fa == 0.0 and fb == 0.0
    rising = fint >= feff
    lm = l0 + lslope * (0.5 * (0.0 + h))
    tf = _tf_branch(rising, lm, 0.5 * (fa + fb), af_mid, tf1, tf2, tf3, tf4)
    tf_ok = tf > 0.0
    tf = tf if tf_ok else 1.0
    r = h / tf
    # _cascade without _exp_neg's libm-like branch (r > 1/16: Tf < 16 dt) that the loop would evaluate
    # for every unit; such a unit takes the scalar path
    x1, x2 = _cascade_e(fint, feff, fa, fb, inv_h, tf, r, _exp_neg_taylor(r))
    flip = (x1 >= x2) != rising
    fint_new = fint if rest else x1
    feff_new = feff if rest else x2
    low0 = feff < 0.1
    low1 = feff_new < 0.1
    tgt0 = as1 if low0 else as2
    sag_new = tgt0 + (sag - tgt0) * esag
    sag = sag_new if sag_on != 0.0 else sag
    ok = (mode != MODE_DIRECT) & (on_a == on_b) & (rest | ((not flip) & (r <= 0.0625) & tf_ok))
    ok = ok & ((sag_on == 0.0) | (low0 == low1))
    return fint_new, feff_new, leff, sag, fb, ok


@jit
def _advance_units_vectorised(h, inv_h, upar, ustate, ku_lo, ku_hi):
    """Every unit ku_lo..ku_hi-1 with X_IN_STEP set (inputs broadcast to the X_IN_* columns): the common
    case (:func:`_advance_unit_fast`) for all of them in one loop over contiguous columns, stored where it
    applies; X_SLOW is set (and the state left as it was) where the unit must take _advance_unit_exp."""
    for ku in range(ku_lo, ku_hi):
        step = ustate[ku, X_IN_STEP] != 0.0
        mode = ustate[ku, X_IN_MODE]
        use_leff = (mode == MODE_NATURAL) | (mode == MODE_FES)
        fint0 = ustate[ku, X_FINT]
        feff0 = ustate[ku, X_FEFF]
        leff0 = ustate[ku, X_LEFF]
        sag0 = ustate[ku, X_SAG]
        af_n = ustate[ku, X_AF]
        # a unit of a muscle not stepped here has stale inputs (0 after a reset): L = 1 keeps Tf finite
        l_n = ustate[ku, X_IN_L] if step else 1.0
        v_n = ustate[ku, X_IN_V]
        fint, feff, leff, sag, f_end, ok = _advance_unit_fast(
            h, inv_h, mode, ustate[ku, X_IN_U0], ustate[ku, X_IN_U1], ustate[ku, X_IN_S0],
            ustate[ku, X_IN_S1], upar[ku, U_THRESHOLD], upar[ku, U_FSLOPE], l_n, v_n, use_leff,
            fint0, feff0, leff0, sag0, af_n, ustate[ku, X_AFPREV], ustate[ku, X_IN_ESAG],
            upar[ku, U_TF1], upar[ku, U_TF2], upar[ku, U_TF3], upar[ku, U_TF4], upar[ku, U_FMIN],
            upar[ku, U_INV_FHALF], upar[ku, U_TL], upar[ku, U_AS1], upar[ku, U_AS2], upar[ku, U_TS],
            upar[ku, U_SAG_ON],
        )  # fmt: skip
        # VM 4.0 modes: nf uses the predicted end-of-step fascicle length (spec 6), at least the stop
        leff = leff if use_leff else _stopped(l_n + v_n * h)
        put = step & ok
        # every operand loaded unconditionally: a load inside one arm of a select stops the vectoriser
        af_prev0 = ustate[ku, X_AFPREV]
        fenv0 = ustate[ku, X_FENV]
        y0 = ustate[ku, X_YIELD]
        y_end = ustate[ku, X_IN_YEND]
        ustate[ku, X_FINT] = fint if put else fint0
        ustate[ku, X_FEFF] = feff if put else feff0
        ustate[ku, X_LEFF] = leff if put else leff0
        ustate[ku, X_SAG] = sag if put else sag0
        ustate[ku, X_AFPREV] = af_n if put else af_prev0
        ustate[ku, X_FENV] = f_end if put else fenv0
        ustate[ku, X_YIELD] = y_end if put else y0
        ustate[ku, X_SLOW] = 1.0 if step & (not ok) else 0.0


@jit
def _af_vectorised(upar, ustate, ku_lo, ku_hi):
    """Af (:func:`_af_value`) of every unit ku_lo..ku_hi-1 with X_IN_STEP set, in one vectorisable loop."""
    for ku in range(ku_lo, ku_hi):
        af_value = _af_value(
            ustate[ku, X_FEFF], ustate[ku, X_LEFF], ustate[ku, X_YIELD], ustate[ku, X_SAG],
            upar[ku, U_AF], upar[ku, U_NF0], upar[ku, U_NF1],
        )  # fmt: skip
        af_old = ustate[ku, X_AF]  # loaded unconditionally (see _advance_units_vectorised)
        ustate[ku, X_AF] = af_value if ustate[ku, X_IN_STEP] != 0.0 else af_old


@jit_inline
def _advance_unit_exp(
    h, inv_h, mode, u0, u1, s0, s1, threshold, fslope, l0, lslope, use_leff,
    fint, feff, leff, sag, af_n, af_prev, esag,
    tf1, tf2, tf3, tf4, fmin, inv_fhalf, tl, as1, as2, ts, sag_on,
):  # fmt: skip
    """One step of a unit's (f_int, f_eff, L_eff, S), see the module docstring; scalars only (the unit's
    threshold and envelope slope, its type's coefficients). Returns the new (f_int, f_eff, L_eff, S,
    f_env at the step end)."""
    af_mid = _af_mid(af_n, af_prev)
    if use_leff:
        leff = _advance_leff(h, l0, lslope, leff, _leff_inv_tau(af_mid, tl))
    # f_env over the step: linear while recruited, 0 otherwise; one switch at most (u, stim linear)
    feff0 = feff
    if mode == MODE_DIRECT:
        fb = u0
        fint, feff = _cascade_piece(0.0, h, inv_h, u0, u0, fint, feff, l0, lslope, af_mid, tf1, tf2, tf3, tf4)
    else:
        on, on_a, on_b, fa, fb = _envelope_ends(mode, u0, u1, s0, s1, threshold, fslope, fmin, inv_fhalf)
        if on_a == on_b:
            fint, feff = _cascade_piece(
                0.0, h, inv_h, fa, fb, fint, feff, l0, lslope, af_mid, tf1, tf2, tf3, tf4
            )
        else:
            ts_on = h * (on - u0) / (u1 - u0)
            if ts_on < 0.0:
                ts_on = 0.0
            elif ts_on > h:
                ts_on = h
            fs = _f_on(mode, on, s0 + (s1 - s0) * (ts_on * inv_h), threshold, fslope, fmin, inv_fhalf)
            inv_a = 1.0 / ts_on if ts_on > 0.0 else 0.0
            inv_b = 1.0 / (h - ts_on) if ts_on < h else 0.0
            f1a, f1b, f2a, f2b = (fa, fs, 0.0, 0.0) if on_a else (0.0, 0.0, fs, fb)
            fint, feff = _cascade_piece(
                0.0, ts_on, inv_a, f1a, f1b, fint, feff, l0, lslope, af_mid, tf1, tf2, tf3, tf4
            )
            fint, feff = _cascade_piece(
                ts_on, h, inv_b, f2a, f2b, fint, feff, l0, lslope, af_mid, tf1, tf2, tf3, tf4
            )
    # sag (spec 1.1 item 8): exact exponential; a switch of a_S inside the step is located linearly
    if sag_on != 0.0:
        low0 = feff0 < 0.1
        low1 = feff < 0.1
        tgt0 = as1 if low0 else as2
        if low0 == low1:
            sag = tgt0 + (sag - tgt0) * esag
        else:
            tc = h * (0.1 - feff0) / (feff - feff0)
            tgt1 = as1 if low1 else as2
            sag = tgt0 + (sag - tgt0) * math.exp(-tc / ts)
            sag = tgt1 + (sag - tgt1) * math.exp(-(h - tc) / ts)
    return fint, feff, leff, sag, fb


@jit_inline
def _fpe2_pair(l_l0, c2, k2, lr2):
    """(FPE2, dFPE2/dL) = min(0, c2 (exp(k2 (L - Lr2)) - 1)) (spec 1.1 item 3) without the exp where
    the clip applies (c2 (e^x - 1) < 0 needs c2 and x of opposite signs)."""
    x = k2 * (l_l0 - lr2)
    if (c2 < 0.0 and x > 0.0) or (c2 > 0.0 and x < 0.0):
        e = math.exp(x)
        return c2 * (e - 1.0), c2 * k2 * e
    return 0.0, 0.0


@jit_inline
def _fl_pair(l_l0, log_l, omega, beta, rho):
    """(FL, dFL/dL) of spec 1.1 item 4 with L^beta = exp(beta ln L) and |x|^rho = exp(rho ln |x|)
    (ln L shared by the fibre types of a muscle)."""
    lb = math.exp(beta * log_l)
    x = (lb - 1.0) / omega
    if x == 0.0:
        return 1.0, 0.0
    axr = math.exp(rho * math.log(abs(x)))
    f_l = math.exp(-axr)
    return f_l, -f_l * rho * axr / x * beta * lb / (l_l0 * omega)


@jit_inline
def _fv_slopes(v, l_l0, vmax, cv0, cv1, av0, av1, av2, bv):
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
def _fv_branch(lengthening, v, l_l0, vmax, cv0, cv1, av0, av1, av2, bv):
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


@jit_inline
def _ueff_rk4(ueff, u0, u1, dt):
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
def _continuous_activations(m, ueff, upar, utype, ustart, ustate, tstate):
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


@jit
def _ros2_step(
    n, dt, act, path, stim, prime, schemes, m_lo, m_hi,
    mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate,
):  # fmt: skip
    """Schemes "ros2" and "ros2_resolved" (see the module docstring): advance every muscle m in
    m_lo..m_hi-1 whose scheme schemes[m] is of the Rosenbrock family (>= SCHEME_ROS2; the "auto" codes
    step on their base) by dt to the end-of-step inputs in row n of the [time, muscle] arrays act,
    path (m) and stim (pulses/s). Units of other muscles are not touched (their X_IN_STEP is 0), so a
    range of one muscle advances that muscle alone, with the arithmetic of a whole-batch call.

    With ``prime`` set, nothing is advanced: the mechanics caches (G and its partials, the Taylor data of
    FPE1 and FL) are filled for the current state, path S_PPREV and A_t = Y_A (after a reset), for EVERY
    muscle whatever its scheme ("sdirk2" muscles use S_GL / S_GV for their first sub-step count)."""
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
                if tpar[ti, T_YIELD_ON] != 0.0:
                    tstate[ti, Y_TARGET] = yield_target(v_n, tpar[ti, T_CY], tpar[ti, T_VY])
                else:
                    tstate[ti, Y_TARGET] = 1.0
                tstate[ti, Y_ANEW] = 0.0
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
    for m in range(m_lo, m_hi):
        resolved = schemes[m] == SCHEME_ROS2_RESOLVED or schemes[m] == SCHEME_AUTO_RESOLVED
        if not prime and schemes[m] < SCHEME_ROS2:
            continue
        l_n = mstate[m, S_L]
        v_n = mstate[m, S_V]
        u0 = mstate[m, S_UPREV]
        p0 = mstate[m, S_PPREV]
        s0 = mstate[m, S_STIMPREV]
        t_lo = tstart[m]
        t_hi = tstart[m + 1]
        k = mpar[m, M_K]
        l0 = mpar[m, M_L0]
        l0t = mpar[m, M_L0T]
        ct = mpar[m, M_CT]
        kt = mpar[m, M_KT]
        lrt = mpar[m, M_LRT]
        if prime:
            u1 = u0
            p1_m = p0
            s1_pps = s0
            for ti in range(t_lo, t_hi):
                tstate[ti, Y_ANEW] = tstate[ti, Y_A]
            n_mech = 0
        else:
            u1 = act[n, m]
            p1_m = path[n, m]
            s1_pps = stim[n, m]
            mode = int(mpar[m, M_MODE])
            if mode == MODE_CONTINUOUS:
                _continuous_activations(m, mstate[m, S_UEFF], upar, utype, ustart, ustate, tstate)
            else:
                for ku in range(ustart[m], ustart[m + 1]):
                    tstate[utype[ku], Y_ANEW] += upar[ku, U_PCSA] * ustate[ku, X_AF]
            l_end = l_n + v_n * dt
            # Sub-steps: an underdamped, unresolved tendon-mass mode (the sub-stepping criterion of
            # "sdirk2" with omega h <= ROS2_OMEGA_H, and the tendon stiffness at the predicted step end if
            # stiffer) gets n_mech ROS2 sub-steps instead of one step (whose error constant is large there).
            jl_pred = -k * fse_slope((p1_m - l_end * l0) / l0t, ct, kt, lrt) * l0
            jl_pred /= l0t
            jl_prev = k * mstate[m, S_GL]
            jl_min = jl_prev if jl_prev < jl_pred else jl_pred
            if resolved:
                n_mech = _mech_substeps_resolved(dt, jl_min, k * mstate[m, S_GV], ROS2_RESOLVED_OMEGA_H)
            else:
                n_mech = _mech_substeps(dt, jl_min, k * mstate[m, S_GV], ROS2_OMEGA_H, MECH_ZETA_MAX)
        # mechanics: ROS2 on y = (L, V), y' = (V, K G(L, V, P(t), A(t))) in n_sub equal sub-steps (1 unless
        # the tendon-mass mode is underdamped and unresolved, see above), path and A_t linear over the step;
        # the exact Jacobian and G at a sub-step start are those of the last full evaluation (cached), the
        # second stage is at the END of the sub-step
        if not prime:
            for ti in range(t_lo, t_hi):
                eh = tstate[ti, Y_EHALF]
                y_t = tstate[ti, Y_TARGET]
                tstate[ti, Y_YIELD] = y_t + (tstate[ti, Y_YIELD] - y_t) * (eh * eh)
        eta = mpar[m, M_ETA]
        lmax = mpar[m, M_LMAX]
        c1 = mpar[m, M_C1]
        k1 = mpar[m, M_K1]
        lr1 = mpar[m, M_LR1]
        c2 = mpar[m, M_C2]
        k2 = mpar[m, M_K2]
        lr2 = mpar[m, M_LR2]
        n_sub = n_mech if n_mech > 1 else 1
        h = dt / n_sub
        gh = (GAMMA_ROS2_RESOLVED if resolved else GAMMA_ROS2) * h
        l_new = l_n
        v_new = v_n
        f_se = 0.0
        raw = 0.0
        err_l = 0.0
        err_v = 0.0
        for j in range(n_sub):
            last = j == n_sub - 1
            frac = (j + 1.0) / n_sub
            p_end = p1_m if last else p0 + frac * (p1_m - p0)
            ga_dot = 0.0
            for ti in range(t_lo, t_hi):
                a_0 = tstate[ti, Y_A]
                a_1 = tstate[ti, Y_ANEW]
                tstate[ti, Y_ASUB] = a_1 if last else a_0 + frac * (a_1 - a_0)
                ga_dot += tstate[ti, Y_GA] * (a_1 - a_0)
            ft = k * (mstate[m, S_GP] * (p1_m - p0) - ga_dot) * inv_dt  # d(K G)/dt at fixed (L, V)
            k_g_n = k * mstate[m, S_G]
            jl = k * mstate[m, S_GL]
            jv = k * mstate[m, S_GV]
            l_s = l_new
            v_s = v_new
            lengthening = v_s > 0.0
            d_l = 0.0
            d_v = 0.0
            for attempt in range(2):
                if not prime:
                    # the two ROS2 stages, W = I - gamma h J, J = [[0, 1], [jl, jv]]
                    inv_det = 1.0 / (1.0 - gh * jv - gh * gh * jl)
                    k1v = (k_g_n + gh * ft + gh * jl * v_s) * inv_det
                    k1l = v_s + gh * k1v
                    l2 = l_s + h * k1l
                    v2 = v_s + h * k1v
                    # G at the second stage (END of the sub-step: path p_end, A_t = Y_ASUB) with FV on the
                    # branch ``lengthening``; FSE, FPE2, FV exact, FL (linear) and FPE1 (quadratic)
                    # Taylor-expanded about the cached length S_L (|dL| ~ |V| h; error below O(h^3))
                    f_se2 = ct * kt * _softplus(((p_end - l2 * l0) / l0t - lrt) / kt)
                    dl = l2 - mstate[m, S_L]
                    raw2 = mstate[m, S_P1] + dl * (mstate[m, S_P1L] + 0.5 * dl * mstate[m, S_P1LL]) + eta * v2
                    p2s, _p2s_l = _fpe2_pair(_stopped(l2), c2, k2, lr2)  # stage value: may pass the stop
                    for ti in range(t_lo, t_hi):
                        a = tstate[ti, Y_ASUB]
                        if a == 0.0:
                            continue
                        f_v = _fv_branch(
                            lengthening, v2, l2, tpar[ti, T_VMAX], tpar[ti, T_CV0], tpar[ti, T_CV1],
                            tpar[ti, T_AV0], tpar[ti, T_AV1], tpar[ti, T_AV2], tpar[ti, T_BV],
                        )  # fmt: skip
                        raw2 += a * ((tstate[ti, Y_FL] + tstate[ti, Y_FLL] * dl) * f_v + p2s)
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
                # G = FSE - FCE and its partials at the new state (path p_end, A_t = Y_ASUB); caches the
                # Taylor data of FPE1 (elastic part) and FL, and dFCE/dA_t = FL FV + FPE2 (0 if FCE clipped)
                sp, lg = _softplus_logistic(((p_end - l_new * l0) / l0t - lrt) / kt)
                f_se = ct * kt * sp
                f_se_lt = ct * lg
                sp1, lg1 = _softplus_logistic((l_new / lmax - lr1) / k1)
                raw = c1 * k1 * sp1
                raw_l = c1 * lg1 / lmax
                mstate[m, S_P1] = raw
                mstate[m, S_P1L] = raw_l
                mstate[m, S_P1LL] = raw_l * (1.0 - lg1) / (k1 * lmax)
                mstate[m, S_L] = l_new  # the Taylor data refer to this length
                raw += eta * v_new
                raw_v = eta
                p2, p2_l = _fpe2_pair(l_new, c2, k2, lr2)
                log_l = math.log(l_new)
                for ti in range(t_lo, t_hi):
                    f_l, f_l_l = _fl_pair(l_new, log_l, tpar[ti, T_OMEGA], tpar[ti, T_BETA], tpar[ti, T_RHO])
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
                if raw < 0.0:  # F_CE = max(0, ...) (spec 1.2)
                    raw = 0.0
                    raw_l = 0.0
                    raw_v = 0.0
                    for ti in range(t_lo, t_hi):
                        tstate[ti, Y_GA] = 0.0
                mstate[m, S_G] = f_se - raw
                mstate[m, S_GL] = -f_se_lt * l0 / l0t - raw_l
                mstate[m, S_GV] = -raw_v
                mstate[m, S_GP] = f_se_lt / l0t
                if not prime and attempt == 0 and (v_new > 0.0) != lengthening:
                    # The FV branch switched inside the sub-step (the FV slope jumps up to ~2x at V = 0): it
                    # is redone on the end point's branch with the Jacobian of the tentative end point (the
                    # start J of the other branch can underestimate the stiffness beyond what ROS2
                    # tolerates). Rare: a few steps per path reversal; local error O(h^2) there.
                    jl = k * mstate[m, S_GL]
                    jv = k * mstate[m, S_GV]
                    lengthening = not lengthening
                    continue
                if not prime:
                    err_l += abs(d_l)
                    err_v += abs(d_v)
                break
        for ti in range(t_lo, t_hi):
            tstate[ti, Y_A] = tstate[ti, Y_ANEW]
        if prime:
            continue
        mstate[m, S_L] = l_new
        mstate[m, S_V] = v_new
        mstate[m, S_UPREV] = u1
        mstate[m, S_PPREV] = p1_m
        mstate[m, S_STIMPREV] = s1_pps
        mstate[m, S_FORCE_F0] = f_se
        mstate[m, S_FCE_F0] = raw
        mstate[m, S_ERR_L] = err_l
        mstate[m, S_ERR_V] = err_v


@jit
def prime_batch(mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate):
    """Fill the mechanics caches (G and partials, Taylor data) for the current state after a reset."""
    dummy = np.zeros((1, mpar.shape[0]))
    schemes = np.full(mpar.shape[0], SCHEME_ROS2, dtype=np.int64)
    _ros2_step(
        0, 1.0, dummy, dummy, dummy, True, schemes, 0, mpar.shape[0],
        mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate,
    )  # fmt: skip


@jit
def jump_inputs(u, p_m, s_pps, mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate):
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


@jit
def _step_muscle_implicit(
    m, dt, u1, p1_m, s1_pps, mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate
):
    """Scheme "sdirk2": RK4 motor units + Newton-iterated SDIRK2 mechanics."""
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
    for ti in range(t_lo, t_hi):
        eh = tstate[ti, Y_EHALF]
        tstate[ti, Y_YIELD] = tstate[ti, Y_TARGET] + (tstate[ti, Y_YIELD] - tstate[ti, Y_TARGET]) * (eh * eh)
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


@jit_inline
def _is_auto(code):
    return code >= SCHEME_AUTO_ROS2  # SCHEME_AUTO_ROS2 or SCHEME_AUTO_RESOLVED


@jit
def _save_muscle(m, tstart, ustart, mstate, ustate, tstate):
    """Copy muscle m's state (and caches) into its save columns."""
    for j in range(N_MSTATE_SAVED):
        mstate[m, S_SAVE + j] = mstate[m, j]
    for j in range(N_USTATE):
        for ku in range(ustart[m], ustart[m + 1]):
            ustate[ku, X_SAVE + j] = ustate[ku, j]
    for ti in range(tstart[m], tstart[m + 1]):
        for j in range(N_TSTATE_SAVED):
            tstate[ti, Y_SAVE + j] = tstate[ti, j]


@jit
def _restore_muscle(m, tstart, ustart, mstate, ustate, tstate):
    """Muscle m's state (and caches) back from its save columns (:func:`_save_muscle`)."""
    for j in range(N_MSTATE_SAVED):
        mstate[m, j] = mstate[m, S_SAVE + j]
    for j in range(N_USTATE):
        for ku in range(ustart[m], ustart[m + 1]):
            ustate[ku, j] = ustate[ku, X_SAVE + j]
    for ti in range(tstart[m], tstart[m + 1]):
        for j in range(N_TSTATE_SAVED):
            tstate[ti, j] = tstate[ti, Y_SAVE + j]


@jit_inline
def _step_error(m, dt, mpar, mstate):
    """Error indicator of the step just taken by muscle m, in units of the local tolerances (above
    AUTO_TRIGGER, or NaN, the step is redone by :func:`_refine_muscle`). From the ROS2 embedded
    estimates S_ERR_L (L0) and S_ERR_V (L0/s), the force error that the length error makes through
    the tendon (its stiffness at the new state) and, for the motor units (advanced with L extrapolated
    by the start velocity), the length that extrapolation missed, |L_new - L_n - V_n dt|, taken
    through the tendon too."""
    l0 = mpar[m, M_L0]
    l0t = mpar[m, M_L0T]
    lt = (mstate[m, S_PPREV] - mstate[m, S_L] * l0) / l0t
    k_t = fse_slope(lt, mpar[m, M_CT], mpar[m, M_KT], mpar[m, M_LRT]) * l0 / l0t  # F0 per L0
    miss = abs(mstate[m, S_L] - mstate[m, S_SAVE + S_L] - mstate[m, S_SAVE + S_V] * dt)
    e_l = mstate[m, S_ERR_L]
    e = (e_l + miss) * k_t / AUTO_TOL_F0
    e_len = (e_l + miss) / AUTO_TOL_L0
    e_vel = mstate[m, S_ERR_V] / AUTO_TOL_V
    if e_len > e:
        e = e_len
    if e_vel > e:
        e = e_vel
    return e


@jit_inline
def _implausible(m, dt, mpar, mstate):
    """True if the step muscle m just took (from its saved start state) cannot be a solution: a
    non-finite force, length or velocity, or a velocity change that the forces at the two ends of the
    step cannot have made, |V_new - V_n| > IMPLAUSIBLE_FACTOR K dt (|G_n| + |G_new| + IMPLAUSIBLE_G_F0)
    (spec 5.3: dV/dt = K G). A Rosenbrock step whose path moves the tendon from taut to far past slack
    inside the step (a path jump of a large fraction of L0T) linearises FSE across its knee and can end
    there, thousands of L0/s off; such a step is redone in sub-steps (:func:`_refine_muscle`) whatever
    the scheme. Never the case in a step of the normal regime (the stored hard cases, every scheme)."""
    f = mstate[m, S_FORCE_F0]
    length = mstate[m, S_L]
    v = mstate[m, S_V]
    if not (f - f == 0.0 and length - length == 0.0 and v - v == 0.0):  # NaN or infinite
        return True
    g_span = abs(mstate[m, S_SAVE + S_G]) + abs(mstate[m, S_G]) + IMPLAUSIBLE_G_F0
    return abs(v - mstate[m, S_SAVE + S_V]) > IMPLAUSIBLE_FACTOR * mpar[m, M_K] * dt * g_span


@jit
def _refine_muscle(
    m, dt, u1, p1_m, s1_pps, schemes, sub_in, mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate
):
    """Redo muscle m's step dt (its state at the step start in the save columns) in 2, 4, 8, ...
    equal sub-steps of the same scheme, inputs linear over the step, until two successive results
    differ by at most the local tolerances in force (AUTO_TOL_F0), length (AUTO_TOL_L0) and velocity
    (AUTO_TOL_V), or AUTO_MAX_SUBSTEPS is reached; the last result stands. The single step's result is
    in mstate on entry. X_AFPREV (Af one step back, for the mid-step extrapolation) is set to Af a
    sub-step back at the start, and to Af at the step start after the last sub-step."""
    f_prev = mstate[m, S_FORCE_F0]
    l_prev = mstate[m, S_L]
    v_prev = mstate[m, S_V]
    u0 = mstate[m, S_SAVE + S_UPREV]
    p0 = mstate[m, S_SAVE + S_PPREV]
    s0 = mstate[m, S_SAVE + S_STIMPREV]
    n_sub = 2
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
        d_f = abs(mstate[m, S_FORCE_F0] - f_prev) / AUTO_TOL_F0
        d_l = abs(mstate[m, S_L] - l_prev) / AUTO_TOL_L0
        d_v = abs(mstate[m, S_V] - v_prev) / AUTO_TOL_V
        if (d_f <= 1.0 and d_l <= 1.0 and d_v <= 1.0) or n_sub >= AUTO_MAX_SUBSTEPS:
            break
        f_prev = mstate[m, S_FORCE_F0]
        l_prev = mstate[m, S_L]
        v_prev = mstate[m, S_V]
        n_sub *= 2
    for ku in range(ustart[m], ustart[m + 1]):
        ustate[ku, X_AFPREV] = ustate[ku, X_SAVE + X_AF]
    mstate[m, S_NSUB] = n_sub


@jit
def _advance_ros2_family(
    n, dt, act, path, stim, schemes, sub_in, mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate
):
    """One step dt of every muscle of the Rosenbrock family, inputs in row n: one vectorised
    :func:`_ros2_step` for all of them; then each "auto" muscle whose error indicator
    (:func:`_step_error`) exceeds AUTO_TRIGGER, and each muscle of any of these schemes whose step is
    :func:`_implausible`, is redone by :func:`_refine_muscle`. Each muscle's result depends on its own
    inputs and state only (batch = single, bit for bit)."""
    n_m = mpar.shape[0]
    for m in range(n_m):
        if schemes[m] >= SCHEME_ROS2:
            _save_muscle(m, tstart, ustart, mstate, ustate, tstate)
    _ros2_step(
        n, dt, act, path, stim, False, schemes, 0, n_m,
        mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate,
    )  # fmt: skip
    for m in range(n_m):
        if schemes[m] < SCHEME_ROS2:
            continue
        if _is_auto(schemes[m]):
            mstate[m, S_NSUB] = 1.0
            redo = not _step_error(m, dt, mpar, mstate) <= AUTO_TRIGGER  # NaN too
        else:
            redo = False
        if redo or _implausible(m, dt, mpar, mstate):
            _refine_muscle(
                m, dt, act[n, m], path[n, m], stim[n, m], schemes, sub_in,
                mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate,
            )  # fmt: skip


@jit
def _check_shapes(upar, ustate, mstate, tstate):
    """Refuse state arrays with too few columns (numba does not bounds-check: the scratch and save
    columns of a short array would overwrite the next row's state)."""
    if upar.shape[1] < N_UPAR or ustate.shape[1] < N_USTATE_ALL:
        raise ValueError("kernel: upar needs N_UPAR columns and ustate N_USTATE_ALL (see empty_state)")
    if mstate.shape[1] < N_MSTATE or tstate.shape[1] < N_TSTATE:
        raise ValueError("kernel: mstate needs N_MSTATE columns and tstate N_TSTATE (see empty_state)")
    if upar.shape[0] != ustate.shape[0]:
        raise ValueError("kernel: upar and ustate need one row per motor unit")


@jit
def step_batch(
    dt, u1, p1_m, s1_pps, schemes, mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate
):
    """Advance every muscle of the batch by dt (inputs are per-muscle arrays at the end of the step);
    muscle m with the scheme code schemes[m]."""
    _check_shapes(upar, ustate, mstate, tstate)
    n_m = mpar.shape[0]
    any_ros2 = False
    for m in range(n_m):
        any_ros2 = any_ros2 or schemes[m] >= SCHEME_ROS2
    if any_ros2:
        _advance_ros2_family(
            0, dt, u1.reshape((1, n_m)), p1_m.reshape((1, n_m)), s1_pps.reshape((1, n_m)), schemes,
            np.zeros((3, n_m)), mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate,
        )  # fmt: skip
    for m in range(n_m):
        if schemes[m] < SCHEME_ROS2:
            _step_muscle_implicit(
                m, dt, u1[m], p1_m[m], s1_pps[m], mpar, tpar, upar, utype, tstart, ustart, mstate,
                ustate, tstate,
            )  # fmt: skip


@jit
def run_batch(
    times_s, activation, path_m, stimulus_pps, schemes, mpar, tpar, upar, utype, tstart, ustart,
    mstate, ustate, tstate, out_force_f0, out_length_l0, out_velocity, record_units, out_units, jumps,
):  # fmt: skip
    """Step through whole input arrays (rows = sample times, columns = muscles), muscle m with the
    scheme code schemes[m]. Row 0 of the outputs must already hold the initial state; row n holds the
    state after the step to times_s[n]. Where jumps[n] is set, the inputs jump to row n's at
    times_s[n - 1] (:func:`jump_inputs`) before that step, so the step holds them; elsewhere the inputs
    are linear from row n - 1 to row n over the step."""
    _check_shapes(upar, ustate, mstate, tstate)
    n_m = mpar.shape[0]
    any_ros2 = False
    for m in range(n_m):
        any_ros2 = any_ros2 or schemes[m] >= SCHEME_ROS2
    sub_in = np.zeros((3, n_m))
    for n in range(1, times_s.shape[0]):
        dt = times_s[n] - times_s[n - 1]
        if jumps[n]:
            jump_inputs(
                activation[n], path_m[n], stimulus_pps[n], mpar, tpar, upar, utype, tstart, ustart,
                mstate, ustate, tstate,
            )  # fmt: skip
        if any_ros2:
            _advance_ros2_family(
                n, dt, activation, path_m, stimulus_pps, schemes, sub_in,
                mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate,
            )  # fmt: skip
        for m in range(n_m):
            if schemes[m] < SCHEME_ROS2:
                _step_muscle_implicit(
                    m, dt, activation[n, m], path_m[n, m], stimulus_pps[n, m],
                    mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate,
                )  # fmt: skip
        for m in range(n_m):
            out_force_f0[n, m] = mstate[m, S_FORCE_F0]
            out_length_l0[n, m] = mstate[m, S_L]
            out_velocity[n, m] = mstate[m, S_V]
        if record_units:
            for ku in range(ustate.shape[0]):
                for j in range(N_USTATE):
                    out_units[n, ku, j] = ustate[ku, j]


@jit
def run_fiber(times_s, f_env, length_l0, velocity, tpar, gpar, lmax_l0, out):
    """Isolated-fibre protocol (issue item 6): one unit of type row 0 of tpar, prescribed L(t) (linear
    between samples), V and f_env right-continuous. gpar = (eta, c1, k1, lr1, c2, k2, lr2).
    Fills out[n, 15] = t, f_env, L, V, f_int, f_eff, L_eff, S, Y, Af, FL, FV, FPE1, FPE2, force."""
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


def auto_scheme_codes(mpar):
    """Per-muscle scheme codes of scheme "auto" (see AUTO_ROS2_MAX_TENDON_STIFFNESS_F0_PER_L0)."""
    stiffness = mpar[:, M_CT] * mpar[:, M_L0] / mpar[:, M_L0T]
    return np.where(
        stiffness <= AUTO_ROS2_MAX_TENDON_STIFFNESS_F0_PER_L0, SCHEME_AUTO_ROS2, SCHEME_AUTO_RESOLVED
    ).astype(np.int64)


def empty_state(n_muscles: int, n_types: int, n_units: int):
    """Zeroed state arrays (mstate, ustate, tstate) of the right shapes and orders (ustate: state
    columns 0..N_USTATE-1 then scratch, Fortran-ordered)."""
    return (
        np.zeros((n_muscles, N_MSTATE)),
        np.zeros((n_units, N_USTATE_ALL), order="F"),
        np.zeros((n_types, N_TSTATE)),
    )
