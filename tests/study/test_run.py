"""Running studies on a real Dask LocalCluster (2 worker processes): results are the bits of each
variant run alone, invalid variants are reported without stopping the study, an interrupted study
resumed gives the summary of an uninterrupted one, and an unreachable scheduler is one clear error."""

from __future__ import annotations

import json
import socket

import numpy as np
import pandas as pd
import pytest

from vm_studio.core import MuscleBlock
from vm_studio.core.signals import time_grid
from vm_studio.model.compile import compile_muscle
from vm_studio.model.storage import load_muscle_db, save_fiber_db, save_muscle_db
from vm_studio.study import METRICS, StudyError, load_study, run_study, trace_metrics
from vm_studio.study.variants import run_variant, variant_database, variant_inputs

from .conftest import HUMAN_ARM, write_study

SWEEP = """\
parameters:
  - {name: composition.S.fraction, lower: 0.1, upper: 0.9, n: 5, balance: F}
  - {name: inputs.activation.after, values: [0.4, 1.0]}
  - {name: recruitment_mode, values: [natural, natural_continuous]}
design: grid
chunk_size: 3
traces: {decimate: 1}
metrics: {rise_time_onset_s: 0.05}
"""


def _same(a: float, b: float) -> bool:
    return a == b or (np.isnan(a) and np.isnan(b))


@pytest.fixture(scope="module")
def sweep(tmp_path_factory, dask_client):
    folder = tmp_path_factory.mktemp("sweep")
    study = load_study(write_study(folder, SWEEP))
    summary = run_study(study, folder / "out", client=dask_client)
    return study, summary, folder / "out"


def test_summary_has_one_row_per_variant_with_every_column(sweep):
    study, summary, out = sweep
    assert len(summary) == study.n_variants == 20
    assert list(summary["variant_id"]) == list(range(20))
    assert (summary["status"] == "ok").all()
    for column in (
        "composition.S.fraction",
        "inputs.activation.after",
        "recruitment_mode",
        "pcsa_cm2",
        "f0_n",
        "fascicle_lmax_l0",
        *METRICS,
        "status",
        "message",
    ):
        assert column in summary.columns
    assert summary["f0_n"].iloc[0] == pytest.approx(compile_muscle(study.muscle_db, "biceps_long").f0_n)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "complete" and manifest["chunks_done"] == manifest["n_chunks"] == 7
    assert manifest["study_sha256"] == study.sha256 and manifest["core_sha256"]
    assert pd.read_parquet(out / "summary.parquet").equals(summary)


@pytest.mark.parametrize("variant_id", [0, 7, 13, 19])
def test_sampled_variants_equal_their_single_runs_bit_for_bit(sweep, variant_id):
    import zarr

    study, summary, out = sweep
    fraction, after, mode = study.variant_rows()[0][variant_id]
    # the variant rebuilt by hand from the file, run alone
    db = load_muscle_db(HUMAN_ARM)
    row = db.muscle_index("biceps_long")
    db.set_composition(row, "S", fraction, 5)
    db.set_composition(row, "F", 1.0 - fraction, 5)
    db.set_field("recruitment_mode", mode)
    t = time_grid(0.3, 1e-3)
    activation = np.where(t >= 0.05, after, 0.0)
    alone = MuscleBlock(compile_muscle(db, "biceps_long"), dt=1e-3).simulate(t, activation, 0.39)
    traces = zarr.open_group(str(out / "traces.zarr"), mode="r")
    for signal in ("force_n", "force_f0", "fascicle_length_l0", "fascicle_velocity_l0_per_s"):
        assert np.array_equal(traces[signal][variant_id], getattr(alone, signal)), signal
    expected = trace_metrics(
        t,
        alone.force_n,
        alone.force_f0,
        alone.fascicle_length_l0,
        alone.fascicle_velocity_l0_per_s,
        alone.path_length_m,
        0.05,
    )
    got = summary.iloc[variant_id]
    assert all(_same(float(got[k]), v) for k, v in expected.items())
    # the study's own single-run API gives the same bits
    again = run_variant(study, variant_id)["biceps_long"]
    assert np.array_equal(again.force_n, alone.force_n)


def test_a_variant_equals_vm_studio_simulate_on_its_database(sweep, tmp_path):
    from vm_studio import cli

    study, summary, out = sweep
    variant_id = 11
    db = variant_database(study, variant_id)
    save_fiber_db(db.fiber_db, tmp_path / "fibers.yaml")
    db.set_field("fiber_db_path", "fibers.yaml")
    save_muscle_db(db, tmp_path / "muscles.yaml")
    signals = variant_inputs(study, variant_id)
    lines = ["time_s,value"] + [
        f"{float(t)!r},{float(a)!r}" for t, a in zip(signals["time_s"], signals["activation"], strict=True)
    ]
    (tmp_path / "activation.csv").write_text("\n".join(lines) + "\n")
    code = cli.main(
        [
            "simulate",
            str(tmp_path / "muscles.yaml"),
            "--muscle",
            "biceps_long",
            "--duration",
            "0.3",
            "--dt",
            "0.001",
            "--activation",
            str(tmp_path / "activation.csv"),
            "--path-length",
            "0.39",
            "--output",
            str(tmp_path / "run.csv"),
        ]
    )
    assert code == 0
    table = pd.read_csv(tmp_path / "run.csv", engine="python")
    import zarr

    traces = zarr.open_group(str(out / "traces.zarr"), mode="r")
    assert np.array_equal(table["force_N"].to_numpy(), traces["force_n"][variant_id])
    assert float(summary.iloc[variant_id]["peak_force_n"]) == table["force_N"].max()


INVALID = """\
format: vm-studio-study
version: 1
muscle_database: {db}
muscles: [biceps_long, brachialis]
duration_s: 0.2
inputs:
  activation: {{shape: constant, value: 0.5}}
  path_length_m: {{shape: constant, value: 0.39}}
parameters:
  - {{name: composition.S.fraction}}
  - {{name: muscle.l0_cm, relative: true}}
  - {{name: inputs.activation.value}}
  - {{name: recruitment_mode}}
design:
  type: list
  variants:
    - {{composition.S.fraction: 0.46, muscle.l0_cm: 1.0, inputs.activation.value: 0.5,
       recruitment_mode: natural}}
    - {{composition.S.fraction: 0.90, muscle.l0_cm: 1.0, inputs.activation.value: 0.5,
       recruitment_mode: natural}}
    - {{composition.S.fraction: 0.46, muscle.l0_cm: -2.0, inputs.activation.value: 0.5,
       recruitment_mode: natural}}
    - {{composition.S.fraction: 0.46, muscle.l0_cm: 1.0, inputs.activation.value: 50,
       recruitment_mode: natural}}
    - {{composition.S.fraction: 0.46, muscle.l0_cm: 1.0, inputs.activation.value: 0.5,
       recruitment_mode: fes}}
chunk_size: 2
"""


def test_invalid_variants_are_reported_and_never_stop_the_study(tmp_path, dask_client):
    text = INVALID.format(db=HUMAN_ARM.as_posix())
    path = tmp_path / "invalid.yaml"
    path.write_text(text)
    summary = run_study(path, tmp_path / "out", client=dask_client)
    assert len(summary) == 10  # 5 variants x 2 muscles
    by = {(r.variant_id, r.muscle): r for r in summary.itertuples()}
    assert by[0, "biceps_long"].status == "ok"
    # one path for both muscles: 0.39 m is beyond brachialis's reachable path range
    assert by[0, "brachialis"].status == "invalid" and "path length range" in by[0, "brachialis"].message
    # 0.9 + 0.54 of F: the fractions sum to 1.44 (a validation warning) and the core refuses the units
    assert by[1, "biceps_long"].status == "invalid" and "biceps_long" in by[1, "biceps_long"].message
    assert by[2, "biceps_long"].status == "invalid" and "L0" in by[2, "biceps_long"].message
    assert np.isnan(by[2, "biceps_long"].peak_force_n)
    assert by[3, "biceps_long"].status == "invalid"
    assert "inputs.activation must lie in [0, 1]" in by[3, "biceps_long"].message
    assert by[4, "biceps_long"].status == "invalid" and "stimulus_pps" in by[4, "biceps_long"].message
    assert list(summary[summary.status == "ok"].variant_id) == [0]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_unreachable_scheduler_is_one_clear_error(tmp_path):
    study = load_study(write_study(tmp_path, SWEEP))
    address = f"tcp://127.0.0.1:{_free_port()}"
    with pytest.raises(StudyError) as info:
        run_study(study, tmp_path / "out", scheduler=address, connect_timeout_s=1.0)
    message = str(info.value)
    assert message.startswith(f"cannot reach the Dask scheduler at {address}") and "\n" not in message
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert manifest["status"] == "incomplete"


def test_interrupted_then_resumed_equals_uninterrupted(tmp_path, dask_client, sweep):
    study, uninterrupted, _ = sweep
    out = tmp_path / "out"
    calls = []

    def stop_after_two_chunks(p):
        calls.append(p)
        if p.done_chunks >= 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(study, out, client=dask_client, progress=stop_after_two_chunks)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "interrupted"
    kept = sorted(p.name for p in (out / "chunks").glob("*.parquet"))
    assert len(kept) >= 2
    partial = pd.read_parquet(out / "summary.parquet")
    assert len(partial) == 3 * len(kept)  # nothing finished is lost
    with pytest.raises(StudyError, match="already holds a study"):
        run_study(study, out, client=dask_client)
    seen = []
    resumed = run_study(study, out, client=dask_client, resume=True, progress=seen.append)
    assert seen[0].resumed_variants == 3 * len(kept)
    pd.testing.assert_frame_equal(resumed, uninterrupted)
    assert json.loads((out / "manifest.json").read_text())["status"] == "complete"
    import zarr

    again = zarr.open_group(str(out / "traces.zarr"), mode="r")
    first = zarr.open_group(str(sweep[2] / "traces.zarr"), mode="r")
    for signal in ("force_n", "fascicle_length_l0"):
        assert np.array_equal(again[signal][:], first[signal][:])


def test_resume_refuses_a_changed_study(tmp_path, dask_client, sweep, monkeypatch):
    study, _, out = sweep
    changed = load_study(write_study(tmp_path, SWEEP.replace("n: 5", "n: 6")))
    with pytest.raises(StudyError, match="the study file changed since the study was started"):
        run_study(changed, out, client=dask_client, resume=True)
    from vm_studio.study import output

    monkeypatch.setattr(output, "core_sha256", lambda: "0" * 64)
    with pytest.raises(StudyError, match="the numerical core changed"):
        run_study(study, out, client=dask_client, resume=True)


def test_missing_packages_are_named(tmp_path, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "zarr" else real(name, *a)
    )
    study = load_study(write_study(tmp_path, SWEEP))
    with pytest.raises(StudyError, match=r"missing: zarr \(pip install 'vm-studio\[study\]'\)"):
        run_study(study, tmp_path / "out")
    assert not (tmp_path / "out").exists()


TWO_MUSCLES = """\
format: vm-studio-study
version: 1
muscle_database: {db}
muscles: [biceps_long, brachialis]
duration_s: 0.2
inputs:
  activation: {{shape: ramp, start_s: 0.02, end_s: 0.1, before: 0.0, after: 0.8}}
  path_length_m: 0.39
muscle_inputs:
  brachialis: {{path_length_m: {{shape: sine, mean: 0.14, amplitude: 0.005, frequency_hz: 5}}}}
parameters:
  - {{name: muscle.mass_g, values: [0.9, 1.1], relative: true}}
  - {{name: inputs.activation.after, values: [0.5, 1.0]}}
design: grid
chunk_size: 3
"""


def test_muscles_with_their_own_inputs(tmp_path, dask_client):
    path = tmp_path / "two.yaml"
    path.write_text(TWO_MUSCLES.format(db=HUMAN_ARM.as_posix()))
    study = load_study(path)
    summary = run_study(study, tmp_path / "out", client=dask_client)
    assert len(summary) == 8 and (summary["status"] == "ok").all()
    assert list(summary["muscle"][:2]) == ["biceps_long", "brachialis"]
    for variant_id in (0, 3):
        alone = run_variant(study, variant_id)
        for muscle, result in alone.items():
            row = summary[(summary.variant_id == variant_id) & (summary.muscle == muscle)].iloc[0]
            assert row["peak_force_n"] == result.force_n.max()
            assert row["work_j"] != 0.0 if muscle == "brachialis" else row["work_j"] == 0.0
    signals = variant_inputs(study, 3, "brachialis")
    assert signals["path_length_m"].max() == pytest.approx(0.145) and signals["activation"][-1] == 1.0
