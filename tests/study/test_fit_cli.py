"""``vm-studio fit`` end to end through vm_studio.study.cli_fit.add_parser on an argparse parser: a run on
an existing scheduler, a run on the local cluster it starts, and errors as ValueError (one line)."""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from vm_studio.model.errors import VMFileError
from vm_studio.study import cli_fit

from .test_fit import TRUTH, synthetic_fibre_fit


def parse(argv):
    parser = argparse.ArgumentParser(prog="vm-studio")
    cli_fit.add_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(argv)


def test_fit_on_an_existing_scheduler(tmp_path, dask_cluster, capsys):
    fit = synthetic_fibre_fit(tmp_path, 11, 0.002, {k: v * 0.7 for k, v in TRUTH.items()})
    out = tmp_path / "out"
    args = parse(
        [
            "fit",
            str(fit.path),
            "--output",
            str(out),
            "--scheduler",
            dask_cluster.scheduler_address,
            "--starts",
            "2",
        ]
    )
    assert args.run(args) == 0
    captured = capsys.readouterr()
    assert "fiber_type.F.tf1_ms = " in captured.out and "95 % CI" in captured.out
    assert "converged" in captured.out and "RMSE" in captured.out
    assert (
        "fit: start 2/2," in captured.err and "evaluations, cost" in captured.err and "best" in captured.err
    )
    results = json.loads((out / "results.json").read_text())
    assert results["status"] == "converged" and len(results["starts"]) == 2
    estimate = [p["estimate"] for p in results["parameters"]]
    np.testing.assert_allclose(estimate, list(TRUTH.values()), rtol=0.05)


def test_fit_starts_and_stops_its_local_cluster(tmp_path, capsys):
    fit = synthetic_fibre_fit(tmp_path, 12, 0.004, dict(TRUTH))
    args = parse(["fit", str(fit.path), "--output", str(tmp_path / "out"), "--workers", "1"])
    assert args.run(args) == 0, capsys.readouterr().err
    assert (tmp_path / "out" / "report.md").is_file()


def test_errors_are_one_line_value_errors(tmp_path, dask_cluster):
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: vm-studio-fit\nversion: 1\n")
    args = parse(["fit", str(bad), "--output", str(tmp_path / "out")])
    with pytest.raises(VMFileError, match="no database") as info:
        args.run(args)
    assert "\n" not in str(info.value) and not (tmp_path / "out").exists()
    fit = synthetic_fibre_fit(tmp_path / "f", 1, 0.004, dict(TRUTH))
    args = parse(["fit", str(fit.path), "--output", str(tmp_path / "o"), "--scheduler", "tcp://127.0.0.1:1"])
    args.connect_timeout = 0.5
    with pytest.raises(ValueError, match="cannot reach the Dask scheduler"):
        args.run(args)
    with pytest.raises(SystemExit):
        parse(["fit", str(fit.path), "--output", "x", "--starts", "0"])


# The driver restores Python's Ctrl-C handler: a test run started in the background of a shell inherits
# SIGINT ignored, and a terminal session (what the test stands for) has it.
DRIVER = """\
import argparse, signal, sys
from vm_studio.study import cli_fit

if __name__ == "__main__":
    signal.signal(signal.SIGINT, signal.default_int_handler)
    parser = argparse.ArgumentParser(prog="vm-studio")
    cli_fit.add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(sys.argv[1:])
    sys.exit(args.run(args))
"""


@pytest.mark.skipif(sys.platform == "win32", reason="process groups and SIGINT are POSIX")
def test_ctrl_c_writes_the_best_point_and_exits_130(tmp_path):
    fit = synthetic_fibre_fit(tmp_path, 13, 0.001, {k: v * 1.3 for k, v in TRUTH.items()})
    (tmp_path / "driver.py").write_text(DRIVER)
    # one short fit to completion first: a fresh checkout's workers compile the kernel (cold numba
    # cache, minutes), and the Ctrl-C below must reach a running fit, not the cluster's start-up
    warm = synthetic_fibre_fit(tmp_path / "warm", 13, 0.001, dict(TRUTH))
    warm_run = [
        sys.executable,
        str(tmp_path / "driver.py"),
        "fit",
        str(warm.path),
        "--output",
        str(tmp_path / "w"),
    ]
    done = subprocess.run([*warm_run, "--workers", "2"], capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    out = tmp_path / "out"
    process = subprocess.Popen(
        [sys.executable, str(tmp_path / "driver.py"), "fit", str(fit.path), "--output", str(out)]
        + ["--workers", "2", "--starts", "5000"],  # far more than fit before the Ctrl-C below
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 600  # a fresh checkout compiles the kernel first (cold numba cache)
    while not (out / "best.json").exists() and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.1)
    time.sleep(0.5)
    os.killpg(process.pid, signal.SIGINT)  # what Ctrl-C on a terminal does
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    assert "Traceback" not in err and "interrupted; the best point so far is written" in err
    results = json.loads((out / "results.json").read_text())
    assert results["status"] == "interrupted"
    assert "interrupted" in (out / "report.md").read_text()


def test_registered_in_the_vm_studio_command(tmp_path, capsys):
    from vm_studio import cli

    assert "vm_studio.study.cli_fit" in cli.SUBCOMMAND_MODULES
    bad = tmp_path / "fit.yaml"
    bad.write_text("format: vm-studio-fit\nversion: 7\n", encoding="utf-8")
    assert cli.main(["fit", str(bad), "--output", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("vm-studio: error: ") and "version 7 is not supported" in err
    assert err.count("\n") == 1 and not (tmp_path / "out").exists()
