"""examples/opensim_arm26_elbow.py: the pipeline's numbers (fibre lengths agree, OpenSim is really
activated, the figure is written)."""

from __future__ import annotations

import importlib.util
import sys

import numpy as np
import pytest

from .conftest import REPO


def _load_example():
    spec = importlib.util.spec_from_file_location(
        "opensim_arm26_elbow", REPO / "examples" / "opensim_arm26_elbow.py"
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("opensim_arm26_elbow", module)
    spec.loader.exec_module(module)
    return module


example = _load_example()


@pytest.fixture(scope="module")
def comparison(tmp_path_factory):
    return example.run(activation=1.0, duration_s=4.0, n_frames=27, work_dir=tmp_path_factory.mktemp("ex"))


def test_frames_span_the_flexion(comparison):
    assert comparison.elbow_deg[0] == 0.0
    assert comparison.elbow_deg[-1] == pytest.approx(130.0)
    assert np.all(np.diff(comparison.elbow_deg) > 0.0)


def test_fibre_lengths_of_vm_and_opensim_agree(comparison):
    """Same L0 and path lengths: where both tendons carry over 30 % F0 (VM: L0T = slack/0.952 with FSE;
    Thelen: 3.3 % strain at F0) the fibre lengths differ by under 0.05 L0; where VM's force vanishes (the
    flexors at full flexion, FPE2 compression below 0.7 L0) its slack tendon lets the fibres lengthen,
    still under 0.1 L0."""
    for name in example.MUSCLES:
        diff = np.abs(comparison.vm_fascicle_l0[name] - comparison.opensim_fiber_l0[name])
        f0 = comparison.f0_n[name]
        loaded = (comparison.vm_isometric_n[name] > 0.3 * f0) & (comparison.opensim_n[name] > 0.3 * f0)
        assert loaded.sum() >= 10, name
        assert np.max(diff[loaded]) < 0.05, name
        assert np.max(diff) < 0.1, name


def test_opensim_force_is_the_activated_thelen_force(comparison):
    """At activation 1 near the optimal fibre length the tendon force is about max_isometric_force
    (x cos of the pennation angle): the activation really reached OpenSim."""
    for name, alpha in (("BRA", 0.0), ("TRIlat", 0.15707963)):
        k = int(np.argmin(np.abs(comparison.opensim_fiber_l0[name] - 1.0)))
        assert abs(comparison.opensim_fiber_l0[name][k] - 1.0) < 0.05
        assert comparison.opensim_n[name][k] == pytest.approx(comparison.f0_n[name] * np.cos(alpha), rel=0.03)


def test_vm_isometric_force_near_l0_is_most_of_f0(comparison):
    """VM at full activation (all units at 2 f0.5) and L = 1.06 L0 (brachialis, extended elbow)."""
    assert comparison.vm_fascicle_l0["BRA"][0] == pytest.approx(1.06, abs=0.01)
    assert comparison.vm_isometric_n["BRA"][0] / comparison.f0_n["BRA"] == pytest.approx(0.95, abs=0.01)
    # during the motion the shortening flexors pull less than isometrically (force-velocity)
    for name in ("BIClong", "BICshort", "BRA"):
        assert np.all(comparison.vm_motion_n[name][5:-5] < comparison.vm_isometric_n[name][5:-5]), name


def test_figure_is_written(comparison, tmp_path):
    from PySide6.QtGui import QImage

    png = example.plot(comparison, tmp_path / "fig.png")
    image = QImage(str(png))
    assert (image.width(), image.height()) == (1500, 1500)
