"""A one-degree-of-freedom elbow in MuJoCo driven by two exported Virtual Muscle blocks.

The skeleton is ``elbow.xml`` next to this file: humerus fixed, forearm + hand (1.5 kg, centre of mass
0.15 m from the elbow) on a hinge, gravity on. Two muscles of the shipped human arm database,
``biceps_long`` (flexor) and ``triceps_long`` (extensor), are exported as standalone Python blocks and
coupled to the skeleton at 1 kHz:

    every 1 ms tick:  path length  = MuJoCo tendon length + constant offset      (m)
                      block.step(1 ms, activation(t), path length)  -> force     (N)
                      actuator ctrl = -force   (a tendon actuator pulls when negative)
                      mujoco.mj_step  (timestep 1 ms)

Both muscles span the shoulder too; the shoulder is not modelled, so the parts of their paths outside
``elbow.xml`` are constants (PATH_OFFSET_M), chosen so that each muscle's rest length L0T + L0 lies
inside the elbow's range and its path stays below ``path_lmax_cm`` (see README.md for the numbers).

Activations come from a simple script (``activation_script``): a co-contraction that holds the forearm
horizontal against gravity, then a flexion burst of the biceps, then the co-contraction again.

Run headless::

    python examples/elbow_mujoco/run_elbow.py                      # 2 s, writes CSV + PNG to ./elbow_out
    python examples/elbow_mujoco/run_elbow.py --duration 1 --output-dir /tmp/elbow --no-plot

Needs: numpy, mujoco (pip install mujoco); to export the blocks, VM Studio itself (or pass --blocks DIR of
an earlier export); for the PNG, pyqtgraph + PySide6 (the VM Studio GUI's own dependencies).
"""

from __future__ import annotations

import argparse
import csv
import importlib
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
MODEL_XML = HERE / "elbow.xml"
REPO = HERE.parent.parent
MUSCLE_DB = REPO / "databases" / "human_arm.yaml"

#: Muscle of the database driving each MuJoCo tendon / actuator.
FLEXOR = "biceps_long"
EXTENSOR = "triceps_long"
#: path length (m) = MuJoCo tendon length (m) + offset: the shoulder part of the two-joint muscles.
PATH_OFFSET_M = {FLEXOR: 0.2687, EXTENSOR: 0.0912}
#: MuJoCo names (elbow.xml).
TENDON = {FLEXOR: "flexor_path", EXTENSOR: "extensor_path"}
ACTUATOR = {FLEXOR: "flexor", EXTENSOR: "extensor"}
JOINT = "elbow"
START_ANGLE_DEG = 90.0
DT_S = 1e-3

#: The activation script: a co-contraction that holds the forearm horizontal against gravity (the
#: biceps long head alone carries what brachialis and brachioradialis share in a real arm, so it works at
#: about 3/4 activation), then a flexion burst, then the co-contraction again.
COCONTRACTION = {FLEXOR: 0.77, EXTENSOR: 0.20}
BURST = {FLEXOR: 1.00, EXTENSOR: 0.00}
BURST_START_S = 0.5
BURST_END_S = 0.8
#: Before t = 0 the muscles are activated for this long with the skeleton held at the start angle, so
#: the run starts from steady muscle forces (the blocks start at rest, decisions item 9 of the spec).
PREACTIVATION_S = 1.0


def activation_script(t: float) -> dict[str, float]:
    """Activations (0..1) of both muscles at time t (s)."""
    levels = BURST if BURST_START_S <= t < BURST_END_S else COCONTRACTION
    return dict(levels)


# ---------------------------------------------------------------------------------------------- blocks
def export_blocks_once(output_dir: Path, muscle_db: Path = MUSCLE_DB) -> Path:
    """Export FLEXOR and EXTENSOR from ``muscle_db`` into ``output_dir/elbow_blocks`` (needs vm_studio)."""
    package = output_dir / "elbow_blocks"
    if (package / "__init__.py").exists():
        return package
    sys.path.insert(0, str(REPO))
    from vm_studio.export.package import export_blocks
    from vm_studio.model.storage import load_muscle_db

    db = load_muscle_db(muscle_db)
    output_dir.mkdir(parents=True, exist_ok=True)
    export_blocks(db, package, muscle_names=[FLEXOR, EXTENSOR])
    return package


def load_blocks(package_dir: Path, dt_s: float = DT_S) -> dict[str, object]:
    """Block instances of FLEXOR and EXTENSOR from an exported package folder (no vm_studio needed)."""
    package_dir = Path(package_dir).resolve()
    if str(package_dir.parent) not in sys.path:
        sys.path.insert(0, str(package_dir.parent))
    package = importlib.import_module(package_dir.name)
    blocks = {}
    for muscle in (FLEXOR, EXTENSOR):
        module_name, class_name = package.BLOCKS[muscle]
        module = importlib.import_module(f"{package_dir.name}.{module_name}")
        blocks[muscle] = getattr(module, class_name)(dt=dt_s)
    return blocks


# ---------------------------------------------------------------------------------------------- run
@dataclass
class ElbowRun:
    """Traces of one run (one row per 1 ms tick, row 0 = initial state)."""

    time_s: np.ndarray
    angle_deg: np.ndarray
    activation: dict[str, np.ndarray]
    path_length_m: dict[str, np.ndarray]
    force_n: dict[str, np.ndarray]
    wall_time_s: float

    @property
    def real_time_factor(self) -> float:
        """Simulated time / wall-clock time (> 1 = faster than real time)."""
        return float(self.time_s[-1] / self.wall_time_s) if self.wall_time_s > 0 else math.inf


def simulate(
    blocks: dict[str, object],
    duration_s: float = 2.0,
    script=activation_script,
    start_angle_deg: float = START_ANGLE_DEG,
    gravity: bool = True,
    preactivation_s: float = PREACTIVATION_S,
) -> ElbowRun:
    """Run the coupled elbow for ``duration_s`` seconds at 1 kHz (after ``preactivation_s`` of isometric
    pre-activation with the skeleton held at ``start_angle_deg``)."""
    import mujoco

    model = mujoco.MjModel.from_xml_path(str(MODEL_XML))
    if not math.isclose(model.opt.timestep, DT_S):
        raise ValueError(f"elbow.xml must use a {DT_S * 1e3:g} ms timestep, has {model.opt.timestep}")
    if not gravity:
        model.opt.gravity[:] = 0.0
    data = mujoco.MjData(model)
    joint = model.joint(JOINT)
    qadr = joint.qposadr[0]
    data.qpos[qadr] = math.radians(start_angle_deg)
    mujoco.mj_forward(model, data)
    tendon_id = {m: model.tendon(TENDON[m]).id for m in blocks}
    actuator_id = {m: model.actuator(ACTUATOR[m]).id for m in blocks}

    n = round(duration_s / DT_S)
    times = np.arange(n + 1) * DT_S
    angle = np.zeros(n + 1)
    act = {m: np.zeros(n + 1) for m in blocks}
    path = {m: np.zeros(n + 1) for m in blocks}
    force = {m: np.zeros(n + 1) for m in blocks}

    def path_now(m: str) -> float:
        return float(data.ten_length[tendon_id[m]]) + PATH_OFFSET_M[m]

    a0 = script(0.0)
    for m, block in blocks.items():
        block.reset(path_now(m), 0.0)
        for _ in range(round(preactivation_s / DT_S)):  # isometric: the skeleton is held
            block.step(DT_S, a0[m], path_now(m))
        act[m][0], path[m][0], force[m][0] = a0[m], path_now(m), block.force_n
    angle[0] = math.degrees(data.qpos[qadr])

    start = time.perf_counter()
    for k in range(1, n + 1):
        for m in blocks:  # force from the state at t_(k-1), held over the physics step
            data.ctrl[actuator_id[m]] = -force[m][k - 1]
        mujoco.mj_step(model, data)
        a = script(times[k])
        for m, block in blocks.items():
            p = path_now(m)
            force[m][k] = block.step(DT_S, a[m], p)  # end-of-step inputs: path after the physics step
            act[m][k], path[m][k] = a[m], p
        angle[k] = math.degrees(data.qpos[qadr])
    wall = time.perf_counter() - start
    return ElbowRun(times, angle, act, path, force, wall)


# ---------------------------------------------------------------------------------------------- outputs
def write_csv(run: ElbowRun, path: Path) -> Path:
    """CSV: time, elbow angle, and per muscle activation, path length and force (units in the header)."""
    muscles = list(run.force_n)
    header = ["time_s", "elbow_flexion_deg"]
    for m in muscles:
        header += [f"{m}_activation", f"{m}_path_length_m", f"{m}_force_N"]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        for k in range(run.time_s.shape[0]):
            row = [f"{run.time_s[k]:.6f}", repr(float(run.angle_deg[k]))]
            for m in muscles:
                row += [
                    repr(float(run.activation[m][k])),
                    repr(float(run.path_length_m[m][k])),
                    repr(float(run.force_n[m][k])),
                ]
            writer.writerow(row)
    return path


def write_png(run: ElbowRun, path: Path) -> Path | None:
    """Three stacked plots (angle, forces, activations) rendered offscreen with pyqtgraph; None if the
    plotting packages are missing."""
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    try:
        import pyqtgraph as pg
        import pyqtgraph.exporters
    except ImportError:
        print("pyqtgraph/PySide6 not installed: no PNG written", file=sys.stderr)
        return None
    app = pg.mkQApp()
    pg.setConfigOptions(antialias=True, background="w", foreground="k")
    widget = pg.GraphicsLayoutWidget()
    widget.resize(900, 900)
    colours = {FLEXOR: (200, 40, 40), EXTENSOR: (40, 40, 200)}
    p1 = widget.addPlot(row=0, col=0, title="Elbow flexion")
    p1.setLabel("left", "angle", units="deg")
    p1.plot(run.time_s, run.angle_deg, pen=pg.mkPen("k", width=2))
    p2 = widget.addPlot(row=1, col=0, title="Muscle forces")
    p2.setLabel("left", "force", units="N")
    p2.addLegend()
    p3 = widget.addPlot(row=2, col=0, title="Activations")
    p3.setLabel("left", "activation")
    p3.setLabel("bottom", "time", units="s")
    for m in run.force_n:
        pen = pg.mkPen(colours.get(m, (0, 0, 0)), width=2)
        p2.plot(run.time_s, run.force_n[m], pen=pen, name=m)
        p3.plot(run.time_s, run.activation[m], pen=pen, name=m)
    p2.setXLink(p1)
    p3.setXLink(p1)
    widget.show()  # lay the plots out at the full size (offscreen: nothing appears on screen)
    app.processEvents()
    exporter = pg.exporters.ImageExporter(widget.scene())
    exporter.parameters()["width"] = 900
    exporter.export(str(path))
    widget.close()
    return path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=2.0, help="simulated time in s (default 2)")
    parser.add_argument(
        "--output-dir",
        type=Path,
        default=Path("elbow_out"),
        help="folder for CSV, PNG and exported blocks (default ./elbow_out)",
    )
    parser.add_argument(
        "--blocks",
        type=Path,
        default=None,
        help="an exported block package holding biceps_long and triceps_long "
        "(default: export them from databases/human_arm.yaml into "
        "OUTPUT_DIR/elbow_blocks)",
    )
    parser.add_argument("--no-plot", action="store_true", help="do not write the PNG")
    args = parser.parse_args(argv)

    out = args.output_dir
    out.mkdir(parents=True, exist_ok=True)
    package = args.blocks if args.blocks is not None else export_blocks_once(out)
    blocks = load_blocks(package)
    run = simulate(blocks, args.duration)
    csv_path = write_csv(run, out / "elbow.csv")
    png_path = None if args.no_plot else write_png(run, out / "elbow.png")
    print(
        f"simulated {run.time_s[-1]:.3f} s in {run.wall_time_s:.3f} s wall time "
        f"({run.real_time_factor:.1f}x real time)"
    )
    print(
        f"elbow flexion: start {run.angle_deg[0]:.1f} deg, min {run.angle_deg.min():.1f}, "
        f"max {run.angle_deg.max():.1f}, end {run.angle_deg[-1]:.1f}"
    )
    print(f"wrote {csv_path}" + (f" and {png_path}" if png_path else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
