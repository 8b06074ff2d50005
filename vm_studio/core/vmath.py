"""exp and log written in arithmetic only, for the vectorised hot loops of the "ros2" schemes.

Why: a call into the C library (``math.exp``) stops LLVM from vectorising a loop, and with numba's
scalar calls about half of a "ros2" step was spent in libm. These versions are plain multiplications,
additions, one division (log) and an exact power-of-two scaling, so a loop over contiguous arrays that
uses them compiles to SIMD code.

Bit-reproducible: numba (no fastmath, so no FMA contraction and no reassociation) and plain Python
evaluate the same IEEE operations in the same order, and the two power-of-two steps are exact in both
(numba: bit casts of the IEEE representation; Python: ``math.ldexp`` / ``math.frexp``). The exported
blocks, which may run without numba, therefore give the same bits as the app.

Accuracy (tests/core/test_vmath.py, against ``math``): exp <= 1 ulp, log <= 2 ulp on their documented
ranges. Range reduction is textbook: exp(x) = 2^k exp(r), |r| <= ln2/2, with
Cody-Waite's two-part ln 2 (k ln2_hi exact for |k| < 2^20); exp(r) by its Taylor polynomial of
degree 13 in Estrin's form (short dependency chains); log(x) = e ln 2 + log(m), m in [sqrt(1/2),
sqrt 2), log(m) = 2 atanh(s), s = (m - 1)/(m + 1), by the atanh series (s^2 <= 0.0295, 11 terms).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from ._jit import HAVE_NUMBA, jit_inline

__all__ = ["vexp", "vlog"]

# ln 2 split so that k * _LN2_HI is exact for |k| < 2^20 (the high part has 32 trailing zero bits)
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_INV_LN2 = 1.44269504088896338700e00
#: 1.5 * 2^52: adding it to |y| < 2^51 rounds y to an integer held in the low mantissa bits
_MAGIC = 6755399441055744.0
_SQRT2 = 1.4142135623730951
_MIN_NORMAL = 2.2250738585072014e-308
_TWO54 = 18014398509481984.0
# vexp(x) is inf above _EXP_HI (libm: above 709.78, e^709 = 8.2e307) and 0 below _EXP_LO (libm: a
# subnormal below -708.4); in between 2^k stays a normal number (-1022 <= k <= 1023)
_EXP_HI = 709.0
_EXP_LO = -708.0

_C2, _C3, _C4, _C5 = 1.0 / 2.0, 1.0 / 6.0, 1.0 / 24.0, 1.0 / 120.0
_C6, _C7, _C8, _C9 = 1.0 / 720.0, 1.0 / 5040.0, 1.0 / 40320.0, 1.0 / 362880.0
_C10, _C11, _C12, _C13 = 1.0 / 3628800.0, 1.0 / 39916800.0, 1.0 / 479001600.0, 1.0 / 6227020800.0
# 2 atanh(s) = 2 s + s z (2/3 + 2 z/5 + ...), z = s^2
_A1, _A2, _A3, _A4, _A5 = 2.0 / 3.0, 2.0 / 5.0, 2.0 / 7.0, 2.0 / 9.0, 2.0 / 11.0
_A6, _A7, _A8, _A9, _A10 = 2.0 / 13.0, 2.0 / 15.0, 2.0 / 17.0, 2.0 / 19.0, 2.0 / 21.0


if HAVE_NUMBA:  # pragma: no cover - depends on the environment
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def _bits(typingctx: Any, x: Any) -> tuple[Any, Callable[..., Any]]:
        """The IEEE-754 representation of a float64 as an int64 (a register move, vectorisable)."""
        sig = types.int64(types.float64)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            return builder.bitcast(args[0], ir.IntType(64))

        return sig, codegen

    @intrinsic
    def _from_bits(typingctx: Any, n: Any) -> tuple[Any, Callable[..., Any]]:
        """The float64 whose IEEE-754 representation is the int64 n."""
        sig = types.float64(types.int64)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            return builder.bitcast(args[0], ir.DoubleType())

        return sig, codegen

    @jit_inline
    def _pow2_of_rounded(kb: float) -> float:
        """2^k for kb = k + _MAGIC (k an integer, -1022 <= k <= 1023): exact."""
        return _from_bits((_bits(kb) - 0x4338000000000000 + 1023) << 52)  # type: ignore[call-arg]  # numba supplies the intrinsic's typing context

    @jit_inline
    def _split(x: float) -> tuple[float, float]:
        """(m, e) with x = m 2^e exactly, m in [1, 2), for a finite x > 0 (subnormals included)."""
        small = x < _MIN_NORMAL
        xs = x * _TWO54 if small else x
        b: int = _bits(xs)  # type: ignore[call-arg]  # numba supplies the intrinsic's typing context
        # the biased exponent as a float without an int -> float conversion (none in AVX2): the bits
        # of 2^52 + eb, minus 2^52
        eb = _from_bits((b >> 52) | 0x4330000000000000) - 4503599627370496.0
        e = eb - (1077.0 if small else 1023.0)
        m = _from_bits((b & 0x000FFFFFFFFFFFFF) | 0x3FF0000000000000)
        return m, e

else:

    def _pow2_of_rounded(kb: float) -> float:
        """2^k for kb = k + _MAGIC (k an integer, -1022 <= k <= 1023): exact."""
        return math.ldexp(1.0, int(kb - _MAGIC))

    def _split(x: float) -> tuple[float, float]:
        """(m, e) with x = m 2^e exactly, m in [1, 2), for a finite x > 0 (subnormals included)."""
        m, e = math.frexp(x)
        return m * 2.0, float(e - 1)


@jit_inline
def vexp(x: float) -> float:
    """e^x (<= 1 ulp) for -708 <= x <= 709; 0 below, inf above (see _EXP_HI); NaN gives NaN."""
    if x != x:
        return x
    xc = _EXP_HI if x > _EXP_HI else x
    xc = _EXP_LO if xc < _EXP_LO else xc
    kb = xc * _INV_LN2 + _MAGIC
    kf = kb - _MAGIC
    r = (xc - kf * _LN2_HI) - kf * _LN2_LO
    r2 = r * r
    r4 = r2 * r2
    b0 = (_C2 + _C3 * r) + (_C4 + _C5 * r) * r2
    b1 = (_C6 + _C7 * r) + (_C8 + _C9 * r) * r2
    b2 = (_C10 + _C11 * r) + (_C12 + _C13 * r) * r2
    p = 1.0 + (r + r2 * (b0 + r4 * (b1 + r4 * b2)))
    y = p * _pow2_of_rounded(kb)
    if x > _EXP_HI:
        return math.inf
    return 0.0 if x < _EXP_LO else y


@jit_inline
def _log_positive(x: float) -> float:
    """ln x for a finite x > 0."""
    m, e = _split(x)
    big = m > _SQRT2
    m = 0.5 * m if big else m
    e = e + 1.0 if big else e
    f = m - 1.0
    s = f / (2.0 + f)
    z = s * s
    z2 = z * z
    z4 = z2 * z2
    q0 = (_A1 + _A2 * z) + (_A3 + _A4 * z) * z2
    q1 = (_A5 + _A6 * z) + (_A7 + _A8 * z) * z2
    q2 = _A9 + _A10 * z
    t = s * z * (q0 + z4 * (q1 + z4 * q2))
    log_m = 2.0 * s + t
    return e * _LN2_HI + (log_m + e * _LN2_LO)


@jit_inline
def vlog(x: float) -> float:
    """ln x (<= 2 ulp); -inf at 0, NaN below 0 or for NaN, inf at inf (never raises, unlike math.log)."""
    ok = x > 0.0 and x < math.inf
    y = _log_positive(x if ok else 1.0)
    if ok:
        return y
    if x == 0.0:
        return -math.inf
    return x if x == math.inf else math.nan
