"""OpenSim's arm26 in VM Studio: import its six muscles, flex the elbow, compare forces (docs/opensim.md).

Steps

1. ``vm_studio.osim.import_muscle_db``: the six Thelen2003Muscle of ``arm26.osim`` (Holzbaur et al. 2005)
   become VM muscles linked to ``databases/human.yaml`` (L0 = optimal fibre length, L0T = slack / 0.952,
   F0 = max isometric force, path Lmax from OpenSim, 50/50 S/F).
2. An elbow flexion motion (.mot, degrees): 0 -> 130 deg in ``--duration`` s (half-cosine), shoulder at 0.
3. ``vm_studio.osim.path_length_from_motion``: each muscle's musculotendon length at every frame (OpenSim).
4. Forces at the same activation ``--activation``, against the elbow angle:

   - **OpenSim (Thelen 2003), static**: at each frame the muscle's activation is set, the fibres are put
     in equilibrium (``Model.equilibrateMuscles``, zero speeds) and ``getTendonForce`` is read.
   - **VM, isometric**: the VM block (``MuscleBlock`` via ``compile_muscle``) held at the frame's path
     length for ``HOLD_S`` s from rest at constant activation; the tendon force at the end. This is the
     like-for-like (quasi-static) comparison.
   - **VM, during the motion**: one VM simulation along the motion's path lengths (after a ``HOLD_S`` s
     hold at the first frame); it adds VM's force-velocity and history effects at this speed.

   What differs by design: OpenSim's activation scales the force linearly (Thelen), VM's activation
   recruits motor units and sets their firing rates (spec 4.3-4.4), so equal activations are not
   equal drives below 1; the force-length curves differ (VM's human S/F types against Thelen's Gaussian),
   and so do the tendons (VM's FSE with L0T = slack/0.952 against Thelen's tendon at its slack length).

Run ``python examples/opensim_arm26_elbow.py [--activation 1.0] [--output PNG]``. Needs ``opensim``; the
figure is drawn with pyqtgraph (offscreen) and saved as a PNG.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
MODEL = REPO / "tests" / "data" / "opensim" / "arm26.osim"
FIBER_DB = REPO / "databases" / "human.yaml"
DEFAULT_PNG = Path(__file__).resolve().with_suffix(".png")
MUSCLES = ("BIClong", "BICshort", "BRA", "TRIlong", "TRIlat", "TRImed")
ELBOW = "r_elbow_flex"
SHOULDER = "r_shoulder_elev"
START_DEG, END_DEG = 0.0, 130.0
HOLD_S = 1.0
"""Isometric hold (s) before each VM force is read: units recruit from rest and the force settles."""
DT_S = 1e-3


@dataclass
class Comparison:
    """Forces (N) per muscle at each frame of the motion.

    ``opensim_n``: Thelen 2003 static equilibrium; ``vm_isometric_n``: VM block held at each frame's path
    length; ``vm_motion_n``: VM block driven along the motion. ``path_length_m``: OpenSim's path lengths;
    ``opensim_fiber_l0`` / ``vm_fascicle_l0``: fibre length in the equilibrium / the isometric VM block,
    in units of the optimal length L0 (the same L0 in both).
    """

    activation: float
    times_s: np.ndarray
    elbow_deg: np.ndarray
    path_length_m: dict[str, np.ndarray] = field(default_factory=dict)
    opensim_n: dict[str, np.ndarray] = field(default_factory=dict)
    vm_isometric_n: dict[str, np.ndarray] = field(default_factory=dict)
    vm_motion_n: dict[str, np.ndarray] = field(default_factory=dict)
    opensim_fiber_l0: dict[str, np.ndarray] = field(default_factory=dict)
    vm_fascicle_l0: dict[str, np.ndarray] = field(default_factory=dict)
    f0_n: dict[str, float] = field(default_factory=dict)


def import_arm26(out_dir: Path):
    """Import arm26's muscles into ``out_dir/arm26_vm.yaml`` and return the saved MuscleDatabase."""
    from vm_studio.model.storage import load_muscle_db
    from vm_studio.osim import import_muscle_db, save_imported

    result = import_muscle_db(MODEL, FIBER_DB, muscles=MUSCLES)
    path = save_imported(result, out_dir / "arm26_vm.yaml", overwrite=True)
    return load_muscle_db(path)


def write_flexion_motion(path: Path, duration_s: float, n_frames: int) -> tuple[np.ndarray, np.ndarray]:
    """Elbow flexion START_DEG -> END_DEG (half-cosine, zero speed at both ends), shoulder at 0 deg."""
    from vm_studio.osim import write_mot

    times = np.linspace(0.0, duration_s, n_frames)
    elbow = START_DEG + (END_DEG - START_DEG) * 0.5 * (1.0 - np.cos(np.pi * times / duration_s))
    write_mot(path, times, {SHOULDER: np.zeros_like(times), ELBOW: elbow})
    return times, elbow


def opensim_equilibrium(elbow_deg: np.ndarray, activation: float):
    """Thelen tendon force (N) and normalised fibre length (L0) of each muscle at each elbow angle, with the
    activation set and the fibres equilibrated (zero speeds)."""
    import opensim

    opensim.Logger.setLevelString("error")
    model = opensim.Model(str(MODEL))
    state = model.initSystem()
    elbow = model.getCoordinateSet().get(ELBOW)
    muscles = [model.getMuscles().get(name) for name in MUSCLES]
    force = {name: np.empty(elbow_deg.shape) for name in MUSCLES}
    fiber = {name: np.empty(elbow_deg.shape) for name in MUSCLES}
    for k, angle in enumerate(elbow_deg):
        elbow.setValue(state, math.radians(float(angle)), False)
        elbow.setSpeedValue(state, 0.0)
        for m in muscles:
            m.setActivation(state, activation)
        model.equilibrateMuscles(state)
        model.realizeDynamics(state)
        for name, m in zip(MUSCLES, muscles, strict=True):
            force[name][k] = m.getTendonForce(state)
            fiber[name][k] = m.getNormalizedFiberLength(state)
    return force, fiber


def vm_isometric_forces(db, name: str, path_length_m: np.ndarray, activation: float) -> np.ndarray:
    """VM tendon force (N) and fascicle length (L0) after holding each path length for HOLD_S s at
    constant activation (one batch of identical blocks, one per path length)."""
    from vm_studio.core import MuscleBatch
    from vm_studio.model.compile import compile_muscle

    params = compile_muscle(db, name)
    batch = MuscleBatch([params] * len(path_length_m), dt=DT_S)
    t = np.arange(0.0, HOLD_S + DT_S / 2, DT_S)
    paths = np.tile(np.asarray(path_length_m, dtype=np.float64), (t.size, 1))
    result = batch.simulate(t, activation, paths)
    return result.force_n[-1, :].copy(), result.fascicle_length_l0[-1, :].copy()


def vm_motion_forces(db, name: str, times_s: np.ndarray, path_length_m: np.ndarray, activation: float):
    """VM tendon force (N) at the motion's frames, simulated along the motion after a HOLD_S s hold."""
    from vm_studio.core import MuscleBlock
    from vm_studio.model.compile import compile_muscle

    block = MuscleBlock(compile_muscle(db, name), dt=DT_S)
    t = np.arange(0.0, HOLD_S + times_s[-1] + DT_S / 2, DT_S)
    path = np.interp(t, HOLD_S + times_s, path_length_m)  # constant at the first frame during the hold
    result = block.simulate(t, np.full_like(t, activation), path)
    return np.interp(HOLD_S + times_s, result.time_s, result.force_n)


def run(activation: float = 1.0, duration_s: float = 4.0, n_frames: int = 131, work_dir: Path | None = None):
    """The whole comparison (steps 1-4 of the module docstring)."""
    from vm_studio.model import derived
    from vm_studio.osim import path_length_from_motion

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(work_dir or tmp)
        db = import_arm26(folder)
        motion = folder / "elbow_flexion.mot"
        times, elbow = write_flexion_motion(motion, duration_s, n_frames)
        comparison = Comparison(activation, times, elbow)
        comparison.opensim_n, comparison.opensim_fiber_l0 = opensim_equilibrium(elbow, activation)
        for name in MUSCLES:
            _t, lengths = path_length_from_motion(MODEL, motion, name)
            comparison.path_length_m[name] = lengths
            force, fascicle = vm_isometric_forces(db, name, lengths, activation)
            comparison.vm_isometric_n[name], comparison.vm_fascicle_l0[name] = force, fascicle
            comparison.vm_motion_n[name] = vm_motion_forces(db, name, times, lengths, activation)
            comparison.f0_n[name] = derived.f0_n(db.muscle(name), db.fiber_db)
    return comparison


def _legend(plot_item, flexors: bool) -> None:
    """A legend in the corner the curves leave free: bottom left for the flexors (curves fall with
    flexion), bottom right for the extensors (curves rise)."""
    legend = plot_item.addLegend()
    legend.setLabelTextSize("9pt")
    corner = (0, 1) if flexors else (1, 1)
    legend.anchor(itemPos=corner, parentPos=corner, offset=(10 if flexors else -10, -10))


def plot(comparison: Comparison, png: Path) -> Path:
    """Forces (N) and fibre lengths (L0) against elbow flexion (deg): flexors in rows 1-2, extensors in rows
    3-4, one column per muscle. Saved as a PNG."""
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    os.environ.setdefault("PYQTGRAPH_QT_LIB", "PySide6")
    import pyqtgraph as pg
    from PySide6.QtCore import Qt
    from PySide6.QtWidgets import QApplication

    app = QApplication.instance() or QApplication([])
    pg.setConfigOptions(antialias=True, background="w", foreground="k")
    layout = pg.GraphicsLayoutWidget()
    layout.resize(1500, 1500)
    layout.addLabel(
        f"arm26 elbow flexion, activation {comparison.activation:g}: OpenSim Thelen2003 (static "
        "equilibrium) vs VM Studio (imported, human S/F 50/50)",
        colspan=3,
        size="13pt",
    )
    blue = pg.mkPen("#1f77b4", width=3)
    red = pg.mkPen("#d62728", width=3)
    green = pg.mkPen("#2ca02c", width=2, style=Qt.PenStyle.DashLine)
    x = comparison.elbow_deg
    for flexors, group in ((True, MUSCLES[:3]), (False, MUSCLES[3:])):
        layout.nextRow()
        for name in group:
            p = layout.addPlot(title=f"{name}: tendon force (F0 {comparison.f0_n[name]:.0f} N)")
            p.showGrid(x=True, y=True, alpha=0.3)
            p.setLabel("bottom", "elbow flexion (deg)")
            p.setLabel("left", "force (N)")
            _legend(p, flexors)
            p.plot(x, comparison.opensim_n[name], pen=blue, name="OpenSim Thelen, static")
            p.plot(x, comparison.vm_isometric_n[name], pen=red, name="VM, isometric")
            p.plot(x, comparison.vm_motion_n[name], pen=green, name="VM, during the motion")
            p.setXRange(START_DEG, END_DEG, padding=0.02)
            p.setYRange(0.0, 1.15 * comparison.f0_n[name], padding=0.0)
        layout.nextRow()
        for name in group:
            p = layout.addPlot(title=f"{name}: fibre length")
            p.showGrid(x=True, y=True, alpha=0.3)
            p.setLabel("bottom", "elbow flexion (deg)")
            p.setLabel("left", "fibre length (L0)")
            _legend(p, flexors)
            p.plot(x, comparison.opensim_fiber_l0[name], pen=blue, name="OpenSim Thelen, static")
            p.plot(x, comparison.vm_fascicle_l0[name], pen=red, name="VM, isometric")
            p.setXRange(START_DEG, END_DEG, padding=0.02)
            p.setYRange(0.4, 1.5, padding=0.0)
    app.processEvents()
    image = layout.grab()
    if not image.save(str(png), "PNG"):
        raise OSError(f"could not write {png}")
    return png


def summary(comparison: Comparison) -> str:
    """Text table at 0, 65 and 130 deg: forces (N) OpenSim / VM isometric / VM motion, and fibre lengths
    (L0) OpenSim / VM isometric; then the largest |VM isometric - OpenSim| force (% F0) per muscle."""
    picks = [int(np.argmin(np.abs(comparison.elbow_deg - a))) for a in (START_DEG, 65.0, END_DEG)]
    lines = [
        f"activation {comparison.activation:g}; at "
        + ", ".join(f"{comparison.elbow_deg[k]:.0f}" for k in picks)
        + " deg: force N (OpenSim static / VM isometric / VM motion), fibre length L0 (OpenSim / VM)"
    ]
    for name in MUSCLES:
        cells = [
            f"{comparison.opensim_n[name][k]:5.0f}/{comparison.vm_isometric_n[name][k]:5.0f}/"
            f"{comparison.vm_motion_n[name][k]:5.0f} N {comparison.opensim_fiber_l0[name][k]:.2f}/"
            f"{comparison.vm_fascicle_l0[name][k]:.2f}"
            for k in picks
        ]
        worst = np.max(np.abs(comparison.vm_isometric_n[name] - comparison.opensim_n[name]))
        lines.append(
            f"{name:9s}" + "  ".join(cells) + f"  max diff {100 * worst / comparison.f0_n[name]:.0f} % F0"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--activation", type=float, default=1.0, help="activation 0..1 of every muscle (1.0)")
    parser.add_argument("--duration", type=float, default=4.0, help="flexion time in s (4)")
    parser.add_argument("--frames", type=int, default=131, help="motion frames (131: one per degree)")
    parser.add_argument("--output", type=Path, default=DEFAULT_PNG, help=f"PNG file ({DEFAULT_PNG.name})")
    args = parser.parse_args(argv)
    if not 0.0 < args.activation <= 1.0:
        parser.error("--activation must lie in (0, 1]")
    comparison = run(args.activation, args.duration, args.frames)
    print(summary(comparison))
    print(plot(comparison, args.output))
    return 0


if __name__ == "__main__":
    sys.exit(main())
