"""Export layout, manifest, rebuild and bad input."""

from __future__ import annotations

import contextlib
import importlib
import json
import os
import sys
from pathlib import Path

import pytest

from vm_studio.core import BlockParameters
from vm_studio.export import package, templates
from vm_studio.export.package import ExportError, export_blocks, update_export
from vm_studio.model import derived
from vm_studio.model.compile import compile_muscle

IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (caches excluded) by relative path."""
    files = {}
    for path in sorted(folder.rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts:
            files[path.relative_to(folder).as_posix()] = path.read_bytes()
    return files


def import_fresh(folder: Path, package_name: str):
    """Import the export ``folder/package_name`` in this process (fresh modules)."""
    for name in [n for n in sys.modules if n == package_name or n.startswith(package_name + ".")]:
        del sys.modules[name]
    sys.path.insert(0, str(folder))
    try:
        importlib.invalidate_caches()
        return importlib.import_module(package_name)
    finally:
        sys.path.remove(str(folder))


# ------------------------------------------------------------------------------------------ layout
def test_export_layout_manifest_and_readme(arm_db, tmp_path):
    out = tmp_path / "arm_blocks"
    report = export_blocks(arm_db, out)
    names = [m.name for m in arm_db.muscles]
    assert report.added == names and not report.replaced and not report.unchanged and not report.left_alone
    files = snapshot(out)
    for module in report.modules.values():
        assert f"{module}.py" in files
    for name in ("__init__.py", "_vm_cli.py", "README.md", "vm_studio_manifest.json", "_vm_core/__init__.py"):
        assert name in files
    assert not [f for f in os.listdir(tmp_path) if f != "arm_blocks"], "no temporary folders left behind"

    # The core copy is verbatim: same files, same bytes, same hash as the app's core.
    core = package.app_core_dir()
    for rel in package._core_files(core):
        assert files[f"_vm_core/{rel}"] == (core / rel).read_bytes()
    assert package.core_hash(out / "_vm_core") == package.core_hash() == report.core_hash
    block_cli = (Path(package.__file__).parent / "block_cli.py").read_text(encoding="utf-8")
    assert (out / "_vm_cli.py").read_bytes() == templates.cli_module(block_cli).encode("utf-8")
    for rel, data in files.items():
        if rel.endswith(".py"):
            assert b"import vm_studio" not in data and b"from vm_studio" not in data, rel

    manifest = json.loads(files["vm_studio_manifest.json"])
    import vm_studio

    assert manifest["format"] == "vm-studio-block-export"
    assert manifest["vm_studio_version"] == vm_studio.__version__
    assert manifest["core_hash"] == package.core_hash()
    assert manifest["recruitment_mode"] == arm_db.recruitment_mode
    assert manifest["created"] and manifest["updated"]
    sources = {s["role"]: s for s in manifest["sources"]}
    for role, path in (("muscle_database", arm_db.path), ("fiber_type_database", arm_db.fiber_db.path)):
        assert Path(sources[role]["path"]) == Path(path).resolve()
        assert sources[role]["sha256"] == package._file_sha256(path)
    assert set(manifest["blocks"]) == set(report.modules.values())
    for m in arm_db.muscles:
        entry = manifest["blocks"][report.modules[m.name]]
        assert entry["muscle"] == m.name
        assert entry["f0_n"] == pytest.approx(derived.f0_n(m, arm_db.fiber_db), rel=1e-12)
        assert entry["pcsa_cm2"] == pytest.approx(derived.pcsa_cm2(m), rel=1e-12)
        assert entry["fascicle_lmax_l0"] == pytest.approx(
            derived.fascicle_lmax_l0(m, arm_db.fiber_db), rel=1e-12
        )
        assert entry["sha256"] == package._file_sha256(out / entry["file"])

    readme = files["README.md"].decode()
    assert "numpy" in readme and "--update" in readme
    for m in arm_db.muscles:
        assert f"`{report.modules[m.name]}`" in readme


def test_exported_parameters_equal_compiled(arm_db, tmp_path):
    report = export_blocks(arm_db, tmp_path / "arm_params", muscle_names=["biceps_long", "anconeus"])
    pkg = import_fresh(tmp_path, "arm_params")
    assert pkg.BLOCKS == {"biceps_long": ("biceps_long", "BicepsLong"), "anconeus": ("anconeus", "Anconeus")}
    for name in ("biceps_long", "anconeus"):
        module = importlib.import_module(f"arm_params.{report.modules[name]}")
        assert compile_muscle(arm_db, name).to_literal() == module.PARAMETERS
        block_class = pkg.get_block(name)
        assert block_class is getattr(pkg, block_class.__name__)
        assert block_class.muscle_name == name
        block = block_class()
        # The class is the exported core's MuscleBlock with these parameters (its own copy of the core).
        assert type(block).__mro__[1].__module__ == "arm_params._vm_core.block"
        assert block.params.to_literal() == compile_muscle(arm_db, name).to_literal()
        assert "N" in block_class.__doc__ and "m" in block_class.__doc__ and name in block_class.__doc__
    assert isinstance(compile_muscle(arm_db, "anconeus"), BlockParameters)


def test_export_selected_muscles_only(arm_db, tmp_path):
    report = export_blocks(arm_db, tmp_path / "two", muscle_names=["triceps_long", "brachialis"])
    assert report.added == ["triceps_long", "brachialis"]
    assert sorted(p.name for p in (tmp_path / "two").glob("*.py")) == sorted(
        ["__init__.py", "__main__.py", "_vm_cli.py", "triceps_long.py", "brachialis.py"]
    )


def test_unicode_keyword_and_digit_names_are_importable(arm_db, tmp_path):
    renames = {"biceps_long": "Biceps brachii (caput longum) – ü", "anconeus": "class", "brachialis": "2nd"}
    for old, new in renames.items():
        arm_db.set_value(arm_db.muscle_index(old), "name", new)
    report = export_blocks(arm_db, tmp_path / "odd_names", muscle_names=list(renames.values()))
    assert report.modules == {
        "Biceps brachii (caput longum) – ü": "biceps_brachii_caput_longum_u",
        "class": "class_",
        "2nd": "m_2nd",
    }
    pkg = import_fresh(tmp_path, "odd_names")
    for muscle in renames.values():
        block_class = pkg.get_block(muscle)
        assert block_class.muscle_name == muscle
        assert block_class().params.name == muscle


# ------------------------------------------------------------------------------------------ rebuild
def test_rebuild_after_mass_change_replaces_exactly_that_block(arm_db, tmp_path):
    out = tmp_path / "arm_rebuild"
    export_blocks(arm_db, out)
    (out / "my_notes.txt").write_text("my own notes\n")
    (out / "my_script.py").write_text("print('mine')\n")
    (out / "data").mkdir()
    (out / "data" / "trial.csv").write_text("1,2\n")
    before = snapshot(out)
    manifest_before = json.loads(before["vm_studio_manifest.json"])

    row = arm_db.muscle_index("brachialis")
    arm_db.set_value(row, "mass_g", arm_db.muscles[row].mass_g * 1.1)
    report = update_export(arm_db, out)

    assert report.replaced == ["brachialis"]
    assert report.added == [] and report.left_alone == []
    assert sorted(report.unchanged) == sorted(m.name for m in arm_db.muscles if m.name != "brachialis")
    after = snapshot(out)
    changed = {rel for rel in before if before[rel] != after.get(rel)}
    # Only the brachialis block, the README (block table: F0, PCSA) and the manifest differ.
    assert changed == {"brachialis.py", "README.md", "vm_studio_manifest.json"}
    assert set(after) == set(before)
    for user_file in ("my_notes.txt", "my_script.py", "data/trial.csv"):
        assert after[user_file] == before[user_file]
    manifest = json.loads(after["vm_studio_manifest.json"])
    assert manifest["blocks"]["brachialis"]["mass_g"] == arm_db.muscles[row].mass_g
    assert manifest["blocks"]["brachialis"]["f0_n"] > manifest_before["blocks"]["brachialis"]["f0_n"]
    assert manifest["created"] == manifest_before["created"]
    assert manifest["history"][-1]["replaced"] == ["brachialis"]
    assert package.core_hash(out / "_vm_core") == package.core_hash()
    assert not report.core_changed
    assert not [p for p in out.iterdir() if p.name.startswith(".")], "no temporary files left behind"
    pkg = import_fresh(tmp_path, "arm_rebuild")
    assert (
        pkg.get_block("brachialis")().params.to_literal() == compile_muscle(arm_db, "brachialis").to_literal()
    )


def test_rebuild_added_unchanged_left_alone(arm_db, tmp_path):
    out = tmp_path / "arm_partial"
    export_blocks(arm_db, out, muscle_names=["biceps_long", "biceps_short"])
    before = snapshot(out)
    # biceps_long is removed from the database; its block stays, untouched.
    arm_db.remove_muscle(arm_db.muscle_index("biceps_long"))
    report = update_export(arm_db, out, muscle_names=["biceps_short", "anconeus"])
    assert report.added == ["anconeus"]
    assert report.unchanged == ["biceps_short"]
    assert report.left_alone == ["biceps_long"]
    assert report.replaced == []
    after = snapshot(out)
    assert after["biceps_long.py"] == before["biceps_long.py"]
    assert "anconeus.py" in after
    pkg = import_fresh(tmp_path, "arm_partial")
    assert set(pkg.BLOCKS) == {"biceps_long", "biceps_short", "anconeus"}
    assert "added (1): anconeus" in report.summary() and "left alone (1): biceps_long" in report.summary()


def test_rebuild_refreshes_a_modified_core(arm_db, tmp_path):
    out = tmp_path / "arm_core"
    export_blocks(arm_db, out, muscle_names=["anconeus"])
    (out / "_vm_core" / "block.py").write_text("# damaged\n")
    (out / "_vm_core" / "stray.py").write_text("x = 1\n")
    assert package.core_hash(out / "_vm_core") != package.core_hash()
    report = update_export(arm_db, out, muscle_names=["anconeus"])
    assert package.core_hash(out / "_vm_core") == package.core_hash()
    assert not (out / "_vm_core" / "stray.py").exists()
    assert report.unchanged == ["anconeus"]
    assert report.core_changed and "refreshed" in report.summary()


def test_failed_rebuild_leaves_old_export(arm_db, tmp_path, monkeypatch):
    out = tmp_path / "arm_fail"
    export_blocks(arm_db, out)
    (out / "my_notes.txt").write_text("keep me\n")
    before = snapshot(out)
    arm_db.set_value(arm_db.muscle_index("anconeus"), "mass_g", 99.0)

    def broken_stage(directory, final_name, text, staged):
        if final_name == "README.md":
            raise OSError(28, "No space left on device")
        return real_stage(directory, final_name, text, staged)

    real_stage = package._stage_text
    monkeypatch.setattr(package, "_stage_text", broken_stage)
    with pytest.raises(ExportError, match="No space left"):
        update_export(arm_db, out)
    assert snapshot(out) == before
    assert sorted(p.name for p in out.iterdir()) == sorted({rel.split("/")[0] for rel in before}), (
        "staged temporary files are removed"
    )
    monkeypatch.undo()
    assert update_export(arm_db, out).replaced == ["anconeus"]


def test_rebuild_refuses_a_muscle_that_cannot_compile(arm_db, tmp_path):
    out = tmp_path / "arm_nocompile"
    export_blocks(arm_db, out)
    before = snapshot(out)
    arm_db.set_value(arm_db.muscle_index("anconeus"), "ur", 1.0)  # validation error, and no block possible
    with pytest.raises(ExportError, match="validation error"):
        update_export(arm_db, out)
    with pytest.raises(ExportError, match="cannot be compiled"):
        update_export(arm_db, out, force=True)
    assert snapshot(out) == before


# ------------------------------------------------------------------------------------------ bad input
def test_validation_errors_refuse_and_list_them(arm_db, tmp_path):
    arm_db.set_value(arm_db.muscle_index("biceps_long"), "l0t_cm", 0.0)
    with pytest.raises(ExportError) as info:
        export_blocks(arm_db, tmp_path / "refused")
    assert "validation error" in str(info.value)
    assert any("biceps_long" in p and "L0T" in p for p in info.value.problems)
    assert not (tmp_path / "refused").exists()
    assert list(tmp_path.iterdir()) == []
    # Another muscle without errors can still be exported on its own.
    assert export_blocks(arm_db, tmp_path / "ok", muscle_names=["anconeus"]).added == ["anconeus"]


def test_force_exports_and_records_errors(arm_db, tmp_path):
    """Without force an error refuses the export; with force the muscles whose blocks would depend on
    an error are left out (named in the warnings and the manifest), the others exported."""
    arm_db.muscles[1].ur = 1.0  # Ur = 1: an error of that muscle's row
    bad = arm_db.muscles[1].name
    with pytest.raises(ExportError, match="validation error"):
        export_blocks(arm_db, tmp_path / "forced")
    assert not (tmp_path / "forced").exists()
    report = export_blocks(arm_db, tmp_path / "forced", force=True)
    assert any(f"muscle {bad!r} was not exported" in w and "Ur must be in" in w for w in report.warnings)
    manifest = json.loads((tmp_path / "forced" / "vm_studio_manifest.json").read_text())
    assert manifest["forced"] is True
    exported = {entry["muscle"] for entry in manifest["blocks"].values()}
    assert bad not in exported and len(exported) == len(arm_db.muscles) - 1
    assert any("Ur must be in" in w for w in manifest["warnings"])
    fiber_db = arm_db.fiber_db.copy()
    arm_db.fiber_db = fiber_db
    fiber_db.set_type_value(fiber_db.type_index("F"), "fmin_f05", 2.5)  # every arm muscle uses F
    with pytest.raises(ExportError, match="No muscle can be exported"):
        export_blocks(arm_db, tmp_path / "forced_used", force=True)
    assert not (tmp_path / "forced_used").exists()


def test_warnings_are_recorded(arm_db, tmp_path):
    arm_db.set_composition(arm_db.muscle_index("anconeus"), "S", 0.3, 5)  # fractions no longer sum to 1
    report = export_blocks(arm_db, tmp_path / "warned", muscle_names=["anconeus"])
    assert any("anconeus" in w and "sum" in w for w in report.warnings)
    manifest = json.loads((tmp_path / "warned" / "vm_studio_manifest.json").read_text())
    assert manifest["forced"] is False
    assert manifest["warnings"] == report.warnings
    assert manifest["blocks"]["anconeus"]["issues"]


def test_name_clash_refused(arm_db, tmp_path):
    arm_db.set_value(arm_db.muscle_index("biceps_short"), "name", "Biceps long")
    with pytest.raises(ExportError, match="clash") as info:
        export_blocks(arm_db, tmp_path / "clash")
    assert any("'Biceps long'" in p and "biceps_long" in p for p in info.value.problems)
    assert list(tmp_path.iterdir()) == []


def test_name_clash_with_existing_block_or_user_file_on_update(arm_db, tmp_path):
    out = tmp_path / "arm_clash"
    export_blocks(arm_db, out, muscle_names=["biceps_long"])
    (out / "deltoid_middle.py").write_text("# the user's own module\n")
    before = snapshot(out)
    with pytest.raises(ExportError, match="clash") as info:
        update_export(arm_db, out, muscle_names=["deltoid_middle"])
    assert "not a VM Studio block" in str(info.value)
    arm_db.set_value(arm_db.muscle_index("anconeus"), "name", "Biceps-long")
    with pytest.raises(ExportError, match="clash") as info:
        update_export(arm_db, out, muscle_names=["Biceps-long"])
    assert "existing block of muscle 'biceps_long'" in str(info.value)
    assert snapshot(out) == before


def test_update_of_a_folder_that_is_not_an_export(arm_db, tmp_path):
    plain = tmp_path / "plain"
    plain.mkdir()
    (plain / "notes.txt").write_text("x")
    for folder in (plain, tmp_path / "missing"):
        with pytest.raises(ExportError, match="not a VM Studio export"):
            update_export(arm_db, folder)
    (plain / "vm_studio_manifest.json").write_text("{not json")
    with pytest.raises(ExportError, match="cannot be read"):
        update_export(arm_db, plain)
    (plain / "vm_studio_manifest.json").write_text('{"format": "something-else"}')
    with pytest.raises(ExportError, match="not a VM Studio export manifest"):
        update_export(arm_db, plain)
    assert sorted(p.name for p in plain.iterdir()) == ["notes.txt", "vm_studio_manifest.json"]
    assert not (tmp_path / "missing").exists()


def test_new_export_into_existing_folders(arm_db, tmp_path):
    out = tmp_path / "arm_exists"
    export_blocks(arm_db, out, muscle_names=["anconeus"])
    with pytest.raises(ExportError, match=r"already a VM Studio export.*--update"):
        export_blocks(arm_db, out)
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "thesis.tex").write_text("x")
    with pytest.raises(ExportError, match="not empty"):
        export_blocks(arm_db, busy)
    assert [p.name for p in busy.iterdir()] == ["thesis.tex"]
    empty = tmp_path / "empty_ok"
    empty.mkdir()
    assert export_blocks(arm_db, empty, muscle_names=["anconeus"]).added == ["anconeus"]


def test_unwritable_destinations(arm_db, tmp_path):
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    with pytest.raises(ExportError, match="not a folder"):
        export_blocks(arm_db, a_file / "blocks")
    with pytest.raises(ExportError, match="does not exist"):
        export_blocks(arm_db, tmp_path / "no" / "such" / "blocks")
    with pytest.raises(ExportError, match="exists and is not a folder"):
        export_blocks(arm_db, a_file)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


@contextlib.contextmanager
def _unprivileged(tmp_path):
    """Root ignores permission bits: as root, run the block with the effective uid of ``nobody``."""
    if not IS_ROOT:
        yield
        return
    for folder in (tmp_path, *tmp_path.parents):
        if folder == Path("/"):
            break
        folder.chmod(folder.stat().st_mode | 0o011)  # let nobody traverse down to tmp_path
    os.seteuid(65534)
    try:
        yield
    finally:
        os.seteuid(0)


@pytest.mark.skipif(os.name == "nt", reason="POSIX permission bits")
def test_read_only_folders(arm_db, tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    os.chmod(locked, 0o555)
    try:
        with _unprivileged(tmp_path), pytest.raises(ExportError, match="Cannot write"):
            export_blocks(arm_db, locked / "blocks")
    finally:
        os.chmod(locked, 0o755)
    out = tmp_path / "arm_ro"
    export_blocks(arm_db, out, muscle_names=["anconeus"])
    before = snapshot(out)
    os.chmod(out, 0o555)
    try:
        with (
            _unprivileged(tmp_path),
            pytest.raises(ExportError, match=r"not writable|Permission denied; nothing was changed"),
        ):
            update_export(arm_db, out)
    finally:
        os.chmod(out, 0o755)
    assert snapshot(out) == before


def test_bad_package_name_and_unknown_muscle(arm_db, tmp_path):
    with pytest.raises(ExportError, match="not usable as a Python package name"):
        export_blocks(arm_db, tmp_path / "my-blocks")
    with pytest.raises(ExportError, match="not usable as a Python package name"):
        export_blocks(arm_db, tmp_path / "class")
    with pytest.raises(ExportError, match="No muscle of that name") as info:
        export_blocks(arm_db, tmp_path / "blocks", muscle_names=["biceps_long", "quadriceps"])
    assert "'quadriceps'" in str(info.value)
    assert list(tmp_path.iterdir()) == []


def test_permission_errors_simulated(arm_db, tmp_path, monkeypatch):
    """The unwritable-folder paths, also when the tests run as root (which ignores permission bits)."""
    out = tmp_path / "arm_perm"
    export_blocks(arm_db, out, muscle_names=["anconeus"])
    before = snapshot(out)

    def denied(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(package.tempfile, "mkdtemp", denied)
    with pytest.raises(ExportError, match=r"Cannot write.*Permission denied"):
        export_blocks(arm_db, tmp_path / "new_blocks")
    monkeypatch.setattr(package.tempfile, "mkstemp", denied)  # an unchanged core needs no mkdtemp
    with pytest.raises(ExportError, match="Permission denied"):
        update_export(arm_db, out)
    monkeypatch.undo()
    monkeypatch.setattr(package.os, "access", lambda *a, **k: False)
    with pytest.raises(ExportError, match="not writable"):
        update_export(arm_db, out)
    assert snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm_perm"]
