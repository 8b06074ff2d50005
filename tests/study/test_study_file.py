"""Study files: a valid file loads with every design; malformed files give one clear message naming
the file, the line, the field and what was expected."""

from __future__ import annotations

import math

import pytest

from vm_studio.model.errors import VMFileError
from vm_studio.study import load_study

from .conftest import BASE_STUDY, HUMAN_ARM, write_study

GRID = """\
parameters:
  - {name: composition.S.fraction, lower: 0.2, upper: 0.8, n: 4, balance: F}
  - {name: recruitment_mode, values: [natural, natural_continuous]}
design: grid
"""


def test_valid_study_loads_with_its_defaults(tmp_path):
    study = load_study(write_study(tmp_path, GRID))
    assert study.muscles == ("biceps_long",)
    assert study.dt_s == 1e-3 and study.scheme == "auto" and study.chunk_size == 100
    assert study.n_variants == 8
    rows, points = study.variant_rows()
    assert points is None
    assert rows[0] == (0.2, "natural") and rows[1] == (0.2, "natural_continuous")
    assert rows[-1][0] == pytest.approx(0.8)
    assert len(study.sha256) == 64


@pytest.mark.parametrize(
    ("design", "count"),
    [
        ("{type: random, n: 7, seed: 3}", 7),
        ("{type: latin_hypercube, n: 9, seed: 3}", 9),
        ("{type: sobol, n: 16, seed: 3}", 16),
        ("{type: saltelli, n: 8, seed: 3}", 8 * (3 + 2)),
        ("{type: saltelli, n: 8, second_order: true}", 8 * (2 * 3 + 2)),
        ("{type: morris, n: 4, levels: 4}", 4 * (3 + 1)),
    ],
)
def test_unit_interval_designs_map_onto_the_ranges(tmp_path, design, count):
    body = f"""\
parameters:
  - {{name: composition.S.fraction, lower: 0.2, upper: 0.8, balance: F}}
  - {{name: fiber_type.S.tf1_ms, lower: 10, upper: 100, scale: log}}
  - {{name: composition.F.n_units, lower: 2, upper: 6}}
design: {design}
"""
    study = load_study(write_study(tmp_path, body))
    rows, points = study.variant_rows()
    assert len(rows) == count and points.shape == (count, 3)
    for fraction, tf1, n_units in rows:
        assert 0.2 <= fraction <= 0.8 and 10 <= tf1 <= 100 + 1e-9
        assert isinstance(n_units, int) and 2 <= n_units <= 6
    again, _ = load_study(write_study(tmp_path, body)).variant_rows()
    assert again == rows  # the seed fixes the table


def test_list_design_and_input_parameters(tmp_path):
    body = """\
parameters:
  - {name: inputs.activation.after}
  - {name: muscle.mass_g, relative: true}
design:
  type: list
  variants:
    - {inputs.activation.after: 0.5, muscle.mass_g: 1.0}
    - {inputs.activation.after: 1.0, muscle.mass_g: 1.2}
"""
    # list parameters need no range: values come from the list
    text = body.replace(
        "{name: inputs.activation.after}", "{name: inputs.activation.after, values: [0.5, 1.0]}"
    )
    text = text.replace(
        "{name: muscle.mass_g, relative: true}", "{name: muscle.mass_g, relative: true, values: [1.0, 1.2]}"
    )
    study = load_study(write_study(tmp_path, text))
    assert study.variant_rows()[0] == [(0.5, 1.0), (1.0, 1.2)]


MALFORMED = [
    # (what, text replacing the base or appended, expected pieces of the message)
    ("empty file", "", ["the file is empty"]),
    ("not a mapping", "- a\n- b\n", ["not a study file", "format: vm-studio-study"]),
    ("wrong format", "format: vm-studio-muscles\nversion: 1\n", ["not a study file", "field: format"]),
    ("bad YAML", BASE_STUDY + "parameters: [\n", ["not readable as YAML", "line"]),
    ("alias", BASE_STUDY + "x: &a 1\ny: *a\n", ["not readable as YAML", "alias"]),
    (
        "unknown top key",
        BASE_STUDY + GRID + "colour: red\n",
        ["unknown key 'colour'", "field: colour", "expected: one of"],
    ),
    (
        "missing database",
        BASE_STUDY.replace(HUMAN_ARM.as_posix(), "nowhere.yaml") + GRID,
        ["was not found", "field: muscle_database"],
    ),
    (
        "unknown muscle",
        BASE_STUDY.replace("[biceps_long]", "[bicep]") + GRID,
        ["no muscle the text 'bicep'", "field: muscles[0]", "biceps_long"],
    ),
    (
        "negative duration",
        BASE_STUDY.replace("duration_s: 0.3", "duration_s: -1") + GRID,
        ["duration_s must be > 0", "line 5"],
    ),
    (
        "dt out of range",
        BASE_STUDY.replace("dt_s: 0.001", "dt_s: 0.5") + GRID,
        ["dt_s is 0.5, out of range", "field: dt_s"],
    ),
    (
        "bad shape",
        BASE_STUDY.replace("shape: step", "shape: square") + GRID,
        ["inputs.activation.shape is 'square'", "one of constant, step, ramp, sine"],
    ),
    (
        "missing shape parameter",
        BASE_STUDY.replace("time_s: 0.05, ", "") + GRID,
        ["missing key 'time_s'", "inputs.activation.time_s"],
    ),
    (
        "missing path",
        BASE_STUDY.replace("  path_length_m: 0.39\n", "") + GRID,
        ["missing key 'path_length_m'", "field: inputs.path_length_m"],
    ),
    (
        "CSV not found",
        BASE_STUDY.replace("path_length_m: 0.39", "path_length_m: path.csv") + GRID,
        ["neither a number nor an existing regular CSV file", "field: inputs.path_length_m"],
    ),
    (
        "unknown parameter",
        BASE_STUDY + GRID.replace("composition.S.fraction", "composition.S.fractoin"),
        ["unknown composition key 'fractoin'", "field: parameters[0].name", "fraction or n_units"],
    ),
    (
        "unknown fibre type",
        BASE_STUDY + GRID.replace("composition.S.fraction", "fiber_type.Q.tf1_ms"),
        ["no fibre type 'Q'", "expected: one of SS, S, F"],
    ),
    (
        "unknown coefficient",
        BASE_STUDY + GRID.replace("composition.S.fraction", "fiber_type.S.tf9_ms"),
        ["unknown fibre-type key 'tf9_ms'"],
    ),
    (
        "lower above upper",
        BASE_STUDY + GRID.replace("lower: 0.2, upper: 0.8", "lower: 0.8, upper: 0.2"),
        ["lower (0.8) must be below upper (0.2)"],
    ),
    (
        "grid without n",
        BASE_STUDY + GRID.replace(", n: 4", ""),
        ["needs n (grid points) or values for a grid design", "parameters[0].n"],
    ),
    (
        "bad mode",
        BASE_STUDY + GRID.replace("natural_continuous]", "sometimes]"),
        ["parameters[1].values[1] is 'sometimes'", "one of natural"],
    ),
    (
        "sobol not a power of two",
        BASE_STUDY + GRID.replace(", n: 4", "").replace("design: grid", "design: {type: sobol, n: 10}"),
        ["not a power of 2", "field: design.n"],
    ),
    (
        "design options missing",
        BASE_STUDY + GRID.replace("design: grid", "design: random"),
        ["the random design needs its options", "field: design", "n: 256"],
    ),
    (
        "muscle_inputs of another muscle",
        BASE_STUDY + "muscle_inputs:\n  brachialis: {path_length_m: 0.14}\n" + GRID,
        [
            "muscle_inputs names the text 'brachialis', not a muscle of the study",
            "field: muscle_inputs.brachialis",
        ],
    ),
    (
        "unknown design",
        BASE_STUDY + GRID.replace("design: grid", "design: {type: factorial}"),
        ["design.type is 'factorial'", "one of grid, list, random"],
    ),
    (
        "list variant missing a value",
        BASE_STUDY
        + "parameters:\n  - {name: muscle.ur, values: [0.5]}\ndesign:\n  type: list\n  variants:\n    - {}\n",
        ["missing key 'muscle.ur'", "design.variants[0].muscle.ur"],
    ),
    (
        "sensitivity without its design",
        BASE_STUDY + GRID + "sensitivity: {method: sobol}\n",
        ["sobol indices need the saltelli design", "field: sensitivity.method"],
    ),
    (
        "unknown metric",
        BASE_STUDY
        + GRID.replace("n: 4", "n: 4")
        .replace("design: grid", "design: {type: saltelli, n: 8}")
        .replace(", n: 4", "")
        .replace("  - {name: recruitment_mode, values: [natural, natural_continuous]}\n", "")
        + "sensitivity: {metrics: [peak_force]}\n",
        ["sensitivity.metrics[0] is 'peak_force'", "peak_force_n"],
    ),
    (
        "balance on a non-fraction",
        BASE_STUDY + GRID.replace("composition.S.fraction", "muscle.ur"),
        ["balance applies to composition fractions"],
    ),
    (
        "number as text",
        BASE_STUDY.replace("duration_s: 0.3", "duration_s: long") + GRID,
        ["duration_s must be a number, got the text 'long'"],
    ),
]


@pytest.mark.parametrize(("what", "text", "pieces"), MALFORMED, ids=[case[0] for case in MALFORMED])
def test_malformed_study_files_name_file_field_and_expectation(tmp_path, what, text, pieces):
    path = tmp_path / "bad.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(VMFileError) as info:
        load_study(path)
    message = str(info.value)
    assert message.startswith(str(path)), message
    assert "\n" not in message
    for piece in pieces:
        assert piece in message, (what, message)


def test_size_limit_and_non_files(tmp_path, monkeypatch):
    from vm_studio.model import storage

    monkeypatch.setattr(storage, "MAX_FILE_BYTES", 100)
    path = write_study(tmp_path, GRID)
    with pytest.raises(VMFileError, match="larger than the"):
        load_study(path)
    with pytest.raises(VMFileError, match="folder, not a file"):
        load_study(tmp_path)
    with pytest.raises(VMFileError, match="file not found"):
        load_study(tmp_path / "missing.yaml")


def test_log_scale_grid(tmp_path):
    body = (
        "parameters:\n"
        "  - {name: globals.specific_tension_n_per_cm2, lower: 10, upper: 1000, n: 3, scale: log}\n"
        "design: grid\n"
    )
    rows, _ = load_study(write_study(tmp_path, body)).variant_rows()
    assert [r[0] for r in rows] == pytest.approx([10.0, 100.0, 1000.0])
    assert all(math.isfinite(r[0]) for r in rows)
