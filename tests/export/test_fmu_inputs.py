"""FMU input and parameter ranges: the core's ranges cross the FMI boundary with a reason.

- ``dt_s`` and the settable parameters carry their valid range as ``min``/``max``; a value outside it is
  logged by its setter (status error, naming the parameter, the value and the range) and initialisation
  then fails with the same message (pythonfmu: status fatal), instead of NaN outputs or a hang;
- activation outside [0, 1] is saturated at the communication point and counted in the output
  ``activation_clipped_count`` (one warning in the log, status warning);
- a communication step far below dt_s is one step of that length (no hang), equal to the core's;
- a path outside the muscle's range, or a non-finite input, refuses ``fmi2DoStep`` (fmi2Discard, the
  FMU terminates at the last good time with finite outputs) with the core's message (time, input,
  value) logged with status error.

One FMU (biceps_long) is built; every run is ``fmpy.simulate_fmu`` in a child interpreter on the core's
plain-Python path (as in test_fmu.py), with FMPy's debug logging on so that the FMU's log reaches stdout.
"""

from __future__ import annotations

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

from vm_studio.core import DT_RANGE_S, MuscleBlock  # noqa: E402
from vm_studio.core.parameters import SCALAR_RANGES  # noqa: E402
from vm_studio.export.fmu import export_fmus, fmu_variables  # noqa: E402
from vm_studio.model.compile import compile_muscle  # noqa: E402
from vm_studio.model.storage import load_muscle_db  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
MUSCLE = "biceps_long"
OUTPUTS = ["force_n", "fascicle_length_l0", "activation_clipped_count"]


@pytest.fixture(scope="module")
def arm_db():
    return load_muscle_db(REPO / "databases" / "human_arm.yaml")


@pytest.fixture(scope="module")
def fmu(arm_db, tmp_path_factory):
    return export_fmus(arm_db, tmp_path_factory.mktemp("fmu_inputs"), [MUSCLE])[0]


@pytest.fixture(scope="module")
def params(arm_db):
    return compile_muscle(arm_db, MUSCLE)


_WORKER = textwrap.dedent(
    """
    import json, sys
    import numpy as np, fmpy
    job = json.load(open(sys.argv[1]))
    t = np.array(job["t"])
    signal = np.zeros(len(t), dtype=[("time", float), ("activation", float), ("path_length_m", float)])
    signal["time"], signal["activation"], signal["path_length_m"] = t, job["activation"], job["path_m"]
    out = {"error": None}
    try:
        r = fmpy.simulate_fmu(job["fmu"], start_time=0.0, stop_time=float(t[-1]), step_size=job["h"],
                              output_interval=job["h"], input=signal, output=job["outputs"],
                              start_values=job["start_values"], debug_logging=True)
        out.update({name: r[name].tolist() for name in ["time", *job["outputs"]]})
    except Exception as exc:
        out["error"] = f"{type(exc).__name__}: {exc}"
    print("RESULT " + json.dumps(out))
    """
)


def _run(fmu: Path, t, activation, path_m, h: float, start_values=None, env=None) -> tuple[dict, str]:
    """simulate_fmu in a child interpreter: (outputs or error, the FMU's log lines printed by FMPy)."""
    work = Path(tempfile.mkdtemp(prefix="fmu_inputs_"))
    t = np.asarray(t, dtype=float)
    job = {
        "fmu": str(fmu), "t": t.tolist(), "activation": np.broadcast_to(activation, t.shape).tolist(),
        "path_m": np.broadcast_to(path_m, t.shape).tolist(), "h": h, "outputs": OUTPUTS,
        "start_values": start_values or {},
    }  # fmt: skip
    (work / "job.json").write_text(json.dumps(job))
    environment = {
        k: v for k, v in os.environ.items() if k != "VM_STUDIO_NO_NUMBA"
    }  # numba (conftest's cache)
    environment.update(env or {})
    done = subprocess.run([sys.executable, "-c", _WORKER, str(work / "job.json")], capture_output=True,
                          text=True, env=environment, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    result = json.loads(next(line for line in lines if line.startswith("RESULT "))[7:])
    return result, "\n".join(line for line in lines if not line.startswith("RESULT "))


def test_model_description_declares_the_ranges_and_the_clipping_count(fmu):
    assert validate_fmu(str(fmu)) == []
    md = fmpy.read_model_description(str(fmu), validate=True)
    by_name = {v.name: v for v in md.modelVariables}
    assert (float(by_name["dt_s"].min), float(by_name["dt_s"].max)) == DT_RANGE_S
    for name in ("f0_n", "l0_m", "l0t_m", "moving_mass_kg", "fascicle_lmax_l0"):
        low, high, _unit = SCALAR_RANGES[name]
        assert (float(by_name[name].min), float(by_name[name].max)) == (low, high), name
    count = by_name["activation_clipped_count"]
    assert count.causality == "output" and count.type == "Integer" and count.variability == "discrete"
    assert "activation_clipped_count" in fmu_variables()["outputs"]
    assert "stimulus_clipped_count" in fmu_variables(fes=True)["outputs"]


@pytest.mark.parametrize(
    ("start_values", "logged"),
    [
        ({"f0_n": 1e308}, "parameter f0_n = 1e+308 N is outside its valid range 1e-08..1e+10 N"),
        ({"dt_s": 1e-9}, "parameter dt_s = 1e-09 s is outside its valid range 1e-06..0.01 s"),
    ],
)
def test_parameter_outside_its_range_is_refused_with_its_reason(fmu, params, start_values, logged):
    """f0_n = 1e308 used to give NaN outputs and dt_s = 1e-9 a hang (1e6 internal steps per 1 ms)."""
    t = np.arange(0, 11) * 1e-3
    result, log = _run(fmu, t, 0.5, params.l0_m + params.l0t_m, 1e-3, start_values)
    assert result["error"] == "FMICallException: fmi2ExitInitializationMode failed with status 4 (fatal)."
    assert f"[ERROR] {logged}" in log  # the setter's message, status error
    assert f"ValueError('{logged}; the FMU cannot be initialised with it')" in log  # the refusal's


def test_activation_is_saturated_and_counted(fmu, params):
    t = np.arange(0, 51) * 1e-3
    path = params.l0_m + params.l0t_m
    over, log = _run(fmu, t, np.where(t < 0.02, 0.5, 1.7), path, 1e-3)
    full, _ = _run(fmu, t, np.where(t < 0.02, 0.5, 1.0), path, 1e-3)
    assert over["error"] is None and full["error"] is None
    np.testing.assert_array_equal(over["force_n"], full["force_n"])  # 1.7 acts as 1.0
    # the inputs set at t_k are held over the step to t_k+1: the count steps at the first point past 0.02 s
    np.testing.assert_array_equal(over["activation_clipped_count"], np.maximum(0, np.arange(51) - 20))
    assert log.count("[WARNING] activation = 1.7 at t = 0.02") == 1 and log.count("saturated") == 1


def test_tiny_communication_step_is_one_step_of_that_length(fmu, params):
    h = 1e-9
    t = np.arange(0, 41) * h
    path = params.l0_m + params.l0t_m + 0.002 * (t > 0)  # a 2 mm path step: the force responds at once
    result, _ = _run(fmu, t, 0.5, path, h)
    assert result["error"] is None
    block = MuscleBlock(params)
    block.reset(float(path[0]), 0.5)
    reference = [block.force_n] + [block.step(h, 0.5, float(p), hold=True) for p in path[:-1]]
    np.testing.assert_allclose(result["force_n"], reference, rtol=1e-12)
    assert result["force_n"][-1] > 1.5 * result["force_n"][0]


def test_path_outside_the_range_stops_the_step_with_the_reason(fmu, params):
    t = np.arange(0, 101) * 1e-3
    path = np.where(t < 0.05, params.l0_m + params.l0t_m, 0.01)
    result, log = _run(fmu, t, 0.5, path, 1e-3)
    assert result["error"] is None  # fmi2Discard: FMPy ends the run at the FMU's last successful time
    assert result["time"][-1] == pytest.approx(0.05) and np.all(np.isfinite(result["force_n"]))
    assert result["force_n"][-1] == result["force_n"][-2]  # the refused step changed nothing
    assert "[ERROR] fmi2DoStep from t = 0.05 s" in log
    assert "path_length_m = 0.01 m at t = 0.05 s" in log and "is outside the path length range" in log


def test_non_finite_activation_refuses_the_step_and_keeps_the_state(fmu, params):
    t = np.arange(0, 51) * 1e-3
    activation = np.where(np.isclose(t, 0.03), np.nan, 0.4)
    result, log = _run(fmu, t, activation, params.l0_m + params.l0t_m, 1e-3)
    assert result["error"] is None
    assert result["time"][-1] == pytest.approx(0.03) and np.all(np.isfinite(result["force_n"]))
    assert (
        "[ERROR] fmi2DoStep from t = 0.03 s" in log
        and "activation = nan at t = 0.03 s is not a finite number" in log
    )


def test_an_unusable_cache_folder_runs_the_fmus_own_core_with_a_warning(fmu, params, tmp_path):
    """With numba but no folder to keep the core copy in (the cache root lies below a file), the FMU
    runs its own unpacked core (compiled afresh there), says so once in its log, and gives the same
    bits as an FMU run from the persistent copy."""
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    t = np.arange(201) * 1e-3
    path = params.l0t_m + params.l0_m
    cached, cached_log = _run(fmu, t, 0.6, path, 1e-3)
    own, own_log = _run(fmu, t, 0.6, path, 1e-3, env={"VM_STUDIO_CACHE_DIR": str(blocker / "cache")})
    assert cached["error"] is None and own["error"] is None, (cached, own)
    assert "no usable core copy" not in cached_log
    assert own_log.count("no usable core copy under") == 1 and str(blocker) in own_log, own_log
    assert max(own["force_n"]) > 0.05 * params.f0_n  # a real contraction
    assert own["force_n"] == cached["force_n"] and own["fascicle_length_l0"] == cached["fascicle_length_l0"]
