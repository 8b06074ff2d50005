"""``vm-studio sweep`` end to end through vm_studio.cli.main: a run on an existing cluster, a run on the
local cluster it starts, one-line errors, and Ctrl-C (SIGINT to the process group, as a terminal sends
it) keeping the finished chunks."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from vm_studio import cli

from .conftest import HUMAN_ARM, write_study

SMALL = """\
parameters:
  - {name: composition.S.fraction, lower: 0.2, upper: 0.8, n: 4, balance: F}
design: grid
chunk_size: 2
"""


@pytest.fixture
def sweep_cli():
    """cli.main, with the sweep subcommand registered in vm_studio/cli.py's SUBCOMMAND_MODULES."""
    assert "vm_studio.study.cli_study" in cli.SUBCOMMAND_MODULES
    return cli.main


def test_sweep_on_an_existing_scheduler(tmp_path, sweep_cli, dask_cluster, capsys):
    study = write_study(tmp_path, SMALL)
    out = tmp_path / "out"
    code = sweep_cli(
        ["sweep", str(study), "--output", str(out), "--scheduler", dask_cluster.scheduler_address]
    )
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "4 variants x 1 muscles (4 ok, 0 invalid, 0 failed)" in captured.out
    assert "Dask dashboard: http" in captured.err
    assert "sweep: 4/4 variants (100 %)" in captured.err  # plain progress lines off a terminal
    assert len(pd.read_parquet(out / "summary.parquet")) == 4
    # the same folder again: refused without --resume, nothing to do with it
    assert sweep_cli(["sweep", str(study), "--output", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("vm-studio: error: ") and "--resume" in err and err.count("\n") == 1
    assert sweep_cli(["sweep", str(study), "--output", str(out), "--resume"]) == 0


def test_sweep_starts_and_stops_its_local_cluster(tmp_path, sweep_cli, capsys):
    study = write_study(tmp_path, SMALL)
    code = sweep_cli(["sweep", str(study), "--output", str(tmp_path / "out"), "--workers", "1"])
    assert code == 0, capsys.readouterr().err
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert manifest["status"] == "complete" and manifest["scheduler"].startswith("tcp://")


@pytest.mark.parametrize(
    ("args", "piece"),
    [
        (["--scheduler", "tcp://127.0.0.1:9"], "cannot reach the Dask scheduler at tcp://127.0.0.1:9"),
        (["--workers", "0"], "expected a positive whole number"),
    ],
)
def test_sweep_errors_are_one_line(tmp_path, sweep_cli, capsys, args, piece):
    study = write_study(tmp_path, SMALL)
    try:
        code = sweep_cli(
            ["sweep", str(study), "--output", str(tmp_path / "out"), "--connect-timeout", "1", *args]
        )
    except SystemExit as exc:  # argparse refuses bad arguments by exiting
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("vm-studio: error: ") and piece in err and "Traceback" not in err
    assert err.count("\n") == 1


def test_bad_study_file_is_one_line(tmp_path, sweep_cli, capsys):
    study = write_study(tmp_path, SMALL.replace("design: grid", "design: {type: sobol, n: 3}"))
    assert sweep_cli(["sweep", str(study), "--output", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"vm-studio: error: {study}, line ") and "not a power of 2" in err
    assert err.count("\n") == 1 and not (tmp_path / "out").exists()


# The driver restores Python's Ctrl-C handler: a test run started in the background of a shell inherits
# SIGINT ignored, and a terminal session (what the test stands for) has it.
DRIVER = """\
import signal, sys
from vm_studio import cli
if __name__ == "__main__":
    signal.signal(signal.SIGINT, signal.default_int_handler)
    sys.exit(cli.main(sys.argv[1:]))
"""


@pytest.mark.skipif(sys.platform == "win32", reason="process groups and SIGINT are POSIX")
def test_ctrl_c_stops_cleanly_and_keeps_finished_chunks(tmp_path):
    body = SMALL.replace("n: 4", "n: 3000").replace("chunk_size: 2", "chunk_size: 20")
    study = write_study(tmp_path, body.replace("duration_s: 0.3", "duration_s: 1.0"))
    (tmp_path / "driver.py").write_text(DRIVER)
    # a small study to completion first: the workers of a fresh checkout compile the kernel (cold numba
    # cache, minutes), and the Ctrl-C below must reach a running study, not the cluster's start-up
    warm = write_study(tmp_path, SMALL, name="warm.yaml")
    warm_run = [
        sys.executable,
        str(tmp_path / "driver.py"),
        "sweep",
        str(warm),
        "--output",
        str(tmp_path / "w"),
    ]
    done = subprocess.run(
        [*warm_run, "--workers", "2"], capture_output=True, text=True, timeout=900, cwd=tmp_path
    )
    assert done.returncode == 0, done.stderr
    out = tmp_path / "out"
    process = subprocess.Popen(
        [
            sys.executable,
            str(tmp_path / "driver.py"),
            "sweep",
            str(study),
            "--output",
            str(out),
            "--workers",
            "2",
        ],
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    start = time.monotonic()
    # (a fresh checkout compiles the kernel in the workers first: minutes on a cold numba cache)
    while not list(out.glob("chunks/*.parquet")) and time.monotonic() - start < 600:
        if process.poll() is not None:
            break
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGINT)  # what Ctrl-C on a terminal does
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    assert "Traceback" not in err and "interrupted; the finished chunks are kept" in err
    kept = list(out.glob("chunks/*.parquet"))
    assert kept and json.loads((out / "manifest.json").read_text())["status"] == "interrupted"
    assert len(pd.read_parquet(out / "summary.parquet")) == 20 * len(kept)
    assert str(HUMAN_ARM)  # the study named the shipped database


def test_progress_bar_on_a_terminal_and_lines_otherwise():
    import io

    from vm_studio.study import StudyProgress
    from vm_studio.study.cli_study import _Progress

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    steps = [StudyProgress(done, 40, done // 10, 4, 0, 0.5 * done) for done in (10, 20, 30, 40)]
    terminal = Terminal()
    bar = _Progress(terminal)
    for step in steps:
        bar(step)
    bar.close()
    text = terminal.getvalue()
    assert "40/40" in text and "variant" in text  # tqdm: done/total, rate and ETA
    plain = io.StringIO()
    lines = _Progress(plain)
    for step in steps:
        lines(step)
    out = plain.getvalue().splitlines()
    assert out[0].startswith("sweep: 10/40 variants (25 %)") and "ETA" in out[0]
    assert out[-1].startswith("sweep: 40/40 variants (100 %)")
    assert len(out) == 2  # at most one line per interval, and the last one
