"""Qt-free undoable commands for every edit an editor can make (STYLE.md habit 3).

Each command has ``apply()``, ``revert()`` and ``text``. The guarantees:

- **All or nothing.** ``apply`` checks its inputs before changing anything - indices, keys, names, and
  values through :func:`vm_studio.model.schema.parse_value` and its bounds (spec 1.4, 3.1) - and then
  makes changes that cannot fail. A refused edit raises :class:`EditError` (a ``ValueError`` whose text
  is the user message) and leaves the model exactly as it was, value for value.
- **Exact undo.** ``revert`` restores the state before ``apply`` exactly (values, unit PCSA lists,
  methods, the order of the compositions); ``apply`` after ``revert`` redoes the same edit. Values read
  from a file may be outside the bounds (spec 3.4: a file with problems still opens); commands never
  introduce such a value, and undo restores it as it was.
- **Renames.** Renaming a fibre type renames it in the compositions of every linked muscle database
  (spec 3.5); undoing the rename restores exactly the compositions it renamed, whatever other names are
  or were in use (:meth:`~vm_studio.model.fibertypes.FiberTypeDatabase.rename_type`).
- **Macros.** A :class:`Macro` applies all of its steps or none: a failing step rolls back the steps
  done, in reverse, and the macro raises :class:`EditError` naming the step.

The GUI wraps each command in one ``QUndoCommand`` (``vm_studio.gui.undo``); :class:`History` is the
same stack without Qt. Commands capture what they need to undo at each ``apply``, so create them just
before use (a macro's steps are created together and applied in order).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from vm_studio.model import scaling, schema
from vm_studio.model.fibertypes import FiberType, FiberTypeDatabase, TypeRename, coerce, v_half_from_fv
from vm_studio.model.muscles import MUSCLE_VALUE_KEYS, Muscle, MuscleDatabase
from vm_studio.model.scaling import Change

V_HALF_SOURCE_KEYS = ("vmax_l0_per_s", "cv0", "cv1")
REFUSALS = (ValueError, KeyError, IndexError, TypeError)
"""Exception types that mean "this edit is not acceptable" (as opposed to a programming error)."""


class EditError(ValueError):
    """A refused edit. The model is exactly as before the edit; ``str(error)`` is the user message."""


def refusal_message(exc: BaseException) -> str:
    """The user message of a refused edit (a ``KeyError``'s text without its quotes)."""
    if isinstance(exc, KeyError) and exc.args:
        return str(exc.args[0])
    return str(exc) or type(exc).__name__


class Command:
    """Base class: subclasses implement :meth:`_apply` and :meth:`revert` and set :attr:`text`.

    :meth:`apply` turns every refusal of :meth:`_apply` (:data:`REFUSALS`) into :class:`EditError`.
    ``_apply`` must check before it changes anything, so that a refusal leaves no trace.
    """

    text: str = ""

    def apply(self) -> None:
        """Make the edit, all or nothing.

        Raises
        ------
        EditError
            The edit was refused; nothing changed.
        """
        try:
            self._apply()
        except EditError:
            raise
        except REFUSALS as exc:
            raise EditError(refusal_message(exc)) from exc

    def _apply(self) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def revert(self) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.text!r})"


class History:
    """A Qt-free undo stack with the guarantees of the GUI's (``vm_studio.gui.document.Document``).

    :meth:`do` applies a command and records it (dropping the redo side); a refused command raises
    :class:`EditError` and leaves both the model and the stack unchanged.
    """

    def __init__(self) -> None:
        self.done: list[Command] = []
        self.undone: list[Command] = []

    def do(self, command: Command) -> None:
        command.apply()
        self.done.append(command)
        self.undone.clear()

    def undo(self) -> Command:
        """Revert the last command done (IndexError if there is none)."""
        command = self.done[-1]
        command.revert()
        self.undone.append(self.done.pop())
        return command

    def redo(self) -> Command:
        """Apply the last command undone again (IndexError if there is none); a refusal keeps it there."""
        command = self.undone[-1]
        command.apply()
        self.done.append(self.undone.pop())
        return command

    @property
    def can_undo(self) -> bool:
        return bool(self.done)

    @property
    def can_redo(self) -> bool:
        return bool(self.undone)


# ----------------------------------------------------------------------------------- checks
def _checked_value(key: str, value: Any, current: Any, group: str | None = None) -> Any:
    """``value`` typed and bounds-checked by :func:`schema.parse_value`.

    A value equal to ``current`` is accepted even outside the bounds (it may come from a file and is
    reported by validation); a command never introduces an out-of-bounds value.
    """
    try:
        return schema.parse_value(key, value, group)
    except ValueError:
        try:
            typed = coerce(key, value, group)
        except ValueError:
            typed = None
        if typed is not None and typed == current and type(typed) is type(current):
            return typed
        raise


def _check_text(what: str, value: Any) -> str:
    if not isinstance(value, str):
        raise ValueError(f"{what} must be text, got {schema.excerpt(value)}")
    return value


def _check_type_name(db: FiberTypeDatabase, index: int | None, name: str) -> None:
    """Fibre-type names are non-empty and unique (spec 1.4, 2.5)."""
    if index is not None and db.types[index].name == name:
        return
    if not name:
        raise ValueError("a fibre type needs a name (empty names are not allowed)")
    for j, ft in enumerate(db.types):
        if j != index and ft.name == name:
            raise ValueError(
                f"a fibre type named {name!r} exists already (column {j + 1}); names must be unique"
            )


def _type_label(db: FiberTypeDatabase, index: Any) -> str:
    try:
        return db.types[index].name or f"column {index + 1}"
    except (IndexError, TypeError):
        return f"column {index!r}"


def _muscle_label(db: MuscleDatabase, row: Any) -> str:
    try:
        return db.muscles[row].name or f"row {row + 1}"
    except (IndexError, TypeError):
        return f"row {row!r}"


# ----------------------------------------------------------------------------------- fibre types
class SetTypeValue(Command):
    """Set one fibre-type value, bounds-checked (spec 1.4). Editing Vmax, cV0 or cV1 also recomputes
    V0.5 (spec 2.5) unless ``recompute_v_half=False``. Setting ``name`` renames the type in every linked
    muscle database (spec 3.5); the name must be non-empty and unique. No auto-scaling: use
    :class:`ApplyChanges` with a scaling result."""

    def __init__(
        self, db: FiberTypeDatabase, index: int, key: str, value: Any, recompute_v_half: bool = True
    ) -> None:
        self.db, self.index, self.key, self.value = db, index, key, value
        self.recompute = recompute_v_half and key in V_HALF_SOURCE_KEYS
        self._old: dict[str, Any] | None = None
        self._rename: TypeRename | None = None
        self.text = f"Set {key} of {_type_label(db, index)}"

    def _apply(self) -> None:
        db = self.db
        db._check_index(self.index)
        if self.key not in schema.FIBER_TYPE_KEYS:
            raise KeyError(f"unknown fibre-type key {self.key!r}")
        ft = db.types[self.index]
        value = _checked_value(self.key, self.value, ft[self.key])
        if self.key == "name":
            _check_type_name(db, self.index, value)
        v_half: Any = None
        if self.recompute:
            trial = {k: float(ft[k]) for k in V_HALF_SOURCE_KEYS} | {self.key: float(value)}
            v_half = v_half_from_fv(trial["vmax_l0_per_s"], trial["cv0"], trial["cv1"])
            # None: no such velocity (denominator 0), V0.5 is kept (spec 2.5)
        # checked: the changes below cannot fail
        self._old = {self.key: ft[self.key], "v_half_l0_per_s": ft["v_half_l0_per_s"]}
        if self.key == "name":
            self._rename = db.rename_type(self.index, value)
        else:
            db.set_type_value(self.index, self.key, value)
        if v_half is not None and v_half != ft["v_half_l0_per_s"]:
            db.set_type_value(self.index, "v_half_l0_per_s", v_half)

    def revert(self) -> None:
        assert self._old is not None, "revert before apply"
        if self.db.types[self.index]["v_half_l0_per_s"] != self._old["v_half_l0_per_s"]:
            self.db.set_type_value(self.index, "v_half_l0_per_s", self._old["v_half_l0_per_s"])
        if self.key == "name":
            assert self._rename is not None
            self.db.undo_rename(self._rename)
        else:
            self.db.set_type_value(self.index, self.key, self._old[self.key])


class SetGlobal(Command):
    """Set one global parameter, bounds-checked (spec 1.4), or the database ``comments``; no rescaling."""

    def __init__(self, db: FiberTypeDatabase, key: str, value: Any) -> None:
        self.db, self.key, self.value = db, key, value
        self._old: Any = None
        self.text = f"Set {key}"

    def _apply(self) -> None:
        if self.key == schema.GLOBAL_COMMENTS_KEY:
            value: Any = _check_text("comments", self.value)
        elif self.key not in schema.GLOBALS:  # type: ignore[comparison-overlap]  # ParamList.__contains__ takes keys
            raise KeyError(f"unknown global parameter {self.key!r}")
        else:
            value = _checked_value(self.key, self.value, self.db.globals[self.key], "global")
        self._old = self.db.globals[self.key]
        self.db.set_global(self.key, value)

    def revert(self) -> None:
        self.db.set_global(self.key, self._old)


class InsertType(Command):
    """Insert a copy of a fibre type (a blank column if ``ft`` is None) at ``index``; a non-empty name
    must be new. Each apply inserts a fresh copy, so a redo inserts exactly ``ft``."""

    def __init__(self, db: FiberTypeDatabase, index: int, ft: FiberType | None = None) -> None:
        self.db, self.index = db, index
        self.ft = ft if ft is not None else FiberType.blank()
        # any object may be passed; _apply refuses one that is not a FiberType (TypeError)
        self.text = f"Insert fibre type {getattr(self.ft, 'name', '')}".rstrip()

    def _apply(self) -> None:
        self.db._check_index(self.index, allow_end=True)
        if not isinstance(self.ft, FiberType):
            raise TypeError(f"expected a FiberType, got {type(self.ft).__name__}")
        if self.ft.name:
            _check_type_name(self.db, None, self.ft.name)
        self.db.insert_type(self.index, self.ft.copy())

    def revert(self) -> None:
        self.db.remove_type(self.index)


class RemoveType(Command):
    """Delete the fibre type at ``index`` (compositions keep naming it; validation reports them)."""

    def __init__(self, db: FiberTypeDatabase, index: int) -> None:
        self.db, self.index = db, index
        self._removed: FiberType | None = None
        self.text = f"Delete fibre type {_type_label(db, index)}".rstrip()

    def _apply(self) -> None:
        self._removed = self.db.remove_type(self.index)

    def revert(self) -> None:
        assert self._removed is not None, "revert before apply"
        self.db.insert_type(self.index, self._removed)


class MoveType(Command):
    """Move fibre-type column ``src`` to final position ``dst``."""

    def __init__(self, db: FiberTypeDatabase, src: int, dst: int) -> None:
        self.db, self.src, self.dst = db, src, dst
        self.text = f"Move fibre type {_type_label(db, src)}".rstrip()

    def _apply(self) -> None:
        self.db.move_type(self.src, self.dst)

    def revert(self) -> None:
        self.db.move_type(self.dst, self.src)


class ReplaceType(Command):
    """Replace a whole fibre-type column by a copy of ``ft`` (paste of a whole type); its name must be
    new or the column's. The compositions do not follow: the pasted type is another type, not a rename.
    """

    def __init__(self, db: FiberTypeDatabase, index: int, ft: FiberType) -> None:
        self.db, self.index, self.ft = db, index, ft
        self._old: FiberType | None = None
        # any object may be passed; _apply refuses one that is not a FiberType (TypeError)
        self.text = f"Paste fibre type {getattr(ft, 'name', '')}".rstrip()

    def _apply(self) -> None:
        self.db._check_index(self.index)
        if not isinstance(self.ft, FiberType):
            raise TypeError(f"expected a FiberType, got {type(self.ft).__name__}")
        if self.ft.name:
            _check_type_name(self.db, self.index, self.ft.name)
        self._old = self.db.types[self.index]
        self.db.replace_type(self.index, self.ft.copy())

    def revert(self) -> None:
        assert self._old is not None, "revert before apply"
        self.db.replace_type(self.index, self._old)


class ImportTypes(Command):
    """Import copies of named types from another database (spec 2.1 last item); all or none."""

    def __init__(
        self,
        db: FiberTypeDatabase,
        other: FiberTypeDatabase,
        names: Sequence[str],
        index: int | None = None,
        rescale_fl: bool = False,
    ) -> None:
        self.db, self.other, self.names = db, other, list(names)
        self.index, self.rescale_fl = index, rescale_fl
        self._at: int | None = None
        self.text = f"Import fibre types {', '.join(map(str, self.names))}"

    def _apply(self) -> None:
        at = len(self.db.types) if self.index is None else self.index
        scaling.import_types(self.db, self.other, self.names, at, self.rescale_fl)  # checks everything first
        self._at = at

    def revert(self) -> None:
        assert self._at is not None, "revert before apply"
        for _ in self.names:
            self.db.remove_type(self._at)


class ApplyChanges(Command):
    """Apply a list of :class:`~vm_studio.model.scaling.Change` (an auto-scaling result) as one step.

    The whole list is checked first (:func:`~vm_studio.model.scaling.check_changes`: existing types and
    keys, finite real values within the bounds). Undo restores the values the keys held when the list
    was applied (not the ``old`` the list was computed with).
    """

    def __init__(self, db: FiberTypeDatabase, changes: Iterable[Change], text: str = "Auto-scale") -> None:
        self.db, self.text = db, text
        self.changes: Any = changes if isinstance(changes, scaling.RefusedChanges) else list(changes)
        self._applied: list[tuple[int | None, str, Any]] = []

    def _apply(self) -> None:
        changes = scaling.check_changes(self.db, self.changes)
        applied: list[tuple[int | None, str, Any]] = []
        for c in changes:
            if c.type_index is None:
                applied.append((None, c.key, self.db.globals[c.key]))
                self.db.set_global(c.key, c.new)
            else:
                applied.append((c.type_index, c.key, self.db.types[c.type_index][c.key]))
                self.db.set_type_value(c.type_index, c.key, c.new)
        self._applied = applied

    def revert(self) -> None:
        for type_index, key, old in reversed(self._applied):
            if type_index is None:
                self.db.set_global(key, old)
            else:
                self.db.set_type_value(type_index, key, old)


class RecomputeVHalf(Command):
    """Recompute V0.5 = Vmax/(cV0 + cV1 + 2) for one type or all (spec 2.5; validation fix)."""

    def __init__(self, db: FiberTypeDatabase, index: int | None = None) -> None:
        self.db, self.index = db, index
        self._old: list[Any] = []
        self.text = "Recompute V0.5"

    def _apply(self) -> None:
        if self.index is not None:
            self.db._check_index(self.index)
        self._old = [ft["v_half_l0_per_s"] for ft in self.db.types]
        self.db.recompute_v_half(self.index)

    def revert(self) -> None:
        for i, v in enumerate(self._old):
            if self.db.types[i]["v_half_l0_per_s"] != v:
                self.db.set_type_value(i, "v_half_l0_per_s", v)


# ----------------------------------------------------------------------------------- muscles
class _MuscleSnapshot(Command):
    """Base for muscle edits whose undo restores a snapshot of the whole row.

    The domain methods check before they change anything; the snapshot is also restored if one fails.
    """

    def __init__(self, db: MuscleDatabase, row: int) -> None:
        self.db, self.row = db, row
        self._before: Muscle | None = None

    def _apply(self) -> None:
        self.db._check_row(self.row)
        before = self.db.muscles[self.row].copy()
        try:
            self._do()
        except Exception:
            self.db.replace_muscle(self.row, before)
            raise
        self._before = before

    def _do(self) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def revert(self) -> None:
        assert self._before is not None, "revert before apply"
        self.db.replace_muscle(self.row, self._before.copy())


class SetMuscleValue(Command):
    """Set a muscle column (name, mass_g, l0_cm, l0t_cm, path_lmax_cm, ur; bounds-checked, spec 3.1)
    or the muscle's comments. A non-empty name must be unique (spec 3.4 check 1)."""

    def __init__(self, db: MuscleDatabase, row: int, key: str, value: Any) -> None:
        self.db, self.row, self.key, self.value = db, row, key, value
        self._old: Any = None
        self.text = f"Set {key} of {_muscle_label(db, row)}"

    def _apply(self) -> None:  # a plain value: undo by value, so views see a single-cell change
        db = self.db
        db._check_row(self.row)
        if self.key not in MUSCLE_VALUE_KEYS:
            raise KeyError(
                f"unknown muscle column {self.key!r}; expected one of {', '.join(MUSCLE_VALUE_KEYS)}"
            )
        current = getattr(db.muscles[self.row], self.key)
        if self.key == "comments":
            value: Any = _check_text("comments", self.value)
        else:
            value = _checked_value(self.key, self.value, current, "muscle")
        if self.key == "name" and value != current and value:
            for i, other in enumerate(db.muscles):
                if i != self.row and other.name == value:
                    raise ValueError(
                        f"a muscle named {value!r} exists already (row {i + 1}); names must be unique"
                    )
        self._old = current
        db.set_value(self.row, self.key, value)

    def revert(self) -> None:
        self.db.set_value(self.row, self.key, self._old)


class SetComposition(_MuscleSnapshot):
    """Set a fibre-type cell "x/n" and re-apportion (spec 3.3); 0/0 removes the type from the muscle."""

    def __init__(self, db: MuscleDatabase, row: int, type_name: str, fraction: float, n_units: int) -> None:
        super().__init__(db, row)
        self.type_name, self.fraction, self.n_units = type_name, fraction, n_units
        self.text = f"Set {type_name} of {_muscle_label(db, row)}"

    def _do(self) -> None:
        self.db.set_composition(self.row, self.type_name, self.fraction, self.n_units)


class SetUnitPcsa(_MuscleSnapshot):
    """Edit one motor unit's PCSA (>= 0; marks all the muscle's types manual, spec 3.3)."""

    def __init__(self, db: MuscleDatabase, row: int, type_name: str, unit_index: int, value: float) -> None:
        super().__init__(db, row)
        self.type_name, self.unit_index, self.value = type_name, unit_index, value
        self.text = (
            f"Set {type_name} unit {unit_index + 1 if isinstance(unit_index, int) else unit_index} PCSA"
        )

    def _do(self) -> None:
        self.db.set_unit_pcsa(self.row, self.type_name, self.unit_index, self.value)


class Redistribute(_MuscleSnapshot):
    """Re-apportion some or all types of one muscle with a method (spec 3.3, 4.1)."""

    def __init__(
        self,
        db: MuscleDatabase,
        row: int,
        type_names: Iterable[str] | None,
        method: str,
        g: float | None = None,
    ) -> None:
        super().__init__(db, row)
        self.type_names = None if type_names is None else list(type_names)
        self.method, self.g = method, g
        self.text = f"Distribute units ({method})"

    def _do(self) -> None:
        self.db.redistribute(self.row, self.type_names, self.method, self.g)


class ReplaceMuscle(_MuscleSnapshot):
    """Replace a whole row by ``muscle`` (paste of a whole muscle; validation fixes)."""

    def __init__(self, db: MuscleDatabase, row: int, muscle: Muscle, text: str | None = None) -> None:
        super().__init__(db, row)
        self.muscle = muscle
        # any object may be passed; _apply refuses one that is not a Muscle (TypeError)
        self.text = text or f"Paste muscle {getattr(muscle, 'name', '')}".rstrip()

    def _do(self) -> None:
        if not isinstance(self.muscle, Muscle):
            raise TypeError(f"expected a Muscle, got {type(self.muscle).__name__}")
        self.db.replace_muscle(self.row, self.muscle.copy())


class InsertMuscle(Command):
    """Insert a copy of a muscle (a blank row if ``muscle`` is None) at ``index``. Each apply inserts a
    fresh copy, so a redo inserts exactly ``muscle`` whatever happened to the row before its undo."""

    def __init__(self, db: MuscleDatabase, index: int, muscle: Muscle | None = None) -> None:
        self.db, self.index = db, index
        self.muscle = muscle if muscle is not None else Muscle.blank()
        # any object may be passed; _apply refuses one that is not a Muscle (TypeError)
        self.text = f"Insert muscle {getattr(self.muscle, 'name', '')}".rstrip()

    def _apply(self) -> None:
        if not isinstance(self.muscle, Muscle):
            raise TypeError(f"expected a Muscle, got {type(self.muscle).__name__}")
        self.db.insert_muscle(self.index, self.muscle.copy())  # checks the index first

    def revert(self) -> None:
        self.db.remove_muscle(self.index)


class RemoveMuscle(Command):
    """Delete the muscle at ``index``."""

    def __init__(self, db: MuscleDatabase, index: int) -> None:
        self.db, self.index = db, index
        self._removed: Muscle | None = None
        self.text = f"Delete muscle {_muscle_label(db, index)}".rstrip()

    def _apply(self) -> None:
        self._removed = self.db.remove_muscle(self.index)

    def revert(self) -> None:
        assert self._removed is not None, "revert before apply"
        self.db.insert_muscle(self.index, self._removed)


class MoveMuscle(Command):
    """Move muscle row ``src`` to final position ``dst``."""

    def __init__(self, db: MuscleDatabase, src: int, dst: int) -> None:
        self.db, self.src, self.dst = db, src, dst
        self.text = f"Move muscle {_muscle_label(db, src)}".rstrip()

    def _apply(self) -> None:
        self.db.move_muscle(self.src, self.dst)

    def revert(self) -> None:
        self.db.move_muscle(self.dst, self.src)


class Retarget(Command):
    """Switch the muscle database to another fibre-type database with a type mapping (spec 3.5)."""

    def __init__(
        self,
        db: MuscleDatabase,
        new_fiber_db: FiberTypeDatabase,
        new_path: str,
        mapping: Mapping[str, str] | None = None,
    ) -> None:
        self.db, self.new_fiber_db, self.new_path = db, new_fiber_db, new_path
        self.mapping = dict(mapping or {})
        self._before: MuscleDatabase | None = None
        self.text = f"Use fibre-type database {new_path}"

    def _apply(self) -> None:
        before = self.db.copy()
        self.db.retarget(self.new_fiber_db, self.new_path, self.mapping)  # checks everything first
        self._before = before

    def revert(self) -> None:
        assert self._before is not None, "revert before apply"
        self.db.restore(self._before)


class SetDatabaseField(Command):
    """Set a database-level field: for a MuscleDatabase ``comments``, ``default_apportion``,
    ``default_geometric_g``, ``recruitment_mode``, ``fiber_db_path``; for a FiberTypeDatabase
    ``comments`` or a global parameter (as :class:`SetGlobal`)."""

    def __init__(self, db: MuscleDatabase | FiberTypeDatabase, field_name: str, value: Any) -> None:
        self.db, self.field_name, self.value = db, field_name, value
        self._old: Any = None
        self._global: SetGlobal | None = None
        self._applied = False
        self.text = f"Set {field_name}"

    def _apply(self) -> None:
        if isinstance(self.db, FiberTypeDatabase):
            command = SetGlobal(self.db, self.field_name, self.value)
            command._apply()
            self._global = command
        else:
            # field_name may name no field: set_field refuses it (KeyError) before anything changes
            old = getattr(self.db, self.field_name, None)
            self.db.set_field(self.field_name, self.value)  # checks before it sets
            self._old, self._applied = old, True

    def revert(self) -> None:
        """Undo :meth:`apply`; nothing to undo if it was never applied."""
        if self._global is not None:
            self._global.revert()
        elif isinstance(self.db, MuscleDatabase) and self._applied:
            self.db.set_field(self.field_name, self._old)


class Macro(Command):
    """Several commands as one undo step: applied in order, reverted in reverse order.

    All or nothing: if a step is refused, the steps already applied are reverted (in reverse order) and
    :class:`EditError` names the step and its reason; the model is exactly as before.
    """

    def __init__(self, text: str, commands: Iterable[Command]) -> None:
        self.text, self.commands = text, list(commands)

    def _apply(self) -> None:
        done: list[Command] = []
        for n, command in enumerate(self.commands, 1):
            try:
                command.apply()
            except Exception as exc:
                for applied in reversed(done):
                    applied.revert()
                if isinstance(exc, REFUSALS):
                    raise EditError(
                        f"{self.text}: step {n} of {len(self.commands)} ({command.text}) refused: "
                        f"{refusal_message(exc)}; nothing was changed"
                    ) from exc
                raise
            done.append(command)

    def revert(self) -> None:
        for c in reversed(self.commands):
            c.revert()
