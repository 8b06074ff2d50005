"""The FMU's persistent core copy (``fmu_slave_template.persistent_core``): made once per content,
checked byte for byte on every use, never touched when it differs (another slot is used), not used
where another user could change it, whole under concurrent first uses, and never in the way (no
numba, or a cache folder that cannot be written: None, the FMU runs its own copy).
The end-to-end check (a second FMU run compiles nothing) is in test_fmu.py."""

from __future__ import annotations

import threading
from pathlib import Path

import pytest

from vm_studio.export import fmu_slave_template as slave


@pytest.fixture
def core(tmp_path):
    """A small stand-in for an unpacked FMU's ``_vm_core`` (with a numba cache folder that must not be
    copied or hashed)."""
    folder = tmp_path / "unpacked" / "vmfmu_x" / "_vm_core"
    (folder / "kernel").mkdir(parents=True)
    (folder / "__init__.py").write_text("X = 1\n")
    (folder / "kernel" / "__init__.py").write_text("Y = 2\n")
    (folder / "__pycache__").mkdir()
    (folder / "__pycache__" / "junk.nbi").write_bytes(b"\x00" * 10)
    return folder


@pytest.fixture
def cache(tmp_path, monkeypatch):
    root = tmp_path / "cache"
    monkeypatch.setenv(slave.CACHE_ENV, str(root))
    monkeypatch.setattr(slave, "_numba_wanted", lambda: True)
    return root


def _files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_copy_is_made_once_and_holds_the_sources_only(core, cache):
    first = slave.persistent_core(str(core))
    assert first is not None and Path(first).is_relative_to(cache / "fmu-core")
    assert Path(first).name == "_vm_core"
    assert _files(Path(first)) == {k: v for k, v in _files(core).items() if "__pycache__" not in k}
    (Path(first) / "__pycache__").mkdir()  # numba's cache beside the copy: kept, not hashed
    (Path(first) / "__pycache__" / "run_batch.nbi").write_bytes(b"compiled")
    assert slave.persistent_core(str(core)) == first
    assert (Path(first) / "__pycache__" / "run_batch.nbi").read_bytes() == b"compiled"
    assert [p.name for p in (cache / "fmu-core").iterdir()] == [Path(first).parent.name]  # no leftovers


def test_another_core_gets_its_own_copy(core, cache):
    first = slave.persistent_core(str(core))
    (core / "__init__.py").write_text("X = 3\n")
    second = slave.persistent_core(str(core))
    assert second is not None and second != first
    assert (Path(second) / "__init__.py").read_text() == "X = 3\n"
    assert (Path(first) / "__init__.py").read_text() == "X = 1\n"


@pytest.mark.parametrize("damage", ["edited", "deleted", "added"])
def test_a_copy_that_differs_is_left_alone_and_another_slot_used(core, cache, damage):
    """A damaged copy is never moved or deleted (another process may be importing from it)."""
    copy = Path(slave.persistent_core(str(core)))
    if damage == "edited":
        (copy / "kernel" / "__init__.py").write_text("Y = 'tampered'\n")
    elif damage == "deleted":
        (copy / "kernel" / "__init__.py").unlink()
    else:
        (copy / "extra.py").write_text("import os\n")
    damaged = _files(copy)
    again = Path(slave.persistent_core(str(core)))
    assert again != copy and again.parent.name == copy.parent.name + "-1"
    assert _files(again) == {k: v for k, v in _files(core).items() if "__pycache__" not in k}
    assert _files(copy) == damaged
    assert slave.persistent_core(str(core)) == str(again)  # the good slot from now on


def test_a_copy_others_could_change_is_not_used(core, cache):
    copy = Path(slave.persistent_core(str(core)))
    copy.parent.chmod(0o770)  # group members could put compiled files into its __pycache__
    again = Path(slave.persistent_core(str(core)))
    assert again != copy and again.parent.name == copy.parent.name + "-1"
    assert (again.parent.stat().st_mode & 0o077) == 0


def test_a_cache_folder_others_can_write_gives_none(core, tmp_path, monkeypatch):
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)  # writable by everyone and not sticky: the copy could be swapped
    monkeypatch.setenv(slave.CACHE_ENV, str(shared / "cache"))
    monkeypatch.setattr(slave, "_numba_wanted", lambda: True)
    assert slave.persistent_core(str(core)) is None


def test_two_packages_share_one_import_of_the_copy(core, cache, tmp_path, monkeypatch):
    """Two FMUs with the same core in one process: one set of core modules under the shared name, and
    both packages' ``_vm_core`` entries are those modules; a failing import leaves no entries behind."""
    copy = slave.persistent_core(str(core))
    for package in ("vmfmu_a_1", "vmfmu_b_2"):
        (tmp_path / "pkgs" / package).mkdir(parents=True)
        (tmp_path / "pkgs" / package / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(tmp_path / "pkgs"))
    import importlib

    before = set(slave.sys.modules)
    try:
        for package in ("vmfmu_a_1", "vmfmu_b_2"):
            importlib.import_module(package)
            slave._import_core(package, copy)
        modules = slave.sys.modules
        shared = next(n for n in modules if n.startswith("_vm_core_") and "." not in n)
        assert modules["vmfmu_a_1._vm_core"] is modules["vmfmu_b_2._vm_core"] is modules[shared]
        assert modules["vmfmu_a_1._vm_core.kernel"] is modules[shared + ".kernel"]
        assert modules[shared].X == 1 and modules[shared + ".kernel"].Y == 2
    finally:
        for name in set(slave.sys.modules) - before:
            del slave.sys.modules[name]
    broken = tmp_path / "broken" / "abc" / "_vm_core"
    broken.mkdir(parents=True)
    (broken / "__init__.py").write_text("raise RuntimeError('broken core')\n")
    importlib.import_module("vmfmu_a_1")
    try:
        with pytest.raises(RuntimeError, match="broken core"):
            slave._import_core("vmfmu_a_1", str(broken))
        assert not [n for n in slave.sys.modules if n.startswith("_vm_core_abc")]
    finally:
        for name in set(slave.sys.modules) - before:
            del slave.sys.modules[name]


def test_concurrent_first_uses_all_get_the_one_whole_copy(core, cache):
    results: list[str | None] = []
    barrier = threading.Barrier(6)

    def use():
        barrier.wait()
        results.append(slave.persistent_core(str(core)))

    threads = [threading.Thread(target=use) for _ in range(6)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert len(set(results)) == 1 and results[0] is not None
    assert _files(Path(results[0])) == {k: v for k, v in _files(core).items() if "__pycache__" not in k}
    assert [p.name for p in (cache / "fmu-core").iterdir()] == [Path(results[0]).parent.name]


def test_unwritable_cache_folder_gives_none(core, tmp_path, monkeypatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    monkeypatch.setenv(slave.CACHE_ENV, str(blocker / "cache"))
    monkeypatch.setattr(slave, "_numba_wanted", lambda: True)
    assert slave.persistent_core(str(core)) is None


def test_without_numba_nothing_is_copied(core, tmp_path, monkeypatch):
    monkeypatch.setenv(slave.CACHE_ENV, str(tmp_path / "cache"))
    monkeypatch.setenv("VM_STUDIO_NO_NUMBA", "1")
    assert slave.persistent_core(str(core)) is None
    assert not (tmp_path / "cache").exists()


def test_default_cache_root_is_the_users_cache_folder(monkeypatch, tmp_path):
    monkeypatch.delenv(slave.CACHE_ENV, raising=False)
    monkeypatch.setattr(slave.sys, "platform", "linux")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert slave._cache_root() == str(tmp_path / "xdg" / "vm-studio")
    monkeypatch.setattr(slave.sys, "platform", "win32")
    monkeypatch.setenv("LOCALAPPDATA", str(tmp_path / "local"))
    assert slave._cache_root() == str(tmp_path / "local" / "vm-studio")
