"""The vm-studio command line: simulate, fiber-test, check and clear errors."""

import csv
from pathlib import Path

import numpy as np
import pytest

from vm_studio.cli import main
from vm_studio.core import FIBER_COLUMNS, MuscleBlock, simulate_fiber
from vm_studio.model.compile import compile_fiber, compile_muscle
from vm_studio.model.storage import load_fiber_db, load_muscle_db

DATABASES = Path(__file__).resolve().parent.parent / "databases"
MUSCLES = DATABASES / "human_arm.yaml"
FIBERS = DATABASES / "human.yaml"


def _read(path):
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))
    return rows[0], np.array(rows[1:], dtype=float)


def test_simulate_writes_the_block_trace(tmp_path):
    act = tmp_path / "act.csv"
    act.write_text("time_s,value\n0,0\n0.05,1\n")
    out = tmp_path / "out.csv"
    rc = main(
        [
            "simulate",
            str(MUSCLES),
            "--muscle",
            "biceps_long",
            "--duration",
            "0.1",
            "--activation",
            str(act),
            "--path-length",
            "0.38",
            "--output",
            str(out),
        ]
    )
    assert rc == 0
    header, data = _read(out)
    assert header == [
        "time_s",
        "activation",
        "path_length_m",
        "force_N",
        "force_F0",
        "fascicle_length_L0",
        "fascicle_velocity_L0_per_s",
    ]
    assert data.shape == (101, 7)
    t = data[:, 0]
    np.testing.assert_allclose(data[:, 1], np.interp(t, [0, 0.05], [0, 1]))
    params = compile_muscle(load_muscle_db(MUSCLES), "biceps_long")
    expected = MuscleBlock(params).simulate(t, np.interp(t, [0, 0.05], [0, 1]), 0.38)
    np.testing.assert_array_equal(data[:, 3], expected.force_n)  # repr floats: exact
    np.testing.assert_allclose(data[:, 4] * params.f0_n, data[:, 3], rtol=1e-14)


@pytest.mark.parametrize("scheme", ["sdirk2", "ros2"])
def test_simulate_scheme_option(tmp_path, scheme, capsys):
    """--scheme selects the integrator; the default (auto) builds on ros2 for biceps_long."""
    out = tmp_path / "out.csv"
    args = ["simulate", str(MUSCLES), "--muscle", "biceps_long", "--duration", "0.05", "--activation", "0.5"]
    args += ["--path-length", "0.38", "--scheme", scheme, "--output", str(out)]
    assert main(args) == 0
    _, data = _read(out)
    params = compile_muscle(load_muscle_db(MUSCLES), "biceps_long")
    expected = MuscleBlock(params, scheme=scheme).simulate(data[:, 0], 0.5, 0.38)
    np.testing.assert_array_equal(data[:, 3], expected.force_n)
    assert MuscleBlock(params).muscle_scheme == "auto(ros2)"
    with pytest.raises(SystemExit) as exc:
        main([*args[:-4], "--scheme", "rk45"])
    assert exc.value.code == 2 and "invalid choice: 'rk45'" in capsys.readouterr().err


def test_scheme_choices_are_the_core_scheme_names():
    from vm_studio.core import batch, signals

    assert tuple(batch._SCHEMES) == signals.SCHEMES


def test_fiber_test_protocol(tmp_path):
    freq = tmp_path / "f.csv"
    freq.write_text("time_s,value\n0,2\n0.02,0\n")
    length = tmp_path / "l.csv"
    length.write_text("time_s,value\n0,1\n0.02,1\n0.04,1.1\n")
    out = tmp_path / "fiber.csv"
    rc = main(
        [
            "fiber-test",
            str(FIBERS),
            "--type",
            "S",
            "--duration",
            "0.05",
            "--frequency",
            str(freq),
            "--length",
            str(length),
            "--dt",
            "0.001",
            "--output",
            str(out),
        ]
    )
    assert rc == 0
    header, data = _read(out)
    assert tuple(header) == FIBER_COLUMNS
    t = data[:, 0]
    assert data[np.searchsorted(t, 0.019), 1] == 2.0 and data[np.searchsorted(t, 0.02), 1] == 0.0
    np.testing.assert_allclose(data[:, 2], np.interp(t, [0, 0.02, 0.04], [1, 1, 1.1]))
    assert data[np.searchsorted(t, 0.03), 3] == pytest.approx(5.0)  # V = 0.1 L0 / 0.02 s
    fp = compile_fiber(load_fiber_db(FIBERS), "S", 1.3)
    ref = simulate_fiber(fp, t, data[:, 1], data[:, 2])
    np.testing.assert_array_equal(data[:, -1], ref["force_F0"])


def test_check_reports_and_sets_exit_code(tmp_path, capsys):
    assert main(["check", str(MUSCLES)]) == 0
    assert "0 error(s)" in capsys.readouterr().out
    bad = tmp_path / "bad.yaml"
    text = FIBERS.read_text().replace("specific_tension_n_per_cm2: 31.8", "specific_tension_n_per_cm2: -1.0")
    assert text != FIBERS.read_text()
    bad.write_text(text)
    assert main(["check", str(bad)]) == 1
    out = capsys.readouterr().out
    assert "error" in out


@pytest.mark.parametrize(
    "argv",
    [
        [
            "simulate",
            "missing.yaml",
            "--muscle",
            "x",
            "--duration",
            "1",
            "--activation",
            "0.5",
            "--path-length",
            "0.3",
        ],
        [
            "simulate",
            str(MUSCLES),
            "--muscle",
            "nobody",
            "--duration",
            "1",
            "--activation",
            "0.5",
            "--path-length",
            "0.3",
        ],
        [
            "simulate",
            str(MUSCLES),
            "--muscle",
            "biceps_long",
            "--duration",
            "1",
            "--activation",
            "nofile.csv",
            "--path-length",
            "0.3",
        ],
        ["fiber-test", str(FIBERS), "--type", "ZZ", "--duration", "1", "--frequency", "1", "--length", "1"],
        ["fiber-test", str(FIBERS), "--type", "S", "--duration", "1", "--frequency", "1", "--length", "-1"],
        ["check", "missing.yaml"],
    ],
)
def test_bad_input_gives_one_clear_message(argv, capsys):
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc != 0
    assert err.startswith("vm-studio: error:") and "Traceback" not in err and err.count("\n") == 1


def test_bad_csv_header_and_bad_numbers(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,v\n0,1\n")
    rc = main(
        [
            "simulate",
            str(MUSCLES),
            "--muscle",
            "biceps_long",
            "--duration",
            "0.01",
            "--activation",
            str(bad),
            "--path-length",
            "0.3",
        ]
    )
    assert rc == 2 and "time_s,value" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(
            [
                "simulate",
                str(MUSCLES),
                "--muscle",
                "biceps_long",
                "--duration",
                "-1",
                "--activation",
                "0.5",
                "--path-length",
                "0.3",
            ]
        )
    assert exc.value.code == 2


def test_help_documents_the_arguments(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    text = capsys.readouterr().out
    for word in (
        "--muscle",
        "--duration",
        "--activation",
        "--path-length",
        "--dt",
        "--stimulus",
        "--output",
        "SPEC",
    ):
        assert word in text


# ------------------------------------------------------------------ what runs is valid, input ranges
def _one_error_line(capsys):
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("vm-studio: error: ") and "Traceback" not in err
    return err


def _broken_copy(tmp_path, old, new):
    """A copy of the arm database linked to a human fibre-type database with ``old`` replaced by ``new``."""
    fibers = FIBERS.read_text()
    assert old in fibers
    (tmp_path / "human.yaml").write_text(fibers.replace(old, new, 1))
    muscles = tmp_path / "arm.yaml"
    muscles.write_text(MUSCLES.read_text())
    return muscles


@pytest.mark.parametrize(
    "old, new, message",
    [
        ("      rho: 1.62", "      rho: 0", "ρ must be in [0.01, 50], got 0"),
        ("  ct: 27.8", "  ct: 0", "cT must be in [0.01, 10000], got 0"),
        ("    fmin_f05: 0.5", "    fmin_f05: 2.5", "fmin (2.5) must be below fmax (2)"),
        ("      cy: 0.35", "      cy: 2", "cY must be in [0, 1], got 2"),
    ],
)
def test_simulate_refuses_what_check_rejects(tmp_path, capsys, old, new, message):
    muscles = _broken_copy(tmp_path, old, new)
    assert main(["check", str(muscles)]) == 1
    assert message in capsys.readouterr().out
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    rc = main(
        ["simulate", str(muscles), "--muscle", "brachialis", "--duration", "0.01"]
        + ["--activation", "0.5", "--path-length", "0.13", "--output", str(tmp_path / "out.csv")]
    )
    assert rc == 2
    err = _one_error_line(capsys)
    assert "validation error" in err and message in err
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before  # no output file either


def test_fiber_test_refuses_what_check_rejects(tmp_path, capsys):
    _broken_copy(tmp_path, "      nf0: 2.1", "      nf0: 0")
    rc = main(
        ["fiber-test", str(tmp_path / "human.yaml"), "--type", "S", "--duration", "0.01"]
        + ["--frequency", "1", "--length", "1"]
    )
    assert rc == 2
    assert "nf0 must be in [0.01, 100], got 0" in _one_error_line(capsys)


@pytest.mark.parametrize("activation", ["2", "-0.5", "50"])
def test_activation_outside_0_1_is_an_error(activation, capsys):
    rc = main(
        ["simulate", str(MUSCLES), "--muscle", "brachialis", "--duration", "0.01"]
        + ["--activation", activation, "--path-length", "0.13"]
    )
    assert rc == 2
    assert f"--activation must lie in [0, 1] (a fraction, not a percentage), got {float(activation):g}" in (
        _one_error_line(capsys)
    )


@pytest.mark.parametrize(
    "duration, dt, extra, figure",
    [
        ("1e9", "0.001", [], "1e+12"),
        ("1e5", "0.001", [], "1e+08"),
        ("1", "1e-9", [], "1e+09"),
        ("1", "5e-324", [], "too many"),
        ("10", "0.001", ["--max-rows", "5000"], "1e+04"),
    ],
)
def test_output_size_is_refused_before_allocation(duration, dt, extra, figure, capsys):
    rc = main(
        ["simulate", str(MUSCLES), "--muscle", "brachialis", "--duration", duration, "--dt", dt]
        + ["--activation", "0.5", "--path-length", "0.13", *extra]
    )
    assert rc == 2
    err = _one_error_line(capsys)
    assert f"gives {figure} output rows, over the limit of" in err and "--max-rows" in err


def test_max_rows_can_be_raised(tmp_path):
    out = tmp_path / "out.csv"
    argv = ["simulate", str(MUSCLES), "--muscle", "brachialis", "--duration", "0.01", "--activation", "0.5"]
    argv += ["--path-length", "0.13", "--output", str(out)]
    assert main([*argv, "--max-rows", "5"]) == 2
    assert not out.exists()
    assert main([*argv, "--max-rows", "12"]) == 0
    assert len(out.read_text().splitlines()) == 12


@pytest.mark.parametrize(
    "option, value, message",
    [
        ("--length", "1e308", "--length must lie in [0.3, 2.5] L0"),
        ("--length", "0.1", "--length must lie in"),
        ("--frequency", "1000", "--frequency must lie in [0, 100]"),
        ("--lmax", "50", "--lmax must lie in [0.5, 5]"),
    ],
)
def test_fiber_test_input_ranges(option, value, message, capsys):
    options = {"--duration": "0.01", "--frequency": "1", "--length": "1", option: value}
    argv = ["fiber-test", str(FIBERS), "--type", "S"] + [x for kv in options.items() for x in kv]
    assert main(argv) == 2
    assert message in _one_error_line(capsys)


def test_check_of_a_fifo_does_not_block(tmp_path, capsys):
    import os

    fifo = tmp_path / "db.yaml"
    os.mkfifo(fifo)
    assert main(["check", str(fifo)]) == 2
    assert "not a regular file" in _one_error_line(capsys)


def test_chunked_csv_is_the_same_text_as_one_piece(monkeypatch, tmp_path):
    from vm_studio.core import signals

    argv = ["simulate", str(MUSCLES), "--muscle", "brachialis", "--duration", "0.05", "--activation", "0.5"]
    argv += ["--path-length", "0.13", "--output"]
    assert main([*argv, str(tmp_path / "one.csv")]) == 0
    monkeypatch.setattr(signals, "CSV_CHUNK_ROWS", 7)
    assert main([*argv, str(tmp_path / "chunks.csv")]) == 0
    assert (tmp_path / "one.csv").read_bytes() == (tmp_path / "chunks.csv").read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["chunks.csv", "one.csv"]  # no partial file left
