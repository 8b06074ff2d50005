"""Parameters a study varies, by name, and how a value is applied to a muscle database (docs/studies.md).

Names:

- ``muscle.<column>``: a muscle column of the schema (``mass_g``, ``l0_cm``, ``l0t_cm``, ``path_lmax_cm``,
  ``ur``), set in every muscle of the study;
- ``composition.<type>.fraction`` / ``composition.<type>.n_units``: a fibre type's PCSA fraction or unit
  count in every muscle of the study; the units are re-apportioned with the type's method (spec 4.1);
  ``balance: <other type>`` gives that type 1 - the other fractions;
- ``fiber_type.<type>.<key>``: a fibre-type first-level value or coefficient (V0.5 follows Vmax, cV0, cV1
  as on load, spec 2.5);
- ``globals.<key>``: a global parameter of the fibre-type database;
- ``recruitment_mode``: the muscle database's recruitment mode (values only);
- ``inputs.<signal>.<parameter>``: a numeric parameter of an input shape.

A value is mapped from the unit interval (random, Latin hypercube, Sobol, Saltelli and Morris designs)
uniformly between ``lower`` and ``upper`` (``scale: log``: uniformly in the logarithm), onto the integers
``lower..upper`` for whole-number parameters, or onto one of ``values`` in equal parts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from vm_studio.model import schema
from vm_studio.model.muscles import RECRUITMENT_MODES, MuscleDatabase

__all__ = ["FIBER_TYPE_KEYS", "MUSCLE_KEYS", "VariedParameter", "apply_values"]

#: Muscle columns a study can vary.
MUSCLE_KEYS = tuple(k for k in schema.MUSCLE_COLUMNS.keys if k != "name")
#: Fibre-type keys a study can vary (text keys and V0.5, which follows Vmax/cV0/cV1, excluded).
FIBER_TYPE_KEYS = tuple(
    p.key
    for p in (*schema.FIRST_LEVEL, *schema.COEFFICIENTS)
    if p.kind != "str" and p.key != "v_half_l0_per_s"
)
#: Coefficients whose change recomputes V0.5 = Vmax / (cV0 + cV1 + 2) (spec 2.5).
_V_HALF_SOURCES = ("vmax_l0_per_s", "cv0", "cv1")


@dataclass(frozen=True)
class VariedParameter:
    """One varied parameter of a study.

    Attributes
    ----------
    name : str
        As written in the study file (also the summary column).
    target : tuple of str
        The parsed name: ("muscle", key), ("composition", type, "fraction" | "n_units"),
        ("fiber_type", type, key), ("globals", key), ("recruitment_mode",), ("inputs", signal, key).
    kind : {"float", "int", "str"}
    values : tuple or None
        Discrete values (grid, list and the unit-interval mapping use them when given).
    lower, upper : float or None
        Continuous range (inclusive).
    n : int or None
        Grid points between lower and upper.
    scale : {"linear", "log"}
    relative : bool
        Values multiply the database's value instead of replacing it (muscle columns, fibre-type and
        global keys).
    balance : str or None
        For a composition fraction: the fibre type that takes 1 - the muscle's other fractions.
    """

    name: str
    target: tuple[str, ...]
    kind: str = "float"
    values: tuple | None = None
    lower: float | None = None
    upper: float | None = None
    n: int | None = None
    scale: str = "linear"
    relative: bool = False
    balance: str | None = None

    @property
    def continuous(self) -> bool:
        return self.values is None

    def from_unit(self, u: float) -> Any:
        """The value at ``u`` in [0, 1] of the unit interval (see the module docstring)."""
        u = min(max(float(u), 0.0), 1.0)
        if self.values is not None:
            k = len(self.values)
            return self.values[min(k - 1, math.floor(u * k))]
        assert self.lower is not None and self.upper is not None
        lo, hi = self.lower, self.upper
        if self.kind == "int":
            return int(min(hi, math.floor(lo + u * (hi - lo + 1))))
        if self.scale == "log":
            return float(math.exp(math.log(lo) + u * (math.log(hi) - math.log(lo))))
        return float(lo + u * (hi - lo))

    def grid_values(self) -> tuple:
        """The values of a full-grid design: ``values``, or ``n`` points from lower to upper
        (geometric with ``scale: log``; whole numbers rounded, repeated ones dropped)."""
        if self.values is not None:
            return self.values
        assert self.lower is not None and self.upper is not None and self.n is not None
        if self.scale == "log":
            points = np.geomspace(self.lower, self.upper, self.n)
        else:
            points = np.linspace(self.lower, self.upper, self.n)
        if self.kind == "int":
            return tuple(dict.fromkeys(round(x) for x in points))
        return tuple(float(x) for x in points)


def _base_value(current: float, parameter: VariedParameter, value: Any) -> Any:
    return current * value if parameter.relative else value


def apply_values(db: MuscleDatabase, rows: list[int], parameters, values) -> dict[str, dict[str, float]]:
    """Apply one variant's ``values`` (one per parameter) to ``db`` (a private copy) for the muscle rows
    ``rows``; returns the input-shape overrides {signal: {parameter: value}}.

    Raises
    ------
    ValueError, KeyError
        When a value cannot be applied (a bad composition, a type the muscle does not use...): the
        variant is invalid, with this message.
    """
    overrides: dict[str, dict[str, float]] = {}
    fiber_db = db.fiber_db
    composition: dict[str, dict[str, Any]] = {}
    balances: list[tuple[VariedParameter, str]] = []
    for parameter, value in zip(parameters, values, strict=True):
        head = parameter.target[0]
        if head == "inputs":
            overrides.setdefault(parameter.target[1], {})[parameter.target[2]] = float(value)
        elif head == "recruitment_mode":
            if value not in RECRUITMENT_MODES:
                raise ValueError(
                    f"recruitment_mode must be one of {', '.join(RECRUITMENT_MODES)}, got {value!r}"
                )
            db.set_field("recruitment_mode", value)
        elif head == "globals":
            key = parameter.target[1]
            fiber_db.set_global(key, _base_value(float(fiber_db.globals[key]), parameter, value))
        elif head == "fiber_type":
            _, type_name, key = parameter.target
            index = fiber_db.type_index(type_name)
            current = fiber_db.types[index].values[key]
            fiber_db.set_type_value(index, key, _base_value(float(current), parameter, value))
            if key in _V_HALF_SOURCES:
                fiber_db.recompute_v_half(index)
        elif head == "muscle":
            key = parameter.target[1]
            for row in rows:
                db.set_value(row, key, _base_value(float(getattr(db.muscles[row], key)), parameter, value))
        elif head == "composition":
            _, type_name, key = parameter.target
            composition.setdefault(type_name, {})[key] = value
            if parameter.balance:
                balances.append((parameter, parameter.balance))
    for row in rows:
        muscle = db.muscles[row]
        for type_name, change in composition.items():
            old = muscle.composition.get(type_name)
            fraction = float(change.get("fraction", old.fraction if old else 0.0))
            n_units = int(change.get("n_units", old.n_units if old else 0))
            if old is None and n_units == 0 and fraction != 0.0:
                raise ValueError(
                    f"muscle {muscle.name!r} has no units of fibre type {type_name!r}: vary "
                    f"composition.{type_name}.n_units too"
                )
            db.set_composition(row, type_name, fraction, n_units)
        for parameter, other in balances:
            rest = math.fsum(c.fraction for name, c in muscle.composition.items() if name != other)
            fraction = 1.0 - rest
            if fraction < 0.0:
                raise ValueError(
                    f"{parameter.name}: the fractions of muscle {muscle.name!r} other than {other!r} sum to "
                    f"{rest:.6g}, so {other!r} would get {fraction:.6g} (below 0)"
                )
            old = muscle.composition.get(other)
            if old is None:
                raise ValueError(
                    f"{parameter.name}: muscle {muscle.name!r} has no units of fibre type {other!r}"
                )
            if fraction == 0.0:
                db.set_composition(row, other, 0.0, 0)
            else:
                db.set_composition(row, other, fraction, old.n_units)
    return overrides
