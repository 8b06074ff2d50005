"""Fibre-type database domain object (spec 1.1-1.4, 2.5; BuildFiberTypes' two windows).

A :class:`FiberTypeDatabase` holds the global parameters (sarcomere length, specific tension,
viscosity, FPE1/FPE2/FSE coefficients, comments) and an ordered list of :class:`FiberType` columns.
Mutate through the database's methods (or, from an editor, through :mod:`vm_studio.model.commands`)
so that every change emits an :class:`~vm_studio.model.events.Event`.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from vm_studio.model import schema
from vm_studio.model.events import Event, EventSource

Value = float | int | str


def coerce(key: str, value: Any, group: str | None = None) -> Value:
    """Convert ``value`` to the schema kind of ``key`` without checking bounds.

    Bounds are the business of validation (spec 3.4, 7.14): out-of-range values may be held so that a
    file with problems still opens. Non-finite numbers and wrong types are refused.

    Raises
    ------
    ValueError
        For an unknown key, a wrong type or a non-finite number.
    """
    p = schema.param(key, group)
    if p.kind == "str":
        if not isinstance(value, str):
            raise ValueError(f"{p.symbol} must be text, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, int | float):
        try:
            if isinstance(value, (bool, str)):
                raise TypeError
            value = float(value)  # numpy scalars
        except (TypeError, ValueError):
            raise ValueError(f"{p.symbol} must be a number, got {value!r}") from None
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{p.symbol} must be a finite number, got {value!r}")
    if p.kind == "int":
        if number != int(number):
            raise ValueError(f"{p.symbol} must be a whole number, got {value!r}")
        return int(number)
    return number


def v_half_from_fv(vmax_l0_per_s: float, cv0: float, cv1: float) -> float | None:
    """V0.5 implied by the shortening FV coefficients: Vmax / (cV0 + cV1 + 2) (spec 2.5).

    This is the velocity at which FV = 0.5 at L = 1 (spec 1.1.5). Returns None when the denominator
    is 0 or the quotient is not a finite number (no such velocity).
    """
    denominator = cv0 + cv1 + 2.0
    if denominator == 0.0:
        return None
    v_half = vmax_l0_per_s / denominator
    return v_half if math.isfinite(v_half) else None


class FiberType:
    """One fibre-type column: every first-level key and every coefficient of spec 1 (schema keys).

    Parameters
    ----------
    values : mapping, optional
        Values by schema key; missing keys take the blank-column values of spec 1.4 (name "",
        rank 0, V0.5 0, f0.5 0, fmin 0.5, fmax 2, all coefficients 0).
    """

    __slots__ = ("values",)

    def __init__(self, values: Mapping[str, Any] | None = None) -> None:
        self.values: dict[str, Value] = dict(_BLANK)
        for key, value in (values or {}).items():
            if key not in _BLANK:
                raise ValueError(f"unknown fibre-type key {key!r}")
            self.values[key] = coerce(key, value)

    # -- construction --
    @classmethod
    def blank(cls) -> FiberType:
        """An empty column (spec 1.4)."""
        return cls()

    @classmethod
    def new_default(cls, name: str) -> FiberType:
        """A usable new type: the human "S" of erratum Table 1 (spec 1.3), f0.5 12 pps, rank 2."""
        values: dict[str, Value] = {p.key: p.default for p in schema.COEFFICIENTS}
        values.update(name=name, rank=2, f_half_pps=12.0, fmin_f05=0.5, fmax_f05=2.0, comments="")
        ft = cls(values)
        v = ft.recomputed_v_half()
        ft.values["v_half_l0_per_s"] = v if v is not None else 0.0
        return ft

    # -- access --
    def __getitem__(self, key: str) -> Value:
        return self.values[key]

    def __setitem__(self, key: str, value: Any) -> None:
        """Set without events (for building objects that are not in a database yet)."""
        if key not in _BLANK:
            raise KeyError(f"unknown fibre-type key {key!r}")
        self.values[key] = coerce(key, value)

    @property
    def name(self) -> str:
        return str(self.values["name"])

    @property
    def is_blank(self) -> bool:
        """True for an empty column: no name and every number 0 (fmin/fmax at their defaults)."""
        return self == FiberType.blank()

    def recomputed_v_half(self) -> float | None:
        """V0.5 from Vmax, cV0, cV1 (spec 2.5), or None when cV0 + cV1 = -2."""
        return v_half_from_fv(
            float(self.values["vmax_l0_per_s"]), float(self.values["cv0"]), float(self.values["cv1"])
        )

    def copy(self) -> FiberType:
        return FiberType(self.values)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, FiberType) and self.values == other.values

    def __repr__(self) -> str:
        return f"FiberType(name={self.name!r}, rank={self.values['rank']})"

    # -- plain data (file entry form, also the clipboard form) --
    def to_dict(self) -> dict[str, Any]:
        """Nested plain dict as in the file format: first-level keys, then ``coefficients``."""
        d: dict[str, Any] = {k: self.values[k] for k in schema.FIRST_LEVEL.keys}
        d["coefficients"] = {k: self.values[k] for k in schema.COEFFICIENTS.keys}
        return d


_BLANK: dict[str, Value] = {}
for _p in schema.FIRST_LEVEL:
    _BLANK[_p.key] = _p.default
for _p in schema.COEFFICIENTS:
    _BLANK[_p.key] = 0.0


class RenameFollower(Protocol):
    """Something that names fibre types and follows their renames (a muscle database, spec 3.5)."""

    def follow_type_rename(self, old_name: str, new_name: str) -> Any:
        """Rename ``old_name`` to ``new_name`` where it is used; return what :meth:`unfollow_type_rename`
        needs to undo exactly that."""

    def unfollow_type_rename(self, old_name: str, new_name: str, token: Any) -> None:
        """Undo exactly what :meth:`follow_type_rename` did when it returned ``token``."""


@dataclass
class TypeRename:
    """What one :meth:`FiberTypeDatabase.rename_type` changed, so that it can be undone exactly.

    Attributes
    ----------
    index : int
        Column renamed.
    old_name, new_name : str
    followed : list of (weak reference to a follower, token)
        Each follower that renamed compositions, with the token it returned.
    """

    index: int
    old_name: str
    new_name: str
    followed: list[tuple[weakref.ref[RenameFollower], Any]] = field(default_factory=list)


def default_globals() -> dict[str, Value]:
    """Globals of a new database: the feline generic coefficients of spec 1.4, empty comments."""
    g: dict[str, Value] = {p.key: p.default for p in schema.GLOBALS}
    g[schema.GLOBAL_COMMENTS_KEY] = ""
    return g


class FiberTypeDatabase:
    """Global parameters plus an ordered list of fibre types (spec 1.3, 1.4, 3.5 "Files").

    Attributes
    ----------
    globals : dict
        Every key of ``schema.GLOBALS`` plus ``"comments"`` (free text).
    types : list of FiberType
        Column order. Read it freely; mutate only through the methods so that events fire.
    path : Path or None
        File this database was loaded from / saved to.
    events : EventSource
        Emits ``inserted``, ``removed``, ``moved``, ``changed`` (index, key), ``global_changed``
        (key) and ``reset``.
    load_notes : list of str
        Things the loader changed (e.g. a stored V0.5 replaced by the recomputed one, spec 2.5);
        reported by validation as warnings.
    """

    def __init__(
        self,
        globals: Mapping[str, Any] | None = None,
        types: Iterable[FiberType] | None = None,
        path: str | Path | None = None,
    ) -> None:
        self.globals: dict[str, Value] = default_globals()
        for key, value in (globals or {}).items():
            self.globals[key] = _coerce_global(key, value)
        self.types: list[FiberType] = list(types or [])
        self.path: Path | None = None if path is None else Path(path)
        self.events = EventSource()
        self.load_notes: list[str] = []
        self._rename_followers: list[weakref.ref[RenameFollower]] = []

    # -- rename followers (muscle databases linked to this one) --
    def add_rename_follower(self, follower: RenameFollower) -> None:
        """Register ``follower`` (held weakly) to rename compositions when a type is renamed."""
        if follower not in self.rename_followers():
            self._rename_followers.append(weakref.ref(follower))

    def remove_rename_follower(self, follower: RenameFollower) -> None:
        self._rename_followers = [
            r for r in self._rename_followers if r() is not None and r() is not follower
        ]

    def rename_followers(self) -> list[RenameFollower]:
        """The live followers, in registration order (dead ones are dropped)."""
        live = [(r, r()) for r in self._rename_followers]
        self._rename_followers = [r for r, f in live if f is not None]
        return [f for _, f in live if f is not None]

    # -- lookup --
    def type_index(self, name: str) -> int:
        """Column index of the first type called ``name``.

        Raises
        ------
        KeyError
            If no type has that name.
        """
        for i, ft in enumerate(self.types):
            if ft.name == name:
                return i
        raise KeyError(f"no fibre type named {name!r} (types: {', '.join(self.names()) or 'none'})")

    def type_by_name(self, name: str) -> FiberType:
        return self.types[self.type_index(name)]

    def has_type(self, name: str) -> bool:
        return any(ft.name == name for ft in self.types)

    def names(self) -> list[str]:
        return [ft.name for ft in self.types]

    def __len__(self) -> int:
        return len(self.types)

    def _check_index(self, index: int, allow_end: bool = False) -> int:
        n = len(self.types) + (1 if allow_end else 0)
        if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < n:
            raise IndexError(f"fibre-type index {index!r} out of range 0..{n - 1}")
        return index

    # -- mutation (each emits one event) --
    def set_type_value(self, index: int, key: str, value: Any) -> None:
        """Set one first-level value or coefficient of column ``index`` (no scaling, no recompute).

        Setting ``name`` is :meth:`rename_type`: the linked muscle databases follow the rename.
        Bounds are not checked here (a file with problems still opens, spec 3.4); edits check them in
        :mod:`vm_studio.model.commands`.
        """
        self._check_index(index)
        if key not in _BLANK:
            raise KeyError(f"unknown fibre-type key {key!r}")
        if key == "name":
            self.rename_type(index, value)
            return
        self.types[index].values[key] = coerce(key, value)
        self.events.emit(Event("changed", index=index, key=key))

    def rename_type(self, index: int, new_name: Any) -> TypeRename:
        """Rename column ``index``; every linked muscle database renames the type in its compositions.

        A follower renames ``old → new`` in each muscle that uses ``old`` and not ``new`` (spec 3.5: the
        muscle file names its types). Nothing follows when either name is empty or they are equal.

        Returns
        -------
        TypeRename
            What changed; :meth:`undo_rename` with it restores every composition exactly, whatever
            names were or are in use (also names a deleted type left in compositions).

        Raises
        ------
        IndexError, ValueError
            For a bad index or a name that is not text; nothing is changed.
        """
        self._check_index(index)
        name = coerce("name", new_name)
        old = self.types[index].name
        record = TypeRename(index, old, str(name))
        self.types[index].values["name"] = name
        if old and name and old != name:
            for follower in self.rename_followers():
                token = follower.follow_type_rename(old, str(name))
                record.followed.append((weakref.ref(follower), token))
        self.events.emit(Event("changed", index=index, key="name"))
        return record

    def undo_rename(self, record: TypeRename) -> None:
        """Undo :meth:`rename_type`: the old name back, and each follower's compositions exactly as before."""
        self._check_index(record.index)
        self.types[record.index].values["name"] = record.old_name
        for ref, token in reversed(record.followed):
            follower = ref()
            if follower is not None and follower in self.rename_followers():
                follower.unfollow_type_rename(record.old_name, record.new_name, token)
        self.events.emit(Event("changed", index=record.index, key="name"))

    def set_global(self, key: str, value: Any) -> None:
        """Set one global parameter (or ``"comments"``); no rescaling (see scaling.py)."""
        self.globals[key] = _coerce_global(key, value)
        self.events.emit(Event("global_changed", key=key))

    def insert_type(self, index: int, ft: FiberType) -> None:
        """Insert ``ft`` (the object itself) so that it becomes column ``index``."""
        self._check_index(index, allow_end=True)
        if not isinstance(ft, FiberType):
            raise TypeError(f"expected a FiberType, got {type(ft).__name__}")
        self.types.insert(index, ft)
        self.events.emit(Event("inserted", index=index))

    def remove_type(self, index: int) -> FiberType:
        """Remove and return column ``index``."""
        self._check_index(index)
        ft = self.types.pop(index)
        self.events.emit(Event("removed", index=index))
        return ft

    def move_type(self, src: int, dst: int) -> None:
        """Move column ``src`` so that it ends at index ``dst`` (inverse: ``move_type(dst, src)``)."""
        self._check_index(src)
        self._check_index(dst)
        if src == dst:
            return
        ft = self.types.pop(src)
        self.types.insert(dst, ft)
        self.events.emit(Event("moved", index=src, dest=dst))

    def replace_type(self, index: int, ft: FiberType) -> None:
        """Replace the whole column ``index`` (used by commands to restore a snapshot)."""
        self._check_index(index)
        self.types[index] = ft
        self.events.emit(Event("changed", index=index, key=None))

    def import_types(
        self,
        other: FiberTypeDatabase,
        names: Iterable[str],
        index: int | None = None,
        prepare: Callable[[FiberType], None] | None = None,
    ) -> list[FiberType]:
        """Copy the named types of ``other`` into this database (spec 2.1 last item, 3.5).

        Parameters
        ----------
        other : FiberTypeDatabase
            Source database.
        names : iterable of str
            Types to copy, in that order.
        index : int, optional
            Insert position of the first copy (default: append).
        prepare : callable, optional
            Applied to every copy after the name checks and before anything is inserted (it may change
            the copy's values, or raise: then nothing is inserted). ``scaling.import_types`` passes the
            FL rescale of spec 2.1 this way.

        Returns
        -------
        list of FiberType
            The inserted copies.

        Raises
        ------
        ValueError
            If a name already exists here (rename it first) or is repeated, or ``prepare`` refuses a
            copy. Nothing is inserted then.
        KeyError
            If ``other`` has no such type.
        """
        copies = [other.type_by_name(n).copy() for n in names]
        seen: set[str] = set()
        for ft in copies:
            if self.has_type(ft.name) or ft.name in seen:
                raise ValueError(f"a fibre type named {ft.name!r} already exists; rename it before importing")
            seen.add(ft.name)
        if prepare is not None:
            for ft in copies:
                prepare(ft)
        at = len(self.types) if index is None else self._check_index(index, allow_end=True)
        for offset, ft in enumerate(copies):
            self.insert_type(at + offset, ft)
        return copies

    def recompute_v_half(self, index: int | None = None) -> list[int]:
        """Set V0.5 = Vmax/(cV0 + cV1 + 2) for one type or all (spec 2.5).

        Returns the indices whose value changed (an event is emitted for each). Types whose
        denominator is 0, or whose quotient is not finite, keep their value (validation reports them).
        """
        indices = range(len(self.types)) if index is None else [self._check_index(index)]
        changed = []
        for i in indices:
            v = self.types[i].recomputed_v_half()
            if v is not None and v != self.types[i].values["v_half_l0_per_s"]:
                self.types[i].values["v_half_l0_per_s"] = v
                self.events.emit(Event("changed", index=i, key="v_half_l0_per_s"))
                changed.append(i)
        return changed

    def sorted_by_rank(self) -> list[int]:
        """Column indices in recruitment order: ascending rank, ties in column order (spec 4.2)."""
        return sorted(range(len(self.types)), key=lambda i: (self.types[i].values["rank"], i))

    # -- whole-object operations --
    def copy(self) -> FiberTypeDatabase:
        """Deep copy (new event source, same path)."""
        db = FiberTypeDatabase(self.globals, [ft.copy() for ft in self.types], self.path)
        db.load_notes = list(self.load_notes)
        return db

    def assign(self, other: FiberTypeDatabase) -> None:
        """Replace this database's content by a copy of ``other``'s; emits ``reset``."""
        self.globals = dict(other.globals)
        self.types = [ft.copy() for ft in other.types]
        self.events.emit(Event("reset"))

    def content_equal(self, other: FiberTypeDatabase) -> bool:
        """True when globals and types are equal (path and listeners ignored)."""
        return self.globals == other.globals and self.types == other.types

    def to_dict(self) -> dict[str, Any]:
        """Plain data in the file layout (without ``format``/``version``)."""
        return {
            "comments": self.globals.get("comments", ""),
            "globals": {k: self.globals[k] for k in schema.GLOBALS.keys},
            "fiber_types": [ft.to_dict() for ft in self.types],
        }

    def __deepcopy__(self, memo: dict[int, Any]) -> FiberTypeDatabase:
        return self.copy()

    def __repr__(self) -> str:
        return f"FiberTypeDatabase(types={self.names()}, path={self.path})"


def _coerce_global(key: str, value: Any) -> Value:
    if key == schema.GLOBAL_COMMENTS_KEY:
        if not isinstance(value, str):
            raise ValueError(f"comments must be text, got {value!r}")
        return value
    if key not in schema.GLOBALS:  # type: ignore[comparison-overlap]  # ParamList.__contains__ takes keys
        raise KeyError(f"unknown global parameter {key!r}")
    return coerce(key, value, "global")


__all__ = [
    "FiberType",
    "FiberTypeDatabase",
    "RenameFollower",
    "TypeRename",
    "coerce",
    "default_globals",
    "v_half_from_fv",
]
