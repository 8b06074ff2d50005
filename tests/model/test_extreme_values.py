"""Extreme values (deep nesting, huge numbers, huge unit counts): every case is refused with one clear
error, never an unhandled RecursionError, OverflowError or MemoryError."""

import pytest

from vm_studio.model import storage
from vm_studio.model.apportion import MAX_UNITS_PER_TYPE, apportion
from vm_studio.model.errors import VMFileError
from vm_studio.model.muscles import parse_composition_cell

from .conftest import DATABASES

HUMAN = (DATABASES / "human.yaml").read_text()


def _muscles(composition: str, n_muscles: int = 1) -> str:
    rows = "".join(
        f"  - {{name: m{i}, mass_g: 1, l0_cm: 1, l0t_cm: 1, path_lmax_cm: 3, composition: {composition}}}\n"
        for i in range(n_muscles)
    )
    return "format: vm-studio-muscles\nversion: 1\nfiber_type_database: human.yaml\nmuscles:\n" + rows


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("a: " + "[" * 20000 + "]" * 20000, "nested"),
        (HUMAN.replace("c1: 23.0", "c1: 1" + "0" * 400), "finite"),
        (HUMAN.replace("rank: 1", "rank: 1" + "0" * 400), "finite"),
        ("format: vm-studio-fiber-types\nversion: 1\nx: &a {b: 1}\ny: *a\n", "alias"),
    ],
)
def test_hostile_fiber_text_is_refused(text, match):
    with pytest.raises(VMFileError, match=match):
        storage.loads_fiber_db(text)


@pytest.mark.parametrize(
    ("composition", "match"),
    [
        ("{S: {fraction: 1, n_units: '1e30'}}", "units"),
        ("{S: {fraction: 1, n_units: 2000, method: geometric, geometric_g: 0.5}}", None),
        ("{S: {fraction: 1, n_units: 1, unit_pcsa: [1" + "0" * 400 + "]}}", "finite"),
        ("{S: {fraction: 1" + "0" * 400 + ", n_units: 1}}", "finite"),
    ],
)
def test_hostile_muscle_text_is_refused_or_loads(human_db, composition, match):
    text = _muscles(composition)
    if match is None:  # large geometric n is legal: it must load with finite unit sizes summing to x
        db = storage.loads_muscle_db(text, fiber_db=human_db)
        units = db.muscles[0].composition["S"].unit_pcsa
        assert len(units) == 2000 and sum(units) == pytest.approx(1.0) and units[-1] > units[0]
        return
    with pytest.raises(VMFileError, match=match):
        storage.loads_muscle_db(text, fiber_db=human_db)


def test_total_apportioned_units_are_bounded(human_db):
    text = _muscles(f"{{S: {{fraction: 1, n_units: {MAX_UNITS_PER_TYPE}, method: equal}}}}", 200)
    with pytest.raises(VMFileError, match="units"):
        storage.loads_muscle_db(text, fiber_db=human_db)


def test_apportion_and_cell_parser_refuse_absurd_unit_counts():
    with pytest.raises(ValueError, match="units"):
        apportion(1.0, MAX_UNITS_PER_TYPE + 1, 2, "equal")
    with pytest.raises(ValueError, match="units"):
        parse_composition_cell("1/100000000000")
    g = apportion(1.0, 3000, 2, "geometric", 0.5)
    assert all(p == p and p >= 0 for p in g) and sum(g) == pytest.approx(1.0)
    # the overflow-safe path gives the same numbers as the direct one where the direct one works
    small = apportion(0.6, 5, 1, "geometric", 0.5)
    assert small == pytest.approx([0.045498, 0.068246, 0.102370, 0.153555, 0.230332], abs=5e-7)


def test_scaling_to_zero_scales_nothing(human_db):
    """A new f0.5 or V0.5 of 0 has no usable ratio: only the edited value changes (no ZeroDivisionError)."""
    from vm_studio.model import scaling

    for both in (False, True):
        f = scaling.scale_f_half(human_db, 1, 0.0, both)
        v = scaling.scale_v_half(human_db, 1, 0.0, both)
        assert [(c.key, c.new) for c in f] == [("f_half_pps", 0.0)]
        assert [(c.key, c.new) for c in v] == [("v_half_l0_per_s", 0.0)]


def test_failed_muscle_save_keeps_the_fiber_link(tmp_path, muscle_db, monkeypatch):
    """Save-as into another folder that fails must not leave fiber_db_path pointing elsewhere."""
    before_link, before_path = muscle_db.fiber_db_path, muscle_db.path
    (tmp_path / "deeper").mkdir()

    def boom(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(storage.os, "replace", boom)
    with pytest.raises(OSError, match="No space"):
        storage.save_muscle_db(muscle_db, tmp_path / "deeper" / "arm.yaml")
    assert muscle_db.fiber_db_path == before_link and muscle_db.path == before_path
    assert list((tmp_path / "deeper").iterdir()) == []
