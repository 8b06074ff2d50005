"""``vm-studio fit``: estimate parameters from recordings (docs/fitting.md).

::

    vm-studio fit FIT.yaml --output DIR [--scheduler ADDRESS] [--workers N] [--starts N]
                  [--connect-timeout S]

Registered by ``vm_studio/cli.py`` through :func:`add_parser`. Progress lines (evaluations, cost of the
last trial point, best so far) go to standard error, at most one every ``PROGRESS_INTERVAL_S``. Ctrl-C
stops the fit and writes the best point so far (exit status 130). Bad fit files, folders and schedulers,
and a diverging run, are raised as ValueError or OSError, which ``vm_studio.cli.main`` prints as one
``vm-studio: error: ...`` line (exit status 2); a diverging run writes its best point first.
"""

from __future__ import annotations

import argparse
import sys
import time

from vm_studio.export.block_cli import positive_int
from vm_studio.study.cli_study import add_cluster_arguments

__all__ = ["add_parser", "run"]

PROGRESS_INTERVAL_S = 2.0

_DESCRIPTION = """\
Fit fibre-type coefficients, globals and muscle morphometry to recorded force: bounded nonlinear least
squares (scipy least_squares, trust-region reflective) over every experiment of the fit file, the
finite-difference Jacobian's columns run in parallel on Dask. DIR receives report.md, results.json,
estimates.csv (estimates, standard errors, 95 % intervals), correlation.csv, plots of measured and fitted
force and residuals (PNG, SVG) and the databases with the fitted values. Without --scheduler a local
Dask cluster with one single-threaded worker process per core is started and stopped."""


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``fit`` subcommand to ``subparsers`` (from ``ArgumentParser.add_subparsers``)."""
    parser = subparsers.add_parser(
        "fit",
        help="estimate parameters from recordings, with confidence intervals",
        description=_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="The fit file format, the method and the outputs: docs/fitting.md.",
    )
    parser.add_argument("fit", metavar="FIT.yaml", help="fit file (format: vm-studio-fit)")
    parser.add_argument("--output", "-o", required=True, metavar="DIR", help="output folder (new)")
    add_cluster_arguments(parser)
    parser.add_argument(
        "--starts",
        type=positive_int,
        metavar="N",
        help="starts: the file's start values, then N-1 points of a Latin hypercube (default: the file's)",
    )
    parser.set_defaults(run=run)
    return parser


class _Progress:
    def __init__(self, stream) -> None:
        self.stream = stream
        self.last = -1e9

    def __call__(self, p) -> None:
        t = time.monotonic()
        if t - self.last < PROGRESS_INTERVAL_S:
            return
        self.last = t
        self.line(p)

    def line(self, p) -> None:
        cost = f"{p.cost:.6g}" if p.cost == p.cost else "not run"
        print(
            f"fit: start {p.start}/{p.n_starts}, {p.evaluations} evaluations, cost {cost}, "
            f"best {p.best_cost:.6g} ({p.elapsed_s:.0f} s)",
            file=self.stream,
            flush=True,
        )


def run(args) -> int:
    """``vm-studio fit``."""
    from vm_studio.study.fit import fit_to_data
    from vm_studio.study.fitfile import load_fit

    fit = load_fit(args.fit)  # a VMFileError is one line in vm_studio.cli.main
    progress = _Progress(sys.stderr)
    last = {}

    def keep(p) -> None:
        last["p"] = p
        progress(p)

    def log(message: str) -> None:
        print(message, file=sys.stderr, flush=True)

    try:
        result = fit_to_data(
            fit,
            args.output,
            scheduler=args.scheduler,
            workers=args.workers,
            starts=args.starts,
            progress=keep,
            log=log,
            connect_timeout_s=args.connect_timeout,
        )
    except KeyboardInterrupt:
        print(
            f"vm-studio: interrupted; the best point so far is written to {args.output} (report.md)",
            file=sys.stderr,
        )
        return 130
    if "p" in last:
        progress.line(last["p"])
    for name, value, j in zip(result.names, result.estimate, range(len(result.names)), strict=True):
        if result.ci95 is not None:
            lo, hi = result.ci95[j]
            print(f"{name} = {value:.6g} (95 % CI {lo:.6g} .. {hi:.6g})")
        else:
            print(f"{name} = {value:.6g}")
    if result.unidentifiable:
        print("warning: the data cannot identify " + ", ".join(result.unidentifiable), file=sys.stderr)
    scores = ", ".join(
        f"{x['name']} RMSE {x['rmse_f0']:.3g} F0, R² {x['r2']:.4f}" for x in result.experiments
    )
    print(f"{args.output}: {result.status}, cost {result.cost:.6g}; {scores}; report.md")
    return 0
