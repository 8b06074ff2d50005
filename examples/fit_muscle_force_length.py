"""Fit a muscle's PCSA and path Lmax to an isometric force-length series (docs/fitting.md).

The recordings are synthetic: brachialis of ``databases/human_arm.yaml`` (the core, as ``vm-studio
simulate``) held at six path lengths from 11 to 16 cm, passive for 50 ms and then fully activated for
0.25 s, its tendon force sampled every 2 ms with Gaussian noise of 1 N. The active plateau scales with
F0 = PCSA × specific tension; the passive force at long paths depends on the fascicle Lmax, which
follows from the path Lmax (spec 3.2), so the two are identified together. The fit starts from PCSA
-25 % and path Lmax +15 % and reports each estimate with its 95 % interval; the output folder holds
report.md, the plots and ``fitted_muscles.yaml`` (with ``fitted_fiber_types.yaml``).

Run ``python examples/fit_muscle_force_length.py [--output DIR] [--workers N]`` (needs the ``study``
extra and matplotlib). The output folder must not hold a fit already.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DATABASE = HERE.parent / "databases" / "human_arm.yaml"
MUSCLE = "brachialis"
PATHS_M = (0.11, 0.12, 0.13, 0.14, 0.15, 0.16)
NOISE_N = 1.0


def write_recordings(folder: Path, seed: int = 0):
    """The fit file and its CSV recordings (the model at the database's values plus noise); returns
    (fit file, true values)."""
    from vm_studio.model import derived
    from vm_studio.model.storage import load_muscle_db
    from vm_studio.study.fit_model import make_fit_payload, model_forces
    from vm_studio.study.fitfile import load_fit

    muscle = load_muscle_db(DATABASE).muscle(MUSCLE)
    truth = {"muscle.pcsa_cm2": derived.pcsa_cm2(muscle), "muscle.path_lmax_cm": float(muscle.path_lmax_cm)}
    t = np.round(np.arange(0.0, 0.3 + 1e-12, 0.002), 9)
    activation = np.where(t >= 0.05, 1.0, 0.0)
    names = [f"path_{round(p * 1000)}mm" for p in PATHS_M]

    def write(forces):
        for name, path_m, force in zip(names, PATHS_M, forces, strict=True):
            rows = np.column_stack([t, activation, np.full_like(t, path_m), force])
            np.savetxt(
                folder / f"{name}.csv",
                rows,
                delimiter=",",
                fmt="%.9g",
                comments="",
                header="time_s,activation,path_length_m,force_n",
            )

    write([np.zeros_like(t) for _ in PATHS_M])
    lines = [
        "format: vm-studio-fit",
        "version: 1",
        "comments: brachialis isometric force-length series (examples/fit_muscle_force_length.py)",
        f"muscle_database: {DATABASE.as_posix()}",
        "experiments:",
        *(f"  - {{name: {name}, muscle: {MUSCLE}, data: {name}.csv}}" for name in names),
        "parameters:",
        f"  - {{name: muscle.pcsa_cm2, lower: 2, upper: 15, start: {truth['muscle.pcsa_cm2'] * 0.75:.4g}}}",
        "  - {name: muscle.path_lmax_cm, lower: 13, upper: 20, "
        f"start: {truth['muscle.path_lmax_cm'] * 1.15:.4g}}}",
    ]
    path = folder / "fit.yaml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    clean = model_forces(make_fit_payload(load_fit(path)), list(truth.values()))
    rng = np.random.default_rng(seed)
    write([c + rng.normal(0.0, NOISE_N, c.size) for c in clean])
    return path, truth


def main(argv=None) -> int:
    from vm_studio.study import fit_to_data

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--output", type=Path, default=Path("fit_muscle_force_length"), help="output folder (new)"
    )
    parser.add_argument(
        "--workers", type=int, default=None, help="local Dask workers (default: one per core)"
    )
    args = parser.parse_args(argv)
    data = Path(tempfile.mkdtemp(prefix="vm-fit-data-"))
    path, truth = write_recordings(data)
    print(f"recordings and fit file in {data}")
    result = fit_to_data(path, args.output, workers=args.workers, log=print)
    print(f"{'parameter':<22} {'truth':>8} {'estimate':>10} {'95 % interval':>22}")
    for j, (name, value) in enumerate(truth.items()):
        lo, hi = result.ci95[j]
        print(f"{name:<22} {value:8.3f} {result.estimate[j]:10.3f}   {lo:9.3f} .. {hi:9.3f}")
    for x in result.experiments:
        print(f"{x['name']}: RMSE {x['rmse']:.3f} N ({x['rmse_f0']:.4f} F0), R² {x['r2']:.4f}")
    if result.unidentifiable:
        print("not identifiable from these data:", ", ".join(result.unidentifiable))
    print(f"report: {args.output / 'report.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
