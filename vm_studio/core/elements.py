"""Scalar element equations of the Virtual Muscle model (spec 1.1), written once for numba and Python.

All quantities are in model units (spec 0): lengths in L0 (fascicle) or L0T (tendon), velocities in
L0/s (positive = lengthening), forces in F0, frequencies in multiples of f0.5, times in s.
Every function takes and returns plain floats; :mod:`vm_studio.core.curves` vectorises them.
"""

from __future__ import annotations

import math

from ._jit import jit

#: Exponent cap for exp(x^nf) in 1/(1 - Af); keeps the L_eff rate finite when Af rounds to 1.
_MAX_EXPONENT = 700.0
#: Lower bound for nf (spec 1.1 item 6). nf = nf0 + nf1 (1/L_eff - 1) turns negative for
#: L_eff > ~1.7 L0 (far outside the working range, where the model has no meaning); the floor keeps
#: Af defined there instead of producing NaN.
NF_FLOOR = 0.05
#: The lowest activation that recruits a unit in the natural modes: a unit is on when
#: U >= max(threshold, RECRUITMENT_FLOOR) (spec 4.3); the first unit's threshold is at least this (spec 6).
RECRUITMENT_FLOOR = 0.001


@jit
def softplus(x: float) -> float:
    """ln(1 + e^x), overflow-safe (spec 1.1)."""
    if x > 0.0:
        return x + math.log1p(math.exp(-x))
    return math.log1p(math.exp(x))


@jit
def logistic(x: float) -> float:
    """The derivative of softplus, 1 / (1 + e^-x)."""
    if x >= 0.0:
        return 1.0 / (1.0 + math.exp(-x))
    e = math.exp(x)
    return e / (1.0 + e)


@jit
def fse(lt_l0t: float, ct: float, kt: float, lrt: float) -> float:
    """Series elastic force FSE(LT) = cT kT softplus((LT - LrT)/kT) in F0 (spec 1.1 item 1)."""
    return ct * kt * softplus((lt_l0t - lrt) / kt)


@jit
def fse_slope(lt_l0t: float, ct: float, kt: float, lrt: float) -> float:
    """dFSE/dLT in F0 per L0T."""
    return ct * logistic((lt_l0t - lrt) / kt)


@jit
def fpe1(
    l_l0: float, v_l0_per_s: float, lmax_l0: float, c1: float, k1: float, lr1: float, eta: float
) -> float:
    """Passive parallel force FPE1(L, V) = c1 k1 softplus((L/Lmax - Lr1)/k1) + eta V, F0 (spec 1.1.2)."""
    return c1 * k1 * softplus((l_l0 / lmax_l0 - lr1) / k1) + eta * v_l0_per_s


@jit
def fpe1_slope(l_l0: float, lmax_l0: float, c1: float, k1: float, lr1: float) -> float:
    """dFPE1/dL in F0 per L0 (the viscous part's dFPE1/dV is eta)."""
    return c1 * logistic((l_l0 / lmax_l0 - lr1) / k1) / lmax_l0


@jit
def fpe2(l_l0: float, c2: float, k2: float, lr2: float) -> float:
    """Thick-filament compression FPE2(L) = min(0, c2 (exp(k2 (L - Lr2)) - 1)) in F0 (spec 1.1 item 3)."""
    value = c2 * (math.exp(k2 * (l_l0 - lr2)) - 1.0)
    if value < 0.0:
        return value
    return 0.0


@jit
def fpe2_slope(l_l0: float, c2: float, k2: float, lr2: float) -> float:
    """dFPE2/dL in F0 per L0 (0 where FPE2 is clipped)."""
    value = c2 * (math.exp(k2 * (l_l0 - lr2)) - 1.0)
    if value < 0.0:
        return c2 * k2 * math.exp(k2 * (l_l0 - lr2))
    return 0.0


@jit
def fl(l_l0: float, omega: float, beta: float, rho: float) -> float:
    """Force-length FL(L) = exp(-|(L^beta - 1)/omega|^rho) (spec 1.1 item 4)."""
    x = abs((l_l0**beta - 1.0) / omega)
    return math.exp(-(x**rho))


@jit
def fl_slope(l_l0: float, omega: float, beta: float, rho: float) -> float:
    """dFL/dL per L0."""
    x = (l_l0**beta - 1.0) / omega
    ax = abs(x)
    if ax == 0.0:
        return 0.0
    value = math.exp(-(ax**rho))
    sign = 1.0 if x > 0.0 else -1.0
    return -value * rho * ax ** (rho - 1.0) * sign * beta * l_l0 ** (beta - 1.0) / omega  # type: ignore[no-any-return]  # float ** float is typed Any


@jit
def fv(
    v_l0_per_s: float,
    l_l0: float,
    vmax: float,
    cv0: float,
    cv1: float,
    av0: float,
    av1: float,
    av2: float,
    bv: float,
) -> float:
    """Force-velocity FV(V, L), both branches (spec 1.1 item 5); V <= 0 is the shortening branch."""
    if v_l0_per_s <= 0.0:
        return (vmax - v_l0_per_s) / (vmax + (cv0 + cv1 * l_l0) * v_l0_per_s)
    return (bv - (av0 + av1 * l_l0 + av2 * l_l0 * l_l0) * v_l0_per_s) / (bv + v_l0_per_s)


@jit
def fv_slopes(
    v_l0_per_s: float,
    l_l0: float,
    vmax: float,
    cv0: float,
    cv1: float,
    av0: float,
    av1: float,
    av2: float,
    bv: float,
) -> tuple[float, float, float]:
    """(FV, dFV/dV, dFV/dL) of :func:`fv` for the implicit mechanics (spec 1.1 item 5)."""
    v = v_l0_per_s
    if v <= 0.0:
        num = vmax - v
        c = cv0 + cv1 * l_l0
        den = vmax + c * v
        return num / den, (-den - num * c) / (den * den), -num * cv1 * v / (den * den)
    a = av0 + av1 * l_l0 + av2 * l_l0 * l_l0
    den = bv + v
    return (bv - a * v) / den, -bv * (a + 1.0) / (den * den), -(av1 + 2.0 * av2 * l_l0) * v / den


@jit
def nf_exponent(l_eff_l0: float, nf0: float, nf1: float) -> float:
    """nf = nf0 + nf1 (1/L_eff - 1) (spec 1.1 item 6), floored at :data:`NF_FLOOR`."""
    value = nf0 + nf1 * (1.0 / l_eff_l0 - 1.0)
    if value < NF_FLOOR:
        return NF_FLOOR
    return value


@jit
def af_power(
    f_eff_f05: float, l_eff_l0: float, yield_: float, sag: float, af: float, nf0: float, nf1: float
) -> float:
    """The exponent z = (Y S f_eff/(af nf))^nf, so that Af = 1 - e^-z (spec 1.1 item 6)."""
    nf = nf_exponent(l_eff_l0, nf0, nf1)
    base = yield_ * sag * f_eff_f05 / (af * nf)
    if base <= 0.0:
        return 0.0
    z = math.exp(nf * math.log(base))
    if z > _MAX_EXPONENT:
        return _MAX_EXPONENT
    return z


@jit
def activation_frequency(
    f_eff_f05: float, l_eff_l0: float, yield_: float, sag: float, af: float, nf0: float, nf1: float
) -> float:
    """Af = 1 - exp(-(Y S f_eff / (af nf))^nf), nf = nf0 + nf1 (1/L_eff - 1) (spec 1.1 item 6)."""
    return -math.expm1(-af_power(f_eff_f05, l_eff_l0, yield_, sag, af, nf0, nf1))


@jit
def yield_target(v_l0_per_s: float, cy: float, vy: float) -> float:
    """Steady-state yield 1 - cY (1 - exp(-|V|/VY)) (spec 1.1 item 9)."""
    if cy == 0.0:
        return 1.0
    return 1.0 - cy * (1.0 - math.exp(-abs(v_l0_per_s) / vy))


@jit
def rise_fall_time_constant(
    f_int_f05: float,
    f_eff_f05: float,
    f_env_f05: float,
    l_l0: float,
    af_value: float,
    tf1: float,
    tf2: float,
    tf3: float,
    tf4: float,
) -> float:
    """Tf of the rise/fall stages in s (spec 1.1 item 10): rising when f_int >= f_eff."""
    if f_int_f05 >= f_eff_f05:
        return tf1 * l_l0 * l_l0 + tf2 * f_env_f05
    return (tf3 + tf4 * af_value) / l_l0


@jit
def frequency_envelope(u: float, threshold: float, fmin: float, fmax: float) -> float:
    """Natural firing-frequency envelope in f0.5 (spec 4.4).

    0 below max(threshold, 0.001), else fmin + (fmax - fmin)(U - threshold)/(1 - threshold): the jump
    to fmin at recruitment, fmax at U = 1 for every unit, linear extrapolation for U > 1. The envelope
    uses the unclamped threshold (VM 3.1.5).
    """
    on = threshold if threshold > RECRUITMENT_FLOOR else RECRUITMENT_FLOOR
    if u < on:
        return 0.0
    return fmin + (fmax - fmin) * (u - threshold) / (1.0 - threshold)
