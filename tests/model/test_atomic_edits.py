"""Atomic edits: every command applies all of its changes or none, undo is exact, and auto-scaling refuses
inputs outside its rules' domain (commands module docstring; spec 2.1-2.3, 3.5).

"Exactly" is checked with :func:`state`, which records every value with its type and its exact bits
(``float.hex``, so -0.0 and 0.0 differ) and the order of every list and composition, plus the file text
(:func:`vm_studio.model.storage.dumps_fiber_db` / ``dumps_muscle_db``).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from vm_studio.model import commands, scaling, storage
from vm_studio.model.commands import EditError, History
from vm_studio.model.fibertypes import FiberType, FiberTypeDatabase
from vm_studio.model.muscles import Muscle, MuscleDatabase
from vm_studio.model.scaling import Change, ScalingError

DATABASES = Path(__file__).resolve().parents[2] / "databases"


# ----------------------------------------------------------------------------------- exact state
def _bits(value):
    return (type(value).__name__, value.hex() if isinstance(value, float) else repr(value))


def fiber_state(fdb: FiberTypeDatabase):
    return (
        tuple((k, _bits(v)) for k, v in fdb.globals.items()),
        tuple(tuple((k, _bits(v)) for k, v in ft.values.items()) for ft in fdb.types),
    )


def muscle_state(mdb: MuscleDatabase):
    rows = tuple(
        (
            _bits(m.name),
            *(_bits(getattr(m, k)) for k in ("mass_g", "l0_cm", "l0t_cm", "path_lmax_cm", "ur", "comments")),
            tuple(
                (
                    name,
                    _bits(c.fraction),
                    _bits(c.n_units),
                    tuple(_bits(p) for p in c.unit_pcsa),
                    c.method,
                    _bits(c.geometric_g),
                )
                for name, c in m.composition.items()
            ),
        )
        for m in mdb.muscles
    )
    fields = (mdb.fiber_db_path, mdb.comments, mdb.default_apportion, _bits(mdb.default_geometric_g))
    return (*fields, mdb.recruitment_mode, mdb.unsaved_type_renames, rows)


def state(fdb: FiberTypeDatabase, *mdbs: MuscleDatabase):
    """Everything the edits can change, exactly; muscle databases also record whether they still
    follow ``fdb``."""
    return (fiber_state(fdb), tuple((m.fiber_db is fdb, muscle_state(m)) for m in mdbs))


def texts(fdb: FiberTypeDatabase, *mdbs: MuscleDatabase) -> tuple[str, ...]:
    return (storage.dumps_fiber_db(fdb), *(storage.dumps_muscle_db(m) for m in mdbs))


@pytest.fixture
def hindlimb():
    """The shipped feline_hindlimb muscle database with its fibre-type database (feline.yaml)."""
    mdb = storage.load_muscle_db(DATABASES / "feline_hindlimb.yaml")
    return mdb.fiber_db, mdb


def compositions(mdb: MuscleDatabase) -> dict[str, list[str]]:
    return {m.name: list(m.composition) for m in mdb.muscles}


# ----------------------------------------------------------------------------------- macros
def test_macro_with_a_failing_third_step_leaves_no_trace(hindlimb):
    fdb, mdb = hindlimb
    history = History()
    history.do(commands.SetMuscleValue(mdb, 0, "ur", 0.7))
    before, before_text = state(fdb, mdb), texts(fdb, mdb)
    macro = commands.Macro(
        "Paste",
        [
            commands.SetTypeValue(fdb, 1, "name", "slow"),  # renames S in four muscles
            commands.RemoveType(fdb, 0),
            commands.SetUnitPcsa(mdb, 0, "SS", 0, -1.0),  # refused
            commands.InsertMuscle(mdb, 0),
        ],
    )
    with pytest.raises(EditError, match=r"Paste: step 3 of 4 \(Set SS unit 1 PCSA\) refused: unit PCSA") as e:
        history.do(macro)
    assert isinstance(e.value, ValueError)
    assert "nothing was changed" in str(e.value)
    assert state(fdb, mdb) == before and texts(fdb, mdb) == before_text
    assert len(history.done) == 1 and not history.undone  # the stack is unchanged
    history.undo()
    assert mdb.muscles[0].ur == 0.8


def test_macro_rolls_back_renames_removals_and_inserts_exactly(hindlimb):
    fdb, mdb = hindlimb
    before = state(fdb, mdb)
    steps = [
        commands.InsertType(fdb, 0, FiberType.new_default("N")),
        commands.SetTypeValue(fdb, 2, "name", "slow"),
        commands.SetTypeValue(fdb, 2, "vmax_l0_per_s", -9.0),  # moves V0.5 too
        commands.RemoveMuscle(mdb, 4),
        commands.SetComposition(mdb, 0, "F", 0.5, 3),
        commands.ApplyChanges(fdb, [Change(None, "k2", -18.7, math.inf)]),  # refused
    ]
    with pytest.raises(EditError, match="step 6 of 6"):
        commands.Macro("several", steps).apply()
    assert state(fdb, mdb) == before


def test_a_non_refusal_error_still_rolls_the_macro_back(hindlimb):
    fdb, mdb = hindlimb
    before = state(fdb, mdb)

    class Broken(commands.Command):
        text = "broken"

        def _apply(self):
            raise RuntimeError("bug")

    with pytest.raises(RuntimeError, match="bug"):
        commands.Macro("m", [commands.SetTypeValue(fdb, 1, "name", "slow"), Broken()]).apply()
    assert state(fdb, mdb) == before


# ----------------------------------------------------------------------------------- single commands
def _refused_commands(fdb, mdb, human):
    """(label, command) pairs the model must refuse; each would change something if it were accepted."""
    blank_mdb_fdb = FiberTypeDatabase()
    return [
        ("omega below bound", commands.SetTypeValue(fdb, 0, "omega", -1.0)),
        ("omega nan", commands.SetTypeValue(fdb, 0, "omega", math.nan)),
        ("omega text", commands.SetTypeValue(fdb, 0, "omega", "abc")),
        ("omega bool", commands.SetTypeValue(fdb, 0, "omega", True)),
        ("V0.5 positive", commands.SetTypeValue(fdb, 0, "v_half_l0_per_s", 1.0)),
        ("rank fraction", commands.SetTypeValue(fdb, 0, "rank", 1.5)),
        ("Vmax above bound", commands.SetTypeValue(fdb, 0, "vmax_l0_per_s", 3.0)),
        ("unknown key", commands.SetTypeValue(fdb, 0, "lm2", 1.0)),
        ("bad column", commands.SetTypeValue(fdb, 7, "omega", 1.0)),
        ("rename onto existing", commands.SetTypeValue(fdb, 1, "name", "SS")),
        ("rename to empty", commands.SetTypeValue(fdb, 1, "name", "  ")),
        ("global bound", commands.SetGlobal(fdb, "specific_tension_n_per_cm2", -2.0)),
        ("global unknown", commands.SetGlobal(fdb, "c9", 1.0)),
        ("global comments not text", commands.SetGlobal(fdb, "comments", 3)),
        ("fibre db field", commands.SetDatabaseField(fdb, "sarcomere_length_um", 0.0)),
        ("insert duplicate", commands.InsertType(fdb, 1, FiberType.new_default("F"))),
        ("insert past the end", commands.InsertType(fdb, 9)),
        ("replace with duplicate", commands.ReplaceType(fdb, 0, FiberType.new_default("F"))),
        ("remove bad", commands.RemoveType(fdb, 3)),
        ("move bad", commands.MoveType(fdb, 0, 3)),
        ("import duplicate", commands.ImportTypes(fdb, human, ["S"])),
        ("import unknown", commands.ImportTypes(fdb, human, ["Q"])),
        ("recompute bad", commands.RecomputeVHalf(fdb, 5)),
        ("scaled out of bounds", commands.ApplyChanges(fdb, [Change(0, "omega", 1.26, -3.0)])),
        ("scaled complex", commands.ApplyChanges(fdb, [Change(0, "omega", 1.26, 7.4 - 0.0035j)])),
        ("scaled inf", commands.ApplyChanges(fdb, [Change(0, "tf1_ms", 48.4, math.inf)])),
        ("scaled bad column", commands.ApplyChanges(fdb, [Change(5, "tf1_ms", 48.4, 40.0)])),
        ("scaled name", commands.ApplyChanges(fdb, [Change(0, "name", 0.0, 1.0)])),
        ("refused option", commands.ApplyChanges(fdb, scaling.RefusedChanges("no ratio"))),
        ("mass negative", commands.SetMuscleValue(mdb, 0, "mass_g", -1.0)),
        ("ur one", commands.SetMuscleValue(mdb, 0, "ur", 1.0)),
        ("l0 inf", commands.SetMuscleValue(mdb, 0, "l0_cm", math.inf)),
        ("muscle name taken", commands.SetMuscleValue(mdb, 0, "name", "plantaris")),
        ("muscle derived", commands.SetMuscleValue(mdb, 0, "pcsa_cm2", 1.0)),
        ("muscle comments not text", commands.SetMuscleValue(mdb, 0, "comments", 1)),
        ("bad row", commands.SetMuscleValue(mdb, 70, "mass_g", 1.0)),
        ("x without units", commands.SetComposition(mdb, 0, "SS", 0.5, 0)),
        ("negative x", commands.SetComposition(mdb, 0, "SS", -0.5, 3)),
        ("huge x", commands.SetComposition(mdb, 0, "SS", 1e308, 3)),
        ("unknown type", commands.SetComposition(mdb, 0, "Q", 0.5, 3)),
        ("unit negative", commands.SetUnitPcsa(mdb, 0, "SS", 0, -1.0)),
        ("unit huge", commands.SetUnitPcsa(mdb, 0, "SS", 0, 1e308)),
        ("unit sum too large", commands.SetUnitPcsa(mdb, 0, "SS", 0, 99.99)),
        ("unit index", commands.SetUnitPcsa(mdb, 0, "SS", 8, 0.1)),
        ("unit type", commands.SetUnitPcsa(mdb, 0, "F", 0, 0.1)),
        ("geometric without g", commands.Redistribute(mdb, 1, None, "geometric", None)),
        ("unknown method", commands.Redistribute(mdb, 1, None, "random")),
        ("replace with non-muscle", commands.ReplaceMuscle(mdb, 0, "soleus")),
        ("insert non-muscle", commands.InsertMuscle(mdb, 0, "soleus")),
        ("remove bad row", commands.RemoveMuscle(mdb, 7)),
        ("move bad row", commands.MoveMuscle(mdb, 0, 7)),
        ("mode", commands.SetDatabaseField(mdb, "recruitment_mode", "random")),
        ("g infinite", commands.SetDatabaseField(mdb, "default_geometric_g", math.inf)),
        ("g bool", commands.SetDatabaseField(mdb, "default_geometric_g", True)),
        ("unknown field", commands.SetDatabaseField(mdb, "fiber_db", None)),
        ("retarget unmapped", commands.Retarget(mdb, blank_mdb_fdb, "empty.yaml")),
    ]


def test_every_refused_command_changes_nothing(hindlimb, human_db):
    fdb, mdb = hindlimb
    before, before_text = state(fdb, mdb), texts(fdb, mdb)
    labels = []
    for label, command in _refused_commands(fdb, mdb, human_db):
        with pytest.raises(EditError) as e:
            command.apply()
        assert str(e.value) and "Traceback" not in str(e.value), label
        assert state(fdb, mdb) == before, f"{label}: {e.value}"
        labels.append(label)
    assert texts(fdb, mdb) == before_text
    assert len(labels) >= 50


def test_refusals_name_the_field_value_and_reason(hindlimb):
    fdb, mdb = hindlimb
    with pytest.raises(EditError, match=r"ω must be .*got -1") as e:
        commands.SetTypeValue(fdb, 0, "omega", -1.0).apply()
    assert isinstance(e.value.__cause__, ValueError)
    with pytest.raises(EditError, match=r"a fibre type named 'SS' exists already \(column 1\)"):
        commands.SetTypeValue(fdb, 1, "name", "SS").apply()
    with pytest.raises(EditError, match=r"^no fibre type named 'Q'"):  # a KeyError's text, without quotes
        commands.SetComposition(mdb, 0, "Q", 0.5, 3).apply()


def test_a_value_held_from_a_file_may_be_kept_and_is_restored_by_undo(hindlimb):
    fdb, _mdb = hindlimb
    fdb.types[0].values["omega"] = -2.0  # out of bounds, as a file with problems may hold
    same = commands.SetTypeValue(fdb, 0, "omega", -2.0)
    same.apply()  # keeping it is not introducing it
    edit = commands.SetTypeValue(fdb, 0, "omega", 1.3)
    edit.apply()
    assert fdb.types[0]["omega"] == 1.3
    edit.revert()
    assert fdb.types[0]["omega"] == -2.0
    with pytest.raises(EditError):
        commands.SetTypeValue(fdb, 0, "omega", -3.0).apply()  # another bad value is refused


def test_set_v_half_directly_sets_it_and_vmax_recomputes_it(hindlimb):
    fdb, _mdb = hindlimb
    commands.SetTypeValue(fdb, 2, "v_half_l0_per_s", -1.67).apply()
    assert fdb.types[2]["v_half_l0_per_s"] == -1.67
    cmd = commands.SetTypeValue(fdb, 2, "cv0", -2.0 - float(fdb.types[2]["cv1"]))  # denominator 0
    cmd.apply()
    assert fdb.types[2]["v_half_l0_per_s"] == -1.67  # no such velocity: V0.5 kept (spec 2.5)
    cmd.revert()
    vmax = commands.SetTypeValue(fdb, 2, "vmax_l0_per_s", -10.0)
    vmax.apply()
    ft = fdb.types[2]
    assert ft["v_half_l0_per_s"] == -10.0 / (float(ft["cv0"]) + float(ft["cv1"]) + 2.0)
    vmax.revert()
    assert ft["v_half_l0_per_s"] == -1.67


def test_history_is_unchanged_by_a_refused_command_and_keeps_redo(hindlimb):
    _fdb, mdb = hindlimb
    history = History()
    history.do(commands.SetMuscleValue(mdb, 0, "mass_g", 3.5))
    history.do(commands.SetMuscleValue(mdb, 0, "mass_g", 4.0))
    history.undo()
    done, undone = list(history.done), list(history.undone)
    with pytest.raises(EditError):
        history.do(commands.SetMuscleValue(mdb, 0, "mass_g", -4.0))
    assert history.done == done and history.undone == undone
    history.redo()
    assert mdb.muscles[0].mass_g == 4.0


# ----------------------------------------------------------------------------------- auto-scaling domain
@pytest.fixture
def unusual(feline_db):
    """Feline with SS at ρ 40, ω 7.5: legal values (inside the bounds) where ω·q > 1 (q = 0.9453)."""
    feline_db.set_type_value(0, "rho", 40.0)
    feline_db.set_type_value(0, "omega", 7.5)
    return feline_db


def test_omega_rescale_refuses_a_negative_base_instead_of_a_complex_omega(unusual):
    before = fiber_state(unusual)
    with pytest.raises(ScalingError) as e:
        scaling.scale_sarcomere_length(unusual, 2.7)
    message = str(e.value)
    for part in (
        "fibre type 'SS'",
        "ω rescale needs",
        "1 − ω·q > 0",
        "ω = 7.5",
        "ρ = 40",
        "1 − ω·q = -6.0897",
    ):
        assert part in message, message
    assert isinstance(e.value, ValueError)
    for corrected in (False, True):
        with pytest.raises(ScalingError, match="ascending"):
            scaling.fl_scaling_terms(7.5, 2.3, 40.0, 2.4, 2.7, corrected)
    target = FiberTypeDatabase({"sarcomere_length_um": 2.7})
    with pytest.raises(ScalingError, match="'SS'"):
        scaling.import_types(target, unusual, ["F", "SS"], rescale_fl=True)
    with pytest.raises(EditError, match="'SS'"):
        commands.ImportTypes(target, unusual, ["F", "SS"], rescale_fl=True).apply()
    assert target.names() == []
    assert fiber_state(unusual) == before


@pytest.mark.parametrize(
    ("omega", "beta", "rho", "old_um", "new_um", "needs"),
    [
        (-5.0, 2.3, 1.62, 2.4, 2.7, "1 \\+ ω·q > 0"),  # descending base negative
        (1.26, 0.0, 1.62, 2.4, 2.7, "β ≠ 0"),
        (1.26, 2.3, 0.0, 2.4, 2.7, "ρ ≠ 0"),
        (1.26, 2.3, 1.62, -2.4, 2.7, "sarcomere lengths > 0"),
        (1.26, 2.3, 1.62, 2.4, 0.0, "sarcomere lengths > 0"),
        (1.26, 2.3, 1.62, 2.4, math.nan, "not a finite number"),
        (1.26, 1e-4, 1.62, 2.4, 2.7, "L_d = .* overflows"),  # (1 + ω·q)^10000 overflows
        (1.26, 2.3, 1.62j, 2.4, 2.7, "not a real number"),
    ],
)
def test_omega_rescale_domain(omega, beta, rho, old_um, new_um, needs):
    with pytest.raises(ScalingError, match=needs):
        scaling.fl_scaling_terms(omega, beta, rho, old_um, new_um)


def test_omega_rescale_results_are_finite_and_real_on_the_edge_of_the_domain():
    # ω·q just below 1: L_a tiny but positive, every term finite and real
    q = (-math.log(0.9)) ** (1 / 40.0)
    terms = scaling.fl_scaling_terms(0.999 / q, 2.3, 40.0, 2.4, 2.7)
    assert all(isinstance(v, float) and math.isfinite(v) for v in terms.values())


def _refused_purely(db, call, match):
    """``call()`` raises ScalingError matching ``match`` and leaves ``db`` exactly as it was."""
    before = fiber_state(db)
    with pytest.raises(ScalingError, match=match):
        call()
    assert fiber_state(db) == before


def test_ratio_rules_refuse_wrong_signs_and_ratios_near_zero(feline_db):
    db, ss = feline_db, feline_db.types[0]
    ss.values["v_half_l0_per_s"] = 0.5  # a positive V0.5 (possible in a file)
    _refused_purely(db, lambda: scaling.scale_v_half(db, 0, -1.0), r"stored V0.5 < 0 .*got V0.5 = 0.5")
    ss.values["v_half_l0_per_s"] = -1e-320  # close to 0: r = new/old is not finite
    _refused_purely(db, lambda: scaling.scale_v_half(db, 0, -1.0), "must be a finite number > 0")
    ss.values["f_half_pps"] = -8.5
    _refused_purely(db, lambda: scaling.scale_f_half(db, 0, 12.0), "stored f0.5 > 0")
    ss.values.update(f_half_pps=8.5, vmax_l0_per_s=-1e307, v_half_l0_per_s=-0.5)
    _refused_purely(
        db,
        lambda: scaling.scale_f_half(db, 0, 850.0, True),
        r"vmax_l0_per_s of 'SS' would be -inf, not a finite number",
    )
    db.globals["sarcomere_length_um"] = -2.4
    _refused_purely(db, lambda: scaling.scale_sarcomere_length(db, 2.7), "ratio")
    for bad, why in ((math.nan, "not a finite"), (math.inf, "not a finite"), (1j, "not a real")):
        _refused_purely(db, lambda bad=bad: scaling.scale_f_half(db, 1, bad), why)
        _refused_purely(db, lambda bad=bad: scaling.scale_v_half(db, 1, bad), why)
        _refused_purely(db, lambda bad=bad: scaling.scale_sarcomere_length(db, bad), why)
    _refused_purely(db, lambda: scaling.set_v_half_from_f_half(db, 1, 0.0), "pulses per L0 ≠ 0")
    _refused_purely(db, lambda: scaling.scale_f_half(db, 3, 12.0), "index 3 out of range")


def test_scaling_results_are_checked_before_anything_changes(feline_db):
    before = fiber_state(feline_db)
    changes = scaling.scale_f_half(feline_db, 0, 12.0, True)
    tampered = [*changes[:-1], Change(0, changes[-1].key, changes[-1].old, 1e7)]  # ch3 out of bounds
    with pytest.raises(EditError, match="auto-scaling would set ch3 of fibre type 'SS' out of bounds"):
        commands.ApplyChanges(feline_db, tampered).apply()
    with pytest.raises(ScalingError):
        scaling.apply_changes(feline_db, tampered)
    assert fiber_state(feline_db) == before
    ok = commands.ApplyChanges(feline_db, changes)
    ok.apply()
    assert feline_db.types[0]["f_half_pps"] == 12.0
    ok.revert()
    assert fiber_state(feline_db) == before


def test_apply_changes_undo_restores_the_values_held_not_the_stale_old(feline_db):
    before = fiber_state(feline_db)
    stale = [Change(0, "tf1_ms", 1.0, 40.0), Change(0, "tf1_ms", 2.0, 41.0)]  # old values are wrong
    cmd = commands.ApplyChanges(feline_db, stale)
    cmd.apply()
    assert feline_db.types[0]["tf1_ms"] == 41.0
    cmd.revert()
    assert fiber_state(feline_db) == before


def test_recomputed_v_half_is_never_infinite(feline_db):
    ss = feline_db.types[0]
    ss.values.update(vmax_l0_per_s=-1e300, cv0=-2.0000000000000004, cv1=0.0)  # 1e300/4.4e-16 overflows
    assert ss.recomputed_v_half() is None
    assert feline_db.recompute_v_half(0) == []
    assert math.isfinite(ss["v_half_l0_per_s"])


# ----------------------------------------------------------------------------------- renames
def test_rename_onto_a_name_in_use_is_refused_on_the_shipped_hindlimb(hindlimb):
    fdb, mdb = hindlimb
    before = state(fdb, mdb)
    with pytest.raises(EditError, match="exists already"):
        commands.SetTypeValue(fdb, fdb.type_index("S"), "name", "SS").apply()
    assert state(fdb, mdb) == before


def test_undo_of_a_rename_onto_a_name_in_use_restores_every_composition(hindlimb):
    """The domain allows a rename onto a used name (only edits refuse it); undo still restores exactly
    the compositions it renamed, not every composition that has the name afterwards."""
    fdb, mdb = hindlimb
    before, before_text = state(fdb, mdb), texts(fdb, mdb)
    record = fdb.rename_type(fdb.type_index("S"), "SS")
    assert compositions(mdb)["tibialis_anterior"] == ["SS", "F"]
    fdb.undo_rename(record)
    assert compositions(mdb)["soleus"] == ["SS"]
    assert compositions(mdb)["medial_gastrocnemius"] == ["SS", "F"]
    assert compositions(mdb)["tibialis_anterior"] == ["S", "F"]
    assert state(fdb, mdb) == before and texts(fdb, mdb) == before_text


def test_rename_onto_a_name_a_deleted_type_left_in_compositions(hindlimb):
    fdb, mdb = hindlimb
    start, start_text = state(fdb, mdb), texts(fdb, mdb)
    history = History()
    history.do(commands.RemoveType(fdb, fdb.type_index("SS")))  # soleus, gastrocnemii, plantaris keep "SS"
    history.do(commands.SetTypeValue(fdb, fdb.type_index("S"), "name", "SS"))
    after, after_text = state(fdb, mdb), texts(fdb, mdb)
    assert all(names[0] == "SS" for names in compositions(mdb).values())
    assert mdb.unsaved_type_renames
    history.undo()
    assert compositions(mdb)["soleus"] == ["SS"]  # was "SS" (the deleted type's) before the rename
    assert compositions(mdb)["plantaris"] == ["SS", "F"]
    assert compositions(mdb)["caudofemoralis"] == ["S", "F"]
    assert not mdb.unsaved_type_renames
    history.undo()
    assert state(fdb, mdb) == start and texts(fdb, mdb) == start_text
    history.redo()
    history.redo()
    assert state(fdb, mdb) == after and texts(fdb, mdb) == after_text


def test_rename_conflicts_and_several_muscle_databases():
    """Constructed: muscle A uses S, B uses X (a name no type has), C uses both; two muscle databases
    follow the same fibre-type database."""
    fdb = storage.load_fiber_db(DATABASES / "human.yaml")
    mdbs = []
    for _ in range(2):
        mdb = MuscleDatabase(fdb, "human.yaml")
        for row, name in enumerate("ABC"):
            mdb.insert_muscle(row, Muscle(name, 10.0, 5.0, 10.0, 16.0))
        mdb.set_composition(0, "S", 1.0, 3)
        mdb.set_composition(1, "S", 0.5, 2)
        mdb.set_composition(1, "F", 0.5, 2)
        mdb.set_composition(2, "SS", 0.4, 2)
        mdb.set_composition(2, "S", 0.6, 2)
        mdbs.append(mdb)
    for mdb in mdbs:
        mdb.muscles[1].composition = {
            "X" if k == "S" else k: c for k, c in mdb.muscles[1].composition.items()
        }
        mdb.muscles[2].composition["X"] = mdb.muscles[2].composition["SS"].copy()
    start = state(fdb, *mdbs)
    history = History()
    history.do(commands.SetTypeValue(fdb, fdb.type_index("S"), "name", "X"))
    for mdb in mdbs:
        assert compositions(mdb) == {"A": ["X"], "B": ["X", "F"], "C": ["SS", "S", "X"]}  # C: conflict
    after = state(fdb, *mdbs)
    history.do(commands.SetTypeValue(fdb, fdb.type_index("X"), "name", "S2"))
    for mdb in mdbs:
        assert compositions(mdb) == {"A": ["S2"], "B": ["S2", "F"], "C": ["SS", "S", "S2"]}
    history.undo()
    assert state(fdb, *mdbs) == after
    history.undo()
    assert state(fdb, *mdbs) == start
    for mdb in mdbs:
        assert compositions(mdb) == {"A": ["S"], "B": ["X", "F"], "C": ["SS", "S", "X"]}
    history.redo()
    assert state(fdb, *mdbs) == after


def test_swapping_two_names_through_a_third_and_back(hindlimb):
    fdb, mdb = hindlimb
    start = state(fdb, mdb)
    swap = commands.Macro(
        "Swap",
        [
            commands.SetTypeValue(fdb, 0, "name", "tmp"),
            commands.SetTypeValue(fdb, 1, "name", "SS"),
            commands.SetTypeValue(fdb, 0, "name", "S"),
        ],
    )
    swap.apply()
    assert fdb.names() == ["S", "SS", "F"]
    assert compositions(mdb)["soleus"] == ["S"] and compositions(mdb)["tibialis_anterior"] == ["SS", "F"]
    swap.revert()
    assert state(fdb, mdb) == start


def test_rename_follows_through_retarget_and_back(hindlimb):
    fdb, mdb = hindlimb
    start = state(fdb, mdb)
    other = fdb.copy()
    history = History()
    history.do(commands.SetTypeValue(fdb, 1, "name", "slow"))
    history.do(commands.Retarget(mdb, other, "other.yaml", {"slow": "S"}))
    history.do(commands.SetTypeValue(fdb, 0, "name", "soleus_type"))  # no longer followed
    assert compositions(mdb)["soleus"] == ["SS"]
    for _ in range(3):
        history.undo()
    assert state(fdb, mdb) == start and mdb.fiber_db is fdb


def test_import_with_fl_rescale_refuses_an_omega_out_of_bounds(feline_db):
    feline_db.set_type_value(2, "omega", 0.3)  # legal; 2.4 -> 10 µm takes it below 0
    target = FiberTypeDatabase({"sarcomere_length_um": 10.0})
    with pytest.raises(EditError, match=r"fibre type 'F': the FL rescale gives ω must be .*got -0.1255"):
        commands.ImportTypes(target, feline_db, ["SS", "F"], rescale_fl=True).apply()
    assert target.names() == []
    commands.ImportTypes(target, feline_db, ["SS", "F"], rescale_fl=False).apply()
    assert target.names() == ["SS", "F"]
