"""Fidelity guarantee: an exported block, run by a fresh interpreter in a virtual
environment where vm_studio is NOT installed (numpy only, so also no numba), writes a CSV byte-identical
to ``vm-studio simulate`` for the same inputs - for every muscle of both example databases and every
recruitment mode. CSV numbers are written with repr, so equal bytes mean equal float64 traces.
"""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import pytest

from vm_studio.export import package

from .conftest import EXAMPLE_DATABASES, RECRUITMENT_MODES

DURATION_S = "0.25"
DT_S = "0.001"
ACTIVATION = [(0.0, 0.0), (0.03, 0.2), (0.1, 1.0), (0.18, 0.6), (0.25, 0.05)]
STIMULUS_PPS = [(0.0, 12.0), (0.1, 30.0), (0.25, 45.0)]
PATH_FRACTIONS = [(0.0, 0.90), (0.08, 0.93), (0.16, 0.87), (0.25, 0.91)]  # of the maximal path length


def spec_file(folder: Path, name: str, knots) -> str:
    """A SPEC CSV file (header ``time_s,value``) as ``vm-studio simulate`` reads it."""
    path = folder / f"{name}.csv"
    path.write_text("time_s,value\n" + "".join(f"{t!r},{v!r}\n" for t, v in knots))
    return str(path)


def simulate_args(muscle, mode, folder: Path) -> list[str]:
    """Inputs for one muscle: activation ramps, lengthening then shortening near 0.9 of path Lmax."""
    lmax_m = muscle.path_lmax_cm / 100.0
    path_knots = [(t, lmax_m * f) for t, f in PATH_FRACTIONS]
    args = [
        "--activation",
        spec_file(folder, "activation", ACTIVATION),
        "--path-length",
        spec_file(folder, f"path_{abs(hash(muscle.name))}", path_knots),
        "--duration",
        DURATION_S,
        "--dt",
        DT_S,
    ]
    if mode == "fes":
        args += ["--stimulus", spec_file(folder, "stimulus", STIMULUS_PPS)]
    return args


def app_simulate_csv(db_path: Path, muscle_name: str, args: list[str], output: Path) -> None:
    """``vm-studio simulate DB --muscle NAME ARGS --output FILE``, in this process."""
    from vm_studio import cli

    status = cli.main(["simulate", str(db_path), "--muscle", muscle_name, *args, "--output", str(output)])
    assert status in (0, None), f"vm-studio simulate failed with status {status}"


def mode_database(db, mode: str, folder: Path) -> Path:
    """A copy of ``db`` with the recruitment mode set, saved in ``folder`` (linked to the same fibre file)."""
    from vm_studio.model.storage import save_muscle_db

    copy = db.copy()
    copy.set_field("recruitment_mode", mode)
    return save_muscle_db(copy, folder / f"{Path(db.path).stem}_{mode}.yaml")


DRIVER = textwrap.dedent(
    """
    import importlib, json, sys
    jobs = json.load(open(sys.argv[1]))
    for job in jobs:
        module = importlib.import_module(job["module"])
        status = module.main(job["args"])
        assert status == 0, (job, status)
    assert "vm_studio" not in sys.modules and "numba" not in sys.modules
    print("ok", len(jobs))
    """
)


@pytest.mark.parametrize("mode", RECRUITMENT_MODES)
@pytest.mark.parametrize("db_name", EXAMPLE_DATABASES)
def test_exported_block_matches_simulate_bit_for_bit(
    db_name, mode, example_databases, fresh_python, tmp_path
):
    db_path = mode_database(example_databases[db_name], mode, tmp_path)
    from vm_studio.model.storage import load_muscle_db

    db = load_muscle_db(db_path)
    pkg = f"blocks_{Path(db_name).stem}_{mode}"
    report = package.export_blocks(db, tmp_path / pkg)
    assert sorted(report.added) == sorted(m.name for m in db.muscles)
    assert package.core_hash(tmp_path / pkg / "_vm_core") == package.core_hash()

    jobs = []
    for muscle in db.muscles:
        module = report.modules[muscle.name]
        args = simulate_args(muscle, mode, tmp_path)
        app_simulate_csv(db_path, muscle.name, args, tmp_path / f"app_{module}.csv")
        jobs.append(
            {"module": f"{pkg}.{module}", "args": [*args, "--output", str(tmp_path / f"blk_{module}.csv")]}
        )
    (tmp_path / "jobs.json").write_text(json.dumps(jobs))
    (tmp_path / "driver.py").write_text(DRIVER)
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    proc = fresh_python.run(
        [tmp_path / "driver.py", tmp_path / "jobs.json"], cwd=run_dir, extra_path=[tmp_path]
    )
    assert proc.stdout.split() == ["ok", str(len(jobs))]

    for muscle in db.muscles:
        module = report.modules[muscle.name]
        app = (tmp_path / f"app_{module}.csv").read_bytes()
        blk = (tmp_path / f"blk_{module}.csv").read_bytes()
        assert app.count(b"\n") == round(float(DURATION_S) / float(DT_S)) + 2  # header + rows
        assert blk == app, (
            f"{db_name} / {mode} / {muscle.name}: exported block differs from vm-studio simulate"
        )
        forces = np.loadtxt(tmp_path / f"app_{module}.csv", delimiter=",", skiprows=1)[:, 3]
        assert np.all(np.isfinite(forces)) and forces.max() > 0.0  # a real trace, not zeros


def test_python_dash_m_in_fresh_venv(example_databases, fresh_python, tmp_path):
    """``python -m DIR.muscle`` itself (not only main()) in the fresh interpreter, CSV to stdout and file."""
    db = example_databases["feline_hindlimb.yaml"]
    report = package.export_blocks(db, tmp_path / "cat_blocks", muscle_names=["soleus"])
    muscle = db.muscles[db.muscle_index("soleus")]
    args = simulate_args(muscle, db.recruitment_mode, tmp_path)
    app_simulate_csv(Path(db.path), "soleus", args, tmp_path / "app.csv")
    module = f"cat_blocks.{report.modules['soleus']}"
    out = fresh_python.run(["-m", module, *args], cwd=tmp_path)
    assert out.stdout.encode() == (tmp_path / "app.csv").read_bytes()
    fresh_python.run(["-m", module, *args, "--output", tmp_path / "blk.csv"], cwd=tmp_path)
    assert (tmp_path / "blk.csv").read_bytes() == (tmp_path / "app.csv").read_bytes()
    # The block API in the fresh interpreter: construct, reset, step, extra outputs, simulate.
    code = textwrap.dedent(
        f"""
        import numpy as np
        from cat_blocks import get_block, BLOCKS
        from {module} import {report.modules["soleus"].title().replace("_", "")} as Block
        assert get_block("soleus") is Block
        b = Block()
        b.reset({muscle.path_lmax_cm / 100 * 0.9!r}, activation=0.5)
        # the contract: step() with the steps of a time grid reproduces simulate() on that grid bit for bit
        # (arange * 0.001 has differences 1 ulp off 0.001, which changes the last digits)
        t = np.arange(51) * 0.001
        forces = [b.step(t[k] - t[k - 1], 0.5, {muscle.path_lmax_cm / 100 * 0.9!r}) for k in range(1, 51)]
        assert all(np.isfinite(forces)) and forces[-1] > 0
        print(b.force_n, b.force_f0, b.fascicle_length_l0, b.fascicle_velocity_l0_per_s, b.activation)
        r = b.simulate(t, np.full_like(t, 0.5), np.full_like(t, {muscle.path_lmax_cm / 100 * 0.9!r}))
        assert r.force_n.shape == (51,) and r.force_n[-1] == forces[-1], (r.force_n[-1], forces[-1])
        """
    )
    out = fresh_python.run(["-c", code], cwd=tmp_path)
    force_n, _force_f0, length, _velocity, activation = map(float, out.stdout.split())
    assert activation == 0.5 and force_n > 0 and length > 0


def test_off_grid_duration_and_other_step(example_databases, fresh_python, tmp_path):
    """A duration that is not a multiple of dt (the last row is at ``duration``) and dt = 0.7 ms."""
    db = example_databases["human_arm.yaml"]
    report = package.export_blocks(db, tmp_path / "arm_grid", muscle_names=["anconeus"])
    muscle = db.muscles[db.muscle_index("anconeus")]
    args = simulate_args(muscle, db.recruitment_mode, tmp_path)
    args[args.index("--duration") + 1] = "0.1234"
    args[args.index("--dt") + 1] = "0.0007"
    app_simulate_csv(Path(db.path), "anconeus", args, tmp_path / "app.csv")
    module = f"arm_grid.{report.modules['anconeus']}"
    fresh_python.run(["-m", module, *args, "--output", tmp_path / "blk.csv"], cwd=tmp_path)
    app = (tmp_path / "app.csv").read_bytes()
    assert (tmp_path / "blk.csv").read_bytes() == app
    assert app.splitlines()[-1].startswith(b"0.1234,")


@pytest.mark.parametrize("scheme", ["sdirk2", "ros2", "ros2_resolved"])
def test_scheme_option_matches_simulate(example_databases, fresh_python, tmp_path, scheme):
    """``--scheme`` forces the integrator on the exported block as on ``vm-studio simulate``; the forced
    scheme's trace differs from the default's where the default ("auto", error-controlled) builds on the
    other one."""
    db = example_databases["human_arm.yaml"]
    auto_picks = {"anconeus": "ros2", "pectoralis_major_clavicular": "ros2_resolved"}
    names = list(auto_picks)
    report = package.export_blocks(db, tmp_path / "arm_scheme", muscle_names=names)
    for name in names:
        muscle = db.muscles[db.muscle_index(name)]
        args = simulate_args(muscle, db.recruitment_mode, tmp_path)
        app_simulate_csv(Path(db.path), name, [*args, "--scheme", scheme], tmp_path / "app.csv")
        app_simulate_csv(Path(db.path), name, args, tmp_path / "default.csv")
        module = f"arm_scheme.{report.modules[name]}"
        out = tmp_path / "blk.csv"
        fresh_python.run(["-m", module, *args, "--scheme", scheme, "--output", out], cwd=tmp_path)
        app = (tmp_path / "app.csv").read_bytes()
        assert out.read_bytes() == app, (name, scheme)
        if auto_picks[name] != scheme:
            assert app != (tmp_path / "default.csv").read_bytes(), (name, scheme)


def test_interpolation_option_matches_simulate(example_databases, fresh_python, tmp_path):
    """``--interpolation hold`` (inputs held over each step, the FMUs' convention) gives the exported
    block the bytes of ``vm-studio simulate --interpolation hold``, and a trace other than linear's."""
    db = example_databases["human_arm.yaml"]
    name = "brachialis"
    report = package.export_blocks(db, tmp_path / "arm_hold", muscle_names=[name])
    muscle = db.muscles[db.muscle_index(name)]
    args = simulate_args(muscle, db.recruitment_mode, tmp_path)
    app_simulate_csv(Path(db.path), name, [*args, "--interpolation", "hold"], tmp_path / "app.csv")
    app_simulate_csv(Path(db.path), name, args, tmp_path / "linear.csv")
    out = tmp_path / "blk.csv"
    module = f"arm_hold.{report.modules[name]}"
    fresh_python.run(["-m", module, *args, "--interpolation", "hold", "--output", out], cwd=tmp_path)
    assert out.read_bytes() == (tmp_path / "app.csv").read_bytes()
    assert out.read_bytes() != (tmp_path / "linear.csv").read_bytes()


def test_block_cli_errors(example_databases, fresh_python, tmp_path):
    """Bad inputs give one error line and exit status 2, as vm-studio simulate does."""
    db = example_databases["human_arm.yaml"].copy()
    db.set_field("recruitment_mode", "fes")
    report = package.export_blocks(db, tmp_path / "fes_blocks", muscle_names=["anconeus"])
    module = f"fes_blocks.{report.modules['anconeus']}"
    base = ["--activation", "0.5", "--path-length", "0.05", "--duration", "0.01"]
    proc = fresh_python.run(["-m", module, *base], cwd=tmp_path, check=False)
    assert proc.returncode == 2 and "--stimulus" in proc.stderr and "Traceback" not in proc.stderr
    proc = fresh_python.run(["-m", module, *base, "--stimulus", "nope.csv"], cwd=tmp_path, check=False)
    assert proc.returncode == 2 and "neither a number nor an existing regular CSV file" in proc.stderr
    proc = fresh_python.run(["-m", module, "--help"], cwd=tmp_path)
    assert "--path-length" in proc.stdout and "time_s,value" in proc.stdout
