"""Recruitment order and thresholds (spec 4.2-4.5, 6), numpy only.

The compile step gives the core the units of a muscle per fibre type; these functions put them in
recruitment order and compute each unit's threshold. The firing-frequency envelope itself lives in
:func:`vm_studio.core.elements.frequency_envelope` (the block evaluates it every step).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .elements import RECRUITMENT_FLOOR

__all__ = ["RecruitedUnit", "frequency_envelope", "recruitment_plan"]


@dataclass(frozen=True)
class RecruitedUnit:
    """One simulated unit in recruitment order: fibre type (index into the type list), the unit's
    index within its type, its PCSA fraction of the whole muscle, and its activation threshold."""

    type_index: int
    unit_index: int
    pcsa_fraction: float
    threshold: float


def _type_order(ranks: Sequence[float]) -> list[int]:
    # Ascending rank, ties keep database order (spec 4.2): sorted() is stable.
    return sorted(range(len(ranks)), key=lambda i: ranks[i])


def recruitment_plan(
    mode: str,
    ur: float,
    ranks: Sequence[float],
    fractions: Sequence[float],
    unit_pcsa: Sequence[Sequence[float]],
) -> list[RecruitedUnit]:
    """Units of one muscle in recruitment order with thresholds.

    Parameters
    ----------
    mode : {"natural", "natural_no_leff", "natural_continuous", "fes"}
        Recruitment strategy (spec 4, 6).
    ur : float
        Activation at which the last unit is recruited (natural modes), 0 < Ur < 1.
    ranks, fractions : sequence of float
        Per fibre type: recruitment rank and fraction of the whole-muscle PCSA.
    unit_pcsa : sequence of sequence of float
        Per fibre type, the unit PCSA fractions (of the whole muscle) in listed order.

    Returns
    -------
    list of RecruitedUnit
        natural / natural_no_leff: types by rank (stable), units in listed order, inclusive
        thresholds theta_k = Ur * cumulative PCSA including unit k (spec 4.3, decisions item 5).
        natural_continuous: one lumped unit per used type (p = type fraction), exclusive type
        thresholds theta_t = max(0.001, Ur * sum of the fractions of earlier types) (spec 6).
        fes: spec 4.5 - repeatedly the type with the smallest recruited fraction R_t (ties: lowest
        rank) gives its smallest remaining unit; threshold = cumulative PCSA, no Ur.
    """
    n_types = len(ranks)
    if not (len(fractions) == len(unit_pcsa) == n_types):
        raise ValueError("ranks, fractions and unit_pcsa must have one entry per fibre type")
    if mode in ("natural", "natural_no_leff", "natural_continuous") and not (0.0 < ur < 1.0):
        raise ValueError(f"Ur must be in (0, 1), got {ur!r} (Ur = 1 divides by zero)")
    order = _type_order(list(ranks))
    plan: list[RecruitedUnit] = []
    if mode in ("natural", "natural_no_leff"):
        cumulative = 0.0
        for t in order:
            for i, p in enumerate(unit_pcsa[t]):
                cumulative += float(p)
                plan.append(RecruitedUnit(t, i, float(p), ur * cumulative))
        return plan
    if mode == "natural_continuous":
        before = 0.0
        for t in order:
            if float(fractions[t]) <= 0.0 and not len(unit_pcsa[t]):
                continue
            plan.append(RecruitedUnit(t, 0, float(fractions[t]), max(RECRUITMENT_FLOOR, ur * before)))
            before += float(fractions[t])
        return plan
    if mode == "fes":
        used = [t for t in order if len(unit_pcsa[t]) and float(fractions[t]) > 0.0]
        remaining = {
            t: sorted(range(len(unit_pcsa[t])), key=lambda i: (float(unit_pcsa[t][i]), i)) for t in used
        }
        recruited = {t: 0.0 for t in used}
        cumulative = 0.0
        while any(remaining[t] for t in used):
            # smallest R_t among types with units left; ties -> lowest rank (order is rank-sorted)
            candidates = [t for t in used if remaining[t]]
            t = min(candidates, key=lambda s: (recruited[s], order.index(s)))
            i = remaining[t].pop(0)
            # spec 7.7: VM 3.1.5 picked the smallest remaining unit for the threshold but used the
            # k-th listed PCSA as its force gain; VM Studio uses the picked unit's own PCSA for both.
            p = float(unit_pcsa[t][i])
            cumulative += p
            recruited[t] += p / float(fractions[t])
            plan.append(RecruitedUnit(t, i, p, cumulative))
        return plan
    raise ValueError(f"unknown recruitment mode {mode!r}")


def frequency_envelope(
    u: ArrayLike,
    threshold: ArrayLike,
    fmin_f05: float | NDArray[np.float64],
    fmax_f05: float | NDArray[np.float64],
) -> NDArray[np.float64]:
    """Vectorised natural envelope (spec 4.4) in f0.5 units; see elements.frequency_envelope."""
    u = np.asarray(u, dtype=float)
    threshold = np.asarray(threshold, dtype=float)
    on = u >= np.maximum(threshold, RECRUITMENT_FLOOR)
    value = fmin_f05 + (fmax_f05 - fmin_f05) * (u - threshold) / (1.0 - threshold)
    return np.where(on, value, 0.0)
