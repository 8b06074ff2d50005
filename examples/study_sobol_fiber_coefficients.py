"""Sobol sensitivity of the biceps' force to its fibre-type coefficients (docs/studies.md "Sensitivity").

Which of the activation-dynamics coefficients of the human S and F fibre types (``databases/human.yaml``)
does biceps_long's force depend on? Each of six coefficients is scaled by 0.8-1.2 (``relative: true``):
the rise time constants TF1 and TF2 and the activation-frequency constant aF of both types (the fall
constants TF3, TF4 act on relaxation, which this protocol does not have). A Saltelli design with N = 256
gives 256 (6 + 2) = 2048 variants of a 0.5 s tetanus at 60 % activation near L0; SALib's Sobol estimators
give the first-order and total indices of the peak force, the impulse and the rise time to 50 % of peak,
written with their bar plots into the output folder.

Run ``python examples/study_sobol_fiber_coefficients.py [--output DIR] [--workers N] [--n 256]``; needs
the ``study`` extra. Prints the index table; an existing output folder of the same study is resumed.
"""

from __future__ import annotations

import argparse
from pathlib import Path

HERE = Path(__file__).resolve().parent

STUDY = """\
format: vm-studio-study
version: 1
muscle_database: ../databases/human_arm.yaml
muscles: [biceps_long]
duration_s: 0.5
dt_s: 0.001
inputs:
  activation: {{shape: step, time_s: 0.05, before: 0.0, after: 0.6}}
  path_length_m: 0.39
parameters:
  - {{name: fiber_type.S.tf1_ms, lower: 0.8, upper: 1.2, relative: true}}
  - {{name: fiber_type.S.tf2_ms, lower: 0.8, upper: 1.2, relative: true}}
  - {{name: fiber_type.S.af, lower: 0.8, upper: 1.2, relative: true}}
  - {{name: fiber_type.F.tf1_ms, lower: 0.8, upper: 1.2, relative: true}}
  - {{name: fiber_type.F.tf2_ms, lower: 0.8, upper: 1.2, relative: true}}
  - {{name: fiber_type.F.af, lower: 0.8, upper: 1.2, relative: true}}
design: {{type: saltelli, n: {n}, seed: 1}}
chunk_size: 64
metrics: {{rise_time_onset_s: 0.05}}
sensitivity:
  method: sobol
  metrics: [peak_force_n, impulse_n_s, rise_time_50_s]
"""


def main(argv=None) -> int:
    import pandas as pd

    from vm_studio.study import loads_study, run_study

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=Path("sobol_fiber_coefficients"), help="output folder")
    parser.add_argument(
        "--workers", type=int, default=None, help="local Dask workers (default: one per core)"
    )
    parser.add_argument("--n", type=int, default=256, help="Saltelli base sample size, a power of 2 (256)")
    args = parser.parse_args(argv)
    # the text names the muscle database relative to this folder, as a study file here would
    study = loads_study(STUDY.format(n=args.n), HERE / "study_sobol_fiber_coefficients.yaml")
    resume = (args.output / "manifest.json").exists()
    summary = run_study(study, args.output, workers=args.workers, resume=resume, log=print)
    print(f"{len(summary)} variants, {int((summary['status'] == 'ok').sum())} ok")
    table = pd.read_csv(args.output / "sensitivity.csv")
    print(table.to_string(index=False, float_format=lambda x: f"{x:.3f}"))
    return 0


if __name__ == "__main__":  # worker processes import this file: the study runs only from the command line
    raise SystemExit(main())
