"""Recruitment order, thresholds and the firing-frequency envelope (spec 4.2-4.5, 6).

PCSA values are fractions of the whole muscle; thresholds and U are in activation units (0..1);
frequencies are in units of the fibre type's f0.5.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, TypedDict

import numpy as np

from vm_studio.core.elements import RECRUITMENT_FLOOR
from vm_studio.core.recruitment import frequency_envelope as core_frequency_envelope

if TYPE_CHECKING:
    from vm_studio.model.fibertypes import FiberTypeDatabase
    from vm_studio.model.muscles import Muscle


@dataclass(frozen=True)
class UnitInfo:
    """One simulated motor unit in recruitment order.

    Attributes
    ----------
    type_name : str
    type_index : int
        Column of the type in the fibre-type database.
    unit_index : int
        Position of the unit in the type's listed unit PCSAs (0-based).
    pcsa : float
        Fraction of whole-muscle PCSA (for ``natural_continuous``: the type fraction).
    threshold : float
        Recruitment threshold in activation units (spec 4.3, 4.5, 6).
    """

    type_name: str
    type_index: int
    unit_index: int
    pcsa: float
    threshold: float


def _used_types(muscle: Muscle, fiber_db: FiberTypeDatabase) -> list[tuple[int, str]]:
    """(type index, name) of the muscle's types with units, in recruitment order (spec 4.2).

    Raises
    ------
    KeyError
        If the muscle uses a type the database does not have.
    """
    used = []
    for name, comp in muscle.composition.items():
        if comp.n_units > 0:
            used.append(fiber_db.type_index(name))
    order = sorted(used, key=lambda i: (fiber_db.types[i].values["rank"], i))
    return [(i, fiber_db.types[i].name) for i in order]


def recruitment_order(muscle: Muscle, fiber_db: FiberTypeDatabase, mode: str = "natural") -> list[UnitInfo]:
    """Units of ``muscle`` in recruitment order with their thresholds.

    Parameters
    ----------
    muscle : Muscle
    fiber_db : FiberTypeDatabase
        Supplies the ranks (and type indices).
    mode : str
        ``natural`` / ``natural_no_leff`` (spec 4.2-4.3): types by ascending rank (ties: database
        order), units in listed order, **inclusive** thresholds θ_k = Ur·(p_1 + ... + p_k)
        (decisions 5).
        ``natural_continuous`` (spec 6): one lumped unit per type with PCSA x_t and the **exclusive**
        type threshold θ_t = max(0.001, Ur·Σ_{types before t} x).
        ``fes`` (spec 4.5): repeatedly take the type with the smallest recruited fraction R_t (ties:
        lower rank, then database order), recruit its smallest remaining unit (ties: listed order),
        threshold = cumulative PCSA recruited so far including that unit (no Ur). VM 3.1.5 used the
        k-th listed PCSA as that unit's force gain (spec 7.7); here the chosen unit carries its own
        PCSA, which differs only for manual, non-monotonic unit sizes.

    Returns
    -------
    list of UnitInfo
    """
    types = _used_types(muscle, fiber_db)
    ur = float(muscle.ur)
    if mode in ("natural", "natural_no_leff"):
        out: list[UnitInfo] = []
        cumulative = 0.0
        for ti, name in types:
            for ui, p in enumerate(muscle.composition[name].unit_pcsa):
                cumulative += p
                out.append(UnitInfo(name, ti, ui, float(p), ur * cumulative))
        return out
    if mode == "natural_continuous":
        out = []
        before = 0.0
        for ti, name in types:
            x = float(muscle.composition[name].fraction)
            out.append(UnitInfo(name, ti, 0, x, max(RECRUITMENT_FLOOR, ur * before)))
            before += x
        return out
    if mode == "fes":
        return _fes_order(muscle, fiber_db, types)
    raise ValueError(f"unknown recruitment mode {mode!r}")


class _FesState(TypedDict):
    """One fibre type's state in the FES recruitment loop of :func:`_fes_order`."""

    pos: int
    ti: int
    name: str
    x: float
    r: float
    left: list[int]
    pcsa: list[float]


def _fes_order(muscle: Muscle, fiber_db: FiberTypeDatabase, types: list[tuple[int, str]]) -> list[UnitInfo]:
    # `types` is already in (rank, database order), so the position in it breaks R_t ties (spec 4.5).
    state: list[_FesState] = []
    for pos, (ti, name) in enumerate(types):
        comp = muscle.composition[name]
        if comp.fraction <= 0:
            continue  # R_t = p/x is undefined; a zero-fraction type contributes nothing
        remaining = sorted(range(len(comp.unit_pcsa)), key=lambda u, c=comp: (c.unit_pcsa[u], u))  # type: ignore[misc]  # mypy infers no lambda with a default
        state.append(
            {
                "pos": pos,
                "ti": ti,
                "name": name,
                "x": float(comp.fraction),
                "r": 0.0,
                "left": remaining,
                "pcsa": comp.unit_pcsa,
            }
        )
    out: list[UnitInfo] = []
    cumulative = 0.0
    while True:
        candidates = [s for s in state if s["left"]]
        if not candidates:
            return out
        s = min(candidates, key=lambda s: (s["r"], s["pos"]))
        ui = s["left"].pop(0)
        p = float(s["pcsa"][ui])
        cumulative += p
        s["r"] += p / s["x"]
        out.append(UnitInfo(s["name"], s["ti"], ui, p, cumulative))


def thresholds(muscle: Muscle, fiber_db: FiberTypeDatabase, mode: str = "natural") -> np.ndarray:
    """Thresholds of :func:`recruitment_order` as an array."""
    return np.array([u.threshold for u in recruitment_order(muscle, fiber_db, mode)], dtype=float)


def frequency_envelope(
    U: float | np.ndarray,
    threshold: float | np.ndarray,
    fmin: float | np.ndarray = 0.5,
    fmax: float | np.ndarray = 2.0,
    clamp_threshold: bool = False,
) -> np.ndarray:
    """Firing-frequency envelope f_env in units of f0.5 (spec 4.4), vectorised with broadcasting.

    f_env = 0 if U < max(θ, 0.001), else fmin + (fmax − fmin)·(U − θ)/(1 − θ). The 3.1.5 formula uses
    the unclamped θ (default); ``clamp_threshold=True`` uses max(θ, 0.001) as VM 4.0 does. U > 1
    extrapolates above fmax. θ = 1 divides by zero (validation refuses Ur >= 1, spec 7.14).

    Parameters
    ----------
    U : float or array
        Activation (0..1).
    threshold, fmin, fmax : float or array
        Broadcast against U (e.g. U[:, None] with per-unit thresholds[None, :]).
    """
    theta = np.asarray(threshold, dtype=float)
    if clamp_threshold:
        theta = np.maximum(theta, RECRUITMENT_FLOOR)
    with np.errstate(divide="ignore", invalid="ignore"):  # theta = 1: refused by validation
        return core_frequency_envelope(U, theta, fmin, fmax)


def unit_envelopes(
    muscle: Muscle, fiber_db: FiberTypeDatabase, U: float | np.ndarray, mode: str = "natural"
) -> np.ndarray:
    """f_env of every unit (columns, recruitment order) at each U (rows), spec 4.4 and 8.2.

    Not meaningful for ``fes`` (its f_env is the stimulus frequency, spec 4.5).
    """
    units = recruitment_order(muscle, fiber_db, mode)
    th = np.array([u.threshold for u in units])
    fmin = np.array([float(fiber_db.types[u.type_index].values["fmin_f05"]) for u in units])
    fmax = np.array([float(fiber_db.types[u.type_index].values["fmax_f05"]) for u in units])
    U = np.atleast_1d(np.asarray(U, dtype=float))
    return frequency_envelope(U[:, None], th[None, :], fmin[None, :], fmax[None, :])


def continuous_weights(u_eff: float, type_thresholds: np.ndarray) -> np.ndarray:
    """VM 4.0 natural-continuous type weights w_t = (U_eff − θ_t)₊ / Σ_s (U_eff − θ_s)₊ (spec 6).

    The denominator is replaced by 1 when it is 0.
    """
    excess = np.maximum(0.0, u_eff - np.asarray(type_thresholds, dtype=float))
    total = float(excess.sum())
    return excess / (total if total != 0.0 else 1.0)
