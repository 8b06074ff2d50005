"""Importing arm26 (Holzbaur et al. 2005 via OpenSim): values against databases/human_arm.yaml, path Lmax
against independent OpenSim computations, the written file against ``vm-studio check``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vm_studio.model import derived
from vm_studio.model.storage import load_muscle_db
from vm_studio.osim import save_imported

from .conftest import ARM26, ARM26_MUSCLES, HUMAN, HUMAN_ARM

#: arm26 muscle -> the human_arm.yaml row taken from the same Holzbaur et al. 2005 muscle.
HUMAN_ARM_ROWS = {
    "TRIlong": "triceps_long",
    "TRIlat": "triceps_lateral",
    "TRImed": "triceps_medial",
    "BIClong": "biceps_long",
    "BICshort": "biceps_short",
    "BRA": "brachialis",
}
#: human_arm.yaml's PCSA = Holzbaur force / 137.4 N/cm^2 (its comments); masses are rounded to 0.1 g.
HUMAN_ARM_STRESS_N_PER_CM2 = 137.4
#: arm26.osim values (N, m, m, rad), as in the file.
ARM26_VALUES = {
    "TRIlong": (798.52, 0.134, 0.143, 0.20943951),
    "TRIlat": (624.3, 0.1138, 0.098, 0.15707963),
    "TRImed": (624.3, 0.1138, 0.0908, 0.15707963),
    "BIClong": (624.3, 0.1157, 0.2723, 0.0),
    "BICshort": (435.56, 0.1321, 0.1923, 0.0),
    "BRA": (987.26, 0.0858, 0.0535, 0.0),
}
RATIO = 0.9521019400080287  # tendon length (L0T) at 1 % F0 with the human globals (test_mapping)
#: BIClong's maximal length lies in arm26's wrap-artefact band near shoulder elevation -78.4 deg (the path
#: jumps round a wrapping surface within a fraction of a degree; vm_studio.osim.path_lmax, step 5): the
#: filtered maximum there moves with the floating-point details of OpenSim's wrapping on the CPU, 45.362
#: cm on an Intel Rocket Lake, 45.342 cm on an AMD EPYC (Zen 2), 0.04 %. Its checks allow that band (cm),
#: and 0.002 L0 on the fascicle Lmax derived from it ((path - L0T) / L0: 1.555 and 1.5537); every other
#: muscle is held to 0.001.
BICLONG_WRAP_BAND_CM = 0.03
BICLONG_WRAP_BAND_L0 = 0.002


@pytest.fixture(scope="module")
def human_arm():
    return load_muscle_db(HUMAN_ARM)


def imported(result, name):
    return result.db.muscle(name)


def test_rows_and_opensim_values(arm26_import):
    assert [m.name for m in arm26_import.db.muscles] == list(ARM26_MUSCLES)
    for source in arm26_import.sources:
        force, lopt, slack, alpha = ARM26_VALUES[source.name]
        assert source.class_name == "Thelen2003Muscle"
        assert (source.max_isometric_force_n, source.optimal_fiber_length_m) == (force, lopt)
        assert (source.tendon_slack_length_m, source.pennation_angle_at_optimal_rad) == (slack, alpha)


def test_l0_pcsa_f0_agree_with_human_arm(arm26_import, human_arm):
    """L0 is Holzbaur's in both (to human_arm's 0.01 cm); the forces are Holzbaur's in both, scaled by
    31.8 N/cm^2 here and by 137.4 N/cm^2 in human_arm.yaml (to its 0.1 g mass rounding)."""
    fiber_db = arm26_import.db.fiber_db
    for name, row in HUMAN_ARM_ROWS.items():
        ours, theirs = imported(arm26_import, name), human_arm.muscle(row)
        force = ARM26_VALUES[name][0]
        assert ours.l0_cm == pytest.approx(theirs.l0_cm, abs=0.005), name
        assert derived.f0_n(ours, fiber_db) == pytest.approx(force, rel=1e-10), name
        assert derived.pcsa_cm2(ours) == pytest.approx(force / 31.8, rel=1e-10), name
        mass_rounding = 0.05 / theirs.mass_g + 1e-4  # masses to 0.1 g, forces written to 0.1 N
        assert derived.pcsa_cm2(theirs) * HUMAN_ARM_STRESS_N_PER_CM2 == pytest.approx(
            force, rel=mass_rounding
        )
        assert derived.pcsa_cm2(ours) / derived.pcsa_cm2(theirs) == pytest.approx(
            HUMAN_ARM_STRESS_N_PER_CM2 / 31.8, rel=mass_rounding
        )


def test_l0t_and_path_lmax_agree_with_human_arm(arm26_import, human_arm):
    """human_arm.yaml's elbow muscles were re-derived with this importer (to its 0.01 cm rounding)."""
    for name, row in HUMAN_ARM_ROWS.items():
        ours, theirs = imported(arm26_import, name), human_arm.muscle(row)
        assert ours.l0t_cm == pytest.approx(ARM26_VALUES[name][2] * 100.0 / RATIO, rel=1e-11)
        assert theirs.l0t_cm == pytest.approx(ours.l0t_cm, abs=0.005), row
        band = BICLONG_WRAP_BAND_CM if name == "BIClong" else 0.005
        assert theirs.path_lmax_cm == pytest.approx(ours.path_lmax_cm, abs=band), row
        assert f"OpenSim muscle: {name}" in theirs.comments


def test_path_lmax_values(arm26_import):
    """Maximal musculotendon lengths (cm) over shoulder [-90, 180] deg x elbow [0, 130] deg."""
    expected = {
        "TRIlong": 38.481,
        "TRIlat": 21.510,
        "TRImed": 20.272,
        "BIClong": 45.362,
        "BICshort": 40.805,
        "BRA": 14.735,
    }
    got = {m.name: m.path_lmax_cm for m in arm26_import.db.muscles}
    assert got.pop("BIClong") == pytest.approx(expected.pop("BIClong"), abs=BICLONG_WRAP_BAND_CM)
    assert got == pytest.approx(expected, abs=0.001)


@pytest.mark.parametrize(
    ("muscle", "elbow"),
    [("BRA", "min"), ("TRIlat", "max"), ("TRImed", "max")],
)
def test_path_lmax_of_one_joint_muscles_is_the_length_at_the_elbow_limit(
    arm26_import, arm26_opensim, muscle, elbow
):
    """Independent OpenSim computation: the elbow muscles' longest path is at a range end of the elbow."""
    model, state = arm26_opensim
    coordinate = model.getCoordinateSet().get("r_elbow_flex")
    value = coordinate.getRangeMin() if elbow == "min" else coordinate.getRangeMax()
    coordinate.setValue(state, value, False)
    model.realizePosition(state)
    length_m = model.getMuscles().get(muscle).getLength(state)
    assert imported(arm26_import, muscle).path_lmax_cm == pytest.approx(length_m * 100.0, abs=1e-9)
    comments = imported(arm26_import, muscle).comments
    assert "over r_elbow_flex [0, 130] deg" in comments  # crosses the elbow only
    assert f"maximum at r_elbow_flex = {math.degrees(value):.4g} deg" in comments


def test_path_lmax_is_not_exceeded_anywhere_in_the_ranges(arm26_import, arm26_opensim):
    model, state = arm26_opensim
    shoulder = model.getCoordinateSet().get("r_shoulder_elev")
    elbow = model.getCoordinateSet().get("r_elbow_flex")
    rng = np.random.default_rng(7)
    longest = dict.fromkeys(ARM26_MUSCLES, 0.0)
    for _ in range(300):
        shoulder.setValue(state, rng.uniform(shoulder.getRangeMin(), shoulder.getRangeMax()), False)
        elbow.setValue(state, rng.uniform(elbow.getRangeMin(), elbow.getRangeMax()), False)
        model.realizePosition(state)
        for name in ARM26_MUSCLES:
            longest[name] = max(longest[name], model.getMuscles().get(name).getLength(state))
    for name in ARM26_MUSCLES:
        lmax_m = imported(arm26_import, name).path_lmax_cm / 100.0
        assert longest[name] <= lmax_m + 1e-9, name
        assert longest[name] > lmax_m - 0.01, name  # and the random poses come within 1 cm of it


def test_two_joint_muscles_cross_the_shoulder(arm26_import):
    for name in ("TRIlong", "BIClong", "BICshort"):
        assert (
            "over r_shoulder_elev [-90, 180] deg, r_elbow_flex [0, 130] deg"
            in imported(arm26_import, name).comments
        )


def test_written_file_loads_and_checks_clean(arm26_import, tmp_path, osim_cli, capsys):
    out = tmp_path / "sub" / "arm26.yaml"
    out.parent.mkdir()
    save_imported(arm26_import, out)
    link = next(ln for ln in out.read_text().splitlines() if ln.startswith("fiber_type_database:"))
    assert link.split(":", 1)[1].strip().startswith("..")  # a relative path
    assert link.endswith("databases/human.yaml")
    loaded = load_muscle_db(out)
    assert loaded.fiber_db.path == HUMAN.resolve()
    for a, b in zip(loaded.muscles, arm26_import.db.muscles, strict=True):
        assert a == b
    assert osim_cli(["check", str(out)]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.endswith(": 0 error(s), 3 warning(s)")  # fascicle Lmax of TRIlong, TRImed, BICshort


def test_existing_output_is_not_replaced(arm26_import, tmp_path):
    out = tmp_path / "keep.yaml"
    out.write_text("precious\n")
    with pytest.raises(FileExistsError, match="use --force"):
        save_imported(arm26_import, out)
    assert out.read_text() == "precious\n"
    save_imported(arm26_import, out, overwrite=True)
    assert load_muscle_db(out).muscle("BRA").l0_cm == 8.58


def test_validation_warnings_are_the_model_s_fascicle_lmax(arm26_import):
    flagged = {i.location["muscle"]: i.location["field"] for i in arm26_import.issues}
    assert flagged == {name: "fascicle_lmax_l0" for name in ("TRIlong", "TRImed", "BICshort")}
    assert all(i.severity == "warning" for i in arm26_import.issues)
    lmax = {m.name: derived.fascicle_lmax_l0(m, arm26_import.db.fiber_db) for m in arm26_import.db.muscles}
    assert lmax.pop("BIClong") == pytest.approx(1.555, abs=BICLONG_WRAP_BAND_L0)
    assert lmax == pytest.approx(
        {"TRIlong": 1.799, "TRIlat": 1.025, "TRImed": 0.980, "BICshort": 1.626, "BRA": 1.091},
        abs=0.001,
    )


def test_import_selected_muscles_with_options(tmp_path):
    from vm_studio.osim import ImportOptions, import_muscle_db

    result = import_muscle_db(
        ARM26, HUMAN, ImportOptions(pennation="cosine", tendon_ratio=1.0), muscles=["BRA", "TRIlong", "BRA"]
    )
    assert [m.name for m in result.db.muscles] == ["BRA", "TRIlong"]
    trilong = result.db.muscle("TRIlong")
    assert trilong.l0_cm == pytest.approx(13.4 * math.cos(0.20943951), rel=1e-11)
    assert trilong.l0t_cm == 14.3
    assert result.db.muscle("BRA").l0_cm == 8.58  # no pennation: cos(0) = 1
