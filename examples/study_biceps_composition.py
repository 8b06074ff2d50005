"""Biceps composition sweep: peak force and rise time against the slow-type fraction (docs/studies.md).

Runs ``examples/study_biceps_composition.yaml`` (biceps_long of ``databases/human_arm.yaml``, isometric
tetanus from 0.1 s, S fraction 0 to 1 with F taking the rest, two recruitment modes) on a local Dask
cluster through :func:`vm_studio.study.run_study`, then plots peak force (N) and the rise time to 50 % and
90 % of peak (ms, from the onset of activation) against the S fraction.

Run ``python examples/study_biceps_composition.py [--output DIR] [--figure PNG] [--workers N]``; needs the
``study`` extra (``pip install -e ".[study]"``, which brings matplotlib with SALib). The study's files go
to DIR (default ``biceps_composition`` in the current folder; an existing one is resumed).
"""

from __future__ import annotations

import argparse
from pathlib import Path

HERE = Path(__file__).resolve().parent
STUDY = HERE / "study_biceps_composition.yaml"
DEFAULT_FIGURE = HERE / "study_biceps_composition.png"


def plot(summary, figure_path: Path) -> Path:
    """Peak force and rise times against the S fraction, one line per recruitment mode."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(9.0, 3.8), layout="constrained")
    FigureCanvasAgg(figure)
    force_axes, rise_axes = figure.subplots(1, 2)
    for mode, rows in summary[summary["status"] == "ok"].groupby("recruitment_mode"):
        rows = rows.sort_values("composition.S.fraction")
        fraction = rows["composition.S.fraction"]
        force_axes.plot(fraction, rows["peak_force_n"], "o-", label=mode, markersize=3)
        (line,) = rise_axes.plot(
            fraction, 1000 * rows["rise_time_50_s"], "o-", label=f"50 %, {mode}", markersize=3
        )
        rise_axes.plot(
            fraction,
            1000 * rows["rise_time_90_s"],
            "s--",
            color=line.get_color(),
            label=f"90 %, {mode}",
            markersize=3,
        )
    force_axes.set_xlabel("slow-type (S) fraction of PCSA")
    force_axes.set_ylabel("peak tendon force (N)")
    force_axes.set_title("biceps_long: peak force")
    force_axes.legend()
    rise_axes.set_xlabel("slow-type (S) fraction of PCSA")
    rise_axes.set_ylabel("rise time from activation onset (ms)")
    rise_axes.set_title("biceps_long: rise time to 50 % / 90 % of peak")
    rise_axes.legend(fontsize="small")
    figure.savefig(figure_path, dpi=120)
    return figure_path


def main(argv=None) -> int:
    from vm_studio.study import run_study

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=Path("biceps_composition"), help="study output folder")
    parser.add_argument(
        "--figure", type=Path, default=DEFAULT_FIGURE, help=f"PNG file ({DEFAULT_FIGURE.name})"
    )
    parser.add_argument(
        "--workers", type=int, default=None, help="local Dask workers (default: one per core)"
    )
    args = parser.parse_args(argv)
    resume = (args.output / "manifest.json").exists()
    summary = run_study(STUDY, args.output, workers=args.workers, resume=resume, log=print)
    columns = [
        "composition.S.fraction",
        "recruitment_mode",
        "peak_force_n",
        "rise_time_50_s",
        "rise_time_90_s",
    ]
    print(summary[columns].to_string(index=False))
    print(plot(summary, args.figure))
    return 0


if __name__ == "__main__":  # worker processes import this file: the study runs only from the command line
    raise SystemExit(main())
