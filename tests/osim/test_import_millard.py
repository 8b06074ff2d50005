"""Tug_of_War_Millard: two Millard2012EquilibriumMuscle on a translational coordinate."""

from __future__ import annotations

import pytest

from vm_studio.model import derived
from vm_studio.osim import import_muscle_db

from .conftest import HUMAN, TUG_OF_WAR

RATIO = 0.9521019400080287


@pytest.fixture(scope="module")
def tug():
    return import_muscle_db(TUG_OF_WAR, HUMAN)


def test_millard_muscles_import(tug):
    assert [m.name for m in tug.db.muscles] == ["RightMuscle", "LeftMuscle"]
    for source, m in zip(tug.sources, tug.db.muscles, strict=True):
        assert source.class_name == "Millard2012EquilibriumMuscle"
        assert "(Millard2012EquilibriumMuscle) of Tug_of_War_Millard.osim" in m.comments
        assert m.l0_cm == 10.0
        assert m.l0t_cm == pytest.approx(20.0 / RATIO, rel=1e-11)
        assert derived.f0_n(m, tug.db.fiber_db) == pytest.approx(1000.0, rel=1e-10)
        assert m.mass_g == pytest.approx(1000.0 / 31.8 * 10.0 * 1.06, rel=1e-11)


def test_path_lmax_over_the_slider_range(tug):
    """Each muscle is 0.3 m long at block_tz = 0 and is longest at the far end of [-0.3, 0.3] m."""
    import opensim

    model = opensim.Model(str(TUG_OF_WAR))
    state = model.initSystem()
    coordinate = model.getCoordinateSet().get("block_tz")
    longest = {}
    for value in (coordinate.getRangeMin(), coordinate.getRangeMax()):
        coordinate.setValue(state, value, False)
        model.realizePosition(state)
        for name in ("RightMuscle", "LeftMuscle"):
            longest[name] = max(longest.get(name, 0.0), model.getMuscles().get(name).getLength(state))
    for m in tug.db.muscles:
        assert m.path_lmax_cm == pytest.approx(longest[m.name] * 100.0, abs=1e-6)
        assert m.path_lmax_cm == pytest.approx(60.0, abs=1e-6)
        assert "over block_tz [-0.3, 0.3] m" in m.comments
    assert "maximum at block_tz = 0.3 m" in tug.db.muscle("RightMuscle").comments
    assert "maximum at block_tz = -0.3 m" in tug.db.muscle("LeftMuscle").comments


def test_fascicle_lmax_of_the_toy_model_is_only_a_warning(tug):
    # (60 - 0.956877 x 21.006) / 10 = 3.99 L0: legal (< 5), outside the physiological 1.0-1.6 L0
    for m in tug.db.muscles:
        assert derived.fascicle_lmax_l0(m, tug.db.fiber_db) == pytest.approx(3.990, abs=0.001)
    assert {i.severity for i in tug.issues} == {"warning"}
