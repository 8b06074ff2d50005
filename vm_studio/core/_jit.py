"""Optional numba acceleration (no other dependency than numpy).

``jit`` is ``numba.njit(cache=True)`` when numba is importable and neither ``VM_STUDIO_NO_NUMBA`` nor
numba's ``NUMBA_DISABLE_JIT`` is set; otherwise it is the identity, so the *same source* runs as plain
Python. The arithmetic is written so that both paths follow the same operations in the same order.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar, cast

__all__ = ["HAVE_NUMBA", "jit", "jit_inline", "unowned"]

_F = TypeVar("_F", bound=Callable[..., Any])

HAVE_NUMBA = False
# numba's own switch NUMBA_DISABLE_JIT=1 counts as "no numba" too: the intrinsics of vmath only run
# compiled, so a half-disabled numba must not be used at all.
if not os.environ.get("VM_STUDIO_NO_NUMBA") and os.environ.get("NUMBA_DISABLE_JIT", "0").strip() in ("", "0"):
    try:  # pragma: no cover - depends on the environment
        import numba as _numba

        HAVE_NUMBA = True
    except Exception:  # pragma: no cover
        HAVE_NUMBA = False
if HAVE_NUMBA:  # pragma: no cover - depends on the environment
    try:
        from llvmlite import binding as _llvm

        # The "ros2" unit loops (kernel._advance_units_vectorised) read and write many columns of one
        # array, and LLVM's loop vectoriser gives up on them ("too many memory checks needed") at its
        # default limit of 8 run-time overlap checks. Raising the limit only lets it emit more checks
        # before such a loop; interleaving two vectors per iteration hides the latency of the long
        # exp/log chains (Af: 24 -> 18 ns per unit). Results are unchanged (no fastmath: the same IEEE
        # operations per element). These are process-wide LLVM settings: other numba code compiled in
        # the same process after this import gets them too (speed only, never its results).
        _llvm.set_option("", "-vectorize-memory-check-threshold=1000")
        _llvm.set_option("", "-force-vector-interleave=2")
    except Exception:  # a speed tweak only: numba stays on without it
        pass


def jit(func: _F) -> _F:
    """Compile ``func`` with numba (nopython, cached, no fastmath) or return it unchanged."""
    if HAVE_NUMBA:
        return cast(_F, _numba.njit(cache=True, fastmath=False, error_model="numpy")(func))
    return func


def jit_inline(func: _F) -> _F:
    """As :func:`jit`, but inlined into its numba callers at the numba-IR level (``inline="always"``):
    used for the small helpers of the time-stepping hot path, where a real call would cost more than
    the work (array arguments are reference-counted with atomic operations on every call)."""
    if HAVE_NUMBA:
        return cast(_F, _numba.njit(cache=True, fastmath=False, error_model="numpy", inline="always")(func))
    return func


_A = TypeVar("_A")

if TYPE_CHECKING:

    def unowned(arr: _A) -> _A:
        """A view of the array ``arr`` that holds no reference to it (see below)."""
        ...

elif HAVE_NUMBA:  # pragma: no cover - depends on the environment
    from numba import types as _types
    from numba.core import cgutils as _cgutils
    from numba.extending import intrinsic as _intrinsic

    @_intrinsic
    def unowned(typingctx, arr):
        """A view of the array ``arr`` that holds no reference to it (compiled code only; the identity
        in plain Python): the same data, shape and strides, with a null meminfo, so that passing it to
        a compiled function costs no reference counting. numba counts a reference to every array
        argument on entry to a function that calls others and again on exit, with an atomic operation
        each (~28 per 8 x 10 "auto" step, ~5 % of its time). The caller must keep ``arr`` alive while
        the view is used: the kernel's entry points use it for their own arguments only."""
        if not isinstance(arr, _types.Array):
            return None

        def codegen(context, builder, signature, args):
            ary = context.make_array(signature.args[0])(context, builder, value=args[0])
            ary.meminfo = _cgutils.get_null_value(ary.meminfo.type)
            ary.parent = _cgutils.get_null_value(ary.parent.type)
            return ary._getvalue()

        return arr(arr), codegen

else:

    def unowned(arr: _A) -> _A:
        """The identity (the compiled version: a view that holds no reference)."""
        return arr
