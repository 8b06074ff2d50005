"""OpenSim out: .sto files written by ``write_sto`` read back by OpenSim's Storage and TimeSeriesTable."""

from __future__ import annotations

import numpy as np
import opensim
import pytest

from vm_studio.osim import write_mot, write_simulation_sto, write_sto
from vm_studio.osim.storage_files import unit_of


def table_columns(path):
    table = opensim.TimeSeriesTable(str(path))
    labels = list(table.getColumnLabels())
    time = np.asarray(table.getIndependentColumn())
    return table, time, {label: table.getDependentColumn(label).to_numpy() for label in labels}


def test_time_series_table_reads_back_every_value(tmp_path):
    t = np.linspace(0.0, 0.5, 501)
    columns = {
        "activation": 0.5 + 0.5 * np.sin(7.0 * t),
        "path_length_m": 0.3 + 1e-3 * t**2,
        "force_N": 812.345678901234 * t + 1e-17,
    }
    path = write_sto(tmp_path / "run.sto", columns, t, name="VM Studio simulation of BRA")
    table, time, read = table_columns(path)
    assert list(read) == ["activation", "path_length_m", "force_N"]
    np.testing.assert_array_equal(time, t)  # repr text reads back to the same doubles
    for name, values in columns.items():
        np.testing.assert_array_equal(read[name], values)
    assert table.getTableMetaDataAsString("inDegrees") == "no"
    assert table.getTableMetaDataAsString("nRows") == "501"
    assert table.getTableMetaDataAsString("nColumns") == "4"
    assert table.getTableMetaDataAsString("units") == "time: s; activation: 1; path_length_m: m; force_N: N"
    assert path.read_text().splitlines()[:2] == ["VM Studio simulation of BRA", "version=1"]


def test_storage_reads_it_too(tmp_path):
    t = np.array([0.0, 0.001, 0.002])
    path = write_sto(tmp_path / "run.sto", {"force_N": [1.5, 2.5, 3.25]}, t)
    storage = opensim.Storage(str(path))
    assert storage.getSize() == 3
    labels = storage.getColumnLabels()
    assert [labels.get(i) for i in range(labels.getSize())] == ["time", "force_N"]
    assert not storage.isInDegrees()
    times = opensim.ArrayDouble()
    storage.getTimeColumn(times)
    values = opensim.ArrayDouble()
    storage.getDataColumn("force_N", values)
    assert [times.get(i) for i in range(3)] == [0.0, 0.001, 0.002]
    assert [values.get(i) for i in range(3)] == [1.5, 2.5, 3.25]


def test_simulation_result_columns(tmp_path):
    from vm_studio.core import MuscleBlock
    from vm_studio.model.compile import compile_muscle
    from vm_studio.model.storage import load_muscle_db

    from .conftest import HUMAN_ARM

    params = compile_muscle(load_muscle_db(HUMAN_ARM), "brachialis")
    t = np.arange(0.0, 0.051, 0.001)
    result = MuscleBlock(params, dt=0.001).simulate(t, np.full_like(t, 0.6), np.full_like(t, 0.13))
    path = write_simulation_sto(tmp_path / "brachialis.sto", result)
    table, time, read = table_columns(path)
    assert list(read) == [
        "activation",
        "path_length_m",
        "force_N",
        "force_F0",
        "fascicle_length_L0",
        "fascicle_velocity_L0_per_s",
    ]
    np.testing.assert_array_equal(time, result.time_s)
    np.testing.assert_array_equal(read["force_N"], result.force_n)
    np.testing.assert_array_equal(read["fascicle_velocity_L0_per_s"], result.fascicle_velocity_l0_per_s)
    assert read["force_N"][-1] > 5.0  # a real run: the muscle pulls
    assert table.getTableMetaDataAsString("units") == (
        "time: s; activation: 1; path_length_m: m; force_N: N; force_F0: F0; fascicle_length_L0: L0; "
        "fascicle_velocity_L0_per_s: L0/s"
    )


def test_motion_in_degrees(tmp_path):
    t = np.linspace(0.0, 1.0, 11)
    path = write_mot(tmp_path / "flex.mot", t, {"r_elbow_flex": 120.0 * t})
    table, time, read = table_columns(path)
    np.testing.assert_array_equal(time, t)
    assert table.getTableMetaDataAsString("inDegrees") == "yes"
    assert table.getTableMetaDataAsString("units") == "time: s; r_elbow_flex: deg"
    np.testing.assert_array_equal(read["r_elbow_flex"], 120.0 * t)


@pytest.mark.parametrize(
    ("columns", "time", "needle"),
    [
        ({"force_N": [1.0, 2.0]}, [0.0, 0.1, 0.2], "column 'force_N' has shape (2,), time has (3,)"),
        (
            {"force_N": [1.0, np.nan]},
            [0.0, 0.1],
            "column 'force_N' has a non-finite value (nan) at row 1, time 0.1 s",
        ),
        ({"force_N": [1.0, 2.0]}, [0.0, 0.0], "time must increase strictly"),
        ({"force N": [1.0]}, [0.0], "must not contain spaces"),
        ({"time": [1.0]}, [0.0], "'time' is the time column"),
        ({"force_N": []}, [], "time must be a non-empty 1-D array"),
        ({"force_N": [1.0]}, [np.inf], "time has a non-finite value at row 0"),
    ],
)
def test_bad_columns_are_refused_and_nothing_is_written(tmp_path, columns, time, needle):
    target = tmp_path / "run.sto"
    target.write_text("old\n")
    with pytest.raises(ValueError) as info:
        write_sto(target, columns, time)
    assert needle in str(info.value)
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.sto"]


def test_units_from_names():
    assert [unit_of(n) for n in ("force_N", "path_length_m", "fascicle_velocity_L0_per_s", "time")] == [
        "N",
        "m",
        "L0/s",
        "s",
    ]
    assert unit_of("activation") == "1"
    assert unit_of("r_elbow_flex") == "unspecified"
    assert unit_of("_N") == "unspecified"
