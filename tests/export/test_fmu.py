"""FMU export: every exported FMU passes FMPy's validation and, simulated with
``fmpy.simulate_fmu`` on a sinusoidal activation and path, matches ``vm-studio simulate`` within 1e-9
relative.

Convention compared (FMI 2.0 co-simulation; docs/using-muscles.md): the inputs set at communication
point t_k are the values at t_k, held over the step, so the FMU's output at t_k+1 equals row k+1 of
``vm-studio simulate --interpolation hold`` (``MuscleBlock.simulate(..., interpolation="hold")``) driven
by the same samples.

Every FMU runs in a child interpreter (``fmpy.simulate_fmu`` there; pytest's process never loads an FMU,
see ``_run_fmu``), with numba: the FMUs import their core from its persistent copy in the session's
cache folder (conftest ``fmu_core_cache``), compiled once. One test runs an FMU twice in a fresh
interpreter where ``vm_studio`` cannot be imported, and checks that the second run compiles nothing.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
pytest.importorskip("pythonfmu")

from fmpy.validation import validate_fmu  # noqa: E402

from vm_studio.core.block import MuscleBlock  # noqa: E402
from vm_studio.export.fmu import export_fmus, fmu_variables, is_vm_studio_fmu  # noqa: E402
from vm_studio.export.package import ExportError  # noqa: E402
from vm_studio.model.compile import compile_muscle  # noqa: E402
from vm_studio.model.storage import load_muscle_db  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
ARM_DB = REPO / "databases" / "human_arm.yaml"
NATURAL = ["biceps_long", "triceps_long"]
FES_MUSCLE = "brachialis"
OUTPUTS = ["force_n", "force_f0", "fascicle_length_l0", "fascicle_velocity_l0_per_s"]
RTOL = 1e-9


@pytest.fixture(scope="module")
def arm_db():
    return load_muscle_db(ARM_DB)


@pytest.fixture(scope="module")
def fes_db():
    db = load_muscle_db(ARM_DB)
    db.set_field("recruitment_mode", "fes")
    return db


@pytest.fixture(scope="module")
def fmus(arm_db, fes_db, tmp_path_factory):
    out = tmp_path_factory.mktemp("fmus")
    natural = export_fmus(arm_db, out / "natural", NATURAL)
    fes = export_fmus(fes_db, out / "fes", [FES_MUSCLE])
    return {**dict(zip(NATURAL, natural, strict=True)), "fes:" + FES_MUSCLE: fes[0]}


def _signals(h: float, duration: float = 1.0, fes: bool = False):
    t = np.arange(round(duration / h) + 1) * h
    act = 0.5 + 0.45 * np.sin(2 * np.pi * 2.0 * t)
    path = 0.0
    columns = {"activation": act}
    if fes:
        columns["stimulus_pps"] = 25.0 + 15.0 * np.sin(2 * np.pi * 3.0 * t)
    return t, columns, path


def _path_signal(params, t):
    rest = params.l0t_m + params.l0_m  # a path around L0T + L0, +-1.5 cm
    return rest + 0.015 * np.sin(2 * np.pi * 1.5 * t + 0.3)


_WORKER = textwrap.dedent(
    """
    import json, sys
    import numpy as np, fmpy
    job = json.load(open(sys.argv[1]))
    data = np.load(job["inputs"])
    names = job["names"]
    signal = np.zeros(data.shape[0], dtype=[("time", np.float64)] + [(n, np.float64) for n in names])
    signal["time"] = data[:, 0]
    for i, n in enumerate(names):
        signal[n] = data[:, i + 1]
    r = fmpy.simulate_fmu(job["fmu"], start_time=0.0, stop_time=float(data[-1, 0]), step_size=job["h"],
                          output_interval=job["h"], input=signal, output=job["outputs"],
                          start_values=job["start_values"], validate=True)
    np.save(job["result"], np.column_stack([r["time"]] + [r[n] for n in job["outputs"]]))
    """
)


def _run_fmu(fmu: Path, t, inputs: dict[str, np.ndarray], h: float, start_values=None):
    """fmpy.simulate_fmu in a child interpreter (the FMU's Python runs there, not in pytest's process:
    in-process pythonfmu FMUs next to numba-compiled code sometimes aborted the interpreter at exit)."""
    work = Path(tempfile.mkdtemp(prefix="fmu_run_"))
    names = list(inputs)
    np.save(work / "inputs.npy", np.column_stack([t] + [inputs[n] for n in names]))
    job = {
        "fmu": str(fmu),
        "inputs": str(work / "inputs.npy"),
        "result": str(work / "result.npy"),
        "h": h,
        "names": names,
        "outputs": OUTPUTS,
        "start_values": start_values or {},
    }
    (work / "job.json").write_text(json.dumps(job))
    env = {k: v for k, v in os.environ.items() if k != "VM_STUDIO_NO_NUMBA"}
    done = subprocess.run(
        [sys.executable, "-c", _WORKER, str(work / "job.json")],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    out = np.load(work / "result.npy")
    return {"time": out[:, 0], **{name: out[:, i + 1] for i, name in enumerate(OUTPUTS)}}


def _reference(params, t, inputs, dt=1e-3):
    """vm-studio simulate (the core's MuscleBlock.simulate) on the same samples, each held over its step."""
    block = MuscleBlock(params, dt=dt)
    return block.simulate(
        t,
        inputs["activation"],
        inputs["path_length_m"],
        stimulus_pps=inputs.get("stimulus_pps"),
        interpolation="hold",
    )


def _max_rel(result, reference) -> float:
    worst = 0.0
    for name in OUTPUTS:
        x = np.asarray(result[name])
        y = np.asarray(getattr(reference, name))
        assert x.shape == y.shape, name
        scale = max(float(np.max(np.abs(y))), 1e-300)
        worst = max(worst, float(np.max(np.abs(x - y))) / scale)
    return worst


# ---------------------------------------------------------------------------------------------- tests
def test_every_fmu_passes_fmpy_validation(fmus):
    for fmu in fmus.values():
        assert validate_fmu(str(fmu)) == [], fmu
        assert is_vm_studio_fmu(fmu)


def test_model_description_ports_parameters_and_units(fmus, arm_db, fes_db):
    for key, fmu in fmus.items():
        fes = key.startswith("fes:")
        muscle = key.removeprefix("fes:")
        params = compile_muscle(fes_db if fes else arm_db, muscle)
        md = fmpy.read_model_description(str(fmu), validate=True)
        assert md.fmiVersion == "2.0" and md.coSimulation is not None
        assert md.defaultExperiment.stepSize == "0.001"
        units = {u.name for u in md.unitDefinitions}
        assert {"N", "m", "s", "kg", "1", "pps", "F0", "L0", "L0/s"} <= units
        by_name = {v.name: v for v in md.modelVariables}
        expected = fmu_variables(fes)
        assert [v.name for v in md.modelVariables if v.causality == "input"] == expected["inputs"]
        assert [v.name for v in md.modelVariables if v.causality == "output"] == expected["outputs"]
        assert [v.name for v in md.modelVariables if v.causality == "parameter"] == expected["parameters"]
        for name in expected["constants"]:
            assert by_name[name].variability == "constant"
        for name, unit in {
            "activation": "1",
            "path_length_m": "m",
            "force_n": "N",
            "force_f0": "F0",
            "fascicle_length_l0": "L0",
            "fascicle_velocity_l0_per_s": "L0/s",
            "dt_s": "s",
            "f0_n": "N",
            "l0_m": "m",
            "l0t_m": "m",
            "moving_mass_kg": "kg",
            "fascicle_lmax_l0": "L0",
            "pcsa_cm2": "cm2",
            "ur": "1",
        }.items():
            assert by_name[name].unit == unit, name
        if fes:
            assert by_name["stimulus_pps"].unit == "pps"
        for name in ("f0_n", "l0_m", "l0t_m", "moving_mass_kg", "fascicle_lmax_l0", "pcsa_cm2", "ur"):
            assert float(by_name[name].start) == getattr(params, name), name  # written with 16 digits
        assert by_name["dt_s"].variability == "fixed" and float(by_name["dt_s"].start) == 1e-3


@pytest.mark.parametrize("key", [*NATURAL, "fes:" + FES_MUSCLE])
def test_fmu_matches_simulate_on_a_sinusoid(fmus, arm_db, fes_db, key):
    fes = key.startswith("fes:")
    params = compile_muscle(fes_db if fes else arm_db, key.removeprefix("fes:"))
    h = 1e-3  # communication step = internal step
    t, inputs, _ = _signals(h, fes=fes)
    inputs["path_length_m"] = _path_signal(params, t)
    result = _run_fmu(fmus[key], t, inputs, h)
    np.testing.assert_allclose(result["time"], t, rtol=0, atol=1e-12)
    reference = _reference(params, t, inputs)
    assert np.max(reference.force_n) > 0.2 * params.f0_n  # the sinusoid really activates the muscle
    assert _max_rel(result, reference) <= RTOL


def test_internal_step_is_independent_of_the_communication_step(fmus, arm_db):
    params = compile_muscle(arm_db, "biceps_long")
    for h in (5e-3, 2.5e-3):  # 5 internal steps of 1 ms; 3 equal steps of 0.833 ms (as simulate splits)
        t, inputs, _ = _signals(h, duration=0.5)
        inputs["path_length_m"] = _path_signal(params, t)
        result = _run_fmu(fmus["biceps_long"], t, inputs, h)
        reference = _reference(params, t, inputs)
        assert _max_rel(result, reference) <= RTOL, h
    # and dt_s is a parameter: 0.5 ms internal steps inside 1 ms communication steps
    t, inputs, _ = _signals(1e-3, duration=0.3)
    inputs["path_length_m"] = _path_signal(params, t)
    result = _run_fmu(fmus["biceps_long"], t, inputs, 1e-3, start_values={"dt_s": 5e-4})
    assert _max_rel(result, _reference(params, t, inputs, dt=5e-4)) <= RTOL
    coarse = _reference(params, t, inputs, dt=1e-3)
    assert np.max(np.abs(result["force_n"] - coarse.force_n)) > 0.0  # the parameter really changed dt


def test_settable_parameter_changes_the_block(fmus, arm_db):
    params = compile_muscle(arm_db, "triceps_long")
    t, inputs, _ = _signals(1e-3, duration=0.3)
    inputs["path_length_m"] = _path_signal(params, t)
    result = _run_fmu(fmus["triceps_long"], t, inputs, 1e-3, start_values={"f0_n": 2.0 * params.f0_n})
    reference = _reference(params.replace(f0_n=2.0 * params.f0_n), t, inputs)
    assert _max_rel(result, reference) <= RTOL
    original = _reference(params, t, inputs)
    assert np.max(result["force_n"]) > 1.5 * np.max(original.force_n)  # twice F0: about twice the force


def test_fmu_runs_without_vm_studio_with_numba(fmus, arm_db, tmp_path, fmu_core_cache):
    """A fresh interpreter in which ``import vm_studio`` fails runs an FMU with numba. Each run unpacks
    its FMU into a new temporary folder (fmpy.simulate_fmu); the core is imported from its persistent
    copy in the cache folder (the session's, conftest ``fmu_core_cache``), so the second run, of another
    muscle's FMU with the same core, loads every compiled function from numba's cache and compiles
    none."""
    t, inputs, _ = _signals(1e-3, duration=0.5)
    script = textwrap.dedent(
        f"""
        import json, sys
        fmu = sys.argv[1]
        sys.modules["vm_studio"] = None          # any 'import vm_studio' now raises ImportError
        import numpy as np, fmpy
        data = np.load({str(tmp_path / "inputs.npy")!r})
        sig = np.zeros(len(data), dtype=[("time", float), ("activation", float), ("path_length_m", float)])
        sig["time"], sig["activation"], sig["path_length_m"] = data[:, 0], data[:, 1], data[:, 2]
        r = fmpy.simulate_fmu(fmu, stop_time=float(data[-1, 0]), step_size=1e-3,
                              output_interval=1e-3, input=sig, output={OUTPUTS!r})
        np.save({str(tmp_path / "out.npy")!r}, np.column_stack([r[n] for n in {OUTPUTS!r}]))
        core = next(m for name, m in sys.modules.items() if name.endswith("._vm_core"))
        hits = misses = 0
        for name, module in list(sys.modules.items()):
            if name.startswith(core.__name__ + "."):
                for value in vars(module).values():
                    stats = getattr(value, "stats", None)
                    if stats is not None and hasattr(stats, "cache_hits"):
                        hits += sum(stats.cache_hits.values())
                        misses += sum(stats.cache_misses.values())
        print(json.dumps({{"vm_studio": [m for m in sys.modules if m.startswith("vm_studio")],
                          "core": core.__file__, "hits": hits, "misses": misses}}))
        """
    )
    env = {k: v for k, v in os.environ.items() if k != "VM_STUDIO_NO_NUMBA"}
    env["PYTHONPATH"] = ""
    runs = []
    for muscle in ("biceps_long", "triceps_long"):
        params = compile_muscle(arm_db, muscle)
        inputs["path_length_m"] = _path_signal(params, t)
        np.save(tmp_path / "inputs.npy", np.column_stack([t, inputs["activation"], inputs["path_length_m"]]))
        done = subprocess.run(
            [sys.executable, "-c", script, str(fmus[muscle])],
            capture_output=True,
            text=True,
            env=env,
            cwd=tmp_path,
            timeout=300,
        )
        assert done.returncode == 0, done.stderr
        runs.append(json.loads(done.stdout.strip().splitlines()[-1]))
        assert runs[-1]["vm_studio"] == ["vm_studio"]  # only the blocked entry
        out = np.load(tmp_path / "out.npy")
        result = {name: out[:, i] for i, name in enumerate(OUTPUTS)}
        assert _max_rel(result, _reference(params, t, inputs)) <= RTOL
    for run in runs:
        assert Path(run["core"]).is_relative_to(fmu_core_cache / "fmu-core"), run
    assert runs[0]["core"] == runs[1]["core"]
    assert runs[1]["hits"] > 0 and runs[1]["misses"] == 0, runs[1]  # the second run compiled nothing


def test_fmu_contents_are_self_contained(fmus):
    with zipfile.ZipFile(fmus["biceps_long"]) as zf:
        names = zf.namelist()
        slave = [n for n in names if n.startswith("resources/") and n.endswith("_slave.py")]
        assert len(slave) == 1
        assert zf.read("resources/slavemodule.txt").decode().strip() == Path(slave[0]).stem
        assert any(n.endswith("/_vm_core/kernel/ros2.py") for n in names)
        assert any(n.startswith("binaries/linux64/") for n in names)
        for name in names:
            if name.endswith(".py") and "/pythonfmu/" not in name:
                text = zf.read(name).decode("utf-8")
                assert "import vm_studio" not in text and "from vm_studio" not in text, name


def test_export_refuses_foreign_file_and_replaces_own(arm_db, tmp_path):
    out = tmp_path / "fmus"
    out.mkdir()
    foreign = out / "biceps_long.fmu"
    foreign.write_bytes(b"not mine")
    with pytest.raises(ExportError, match="in the way"):
        export_fmus(arm_db, out, ["biceps_long"])
    assert foreign.read_bytes() == b"not mine"
    foreign.unlink()
    first = export_fmus(arm_db, out, ["biceps_long"])[0]
    built = first.read_bytes()
    with pytest.raises(ExportError, match="exist already; nothing was written"):
        export_fmus(arm_db, out, ["biceps_long"])  # the same rule as a Python export
    assert first.read_bytes() == built
    again = export_fmus(arm_db, out, ["biceps_long"], replace=True)[0]  # --update rebuilds it in place
    assert first == again and validate_fmu(str(again)) == []
    with pytest.raises(ExportError):
        export_fmus(arm_db, out, ["no such muscle"])
