"""The MuJoCo elbow example: exported blocks drive a 1-DOF elbow at 1 kHz.

Runs the example for 1 s and checks the physics: the scripted co-contraction holds the forearm at its
starting angle against gravity, the flexion burst flexes the elbow, the actuator sign pulls, the tendon
geometry keeps both muscles inside their path ranges. The exported blocks run on the core's plain-Python
path (the same bits as numba, tests/export/test_fidelity.py), so that no fresh copy of the core is
compiled here; the example prints its real-time factor (with numba, README "Speed and accuracy").
"""

from __future__ import annotations

import csv
import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from vm_studio.model.compile import compile_muscle  # noqa: E402
from vm_studio.model.storage import load_muscle_db  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "elbow_mujoco"


def _load_example():
    spec = importlib.util.spec_from_file_location("run_elbow", EXAMPLE / "run_elbow.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("run_elbow", module)
    spec.loader.exec_module(module)
    return module


elbow = _load_example()


@pytest.fixture(scope="module")
def package(tmp_path_factory):
    with pytest.MonkeyPatch.context() as env:
        env.setenv("VM_STUDIO_NO_NUMBA", "1")  # read when the exported core is imported
        folder = elbow.export_blocks_once(tmp_path_factory.mktemp("elbow"))
        elbow.load_blocks(folder)
    return folder


@pytest.fixture(scope="module")
def run(package):
    return elbow.simulate(elbow.load_blocks(package), duration_s=1.0)


def _at(run, t):
    return run.angle_deg[round(t / elbow.DT_S)]


def test_cocontraction_holds_the_starting_angle(run):
    hold = run.angle_deg[: round(elbow.BURST_START_S / elbow.DT_S) + 1]
    assert run.angle_deg[0] == pytest.approx(elbow.START_ANGLE_DEG)
    assert np.max(np.abs(hold - elbow.START_ANGLE_DEG)) < 2.0
    for m in (elbow.FLEXOR, elbow.EXTENSOR):  # both muscles really active (a co-contraction)
        assert np.min(run.force_n[m][: hold.shape[0]]) > 5.0


def test_flexion_burst_flexes_the_elbow(run):
    start = _at(run, elbow.BURST_START_S)
    assert _at(run, elbow.BURST_END_S) > start + 15.0
    assert np.max(run.angle_deg) > start + 25.0
    burst = slice(int(elbow.BURST_START_S / elbow.DT_S), int(elbow.BURST_END_S / elbow.DT_S))
    assert np.max(run.force_n[elbow.FLEXOR][burst]) > np.max(run.force_n[elbow.FLEXOR][: burst.start]) + 10.0
    assert np.all(np.isfinite(run.angle_deg))
    for m in (elbow.FLEXOR, elbow.EXTENSOR):
        assert np.all(run.force_n[m] >= 0.0)


def test_unactivated_forearm_falls_under_gravity(package):
    relaxed = elbow.simulate(
        elbow.load_blocks(package),
        duration_s=0.3,
        script=lambda t: {elbow.FLEXOR: 0.0, elbow.EXTENSOR: 0.0},
        preactivation_s=0.0,
    )
    assert relaxed.angle_deg[-1] < elbow.START_ANGLE_DEG - 20.0


def test_tendon_actuators_pull_with_negative_ctrl():
    model = mujoco.MjModel.from_xml_path(str(elbow.MODEL_XML))
    model.opt.gravity[:] = 0.0
    for muscle, sign in ((elbow.FLEXOR, +1.0), (elbow.EXTENSOR, -1.0)):
        data = mujoco.MjData(model)
        data.qpos[0] = math.radians(elbow.START_ANGLE_DEG)
        data.ctrl[model.actuator(elbow.ACTUATOR[muscle]).id] = -50.0  # = a 50 N muscle force
        mujoco.mj_forward(model, data)
        assert sign * data.qacc[0] > 0.0, muscle  # the flexor flexes, the extensor extends
        tendon = model.tendon(elbow.TENDON[muscle]).id
        length0 = float(data.ten_length[tendon])
        for _ in range(20):
            mujoco.mj_step(model, data)
        assert float(data.ten_length[tendon]) < length0  # the pulled tendon shortens


def test_path_lengths_stay_inside_the_muscles_range():
    """Over the joint range: fascicle room above L0T and below path_lmax, the rest length L0T + L0 near
    the middle of the range (the offsets documented in the example's README)."""
    db = load_muscle_db(REPO / "databases" / "human_arm.yaml")
    model = mujoco.MjModel.from_xml_path(str(elbow.MODEL_XML))
    data = mujoco.MjData(model)
    lo, hi = np.degrees(model.jnt_range[0])
    assert (lo, hi) == pytest.approx((0.0, 145.0))
    for muscle in (elbow.FLEXOR, elbow.EXTENSOR):
        params = compile_muscle(db, muscle)
        row = db.muscles[db.muscle_index(muscle)]
        tendon = model.tendon(elbow.TENDON[muscle]).id
        paths = []
        for angle in np.linspace(lo, hi, 30):
            data.qpos[0] = math.radians(angle)
            mujoco.mj_forward(model, data)
            paths.append(float(data.ten_length[tendon]) + elbow.PATH_OFFSET_M[muscle])
        paths = np.array(paths)
        assert paths.max() <= row.path_lmax_cm / 100.0
        # shortest path: fascicle still above 0.5 L0 with the tendon at L0T
        assert (paths.min() - params.l0t_m) / params.l0_m > 0.5
        # the rest length L0T + L0 lies inside the elbow's range of motion
        assert paths.min() < params.l0t_m + params.l0_m < paths.max()
        rest = int(np.argmin(np.abs(paths - (params.l0t_m + params.l0_m))))
        assert 8 <= rest <= 21  # within 40-105 deg of 0-145: the muscles work around L0 mid-range


def test_command_line_writes_csv_and_png(package, tmp_path):
    assert elbow.main(["--duration", "0.2", "--output-dir", str(tmp_path), "--blocks", str(package)]) == 0
    with open(tmp_path / "elbow.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:2] == ["time_s", "elbow_flexion_deg"]
    assert f"{elbow.FLEXOR}_force_N" in rows[0] and f"{elbow.EXTENSOR}_activation" in rows[0]
    assert len(rows) == 1 + 201
    png = tmp_path / "elbow.png"
    if importlib.util.find_spec("pyqtgraph") is not None:
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
