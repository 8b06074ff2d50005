"""Coefficients that divide the dynamics are validated strictly > 0, so the validation list catches what
the core would refuse at compile time (TL, Tf1, Tf3: spec 1.1.7, 1.1.10)."""

from pathlib import Path

import pytest

from vm_studio.model import schema, storage, validation
from vm_studio.model.compile import compile_muscle

DATABASES = Path(__file__).resolve().parents[2] / "databases"


@pytest.mark.parametrize("key", ["tl_ms", "tf1_ms", "tf3_ms"])
def test_zero_time_constant_is_a_validation_error(key):
    db = storage.load_fiber_db(DATABASES / "human.yaml")
    db.set_type_value(db.type_index("S"), key, 0.0)
    errors = [i for i in validation.validate_fiber_db(db) if i.severity == "error"]
    assert any(i.location.get("type") == "S" and i.location.get("field") == key for i in errors), errors
    with pytest.raises(ValueError):
        schema.parse_value(key, "0")
    assert schema.parse_value(key, "0.5") == pytest.approx(0.5)
    with pytest.raises(ValueError, match="must be in"):
        schema.parse_value(key, "1e-5")  # below the floor: stiffer than any step can follow


def test_compile_refuses_what_validation_flags():
    mdb = storage.load_muscle_db(DATABASES / "human_arm.yaml")
    mdb.fiber_db.set_type_value(mdb.fiber_db.type_index("S"), "tf1_ms", 0.0)
    assert validation.validate_fiber_db(mdb.fiber_db)
    with pytest.raises(ValueError):
        compile_muscle(mdb, 0)
