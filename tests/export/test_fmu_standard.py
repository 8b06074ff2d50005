"""The exported FMUs follow FMI 2.0 co-simulation as standard masters expect it.

- Inputs: the values set before ``fmi2DoStep(t, h)`` are the inputs at t, held over the step
  (``canInterpolateInputs`` false): ``fmpy.simulate_fmu`` fed the input columns of a
  ``vm-studio simulate --interpolation hold`` run gives that run's trace within 1e-9 relative.
- ``min``/``max`` on the inputs (activation 0..1, the muscle's path range, stimulus 0..1000 pps) and on
  the parameters, ``quantity`` where one exists.
- ``canGetAndSetFMUstate`` / ``canSerializeFMUstate``: a state saved, stepped, restored and stepped again
  gives the same bits; a serialised state restores into a fresh instance; an iterating master that
  rolls back and retries a step with other inputs gets the trace of a run that had those inputs; bytes
  that are not a state are refused.

Every FMU runs in a child interpreter on the core's plain-Python path, as in test_fmu.py.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
pytest.importorskip("pythonfmu")

from fmpy.validation import validate_fmu  # noqa: E402

from vm_studio.cli import main  # noqa: E402
from vm_studio.core import MuscleBlock, signals  # noqa: E402
from vm_studio.core.batch import INTERPOLATIONS  # noqa: E402
from vm_studio.core.ranges import STIMULUS_MAX_PPS  # noqa: E402
from vm_studio.export.fmu import export_fmus  # noqa: E402
from vm_studio.model.compile import compile_muscle  # noqa: E402
from vm_studio.model.storage import load_muscle_db  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
ARM_DB = REPO / "databases" / "human_arm.yaml"
MUSCLE = "biceps_long"
OUTPUTS = ["force_n", "force_f0", "fascicle_length_l0", "fascicle_velocity_l0_per_s"]


@pytest.fixture(scope="module")
def arm_db():
    return load_muscle_db(ARM_DB)


@pytest.fixture(scope="module")
def fmu(arm_db, tmp_path_factory):
    return export_fmus(arm_db, tmp_path_factory.mktemp("fmu_standard"), [MUSCLE])[0]


@pytest.fixture(scope="module")
def fes_fmu(arm_db, tmp_path_factory):
    db = load_muscle_db(ARM_DB)
    db.set_field("recruitment_mode", "fes")
    return export_fmus(db, tmp_path_factory.mktemp("fmu_standard_fes"), [MUSCLE])[0]


@pytest.fixture(scope="module")
def params(arm_db):
    return compile_muscle(arm_db, MUSCLE)


def _child(script: str, job: dict) -> dict:
    """Run ``script`` (reads the JSON job from argv[1], prints one ``RESULT {json}`` line) in a child
    interpreter (numba on; the core compiled once per session, conftest ``fmu_core_cache``)."""
    work = Path(tempfile.mkdtemp(prefix="fmu_standard_"))
    (work / "job.json").write_text(json.dumps(job))
    env = {k: v for k, v in os.environ.items() if k != "VM_STUDIO_NO_NUMBA"}  # numba on (conftest's cache)
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(script), str(work / "job.json")],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    line = next(x for x in done.stdout.splitlines() if x.startswith("RESULT "))
    return json.loads(line[7:])


# ---------------------------------------------------------------------------------------------- interface
def test_model_description_declares_fmi_semantics_ranges_and_quantities(fmu, fes_fmu, params):
    for path in (fmu, fes_fmu):
        assert validate_fmu(str(path)) == []
    md = fmpy.read_model_description(str(fes_fmu), validate=True)
    cs = md.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert not cs.canInterpolateInputs and cs.canHandleVariableCommunicationStepSize
    by_name = {v.name: v for v in md.modelVariables}
    low, high = params.path_length_range_m
    assert (float(by_name["activation"].min), float(by_name["activation"].max)) == (0.0, 1.0)
    assert (float(by_name["path_length_m"].min), float(by_name["path_length_m"].max)) == (low, high)
    assert low < float(by_name["path_length_m"].start) < high
    stim = by_name["stimulus_pps"]
    assert (float(stim.min), float(stim.max)) == (0.0, STIMULUS_MAX_PPS)
    for name, quantity in {
        "path_length_m": "Length",
        "stimulus_pps": "Frequency",
        "force_n": "Force",
        "fascicle_velocity_l0_per_s": "Velocity",
        "dt_s": "Time",
        "moving_mass_kg": "Mass",
        "pcsa_cm2": "Area",
    }.items():
        assert by_name[name].quantity == quantity, name
    for v in md.modelVariables:  # every parameter and input is bounded
        if v.causality in ("parameter", "input"):
            assert v.min is not None and v.max is not None, v.name


def test_interpolation_choices_are_the_core_ones():
    assert signals.INTERPOLATIONS == INTERPOLATIONS


# ---------------------------------------------------------------------------------------------- inputs
_SIMULATE = """
    import json, sys
    import numpy as np, fmpy
    job = json.load(open(sys.argv[1]))
    data = np.array(job["inputs"])
    names = job["names"]
    signal = np.zeros(data.shape[0], dtype=[("time", np.float64)] + [(n, np.float64) for n in names])
    signal["time"] = data[:, 0]
    for i, n in enumerate(names):
        signal[n] = data[:, i + 1]
    r = fmpy.simulate_fmu(job["fmu"], start_time=0.0, stop_time=float(data[-1, 0]), step_size=job["h"],
                          output_interval=job["h"], input=signal, output=job["outputs"], validate=True)
    print("RESULT " + json.dumps({n: r[n].tolist() for n in ["time", *job["outputs"]]}))
"""


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    data = np.array(rows[1:], dtype=np.float64)
    return {name: data[:, i] for i, name in enumerate(rows[0])}


@pytest.mark.parametrize("fes", [False, True])
def test_fmpy_on_the_samples_of_a_hold_run_gives_that_run(fmu, fes_fmu, params, tmp_path, fes):
    """Hard inputs: activation bursts (steps 0 -> 0.9 -> 0.1) and a path that drops the tendon slack and
    re-stretches it; 1 ms steps; the CLI run and the FMU agree within 1e-9 relative, while the linear
    reading of the same samples differs (so the comparison can tell the conventions apart)."""
    rest = params.l0t_m + params.l0_m
    act = tmp_path / "act.csv"
    act.write_text("time_s,value\n0,0\n0.05,0\n0.0501,0.9\n0.2,0.9\n0.2001,0.1\n0.4,0.1\n")
    path = tmp_path / "path.csv"
    path.write_text(
        f"time_s,value\n0,{rest!r}\n0.1,{rest - 0.02!r}\n0.25,{rest - 0.02!r}\n0.4,{rest + 0.01!r}\n"
    )
    out = tmp_path / "run.csv"
    argv = ["simulate", str(ARM_DB), "--muscle", MUSCLE, "--duration", "0.4", "--activation", str(act)]
    argv += ["--path-length", str(path), "--interpolation", "hold", "--output", str(out)]
    stim = tmp_path / "stim.csv"
    if fes:
        stim.write_text("time_s,value\n0,10\n0.15,10\n0.1501,60\n0.4,60\n")
        argv += ["--stimulus", str(stim)]
        db = tmp_path / "fes.yaml"
        text = ARM_DB.read_text(encoding="utf-8").replace(
            "recruitment_mode: natural", "recruitment_mode: fes"
        )
        db.write_text(text, encoding="utf-8")
        (tmp_path / "human.yaml").write_bytes((ARM_DB.parent / "human.yaml").read_bytes())
        argv[1] = str(db)
    assert main(argv) == 0
    run = _read_csv(out)
    names = ["activation", "path_length_m"] + (["stimulus_pps"] if fes else [])
    columns = {"activation": run["activation"], "path_length_m": run["path_length_m"]}
    if fes:
        columns["stimulus_pps"] = signals.linear(signals.read_spec(str(stim), "--stimulus"), run["time_s"])
    result = _child(
        _SIMULATE,
        {
            "fmu": str(fes_fmu if fes else fmu),
            "inputs": np.column_stack([run["time_s"]] + [columns[n] for n in names]).tolist(),
            "names": names,
            "h": 1e-3,
            "outputs": OUTPUTS,
        },
    )
    np.testing.assert_allclose(result["time"], run["time_s"], rtol=0, atol=1e-12)
    force = np.asarray(result["force_n"])
    assert np.max(np.abs(force - run["force_N"])) <= 1e-9 * np.max(np.abs(run["force_N"]))
    length = np.asarray(result["fascicle_length_l0"])
    assert np.max(np.abs(length - run["fascicle_length_L0"])) <= 1e-9 * np.max(run["fascicle_length_L0"])
    velocity = np.asarray(result["fascicle_velocity_l0_per_s"])
    scale = np.max(np.abs(run["fascicle_velocity_L0_per_s"]))
    assert np.max(np.abs(velocity - run["fascicle_velocity_L0_per_s"])) <= 1e-9 * scale
    # the run is hard (slack tendon, bursts) and the two conventions differ on it
    assert np.min(run["force_F0"]) < 0.01 and np.max(run["force_F0"]) > 0.2
    linear = MuscleBlock(compile_muscle(load_muscle_db(argv[1]), MUSCLE)).simulate(
        run["time_s"], run["activation"], run["path_length_m"], columns.get("stimulus_pps")
    )
    assert np.max(np.abs(linear.force_n - run["force_N"])) > 1e-3 * np.max(run["force_N"])


# ---------------------------------------------------------------------------------------------- state
_STATE = """
    import json, shutil, sys
    import numpy as np
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    job = json.load(open(sys.argv[1]))
    md = read_model_description(job["fmu"])
    vr = {v.name: v.valueReference for v in md.modelVariables}
    where = extract(job["fmu"])
    outputs = [vr[n] for n in job["outputs"]]

    def new(name):
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=where, modelIdentifier=md.coSimulation.modelIdentifier,
                        instanceName=name)
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr["activation"], vr["path_length_m"]], [0.0, job["rest"]])
        fmu.exitInitializationMode()
        return fmu

    def run(fmu, t0, n, u):
        rows = []
        for k in range(n):
            t = t0 + k * job["h"]
            a, p = u(t)
            fmu.setReal([vr["activation"], vr["path_length_m"]], [a, p])
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=job["h"])
            counts = fmu.getInteger([vr["activation_clipped_count"]])
            rows.append(fmu.getReal(outputs) + [float(x) for x in counts])
        return rows

    burst = lambda t: (1.4 if 0.0195 <= t < 0.0595 else 0.2, job["rest"] - 0.015 * min(1.0, t / 0.05))
    other = lambda t: (0.7, job["rest"] + 0.005)
    h = job["h"]
    out = {}
    a = new("a")
    first = run(a, 0.0, 40, burst)
    state = a.getFMUstate()
    blob = bytes(a.serializeFMUstate(state))
    ahead = run(a, 40 * h, 60, burst)
    a.setFMUstate(state)
    again = run(a, 40 * h, 60, burst)
    # an iterating master: roll back and retry the same interval with other inputs
    a.setFMUstate(state)
    retried = run(a, 40 * h, 60, other)
    a.freeFMUstate(state)
    # a fresh instance from the serialised state
    b = new("b")
    run(b, 0.0, 5, other)  # b is elsewhere first
    b.setFMUstate(b.deSerializeFMUstate(blob))
    restored = run(b, 40 * h, 60, burst)
    # a straight run with the retried inputs from 40 h on
    c = new("c")
    run(c, 0.0, 40, burst)
    straight = run(c, 40 * h, 60, other)
    # bytes that are not a state
    try:
        b.setFMUstate(b.deSerializeFMUstate(b"{\\"not\\": 1}"))
        out["garbage"] = "accepted"
    except Exception as exc:
        out["garbage"] = type(exc).__name__ + ": " + str(exc)
    out.update(first=first, ahead=ahead, again=again, retried=retried, restored=restored, straight=straight,
               size=len(blob))
    print("RESULT " + json.dumps(out))
"""


def test_state_save_restore_gives_the_same_bits(fmu, params):
    result = _child(
        _STATE,
        {
            "fmu": str(fmu),
            "outputs": OUTPUTS,
            "rest": params.l0t_m + params.l0_m,
            "h": 1e-3,
        },
    )
    ahead = np.array(result["ahead"])
    # a hard stretch of the run: the tendon slack (force ~0), then re-engaging under activation
    assert np.min(ahead[:, 0]) < 1e-3 and np.max(ahead[:, 0]) > 5.0
    assert result["again"] == result["ahead"]  # JSON floats are repr: equal lists = equal bits
    assert result["restored"] == result["ahead"]
    assert result["retried"] == result["straight"]
    assert result["retried"] != result["ahead"]
    assert ahead[-1, -1] == np.array(result["first"])[-1, -1] + 20  # clipped count carried in the state
    assert result["size"] > 0
    assert result["garbage"].startswith("FMICallException"), result["garbage"]
