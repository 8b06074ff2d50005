"""The schema's fibre-type values and the core's parameter list agree, through one mapping.

``vm_studio.model.compile.CORE_TYPE_VALUES`` is derived from the schema (``Param.core_key`` /
``core_divisor``: times in ms are the core's times in s); compile and the reference fixtures both use it.
A coefficient added to one side only fails here.
"""

from __future__ import annotations

from vm_studio.core.parameters import TYPE_ARRAY_KEYS
from vm_studio.model import schema
from vm_studio.model.compile import CORE_TYPE_VALUES, core_type_values
from vm_studio.reference.fixtures import HUMAN_TYPES

#: Schema values the core does not take: identity and text, the energy coefficients (not simulated),
#: V0.5 (the core takes the FV coefficients it is derived from).
MODEL_ONLY = {"name", "rank", "comments", "ch0", "ch1", "ch2", "ch3", "v_half_l0_per_s"}
#: Core type arrays that are not fibre-type values: the muscle's fraction of the type, its rank.
CORE_ONLY = {"fraction", "rank"}


def test_every_core_type_value_comes_from_one_schema_row():
    produced = sorted(core for core, _ in CORE_TYPE_VALUES.values())
    assert len(produced) == len(set(produced))
    assert set(produced) == set(TYPE_ARRAY_KEYS) - CORE_ONLY


def test_every_schema_value_reaches_the_core_or_is_declared_model_only():
    keys = set(schema.FIBER_TYPE_KEYS)
    assert keys - set(CORE_TYPE_VALUES) == MODEL_ONLY
    for key, (core, divisor) in CORE_TYPE_VALUES.items():
        if schema.PARAMS[key].unit == "ms":
            assert (core, divisor) == (key.removesuffix("_ms") + "_s", 1000.0), key
        else:
            assert (core, divisor) == (key, 1.0), key


def test_times_are_converted_ms_to_s_exactly_as_the_core_expects():
    values = core_type_values(HUMAN_TYPES["S"])
    assert values["tf1_s"] == 34.3 / 1000.0 and values["tl_s"] == 0.088 / 1000.0
    assert values["af"] == 0.56 and "tf1_ms" not in values
