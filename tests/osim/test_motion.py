"""Path length along a motion: arm26 with a generated elbow-flexion .mot, against direct OpenSim poses."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from vm_studio.model.muscles import Muscle
from vm_studio.model.storage import load_muscle_db
from vm_studio.osim import (
    opensim_muscle_name,
    path_length_from_motion,
    path_length_input,
    write_mot,
    write_sto,
)

from .conftest import ARM26, ARM26_MUSCLES, HUMAN_ARM

TIMES = np.linspace(0.5, 2.5, 41)  # s; the motion does not start at 0
ELBOW_DEG = 5.0 + 120.0 * 0.5 * (1.0 - np.cos(np.pi * (TIMES - 0.5) / 2.0))  # 5 -> 125 deg flexion


@pytest.fixture(scope="module")
def flexion_deg(tmp_path_factory):
    return write_mot(tmp_path_factory.mktemp("motion") / "flex_deg.mot", TIMES, {"r_elbow_flex": ELBOW_DEG})


def direct_lengths(arm26_opensim, muscle, elbow_rad, shoulder_rad=0.0):
    model, state = arm26_opensim
    coordinates = model.getCoordinateSet()
    coordinates.get("r_shoulder_elev").setValue(state, shoulder_rad, False)
    out = []
    for value in elbow_rad:
        coordinates.get("r_elbow_flex").setValue(state, float(value), False)
        model.realizePosition(state)
        out.append(model.getMuscles().get(muscle).getLength(state))
    return np.array(out)


@pytest.mark.parametrize("muscle", ["TRIlat", "BRA", "BIClong"])
def test_lengths_equal_opensim_at_each_frame(flexion_deg, arm26_opensim, muscle):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # BIClong crosses the shoulder, held at 0 (tested below)
        times, lengths = path_length_from_motion(ARM26, flexion_deg, muscle)
    np.testing.assert_array_equal(times, TIMES)
    expected = direct_lengths(arm26_opensim, muscle, np.radians(ELBOW_DEG))
    np.testing.assert_allclose(lengths, expected, rtol=0.0, atol=1e-12)
    # flexion shortens the flexors and lengthens the extensor by centimetres
    change_cm = 100.0 * (lengths[-1] - lengths[0])
    assert (change_cm > 2.0) if muscle == "TRIlat" else (change_cm < -2.0), change_cm


def test_radians_file_and_path_labels_give_the_same_lengths(tmp_path, flexion_deg):
    rad = write_sto(
        tmp_path / "flex_rad.mot",
        {
            "/jointset/r_elbow/r_elbow_flex/value": np.radians(ELBOW_DEG),
            "/jointset/r_elbow/r_elbow_flex/speed": 0 * TIMES,
        },
        TIMES,
        in_degrees=False,
    )
    _t, from_rad = path_length_from_motion(ARM26, rad, "TRIlat")
    _t, from_deg = path_length_from_motion(ARM26, flexion_deg, "TRIlat")
    np.testing.assert_allclose(from_rad, from_deg, rtol=0.0, atol=1e-12)


def test_in_degrees_override_and_missing_header(tmp_path, flexion_deg):
    text = flexion_deg.read_text().replace("inDegrees=yes\n", "")
    bare = tmp_path / "bare.mot"
    bare.write_text(text)
    with pytest.raises(ValueError) as info:
        path_length_from_motion(ARM26, bare, "TRIlat")
    assert f"{bare}: the header has no inDegrees line" in str(info.value)
    assert "expected: a header line inDegrees=yes (degrees) or inDegrees=no (radians)" in str(info.value)
    _t, overridden = path_length_from_motion(ARM26, bare, "TRIlat", in_degrees=True)
    _t, stated = path_length_from_motion(ARM26, flexion_deg, "TRIlat")
    np.testing.assert_array_equal(overridden, stated)
    _t, as_radians = path_length_from_motion(ARM26, flexion_deg, "TRIlat", in_degrees=False)
    assert not np.allclose(as_radians, stated)  # 5..125 rad instead of degrees


def test_uncovered_crossed_coordinate_warns(flexion_deg):
    with pytest.warns(
        UserWarning, match="flex_deg.mot does not give r_shoulder_elev, which change the length of BIClong"
    ):
        path_length_from_motion(ARM26, flexion_deg, "BIClong")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        path_length_from_motion(ARM26, flexion_deg, "TRIlat")  # one-joint: no warning


def test_shoulder_column_is_used(tmp_path, arm26_opensim):
    motion = write_mot(
        tmp_path / "both.mot",
        TIMES,
        {"r_shoulder_elev": np.full_like(TIMES, 60.0), "r_elbow_flex": ELBOW_DEG},
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _t, lengths = path_length_from_motion(ARM26, motion, "BIClong")
    expected = direct_lengths(arm26_opensim, "BIClong", np.radians(ELBOW_DEG), math.radians(60.0))
    np.testing.assert_allclose(lengths, expected, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize(
    ("columns", "muscle", "needle"),
    [
        (
            {"knee_angle": [1.0, 2.0]},
            "TRIlat",
            "no column names a coordinate of arm26.osim (columns: knee_angle)",
        ),
        ({"r_elbow_flex": [1.0, 2.0]}, "DELT1", "arm26.osim: no muscle 'DELT1' in the model; field: muscle"),
    ],
)
def test_bad_motions(tmp_path, columns, muscle, needle):
    motion = write_mot(tmp_path / "bad.mot", [0.0, 1.0], columns)
    with pytest.raises(ValueError) as info:
        path_length_from_motion(ARM26, motion, muscle)
    assert needle in str(info.value)


def test_unreadable_motion(tmp_path):
    motion = tmp_path / "bad.mot"
    motion.write_text("header\nendheader\ntime\tr_elbow_flex\n0\t1\n1\t2\n0.5\t3\n")
    with pytest.raises(ValueError) as info:
        path_length_from_motion(ARM26, motion, "TRIlat", in_degrees=True)
    assert f"{motion}: OpenSim cannot read this motion" in str(info.value)
    with pytest.raises(ValueError, match="file not found"):
        path_length_from_motion(ARM26, tmp_path / "none.mot", "TRIlat")


def test_vm_rows_map_to_opensim_muscles(flexion_deg):
    db = load_muscle_db(HUMAN_ARM)
    assert opensim_muscle_name(db.muscle("triceps_lateral"), list(ARM26_MUSCLES)) == "TRIlat"
    assert opensim_muscle_name(Muscle(name="BRA"), list(ARM26_MUSCLES)) == "BRA"
    with pytest.raises(ValueError, match="muscle 'anconeus' is not a muscle of the OpenSim model"):
        opensim_muscle_name(db.muscle("anconeus"), list(ARM26_MUSCLES))
    times, lengths = path_length_input(ARM26, flexion_deg, db.muscle("triceps_lateral"))
    assert times[0] == 0.0
    np.testing.assert_allclose(times, TIMES - TIMES[0], atol=1e-15)
    np.testing.assert_array_equal(lengths, path_length_from_motion(ARM26, flexion_deg, "TRIlat")[1])
