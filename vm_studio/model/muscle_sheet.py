"""The cells of the muscle sheet and the motor-unit PCSA table, Qt-free (spec 3.1, 3.3; paper Fig. 5).

The sheet has one row per muscle of a :class:`~vm_studio.model.muscles.MuscleDatabase`. Its columns, in
Virtual Muscle's order (:data:`BASE_COLUMNS`): name, mass (g), fascicle L0 (cm), PCSA (cm^2, derived),
F0 (N, derived), tendon L0T (cm), path Lmax (cm), fascicle Lmax (L0, derived), Ur, then one "x/n"
column per fibre type of the linked fibre-type database (:func:`types_in_rank_order`), keyed
:func:`composition_key`. Here is what a cell shows (:func:`format_number`, :func:`composition_text`),
its full value (:func:`raw_value`; derived ones computed by :mod:`vm_studio.model.derived`), its header
(:func:`header_text`), which validation issues colour it (:func:`cell_issues`), and the domain command
an entry becomes (:func:`set_command`, :func:`unit_pcsa_command`; they raise ValueError with a message
for a bad entry and mutate nothing).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from vm_studio.model import commands, derived, schema
from vm_studio.model.fibertypes import FiberTypeDatabase
from vm_studio.model.muscles import (
    MuscleDatabase,
    TypeComposition,
    composition_key,
    format_composition_cell,
    parse_composition_cell,
)
from vm_studio.model.validation import Issue

#: Key prefix of fibre-type composition columns (also used by the domain's "changed" events).
COMPOSITION_PREFIX = composition_key("")

#: Muscle-row columns in Virtual Muscle's order (spec 3.1); derived keys are read-only.
BASE_COLUMNS: tuple[str, ...] = (
    "name",
    "mass_g",
    "l0_cm",
    "pcsa_cm2",
    "f0_n",
    "l0t_cm",
    "path_lmax_cm",
    "fascicle_lmax_l0",
    "ur",
)
DERIVED_KEYS = frozenset({"pcsa_cm2", "f0_n", "fascicle_lmax_l0"})

#: (label, unit) of a base column the schema lacks.
FALLBACK_LABELS = {
    "name": ("Muscle name", ""),
    "mass_g": ("Mass", "g"),
    "l0_cm": ("Fascicle L0", "cm"),
    "pcsa_cm2": ("PCSA", "cm²"),
    "f0_n": ("F0", "N"),
    "l0t_cm": ("Tendon L0T", "cm"),
    "path_lmax_cm": ("Path Lmax", "cm"),
    "fascicle_lmax_l0": ("Fascicle Lmax", "L0"),
    "ur": ("Ur", "activation"),
}


def format_number(value: Any, digits: int = 6) -> str:
    """A number at human precision (``digits`` significant figures); text unchanged."""
    if isinstance(value, bool) or value is None:
        return "" if value is None else str(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if value != value:  # NaN
            return "–"
        return f"{value:.{digits}g}"
    return str(value)


def composition_text(comp: TypeComposition | None) -> str:
    """The "x/n" text of a fibre-type composition (spec 3.3; domain formatting)."""
    if comp is None:
        return "0/0"
    return format_composition_cell(float(comp.fraction), int(comp.n_units))


def composition_edit_text(comp: TypeComposition | None) -> str:
    """The "x/n" text for editing and copying (the domain keeps 12 significant digits)."""
    return composition_text(comp)


def parse_composition(text: str) -> tuple[float, int]:
    """Parse an "x/n" cell with the domain parser (spec 3.3); raises ValueError with a message."""
    fraction, n_units = parse_composition_cell(str(text))
    return float(fraction), int(n_units)


def method_text(comp: TypeComposition | None) -> str:
    """The apportioning method of a composition as the PCSA table shows it ("" without units;
    ``"<g>-geometric"`` for geometric sizes with a known g)."""
    if comp is None or int(comp.n_units) == 0:
        return ""
    method = str(comp.method)
    if method == "geometric" and comp.geometric_g is not None:
        return f"{format_number(float(comp.geometric_g), 4)}-geometric"
    return method


def types_in_rank_order(fiber_db: FiberTypeDatabase) -> list[str]:
    """Named fibre types of ``fiber_db`` in recruitment-rank order (ties: database order; spec 3.5)."""
    names = [str(fiber_db.types[i]["name"]) for i in fiber_db.sorted_by_rank()]
    return [n for n in names if n.strip()]


def schema_param(key: str) -> schema.Param | None:
    """The schema row of a muscle-sheet column (muscle or derived group), or None."""
    group = "derived" if key in DERIVED_KEYS else "muscle"
    try:
        return schema.param(key, group)
    except KeyError:
        return None


def column_label(key: str) -> tuple[str, str]:
    """(label, unit) of a base column, from the schema (fallback labels if it lacks the key)."""
    param = schema_param(key)
    fallback = FALLBACK_LABELS.get(key, (key, ""))
    if param is None:
        return fallback
    return param.symbol or fallback[0], param.unit or fallback[1]


def header_text(key: str) -> str:
    """One-line header of column ``key``: "label (unit)", or "<type>: fraction/units"."""
    if key.startswith(COMPOSITION_PREFIX):
        return f"{key[len(COMPOSITION_PREFIX) :]}: fraction/units"
    label, unit = column_label(key)
    return f"{label} ({unit})" if unit else label


def raw_value(db: MuscleDatabase, row: int, key: str) -> Any:
    """The full-precision value of cell (``row``, ``key``): derived ones computed by
    :mod:`vm_studio.model.derived` (may raise ZeroDivisionError, ValueError, ArithmeticError), a
    composition column's :class:`TypeComposition` (None when the muscle lacks the type)."""
    m = db.muscles[row]
    fdb = db.fiber_db
    if key == "pcsa_cm2":
        return derived.pcsa_cm2(m)
    if key == "f0_n":
        return derived.f0_n(m, fdb)
    if key == "fascicle_lmax_l0":
        return derived.fascicle_lmax_l0(m, fdb)
    if key.startswith(COMPOSITION_PREFIX):
        return m.composition.get(key[len(COMPOSITION_PREFIX) :])
    return getattr(m, key)


@dataclass(frozen=True)
class CellIssue:
    """The validation issues of one cell: the worst severity and the messages, one a line."""

    severity: str
    message: str


def cell_issues(
    issues: Iterable[Issue], db: MuscleDatabase | None, type_names: Iterable[str]
) -> dict[tuple[int, str], CellIssue]:
    """The cells (row, column key) that ``issues`` (``validate_muscle_db``'s, spec 3.4) colour.

    An issue's location names the row (or muscle), the field and, for compositions, the fibre type; a
    composition issue without a type (fractions not summing to 1) marks every type column of
    ``type_names``. Several issues of one cell join their messages; an error among them makes the cell
    an error. Issues naming no row (or an unknown muscle) mark nothing.
    """
    names = list(type_names)
    cells: dict[tuple[int, str], CellIssue] = {}
    for issue in issues:
        loc = issue.location
        row = loc.get("row")
        if row is None and loc.get("muscle") is not None and db is not None:
            try:
                row = db.muscle_index(str(loc["muscle"]))
            except KeyError:
                row = None
        if row is None:
            continue
        if loc.get("type"):
            keys = [composition_key(str(loc["type"]))]
        elif loc.get("field") == "composition":
            keys = [composition_key(t) for t in names]
        else:
            keys = [str(loc.get("field") or "name")]
        for key in keys:
            old = cells.get((int(row), key))
            if old is None:
                cells[(int(row), key)] = CellIssue(issue.severity, issue.message)
            else:
                severity = "error" if "error" in (old.severity, issue.severity) else old.severity
                cells[(int(row), key)] = CellIssue(severity, old.message + "\n" + issue.message)
    return cells


def set_command(db: MuscleDatabase, row: int, key: str, text: Any) -> commands.Command:
    """The domain command entering ``text`` into cell (``row``, ``key``) of the muscle sheet, not yet
    applied; raises ValueError naming the problem (derived cell, bad number or "x/n", a name another
    muscle has)."""
    if key in DERIVED_KEYS:
        raise ValueError(f"{header_text(key)} is derived and read-only")
    if key.startswith(COMPOSITION_PREFIX):
        type_name = key[len(COMPOSITION_PREFIX) :]
        fraction, n_units = parse_composition(str(text))
        return commands.SetComposition(db, row, type_name, fraction, n_units)
    value = schema.parse_value(key, text, "muscle")
    if key == "name":
        value = str(value).strip()
        for i, other in enumerate(db.muscles):
            if i != row and other.name == value:
                raise ValueError(
                    f"a muscle named {value!r} exists already (row {i + 1}); names must be unique"
                )
    return commands.SetMuscleValue(db, row, key, value)


def unit_pcsa_command(
    db: MuscleDatabase, row: int, type_name: str, unit_index: int, text: Any
) -> commands.Command:
    """The domain command setting the PCSA fraction of unit ``unit_index`` of ``type_name`` in muscle
    ``row`` to ``text`` (a finite number >= 0), not yet applied; raises ValueError otherwise."""
    try:
        number = float(str(text).strip())
    except ValueError:
        raise ValueError(
            f"a unit PCSA must be a number (fraction of the muscle PCSA), got {text!r}"
        ) from None
    if not math.isfinite(number) or number < 0:
        raise ValueError(f"a unit PCSA must be a finite number >= 0, got {text!r}")
    return commands.SetUnitPcsa(db, row, type_name, unit_index, number)


__all__ = [
    "BASE_COLUMNS",
    "COMPOSITION_PREFIX",
    "DERIVED_KEYS",
    "FALLBACK_LABELS",
    "CellIssue",
    "cell_issues",
    "column_label",
    "composition_edit_text",
    "composition_key",
    "composition_text",
    "format_number",
    "header_text",
    "method_text",
    "parse_composition",
    "raw_value",
    "schema_param",
    "set_command",
    "types_in_rank_order",
    "unit_pcsa_command",
]
