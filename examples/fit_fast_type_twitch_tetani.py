"""Fit the fast type's activation time constants and nf coefficients to a twitch and three tetani
(docs/fitting.md).

The recordings are synthetic: the isolated-fibre protocol of type F of ``databases/human.yaml`` (the core,
as ``vm-studio fiber-test``) at known values of Tf1..Tf4 (rise and fall of activation, ms), nf0 and nf1
(the activation-frequency exponent and its length dependence), plus Gaussian noise of 0.005 F0, sampled
every 1 ms. A twitch (2 f0.5 for one interpulse interval, 25 ms at f0.5 = 20 pps) at L0 and three 0.25 s
tetani at 0.5, 1 and 2 f0.5 at 0.8, 1.0 and 1.15 L0 (nf1 acts only away from L0) separate the six
coefficients. The fit starts 25 % away from the truth and reports each estimate with its 95 % interval;
the output folder holds report.md, the plots and ``fitted_fiber_types.yaml``.

Run ``python examples/fit_fast_type_twitch_tetani.py [--output DIR] [--workers N]`` (needs the ``study``
extra and matplotlib); about 10 s on 2 cores. The output folder must not hold a fit already.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DATABASE = HERE.parent / "databases" / "human.yaml"
TRUTH = {"tf1_ms": 20.6, "tf2_ms": 13.6, "tf3_ms": 28.2, "tf4_ms": 15.1, "nf0": 2.1, "nf1": 3.3}
NOISE_F0 = 0.005
#: name: (frequency f0.5, length L0, stimulus duration s, recording duration s)
PROTOCOLS = {
    "twitch": (2.0, 1.0, 0.025, 0.25),
    "tetanus_05": (0.5, 0.8, 0.25, 0.45),
    "tetanus_10": (1.0, 1.0, 0.25, 0.45),
    "tetanus_20": (2.0, 1.15, 0.25, 0.45),
}


def fit_text(folder: Path) -> str:
    lines = [
        "format: vm-studio-fit",
        "version: 1",
        "comments: fast type F, synthetic twitch and tetani (examples/fit_fast_type_twitch_tetani.py)",
        f"fiber_database: {DATABASE.as_posix()}",
        "experiments:",
    ]
    lines += [f"  - {{name: {name}, fiber_type: F, data: {name}.csv}}" for name in PROTOCOLS]
    lines.append("parameters:")
    for key, value in TRUTH.items():
        lo, hi = (1.0, 80.0) if key.startswith("tf") else (0.5, 8.0)
        lines.append(f"  - {{name: fiber_type.F.{key}, lower: {lo}, upper: {hi}, start: {value * 1.25:.4g}}}")
    return "\n".join(lines) + "\n"


def write_recordings(folder: Path, seed: int = 0) -> Path:
    """The fit file and its CSV recordings (the model at TRUTH plus noise) in ``folder``."""
    from vm_studio.study.fit_model import make_fit_payload, model_forces
    from vm_studio.study.fitfile import load_fit

    rng = np.random.default_rng(seed)
    tables = {}
    for name, (frequency, length, on_s, duration) in PROTOCOLS.items():
        t = np.round(np.arange(0.0, duration + 1e-12, 0.001), 9)
        f = np.where((t >= 0.02) & (t < 0.02 + on_s), frequency, 0.0)
        tables[name] = (t, f, np.full_like(t, length))

    def write(forces):
        for (name, (t, f, length)), force in zip(tables.items(), forces, strict=True):
            rows = np.column_stack([t, f, length, force])
            np.savetxt(
                folder / f"{name}.csv",
                rows,
                delimiter=",",
                fmt="%.9g",
                comments="",
                header="time_s,frequency_f05,length_l0,force_f0",
            )

    write([np.zeros_like(t) for t, _, _ in tables.values()])
    path = folder / "fit.yaml"
    path.write_text(fit_text(folder), encoding="utf-8")
    clean = model_forces(make_fit_payload(load_fit(path)), list(TRUTH.values()))
    write([c + rng.normal(0.0, NOISE_F0, c.size) for c in clean])
    return path


def main(argv=None) -> int:
    from vm_studio.study import fit_to_data

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=Path("fit_fast_type"), help="output folder (new)")
    parser.add_argument(
        "--workers", type=int, default=None, help="local Dask workers (default: one per core)"
    )
    args = parser.parse_args(argv)
    data = Path(tempfile.mkdtemp(prefix="vm-fit-data-"))
    path = write_recordings(data)
    print(f"recordings and fit file in {data}")
    result = fit_to_data(path, args.output, workers=args.workers, log=print)
    print(f"{'parameter':<22} {'truth':>8} {'estimate':>10} {'95 % interval':>22}")
    for j, (key, truth) in enumerate(TRUTH.items()):
        lo, hi = result.ci95[j]
        print(f"{'F.' + key:<22} {truth:8.3f} {result.estimate[j]:10.3f}   {lo:9.3f} .. {hi:9.3f}")
    for x in result.experiments:
        print(f"{x['name']}: RMSE {x['rmse_f0']:.4f} F0, R² {x['r2']:.4f}")
    if result.unidentifiable:
        print("not identifiable from these data:", ", ".join(result.unidentifiable))
    print(f"report: {args.output / 'report.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
