"""Property test of the edit guarantees (commands module docstring): a long random walk of edits, undos
and redos over the shipped feline_hindlimb muscle database and its fibre-type database (feline.yaml),
with a second muscle database following the same fibre types.

About a third of the edits are built to fail: values outside the schema bounds, non-numbers, renames
onto names in use, empty names, bad indices, auto-scaling inputs outside the rules' domain (including
legal FL coefficients for which the ω rescale would need a negative base under a fractional power),
tampered scaling results (complex, infinite, out of bounds), impossible x/n cells and unit PCSAs,
failing retargets, and macros whose third step fails. The walk checks, at every step:

- a refused edit raises ``EditError`` (a ``ValueError``), changes nothing (exact state, every float's
  bits) and leaves the history unchanged, redo side included;
- an edit built to fail is refused;
- every undo returns exactly to the state before that edit, every redo exactly to the state after it;

and at the end, that undoing everything gives the start state exactly (in memory and as file text,
``storage.dumps_fiber_db`` / ``dumps_muscle_db``) and redoing everything gives the end state exactly.

The suite runs 10,000 edits (about 1,400 undos and redos besides) in about 10 s. A larger run by hand
(``-s`` prints the counts)::

    VM_EDIT_FUZZ_N=100000 VM_EDIT_FUZZ_SEED=7 python3 -m pytest -q tests/model/test_edit_property.py -s
"""

from __future__ import annotations

import hashlib
import math
import os
import random
from collections import Counter
from pathlib import Path

import pytest

from vm_studio.model import commands, scaling, schema, storage
from vm_studio.model.commands import EditError, History
from vm_studio.model.fibertypes import FiberType, FiberTypeDatabase
from vm_studio.model.muscles import MuscleDatabase
from vm_studio.model.scaling import Change

from .test_atomic_edits import state, texts

DATABASES = Path(__file__).resolve().parents[2] / "databases"
N_EDITS = int(os.environ.get("VM_EDIT_FUZZ_N", "10000"))
SEED = int(os.environ.get("VM_EDIT_FUZZ_SEED", "20261217"))

NUMERIC_TYPE_KEYS = [k for k in schema.FIBER_TYPE_KEYS if schema.param(k).kind != "str"]
MUSCLE_NUMBER_KEYS = ["mass_g", "l0_cm", "l0t_cm", "path_lmax_cm", "ur"]


def _digest(value) -> bytes:
    return hashlib.sha1(repr(value).encode()).digest()


def _in_bounds(rng: random.Random, p: schema.Param) -> float | int:
    """A random legal value: inside the physiological range when there is one, else inside the bounds."""
    lo, hi = p.typical if p.typical is not None else (p.lower, p.upper)
    lo = -10.0 if lo is None else lo
    hi = 10.0 if hi is None else hi
    if p.kind == "int":
        return rng.randint(math.ceil(lo), min(int(hi), 10))
    for _ in range(20):
        value = rng.uniform(lo, hi)
        if p.in_bounds(value):
            return value
    return p.default


def _out_of_bounds(rng: random.Random, p: schema.Param):
    """A value ``schema.parse_value`` must refuse for ``p``."""
    choices: list = [math.nan, math.inf, -math.inf, "abc", True, None]
    if p.lower is not None:
        choices.append(p.lower - 1.0 - rng.random() * 10)
        if p.lower_open:
            choices.append(p.lower)
    if p.upper is not None:
        choices.append(p.upper + 1.0 + rng.random() * 10)
        if p.upper_open:
            choices.append(p.upper)
    if p.kind == "int":
        choices.append(0.5)
    return rng.choice(choices)


def _same(value, held) -> bool:
    """True when ``value`` is the number a key holds already (keeping an out-of-bounds value read from a
    file, or left by a blank column, is not introducing it)."""
    return isinstance(value, float) and isinstance(held, int | float) and value == held


class Walk:
    """Random edits over ``fdb`` and ``mdb``; each maker returns ``(command or None, must_fail)``.

    A maker may also raise ``ValueError`` while computing a scaling result: that is a refusal before any
    command exists (auto-scaling is pure, spec 2), and it is checked like a refused command.
    """

    def __init__(self, rng: random.Random, fdb: FiberTypeDatabase, mdb: MuscleDatabase, human) -> None:
        self.rng, self.fdb, self.mdb, self.human = rng, fdb, mdb, human
        self.counter = 0
        self.makers = [
            (self.set_type_number, 10),
            (self.set_type_bad_number, 6),
            (self.rename_type, 6),
            (self.set_global, 4),
            (self.set_global_bad, 2),
            (self.insert_type, 3),
            (self.remove_type, 3),
            (self.move_type, 2),
            (self.replace_type, 1),
            (self.import_type, 1),
            (self.unusual_fl, 1),
            (self.scale, 6),
            (self.scale_bad, 3),
            (self.scale_tampered, 2),
            (self.recompute, 1),
            (self.set_muscle_value, 6),
            (self.set_muscle_bad, 4),
            (self.set_composition, 8),
            (self.set_composition_bad, 3),
            (self.set_unit_pcsa, 5),
            (self.redistribute, 3),
            (self.insert_muscle, 2),
            (self.remove_muscle, 2),
            (self.move_muscle, 1),
            (self.replace_muscle, 1),
            (self.set_field, 2),
            (self.retarget_bad, 1),
            (self.macro, 4),
            (self.macro_failing, 3),
        ]
        self.makers, self.weights = [m for m, _ in self.makers], [w for _, w in self.makers]

    # -- helpers --
    def new_name(self, prefix: str = "T") -> str:
        self.counter += 1
        return f"{prefix}{self.counter}"

    def type_index(self, allow_bad: bool = False) -> int:
        n = len(self.fdb.types)
        if allow_bad or n == 0:
            return self.rng.choice([-1, n, n + 3, *range(n)]) if n else self.rng.choice([-1, 0, 2])
        return self.rng.randrange(n)

    def row(self, allow_end: bool = False) -> int:
        n = len(self.mdb.muscles) + (1 if allow_end else 0)
        return self.rng.randrange(n) if n else 0

    def type_names(self) -> list[str]:
        """Names of types and names left in compositions (deleted types'), plus one never used."""
        names = {n for n in self.fdb.names() if n}
        for m in self.mdb.muscles:
            names.update(m.composition)
        return [*sorted(names), "never_used"]

    # -- fibre types --
    def set_type_number(self):
        key = self.rng.choice(NUMERIC_TYPE_KEYS)
        value = _in_bounds(self.rng, schema.param(key))
        return commands.SetTypeValue(self.fdb, self.type_index(), key, value), False

    def set_type_bad_number(self):
        key, i = self.rng.choice(NUMERIC_TYPE_KEYS), self.type_index()
        bad = _out_of_bounds(self.rng, schema.param(key))
        held = self.fdb.types[i][key] if 0 <= i < len(self.fdb.types) else None
        return commands.SetTypeValue(self.fdb, i, key, bad), not _same(bad, held)

    def rename_type(self):
        if not self.fdb.types:
            return None, False
        i = self.type_index()
        others = [n for j, n in enumerate(self.fdb.names()) if j != i and n and n != self.fdb.types[i].name]
        kind = self.rng.random()
        if kind < 0.3 and others:
            return commands.SetTypeValue(self.fdb, i, "name", self.rng.choice(others)), True  # in use
        if kind < 0.4 and self.fdb.types[i].name:
            return commands.SetTypeValue(self.fdb, i, "name", self.rng.choice(["", "   "])), True
        if kind < 0.7:  # a name a deleted type left in compositions, or a fresh one
            free = [n for n in self.type_names() if n not in self.fdb.names()] or [self.new_name()]
            return commands.SetTypeValue(self.fdb, i, "name", self.rng.choice(free)), False
        return commands.SetTypeValue(self.fdb, i, "name", self.new_name()), False

    def set_global(self):
        p = self.rng.choice(list(schema.GLOBALS))
        if self.rng.random() < 0.1:
            return commands.SetGlobal(self.fdb, "comments", self.new_name("note ")), False
        return commands.SetGlobal(self.fdb, p.key, _in_bounds(self.rng, p)), False

    def set_global_bad(self):
        p = self.rng.choice(list(schema.GLOBALS))
        bad = _out_of_bounds(self.rng, p)
        return commands.SetGlobal(self.fdb, p.key, bad), not _same(bad, self.fdb.globals[p.key])

    def insert_type(self):
        n = len(self.fdb.types)
        if n > 7:
            return commands.InsertType(self.fdb, n + 1), True
        kind = self.rng.random()
        if kind < 0.2 and any(self.fdb.names()):
            name = self.rng.choice([x for x in self.fdb.names() if x])
            return commands.InsertType(self.fdb, self.rng.randint(0, n), FiberType.new_default(name)), True
        if kind < 0.3:
            return commands.InsertType(self.fdb, self.rng.choice([-1, n + 1])), True
        ft = FiberType.blank() if kind < 0.4 else FiberType.new_default(self.new_name())
        return commands.InsertType(self.fdb, self.rng.randint(0, n), ft), False

    def remove_type(self):
        i = self.type_index(allow_bad=self.rng.random() < 0.2)
        return commands.RemoveType(self.fdb, i), not 0 <= i < len(self.fdb.types)

    def move_type(self):
        n = len(self.fdb.types)
        if n == 0:
            return commands.MoveType(self.fdb, 0, 0), True
        return commands.MoveType(self.fdb, self.rng.randrange(n), self.rng.randrange(n)), False

    def replace_type(self):
        if not self.fdb.types:
            return None, False
        i = self.type_index()
        others = [n for j, n in enumerate(self.fdb.names()) if j != i and n]
        if others and self.rng.random() < 0.4:
            return commands.ReplaceType(self.fdb, i, FiberType.new_default(self.rng.choice(others))), True
        return commands.ReplaceType(self.fdb, i, FiberType.new_default(self.new_name())), False

    def import_type(self):
        name = self.rng.choice(self.human.names())
        must_fail = self.fdb.has_type(name)
        at = self.rng.randint(0, len(self.fdb.types))
        return commands.ImportTypes(self.fdb, self.human, [name], at, self.rng.random() < 0.5), must_fail

    def unusual_fl(self):
        """Legal FL coefficients outside the ω rescale's domain (ω·q > 1), or back to usual ones."""
        if not self.fdb.types:
            return None, False
        i = self.type_index()
        rho, omega = (40.0, 7.5) if self.rng.random() < 0.6 else (1.62, 1.26)
        steps = [
            commands.SetTypeValue(self.fdb, i, "rho", rho),
            commands.SetTypeValue(self.fdb, i, "omega", omega),
        ]
        return commands.Macro("Unusual FL", steps), False

    def scale(self):
        """An auto-scaling result (computed when the edit is made; refused there outside the domain)."""
        kind = self.rng.randrange(4)
        db, rng = self.fdb, self.rng
        if kind == 0:
            new_um, corrected = rng.uniform(1.8, 3.5), rng.random() < 0.3
            return (lambda: scaling.scale_sarcomere_length(db, new_um, corrected)), False
        if not db.types:
            return None, False
        i, both = self.type_index(), rng.random() < 0.5
        if kind == 1:
            new_v = rng.uniform(-5.0, -0.2)
            return (lambda: scaling.scale_v_half(db, i, new_v, both)), False
        if kind == 2:
            new_f = rng.uniform(2.0, 60.0)
            return (lambda: scaling.scale_f_half(db, i, new_f, both)), False
        return (lambda: scaling.set_v_half_from_f_half(db, i, 12.0, both)), False

    def scale_bad(self):
        kind = self.rng.randrange(4)
        db = self.fdb
        if kind == 0:
            bad_um = self.rng.choice([math.nan, math.inf, 1j, -1.0, 0.0])
            return (lambda: scaling.scale_sarcomere_length(db, bad_um)), True
        i = self.type_index(allow_bad=True)
        if kind == 1:
            return (lambda: scaling.set_v_half_from_f_half(db, i, 0.0)), True
        if kind == 2:
            return (lambda: scaling.scale_f_half(db, len(db.types) + 1, 12.0)), True
        bad_v = self.rng.choice([math.nan, math.inf, 1j])
        return (lambda: scaling.scale_v_half(db, i, bad_v)), True

    def scale_tampered(self):
        db = self.fdb
        if not db.types:
            return None, False
        try:
            changes = scaling.scale_f_half(db, self.type_index(), self.rng.uniform(2.0, 60.0), True)
        except ValueError:
            return None, False
        k = self.rng.randrange(len(changes))
        c = changes[k]
        p = schema.param(c.key)
        bad = self.rng.choice([complex(c.new, 1e-3), math.inf, math.nan, (p.upper or 1e9) * 10 + 1])
        if bad == (p.upper or 1e9) * 10 + 1 and p.upper is None:
            bad = math.inf
        return commands.ApplyChanges(
            db, [*changes[:k], Change(c.type_index, c.key, c.old, bad), *changes[k + 1 :]]
        ), True

    def recompute(self):
        return commands.RecomputeVHalf(
            self.fdb, None if self.rng.random() < 0.5 else self.type_index()
        ), False

    # -- muscles --
    def set_muscle_value(self):
        if not self.mdb.muscles:
            return None, False
        row = self.row()
        kind = self.rng.random()
        if kind < 0.15:
            return commands.SetMuscleValue(self.mdb, row, "name", self.new_name("m")), False
        if kind < 0.25:
            return commands.SetMuscleValue(self.mdb, row, "comments", self.new_name("c")), False
        key = self.rng.choice(MUSCLE_NUMBER_KEYS)
        p = schema.param(key, "muscle")
        value = self.rng.uniform(0.3, 0.95) if key == "ur" else self.rng.uniform(0.5, 20.0)
        assert p.in_bounds(value)
        return commands.SetMuscleValue(self.mdb, row, key, value), False

    def set_muscle_bad(self):
        if not self.mdb.muscles:
            return commands.SetMuscleValue(self.mdb, 0, "mass_g", 1.0), True
        row = self.row()
        names = [
            m.name
            for j, m in enumerate(self.mdb.muscles)
            if j != row and m.name and m.name != self.mdb.muscles[row].name
        ]
        if names and self.rng.random() < 0.3:
            return commands.SetMuscleValue(self.mdb, row, "name", self.rng.choice(names)), True
        key = self.rng.choice(MUSCLE_NUMBER_KEYS)
        bad = _out_of_bounds(self.rng, schema.param(key, "muscle"))
        held = getattr(self.mdb.muscles[row], key)
        return commands.SetMuscleValue(self.mdb, row, key, bad), not _same(bad, held)

    def set_composition(self):
        if not self.mdb.muscles:
            return None, False
        name = self.rng.choice(self.type_names())
        n = self.rng.randint(0, 6)
        x = 0.0 if n == 0 else round(self.rng.uniform(0.0, 1.0), 3)
        return commands.SetComposition(self.mdb, self.row(), name, x, n), False

    def set_composition_bad(self):
        if not self.mdb.muscles:
            return None, False
        name = self.rng.choice([n for n in self.fdb.names() if n] or ["never_used"])
        x, n = self.rng.choice([(0.5, 0), (-0.5, 3), (math.nan, 2), (1e3, 2), (0.5, -1), (0.5, 10**6)])
        return commands.SetComposition(self.mdb, self.row(), name, x, n), True

    def set_unit_pcsa(self):
        if not self.mdb.muscles:
            return None, False
        row = self.row()
        m = self.mdb.muscles[row]
        if not m.composition:
            return commands.SetUnitPcsa(self.mdb, row, "never_used", 0, 0.1), True
        name = self.rng.choice(list(m.composition))
        n = m.composition[name].n_units
        kind = self.rng.random()
        if kind < 0.3 or n == 0:
            bad = self.rng.choice([-1.0, math.nan, 1e308, 150.0])
            return commands.SetUnitPcsa(self.mdb, row, name, self.rng.randrange(n) if n else 0, bad), True
        if kind < 0.4:
            return commands.SetUnitPcsa(self.mdb, row, name, n, 0.1), True
        return commands.SetUnitPcsa(
            self.mdb, row, name, self.rng.randrange(n), self.rng.uniform(0, 0.3)
        ), False

    def redistribute(self):
        if not self.mdb.muscles:
            return None, False
        row = self.row()
        method = self.rng.choice(["default", "geometric", "equal", "manual"])
        g = self.rng.choice([None, 0.5, 1.2]) if method == "geometric" else None
        must_fail = method == "geometric" and g is None and bool(self.mdb.muscles[row].composition)
        return commands.Redistribute(self.mdb, row, None, method, g), must_fail

    def insert_muscle(self):
        n = len(self.mdb.muscles)
        if n > 12:
            return commands.InsertMuscle(self.mdb, n + 2), True
        if self.mdb.muscles and self.rng.random() < 0.5:
            copy = self.rng.choice(self.mdb.muscles).copy()
            copy.name = self.new_name("m")
            return commands.InsertMuscle(self.mdb, self.rng.randint(0, n), copy), False
        return commands.InsertMuscle(self.mdb, self.rng.randint(0, n)), False

    def remove_muscle(self):
        n = len(self.mdb.muscles)
        row = self.rng.choice([n, -1]) if n == 0 or self.rng.random() < 0.1 else self.rng.randrange(n)
        return commands.RemoveMuscle(self.mdb, row), not 0 <= row < n

    def move_muscle(self):
        n = len(self.mdb.muscles)
        if n == 0:
            return commands.MoveMuscle(self.mdb, 0, 0), True
        return commands.MoveMuscle(self.mdb, self.rng.randrange(n), self.rng.randrange(n)), False

    def replace_muscle(self):
        if not self.mdb.muscles:
            return None, False
        source = self.rng.choice(self.mdb.muscles).copy()
        source.name = self.new_name("m")
        return commands.ReplaceMuscle(self.mdb, self.row(), source), False

    def set_field(self):
        kind = self.rng.randrange(5)
        if kind == 0:
            mode = self.rng.choice(["natural", "fes", "x"])
            return commands.SetDatabaseField(self.mdb, "recruitment_mode", mode), mode == "x"
        if kind == 1:
            return commands.SetDatabaseField(
                self.mdb, "default_apportion", self.rng.choice(["equal", "geometric", "default"])
            ), False
        if kind == 2:
            g = self.rng.choice([0.3, None, math.inf, -1.0])
            return commands.SetDatabaseField(
                self.mdb, "default_geometric_g", g
            ), g is not None and not 0 < g < math.inf
        if kind == 3:
            return commands.SetDatabaseField(self.mdb, "comments", self.new_name("comment ")), False
        return commands.SetDatabaseField(self.fdb, "comments", self.new_name("fibre comment ")), False

    def retarget_bad(self):
        must_fail = bool(self.mdb.used_type_names())
        return commands.Retarget(self.mdb, FiberTypeDatabase(), "empty.yaml"), must_fail

    # -- composites --
    def _any_simple(self) -> commands.Command:
        """One edit for a macro, made now (a scaling result is computed against the current state)."""
        for _ in range(20):
            maker = self.rng.choices(self.makers[:-2], self.weights[:-2])[0]
            made, _must_fail = maker()
            if callable(made) and not isinstance(made, commands.Command):
                try:
                    made = commands.ApplyChanges(self.fdb, made())
                except ValueError:
                    continue
            if made is not None:
                return made
        return commands.SetDatabaseField(self.mdb, "comments", self.new_name("comment "))

    def macro(self):
        steps = [self._any_simple() for _ in range(self.rng.randint(2, 4))]
        return commands.Macro("Random macro", steps), False

    def macro_failing(self):
        steps = [self._any_simple(), self._any_simple()]
        failing = self.rng.choice(
            [
                commands.SetTypeValue(self.fdb, 0, "omega", -5.0),
                commands.SetUnitPcsa(self.mdb, 0, "SS", 0, -1.0),
                commands.SetMuscleValue(self.mdb, 0, "mass_g", -1.0),
                commands.ApplyChanges(self.fdb, [Change(None, "k2", -18.7, 1j)]),
            ]
        )
        steps += [failing, self._any_simple()]
        return commands.Macro("Macro failing at step 3", steps), True

    def next_edit(self):
        maker = self.rng.choices(self.makers, self.weights)[0]
        return maker.__name__, maker()


def run_walk(n_edits: int, seed: int) -> Counter:
    """``n_edits`` random edits (refused ones included), with random undos and redos between them."""
    rng = random.Random(seed)
    mdb = storage.load_muscle_db(DATABASES / "feline_hindlimb.yaml")
    fdb = mdb.fiber_db
    follower = mdb.copy()  # a second muscle database following the same fibre types
    human = storage.load_fiber_db(DATABASES / "human.yaml")
    walk = Walk(rng, fdb, mdb, human)
    history = History()
    counts: Counter = Counter()

    def snapshot() -> bytes:
        return _digest(state(fdb, mdb, follower))

    start_state, start_text = state(fdb, mdb, follower), texts(fdb, mdb, follower)
    depth = [_digest(start_state)]  # depth[k]: the state with k commands done
    step = 0
    while counts["edits"] < n_edits:
        step += 1
        r = rng.random()
        if r < 0.12 and history.can_undo:
            history.undo()
            counts["undo"] += 1
            assert snapshot() == depth[len(history.done)], f"step {step}: undo is not exact"
            continue
        if r < 0.26 and history.can_redo:
            history.redo()
            counts["redo"] += 1
            assert snapshot() == depth[len(history.done)], f"step {step}: redo is not exact"
            continue
        name, (made, must_fail) = walk.next_edit()
        if made is None:
            continue
        done, undone = history.done[-1:], (len(history.done), len(history.undone), history.undone[-1:])
        counts["edits"] += 1
        try:
            if callable(made) and not isinstance(made, commands.Command):
                made = commands.ApplyChanges(fdb, made())  # a scaling computation that must refuse
            history.do(made)
        except ValueError as exc:
            counts["refused"] += 1
            counts["built to fail"] += bool(must_fail)
            counts[f"refused {name}"] += 1
            assert isinstance(exc, EditError | scaling.ScalingError), f"step {step} {name}: {exc!r}"
            assert str(exc), f"step {step} {name}: empty message"
            assert snapshot() == depth[len(history.done)], (
                f"step {step} {name}: refused edit left changes: {exc}"
            )
            after = (len(history.done), len(history.undone), history.undone[-1:])
            assert history.done[-1:] == done and after == undone, f"step {step}: history changed"
            continue
        assert must_fail is not True, f"step {step} {name}: {made!r} should have been refused"
        counts["applied"] += 1
        del depth[len(history.done) :]
        depth.append(snapshot())
    end_state, end_text = state(fdb, mdb, follower), texts(fdb, mdb, follower)
    assert _digest(end_state) == depth[len(history.done)]
    while history.can_redo:  # the end state is the state after every command still done
        history.redo()
        assert snapshot() == depth[len(history.done)]
    end_state, end_text = state(fdb, mdb, follower), texts(fdb, mdb, follower)
    counts["undo all"] = len(history.done)
    while history.can_undo:
        history.undo()
    assert state(fdb, mdb, follower) == start_state
    assert texts(fdb, mdb, follower) == start_text
    assert mdb.fiber_db is fdb and follower.fiber_db is fdb
    while history.can_redo:
        history.redo()
    assert state(fdb, mdb, follower) == end_state
    assert texts(fdb, mdb, follower) == end_text
    return counts


def test_random_edits_with_undo_and_redo_are_atomic_and_exact():
    counts = run_walk(N_EDITS, SEED)
    print(dict(sorted(counts.items())))
    assert counts["edits"] == N_EDITS
    assert counts["refused"] >= counts["edits"] // 5  # failures are really exercised
    assert counts["built to fail"] >= counts["edits"] // 6
    for kind in ("set_type_bad_number", "rename_type", "scale_bad", "scale_tampered", "macro_failing"):
        assert counts[f"refused {kind}"] > 0, kind
    assert counts["undo"] > 0 and counts["redo"] > 0 and counts["undo all"] > 0


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_short_walks_with_other_seeds(seed):
    run_walk(600, seed)
