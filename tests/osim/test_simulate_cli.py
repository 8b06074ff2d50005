"""``vm-studio simulate`` with OpenSim: the path length from a model and a motion (--osim/--motion), and
the output as an OpenSim Storage file (.sto) that OpenSim reads back."""

from __future__ import annotations

import numpy as np
import opensim

from vm_studio.cli import main
from vm_studio.core import MuscleBlock
from vm_studio.core.signals import linear, time_grid
from vm_studio.model.compile import compile_muscle
from vm_studio.model.storage import load_muscle_db
from vm_studio.osim import path_length_input, write_mot

from .conftest import ARM26, HUMAN_ARM

TIMES = np.linspace(0.0, 1.0, 21)
ELBOW_DEG = 10.0 + 100.0 * TIMES  # 10 -> 110 deg flexion in 1 s


def _table(path):
    table = opensim.TimeSeriesTable(str(path))
    labels = list(table.getColumnLabels())
    data = np.array(
        [[table.getDependentColumn(c).to_numpy()[k] for c in labels] for k in range(table.getNumRows())]
    )
    return np.array(table.getIndependentColumn()), labels, data


def test_simulate_along_a_motion_writes_a_storage_file(tmp_path, capsys):
    motion = write_mot(tmp_path / "flex.mot", TIMES, {"r_elbow_flex": ELBOW_DEG})
    out = tmp_path / "brachialis.sto"
    argv = ["simulate", str(HUMAN_ARM), "--muscle", "brachialis", "--duration", "1", "--activation", "0.3"]
    rc = main([*argv, "--osim", str(ARM26), "--motion", str(motion), "--output", str(out)])
    assert rc == 0, capsys.readouterr().err
    times, labels, data = _table(out)
    assert labels == [
        "activation",
        "path_length_m",
        "force_N",
        "force_F0",
        "fascicle_length_L0",
        "fascicle_velocity_L0_per_s",
    ]
    # the same run through the API: OpenSim's path lengths, interpolated on the output grid
    db = load_muscle_db(HUMAN_ARM)
    motion_t, motion_path = path_length_input(ARM26, motion, db.muscle("brachialis"))
    t = time_grid(1.0, 1e-3)
    path = np.interp(t, motion_t, motion_path)
    expected = MuscleBlock(compile_muscle(db, "brachialis")).simulate(t, linear(0.3, t), path)
    np.testing.assert_allclose(times, t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(data[:, 1], path, rtol=1e-12)
    np.testing.assert_allclose(data[:, 2], expected.force_n, rtol=1e-10, atol=1e-9)
    assert path[-1] < path[0]  # brachialis shortens as the elbow flexes


def test_osim_and_motion_go_together(tmp_path, capsys):
    argv = ["simulate", str(HUMAN_ARM), "--muscle", "brachialis", "--duration", "0.1", "--activation", "0.3"]
    assert main([*argv, "--osim", str(ARM26)]) == 2
    assert "--osim and --motion go together" in capsys.readouterr().err
    assert main(argv) == 2
    assert "give --path-length" in capsys.readouterr().err
    motion = write_mot(tmp_path / "flex.mot", TIMES, {"r_elbow_flex": ELBOW_DEG})
    assert main([*argv, "--path-length", "0.1", "--osim", str(ARM26), "--motion", str(motion)]) == 2
    assert "not both" in capsys.readouterr().err
