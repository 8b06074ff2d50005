"""Fibre-type and muscle database operations and their events, schema."""

import pytest

from vm_studio.model import schema
from vm_studio.model.events import Event
from vm_studio.model.fibertypes import FiberType
from vm_studio.model.muscles import Muscle, parse_composition_cell


def test_schema_table():
    assert len(schema.COEFFICIENTS) == 28 and "omega" in schema.COEFFICIENTS
    assert schema.ELEMENTS["FL"] == ("omega", "beta", "rho")
    assert schema.PARAMS["f_half_pps"].header == "f0.5 (pps)"
    assert schema.MUSCLE_COLUMNS.keys == ("name", "mass_g", "l0_cm", "l0t_cm", "path_lmax_cm", "ur")
    assert schema.DERIVED_COLUMNS.keys == ("pcsa_cm2", "f0_n", "fascicle_lmax_l0")
    assert schema.parse_value("tf1_ms", " 34.3 ") == 34.3
    assert schema.parse_value("rank", "3") == 3 and isinstance(schema.parse_value("rank", 3.0), int)
    with pytest.raises(ValueError, match=r"f0.5 must be in \[0.1, 1000\] pps, got -3: divides"):
        schema.parse_value("f_half_pps", "-3")
    with pytest.raises(ValueError, match=r"Ur must be in \[0.01, 1\), got 1: Ur = 1 divides"):
        schema.parse_value("ur", 1, "muscle")
    for bad in ("abc", "nan", "inf", True, None):
        with pytest.raises(ValueError):
            schema.parse_value("omega", bad)
    assert "spec" not in schema.PARAMS["omega"].tooltip() and schema.PARAMS["omega"].spec.startswith("1.1.4")


def test_fiber_type_operations_emit_events(human_db):
    events = []
    human_db.events.connect(events.append)
    human_db.set_type_value(1, "omega", 1.2)
    human_db.set_global("c1", 22.0)
    human_db.insert_type(3, FiberType.new_default("X"))
    human_db.move_type(3, 0)
    removed = human_db.remove_type(0)
    assert removed.name == "X" and human_db.names() == ["SS", "S", "F"]
    assert events == [
        Event("changed", 1, "omega"),
        Event("global_changed", key="c1"),
        Event("inserted", 3),
        Event("moved", 3, dest=0),
        Event("removed", 0),
    ]
    human_db.events.disconnect(events.append)
    human_db.set_global("c1", 23.0)
    assert len(events) == 5
    with pytest.raises(KeyError, match="no fibre type named 'Q'"):
        human_db.type_index("Q")
    with pytest.raises(ValueError, match="finite"):
        human_db.set_type_value(0, "omega", float("nan"))
    with pytest.raises(IndexError):
        human_db.set_type_value(5, "omega", 1.0)


def test_new_and_blank_types():
    blank = FiberType.blank()
    assert blank.is_blank and blank["fmin_f05"] == 0.5 and blank["fmax_f05"] == 2.0 and blank["omega"] == 0.0
    new = FiberType.new_default("N")
    assert new["v_half_l0_per_s"] == -1.0 and new["tf2_ms"] == 22.7 and not new.is_blank


def test_import_types_copies_and_refuses_clashes(human_db, feline_db):
    with pytest.raises(ValueError, match="already exists"):
        human_db.import_types(feline_db, ["S"])
    feline_db.types[0].values["name"] = "SSfel"
    [copy] = human_db.import_types(feline_db, ["SSfel"])
    assert copy == feline_db.types[0] and copy is not feline_db.types[0] and human_db.names()[-1] == "SSfel"


def test_composition_cell_parser():
    assert parse_composition_cell("0.6/5") == (0.6, 5)
    assert parse_composition_cell(" 0 / 0 ") == (0.0, 0)
    for bad in ("0.6", "0.6/0", "0.6/-1", "0.6/2.5", "x/2", "-0.1/2", "1/2/3"):
        with pytest.raises(ValueError):
            parse_composition_cell(bad)


def test_muscle_composition_rules(muscle_db):
    events = []
    muscle_db.events.connect(events.append)
    muscle_db.set_unit_pcsa(0, "F", 0, 0.3)
    m = muscle_db.muscles[0]
    assert m.composition["F"].fraction == pytest.approx(0.3 + 0.4 * 5 / 9)
    assert {c.method for c in m.composition.values()} == {"manual"}  # all types of the muscle
    assert Event("changed", 0, "composition:S") in events and Event("changed", 0, "composition:F") in events
    muscle_db.set_composition(0, "F", 0.4, 2)  # manual: rescale units keeping ratios
    assert m.composition["F"].unit_pcsa == pytest.approx(
        [0.4 * 0.3 / (0.3 + 2 / 9), 0.4 * (2 / 9) / (0.3 + 2 / 9)]
    )
    muscle_db.redistribute(0, None, "default")
    assert m.composition["S"].unit_pcsa == pytest.approx([0.072, 0.096, 0.12, 0.144, 0.168])
    with pytest.raises(KeyError):
        muscle_db.set_composition(0, "Q", 0.1, 1)
    muscle_db.set_field("default_apportion", "equal")
    muscle_db.set_composition(1, "F", 0.5, 2)
    assert muscle_db.muscles[1].composition["F"].method == "equal"
    with pytest.raises(ValueError):
        muscle_db.set_field("recruitment_mode", "random")


def test_muscle_rows(muscle_db):
    muscle_db.insert_muscle(0, Muscle.blank())
    assert muscle_db.muscles[0].ur == 0.8 and muscle_db.muscles[0].composition == {}
    muscle_db.move_muscle(0, 3)
    assert muscle_db.muscle_index("") == 3
    assert muscle_db.remove_muscle(3).name == ""
    muscle_db.set_value(0, "ur", 0.7)
    assert muscle_db.muscle("m100").ur == 0.7
    with pytest.raises(KeyError):
        muscle_db.set_value(0, "pcsa_cm2", 1.0)  # derived, never stored
    assert muscle_db.used_type_names() == ["S", "F", "SS"]
