"""Motor-unit states advanced exactly piecewise (scheme "ros2" family): rise/fall cascade, sag, yield, L_eff,
Af; scalar and vectorised forms.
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
    NF_FLOOR,
    RECRUITMENT_FLOOR,
)
from ..vmath import (
    vexp,
    vlog,
)
from .common import (
    _exp_neg,
    _exp_neg_taylor,
    _stopped,
)
from .constants import (
    CASCADE_MAX_PIECES,
    CASCADE_TF_CHANGE,
    CROSSING_NEWTON_ITERATIONS,
)
from .layout import (
    MODE_DIRECT,
    MODE_FES,
    MODE_NATURAL,
    U_AF,
    U_AS1,
    U_AS2,
    U_FMIN,
    U_FSLOPE,
    U_INV_FHALF,
    U_NF0,
    U_NF1,
    U_SAG_ON,
    U_TF1,
    U_TF2,
    U_TF3,
    U_TF4,
    U_THRESHOLD,
    U_TL,
    U_TS,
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
    X_SAG,
    X_SLOW,
    X_YIELD,
)


@jit_inline
def _cascade_e(
    x1: float, x2: float, fa: float, fb: float, inv_h: float, tf: float, r: float, e: float
) -> tuple[float, float]:
    """:func:`_cascade` given r = h/Tf and e = exp(-r)."""
    a = tf * (fb - fa) * inv_h  # Tf f'
    d1 = x1 - fa + a  # deviations from the particular solution x1p = f - Tf f', x2p = f - 2 Tf f'
    d2 = x2 - fa + 2.0 * a
    return fb - a + d1 * e, fb - 2.0 * a + (d2 + d1 * r) * e


@jit_inline
def _cascade(
    x1: float, x2: float, fa: float, fb: float, h: float, inv_h: float, tf: float
) -> tuple[float, float]:
    """Exact solution over h of x1' = (f - x1)/Tf, x2' = (x1 - x2)/Tf for f linear from fa to fb and Tf
    constant (spec 1.1 item 10 with Tf frozen over the piece); inv_h = 1/h."""
    r = h / tf
    return _cascade_e(x1, x2, fa, fb, inv_h, tf, r, _exp_neg(r))


@jit_inline
def _tf_branch(
    rising: bool, l_l0: float, f_env: float, af_value: float, tf1: float, tf2: float, tf3: float, tf4: float
) -> float:
    """Rise/fall time constant Tf (s) of the chosen branch (spec 1.1 item 10); the falling branch divides
    by L taken at least FASCICLE_LENGTH_MIN_L0 (an extrapolated length can pass the fascicle's stop)."""
    if rising:
        return tf1 * l_l0 * l_l0 + tf2 * f_env
    return (tf3 + tf4 * af_value) / _stopped(l_l0)


@jit_inline
def _crossing(
    hp: float,
    fa: float,
    fb: float,
    fint: float,
    feff: float,
    d_end: float,
    l0: float,
    lslope: float,
    ta: float,
    rising: bool,
    af_mid: float,
    tf1: float,
    tf2: float,
    tf3: float,
    tf4: float,
) -> float:
    """Fraction of a piece hp (f_env linear from fa to fb, starting at ta) at which f_int - f_eff, on the
    branch it starts on, reaches 0 (its value at the piece's end is d_end, of the other sign). A rise/fall
    switch is an event of the model (spec 1.1 item 10): where f_env ramps (an activation step, an FES
    train onset) d is far from linear in time, and the linear guess alone put f_int 4e-3 f0.5 off after
    a train onset at 1 ms (campaign m0130), an error the fibre's slow filters kept for tens of ms. Newton
    on d(s) of the sub-piece [ta, ta + s], Tf frozen at its midpoint as :func:`_cascade_piece` will
    take it, d'(s) = (f_env - 2 f_int + f_eff)/Tf, started from the linear interpolation."""
    d0 = fint - feff
    frac = d0 / (d0 - d_end)
    slope = (fb - fa) / hp
    for _ in range(CROSSING_NEWTON_ITERATIONS):
        if not (0.0 < frac < 1.0):
            break
        s = frac * hp
        fs = fa + slope * s
        lm = l0 + lslope * (ta + 0.5 * s)
        tf = _tf_branch(rising, lm, 0.5 * (fa + fs), af_mid, tf1, tf2, tf3, tf4)
        y1, y2 = _cascade(fint, feff, fa, fs, s, 1.0 / s, tf)
        dd = (fs - 2.0 * y1 + y2) / tf
        if dd == 0.0:
            break
        frac = frac - (y1 - y2) / (dd * hp)
    if not frac >= 0.0:  # NaN too
        frac = 0.0
    elif frac > 1.0:
        frac = 1.0
    return frac


# Not inlined: called only from _advance_unit_exp (see there).
@jit
def _cascade_piece(
    ta: float,
    tb: float,
    inv_hp: float,
    fa: float,
    fb: float,
    fint: float,
    feff: float,
    l0: float,
    lslope: float,
    af_mid: float,
    tf1: float,
    tf2: float,
    tf3: float,
    tf4: float,
) -> tuple[float, float]:
    """Advance (f_int, f_eff) over [ta, tb] (inv_hp = 1/(tb - ta)) with f_env linear from fa to fb. The
    branch is selected at the start; if f_int - f_eff changes sign over the piece, the crossing time is
    located on the first branch's exact solution (:func:`_crossing`) and the rest of the piece is
    integrated with the other branch."""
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
    frac = _crossing(hp, fa, fb, fint, feff, x1 - x2, l0, lslope, ta, rising, af_mid, tf1, tf2, tf3, tf4)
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
def _rise_tf_ends(la: float, lb: float, fa: float, fb: float, tf1: float, tf2: float) -> tuple[float, float]:
    """The rise branch's Tf = TF1 L^2 + TF2 f_env (spec 1.1 item 10) at the two ends of a piece (L la -> lb,
    f_env fa -> fb)."""
    return tf1 * la * la + tf2 * fa, tf1 * lb * lb + tf2 * fb


@jit_inline
def _rise_tf_steady(l0: float, lslope: float, h: float, fa: float, fb: float, tf1: float, tf2: float) -> bool:
    """True if the rise Tf changes by at most CASCADE_TF_CHANGE of its smaller end over a step h (L from
    l0 at slope lslope, f_env linear from fa to fb), i.e. :func:`_cascade_span` takes one piece: a
    comparison, no division, so that the vectorised unit loop may evaluate it for every unit."""
    tfa, tfb = _rise_tf_ends(l0, l0 + lslope * h, fa, fb, tf1, tf2)
    return abs(tfb - tfa) <= CASCADE_TF_CHANGE * min(tfa, tfb)


# Not inlined: called only from _advance_unit_exp (see there).
@jit
def _cascade_span(
    ta: float,
    tb: float,
    fa: float,
    fb: float,
    fint: float,
    feff: float,
    l0: float,
    lslope: float,
    af_mid: float,
    tf1: float,
    tf2: float,
    tf3: float,
    tf4: float,
) -> tuple[float, float]:
    """(f_int, f_eff) over [ta, tb] with f_env linear from fa to fb: :func:`_cascade_piece` over equal
    sub-pieces, as many as keep the rise Tf's change over each within CASCADE_TF_CHANGE (one when f_env
    and L barely move)."""
    hp = tb - ta
    if hp <= 0.0:
        return fint, feff
    tfa, tfb = _rise_tf_ends(l0 + lslope * ta, l0 + lslope * tb, fa, fb, tf1, tf2)
    lo = min(tfa, tfb)
    change = abs(tfb - tfa)
    n = 1
    while n < CASCADE_MAX_PIECES and change > CASCADE_TF_CHANGE * n * lo:
        n += 1
    if n == 1:
        return _cascade_piece(ta, tb, 1.0 / hp, fa, fb, fint, feff, l0, lslope, af_mid, tf1, tf2, tf3, tf4)
    inv_n = 1.0 / n
    hs = hp * inv_n
    inv_hs = 1.0 / hs
    for j in range(n):
        sa = ta + j * hs
        sb = tb if j == n - 1 else ta + (j + 1) * hs
        ga = fa + (fb - fa) * (j * inv_n)
        gb = fb if j == n - 1 else fa + (fb - fa) * ((j + 1) * inv_n)
        inv = inv_hs if j < n - 1 else 1.0 / (sb - sa)
        fint, feff = _cascade_piece(sa, sb, inv, ga, gb, fint, feff, l0, lslope, af_mid, tf1, tf2, tf3, tf4)
    return fint, feff


@jit_inline
def _f_on(
    mode: float, u: float, stim_pps: float, threshold: float, fslope: float, fmin: float, inv_fhalf: float
) -> float:
    """f_env of a recruited unit (no threshold test): natural envelope, FES stimulus (times 1/f0.5:
    a division per unit and step less), or direct."""
    if mode == MODE_DIRECT:
        return u
    if mode == MODE_FES:
        return stim_pps * inv_fhalf
    return fmin + fslope * (u - threshold)


@jit_inline
def _advance_leff(h: float, l0: float, lslope: float, leff: float, inv_tau: float) -> float:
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
def _af_value(
    f_eff_f05: float, l_eff_l0: float, yield_: float, sag: float, af: float, nf0: float, nf1: float
) -> float:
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
def _af_mid(af_n: float, af_prev: float) -> float:
    """Af at mid-step, extrapolated from the last two steps and clamped to [0, af_n + (1 - af_n)/2]; it
    freezes Tf (fall) and tau of L_eff over the step."""
    af_mid = af_n + 0.5 * (af_n - af_prev)
    if af_mid < 0.0:
        af_mid = 0.0
    elif af_mid > af_n + 0.5 * (1.0 - af_n):
        af_mid = af_n + 0.5 * (1.0 - af_n)
    return af_mid


@jit_inline
def _leff_inv_tau(af_mid: float, tl: float) -> float:
    """1/tau of the L_eff decay, tau = TL (1 - Af) with 1 - Af floored at 1e-300."""
    om = 1.0 - af_mid
    if om < 1e-300:
        om = 1e-300
    return 1.0 / (tl * om)


# Not inlined: called only from _advance_unit_exp (see there).
@jit
def _envelope_ends(
    mode: float,
    u0: float,
    u1: float,
    s0: float,
    s1: float,
    threshold: float,
    fslope: float,
    fmin: float,
    inv_fhalf: float,
) -> tuple[float, bool, bool, float, float]:
    """f_env of a unit at the start and end of a step (activation u0 -> u1, stimulus s0 -> s1): returns
    (on, on_a, on_b, fa, fb), the recruitment threshold in use (natural modes: at least
    RECRUITMENT_FLOOR), whether the unit is recruited at either end, and f_env there (0 when not
    recruited)."""
    on = threshold
    if mode != MODE_FES and on < RECRUITMENT_FLOOR:
        on = RECRUITMENT_FLOOR
    on_a = u0 >= on
    on_b = u1 >= on
    fa = _f_on(mode, u0, s0, threshold, fslope, fmin, inv_fhalf) if on_a else 0.0
    fb = _f_on(mode, u1, s1, threshold, fslope, fmin, inv_fhalf) if on_b else 0.0
    return on, on_a, on_b, fa, fb


@jit_inline
def _advance_unit_fast(
    h: float,
    inv_h: float,
    mode: float,
    u0: float,
    u1: float,
    s0: float,
    s1: float,
    threshold: float,
    fslope: float,
    l0: float,
    lslope: float,
    use_leff: bool,
    fint: float,
    feff: float,
    leff: float,
    sag: float,
    af_n: float,
    af_prev: float,
    esag: float,
    tf1: float,
    tf2: float,
    tf3: float,
    tf4: float,
    fmin: float,
    inv_fhalf: float,
    tl: float,
    as1: float,
    as2: float,
    ts: float,
    sag_on: float,
) -> tuple[float, float, float, float, float, bool]:
    """The common case of :func:`_advance_unit_exp` with selects only (no data-dependent exit), so that
    the loop over all units vectorises: no recruitment switch, no rise/fall flip and no sag switch
    inside the step, Tf >= 16 h, a rise Tf that changes by at most CASCADE_TF_CHANGE over the step
    (:func:`_rise_tf_steady`: one cascade piece), and not MODE_DIRECT. Returns (f_int, f_eff, L_eff, S,
    f_env at the end, ok); when ok the first five are bit for bit those of _advance_unit_exp (same
    operations), otherwise the unit must take _advance_unit_exp."""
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
    steady = _rise_tf_steady(l0, lslope, h, fa, fb, tf1, tf2)
    ok = (mode != MODE_DIRECT) & (on_a == on_b) & (rest | ((not flip) & (r <= 0.0625) & tf_ok & steady))
    ok = ok & ((sag_on == 0.0) | (low0 == low1))
    return fint_new, feff_new, leff, sag, fb, ok


@jit_inline
def _advance_units_vectorised(
    h: float, inv_h: float, upar: NDArray[np.float64], ustate: NDArray[np.float64], ku_lo: int, ku_hi: int
) -> None:
    """Every unit ku_lo..ku_hi-1 with X_IN_STEP set (inputs broadcast to the X_IN_* columns): the common
    case (:func:`_advance_unit_fast`) for all of them in one loop over contiguous columns, stored where it
    applies; X_SLOW is set (and the state left as it was) where the unit must take _advance_unit_exp.

    The columns are taken as 1-D views of the Fortran-ordered arrays (rows of their transposes) and the
    loop runs from 0: indexed as ``ustate[ku, col]``, LLVM could not tell the columns apart across
    iterations ("unsafe dependent memory operations") and compiled the loop scalar."""
    ut = ustate.T
    pt = upar.T
    n = ku_hi - ku_lo
    if n <= 0:
        return
    c_step = ut[X_IN_STEP, ku_lo:ku_hi]
    c_mode = ut[X_IN_MODE, ku_lo:ku_hi]
    c_fint = ut[X_FINT, ku_lo:ku_hi]
    c_feff = ut[X_FEFF, ku_lo:ku_hi]
    c_leff = ut[X_LEFF, ku_lo:ku_hi]
    c_sag = ut[X_SAG, ku_lo:ku_hi]
    c_af = ut[X_AF, ku_lo:ku_hi]
    c_afprev = ut[X_AFPREV, ku_lo:ku_hi]
    c_fenv = ut[X_FENV, ku_lo:ku_hi]
    c_yield = ut[X_YIELD, ku_lo:ku_hi]
    c_slow = ut[X_SLOW, ku_lo:ku_hi]
    c_l = ut[X_IN_L, ku_lo:ku_hi]
    c_v = ut[X_IN_V, ku_lo:ku_hi]
    c_u0 = ut[X_IN_U0, ku_lo:ku_hi]
    c_u1 = ut[X_IN_U1, ku_lo:ku_hi]
    c_s0 = ut[X_IN_S0, ku_lo:ku_hi]
    c_s1 = ut[X_IN_S1, ku_lo:ku_hi]
    c_esag = ut[X_IN_ESAG, ku_lo:ku_hi]
    c_yend = ut[X_IN_YEND, ku_lo:ku_hi]
    p_thr = pt[U_THRESHOLD, ku_lo:ku_hi]
    p_fslope = pt[U_FSLOPE, ku_lo:ku_hi]
    p_tf1 = pt[U_TF1, ku_lo:ku_hi]
    p_tf2 = pt[U_TF2, ku_lo:ku_hi]
    p_tf3 = pt[U_TF3, ku_lo:ku_hi]
    p_tf4 = pt[U_TF4, ku_lo:ku_hi]
    p_fmin = pt[U_FMIN, ku_lo:ku_hi]
    p_inv_fhalf = pt[U_INV_FHALF, ku_lo:ku_hi]
    p_tl = pt[U_TL, ku_lo:ku_hi]
    p_as1 = pt[U_AS1, ku_lo:ku_hi]
    p_as2 = pt[U_AS2, ku_lo:ku_hi]
    p_ts = pt[U_TS, ku_lo:ku_hi]
    p_sag_on = pt[U_SAG_ON, ku_lo:ku_hi]
    for j in range(n):
        step = c_step[j] != 0.0
        mode = c_mode[j]
        use_leff = (mode == MODE_NATURAL) | (mode == MODE_FES)
        fint0 = c_fint[j]
        feff0 = c_feff[j]
        leff0 = c_leff[j]
        sag0 = c_sag[j]
        af_n = c_af[j]
        # a unit of a muscle not stepped here has stale inputs (0 after a reset): L = 1 keeps Tf finite
        l_n = c_l[j] if step else 1.0
        v_n = c_v[j]
        fint, feff, leff, sag, f_end, ok = _advance_unit_fast(
            h, inv_h, mode, c_u0[j], c_u1[j], c_s0[j], c_s1[j], p_thr[j], p_fslope[j], l_n, v_n,
            use_leff, fint0, feff0, leff0, sag0, af_n, c_afprev[j], c_esag[j], p_tf1[j], p_tf2[j],
            p_tf3[j], p_tf4[j], p_fmin[j], p_inv_fhalf[j], p_tl[j], p_as1[j], p_as2[j], p_ts[j],
            p_sag_on[j],
        )  # fmt: skip
        # VM 4.0 modes: nf uses the predicted end-of-step fascicle length (spec 6), at least the stop
        leff = leff if use_leff else _stopped(l_n + v_n * h)
        put = step & ok
        # every operand loaded unconditionally: a load inside one arm of a select stops the vectoriser
        af_prev0 = c_afprev[j]
        fenv0 = c_fenv[j]
        y0 = c_yield[j]
        y_end = c_yend[j]
        c_fint[j] = fint if put else fint0
        c_feff[j] = feff if put else feff0
        c_leff[j] = leff if put else leff0
        c_sag[j] = sag if put else sag0
        c_afprev[j] = af_n if put else af_prev0
        c_fenv[j] = f_end if put else fenv0
        c_yield[j] = y_end if put else y0
        c_slow[j] = 1.0 if step & (not ok) else 0.0


@jit_inline
def _af_vectorised(upar: NDArray[np.float64], ustate: NDArray[np.float64], ku_lo: int, ku_hi: int) -> None:
    """Af (:func:`_af_value`) of every unit ku_lo..ku_hi-1 with X_IN_STEP set, in one vectorisable loop
    (over column views, see :func:`_advance_units_vectorised`)."""
    ut = ustate.T
    pt = upar.T
    n = ku_hi - ku_lo
    if n <= 0:
        return
    c_feff = ut[X_FEFF, ku_lo:ku_hi]
    c_leff = ut[X_LEFF, ku_lo:ku_hi]
    c_yield = ut[X_YIELD, ku_lo:ku_hi]
    c_sag = ut[X_SAG, ku_lo:ku_hi]
    c_af = ut[X_AF, ku_lo:ku_hi]
    c_step = ut[X_IN_STEP, ku_lo:ku_hi]
    p_af = pt[U_AF, ku_lo:ku_hi]
    p_nf0 = pt[U_NF0, ku_lo:ku_hi]
    p_nf1 = pt[U_NF1, ku_lo:ku_hi]
    for j in range(n):
        af_value = _af_value(c_feff[j], c_leff[j], c_yield[j], c_sag[j], p_af[j], p_nf0[j], p_nf1[j])
        af_old = c_af[j]  # loaded unconditionally (see _advance_units_vectorised)
        c_af[j] = af_value if c_step[j] != 0.0 else af_old


# Compiled as its own function, not inlined: it is the slow path (a unit whose step the fast path
# refuses), its work dwarfs one call, and inlining it with its cascade pieces made the kernel's cold
# compile ~55 s longer (docs/numerics.md, "Compile time").
@jit
def _advance_unit_exp(
    h: float,
    inv_h: float,
    mode: float,
    u0: float,
    u1: float,
    s0: float,
    s1: float,
    threshold: float,
    fslope: float,
    l0: float,
    lslope: float,
    use_leff: bool,
    fint: float,
    feff: float,
    leff: float,
    sag: float,
    af_n: float,
    af_prev: float,
    esag: float,
    tf1: float,
    tf2: float,
    tf3: float,
    tf4: float,
    fmin: float,
    inv_fhalf: float,
    tl: float,
    as1: float,
    as2: float,
    ts: float,
    sag_on: float,
) -> tuple[float, float, float, float, float]:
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
            fint, feff = _cascade_span(0.0, h, fa, fb, fint, feff, l0, lslope, af_mid, tf1, tf2, tf3, tf4)
        else:
            ts_on = h * (on - u0) / (u1 - u0)
            if ts_on < 0.0:
                ts_on = 0.0
            elif ts_on > h:
                ts_on = h
            fs = _f_on(mode, on, s0 + (s1 - s0) * (ts_on * inv_h), threshold, fslope, fmin, inv_fhalf)
            f1a, f1b, f2a, f2b = (fa, fs, 0.0, 0.0) if on_a else (0.0, 0.0, fs, fb)
            fint, feff = _cascade_span(
                0.0, ts_on, f1a, f1b, fint, feff, l0, lslope, af_mid, tf1, tf2, tf3, tf4
            )
            fint, feff = _cascade_span(ts_on, h, f2a, f2b, fint, feff, l0, lslope, af_mid, tf1, tf2, tf3, tf4)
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
