"""Apportioning a fibre type's PCSA among its motor units (spec 4.1, 3.3).

All PCSA values are fractions of the **whole-muscle** PCSA (spec 1.2).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

METHODS = ("default", "geometric", "equal", "manual")
MAX_UNITS_PER_TYPE = 10_000
"""Upper limit of n per fibre type: real muscles are simulated with a few to a few hundred units; the
limit keeps a typo or a hostile file ("1/1e12") from exhausting memory."""
MAX_FRACTION = 100.0
"""Largest PCSA fraction (of a type, or of one unit) an edit may set. Fractions are of the whole muscle
(0-1, spec 1.2); up to 100 is accepted so that percentages typed for fractions reach the rescale fix of
validation (spec 3.4 check 3). The loader refuses the same values, so an edit never makes a file that
cannot be opened again."""


def apportion(
    fraction: float,
    n_units: int,
    rank: int,
    method: str,
    g: float | None = None,
    existing: Sequence[float] | None = None,
) -> list[float]:
    """Unit PCSAs of one fibre type (spec 4.1).

    Parameters
    ----------
    fraction : float
        x, the type's fraction of whole-muscle PCSA (>= 0).
    n_units : int
        n, number of simulated motor units (>= 0; 0 only with ``fraction == 0``, spec 3.3).
    rank : int
        Recruitment rank RR of the type (used by ``default``).
    method : str
        ``default``: p_i = x·(RR + i)/Σ_j (RR + j), i = 1..n;
        ``geometric``: p_i = x·(1 + g)^(i−1)/Σ_j (1 + g)^(j−1), needs g > 0;
        ``equal``: p_i = x/n;
        ``manual``: the ``existing`` list padded with zeros / truncated to n (spec 3.3: growing n adds
        zero-PCSA rows, shrinking n drops the removed rows) and rescaled by x/Σp. If the kept units sum
        to 0 there are no ratios to keep and the PCSA is split equally.
    g : float, optional
        Fractional size increase of the geometric method.
    existing : sequence of float, optional
        Current unit PCSAs (manual method).

    Returns
    -------
    list of float
        n values summing to x (up to rounding).

    Raises
    ------
    ValueError
        For a fraction outside [0, :data:`MAX_FRACTION`] or not finite, bad n, n = 0 with x ≠ 0, an
        unknown method or g <= 0.
    """
    if isinstance(n_units, bool) or not isinstance(n_units, int) or n_units < 0:
        raise ValueError(f"number of units must be a whole number >= 0, got {n_units!r}")
    if n_units > MAX_UNITS_PER_TYPE:
        raise ValueError(f"number of units must be at most {MAX_UNITS_PER_TYPE}, got {n_units}")
    if (
        isinstance(fraction, bool)
        or not isinstance(fraction, int | float)
        or not math.isfinite(fraction)
        or not 0 <= fraction <= MAX_FRACTION
    ):
        raise ValueError(f"PCSA fraction must be a finite number in [0, {MAX_FRACTION:g}], got {fraction!r}")
    fraction = float(fraction)
    if n_units == 0:
        if fraction != 0.0:
            raise ValueError(f"a PCSA fraction of {fraction:g} needs at least one motor unit (n = 0)")
        return []
    if method == "default":
        weights = [float(rank + i) for i in range(1, n_units + 1)]
        if any(w <= 0 for w in weights):
            raise ValueError(f"default apportioning needs rank + 1 > 0, got rank {rank}")
    elif method == "geometric":
        if g is None or not math.isfinite(g) or g <= 0:
            raise ValueError(f"geometric apportioning needs a fractional increase g > 0, got {g!r}")
        try:
            weights = [(1.0 + g) ** (i - 1) for i in range(1, n_units + 1)]
            if not math.isfinite(sum(weights)):
                raise OverflowError
        except OverflowError:  # many units: normalise by the largest weight, (1 + g)^(i - n)
            weights = [(1.0 + g) ** (i - n_units) for i in range(1, n_units + 1)]
    elif method == "equal":
        weights = [1.0] * n_units
    elif method == "manual":
        kept = [float(p) for p in (existing or [])][:n_units]
        kept += [0.0] * (n_units - len(kept))
        total = sum(kept)
        if total <= 0.0:
            weights = [1.0] * n_units
        else:
            return [p * fraction / total for p in kept]
    else:
        raise ValueError(f"unknown apportion method {method!r}; expected one of {', '.join(METHODS)}")
    total = sum(weights)
    return [fraction * w / total for w in weights]
