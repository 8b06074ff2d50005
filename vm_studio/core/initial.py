"""Initial fascicle (CE) length from the initial path length (spec 5.6, decisions item 9)."""

from __future__ import annotations

import math
from collections.abc import Mapping

from ._jit import jit
from .elements import fpe1, fse
from .ranges import FASCICLE_LENGTH_MIN_L0

__all__ = ["closed_form_length_l0", "equilibrium_length_l0", "initial_length_l0"]


def equilibrium_length_l0(
    path_m: float, l0_m: float, l0t_m: float, lmax_l0: float, g: Mapping[str, float]
) -> float:
    """Exact passive equilibrium FPE1(L, 0) = FSE((P - L L0)/L0T), L in L0 (spec 5.6, decisions item 9).

    FPE1 increases and FSE decreases with L, so the root is unique; it is bracketed in
    (0, P/L0) and found by bisection to the last bit.

    Parameters
    ----------
    path_m : float
        Musculotendon path length in m (> 0).
    l0_m, l0t_m : float
        Optimal fascicle length and tendon length at F0, in m.
    lmax_l0 : float
        Fascicle Lmax in L0 (spec 3.2).
    g : dict
        Global coefficients (``c1, k1, lr1, ct, kt, lrt``).
    """
    path_m = float(path_m)
    if not math.isfinite(path_m) or path_m <= 0.0:
        raise ValueError(f"initial path length must be a positive number of metres, got {path_m!r}")

    return _bisect_equilibrium(
        path_m, l0_m, l0t_m, lmax_l0, g["c1"], g["k1"], g["lr1"], g["ct"], g["kt"], g["lrt"]
    )


@jit
def _bisect_equilibrium(
    path_m: float,
    l0_m: float,
    l0t_m: float,
    lmax_l0: float,
    c1: float,
    k1: float,
    lr1: float,
    ct: float,
    kt: float,
    lrt: float,
) -> float:
    """The root of FPE1(L, 0) - FSE((P - L L0)/L0T) in (0, P/L0), by bisection to the last bit (compiled:
    the ~54 evaluations of the two elements from Python took ~0.25 ms per muscle and reset)."""
    lo = 0.0
    hi = path_m / l0_m
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        tendon = fse((path_m - mid * l0_m) / l0t_m, ct, kt, lrt)
        if fpe1(mid, 0.0, lmax_l0, c1, k1, lr1, 0.0) - tendon > 0.0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def closed_form_length_l0(
    path_m: float, l0_m: float, l0t_m: float, lmax_l0: float, g: Mapping[str, float]
) -> float:
    """VM's closed-form estimate x = (P - N)/D of spec 5.6, returned in L0 (the "VM-compatible" option).

    N = -L0T (kT/k1 Lr1 - LrT - kT ln(c1 k1/(cT kT))), D = 1 + (kT/k1) L0T/(Lmax L0); lengths in any one
    unit (here m).
    """
    length_l0 = _closed_form(path_m, l0_m, l0t_m, lmax_l0, g)
    if not length_l0 > 0.0:
        raise ValueError(f"path length {path_m!r} m gives a non-positive initial fascicle length")
    return length_l0


def _closed_form(path_m: float, l0_m: float, l0t_m: float, lmax_l0: float, g: Mapping[str, float]) -> float:
    kt, k1 = g["kt"], g["k1"]
    n = -l0t_m * (kt / k1 * g["lr1"] - g["lrt"] - kt * math.log(g["c1"] * k1 / (g["ct"] * kt)))
    d = 1.0 + (kt / k1) * l0t_m / (lmax_l0 * l0_m)
    return (float(path_m) - n) / d / l0_m


def initial_length_l0(
    method: str, path_m: float, l0_m: float, l0t_m: float, lmax_l0: float, g: Mapping[str, float]
) -> float:
    """The block's initial CE length in L0: ``method`` in {"equilibrium", "closed_form"}, floored at
    :data:`~vm_studio.core.ranges.FASCICLE_LENGTH_MIN_L0`.

    The floor applies when the path is shorter than the slack tendon plus a fascicle at the floor: the
    passive equilibrium then lies below it (FPE1 > 0 at every length, spec 1.1 item 2, meets only the
    exponential tail of FSE; for a path below ~0.86 L0T it does not exist at any L > 0), and the closed
    form of spec 5.6 (valid in the exponential regime of both elements only) can be non-positive. The
    tendon of a floored state is slack: its force is below FPE1 at the floor, c1 k1 softplus((0.5/Lmax -
    Lr1)/k1) (5.7e-8 F0 for a fascicle Lmax of 1.25 L0 with the shipped coefficients).
    """
    if method == "equilibrium":
        length = equilibrium_length_l0(path_m, l0_m, l0t_m, lmax_l0, g)
    elif method == "closed_form":
        length = _closed_form(path_m, l0_m, l0t_m, lmax_l0, g)
    else:
        raise ValueError(f"unknown initial length method {method!r}")
    return length if length > FASCICLE_LENGTH_MIN_L0 else FASCICLE_LENGTH_MIN_L0
