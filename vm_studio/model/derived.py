"""Derived muscle columns, computed on demand and never stored (spec 3.2).

PCSA [cm²] = mass / (1.06 g/cm³ · L0); F0 [N] = PCSA · specific tension; fascicle Lmax [L0] from the
assumption that at the maximal path length the fascicles sit at their Lmax and the tendon carries the
passive force there. Values that cannot be computed (L0 = 0, a blank row) are NaN.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from vm_studio.model.fibertypes import FiberTypeDatabase
    from vm_studio.model.muscles import Muscle

MUSCLE_DENSITY_G_PER_CM3 = 1.06
"""Muscle density, hard-coded as in Virtual Muscle (spec 1.3)."""


def softplus(x: float) -> float:
    """ln(1 + e^x) without overflow (spec 1.1)."""
    if x > 30.0:
        return x + math.log1p(math.exp(-x))
    return math.log1p(math.exp(x))


def pcsa_cm2(muscle: Muscle) -> float:
    """Physiological cross-sectional area, cm² = mass_g / (1.06 · l0_cm) (spec 3.2); NaN if L0 <= 0."""
    if muscle.l0_cm <= 0:
        return math.nan
    return muscle.mass_g / (MUSCLE_DENSITY_G_PER_CM3 * muscle.l0_cm)


def f0_n(muscle: Muscle, fiber_db: FiberTypeDatabase) -> float:
    """Maximal isometric force, N = PCSA · specific tension of ``fiber_db`` (spec 3.2)."""
    return pcsa_cm2(muscle) * float(fiber_db.globals["specific_tension_n_per_cm2"])


def passive_force_at_lmax_f0(globals: Mapping[str, Any]) -> float:
    """F_p = c1·k1·softplus((1 − Lr1)/k1), the FPE1 force at L = Lmax with V = 0, in F0 (spec 3.2 step 1)."""
    c1, k1, lr1 = float(globals["c1"]), float(globals["k1"]), float(globals["lr1"])
    if not k1 > 0.0:
        return math.nan  # outside the schema bounds (k1 > 0): no curve
    return c1 * k1 * softplus((1.0 - lr1) / k1)


def tendon_length_at_lmax_l0t(globals: Mapping[str, Any]) -> float:
    """LT* = kT·ln(exp(F_p/(cT·kT)) − 1) + LrT, the tendon length carrying F_p, in L0T (spec 3.2 step 2).

    This inverts FSE(LT) = cT·kT·softplus((LT − LrT)/kT). Returns NaN when F_p <= 0 or the globals are
    outside their schema bounds (no inverse); never raises.
    """
    ct, kt, lrt = float(globals["ct"]), float(globals["kt"]), float(globals["lrt"])
    if not (ct * kt > 0.0 and math.isfinite(ct * kt)):
        return math.nan  # outside the schema bounds (cT, kT > 0): FSE has no inverse
    y = passive_force_at_lmax_f0(globals) / (ct * kt)
    if not (y > 0 and math.isfinite(y)):
        return math.nan
    # ln(e^y - 1) computed stably: for large y it is y + ln(1 - e^-y).
    inner = y + math.log(-math.expm1(-y)) if y > 30.0 else math.log(math.expm1(y))
    return kt * inner + lrt


def tendon_length_at_lmax_cm(muscle: Muscle, fiber_db: FiberTypeDatabase) -> float:
    """Tendon length at the maximal path length, cm = L0T · LT* (spec 8.1 column "tendon at Lmax")."""
    return muscle.l0t_cm * tendon_length_at_lmax_l0t(fiber_db.globals)


def fascicle_lmax_l0(muscle: Muscle, fiber_db: FiberTypeDatabase) -> float:
    """Fascicle Lmax, L0 = (Lpath − L0T·LT*)/L0 (spec 3.2 step 3); NaN if L0 <= 0."""
    if muscle.l0_cm <= 0:
        return math.nan
    return (muscle.path_lmax_cm - tendon_length_at_lmax_cm(muscle, fiber_db)) / muscle.l0_cm


def derived_values(muscle: Muscle, fiber_db: FiberTypeDatabase) -> dict[str, float]:
    """All derived columns by schema key: ``pcsa_cm2``, ``f0_n``, ``fascicle_lmax_l0``."""
    return {
        "pcsa_cm2": pcsa_cm2(muscle),
        "f0_n": f0_n(muscle, fiber_db),
        "fascicle_lmax_l0": fascicle_lmax_l0(muscle, fiber_db),
    }


def formula_text(key: str, muscle: Muscle, fiber_db: FiberTypeDatabase) -> str:
    """Tooltip for a derived cell: the formula with this muscle's numbers (spec 3.2)."""
    value = derived_values(muscle, fiber_db)[key] if key in ("pcsa_cm2", "f0_n", "fascicle_lmax_l0") else None
    if value is None:
        raise KeyError(f"{key!r} is not a derived column")
    if key == "pcsa_cm2":
        return (
            f"PCSA = mass / (density · L0) = {muscle.mass_g:g} g / "
            f"({MUSCLE_DENSITY_G_PER_CM3:g} g/cm³ · {muscle.l0_cm:g} cm) = {value:.6g} cm²"
        )
    if key == "f0_n":
        st = float(fiber_db.globals["specific_tension_n_per_cm2"])
        return f"F0 = PCSA · specific tension = {pcsa_cm2(muscle):.6g} cm² · {st:g} N/cm² = {value:.6g} N"
    lt = tendon_length_at_lmax_l0t(fiber_db.globals)
    return (
        f"Fascicle Lmax = (Lpath − L0T·LT*) / L0 = ({muscle.path_lmax_cm:g} cm − {muscle.l0t_cm:g} cm · "
        f"{lt:.6f}) / {muscle.l0_cm:g} cm = {value:.6g} L0, where LT* is the tendon length (L0T) carrying "
        f"the passive force at Lmax, {passive_force_at_lmax_f0(fiber_db.globals):.6f} F0"
    )
