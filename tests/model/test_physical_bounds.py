"""Physical bounds of every parameter, declared once in the schema (``Param.lower/upper``, ``reason``,
``typical``), and the places that enforce them: cell parsing, validation (errors outside the bounds,
warnings outside the physiological range), the compile step, and the loaders' refusal of files that are
not regular or too large. Each test names the value that must be refused."""

from __future__ import annotations

import math
import os
from pathlib import Path

import pytest

from vm_studio.model import derived, schema, storage, validation
from vm_studio.model.compile import compile_fiber, compile_muscle
from vm_studio.model.errors import VMFileError

DATABASES = Path(__file__).resolve().parents[2] / "databases"
NUMERIC = [p for p in schema._TABLE if p.kind != "str" and p.group != "derived"]


def _errors(issues):
    return [i for i in issues if i.severity == "error"]


def _warnings(issues):
    return [i for i in issues if i.severity == "warning"]


# ---------------------------------------------------------------------------- the declarations
@pytest.mark.parametrize("p", NUMERIC, ids=lambda p: f"{p.group}.{p.key}")
def test_every_numeric_parameter_has_finite_bounds_and_a_reason(p):
    assert p.lower is not None and p.upper is not None, "unbounded: 1e308 would be accepted"
    assert math.isfinite(p.lower) and math.isfinite(p.upper) and p.lower < p.upper
    assert p.reason, "the bound error must say why"
    assert not p.in_bounds(1e308) and not p.in_bounds(-1e308)
    if p.typical is not None:
        lo, hi = p.typical
        assert p.in_bounds(lo) and p.in_bounds(hi), "the physiological range lies inside the bounds"


#: Shipped muscles whose fascicle Lmax lies outside the typical 1.0-1.6 L0: their path Lmax is arm26's
#: maximal musculotendon length over its coordinate ranges (shoulder -90..180 deg), and Holzbaur's medial
#: triceps works on its ascending limb. Legal values, reported as warnings.
KNOWN_LMAX_WARNINGS = {"human_arm.yaml": {"triceps_long", "biceps_short", "triceps_medial"}}


@pytest.mark.parametrize("name", ["human.yaml", "feline.yaml", "human_arm.yaml", "feline_hindlimb.yaml"])
def test_shipped_databases_are_inside_every_bound_and_range(name):
    db = storage.load_database(DATABASES / name)
    if isinstance(db, storage.MuscleDatabase):
        issues = validation.validate_fiber_db(db.fiber_db) + validation.validate_muscle_db(db)
    else:
        issues = validation.validate_fiber_db(db)
    assert not _errors(issues)
    warned = {(i.location.get("muscle"), i.location.get("field")) for i in issues}
    assert warned == {(m, "fascicle_lmax_l0") for m in KNOWN_LMAX_WARNINGS.get(name, set())}


def test_new_fibre_type_defaults_are_inside_the_bounds():
    for p in (*schema.FIRST_LEVEL, *schema.COEFFICIENTS):
        if p.kind == "str" or p.key in ("v_half_l0_per_s", "f_half_pps"):
            continue  # blank first-level cells (0) are filled in by the user
        assert p.in_bounds(float(p.default)), p.key


# ---------------------------------------------------------------------------- messages
def test_bound_error_names_symbol_value_range_unit_and_reason():
    with pytest.raises(ValueError) as info:
        schema.parse_value("tf2_ms", "1e308")
    text = str(info.value)
    assert text.startswith("Tf2 must be in [0, 10000] ms, got 1e+308: ")
    assert "rise time constant" in text


@pytest.mark.parametrize(
    "key, text",
    [
        ("af", "1e308"),
        ("tf2_ms", "1e308"),
        ("beta", "1e308"),
        ("rank", "1e20"),
        ("specific_tension_n_per_cm2", "1e308"),
        ("ct", "0"),
        ("ct", "1e-300"),
        ("kt", "1e-300"),
        ("k1", "0"),
        ("cy", "2"),
        ("f_half_pps", "-1"),
        ("nf0", "0"),
        ("rho", "0"),
    ],
)
def test_meaningless_values_are_refused_in_cells(key, text):
    with pytest.raises(ValueError, match="must be"):
        schema.parse_value(key, text)


def test_ur_of_1e_9_is_refused_in_a_cell():
    with pytest.raises(ValueError, match=r"Ur must be in \[0.01, 1\)"):
        schema.parse_value("ur", "1e-9", group="muscle")


@pytest.mark.parametrize("text", ["1" * 5000, "x" * 500, "1e309", "nan", "-inf"])
def test_cell_messages_quote_at_most_a_short_excerpt(text):
    with pytest.raises(ValueError) as info:
        schema.parse_value("omega", text)
    assert len(str(info.value)) < 120


def test_huge_integer_value_is_a_clear_error():
    with pytest.raises(ValueError, match="finite"):
        schema.parse_value("omega", 10**400)


# ---------------------------------------------------------------------------- validation
def test_check_errors_for_what_the_equations_cannot_take(human_db):
    s = human_db.type_index("S")
    human_db.set_type_value(s, "af", 1e308)
    human_db.globals["ct"] = 0.0
    human_db.globals["specific_tension_n_per_cm2"] = 1e308
    errors = _errors(validation.validate_fiber_db(human_db))
    fields = {(e.location.get("type") or e.location.get("global"), e.location["field"]) for e in errors}
    assert {("S", "af"), ("ct", "ct"), ("specific_tension_n_per_cm2", "specific_tension_n_per_cm2")} <= fields


def test_physiological_range_gives_a_warning_not_an_error(human_db):
    s = human_db.type_index("S")
    human_db.set_type_value(s, "tf1_ms", 700.0)  # legal, outside the 1-500 ms of the help
    issues = validation.validate_fiber_db(human_db)
    assert not _errors(issues)
    (w,) = _warnings(issues)
    assert w.location == {"type": "S", "index": s, "field": "tf1_ms"}
    assert "Tf1 = 700 ms is outside the physiological range 1 to 500 ms" in w.message


def test_fascicle_lmax_below_1_l0_is_a_warning_and_below_zero_an_error(muscle_db):
    row = 0
    m = muscle_db.muscles[row]
    tendon_cm = derived.tendon_length_at_lmax_cm(m, muscle_db.fiber_db)
    m.path_lmax_cm = tendon_cm + 0.47 * m.l0_cm  # fascicle Lmax 0.47 L0
    issues = validation.validate_muscle(muscle_db, row)
    (w,) = [i for i in issues if i.location.get("field") == "fascicle_lmax_l0"]
    assert (
        w.severity == "warning"
        and "Fascicle Lmax = 0.47 L0 is outside the physiological range 1 to 1.6 L0" in (w.message)
    )
    m.path_lmax_cm = tendon_cm - 0.1 * m.l0_cm
    (e,) = [
        i for i in validation.validate_muscle(muscle_db, row) if i.location.get("field") == "fascicle_lmax_l0"
    ]
    assert e.severity == "error" and "too short for the tendon" in e.message


@pytest.mark.parametrize("key", ["ct", "kt", "k1"])
@pytest.mark.parametrize("value", [0.0, 1e-300, -1.0])
def test_validation_never_raises_on_zero_stiffness_globals(muscle_db, key, value):
    muscle_db.fiber_db.globals[key] = value
    issues = validation.validate_fiber_db(muscle_db.fiber_db) + validation.validate_muscle_db(muscle_db)
    assert any(i.location.get("global") == key and i.severity == "error" for i in issues)
    assert math.isnan(derived.fascicle_lmax_l0(muscle_db.muscles[0], muscle_db.fiber_db)) or value > 0


# ---------------------------------------------------------------------------- what runs is valid
def test_compile_muscle_refuses_with_the_check_messages():
    db = storage.load_muscle_db(DATABASES / "human_arm.yaml")
    f = db.fiber_db.type_index("F")
    db.fiber_db.set_type_value(f, "rho", 0.0)
    with pytest.raises(validation.InvalidModelError) as info:
        compile_muscle(db, "brachialis")
    expected = [i.message for i in _errors(validation.validate_fiber_db(db.fiber_db))]
    assert [i.message for i in info.value.issues] == expected
    assert "fibre type F: ρ must be in [0.01, 50], got 0" in str(info.value)


def test_compile_muscle_ignores_errors_of_unused_types():
    db = storage.load_muscle_db(DATABASES / "human_arm.yaml")
    db.fiber_db.set_type_value(db.fiber_db.type_index("SS"), "rho", 0.0)  # no arm muscle uses SS
    assert compile_muscle(db, "brachialis").n_units > 0


def test_compile_muscle_refuses_a_duplicate_name():
    db = storage.load_muscle_db(DATABASES / "human_arm.yaml")
    db.muscles[1].name = db.muscles[0].name
    with pytest.raises(validation.InvalidModelError, match="is used by rows 1 and 2"):
        compile_muscle(db, 0)


def test_compile_fiber_refuses_fmin_above_fmax(human_db):
    s = human_db.type_index("S")
    human_db.set_type_value(s, "fmin_f05", 3.0)
    with pytest.raises(validation.InvalidModelError, match=r"fmin \(3\) must be below fmax \(2\)"):
        compile_fiber(human_db, "S")
    assert compile_fiber(human_db, "F").name == "F"


def test_invalid_model_error_message_is_one_line_and_bounded():
    db = storage.load_muscle_db(DATABASES / "human_arm.yaml")
    for ft in db.fiber_db.types:
        for key in ("rho", "omega", "nf0"):
            ft.values[key] = 0.0
    with pytest.raises(validation.InvalidModelError) as info:
        validation.require_valid(db, "arm.yaml")
    text = str(info.value)
    assert "\n" not in text and "and 4 more" in text and text.startswith("arm.yaml: 9 validation errors")


# ---------------------------------------------------------------------------- loaders
def test_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "db.yaml"
    os.mkfifo(fifo)
    with pytest.raises(VMFileError, match="not a regular file"):
        storage.load_database(fifo)


def test_device_is_refused():
    with pytest.raises(VMFileError, match="not a regular file"):
        storage.load_fiber_db("/dev/zero")


def test_numbers_of_more_than_1000_characters_are_refused(tmp_path):
    text = (DATABASES / "human.yaml").read_text().replace("rank: 1", "rank: " + "1" * 5000, 1)
    expected = r"a number written with 5000 characters.*expected: a number of at most 1000 characters"
    with pytest.raises(VMFileError, match=expected) as info:
        storage.loads_fiber_db(text, tmp_path / "x.yaml")
    assert info.value.line is not None


def test_a_foreign_file_is_never_quoted(tmp_path):
    secret = tmp_path / "notes.txt"
    secret.write_text("my password is hunter2\n")
    muscles = (DATABASES / "human_arm.yaml").read_text()
    muscles = muscles.replace("fiber_type_database: human.yaml", f"fiber_type_database: {secret}")
    path = tmp_path / "arm.yaml"
    path.write_text(muscles)
    with pytest.raises(VMFileError) as info:
        storage.load_muscle_db(path)
    assert "hunter2" not in str(info.value) and "not a VM Studio file" in str(info.value)


def test_leftover_temporaries_of_killed_saves_are_removed(tmp_path, human_db):
    target = tmp_path / "types.yaml"
    left = [tmp_path / ".types.yaml.k1ll3d_x.tmp", tmp_path / ".types.yaml.abcdefgh.tmp"]
    others = [tmp_path / ".other.yaml.abcdefgh.tmp", tmp_path / ".types.yaml.notours.tmp"]
    for f in left + others:
        f.write_text("partial")
    storage.save_fiber_db(human_db, target)
    assert not any(f.exists() for f in left)
    assert all(f.exists() for f in others)
    assert storage.load_fiber_db(target).types[0].name == human_db.types[0].name


def test_help_page_ranges_are_the_schema_ranges():
    page = (Path(__file__).resolve().parents[2] / "resources" / "help" / "parameters.md").read_text()
    start = page.index(schema.BOUNDS_BEGIN)
    end = page.index(schema.BOUNDS_END) + len(schema.BOUNDS_END) + 1
    assert page[start:end] == schema.bounds_markdown(), (
        'regenerate: python -c "from vm_studio.model.schema import write_bounds_help; write_bounds_help()"'
    )
