"""Fit files and recordings: every problem is one error naming the file, the line or column, the field
and what was expected; nothing is written for a bad file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vm_studio.model.errors import VMFileError
from vm_studio.study.fitfile import load_fit, loads_fit

from .test_fit import HUMAN, HUMAN_ARM, fibre_protocol, write_fibre_csv

GOOD_EXPERIMENT = "  - {name: tetanus, fiber_type: F, data: tetanus.csv}\n"
GOOD_PARAMETER = "  - {name: fiber_type.F.tf1_ms, lower: 5, upper: 60, start: 25}\n"


@pytest.fixture
def folder(tmp_path):
    t, f, length = fibre_protocol(0.002)
    write_fibre_csv(tmp_path / "tetanus.csv", t, f, length, np.zeros_like(t))
    return tmp_path


def fit_text(experiments: str = GOOD_EXPERIMENT, parameters: str = GOOD_PARAMETER, extra: str = "") -> str:
    return (
        f"format: vm-studio-fit\nversion: 1\nfiber_database: {HUMAN.as_posix()}\n"
        f"muscle_database: {HUMAN_ARM.as_posix()}\n{extra}"
        f"experiments:\n{experiments}parameters:\n{parameters}"
    )


def load(folder: Path, text: str):
    path = folder / "fit.yaml"
    path.write_text(text, encoding="utf-8")
    return load_fit(path)


def test_a_good_file_loads(folder):
    fit = load(folder, fit_text())
    assert fit.parameters[0].start == 25 and fit.experiments[0].used.sum() == 151
    assert fit.n_residuals == 151 and fit.force_scale == {"tetanus": 1.0}


BAD_FILES = [
    (fit_text().replace("vm-studio-fit", "vm-studio-study"), "line 1", "format: vm-studio-fit"),
    (fit_text().replace("version: 1", "version: 7"), "version 7 is not supported", "version: 1"),
    (fit_text(extra="tolerance: 3\n"), "unknown key 'tolerance'", "one of format"),
    (fit_text(experiments="  []\n"), "experiments must be a non-empty list", "field: experiments"),
    (
        fit_text(experiments="  - {fiber_type: F, muscle: brachialis, data: tetanus.csv}\n"),
        "either fiber_type",
        "exactly one of fiber_type and muscle",
    ),
    (
        fit_text(experiments="  - {fiber_type: X, data: tetanus.csv}\n"),
        "no fibre type 'X'",
        "one of SS, S, F",
    ),
    (
        fit_text(experiments="  - {fiber_type: F, data: nothere.csv}\n"),
        "'nothere.csv' was not found",
        "line 6",
    ),
    (
        fit_text(experiments="  - {fiber_type: F, data: tetanus.csv, time_window_s: [2, 3]}\n"),
        "no sample of tetanus.csv",
        "time_window_s",
    ),
    (
        fit_text(parameters="  - {name: fiber_type.F.tf1_ms, lower: 5, upper: 60, start: 70}\n"),
        "start 70 lies outside the bounds [5, 60]",
        "field: parameters[0].start",
    ),
    (
        fit_text(parameters="  - {name: fiber_type.F.tf1_ms, lower: 30, upper: 60}\n"),
        "start (the database's value) 20.6 lies outside the bounds [30, 60]",
        "parameters[0].start",
    ),
    (
        fit_text(parameters="  - {name: fiber_type.F.tf1_ms, lower: 60, upper: 5, start: 20}\n"),
        "lower (60) must be below upper (5)",
        "line 8",
    ),
    (
        fit_text(parameters="  - {name: fiber_type.F.tf1_ms, lower: -5, upper: 60, start: 20}\n"),
        "parameters[0].lower",
        "the parameter's valid range",
    ),
    (
        fit_text(parameters="  - {name: fiber_type.F.omgea, lower: 0.5, upper: 1, start: 0.7}\n"),
        "unknown fibre-type key 'omgea'",
        "parameters[0].name",
    ),
    (
        fit_text(parameters="  - {name: recruitment_mode, lower: 0, upper: 1, start: 0.5}\n"),
        "'recruitment_mode' cannot be estimated",
        "fiber_type.<type>.<key>",
    ),
    (
        fit_text(parameters="  - {name: muscle.l0_cm, lower: 5, upper: 20, start: 10}\n"),
        "needs a whole-muscle experiment",
        "parameters[0].name",
    ),
    (
        fit_text(parameters="  - {name: fiber_type.F.tf1_ms, lower: 5, upper: 60, start: 20}\n" * 2),
        "listed twice",
        "line 9",
    ),
    (fit_text() + "anchor: &a 1\nalias: *a\n", "not readable as YAML", "no anchors"),
    (
        fit_text(parameters="  - {name: fiber_type.F.tf1_ms, lower: five, upper: 60}\n"),
        "must be a number",
        "lower",
    ),
]


@pytest.mark.parametrize(("text", "message", "detail"), BAD_FILES, ids=[m for _, m, _ in BAD_FILES])
def test_bad_fit_files_give_one_clear_error(folder, text, message, detail):
    with pytest.raises(VMFileError) as info:
        load(folder, text)
    text_of_error = str(info.value)
    assert message in text_of_error and detail in text_of_error, text_of_error
    assert "fit.yaml" in text_of_error and "\n" not in text_of_error


@pytest.mark.parametrize(
    ("header", "message"),
    [
        (
            "time,frequency_f05,length_l0,force_f0",
            "column 'time' has no unit in its name; expected time_s or time_ms",
        ),
        ("time_s,frequency_f05,length_l0,force", "column 'force' has no unit in its name"),
        ("time_s,frequency,length_l0,force_f0", "column 'frequency' has no unit"),
        ("time_s,frequency_f05,length_l0,force_kg", "unknown column 'force_kg'"),
        ("time_s,frequency_f05,force_f0", "missing column(s) length_l0"),
        ("time_s,frequency_f05,length_l0,force_n", "column 'force_n' does not belong to a fiber experiment"),
    ],
)
def test_recordings_without_units_are_refused_naming_the_column(folder, header, message):
    rows = "\n".join(",".join(["0.001"] * len(header.split(","))) for _ in range(3))
    (folder / "tetanus.csv").write_text(f"{header}\n0,0,1,0\n{rows}\n".replace("0,0,1,0\n", "", 0))
    with pytest.raises(VMFileError) as info:
        load(folder, fit_text())
    assert message in str(info.value) and "tetanus.csv" in str(info.value)


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        ("0,0,1,0\n0,0,1,0\n", "line 3: time must be strictly increasing"),
        ("0,0,1,0\n0.1,0,1,abc\n", "line 3: expected numbers"),
        ("0,0,1,0\n0.1,0,3.5,0\n", "length_l0 is 3.5, outside [0.3, 2.5] L0"),
        ("0,0,1,0\n0.1,0,1,nan\n", "not a finite number"),
        ("0,0,1,0\n0.1,0,1\n", "3 values, the header has 4"),
    ],
)
def test_bad_recording_rows(folder, rows, message):
    (folder / "tetanus.csv").write_text("time_s,frequency_f05,length_l0,force_f0\n" + rows)
    with pytest.raises(VMFileError, match=r"tetanus\.csv") as info:
        load(folder, fit_text())
    assert message in str(info.value)


def test_units_are_converted_and_weights_and_windows_select_samples(folder):
    (folder / "iso.csv").write_text(
        "time_ms,activation,path_length_cm,force_n,weight\n0,0,13,0,1\n10,1,13,1,0\n20,1,13,2,1\n30,1,13,3,1\n"
    )
    fit = load(
        folder,
        fit_text(
            experiments="  - {muscle: brachialis, data: iso.csv, time_window_s: [0.005, 1]}\n",
            parameters="  - {name: muscle.pcsa_cm2, lower: 3, upper: 12}\n",
        ),
    )
    e = fit.experiments[0]
    np.testing.assert_allclose(e.columns["time_s"], [0, 0.01, 0.02, 0.03])
    np.testing.assert_allclose(e.columns["path_length_m"], 0.13)
    assert e.used.tolist() == [False, False, True, True]
    assert fit.parameters[0].start == pytest.approx(228.67132867132867 / 31.8)
    assert fit.force_scale["experiment_1"] == pytest.approx(228.67132867132867)


def test_text_without_a_file_names_text(folder):
    with pytest.raises(VMFileError, match="not a fit file"):
        loads_fit("format: other\nversion: 1\n", folder / "x.yaml")


def test_scaled_parameters_are_named_as_such(folder):
    fit = load(folder, fit_text(parameters="  - {name: scaled.F.v_half_l0_per_s, lower: -3, upper: -1}\n"))
    assert fit.parameters[0].tied == ("scaled", "F", "v_half_l0_per_s")
    assert fit.parameters[0].start == pytest.approx(-1.6697080291970805)
    with pytest.raises(VMFileError, match=r"unknown scaled parameter 'scaled\.F\.tf1_ms'"):
        load(folder, fit_text(parameters="  - {name: scaled.F.tf1_ms, lower: 1, upper: 30}\n"))
    with pytest.raises(VMFileError, match="no fibre type 'Q'"):
        load(folder, fit_text(parameters="  - {name: scaled.Q.f_half_pps, lower: 1, upper: 30}\n"))


def test_a_composition_fraction_with_its_balance(folder):
    (folder / "iso.csv").write_text(
        "time_s,activation,path_length_m,force_n\n0,0,0.13,0\n0.01,1,0.13,1\n0.02,1,0.13,2\n"
    )
    fit = load(
        folder,
        fit_text(
            experiments="  - {muscle: brachialis, data: iso.csv}\n",
            parameters="  - {name: composition.S.fraction, lower: 0.1, upper: 0.9, balance: F}\n",
        ),
    )
    assert fit.parameters[0].varied.balance == "F"
    from vm_studio.study.fit_model import make_fit_payload, model_forces

    assert np.all(np.isfinite(model_forces(make_fit_payload(fit), [0.3])[0]))
    with pytest.raises(VMFileError, match="balance names 'S'"):
        load(
            folder,
            fit_text(
                experiments="  - {muscle: brachialis, data: iso.csv}\n",
                parameters="  - {name: composition.S.fraction, lower: 0.1, upper: 0.9, balance: S}\n",
            ),
        )
