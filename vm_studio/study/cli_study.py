"""``vm-studio sweep``: run a study file on Dask.

::

    vm-studio sweep STUDY.yaml --output DIR [--scheduler ADDRESS] [--workers N] [--resume]
                    [--connect-timeout S]

Registered by ``vm_studio/cli.py`` through :func:`add_parser`. A progress bar (done / total variants,
rate, ETA) is drawn on a terminal, plain progress lines are printed otherwise (standard error). Ctrl-C
stops cleanly: the finished chunks are kept and ``--resume`` continues. Exit status 0 when every chunk
ran (invalid variants are rows of the summary, not failures), 2 for a bad study file, folder or
scheduler (raised as ValueError or OSError, which ``vm_studio.cli.main`` prints as one ``vm-studio: error:
...`` line), 130 when interrupted.
"""

from __future__ import annotations

import argparse
import sys
import time

from vm_studio.export.block_cli import positive_float, positive_int

__all__ = ["add_parser", "run"]

_DESCRIPTION = """\
Run a parameter study: every variant of the study file's design is built as a database (or reported
invalid with its validation message), run in chunks of one MuscleBatch per Dask task, and summarised in
DIR/summary.parquet (one row per variant and muscle: varied values, PCSA/F0/fascicle Lmax, metrics,
status), with DIR/manifest.json and, when the study asks, DIR/traces.zarr. Without --scheduler a local
Dask cluster with one single-threaded worker process per core is started and stopped."""

#: Plain progress lines (not a terminal) are printed at most this often, in s.
PLAIN_PROGRESS_INTERVAL_S = 5.0


def add_cluster_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of every subcommand that runs on Dask: --scheduler, --workers, --connect-timeout."""
    parser.add_argument(
        "--scheduler", metavar="ADDRESS", help="run on an existing Dask cluster (e.g. tcp://host:8786)"
    )
    parser.add_argument(
        "--workers",
        type=positive_int,
        metavar="N",
        help="worker processes of the local cluster (default: one per core)",
    )
    parser.add_argument(
        "--connect-timeout",
        type=positive_float,
        default=10.0,
        metavar="S",
        help="how long to try to reach --scheduler (default 10 s)",
    )


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``sweep`` subcommand to ``subparsers`` (from ``ArgumentParser.add_subparsers``)."""
    parser = subparsers.add_parser(
        "sweep",
        help="run a parameter study (sweep, sensitivity analysis) on Dask",
        description=_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="The study file format, designs and outputs: docs/studies.md.",
    )
    parser.add_argument("study", metavar="STUDY.yaml", help="study file (format: vm-studio-study)")
    parser.add_argument("--output", "-o", required=True, metavar="DIR", help="output folder")
    add_cluster_arguments(parser)
    parser.add_argument(
        "--resume", action="store_true", help="continue the study in DIR: run only the missing chunks"
    )
    parser.set_defaults(run=run)
    return parser


def _format_seconds(seconds: float) -> str:
    seconds = round(seconds)
    if seconds < 60:
        return f"{seconds} s"
    minutes, seconds = divmod(seconds, 60)
    if minutes < 60:
        return f"{minutes} min {seconds:02d} s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes:02d} min"


class _Progress:
    """A tqdm bar on a terminal, plain lines otherwise (both on standard error)."""

    def __init__(self, stream) -> None:
        self.stream = stream
        self.bar = None
        # sys.stderr may be replaced by an object without isatty (or be None, under pythonw)
        self.terminal = bool(getattr(stream, "isatty", lambda: False)())
        self.last_line = -1e9

    def __call__(self, p) -> None:
        if self.terminal:
            from tqdm import tqdm

            if self.bar is None:
                self.bar = tqdm(
                    total=p.total_variants,
                    initial=p.done_variants,
                    unit="variant",
                    file=self.stream,
                    dynamic_ncols=True,
                    smoothing=0.1,
                )
            else:
                self.bar.update(p.done_variants - self.bar.n)
            return
        now = time.monotonic()
        final = p.done_variants >= p.total_variants
        if not final and now - self.last_line < PLAIN_PROGRESS_INTERVAL_S and p.done_chunks > 0:
            return
        self.last_line = now
        new = p.done_variants - p.resumed_variants
        rate = new / p.elapsed_s if p.elapsed_s > 0 and new > 0 else 0.0
        left = p.total_variants - p.done_variants
        eta = f", ETA {_format_seconds(left / rate)}" if rate > 0 and left else ""
        percent = 100.0 * p.done_variants / p.total_variants if p.total_variants else 100.0
        print(
            f"sweep: {p.done_variants}/{p.total_variants} variants ({percent:.0f} %), "
            f"{rate:.1f} variants/s{eta}",
            file=self.stream,
            flush=True,
        )

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def run(args) -> int:
    """``vm-studio sweep``."""
    from vm_studio.study import load_study, run_study

    study = load_study(args.study)  # a VMFileError is one line in vm_studio.cli.main
    progress = _Progress(sys.stderr)

    def log(message: str) -> None:
        if progress.bar is not None:
            progress.bar.write(message, file=sys.stderr)
        else:
            print(message, file=sys.stderr, flush=True)

    try:
        summary = run_study(
            study,
            args.output,
            scheduler=args.scheduler,
            workers=args.workers,
            resume=args.resume,
            progress=progress,
            log=log,
            connect_timeout_s=args.connect_timeout,
        )
    except KeyboardInterrupt:
        progress.close()
        again = f"vm-studio sweep {args.study} --output {args.output} --resume"
        print(
            f"vm-studio: interrupted; the finished chunks are kept in {args.output} (summary.parquet): "
            f"continue with '{again}'",
            file=sys.stderr,
        )
        return 130
    except BaseException:  # StudyError, VMFileError, OSError: one line from vm_studio.cli.main
        progress.close()
        raise
    progress.close()
    counts = summary["status"].value_counts().to_dict()
    parts = ", ".join(f"{counts.get(s, 0)} {s}" for s in ("ok", "invalid", "failed"))
    size = f"{study.n_variants} variants x {len(study.muscles)} muscles"
    print(f"{args.output}: {size} ({parts}); summary.parquet")
    return 0
