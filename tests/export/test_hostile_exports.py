"""Exports that cannot be turned against the user.

- Muscle names are text: they enter generated source only as ``repr`` data or through
  ``templates.docstring_text``, so no name can end a docstring, start an escape or run code when a block
  package or an FMU is built, imported or simulated; every such name exports to blocks that import, run
  and know their name.
- ``--update`` writes only plain file names inside the export folder: a manifest whose block keys,
  ``file`` or ``class`` fields are anything else, or that is not the documented schema, is refused with
  a message naming the field, before any file is written.
"""

from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from vm_studio.export.package import ExportError, export_blocks, read_manifest, update_export
from vm_studio.export.templates import docstring_text, printable_text
from vm_studio.model.storage import load_muscle_db

REPO = Path(__file__).resolve().parents[2]
ARM_DB = REPO / "databases" / "human_arm.yaml"
FIBER_DB = REPO / "databases" / "human.yaml"

#: Names that tried to break out of a docstring or a string, or to put bytes source cannot hold.
HOSTILE_NAMES = [
    'brachialis""";__import__("os").system("touch PWNED");"""',
    'x"";__import__("os").system("touch PWNED")#',
    "y''';__import__('os').system('touch PWNED');'''",
    'ends with quote"',
    'back\\slash"',
    "trailing backslash \\",
    "nul\x00name",
    "line\nbreak\r\u2028 \u00fc \u65e5",
    "\\N{BULLET} \\x41 \\u0041",
    "{__import__('os').system('touch PWNED')}",
    "\t\x1b[31mred",
    "evil # @@CLASS@@ x",
    "sur\ud800rogate",
]


def _hostile_db(tmp_path: Path, names) -> Path:
    data = yaml.safe_load(ARM_DB.read_text(encoding="utf-8"))
    base = next(m for m in data["muscles"] if m["name"] == "brachialis")
    data["muscles"] = [dict(copy.deepcopy(base), name=n) for n in names]
    data["fiber_type_database"] = str(FIBER_DB)
    path = tmp_path / "hostile.yaml"
    path.write_text(yaml.safe_dump(data, allow_unicode=True), encoding="utf-8")
    return path


def _tree(root: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(root)): p.read_bytes()
        for p in sorted(root.rglob("*"))
        if p.is_file() and "__pycache__" not in p.parts
    }


@settings(max_examples=400, deadline=None)
@given(st.text(alphabet=st.characters(codec=None), max_size=40))
def test_docstring_text_cannot_leave_the_docstring(text):
    source = '"""block "' + docstring_text(text) + '" (exported)"""'
    code = compile(source, "<generated>", "eval")
    assert eval(code) == f'block "{printable_text(text)}" (exported)'
    assert "\n" not in printable_text(text) and "\x00" not in printable_text(text)


def test_hostile_names_export_to_blocks_that_import_and_run(tmp_path):
    db = load_muscle_db(_hostile_db(tmp_path, HOSTILE_NAMES))
    out = tmp_path / "hostile_blocks"
    report = export_blocks(db, out)
    assert sorted(report.added) == sorted(HOSTILE_NAMES)
    assert "\x00" not in report.summary() and "\x1b" not in report.summary()
    script = (
        "import json, sys, hostile_blocks as p\n"
        "rows = []\n"
        "for name in p.BLOCKS:\n"
        "    cls = p.get_block(name); b = cls(); b.reset(path_length_m=0.14)\n"
        "    f = b.step(0.001, 0.5, 0.14)\n"
        "    rows.append([name, cls.muscle_name, f, cls.__doc__ or ''])\n"
        "print(json.dumps(rows))\n"
    )
    env = dict(os.environ, VM_STUDIO_NO_NUMBA="1", PYTHONPATH=str(tmp_path))
    done = subprocess.run(
        [sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    rows = json.loads(done.stdout)
    assert sorted(r[0] for r in rows) == sorted(HOSTILE_NAMES)
    for name, muscle_name, force, doc in rows:
        assert muscle_name == name
        assert force > 0.0
        assert printable_text(name) in doc, f"the class docstring of {name!r} does not show the name"
    assert not list(tmp_path.rglob("PWNED")), "a muscle name ran code"


def test_a_too_long_name_is_refused_at_export_not_at_update(tmp_path):
    db = load_muscle_db(_hostile_db(tmp_path, ["a" * 230]))
    with pytest.raises(ExportError, match="longer than 200 characters"):
        export_blocks(db, tmp_path / "long_blocks")
    assert not (tmp_path / "long_blocks").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_warnings_with_control_characters_reach_the_terminal_escaped(tmp_path):
    data = yaml.safe_load(ARM_DB.read_text(encoding="utf-8"))
    base = next(m for m in data["muscles"] if m["name"] == "brachialis")
    evil = copy.deepcopy(base)
    evil["name"] = "\x1b[2J\x1b[31mEVIL\x1b]0;pwn\x07"
    compositions = evil["composition"]
    for comp in compositions.values() if isinstance(compositions, dict) else compositions:
        comp["fraction"] = comp["fraction"] * 0.9
    data["muscles"] = [evil]
    data["fiber_type_database"] = str(FIBER_DB)
    path = tmp_path / "warn.yaml"
    path.write_text(yaml.safe_dump(data, allow_unicode=True), encoding="utf-8")
    db = load_muscle_db(path)
    try:
        report = export_blocks(db, tmp_path / "warn_blocks", force=True)
        text = report.summary()
    except ExportError as exc:
        text = str(exc)
    assert "\x1b" not in text and "\x07" not in text
    assert "\\x1b" in text


def test_update_with_hostile_names_runs_nothing(tmp_path):
    db = load_muscle_db(_hostile_db(tmp_path, HOSTILE_NAMES[:3]))
    out = tmp_path / "hostile_blocks"
    export_blocks(db, out)
    db.muscles[0].l0_cm = db.muscles[0].l0_cm * 1.01
    report = update_export(db, out)
    assert len(report.replaced) == 1 and len(report.unchanged) == 2
    assert not list(tmp_path.rglob("PWNED"))


def test_fmu_of_a_hostile_name_builds_loads_and_runs_no_code(tmp_path):
    pytest.importorskip("pythonfmu")
    pytest.importorskip("fmpy")
    from vm_studio.export.fmu import export_fmus

    names = [HOSTILE_NAMES[0], "nul\x00name\nline"]
    db = load_muscle_db(_hostile_db(tmp_path, names))
    fmus = export_fmus(db, tmp_path / "fmus", names)
    assert not list(tmp_path.rglob("PWNED")), "the FMU build ran code from a muscle name"
    script = (
        "import sys, fmpy\n"
        "from fmpy.validation import validate_fmu\n"
        "for f in sys.argv[1:]:\n"
        "    assert not validate_fmu(f), validate_fmu(f)\n"
        "    r = fmpy.simulate_fmu(f, stop_time=0.02, output_interval=0.001)\n"
        "    assert r['force_n'][-1] > 0\n"
        "    print(fmpy.read_model_description(f).description)\n"
    )
    env = dict(os.environ, VM_STUDIO_NO_NUMBA="1")
    done = subprocess.run(
        [sys.executable, "-c", script, *map(str, fmus)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert "nul\\x00name\\x0aline" in done.stdout
    assert not list(tmp_path.rglob("PWNED")), "loading the FMU ran code from a muscle name"


# ------------------------------------------------------------------------------------------ manifest
@pytest.fixture
def export_dir(tmp_path):
    db = load_muscle_db(ARM_DB)
    nest = tmp_path / "a" / "b" / "c"
    nest.mkdir(parents=True)
    out = nest / "arm_blocks"
    export_blocks(db, out, muscle_names=["brachialis"])
    return db, out


def _edit_manifest(out: Path, edit) -> None:
    path = out / "vm_studio_manifest.json"
    manifest = json.loads(path.read_text(encoding="utf-8"))
    edit(manifest)
    path.write_text(json.dumps(manifest), encoding="utf-8")


def _rename_key(key, **fields):
    def edit(m):
        entry = m["blocks"].pop("brachialis")
        m["blocks"][key] = dict(entry, **fields)

    return edit


def _set_entry(**fields):
    def edit(m):
        m["blocks"]["brachialis"].update(fields)

    return edit


MANIFEST_ATTACKS = {
    "key climbs three folders": (_rename_key("../../../victim_deep"), "not a plain block module name"),
    "key is absolute": (_rename_key("/tmp/victim_abs"), "not a plain block module name"),
    "key has a dot": (_rename_key("victim.pkg"), "not a plain block module name"),
    "key is a keyword": (_rename_key("class"), "not a plain block module name"),
    "key is reserved": (_rename_key("__init__"), "not a plain block module name"),
    "file climbs": (_set_entry(file="../../../victim_deep.py"), "expected 'brachialis.py'"),
    "class is a number": (_set_entry(**{"class": "123"}), "expected 'Brachialis'"),
    "class is code": (_set_entry(**{"class": "A(object): pass\nimport os#"}), "expected 'Brachialis'"),
    "class is a keyword": (_set_entry(**{"class": "None"}), "expected 'Brachialis'"),
    "class is reserved": (_set_entry(**{"class": "PARAMETERS"}), "expected 'Brachialis'"),
    "class shadows a module name": (_set_entry(**{"class": "parameters"}), "expected 'Brachialis'"),
    "class is a dunder": (_set_entry(**{"class": "__spec__"}), "expected 'Brachialis'"),
    "class is a list": (_set_entry(**{"class": ["A"]}), "expected 'Brachialis'"),
    "muscle is a number": (_set_entry(muscle=7), "is not a muscle name"),
    "f0 is text": (_set_entry(f0_n="big"), "expected a number"),
    "n_units is a float": (_set_entry(n_units=2.5), "expected an integer"),
    "issues hold numbers": (_set_entry(issues=[1, 2]), "expected a list of text"),
    "entry is text": (lambda m: m["blocks"].update(brachialis="x"), "expected an object"),
    "blocks is a list": (lambda m: m.update(blocks=[]), "no 'blocks' table"),
    "history is text": (lambda m: m.update(history="x"), "'history'"),
    "created is a number": (lambda m: m.update(created=5), "'created'"),
}


@pytest.mark.parametrize("attack", sorted(MANIFEST_ATTACKS))
def test_update_refuses_a_manifest_outside_the_schema(export_dir, attack):
    db, out = export_dir
    edit, message = MANIFEST_ATTACKS[attack]
    victim = out.parents[2] / "victim_deep.py"
    victim.write_text("precious = True\n", encoding="utf-8")
    (out.parents[2] / "victim_deep").mkdir()
    _edit_manifest(out, edit)
    before, outside = _tree(out), _tree(out.parents[2])
    with pytest.raises(ExportError) as info:
        update_export(db, out)
    text = str(info.value) + " " + " ".join(info.value.problems)
    assert message in text
    assert _tree(out) == before, "a refused update changed the export"
    assert _tree(out.parents[2]) == outside, "a refused update wrote outside the export"
    assert len(text) < 2000


def test_deep_or_huge_manifests_are_refused_with_a_message(export_dir):
    db, out = export_dir
    path = out / "vm_studio_manifest.json"
    path.write_text('{"format": "vm-studio-block-export", "blocks": ' + "[" * 100_000 + "]" * 100_000 + "}")
    with pytest.raises(ExportError, match="nested too deeply"):
        update_export(db, out)
    with open(path, "wb") as fh:
        fh.truncate(17 * 1024 * 1024)
    with pytest.raises(ExportError, match="larger than 16 MiB"):
        read_manifest(out)


def test_update_refuses_a_block_file_that_is_a_symlink(export_dir, tmp_path):
    db, out = export_dir
    victim = tmp_path / "victim.py"
    victim.write_text("precious = True\n", encoding="utf-8")
    (out / "brachialis.py").unlink()
    (out / "brachialis.py").symlink_to(victim)
    db.muscles[0].l0_cm = db.muscles[0].l0_cm  # same parameters; the target must still be refused
    with pytest.raises(ExportError, match="symbolic link"):
        update_export(db, out, muscle_names=["brachialis"])
    assert victim.read_text(encoding="utf-8") == "precious = True\n"


def test_cli_update_attack_gives_one_error_and_no_traceback(export_dir):
    _db, out = export_dir
    _edit_manifest(out, _rename_key("../../../victim_deep"))
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "vm_studio",
            "export",
            str(ARM_DB),
            "--muscle",
            "brachialis",
            "--output",
            str(out),
            "--update",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode != 0
    assert "Traceback" not in done.stderr
    assert "not a plain block module name" in done.stderr
    assert not (out.parents[2] / "victim_deep.py").exists()
