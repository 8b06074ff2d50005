"""Rebuilds of an export are all or nothing, never overwrite hand edits without ``force``, keep the core
folder (and numba's cache) when the core is unchanged, and ``python -m PKG --verify`` tells which files
still match the manifest."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from vm_studio.export import package
from vm_studio.export.package import ExportError, export_blocks, update_export


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (caches excluded) by relative path."""
    return {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and "__pycache__" not in p.parts
    }


def _verify(folder: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", folder.name, "--verify"],
        cwd=folder.parent,
        capture_output=True,
        text=True,
        timeout=120,
    )


def _count_replaces(arm_db, tmp_path) -> int:
    """How many os.replace calls one rebuild of a changed muscle makes (the steps a failure can hit)."""
    out = tmp_path / "counting"
    export_blocks(arm_db, out)
    arm_db.set_value(arm_db.muscle_index("anconeus"), "mass_g", 77.0)
    calls = []
    real = os.replace

    def counting(src, dst):
        calls.append(dst)
        return real(src, dst)

    package.os.replace = counting
    try:
        update_export(arm_db, out)
    finally:
        package.os.replace = real
    return len(calls)


def test_a_failure_at_any_step_of_the_swap_puts_everything_back(arm_db, tmp_path, monkeypatch):
    steps = _count_replaces(arm_db.copy(), tmp_path)
    assert steps >= 3  # the changed block, the regenerated README/__init__, the manifest
    for failing in range(steps):
        db = arm_db.copy()
        out = tmp_path / f"arm_fail_{failing}"
        export_blocks(db, out)
        (out / "notes.txt").write_text("mine\n")
        before = snapshot(out)
        names_before = sorted(p.name for p in out.iterdir())
        db.set_value(db.muscle_index("anconeus"), "mass_g", 77.0)
        db.set_value(db.muscle_index("brachialis"), "l0_cm", 9.5)
        calls = []
        real = os.replace

        def flaky(src, dst, calls=calls, failing=failing, real=real):
            calls.append(dst)
            if len(calls) == failing + 1:
                raise OSError(28, "No space left on device")
            return real(src, dst)

        monkeypatch.setattr(package.os, "replace", flaky)
        with pytest.raises(ExportError, match="every file was put back as it was"):
            update_export(db, out)
        monkeypatch.undo()
        assert snapshot(out) == before, f"failure at step {failing + 1}"
        assert sorted(p.name for p in out.iterdir()) == names_before, "no staged or backup file is left"
        assert _verify(out).returncode == 0


def test_a_failed_core_swap_restores_the_old_core(arm_db, tmp_path, monkeypatch):
    out = tmp_path / "arm_core"
    export_blocks(arm_db, out)
    (out / "_vm_core" / "stray.py").write_text("# makes the core differ, so the rebuild replaces it\n")
    before = snapshot(out)
    real = os.replace

    def broken(src, dst):
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(package.os, "replace", broken)
    with pytest.raises(ExportError, match="put back"):
        update_export(arm_db, out)
    monkeypatch.setattr(package.os, "replace", real)
    assert snapshot(out) == before


def test_an_unchanged_core_keeps_its_folder_and_numba_cache(arm_db, tmp_path):
    out = tmp_path / "arm_cache"
    export_blocks(arm_db, out)
    cache = out / "_vm_core" / "__pycache__"
    cache.mkdir(exist_ok=True)
    (cache / "kernel.step_batch-1.py311.nbi").write_bytes(b"compiled")
    inode = (out / "_vm_core").stat().st_ino
    arm_db.set_value(arm_db.muscle_index("anconeus"), "mass_g", 77.0)
    report = update_export(arm_db, out)
    assert report.replaced == ["anconeus"] and not report.core_changed
    assert (cache / "kernel.step_batch-1.py311.nbi").read_bytes() == b"compiled"
    assert (out / "_vm_core").stat().st_ino == inode


def test_a_hand_edited_block_is_not_overwritten_without_force(arm_db, tmp_path):
    out = tmp_path / "arm_edit"
    export_blocks(arm_db, out)
    block = out / "anconeus.py"
    block.write_text(block.read_text() + "\n# my tweak\n")
    before = snapshot(out)
    arm_db.set_value(arm_db.muscle_index("anconeus"), "mass_g", 77.0)
    with pytest.raises(ExportError, match=r"edited since VM Studio wrote them") as info:
        update_export(arm_db, out)
    assert "anconeus.py (its content no longer matches the manifest)" in str(info.value)
    assert snapshot(out) == before
    report = update_export(arm_db, out, force=True)
    assert report.replaced == ["anconeus"]
    assert any("anconeus.py had been edited by hand and was overwritten" in w for w in report.warnings)
    assert "# my tweak" not in block.read_text()


def test_a_hand_edited_generated_file_is_protected_too(arm_db, tmp_path):
    out = tmp_path / "arm_readme"
    export_blocks(arm_db, out)
    readme = out / "README.md"
    readme.write_text(readme.read_text() + "\nMy notes about these blocks.\n")
    arm_db.set_value(arm_db.muscle_index("anconeus"), "mass_g", 77.0)  # changes README's table
    with pytest.raises(ExportError, match=r"README\.md"):
        update_export(arm_db, out)
    assert "My notes" in readme.read_text()


def test_an_edited_block_that_the_rebuild_leaves_alone_is_no_obstacle(arm_db, tmp_path):
    out = tmp_path / "arm_alone"
    export_blocks(arm_db, out)
    (out / "brachialis.py").write_text((out / "brachialis.py").read_text() + "\n# mine\n")
    arm_db.set_value(arm_db.muscle_index("anconeus"), "mass_g", 77.0)
    report = update_export(arm_db, out, muscle_names=["anconeus"])
    assert report.replaced == ["anconeus"] and "# mine" in (out / "brachialis.py").read_text()


def test_verify_tells_which_files_match_the_manifest(arm_db, tmp_path):
    out = tmp_path / "arm_verify"
    export_blocks(arm_db, out)
    result = _verify(out)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "every file matches the manifest" in result.stdout
    assert "ok       anconeus.py" in result.stdout and "ok       _vm_core/" in result.stdout
    (out / "anconeus.py").write_text("# replaced\n")
    (out / "brachialis.py").unlink()
    (out / "_vm_core" / "kernel" / "ros2.py").write_text("# broken\n")
    result = _verify(out)
    assert result.returncode == 1
    lines = result.stdout.splitlines()
    assert "EDITED   anconeus.py" in lines and "MISSING  brachialis.py" in lines
    assert "EDITED   _vm_core/" in lines and "3 item(s) do not match the manifest" in lines
