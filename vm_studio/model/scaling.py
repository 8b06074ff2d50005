"""Auto-scaling of BuildFiberTypes (spec 2.1-2.4), as pure functions.

Each function returns the complete list of :class:`Change` s the edit implies - **including the edited
value itself** - without applying anything, so that an editor can show them in a dialog and apply them
as one undoable step (``commands.ApplyChanges``). Ratios are new/old; if the old value is 0 (a fresh
column) nothing else is scaled (spec 2, "General"); likewise when the new value is 0 (no usable ratio:
r = 0 would zero Vmax and divide the time constants by 0; validation then reports the 0).

Domain of the rules: a ratio needs old and new values of the same sign (V0.5 < 0, f0.5 > 0, SL > 0),
and the ω rescale of spec 2.1 needs real powers of positive bases (1 − ω·q > 0, 1 + ω·q > 0, β ≠ 0,
ρ ≠ 0). Outside that domain the functions raise :class:`ScalingError` naming the parameter, its value
and what the rule needs; they never return complex or non-finite values. Every returned
:class:`Change` has a finite real ``new``, and :func:`check_changes` (used by :func:`apply_changes`
and ``commands.ApplyChanges``) checks a change list against the database and the schema bounds before
anything is changed.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from vm_studio.model import schema

if TYPE_CHECKING:
    from vm_studio.model.fibertypes import FiberType, FiberTypeDatabase

# Sarcomere geometry of the FL rescale (spec 2.1), µm.
THICK_FILAMENT_UM = 1.6
Z_DISC_UM = 0.1
BARE_ZONE_UM = 0.17
REFERENCE_FORCE_F0 = 0.9
ASCENDING_SLOPE_F0_PER_UM = 0.28  # Herzog ascending-limb slope

FV_SCALED_KEYS = ("vmax_l0_per_s", "bv_l0_per_s", "ch0", "ch3")  # spec 2.2 (code: ch0 and ch3, 2.5/7.5)
TIME_CONSTANT_KEYS = ("tf1_ms", "tf2_ms", "tf3_ms", "tf4_ms")  # spec 2.3 (TL, TS, TY are not scaled)


class ScalingError(ValueError):
    """An auto-scaling rule was asked to work outside its domain (spec 2.1-2.3).

    The message names the parameter, its value and what the rule needs; nothing has been changed.
    """


@dataclass(frozen=True)
class Change:
    """One value change: ``type_index`` None means a global parameter."""

    type_index: int | None
    key: str
    old: float
    new: float


class RefusedChanges(list[Change]):
    """An empty change list standing for a scaling option that cannot be applied.

    ``problem`` says why (the :class:`ScalingError` message); :func:`check_changes` and therefore
    ``commands.ApplyChanges`` refuse it with that message, so choosing such an option changes nothing.
    """

    def __init__(self, problem: str) -> None:
        super().__init__()
        self.problem = problem


def _fmt(value: Any) -> str:
    return f"{value:.6g}" if isinstance(value, float) else repr(value)


def _real(value: Any, what: str, rule: str) -> float:
    """``value`` as a finite real float, or :class:`ScalingError` naming ``what`` and ``rule``."""
    if isinstance(value, complex | bool) or not isinstance(value, int | float):
        raise ScalingError(f"{rule}: {what} would be {_fmt(value)}, not a real number")
    number = float(value)
    if not math.isfinite(number):
        raise ScalingError(f"{rule}: {what} would be {_fmt(number)}, not a finite number")
    return number


def _power(base: float, exponent: float, what: str, rule: str) -> float:
    """``base ** exponent`` for a positive base, finite result; :class:`ScalingError` otherwise."""
    try:
        result = base**exponent
    except (OverflowError, ZeroDivisionError):
        raise ScalingError(f"{rule}: {what} = {_fmt(base)}^{_fmt(exponent)} overflows") from None
    return _real(result, what, rule)


def _ratio(new: float, old: float, what: str, rule: str) -> float:
    """r = new/old for a scaling rule: finite and > 0 (old and new of the same sign, old not ~0)."""
    try:
        r = new / old
    except ZeroDivisionError:  # pragma: no cover - callers return before dividing by an exact 0
        raise ScalingError(f"{rule}: the old {what} is 0, no ratio") from None
    if not math.isfinite(r) or r <= 0.0:
        raise ScalingError(
            f"{rule}: the ratio r = new/old {what} = {_fmt(new)}/{_fmt(old)} = {_fmt(r)} must be a finite "
            "number > 0 (old and new of the same sign, old not close to 0)"
        )
    return r


def _fiber_type(db: FiberTypeDatabase, index: Any) -> FiberType:
    if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < len(db.types):
        raise ScalingError(f"fibre-type index {index!r} out of range 0..{len(db.types) - 1}")
    return db.types[index]


def _checked(changes: list[Change], rule: str, names: Sequence[str] = ()) -> list[Change]:
    """``changes`` after checking that every new value is a finite real number."""
    for c in changes:
        where = "" if c.type_index is None else f" of {names[c.type_index]!r}" if names else ""
        _real(c.new, f"{c.key}{where}", rule)
    return changes


def _thin_filament_um(sl_um: float) -> float:
    return 0.5 * (sl_um - Z_DISC_UM - BARE_ZONE_UM / 2.0)


def _ascending_length_um(sl_um: float) -> float:
    return 2.0 * _thin_filament_um(sl_um) + Z_DISC_UM - (1.0 - REFERENCE_FORCE_F0) / ASCENDING_SLOPE_F0_PER_UM


def _descending_length_um(sl_um: float) -> float:
    return (
        2.0 * _thin_filament_um(sl_um)
        + BARE_ZONE_UM
        + Z_DISC_UM
        + (1.0 - REFERENCE_FORCE_F0) / THICK_FILAMENT_UM
    )


def fl_scaling_terms(
    omega: float, beta: float, rho: float, old_um: float, new_um: float, corrected_derivative: bool = False
) -> dict[str, float]:
    """Intermediate quantities of the ω rescale (spec 2.1 steps 1-7), for tests and the help dialog.

    Returns a dict with ``q``, ``l_a``, ``l_d``, ``s_a``, ``s_d``, ``dl_a``, ``dl_d``, ``d_omega``,
    ``omega_new`` (all finite real numbers).

    Raises
    ------
    ScalingError
        Outside the rule's domain: ρ = 0, β = 0, 1 − ω·q <= 0 or 1 + ω·q <= 0 (a negative base under
        the fractional power 1/β would give a complex length), sarcomere lengths <= 0, or any
        non-finite intermediate.

    Notes
    -----
    Virtual Muscle's sensitivities are swapped: s_a = −β·L_d^(β−1)/q and s_d = +β·L_a^(β−1)/q. The
    derivative of ω = (1 − L_a^β)/q is −β·L_a^(β−1)/q (and +β·L_d^(β−1)/q on the descending limb). The
    swap is kept by default because it produced the published human ω 1.12/0.75 (decisions 4, spec 7.4);
    ``corrected_derivative=True`` uses the mathematically correct pairing.
    """
    rule = "ω rescale"
    omega = _real(omega, "ω", rule)
    beta = _real(beta, "β", rule)
    rho = _real(rho, "ρ", rule)
    for name, um in (("old", old_um), ("new", new_um)):
        if not _real(um, f"{name} sarcomere length", rule) > 0.0:
            raise ScalingError(f"{rule} needs sarcomere lengths > 0 µm, the {name} one is {_fmt(um)}")
    if rho == 0.0:
        raise ScalingError(f"{rule} needs ρ ≠ 0 (q = (−ln 0.9)^(1/ρ)), got ρ = 0")
    if beta == 0.0:
        raise ScalingError(f"{rule} needs β ≠ 0 (L = (1 ± ω·q)^(1/β)), got β = 0")
    q = _power(-math.log(REFERENCE_FORCE_F0), 1.0 / rho, "q", rule)
    for sign, op, limb in ((-1.0, "−", "ascending"), (1.0, "+", "descending")):
        base = 1.0 + sign * omega * q
        if not base > 0.0:  # a negative base under the fractional power 1/β has no real value
            raise ScalingError(
                f"{rule} needs 1 {op} ω·q > 0 for the {limb}-limb length (1 {op} ω·q)^(1/β) to be real; "
                f"ω = {_fmt(omega)}, ρ = {_fmt(rho)} give q = {_fmt(q)} and 1 {op} ω·q = {_fmt(base)}"
            )
    l_a = _power(1.0 - omega * q, 1.0 / beta, "L_a", rule)
    l_d = _power(1.0 + omega * q, 1.0 / beta, "L_d", rule)
    pa = _power(l_a, beta - 1.0, "L_a^(β−1)", rule)
    pd = _power(l_d, beta - 1.0, "L_d^(β−1)", rule)
    if corrected_derivative:
        s_a = -beta * pa / q
        s_d = beta * pd / q
    else:  # as coded in BuildFiberTypes 3.1.5 (spec 2.1 step 3)
        s_a = -beta * pd / q
        s_d = beta * pa / q
    dl_a = _ascending_length_um(new_um) / new_um - _ascending_length_um(old_um) / old_um
    dl_d = _descending_length_um(new_um) / new_um - _descending_length_um(old_um) / old_um
    d_omega = _real(0.5 * (s_a * dl_a + s_d * dl_d), "Δω", rule)
    _real(omega + d_omega, "the new ω", rule)
    return {
        "q": q,
        "l_a": l_a,
        "l_d": l_d,
        "s_a": s_a,
        "s_d": s_d,
        "dl_a": dl_a,
        "dl_d": dl_d,
        "d_omega": d_omega,
        "omega_new": omega + d_omega,
    }


def scaled_omega(ft: FiberType, old_um: float, new_um: float, corrected_derivative: bool = False) -> float:
    """ω of ``ft`` after a sarcomere-length change (spec 2.1); a type whose ω is 0 keeps 0.

    Raises
    ------
    ScalingError
        Naming the fibre type, when its ω, β, ρ are outside the rule's domain (:func:`fl_scaling_terms`).
    """
    omega = float(ft["omega"])
    if omega == 0.0 or old_um == new_um:
        return omega
    try:
        terms = fl_scaling_terms(
            omega, float(ft["beta"]), float(ft["rho"]), old_um, new_um, corrected_derivative
        )
    except ScalingError as exc:
        raise ScalingError(f"fibre type {ft.name!r}: {exc}") from None
    return terms["omega_new"]


def scale_sarcomere_length(
    db: FiberTypeDatabase, new_um: float, corrected_derivative: bool = False
) -> list[Change]:
    """Change the optimal sarcomere length and rescale FL and FPE2 for all types (spec 2.1).

    With r = SL_new/SL_old: Lr2 ← Lr2/r, k2 ← k2·r (c2 unchanged); every type's ω by the FL rule. FPE1
    and FSE are not rescaled.

    Returns
    -------
    list of Change
        The sarcomere length itself first, then Lr2, k2, then each type's ω (only values that change).

    Raises
    ------
    ScalingError
        For a new length that is not a finite number > 0, an old one < 0, or a type whose FL
        coefficients are outside the ω rule's domain (:func:`fl_scaling_terms`).
    """
    rule = "sarcomere-length scaling"
    old_um = float(db.globals["sarcomere_length_um"])
    new_um = _real(new_um, "the optimal sarcomere length", rule)
    if not new_um > 0:
        raise ScalingError(f"optimal sarcomere length must be > 0 µm, got {new_um!r}")
    changes = [Change(None, "sarcomere_length_um", old_um, new_um)]
    if old_um == 0.0 or old_um == new_um:
        return changes
    r = _ratio(new_um, old_um, "sarcomere length (µm)", rule)
    lr2, k2 = float(db.globals["lr2"]), float(db.globals["k2"])
    changes.append(Change(None, "lr2", lr2, lr2 / r))
    changes.append(Change(None, "k2", k2, k2 * r))
    for i, ft in enumerate(db.types):
        new_omega = scaled_omega(ft, old_um, new_um, corrected_derivative)
        if new_omega != float(ft["omega"]):
            changes.append(Change(i, "omega", float(ft["omega"]), new_omega))
    return _checked(changes, rule, db.names())


def scale_fl_for_import(
    ft: FiberType, old_um: float, new_um: float, corrected_derivative: bool = False
) -> list[tuple[str, float, float]]:
    """FL-only rescale offered when importing a type from a database with another sarcomere length.

    Returns ``[("omega", old, new)]`` or ``[]`` (spec 2.1, last item; FPE2 is global and untouched).

    Raises
    ------
    ScalingError
        See :func:`scaled_omega`.
    """
    new = scaled_omega(ft, float(old_um), float(new_um), corrected_derivative)
    return [] if new == float(ft["omega"]) else [("omega", float(ft["omega"]), new)]


def _fv_changes(ft: FiberType, index: int, r: float) -> list[Change]:
    return [Change(index, k, float(ft[k]), float(ft[k]) * r) for k in FV_SCALED_KEYS]


def _time_constant_changes(ft: FiberType, index: int, r: float) -> list[Change]:
    return [Change(index, k, float(ft[k]), float(ft[k]) / r) for k in TIME_CONSTANT_KEYS]


def scale_v_half(
    db: FiberTypeDatabase, index: int, new_v: float, scale_f_half_and_time_constants: bool = False
) -> list[Change]:
    """Set V0.5 of type ``index`` and scale what depends on it (spec 2.2).

    With r = V0.5_new/V0.5_old (> 0): Vmax, bV, ch0, ch3 ← ·r (cV0, cV1, aV0..aV2 unchanged); optionally
    f0.5 ← ·r and Tf1..Tf4 ← /r ("scale f0.5 and time constants as well").

    V0.5 is forced negative (−|new_v|), as the editor does (spec 0).

    Notes
    -----
    r uses the type's *stored* V0.5. After loading, that is the value recomputed from Vmax/(cV0+cV1+2)
    (spec 2.5), e.g. −4.06/7.88 = −0.5152284 for feline SS rather than Fig. 3A's printed −0.51523.
    Spec 8.5's "Vmax −7.879976, bV 0.349359 / Vmax −9.151760, bV 0.686382" were computed with the printed
    values (r = 1/0.51523, 1.67/2.5547); the recomputed ones give −7.88, 0.349360 / −9.151606, 0.686370,
    which match the unrounded MSMS human database of spec 1.3 (−7.88, 0.34936 / −9.1516, 0.68637) to
    every printed digit, so the recomputed V0.5 is what Virtual Muscle used.

    Raises
    ------
    ScalingError
        For a bad index, a new V0.5 that is not a finite number, a stored V0.5 > 0 (the ratio of
        spec 2.2 needs both negative), a ratio that is not finite (old V0.5 close to 0), or scaled
        values that are not finite.
    """
    rule = f"V0.5 scaling of fibre type {_fiber_type(db, index).name!r}"
    ft = _fiber_type(db, index)
    old_v = float(ft["v_half_l0_per_s"])
    new_v = -abs(_real(new_v, "V0.5", rule))
    changes = [Change(index, "v_half_l0_per_s", old_v, new_v)]
    if old_v == 0.0 or new_v == 0.0 or new_v == old_v:  # no ratio (r = 0 would zero Vmax, divide Tf by 0)
        return changes
    if old_v > 0.0:
        raise ScalingError(
            f"{rule} needs the stored V0.5 < 0 (r = new/old must be > 0), got V0.5 = {_fmt(old_v)} L0/s; "
            "correct it, or change V0.5 without scaling"
        )
    r = _ratio(new_v, old_v, "V0.5 (L0/s)", rule)
    changes += _fv_changes(ft, index, r)
    if scale_f_half_and_time_constants:
        f = float(ft["f_half_pps"])
        changes.append(Change(index, "f_half_pps", f, f * r))
        changes += _time_constant_changes(ft, index, r)
    return _checked(changes, rule, db.names())


def scale_f_half(
    db: FiberTypeDatabase, index: int, new_f: float, scale_v_half_and_fv: bool = False
) -> list[Change]:
    """Set f0.5 of type ``index`` and scale its time constants (spec 2.3).

    With r = f0.5_new/f0.5_old: Tf1..Tf4 ← /r; optionally ("time constants and V0.5") V0.5 ← ·r and the
    FV scaling of spec 2.2 with the same r. f0.5 is forced positive (|new_f|). TL, TS, TY, VY, af, nf,
    sag, yield, FL, PE and SE are never scaled.

    To set f0.5 without scaling anything (dialog "don't scale"), apply only the first Change.

    Raises
    ------
    ScalingError
        For a bad index, a new f0.5 that is not a finite number, a stored f0.5 < 0 (the ratio needs
        both positive), a ratio that is not finite (old f0.5 close to 0), or scaled values that are
        not finite.
    """
    rule = f"f0.5 scaling of fibre type {_fiber_type(db, index).name!r}"
    ft = _fiber_type(db, index)
    old_f = float(ft["f_half_pps"])
    new_f = abs(_real(new_f, "f0.5", rule))
    changes = [Change(index, "f_half_pps", old_f, new_f)]
    if old_f == 0.0 or new_f == 0.0 or new_f == old_f:  # no ratio: r = 0 would divide Tf by 0
        return changes
    if old_f < 0.0:
        raise ScalingError(
            f"{rule} needs the stored f0.5 > 0 (r = new/old must be > 0), got f0.5 = {_fmt(old_f)} pps; "
            "correct it, or change f0.5 without scaling"
        )
    r = _ratio(new_f, old_f, "f0.5 (pps)", rule)
    changes += _time_constant_changes(ft, index, r)
    if scale_v_half_and_fv:
        v = float(ft["v_half_l0_per_s"])
        changes.append(Change(index, "v_half_l0_per_s", v, v * r))
        changes += _fv_changes(ft, index, r)
    return _checked(changes, rule, db.names())


def set_v_half_from_f_half(
    db: FiberTypeDatabase, index: int, pulses_per_l0: float = 12.0, scale_fv: bool = True
) -> list[Change]:
    """Explicit action "set V0.5 = −f0.5/12" (decisions 4, spec 2.4), optionally with FV scaling.

    Raises
    ------
    ScalingError
        For a bad index or ``pulses_per_l0`` that is not a finite number ≠ 0, and as
        :func:`scale_v_half`.
    """
    rule = "V0.5 = −f0.5/pulses"
    ft = _fiber_type(db, index)
    pulses = _real(pulses_per_l0, "pulses per L0", rule)
    if pulses == 0.0:
        raise ScalingError(f"{rule} needs pulses per L0 ≠ 0, got 0")
    target = _real(-float(ft["f_half_pps"]) / pulses, "V0.5", rule)
    if scale_fv:
        return scale_v_half(db, index, target, False)
    return [Change(index, "v_half_l0_per_s", float(ft["v_half_l0_per_s"]), target)]


def check_changes(db: FiberTypeDatabase, changes: Iterable[Change]) -> list[Change]:
    """Check a change list against ``db`` before anything is applied; return it as a list.

    Each change must name an existing fibre type (or a global, ``type_index`` None) and a numeric
    schema key, and its ``new`` must be a finite real number within the schema bounds (spec 1.4,
    :meth:`~vm_studio.model.schema.Param.in_bounds`) - unless it equals the value the key holds at
    that point of the list (a value read from a file may be kept, never introduced).

    Raises
    ------
    ScalingError
        Naming the parameter, the fibre type, the value and the bounds with their reason.
    """
    if isinstance(changes, RefusedChanges):
        raise ScalingError(changes.problem)
    checked = list(changes)
    pending: dict[tuple[int | None, str], Any] = {}
    for c in checked:
        if not isinstance(c, Change):
            raise ScalingError(f"expected scaling Change objects, got {c!r}")
        if c.type_index is None:
            if c.key not in schema.GLOBALS:  # type: ignore[comparison-overlap]  # ParamList.__contains__ takes keys
                raise ScalingError(f"{c.key!r} is not a numeric global parameter")
            where, current = "", db.globals[c.key]
            p = schema.param(c.key, "global")
        else:
            ft = _fiber_type(db, c.type_index)
            if c.key not in schema.FIBER_TYPE_KEYS or schema.param(c.key).kind == "str":
                raise ScalingError(f"{c.key!r} is not a numeric fibre-type parameter")
            where, current = f" of fibre type {ft.name!r}", ft[c.key]
            p = schema.param(c.key)
        current = pending.get((c.type_index, c.key), current)
        new = _real(c.new, f"{p.symbol}{where}", "auto-scaling")
        if p.kind == "int" and new != int(new):
            raise ScalingError(f"auto-scaling: {p.symbol}{where} must be a whole number, got {_fmt(new)}")
        if new != current and not p.in_bounds(new):
            raise ScalingError(
                f"auto-scaling would set {p.symbol}{where} out of bounds: {p.bound_error(new)}"
            )
        pending[(c.type_index, c.key)] = new
    return checked


def apply_changes(db: FiberTypeDatabase, changes: list[Change], use_old: bool = False) -> None:
    """Apply ``changes`` to ``db`` (``use_old=True`` applies the old values in reverse order: undo).

    Forward application checks the whole list first (:func:`check_changes`), so a refused list changes
    nothing.
    """
    if not use_old:
        changes = check_changes(db, changes)
    seq = reversed(changes) if use_old else changes
    for c in seq:
        value = c.old if use_old else c.new
        if c.type_index is None:
            db.set_global(c.key, value)
        else:
            db.set_type_value(c.type_index, c.key, value)


def import_types(
    target: FiberTypeDatabase,
    other: FiberTypeDatabase,
    names: Iterable[str],
    index: int | None = None,
    rescale_fl: bool = False,
) -> list[FiberType]:
    """Copy the named types of ``other`` into ``target`` (spec 2.1 last item, 3.5), with the FL-only ω
    rescale from ``other``'s sarcomere length to ``target``'s when ``rescale_fl``; all or none.

    Raises
    ------
    ValueError
        A name that exists or repeats (see FiberTypeDatabase.import_types), or a rescale outside its
        domain (:class:`ScalingError`) or giving a value outside the bounds. Nothing is inserted then.
    KeyError
        If ``other`` has no such type.
    """
    if not rescale_fl:
        return target.import_types(other, names, index)
    old_um = float(other.globals["sarcomere_length_um"])
    new_um = float(target.globals["sarcomere_length_um"])

    def rescale(ft: FiberType) -> None:
        for key, _old, new in scale_fl_for_import(ft, old_um, new_um):
            p = schema.param(key)
            if not p.in_bounds(new):
                raise ValueError(f"fibre type {ft.name!r}: the FL rescale gives {p.bound_error(new)}")
            ft.values[key] = new

    return target.import_types(other, names, index, prepare=rescale)
