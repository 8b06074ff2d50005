"""Static element curves for plots and tests (spec 1.1), vectorised over numpy arrays.

Each function broadcasts its arguments and evaluates the scalar equation of
:mod:`vm_studio.core.elements` - the very code the integrator runs - element by element.
Units as in spec 0: L in L0, V in L0/s, LT in L0T, forces in F0, frequencies in f0.5.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import elements as el

__all__ = ["af", "fl", "fpe1", "fpe2", "fse", "fv", "nf", "yield_target"]


def _vectorize(func: Callable[..., float]) -> Callable[..., float | NDArray[np.float64]]:
    vec = np.vectorize(func, otypes=[np.float64])

    def wrapper(*args: ArrayLike) -> float | NDArray[np.float64]:
        out = vec(*args)
        return float(out) if np.ndim(out) == 0 else out

    wrapper.__name__ = func.__name__
    return wrapper


_fl = _vectorize(el.fl)
_fv = _vectorize(el.fv)
_fpe1 = _vectorize(el.fpe1)
_fpe2 = _vectorize(el.fpe2)
_fse = _vectorize(el.fse)
_af = _vectorize(el.activation_frequency)
_nf = _vectorize(el.nf_exponent)
_yield = _vectorize(el.yield_target)


def fl(
    length_l0: ArrayLike, omega: ArrayLike, beta: ArrayLike, rho: ArrayLike
) -> float | NDArray[np.float64]:
    """Force-length FL(L) = exp(-|(L^beta - 1)/omega|^rho) (spec 1.1 item 4)."""
    return _fl(length_l0, omega, beta, rho)


def fv(
    velocity_l0_per_s: ArrayLike,
    length_l0: ArrayLike,
    vmax: ArrayLike,
    cv0: ArrayLike,
    cv1: ArrayLike,
    av0: ArrayLike,
    av1: ArrayLike,
    av2: ArrayLike,
    bv: ArrayLike,
) -> float | NDArray[np.float64]:
    """Force-velocity FV(V, L), shortening for V <= 0, lengthening for V > 0 (spec 1.1 item 5)."""
    return _fv(velocity_l0_per_s, length_l0, vmax, cv0, cv1, av0, av1, av2, bv)


def fpe1(
    length_l0: ArrayLike,
    velocity_l0_per_s: ArrayLike,
    lmax_l0: ArrayLike,
    c1: ArrayLike,
    k1: ArrayLike,
    lr1: ArrayLike,
    eta: ArrayLike,
) -> float | NDArray[np.float64]:
    """Passive parallel element FPE1(L, V) in F0, Lmax in L0 (spec 1.1 item 2)."""
    return _fpe1(length_l0, velocity_l0_per_s, lmax_l0, c1, k1, lr1, eta)


def fpe2(length_l0: ArrayLike, c2: ArrayLike, k2: ArrayLike, lr2: ArrayLike) -> float | NDArray[np.float64]:
    """Thick-filament compression FPE2(L) <= 0 in F0 (spec 1.1 item 3; an active term)."""
    return _fpe2(length_l0, c2, k2, lr2)


def fse(
    tendon_length_l0t: ArrayLike, ct: ArrayLike, kt: ArrayLike, lrt: ArrayLike
) -> float | NDArray[np.float64]:
    """Series elastic element FSE(LT) in F0 (spec 1.1 item 1)."""
    return _fse(tendon_length_l0t, ct, kt, lrt)


def af(
    f_eff_f05: ArrayLike,
    l_eff_l0: ArrayLike,
    af_coef: ArrayLike,
    nf0: ArrayLike,
    nf1: ArrayLike,
    yield_: ArrayLike = 1.0,
    sag: ArrayLike = 1.0,
) -> float | NDArray[np.float64]:
    """Activation-frequency relation Af(f_eff, L_eff, Y, S) (spec 1.1 item 6)."""
    return _af(f_eff_f05, l_eff_l0, yield_, sag, af_coef, nf0, nf1)


def nf(l_eff_l0: ArrayLike, nf0: ArrayLike, nf1: ArrayLike) -> float | NDArray[np.float64]:
    """The Af exponent nf(L_eff) = nf0 + nf1 (1/L_eff - 1) (spec 1.1 item 6)."""
    return _nf(l_eff_l0, nf0, nf1)


def yield_target(velocity_l0_per_s: ArrayLike, cy: ArrayLike, vy: ArrayLike) -> float | NDArray[np.float64]:
    """Steady-state yield 1 - cY (1 - exp(-|V|/VY)) (spec 1.1 item 9)."""
    return _yield(velocity_l0_per_s, cy, vy)
