"""The kernel's array layout comes from one table (kernel/layout.py TABLE).

The generated constants are the table's (a hand edit of either fails here); every column of an array
has its own index, 0..N-1; every BlockParameters type coefficient the core takes has a tpar column and
every copied column names a real source; the packed arrays put each value in its column.
"""

from __future__ import annotations

import numpy as np

from vm_studio.core import kernel
from vm_studio.core.kernel import layout
from vm_studio.core.pack import Packed
from vm_studio.core.parameters import GLOBAL_KEYS, TYPE_ARRAY_KEYS
from vm_studio.reference.fixtures import mixed_muscle


def test_generated_constants_are_the_tables():
    assert layout.generated_block() == layout.generated_source()
    for name, value in layout.columns().items():
        assert getattr(kernel, name) == value, name


def test_columns_of_each_array_are_distinct_and_contiguous():
    values = layout.columns()
    for array, prefix, _title, _cols in layout.TABLE:
        total = values[layout._TOTALS[array]]
        own = sorted(v for k, v in values.items() if k.startswith(prefix + "_") and k != f"{prefix}_SAVE")
        assert len(own) == len(set(own)), array
        if array in layout._SAVED:
            saved = values[layout._SAVED[array]]
            assert values[f"{prefix}_SAVE"] + saved == total, array
        else:
            assert own == list(range(total)), array


def test_copied_columns_name_real_sources():
    type_keys = set(TYPE_ARRAY_KEYS) - {"fraction", "rank"}
    tpar = {k for k in layout.sources("tpar").values() if k != "="}
    assert tpar == type_keys
    mpar = {k for k in layout.sources("mpar").values() if k != "="}
    assert mpar - set(GLOBAL_KEYS) <= {"f0_n", "l0_m", "l0t_m", "moving_mass_kg", "fascicle_lmax_l0"}
    for src in layout.sources("upar").values():
        assert src == "=" or src in layout.columns(), src


def test_packed_arrays_hold_each_value_in_its_column():
    p = mixed_muscle()
    packed = Packed([p])
    assert packed.mpar[0, kernel.M_L0] == p.l0_m and packed.mpar[0, kernel.M_CT] == p.globals["ct"]
    assert packed.mpar[0, kernel.M_ETA] == p.globals["viscosity_f0_s_per_l0"]
    for key, col in (("tf1_s", kernel.T_TF1), ("f_half_pps", kernel.T_FHALF), ("vy_l0_per_s", kernel.T_VY)):
        np.testing.assert_array_equal(packed.tpar[:, col], np.asarray(p.types[key]))
    for ucol, tcol in kernel.UNIT_TYPE_COLUMNS:
        np.testing.assert_array_equal(packed.upar[:, ucol], packed.tpar[packed.utype, tcol])
