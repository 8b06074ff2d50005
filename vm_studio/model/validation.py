"""Validation as data (spec 3.4, 7.11, 7.14 and the fibre-type rules of 2.5; STYLE.md habit 4).

``validate_*`` never raise on a loaded database; they return :class:`Issue` s with the fixes Virtual
Muscle offers (rescale / accept / recompute), each fix producing an undoable command.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from vm_studio.model import commands, derived, schema
from vm_studio.model.fibertypes import FiberTypeDatabase
from vm_studio.model.muscles import Muscle, MuscleDatabase

UNIT_SUM_TOLERANCE = 0.01
"""Σ unit PCSA must be within ±1 % of the type fraction (spec 3.4 check 2)."""
TOTAL_FRACTION_RANGE = (0.99, 1.01)
"""Σ type fractions of a muscle must lie in [0.99, 1.01] (spec 3.4 check 3)."""
V_HALF_RTOL = 1e-9


@dataclass(frozen=True)
class Fix:
    """A one-click fix: ``make_command()`` returns the undoable command that applies it."""

    label: str
    make_command: Callable[[], commands.Command]


@dataclass(frozen=True)
class Issue:
    """One problem found by validation.

    Attributes
    ----------
    severity : str
        ``error`` (blocks block creation / export) or ``warning``.
    location : dict
        E.g. ``{"type": "S", "index": 1, "field": "ts_ms"}`` or ``{"muscle": "biceps", "row": 0,
        "type": "S", "field": "composition"}``; ``field`` is a schema key where there is one.
    message : str
    fixes : list of Fix
    """

    severity: str
    location: dict[str, Any]
    message: str
    fixes: list[Fix] = field(default_factory=list)


def _bound_issue(p: schema.Param, value: float, location: dict[str, Any], what: str) -> Issue | None:
    """An error outside the schema bounds, a warning outside the physiological range, else None."""
    if not p.in_bounds(value):
        return Issue("error", {**location, "field": p.key}, f"{what}: {p.bound_error(value)}")
    if not p.in_typical(value):
        return Issue("warning", {**location, "field": p.key}, f"{what}: {p.typical_warning(value)}")
    return None


def validate_fiber_db(db: FiberTypeDatabase) -> list[Issue]:
    """Check a fibre-type database (spec 2.5, 3.4 item 6, 7.11).

    Errors: SL <= 0, specific tension <= 0, other global bounds; duplicate or (non-trailing) empty names;
    schema bounds of named types; cV0 + cV1 = −2; TS <= 0 with aS1 ≠ aS2; TY <= 0 with cY ≠ 0;
    fmin >= fmax. Warnings: V0.5 differing from Vmax/(cV0+cV1+2) (fix: recompute), loader notes.
    """
    issues: list[Issue] = []
    for p in schema.GLOBALS:
        issue = _bound_issue(p, float(db.globals[p.key]), {"global": p.key}, "Global parameter")
        if issue:
            issues.append(issue)
    last_named = max((i for i, ft in enumerate(db.types) if not ft.is_blank), default=-1)
    seen: dict[str, int] = {}
    for i, ft in enumerate(db.types):
        loc = {"type": ft.name, "index": i}
        if ft.is_blank:
            if i < last_named:
                issues.append(
                    Issue(
                        "error",
                        {**loc, "field": "name"},
                        f"column {i + 1} is empty; only trailing empty columns are allowed",
                        [Fix("Delete the empty column", lambda i=i: commands.RemoveType(db, i))],  # type: ignore[misc]  # mypy infers no lambda with a default
                    )
                )
            continue
        what = f"fibre type {ft.name or f'column {i + 1}'}"
        if not ft.name.strip():
            issues.append(Issue("error", {**loc, "field": "name"}, f"column {i + 1} has no name"))
        elif ft.name in seen:
            issues.append(
                Issue(
                    "error",
                    {**loc, "field": "name"},
                    f"fibre-type name {ft.name!r} is used by columns {seen[ft.name] + 1} and {i + 1}",
                )
            )
        else:
            seen[ft.name] = i
        for p in (*schema.FIRST_LEVEL, *schema.COEFFICIENTS):
            if p.kind == "str" or p.key == "v_half_l0_per_s":
                continue
            issue = _bound_issue(p, float(ft[p.key]), loc, what)
            if issue:
                issues.append(issue)
        if float(ft["fmin_f05"]) >= float(ft["fmax_f05"]):
            issues.append(
                Issue(
                    "error",
                    {**loc, "field": "fmin_f05"},
                    f"{what}: fmin ({ft['fmin_f05']:g}) must be below fmax ({ft['fmax_f05']:g})",
                )
            )
        if float(ft["as1"]) != float(ft["as2"]) and float(ft["ts_ms"]) <= 0:
            issues.append(
                Issue(
                    "error", {**loc, "field": "ts_ms"}, f"{what}: sag is on (aS1 ≠ aS2) so TS must be > 0 ms"
                )
            )
        if float(ft["cy"]) != 0 and float(ft["ty_ms"]) <= 0:
            issues.append(
                Issue(
                    "error", {**loc, "field": "ty_ms"}, f"{what}: yield is on (cY ≠ 0) so TY must be > 0 ms"
                )
            )
        if float(ft["cy"]) != 0 and float(ft["vy_l0_per_s"]) <= 0:
            issues.append(
                Issue(
                    "error",
                    {**loc, "field": "vy_l0_per_s"},
                    f"{what}: yield is on (cY ≠ 0) so VY must be > 0 L0/s",
                )
            )
        recomputed = ft.recomputed_v_half()
        if recomputed is None:
            issues.append(
                Issue(
                    "error",
                    {**loc, "field": "cv0"},
                    f"{what}: cV0 + cV1 = −2 leaves V0.5 undefined",
                )
            )
        elif not math.isclose(float(ft["v_half_l0_per_s"]), recomputed, rel_tol=V_HALF_RTOL):
            issues.append(
                Issue(
                    "warning",
                    {**loc, "field": "v_half_l0_per_s"},
                    f"{what}: V0.5 is {ft['v_half_l0_per_s']:g} L0/s "
                    f"but Vmax/(cV0+cV1+2) = {recomputed:.6g} L0/s",
                    [Fix("Recompute V0.5 from Vmax, cV0, cV1", lambda i=i: commands.RecomputeVHalf(db, i))],  # type: ignore[misc]  # mypy infers no lambda with a default
                )
            )
        if float(ft["rank"]) == 0:
            issues.append(Issue("warning", {**loc, "field": "rank"}, f"{what}: recruitment rank is 0"))
    for note in db.load_notes:
        issues.append(Issue("warning", {"field": "v_half_l0_per_s"}, f"on load: {note}"))
    return issues


def _rescaled_units(m: Muscle, type_name: str) -> Muscle:
    new = m.copy()
    c = new.composition[type_name]
    s = c.unit_sum
    c.unit_pcsa = [p * c.fraction / s for p in c.unit_pcsa]
    return new


def _accepted_units(m: Muscle, type_name: str) -> Muscle:
    new = m.copy()
    c = new.composition[type_name]
    c.fraction = c.unit_sum
    return new


def _rescaled_fractions(m: Muscle) -> Muscle:
    new = m.copy()
    total = new.total_fraction()
    for c in new.composition.values():
        c.fraction /= total
        c.unit_pcsa = [p / total for p in c.unit_pcsa]
    return new


def _without_type(m: Muscle, type_name: str) -> Muscle:
    new = m.copy()
    del new.composition[type_name]
    return new


def validate_muscle(db: MuscleDatabase, row: int) -> list[Issue]:
    """Check one muscle row (spec 3.4 items 2-6, 7.14)."""
    m = db.muscles[row]
    issues: list[Issue] = []
    label = m.name or f"row {row + 1}"
    loc = {"muscle": m.name, "row": row}

    def replace(new: Muscle, text: str) -> Callable[[], commands.Command]:
        return lambda: commands.ReplaceMuscle(db, row, new, text)

    for p in schema.MUSCLE_COLUMNS:
        if p.kind == "str":
            continue
        issue = _bound_issue(p, float(getattr(m, p.key)), loc, f"muscle {label}")
        if issue is None:
            continue
        if p.key == "ur" and issue.severity == "error":
            issue = Issue(
                issue.severity,
                issue.location,
                issue.message,
                [Fix("Set Ur to 0.8", lambda: commands.SetMuscleValue(db, row, "ur", 0.8))],
            )
        issues.append(issue)
    if m.l0_cm > 0:
        lmax = derived.fascicle_lmax_l0(m, db.fiber_db)
        p_lmax = schema.DERIVED_COLUMNS.get("fascicle_lmax_l0")
        if not math.isfinite(lmax):
            issues.append(
                Issue(
                    "error",
                    {**loc, "field": "fascicle_lmax_l0"},
                    f"muscle {label}: fascicle Lmax cannot be computed (check the FPE1 and FSE globals "
                    "and L0)",
                )
            )
        elif not p_lmax.in_bounds(lmax):
            issues.append(
                Issue(
                    "error",
                    {**loc, "field": "fascicle_lmax_l0"},
                    f"muscle {label}: {p_lmax.bound_error(lmax)}"
                    + ("; the path Lmax is too short for the tendon" if lmax <= 0 else ""),
                )
            )
        elif not p_lmax.in_typical(lmax):
            issues.append(
                Issue(
                    "warning",
                    {**loc, "field": "fascicle_lmax_l0"},
                    f"muscle {label}: {p_lmax.typical_warning(lmax)}; check path Lmax, L0T and L0",
                )
            )
    for type_name, c in m.composition.items():
        tloc = {**loc, "type": type_name, "field": "composition"}
        if not db.fiber_db.has_type(type_name):
            issues.append(
                Issue(
                    "error",
                    tloc,
                    f"muscle {label} uses fibre type {type_name!r}, which is not in the fibre-type database",
                    [
                        Fix(
                            f"Remove {type_name} from {label}",
                            replace(_without_type(m, type_name), f"Remove {type_name}"),
                        )
                    ],
                )
            )
            continue
        s = c.unit_sum
        if c.n_units > 0 and abs(s - c.fraction) > UNIT_SUM_TOLERANCE * c.fraction:
            fixes = [
                Fix(
                    "Accept: set the type fraction to the unit sum",
                    replace(_accepted_units(m, type_name), "Accept unit PCSAs"),
                )
            ]
            if s > 0:
                fixes.insert(
                    0,
                    Fix(
                        "Rescale the units keeping their ratios",
                        replace(_rescaled_units(m, type_name), "Rescale unit PCSAs"),
                    ),
                )
            issues.append(
                Issue(
                    "warning",
                    tloc,
                    f"muscle {label}, type {type_name}: unit PCSAs sum to {s:.6g}, not the type fraction "
                    f"{c.fraction:.6g} (±1 %)",
                    fixes,
                )
            )
        zero = [j + 1 for j, p in enumerate(c.unit_pcsa) if p == 0]
        if zero:
            issues.append(
                Issue(
                    "warning",
                    {**tloc, "units": zero},
                    f"muscle {label}, type {type_name}: motor unit(s) {zero} have PCSA 0",
                )
            )
    used = [c for c in m.composition.values()]
    if used:
        total = m.total_fraction()
        lo, hi = TOTAL_FRACTION_RANGE
        if not lo <= total <= hi:
            fixes = [Fix("Accept as is", lambda: commands.Macro("Accept fractions", []))]
            if total > 0:
                fixes.insert(
                    0,
                    Fix(
                        "Rescale all fractions and unit PCSAs by 1/total",
                        replace(_rescaled_fractions(m), "Rescale fractions"),
                    ),
                )
            issues.append(
                Issue(
                    "warning",
                    {**loc, "field": "composition"},
                    f"muscle {label}: fibre-type fractions sum to {total:.6g}, not 1 (0.99-1.01)",
                    fixes,
                )
            )
    else:
        issues.append(
            Issue(
                "error",
                {**loc, "field": "composition"},
                f"muscle {label} has no motor units of any fibre type",
            )
        )
    return issues


def validate_muscle_db_names(db: MuscleDatabase) -> list[Issue]:
    """Every muscle needs a name, unique in the database (spec 3.4)."""
    issues: list[Issue] = []
    seen: dict[str, int] = {}
    for row, m in enumerate(db.muscles):
        loc = {"muscle": m.name, "row": row, "field": "name"}
        if not m.name.strip():
            issues.append(Issue("error", loc, f"row {row + 1} has no muscle name"))
        elif m.name in seen:
            issues.append(
                Issue(
                    "error", loc, f"muscle name {m.name!r} is used by rows {seen[m.name] + 1} and {row + 1}"
                )
            )
        else:
            seen[m.name] = row
    return issues


def validate_muscle_db(db: MuscleDatabase) -> list[Issue]:
    """Check a muscle database (spec 3.4, 7.14): unique non-empty names, then every row."""
    issues = validate_muscle_db_names(db)
    for row in range(len(db.muscles)):
        issues += validate_muscle(db, row)
    return issues


def errors(issues: list[Issue]) -> list[Issue]:
    """Only the errors."""
    return [i for i in issues if i.severity == "error"]


class InvalidModelError(ValueError):
    """A database (or the part of it a simulation needs) has validation errors; nothing was run.

    ``issues`` holds the errors; the message lists them in one line, as ``vm-studio check`` words them.
    """

    def __init__(self, what: str, issues: list[Issue]) -> None:
        self.issues = issues
        n = len(issues)
        listed = "; ".join(i.message for i in issues[:MAX_LISTED_ERRORS])
        more = f"; and {n - MAX_LISTED_ERRORS} more" if n > MAX_LISTED_ERRORS else ""
        text = f"{what}: {n} validation error{'s' if n != 1 else ''} ('vm-studio check' lists them): "
        super().__init__(" ".join((text + listed + more).split()))


MAX_LISTED_ERRORS = 5
"""An :class:`InvalidModelError` message quotes at most this many errors."""


def fiber_errors_for(db: FiberTypeDatabase, type_names: list[str] | None = None) -> list[Issue]:
    """The errors of ``db`` a simulation of the named types needs fixed: globals, and those types
    (every type when ``type_names`` is None)."""
    found = errors(validate_fiber_db(db))
    if type_names is None:
        return found
    wanted = set(type_names)
    return [i for i in found if "global" in i.location or i.location.get("type") in wanted]


def muscle_errors_for(db: MuscleDatabase, row: int) -> list[Issue]:
    """The errors that stop muscle ``row`` of ``db`` from being simulated: its row, its name's
    uniqueness, the globals and the fibre types it uses (spec 3.4)."""
    m = db.muscles[row]
    found = errors(validate_muscle(db, row))
    found += [i for i in errors(validate_muscle_db_names(db)) if i.location.get("muscle") == m.name]
    return fiber_errors_for(db.fiber_db, list(m.composition)) + found


def require_valid(db: FiberTypeDatabase | MuscleDatabase, what: str) -> None:
    """Raise :class:`InvalidModelError` when ``vm-studio check`` would report an error for ``db``."""
    if isinstance(db, MuscleDatabase):
        found = errors(validate_fiber_db(db.fiber_db) + validate_muscle_db(db))
    else:
        found = errors(validate_fiber_db(db))
    if found:
        raise InvalidModelError(what, found)
