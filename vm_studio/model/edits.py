"""Qt-free editing rules of the two editors: names, entries, and row or column edits as commands.

The editors (``vm_studio.gui.fiber_editor``, ``vm_studio.gui.muscle_editor``) ask here what an edit
means and push the command they get back; each rule exists once, here or in
:mod:`vm_studio.model.commands`. The guarantees:

- **Unique names.** :func:`unique_name` never returns a name already taken; new fibre types and
  muscles, pasted or imported copies are named with it (fibre-type names, spec 2.5; muscle names,
  spec 3.4 check 1).
- **V0.5 is a shortening velocity.** V0.5 is negative (spec 0, sign conventions); a positive entry is
  refused by :func:`parse_fiber_entry` with a message naming the negative value meant - the sign is
  never changed silently.
- **One undo step.** Every function returning a command returns one step (a single command or a
  :class:`~vm_studio.model.commands.Macro`), created just before use and not yet applied; applying it
  is all or nothing (commands' guarantees).
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from vm_studio.model import commands, schema
from vm_studio.model.commands import Command
from vm_studio.model.fibertypes import FiberType, FiberTypeDatabase
from vm_studio.model.muscles import Muscle, MuscleDatabase

#: Names of a new fibre type and a new muscle (made unique with :func:`unique_name`).
NEW_TYPE_NAME = "new_type"
NEW_MUSCLE_NAME = "new_muscle"
#: The base name of a copy whose name is empty.
EMPTY_TYPE_NAME = "type"
EMPTY_MUSCLE_NAME = "muscle"

V_HALF_KEY = "v_half_l0_per_s"


# ----------------------------------------------------------------------------------- names
def unique_name(wanted: str, taken: Collection[str], empty: str = EMPTY_MUSCLE_NAME) -> str:
    """``wanted``, or ``wanted_2``, ``wanted_3``... whichever is not in ``taken``.

    An empty ``wanted`` stands for ``empty``. The result is never in ``taken``.
    """
    base = wanted or empty
    if base not in taken:
        return base
    n = 2
    while f"{base}_{n}" in taken:
        n += 1
    return f"{base}_{n}"


@dataclass
class Copies:
    """Copies of fibre types or muscles renamed where their names clash (``renamed``: "old → new")."""

    items: list[Any] = field(default_factory=list)
    renamed: list[str] = field(default_factory=list)

    def renamed_note(self, lead: str) -> str:
        """``lead`` + the renames joined by commas, or "" when none was renamed."""
        return f"{lead}{', '.join(self.renamed)}" if self.renamed else ""


def fiber_type_copies(types: Iterable[FiberType], db: FiberTypeDatabase) -> Copies:
    """Copies of ``types`` with names unique in ``db`` and among themselves (spec 2.5)."""
    names = list(db.names())
    result = Copies()
    for ft in types:
        copy = ft.copy()
        new_name = unique_name(copy.name, names, EMPTY_TYPE_NAME)
        if new_name != copy.name:
            result.renamed.append(f"{copy.name} → {new_name}")
            copy["name"] = new_name
        names.append(new_name)
        result.items.append(copy)
    return result


def muscle_copies(muscles: Iterable[Muscle], db: MuscleDatabase) -> Copies:
    """Copies of ``muscles`` with names unique in ``db`` and among themselves (spec 3.4 check 1)."""
    taken = {m.name for m in db.muscles}
    result = Copies()
    for muscle in muscles:
        copy = muscle.copy()
        new_name = unique_name(copy.name, taken)
        if new_name != copy.name:
            result.renamed.append(f"{copy.name} → {new_name}")
            copy.name = new_name
        taken.add(new_name)
        result.items.append(copy)
    return result


# ----------------------------------------------------------------------------------- entries
def check_v_half_sign(key: str, text: Any) -> None:
    """Refuse a positive V0.5 typed as text (spec 0: V0.5 is a negative, shortening velocity).

    Raises
    ------
    ValueError
        The entry is positive; the message names the negative value meant.
    """
    if key != V_HALF_KEY or not isinstance(text, str):
        return
    stripped = text.strip()
    try:
        positive = float(stripped) > 0
    except ValueError:
        return  # not a number: schema.parse_value says so
    if positive:
        raise ValueError(
            f"V0.5 is a shortening velocity and must be negative (L0/s): {stripped} is not "
            f"accepted. Did you mean -{stripped.lstrip('+')}?"
        )


def parse_fiber_entry(key: str, text: Any) -> Any:
    """Typed value of a fibre-type or global entry of the fibre-type editor (spec 1.4).

    The V0.5 sign rule (:func:`check_v_half_sign`), then :func:`vm_studio.model.schema.parse_value`
    (numbers, whole numbers and bounds), with the global group for global keys.

    Raises
    ------
    ValueError
        The entry is not acceptable; the message says why.
    """
    check_v_half_sign(key, text)
    group = "global" if key in schema.GLOBAL_NUMERIC_KEYS else None
    return schema.parse_value(key, text, group)


def fiber_cell_command(db: FiberTypeDatabase, type_index: int | None, key: str, value: Any) -> Command:
    """The command setting one typed value: a global (``type_index`` None) or a fibre type's value.

    :class:`~vm_studio.model.commands.SetTypeValue` recomputes V0.5 after an FV edit itself (spec 2.5).
    """
    if type_index is None:
        return commands.SetGlobal(db, key, value)
    return commands.SetTypeValue(db, type_index, key, value)


# ----------------------------------------------------------------------------------- one step
def _one_step(text: str, steps: Sequence[Command]) -> Command:
    """A single command as itself, several as one :class:`~vm_studio.model.commands.Macro`."""
    return steps[0] if len(steps) == 1 else commands.Macro(text, steps)


def _moves_in_range(indices: Sequence[int], offset: int, count: int) -> bool:
    return bool(indices) and offset != 0 and min(indices) + offset >= 0 and max(indices) + offset < count


def _move_order(indices: Sequence[int], offset: int) -> list[int]:
    """The order that moves ``indices`` by ``offset`` without one move passing over another."""
    return sorted(indices, reverse=offset > 0)


# ----------------------------------------------------------------------------------- fibre types
def new_fiber_type(db: FiberTypeDatabase) -> FiberType:
    """A new fibre type with the human S defaults (spec 1.3), named ``new_type`` (made unique)."""
    return FiberType.new_default(unique_name(NEW_TYPE_NAME, db.names(), EMPTY_TYPE_NAME))


def insert_fiber_types(db: FiberTypeDatabase, types: Sequence[FiberType], index: int, text: str) -> Command:
    """Insert ``types`` (named uniquely already, :func:`fiber_type_copies`) at column ``index``."""
    return _one_step(text, [commands.InsertType(db, index + k, ft) for k, ft in enumerate(types)])


def delete_fiber_types(
    db: FiberTypeDatabase, indices: Iterable[int], text: str = "Delete fibre types"
) -> Command:
    """Delete the fibre-type columns ``indices`` (compositions keep naming them; validation reports
    the muscles then referring to a missing type, spec 3.4)."""
    return _one_step(text, [commands.RemoveType(db, i) for i in sorted(indices, reverse=True)])


def move_fiber_types(db: FiberTypeDatabase, indices: Sequence[int], offset: int) -> Command | None:
    """Move the columns ``indices`` by ``offset`` places (negative: left); None past either end."""
    if not _moves_in_range(indices, offset, len(db.types)):
        return None
    steps = [commands.MoveType(db, i, i + offset) for i in _move_order(indices, offset)]
    return _one_step("Move fibre types", steps)


def muscles_using_type(db: MuscleDatabase, type_name: str) -> list[str]:
    """Names of the muscles of ``db``, in row order, whose composition gives fibre type ``type_name``
    motor units or a share of the PCSA (the users :func:`types_in_use` asks about)."""
    used = []
    for muscle in db.muscles:
        comp = muscle.composition.get(type_name)
        if comp is not None and (comp.n_units > 0 or comp.fraction > 0):
            used.append(muscle.name)
    return used


def types_in_use(names: Iterable[str], users: Callable[[str], Sequence[str]]) -> dict[str, list[str]]:
    """The fibre types of ``names`` some muscle uses, with those muscles (``users(name)``)."""
    used = {name: list(users(name)) for name in names}
    return {name: muscles for name, muscles in used.items() if muscles}


def delete_used_types_question(used: Mapping[str, Sequence[str]]) -> str:
    """The question asked before deleting fibre types muscles use (:func:`types_in_use`), naming the
    consequence: those muscles refer to a missing fibre type (a validation error) until undone."""
    lines = []
    for name, muscles in used.items():
        listing = ", ".join(muscles[:6]) + (f" and {len(muscles) - 6} more" if len(muscles) > 6 else "")
        lines.append(
            f"  • {name}: used by {len(muscles)} muscle{'s' if len(muscles) != 1 else ''} ({listing})"
        )
    return (
        "These fibre types are used by muscles of the open muscle database:\n"
        + "\n".join(lines)
        + "\n\nDelete them anyway? Those muscles then refer to a missing fibre type (an error in "
        "their Issues list) until you undo or link another type."
    )


# ----------------------------------------------------------------------------------- muscles
def new_muscle(db: MuscleDatabase) -> Muscle:
    """A blank muscle (spec 3.1) named ``new_muscle`` (made unique)."""
    muscle = Muscle.blank()
    muscle.name = unique_name(NEW_MUSCLE_NAME, {m.name for m in db.muscles})
    return muscle


def insert_muscles(db: MuscleDatabase, muscles: Sequence[Muscle], row: int, text: str) -> Command:
    """Insert ``muscles`` (named uniquely already, :func:`muscle_copies`) at ``row``; one macro named
    ``text (count)``."""
    steps = [commands.InsertMuscle(db, row + k, m) for k, m in enumerate(muscles)]
    return commands.Macro(f"{text} ({len(steps)})", steps)


def delete_muscles(db: MuscleDatabase, rows: Sequence[int], text: str) -> Command:
    """Delete the muscles of ``rows``; one macro named ``text (count)``."""
    steps = [commands.RemoveMuscle(db, r) for r in sorted(rows, reverse=True)]
    return commands.Macro(f"{text} ({len(rows)})", steps)


def move_muscles(db: MuscleDatabase, rows: Sequence[int], offset: int) -> Command | None:
    """Move the muscles of ``rows`` by ``offset`` rows (negative: up); None past either end."""
    if not _moves_in_range(rows, offset, len(db.muscles)):
        return None
    steps = [commands.MoveMuscle(db, r, r + offset) for r in _move_order(rows, offset)]
    return commands.Macro("Move muscles", steps)


def unknown_types(muscles: Iterable[Muscle], fiber_db: FiberTypeDatabase) -> list[str]:
    """Fibre types the compositions of ``muscles`` name that ``fiber_db`` lacks (sorted)."""
    names = set(fiber_db.names())
    return sorted({t for m in muscles for t in m.composition if t not in names})


def distribute_units(db: MuscleDatabase, rows: Sequence[int], method: str, g: float | None = None) -> Command:
    """Re-apportion every type of the muscles of ``rows`` with ``method`` (spec 3.3, 4.1).

    When ``rows`` are all the muscles, the method (and g for the geometric one) also becomes the
    database default for new entries. One macro.

    Raises
    ------
    ValueError
        The geometric method without a g > 0.
    """
    if method == "geometric" and not (g is not None and g > 0):
        raise ValueError(f"g must be > 0, got {g}")
    steps: list[Command] = [commands.Redistribute(db, r, None, method, g) for r in rows]
    if len(rows) == len(db.muscles):
        if method == "geometric":
            steps.append(commands.SetDatabaseField(db, "default_geometric_g", g))
        steps.append(commands.SetDatabaseField(db, "default_apportion", method))
    return commands.Macro(f"Distribute units ({method})", steps)


__all__ = [
    "NEW_MUSCLE_NAME",
    "NEW_TYPE_NAME",
    "Copies",
    "check_v_half_sign",
    "delete_fiber_types",
    "delete_muscles",
    "delete_used_types_question",
    "distribute_units",
    "fiber_cell_command",
    "fiber_type_copies",
    "insert_fiber_types",
    "insert_muscles",
    "move_fiber_types",
    "move_muscles",
    "muscle_copies",
    "muscles_using_type",
    "new_fiber_type",
    "new_muscle",
    "parse_fiber_entry",
    "types_in_use",
    "unique_name",
    "unknown_types",
]
