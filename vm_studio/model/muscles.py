"""Muscle database domain object (spec 3, 4.1; BuildMuscles' main and distribute windows).

A :class:`MuscleDatabase` refers to a fibre-type database (a file path relative to the muscle file,
plus the loaded :class:`~vm_studio.model.fibertypes.FiberTypeDatabase`) and holds rows of
:class:`Muscle`. Each muscle has, per fibre type it uses, a :class:`TypeComposition`: the type's
fraction of whole-muscle PCSA, its number of motor units, the unit PCSAs (fractions of the whole
muscle, spec 1.2) and the apportioning method. Derived columns (PCSA, F0, fascicle Lmax) are in
:mod:`vm_studio.model.derived` and are never stored.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vm_studio.model import schema
from vm_studio.model.apportion import MAX_FRACTION, MAX_UNITS_PER_TYPE, METHODS, apportion
from vm_studio.model.events import Event, EventSource
from vm_studio.model.fibertypes import FiberTypeDatabase, coerce

RECRUITMENT_MODES = ("natural", "natural_no_leff", "natural_continuous", "fes")
"""natural = VM 3.1.5 with L_eff (reference, decisions 1); the others are VM 4.0 variants (spec 6)."""
DEFAULT_APPORTION_METHODS = ("default", "geometric", "equal")
MUSCLE_VALUE_KEYS = (*schema.MUSCLE_COLUMNS.keys, "comments")


def composition_key(type_name: str) -> str:
    """Event key of a composition change: ``"composition:<type name>"``."""
    return f"composition:{type_name}"


@dataclass
class TypeComposition:
    """One fibre type's share of a muscle (spec 3.3).

    Attributes
    ----------
    fraction : float
        Fraction of whole-muscle PCSA (x of the "x/n" cell).
    n_units : int
        Number of simulated motor units (n).
    unit_pcsa : list of float
        PCSA of each unit as a fraction of the whole muscle, in recruitment (listed) order.
    method : str
        ``default``, ``geometric``, ``equal`` or ``manual`` (spec 4.1).
    geometric_g : float or None
        Fractional increase g of the geometric method.
    """

    fraction: float = 0.0
    n_units: int = 0
    unit_pcsa: list[float] = field(default_factory=list)
    method: str = "default"
    geometric_g: float | None = None

    def copy(self) -> TypeComposition:
        return TypeComposition(
            self.fraction, self.n_units, list(self.unit_pcsa), self.method, self.geometric_g
        )

    @property
    def unit_sum(self) -> float:
        return math.fsum(self.unit_pcsa)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"fraction": self.fraction, "n_units": self.n_units, "method": self.method}
        if self.geometric_g is not None:
            d["geometric_g"] = self.geometric_g
        d["unit_pcsa"] = list(self.unit_pcsa)
        return d

    def cell_text(self) -> str:
        """The "x/n" text of the muscle sheet's fibre-type cell (spec 3.3)."""
        return format_composition_cell(self.fraction, self.n_units)


@dataclass
class Muscle:
    """One muscle row (spec 3.1). Lengths in cm, mass in g; ``ur`` in activation units (0..1)."""

    name: str = ""
    mass_g: float = 0.0
    l0_cm: float = 0.0
    l0t_cm: float = 0.0
    path_lmax_cm: float = 0.0
    ur: float = 0.8
    composition: dict[str, TypeComposition] = field(default_factory=dict)
    comments: str = ""

    @classmethod
    def blank(cls) -> Muscle:
        """A new empty row (spec 3.1): name "", zero lengths and mass, Ur 0.8, no units."""
        return cls()

    def __getitem__(self, key: str) -> Any:
        if key not in MUSCLE_VALUE_KEYS:
            raise KeyError(f"unknown muscle column {key!r}")
        return getattr(self, key)

    def copy(self) -> Muscle:
        return Muscle(
            self.name,
            self.mass_g,
            self.l0_cm,
            self.l0t_cm,
            self.path_lmax_cm,
            self.ur,
            {k: c.copy() for k, c in self.composition.items()},
            self.comments,
        )

    def total_fraction(self) -> float:
        """Σ of the type fractions (spec 3.4 check 3)."""
        return math.fsum(c.fraction for c in self.composition.values())

    def to_dict(self) -> dict[str, Any]:
        """Plain dict as in the file format (always with ``unit_pcsa``); also the clipboard form."""
        return {
            "name": self.name,
            "mass_g": self.mass_g,
            "l0_cm": self.l0_cm,
            "l0t_cm": self.l0t_cm,
            "path_lmax_cm": self.path_lmax_cm,
            "ur": self.ur,
            "comments": self.comments,
            "composition": {k: c.to_dict() for k, c in self.composition.items()},
        }


def parse_composition_cell(text: str) -> tuple[float, int]:
    """Parse a fibre-type cell "x/n" (spec 3.3).

    Returns
    -------
    (fraction, n_units)

    Raises
    ------
    ValueError
        Not of the form x/n; x outside [0, MAX_FRACTION] or not finite; n negative, not a whole number or
        above MAX_UNITS_PER_TYPE; n = 0 with x ≠ 0. Messages quote at most ``schema.MAX_EXCERPT``
        characters of the text.
    """
    parts = str(text).strip().split("/")
    quoted = schema.excerpt(text)  # messages quote at most a short excerpt of what was typed
    if len(parts) != 2:
        raise ValueError(f"expected 'fraction/number of units' such as 0.6/5, got {quoted}")
    x_text, n_text = (schema.excerpt(part.strip()) for part in parts)
    try:
        x = float(parts[0]) if len(parts[0]) <= schema.MAX_NUMBER_TEXT else math.inf
    except ValueError:
        raise ValueError(f"the PCSA fraction in {quoted} is not a number") from None
    try:
        n_float = float(parts[1]) if len(parts[1]) <= schema.MAX_NUMBER_TEXT else math.inf
    except ValueError:
        raise ValueError(f"the number of units in {quoted} is not a number") from None
    if not math.isfinite(x) or not 0 <= x <= MAX_FRACTION:
        raise ValueError(f"the PCSA fraction must be a finite number in [0, {MAX_FRACTION:g}], got {x_text}")
    if not math.isfinite(n_float) or n_float < 0 or n_float != int(n_float):
        raise ValueError(f"the number of units must be a whole number >= 0, got {n_text}")
    if n_float > MAX_UNITS_PER_TYPE:
        raise ValueError(f"the number of units must be at most {MAX_UNITS_PER_TYPE}, got {n_text}")
    n = int(n_float)
    if n == 0 and x != 0:
        raise ValueError(f"a PCSA fraction of {x:g} needs at least one motor unit")
    return x, n


def format_composition_cell(fraction: float, n_units: int) -> str:
    """The "x/n" text for a cell (12 significant digits, so editing keeps the value)."""
    return f"{fraction:.12g}/{n_units}"


class MuscleDatabase:
    """Rows of muscles plus the muscle-model settings (spec 3.1, 3.5 "Files").

    Attributes
    ----------
    fiber_db_path : str
        Fibre-type database file, relative to the muscle file's folder (POSIX separators).
    fiber_db : FiberTypeDatabase
        The loaded fibre-type database.
    comments : str
        Free text.
    default_apportion : str
        Method for new entries: ``default``, ``geometric`` or ``equal`` (spec 3.3).
    default_geometric_g : float or None
        g used when ``default_apportion`` is geometric.
    recruitment_mode : str
        One of :data:`RECRUITMENT_MODES`.
    muscles : list of Muscle
        Rows; mutate through the methods.
    path : Path or None
    events : EventSource
        ``changed`` events carry ``index`` = row and ``key`` = column key or
        ``"composition:<type name>"``; ``key=None`` means the whole row.
    """

    def __init__(
        self,
        fiber_db: FiberTypeDatabase,
        fiber_db_path: str = "",
        muscles: Iterable[Muscle] | None = None,
        comments: str = "",
        default_apportion: str = "default",
        recruitment_mode: str = "natural",
        path: str | Path | None = None,
        default_geometric_g: float | None = None,
    ) -> None:
        self.fiber_db = fiber_db
        self.fiber_db_path = fiber_db_path
        self.muscles: list[Muscle] = list(muscles or [])
        self.comments = comments
        _check_choice("default apportion method", default_apportion, DEFAULT_APPORTION_METHODS)
        _check_choice("recruitment mode", recruitment_mode, RECRUITMENT_MODES)
        self.default_apportion = default_apportion
        self.default_geometric_g = default_geometric_g
        self.recruitment_mode = recruitment_mode
        self.path: Path | None = None if path is None else Path(path)
        self.events = EventSource()
        self._rename_balance = 0  # renames followed minus renames undone since the last save

    # -- the linked fibre-type database --
    @property
    def fiber_db(self) -> FiberTypeDatabase:
        """The linked fibre-type database. Renaming one of its types renames it in every composition
        (:meth:`follow_type_rename`); undoing the rename restores them exactly."""
        return self._fiber_db

    @fiber_db.setter
    def fiber_db(self, db: FiberTypeDatabase) -> None:
        old = getattr(self, "_fiber_db", None)  # unset at the first assignment, in __init__
        if old is db:
            return
        if old is not None:
            old.remove_rename_follower(self)
        self._fiber_db = db
        # Held weakly by the fibre-type database: copies and undo snapshots that share it are not kept
        # alive by it.
        db.add_rename_follower(self)

    @property
    def unsaved_type_renames(self) -> bool:
        """True while renames in the linked fibre-type database (not this database's own undo history)
        leave the compositions different from the last save; undoing them all clears it again."""
        return self._rename_balance != 0

    @unsaved_type_renames.setter
    def unsaved_type_renames(self, value: bool) -> None:
        self._rename_balance = (self._rename_balance or 1) if value else 0

    def follow_type_rename(self, old_name: str, new_name: str) -> list[int]:
        """Rename ``old_name`` to ``new_name`` in every muscle that uses ``old_name`` and not ``new_name``.

        The composition keeps its place in the muscle's type order (and its object). Returns the rows
        renamed, the token of :meth:`unfollow_type_rename`.
        """
        rows = []
        for row, m in enumerate(self.muscles):
            if old_name in m.composition and new_name not in m.composition:
                m.composition = _renamed_key(m.composition, old_name, new_name)
                rows.append(row)
        if rows:
            self._rename_balance += 1
        for row in rows:
            self.events.emit(Event("changed", index=row, key=None))
        return rows

    def unfollow_type_rename(self, old_name: str, new_name: str, rows: list[int]) -> None:
        """Undo :meth:`follow_type_rename`: exactly the rows it renamed get ``old_name`` back, in place.

        Muscles that used ``new_name`` before the rename (another type's, or one a deleted type left in
        the compositions) keep it.
        """
        undone = []
        for row in rows:
            if row < len(self.muscles):
                m = self.muscles[row]
                if new_name in m.composition and old_name not in m.composition:
                    m.composition = _renamed_key(m.composition, new_name, old_name)
                    undone.append(row)
        if rows:
            self._rename_balance -= 1
        for row in undone:
            self.events.emit(Event("changed", index=row, key=None))

    # -- lookup --
    def muscle_index(self, name: str) -> int:
        """Row of the first muscle called ``name``; KeyError if none."""
        for i, m in enumerate(self.muscles):
            if m.name == name:
                return i
        raise KeyError(f"no muscle named {name!r}")

    def muscle(self, name_or_index: str | int) -> Muscle:
        if isinstance(name_or_index, str):
            return self.muscles[self.muscle_index(name_or_index)]
        return self.muscles[self._check_row(name_or_index)]

    def __len__(self) -> int:
        return len(self.muscles)

    def type_columns(self) -> list[str]:
        """Fibre-type column names in rank order (ties: database order), spec 3.5."""
        return [self.fiber_db.types[i].name for i in self.fiber_db.sorted_by_rank()]

    def used_type_names(self) -> list[str]:
        """Types used by at least one muscle (n > 0 or fraction ≠ 0), in first-use order."""
        used: list[str] = []
        for m in self.muscles:
            for name, c in m.composition.items():
                if (c.n_units > 0 or c.fraction != 0) and name not in used:
                    used.append(name)
        return used

    def _check_row(self, row: int, allow_end: bool = False) -> int:
        n = len(self.muscles) + (1 if allow_end else 0)
        if not isinstance(row, int) or isinstance(row, bool) or not 0 <= row < n:
            raise IndexError(f"muscle row {row!r} out of range 0..{n - 1}")
        return row

    def _rank(self, type_name: str) -> int:
        return int(self.fiber_db.type_by_name(type_name).values["rank"])

    # -- muscle values --
    def set_value(self, row: int, key: str, value: Any) -> None:
        """Set a muscle column (``name``, ``mass_g``, ``l0_cm``, ``l0t_cm``, ``path_lmax_cm``, ``ur``)
        or the muscle's ``comments``."""
        self._check_row(row)
        if key not in MUSCLE_VALUE_KEYS:
            raise KeyError(f"unknown muscle column {key!r}; expected one of {', '.join(MUSCLE_VALUE_KEYS)}")
        if key == "comments":
            if not isinstance(value, str):
                raise ValueError(f"comments must be text, got {value!r}")
            typed: Any = value
        else:
            typed = coerce(key, value, "muscle")
        setattr(self.muscles[row], key, typed)
        self.events.emit(Event("changed", index=row, key=key))

    def _new_method(self) -> tuple[str, float | None]:
        return self.default_apportion, (
            self.default_geometric_g if self.default_apportion == "geometric" else None
        )

    def set_composition(self, row: int, type_name: str, fraction: float, n_units: int) -> None:
        """Set a type's "x/n" cell and re-apportion its units with its method (spec 3.3).

        The re-apportioning overwrites manual edits (manual rescales the kept units by x/Σp).
        Setting 0/0 removes the type from the muscle. A type not yet in the muscle gets the database's
        default method.

        Raises
        ------
        KeyError
            If the fibre-type database has no such type (unless clearing it with 0/0).
        ValueError
            For bad x or n (see :func:`~vm_studio.model.apportion.apportion`).
        """
        self._check_row(row)
        m = self.muscles[row]
        if fraction == 0 and n_units == 0:
            if type_name in m.composition:
                del m.composition[type_name]
                self.events.emit(Event("changed", index=row, key=composition_key(type_name)))
            return
        rank = self._rank(type_name)
        old = m.composition.get(type_name)
        if old is None:
            method, g = self._new_method()
            existing: list[float] = []
        else:
            method, g, existing = old.method, old.geometric_g, old.unit_pcsa
        units = apportion(float(fraction), n_units, rank, method, g, existing)
        m.composition[type_name] = TypeComposition(float(fraction), n_units, units, method, g)
        self.events.emit(Event("changed", index=row, key=composition_key(type_name)))

    def set_unit_pcsa(self, row: int, type_name: str, unit_index: int, value: float) -> None:
        """Edit one unit's PCSA (distribute window, spec 3.3).

        The type's fraction becomes the sum of its units and **every** type of the muscle is marked
        ``manual``. Everything is checked before anything changes.

        Raises
        ------
        KeyError, IndexError
            No such type in the muscle, or no such unit.
        ValueError
            A unit PCSA or resulting type fraction that is not a finite number in
            [0, :data:`~vm_studio.model.apportion.MAX_FRACTION`].
        """
        self._check_row(row)
        m = self.muscles[row]
        if type_name not in m.composition:
            raise KeyError(f"muscle {m.name!r} has no units of fibre type {type_name!r}")
        c = m.composition[type_name]
        if isinstance(unit_index, bool) or not isinstance(unit_index, int) or not 0 <= unit_index < c.n_units:
            raise IndexError(f"unit index {unit_index!r} out of range 0..{c.n_units - 1}")
        value = float(value)
        if not math.isfinite(value) or not 0 <= value <= MAX_FRACTION:
            raise ValueError(f"unit PCSA must be a finite number in [0, {MAX_FRACTION:g}], got {value!r}")
        units = list(c.unit_pcsa)
        units[unit_index] = value
        fraction = math.fsum(units)
        if not fraction <= MAX_FRACTION:
            raise ValueError(
                f"the units of {type_name!r} would sum to {fraction:g}, more than a PCSA fraction of "
                f"{MAX_FRACTION:g}"
            )
        c.unit_pcsa[unit_index] = value
        c.fraction = fraction
        for name, other in m.composition.items():
            other.method = "manual"
            other.geometric_g = None
            self.events.emit(Event("changed", index=row, key=composition_key(name)))

    def redistribute(
        self, row: int, type_names: Iterable[str] | None, method: str, g: float | None = None
    ) -> None:
        """Re-apportion the named types (all of the muscle's types if None) with ``method`` (spec 3.3)."""
        self._check_row(row)
        if method not in METHODS:
            raise ValueError(f"unknown apportion method {method!r}; expected one of {', '.join(METHODS)}")
        m = self.muscles[row]
        names = list(m.composition) if type_names is None else list(type_names)
        new: dict[str, TypeComposition] = {}
        for name in names:
            if name not in m.composition:
                raise KeyError(f"muscle {m.name!r} has no units of fibre type {name!r}")
            c = m.composition[name]
            units = apportion(c.fraction, c.n_units, self._rank(name), method, g, c.unit_pcsa)
            new[name] = TypeComposition(
                c.fraction, c.n_units, units, method, g if method == "geometric" else None
            )
        for name, c in new.items():  # all-or-nothing: errors above leave the muscle untouched
            m.composition[name] = c
            self.events.emit(Event("changed", index=row, key=composition_key(name)))

    # -- rows --
    def insert_muscle(self, index: int, muscle: Muscle) -> None:
        self._check_row(index, allow_end=True)
        if not isinstance(muscle, Muscle):
            raise TypeError(f"expected a Muscle, got {type(muscle).__name__}")
        self.muscles.insert(index, muscle)
        self.events.emit(Event("inserted", index=index))

    def remove_muscle(self, index: int) -> Muscle:
        self._check_row(index)
        m = self.muscles.pop(index)
        self.events.emit(Event("removed", index=index))
        return m

    def move_muscle(self, src: int, dst: int) -> None:
        """Move row ``src`` so that it ends at ``dst`` (inverse: ``move_muscle(dst, src)``)."""
        self._check_row(src)
        self._check_row(dst)
        if src == dst:
            return
        m = self.muscles.pop(src)
        self.muscles.insert(dst, m)
        self.events.emit(Event("moved", index=src, dest=dst))

    def replace_muscle(self, index: int, muscle: Muscle) -> None:
        """Replace a whole row (commands use it to restore snapshots); emits ``changed`` with key None."""
        self._check_row(index)
        self.muscles[index] = muscle
        self.events.emit(Event("changed", index=index, key=None))

    # -- database fields --
    def set_field(self, field_name: str, value: Any) -> None:
        """Set ``comments``, ``default_apportion``, ``default_geometric_g``, ``recruitment_mode`` or
        ``fiber_db_path``; emits ``global_changed`` with that key."""
        if field_name == "default_apportion":
            _check_choice("default apportion method", value, DEFAULT_APPORTION_METHODS)
        elif field_name == "recruitment_mode":
            _check_choice("recruitment mode", value, RECRUITMENT_MODES)
        elif field_name in ("comments", "fiber_db_path"):
            if not isinstance(value, str):
                raise ValueError(f"{field_name} must be text, got {value!r}")
        elif field_name == "default_geometric_g":
            if value is not None and (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not math.isfinite(value)
                or not value > 0
            ):
                raise ValueError(f"geometric g must be a finite number > 0, got {value!r}")
        else:
            raise KeyError(f"unknown muscle-database field {field_name!r}")
        setattr(self, field_name, value)
        self.events.emit(Event("global_changed", key=field_name))

    def retarget(
        self, new_fiber_db: FiberTypeDatabase, new_path: str, mapping: Mapping[str, str] | None = None
    ) -> None:
        """Switch to another fibre-type database (spec 3.5).

        Types used by no muscle are dropped from the compositions; types used but missing from
        ``new_fiber_db`` must be mapped (``mapping[old] = new``) onto types of the new database that no
        muscle uses yet; unit PCSAs, fractions and methods are kept. The type columns of the new
        database are shown in rank order (:meth:`type_columns`).

        Raises
        ------
        ValueError
            If a used type is missing and unmapped, a target is not in the new database, or two types
            would land on the same target. The database is unchanged in that case.
        """
        mapping = dict(mapping or {})
        used = self.used_type_names()
        new_names = set(new_fiber_db.names())
        final: dict[str, str] = {}
        for name in used:
            if name in mapping:
                final[name] = mapping[name]
            elif name in new_names:
                final[name] = name
            else:
                raise ValueError(
                    f"fibre type {name!r} is used by a muscle but is not in the new database; "
                    f"map it onto one of: {', '.join(sorted(new_names - set(used))) or '(no unused types)'}"
                )
        for old, new in final.items():
            if new not in new_names:
                raise ValueError(f"mapping target {new!r} (for {old!r}) is not a type of the new database")
        targets = list(final.values())
        dupes = {t for t in targets if targets.count(t) > 1}
        if dupes:
            raise ValueError(f"several used types would map onto {', '.join(sorted(dupes))}")
        for m in self.muscles:
            m.composition = {
                final[name]: c
                for name, c in m.composition.items()
                if name in final and (c.n_units > 0 or c.fraction != 0)
            }
        self.fiber_db = new_fiber_db
        self.fiber_db_path = new_path
        self.events.emit(Event("reset"))

    def restore(self, snapshot: MuscleDatabase) -> None:
        """Replace the content by ``snapshot``'s (undo of :class:`Retarget`); emits ``reset``."""
        self.fiber_db = snapshot.fiber_db
        self.fiber_db_path = snapshot.fiber_db_path
        self.muscles = [m.copy() for m in snapshot.muscles]
        self.comments = snapshot.comments
        self.default_apportion = snapshot.default_apportion
        self.default_geometric_g = snapshot.default_geometric_g
        self.recruitment_mode = snapshot.recruitment_mode
        self.events.emit(Event("reset"))

    def copy(self, deep_fiber_db: bool = False) -> MuscleDatabase:
        """Copy of the rows and settings; the fibre-type database is shared unless ``deep_fiber_db``."""
        return MuscleDatabase(
            self.fiber_db.copy() if deep_fiber_db else self.fiber_db,
            self.fiber_db_path,
            [m.copy() for m in self.muscles],
            self.comments,
            self.default_apportion,
            self.recruitment_mode,
            self.path,
            self.default_geometric_g,
        )

    def content_equal(self, other: MuscleDatabase) -> bool:
        """Rows and settings equal (fibre-type database compared by content)."""
        return (
            self.muscles == other.muscles
            and self.fiber_db_path == other.fiber_db_path
            and self.comments == other.comments
            and self.default_apportion == other.default_apportion
            and self.default_geometric_g == other.default_geometric_g
            and self.recruitment_mode == other.recruitment_mode
            and self.fiber_db.content_equal(other.fiber_db)
        )

    def __repr__(self) -> str:
        return f"MuscleDatabase(muscles={[m.name for m in self.muscles]}, fiber_db={self.fiber_db_path!r})"


def _renamed_key(
    composition: dict[str, TypeComposition], old_name: str, new_name: str
) -> dict[str, TypeComposition]:
    """``composition`` with key ``old_name`` renamed ``new_name`` at the same position (same objects)."""
    return {(new_name if name == old_name else name): c for name, c in composition.items()}


def _check_choice(what: str, value: Any, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"{what} must be one of {', '.join(choices)}, got {value!r}")
