"""Storage (spec 3.5 "Files"): round trips, atomic saves, and hostile input."""

import os
import textwrap
from pathlib import Path

import pytest
import yaml

from vm_studio.model import storage, validation
from vm_studio.model.errors import VMFileError
from vm_studio.model.fibertypes import FiberType

from .conftest import DATABASES

SHIPPED_FIBER = ["human.yaml", "feline.yaml"]
EXAMPLE_MUSCLE = ["human_arm.yaml", "feline_hindlimb.yaml"]


@pytest.mark.parametrize("name", SHIPPED_FIBER)
def test_fiber_db_round_trip_is_identity(tmp_path, name):
    db = storage.load_fiber_db(DATABASES / name)
    assert db.load_notes == []  # stored V0.5 equals the recomputed one (spec 2.5)
    assert validation.validate_fiber_db(db) == []
    out = tmp_path / name
    storage.save_fiber_db(db, out)
    db2 = storage.load_fiber_db(out)
    assert db2.content_equal(db)
    storage.save_fiber_db(db2, tmp_path / "again.yaml")
    assert (tmp_path / "again.yaml").read_text() == out.read_text()  # text fixed point too
    assert db2.types[0].values == db.types[0].values  # exact floats, not approx


@pytest.mark.parametrize("name", EXAMPLE_MUSCLE)
def test_example_muscle_db_round_trip(tmp_path, name):
    path = DATABASES / name
    assert path.is_file(), f"shipped database {path} is missing"
    db = storage.load_muscle_db(path)
    assert db.fiber_db.path.name in SHIPPED_FIBER and len(db.muscles) > 0
    out = tmp_path / name
    storage.save_muscle_db(db, out)
    assert db.fiber_db_path == os.path.relpath(DATABASES / db.fiber_db.path.name, tmp_path)
    db2 = storage.load_muscle_db(out)
    assert db2.content_equal(db)
    assert validation.errors(validation.validate_muscle_db(db2)) == []


def test_floats_and_comments_round_trip(tmp_path, muscle_db):
    muscle_db.comments = "line one\n  indented: not a key\n# not a comment\n"
    muscle_db.set_unit_pcsa(0, "S", 2, 0.1 + 0.2)  # 0.30000000000000004
    muscle_db.set_value(0, "mass_g", 1e-5)
    muscle_db.set_value(1, "comments", "quote ' and \" and unicode µm²")
    storage.save_fiber_db(muscle_db.fiber_db, tmp_path / "human.yaml")
    storage.save_muscle_db(muscle_db, tmp_path / "arm.yaml")
    assert muscle_db.fiber_db_path == "human.yaml"
    back = storage.load_muscle_db(tmp_path / "arm.yaml")
    assert back.content_equal(muscle_db)
    assert back.muscles[0].composition["S"].unit_pcsa[2] == 0.30000000000000004
    assert back.muscles[0].composition["S"].method == "manual"
    assert back.comments == muscle_db.comments


def test_composition_without_unit_pcsa_is_apportioned(tmp_path, human_db):
    storage.save_fiber_db(human_db, tmp_path / "h.yaml")
    (tmp_path / "m.yaml").write_text(
        textwrap.dedent("""\
        format: vm-studio-muscles
        version: 1
        fiber_type_database: h.yaml
        default_apportion: equal
        muscles:
          - {name: a, mass_g: 100, l0_cm: 10, l0t_cm: 20, path_lmax_cm: 32,
             composition: {S: {fraction: 0.6, n_units: 5, method: default}, F: {fraction: 0.4, n_units: 2}}}
    """)
    )
    db = storage.load_muscle_db(tmp_path / "m.yaml")
    comp = db.muscles[0].composition
    assert comp["S"].unit_pcsa == pytest.approx([0.072, 0.096, 0.12, 0.144, 0.168], rel=1e-12)
    assert comp["F"].method == "equal" and comp["F"].unit_pcsa == pytest.approx([0.2, 0.2])
    assert db.muscles[0].ur == 0.8 and isinstance(db.muscles[0].mass_g, float)


def test_atomic_save_keeps_old_file_when_writing_fails(tmp_path, human_db, monkeypatch):
    target = tmp_path / "human.yaml"
    storage.save_fiber_db(human_db, target)
    before = target.read_bytes()
    human_db.set_global("c1", 99.0)

    def boom(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(storage.os, "replace", boom)
    with pytest.raises(OSError, match="No space"):
        storage.save_fiber_db(human_db, target)
    assert target.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["human.yaml"]  # no temporary file left behind


def test_atomic_save_serialisation_error_touches_nothing(tmp_path, human_db):
    target = tmp_path / "human.yaml"
    storage.save_fiber_db(human_db, target)
    before = target.read_bytes()
    human_db.types[0].values["omega"] = float("nan")  # bypassing the API on purpose
    with pytest.raises(ValueError, match="non-finite"):
        storage.save_fiber_db(human_db, target)
    assert target.read_bytes() == before and len(list(tmp_path.iterdir())) == 1


def test_trailing_blank_columns_are_dropped_on_save(tmp_path, human_db):
    human_db.insert_type(3, FiberType.blank())
    text = storage.dumps_fiber_db(human_db)
    assert len(storage.loads_fiber_db(text).types) == 3


# ----------------------------------------------------------------------------- hostile input
def _fiber_text(**replace):
    data = yaml.safe_load((DATABASES / "human.yaml").read_text())
    for dotted, value in replace.items():
        node = data
        *parents, last = dotted.split("__")
        for p in parents:
            node = node[int(p)] if p.isdigit() else node[p]
        if value is KeyError:
            del node[last]
        else:
            node[last] = value
    return yaml.safe_dump(data, sort_keys=False)


@pytest.mark.parametrize(
    ("replace", "field", "expected"),
    [
        ({"globals__c1": KeyError}, "globals.c1", "a number"),
        ({"fiber_types__1__f_half_pps": "fast"}, "fiber_types[1].f_half_pps", "a number"),
        (
            {"fiber_types__0__coefficients__omega": float("nan")},
            "fiber_types[0].coefficients.omega",
            "finite",
        ),
        ({"fiber_types__2__rank": 1.5}, "fiber_types[2].rank", "whole number"),
        ({"fiber_types__0__name": 7}, "fiber_types[0].name", "text"),
        ({"fiber_types__0__coefficients__omgea": 1.0}, "fiber_types[0].coefficients.omgea", "one of"),
        ({"fiber_types": {"S": 1}}, "fiber_types", "a list"),
        ({"format": "vm-studio-muscles"}, "format", "vm-studio-fiber-types"),
        ({"version": 2}, "version", "version <= 1"),
        ({"fiber_types__1__coefficients__tf1_ms": True}, "fiber_types[1].coefficients.tf1_ms", "a number"),
    ],
)
def test_malformed_fiber_files_give_one_clear_error(tmp_path, replace, field, expected):
    path = tmp_path / "bad.yaml"
    path.write_text(_fiber_text(**replace))
    with pytest.raises(VMFileError) as info:
        storage.load_fiber_db(path)
    err = info.value
    assert err.path == path.resolve() and err.field == field and expected in err.expected
    assert str(path.resolve()) in str(err) and field in str(err)
    assert err.line is not None and err.line >= 1


def test_error_line_numbers_point_at_the_field(tmp_path):
    text = (DATABASES / "human.yaml").read_text().replace("tf2_ms: 22.7", "tf2_ms: .nan")
    line = next(i for i, ln in enumerate(text.splitlines(), 1) if "tf2_ms: .nan" in ln)
    with pytest.raises(VMFileError) as info:
        storage.loads_fiber_db(text, tmp_path / "x.yaml")
    assert info.value.line == line and info.value.field == "fiber_types[1].coefficients.tf2_ms"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("format: vm-studio-fiber-types\nversion: 1\nglobals: !!python/object/apply:os.system [ls]\n", "tag"),
        ("format: vm-studio-fiber-types\nversion: 1\nglobals: !custom {a: 1}\n", "tag"),
        ("format: vm-studio-fiber-types\nversion: 1\nversion: 1\n", "duplicate key"),
        ("format: [unclosed\n", "YAML"),
        ("", "empty"),
        ("- just\n- a list\n", "mapping"),
        ("version: 1\n", "format"),
    ],
)
def test_hostile_yaml_is_refused(tmp_path, text, message):
    path = tmp_path / "evil.yaml"
    path.write_text(text)
    with pytest.raises(VMFileError, match=message) as info:
        storage.load_fiber_db(path)
    assert info.value.path == path.resolve()


def test_custom_tag_reports_its_line(tmp_path):
    with pytest.raises(VMFileError) as info:
        storage.loads_fiber_db(
            "format: vm-studio-fiber-types\nversion: 1\nglobals: !!python/name:os.system\n"
        )
    assert info.value.line == 3 and "custom tags" in info.value.expected


def test_oversized_file_is_refused_before_parsing(tmp_path):
    path = tmp_path / "huge.yaml"
    with open(path, "wb") as f:
        f.truncate(50 * 1024 * 1024)  # 50 MB (sparse)
    with pytest.raises(VMFileError, match="larger than the 20 MB limit"):
        storage.load_fiber_db(path)
    with pytest.raises(VMFileError, match="limit"):
        storage.loads_fiber_types("x" * (storage.MAX_FILE_BYTES + 1))


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(VMFileError, match="not found"):
        storage.load_fiber_db(tmp_path / "nope.yaml")
    (tmp_path / "bin.yaml").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(VMFileError, match="UTF-8"):
        storage.load_fiber_db(tmp_path / "bin.yaml")


def _muscle_file(tmp_path, human_db, muscle_yaml):
    storage.save_fiber_db(human_db, tmp_path / "h.yaml")
    path = tmp_path / "m.yaml"
    path.write_text(
        "format: vm-studio-muscles\nversion: 1\nfiber_type_database: h.yaml\nmuscles:\n"
        + textwrap.indent(textwrap.dedent(muscle_yaml), "  ")
    )
    return path


M1 = "- {name: a, mass_g: 1, l0_cm: 1, l0t_cm: 1, path_lmax_cm: 3, composition: "


@pytest.mark.parametrize(
    ("muscle", "field", "expected"),
    [
        ("- {name: a, mass_g: 1, l0_cm: 1, l0t_cm: 1}\n", "muscles[0].path_lmax_cm", "a number"),
        (
            "- {name: a, mass_g: heavy, l0_cm: 1, l0t_cm: 1, path_lmax_cm: 3}\n",
            "muscles[0].mass_g",
            "a number",
        ),
        (
            M1 + "{S: {fraction: 0.5, n_units: 0}}}\n",
            "muscles[0].composition.S.n_units",
            "n_units >= 1",
        ),
        (
            M1 + "{S: {fraction: 1, n_units: 2, unit_pcsa: [0.5]}}}\n",
            "muscles[0].composition.S.unit_pcsa",
            "2 values",
        ),
        (
            M1 + "{S: {fraction: 1, n_units: 1, method: magic}}}\n",
            "muscles[0].composition.S.method",
            "one of",
        ),
        (
            M1 + "{S: {fraction: 1, n_units: 1, method: manual}}}\n",
            "muscles[0].composition.S.unit_pcsa",
            "manual",
        ),
    ],
)
def test_malformed_muscle_files(tmp_path, human_db, muscle, field, expected):
    path = _muscle_file(tmp_path, human_db, muscle)
    with pytest.raises(VMFileError) as info:
        storage.load_muscle_db(path)
    assert info.value.field == field and expected in info.value.expected and info.value.line == 5


def test_missing_linked_fiber_db(tmp_path):
    path = tmp_path / "m.yaml"
    path.write_text("format: vm-studio-muscles\nversion: 1\nfiber_type_database: gone.yaml\nmuscles: []\n")
    with pytest.raises(VMFileError, match=r"gone\.yaml") as info:
        storage.load_muscle_db(path)
    assert info.value.field == "fiber_type_database" and info.value.line == 3


def test_loadable_but_invalid_muscles_become_validation_issues(tmp_path, human_db):
    path = _muscle_file(
        tmp_path,
        human_db,
        """\
        - {name: a, mass_g: -5, l0_cm: 10, l0t_cm: 20, path_lmax_cm: 32, ur: 1.0,
           composition: {S: {fraction: 1, n_units: 2}}}
        - {name: a, mass_g: 5, l0_cm: 10, l0t_cm: 20, path_lmax_cm: 32,
           composition: {Q: {fraction: 1, n_units: 2, method: equal}}}
    """,
    )
    db = storage.load_muscle_db(path)  # loads: nothing here makes the file unreadable
    issues = validation.validate_muscle_db(db)
    by_field = {(i.location.get("row"), i.location.get("field")): i for i in issues}
    assert by_field[(0, "mass_g")].severity == "error"
    assert "Ur" in by_field[(0, "ur")].message and by_field[(0, "ur")].fixes
    assert (
        "duplicate" in by_field[(1, "name")].message
        or "used by rows 1 and 2" in by_field[(1, "name")].message
    )
    unknown = by_field[(1, "composition")]
    assert "'Q'" in unknown.message and unknown.severity == "error"


# ----------------------------------------------------------------------------- clipboard
def test_clipboard_fiber_types_and_muscles(human_db, muscle_db):
    text = storage.dumps_fiber_types(human_db.types[1:], sarcomere_length_um=2.7)
    content = storage.loads_clipboard(text)
    assert content.kind == "fiber_types" and content.sarcomere_length_um == 2.7
    assert content.items == human_db.types[1:]
    assert storage.loads_fiber_types(text) == human_db.types[1:]
    mtext = storage.dumps_muscles(muscle_db.muscles)
    assert storage.loads_muscles(mtext) == muscle_db.muscles
    with pytest.raises(VMFileError, match="not fibre types"):
        storage.loads_fiber_types(mtext)
    with pytest.raises(VMFileError, match="clipboard"):
        storage.loads_fiber_types("name: S\n")
    assert storage.fiber_type_from_mapping(human_db.types[2].to_dict())[0] == human_db.types[2]
    assert storage.muscle_from_mapping(muscle_db.muscles[0].to_dict()) == muscle_db.muscles[0]


def test_from_dict_errors_name_the_field(human_db):
    d = human_db.types[0].to_dict()
    d["coefficients"]["beta"] = "steep"
    with pytest.raises(VMFileError) as info:
        storage.fiber_type_from_mapping(d)
    assert info.value.field == "fiber_type.coefficients.beta" and info.value.path is None


def test_v_half_replaced_on_load_with_a_note(tmp_path):
    text = (DATABASES / "feline.yaml").read_text().replace("-0.515228426395939", "-0.51523")
    db = storage.loads_fiber_db(text, tmp_path / "f.yaml")
    assert db.types[0]["v_half_l0_per_s"] == -4.06 / 7.88
    assert len(db.load_notes) == 1 and "-0.51523" in db.load_notes[0]
    assert any("on load" in i.message for i in validation.validate_fiber_db(db))


def test_shipped_values_match_the_spec(human_db, feline_db):
    s, f, ss = (human_db.type_by_name(n) for n in ("S", "F", "SS"))
    assert (s["tf1_ms"], s["tf2_ms"], s["tf3_ms"], s["tf4_ms"]) == (34.3, 22.7, 47.0, 25.2)
    assert (ss["tf1_ms"], ss["omega"], ss["nf0"]) == (68.6, 1.12, 2.1) and "derived, not published" in ss[
        "comments"
    ]
    assert (
        f["v_half_l0_per_s"] == pytest.approx(-1.66971, abs=5e-6)
        and human_db.globals["viscosity_f0_s_per_l0"] == 0.01
    )
    assert (human_db.globals["k2"], human_db.globals["lr2"]) == (-21.0, 0.7)
    fss = feline_db.type_by_name("SS")
    assert fss["f_half_pps"] == 8.5 and "6 pps" in fss["comments"]
    assert feline_db.type_by_name("S")["v_half_l0_per_s"] == pytest.approx(-1.2123, abs=5e-5)
    assert "-1.7174" in feline_db.type_by_name("S")["comments"]
    for db in (human_db, feline_db):
        assert [t["fmin_f05"] for t in db.types] == [0.5] * 3 and [t["fmax_f05"] for t in db.types] == [
            2.0
        ] * 3
        assert [t["rank"] for t in db.types] == [1, 2, 3]


def test_unrounded_fixture_loads(human_db):
    from .conftest import FIXTURES

    db = storage.load_fiber_db(FIXTURES / "human_unrounded.yaml")
    assert db.type_by_name("S")["tf2_ms"] == 22.6667 and db.type_by_name("F")["omega"] == 0.74633
    assert round(db.type_by_name("S")["tf2_ms"], 1) == human_db.type_by_name("S")["tf2_ms"]


def test_path_is_a_folder(tmp_path):
    with pytest.raises(VMFileError, match="folder"):
        storage.load_fiber_db(Path(tmp_path))


def test_documented_examples_load(tmp_path):
    import re
    import shutil

    from .conftest import REPO

    blocks = re.findall(r"```yaml\n(.*?)```", (REPO / "docs" / "file-formats.md").read_text(), re.S)
    assert storage.loads_fiber_db(blocks[0]).names() == ["S"]
    shutil.copy(DATABASES / "human.yaml", tmp_path / "human.yaml")
    (tmp_path / "m.yaml").write_text(blocks[1])
    db = storage.load_muscle_db(tmp_path / "m.yaml")
    assert validation.validate_muscle_db(db) == []
