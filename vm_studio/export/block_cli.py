"""Command line of one exported block: ``python -m DIR.<module> ...`` (argparse front only).

This module is copied into every export as ``DIR/_vm_cli.py`` with one change: its import of
:mod:`vm_studio.core.signals` reads the export's verbatim core copy (``._vm_core.signals``, see
:func:`vm_studio.export.templates.cli_module`), so it needs the standard library, numpy and that copy only.
The input SPECs, the time grid, the input ranges and the CSV text are the core's
(:mod:`vm_studio.core.signals`); the options are declared here once (:func:`add_signal_arguments`) and
``vm-studio simulate`` adds the same ones, so that ``python -m DIR.<module> ...`` and
``vm-studio simulate ... --output`` write byte-identical CSV files for the same inputs (a test checks this
for every example muscle and mode).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from vm_studio.core.signals import (
    INTERPOLATIONS,
    MAX_OUTPUT_ROWS,
    SCHEMES,
    BlockLike,
    SpecError,
    excerpt,
    output_rows,
    read_spec,
    signals_on_grid,
    simulation_csv_chunks,
    time_grid,
    write_chunks,
)

__all__ = [
    "add_signal_arguments",
    "inputs_from_args",
    "positive_float",
    "positive_int",
    "run_block_cli",
]


def positive_float(text: str) -> float:
    """An option's value as a finite number > 0; ``argparse.ArgumentTypeError`` otherwise."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {excerpt(text)}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {excerpt(text)}")
    return value


def add_signal_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The input options of ``vm-studio simulate`` (without ``MUSCLE_DB`` and ``--muscle``)."""
    parser.add_argument(
        "--duration", required=True, type=positive_float, metavar="S", help="simulated time in s"
    )
    parser.add_argument("--activation", required=True, metavar="SPEC", help="activation 0..1")
    parser.add_argument("--path-length", required=True, metavar="SPEC", help="musculotendon path length in m")
    parser.add_argument("--stimulus", metavar="SPEC", help="FES stimulus frequency in pulses/s (fes mode)")
    parser.add_argument(
        "--dt", type=positive_float, default=1e-3, metavar="S", help="step in s (default 0.001)"
    )
    parser.add_argument(
        "--scheme",
        choices=SCHEMES,
        default="auto",
        help="integration scheme. auto (default): error-controlled, sub-steps inside a step where the "
        "error estimate asks (slack tendons, impacts, kinks, fast transients); ros2, ros2_resolved, sdirk2: "
        "fixed steps, fast but not accurate under slack-tendon transients (README, 'Speed and accuracy')",
    )
    parser.add_argument(
        "--interpolation",
        choices=INTERPOLATIONS,
        default="linear",
        help="inputs between the rows of the time grid: linear (default), or hold (each row's inputs held "
        "over the step to the next row: the FMI 2.0 co-simulation convention, the trace an exported FMU "
        "gives when a standard master feeds it these rows)",
    )
    parser.add_argument("--output", metavar="FILE.csv", help="output CSV (default: standard output)")
    parser.add_argument(
        "--max-rows",
        type=positive_int,
        default=MAX_OUTPUT_ROWS,
        metavar="N",
        help=f"refuse runs whose output has more than N rows (default {MAX_OUTPUT_ROWS})",
    )
    return parser


def positive_int(text: str) -> int:
    """An option's value as a whole number >= 1; ``argparse.ArgumentTypeError`` otherwise."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {excerpt(text)}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive whole number, got {excerpt(text)}")
    return value


def inputs_from_args(
    args: argparse.Namespace, recruitment_mode: str = "natural"
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None]:
    """(times_s, activation, path_length_m, stimulus_pps or None) from parsed arguments; SpecError."""
    activation = read_spec(args.activation, "--activation")
    path = read_spec(args.path_length, "--path-length")
    stimulus = read_spec(args.stimulus, "--stimulus") if args.stimulus is not None else None
    if recruitment_mode == "fes" and stimulus is None:
        raise SpecError("this block uses FES recruitment: give --stimulus (pulses/s)")
    # a caller's Namespace that was not parsed with add_signal_arguments may lack max_rows
    t = time_grid(args.duration, args.dt, getattr(args, "max_rows", MAX_OUTPUT_ROWS))
    return (t, *signals_on_grid(t, activation, path, stimulus))


def run_block_cli(
    block_class: Callable[..., BlockLike], argv: Sequence[str] | None = None, prog: str | None = None
) -> int:
    """Entry point of ``python -m DIR.<module>``: simulate the block and write the CSV.

    Returns 0, or 2 after printing one ``error:`` line (bad input, unwritable output), like ``vm-studio``.
    """
    doc = (block_class.__doc__ or "").strip()
    parser = argparse.ArgumentParser(
        prog=f"python -m {prog}" if prog else None,
        description=(doc.splitlines()[0] if doc else None),
        epilog="SPEC is a number or a CSV file with the header 'time_s,value' (linear interpolation, "
        "constant beyond the ends). Output: time_s, activation, path_length_m, force_N, force_F0, "
        "fascicle_length_L0, fascicle_velocity_L0_per_s, one row per step (row 0 = initial state); "
        "the same CSV as 'vm-studio simulate'.",
    )
    add_signal_arguments(parser)
    args = parser.parse_args(argv)
    try:
        output_rows(args.duration, args.dt, args.max_rows)
        block = block_class(dt=args.dt, scheme=args.scheme)
        activation = read_spec(args.activation, "--activation")
        path = read_spec(args.path_length, "--path-length")
        stimulus = read_spec(args.stimulus, "--stimulus") if args.stimulus is not None else None
        if block.params.recruitment_mode == "fes" and stimulus is None:
            raise SpecError("this block uses FES recruitment: give --stimulus (pulses/s)")
        chunks = simulation_csv_chunks(
            block, args.duration, args.dt, activation, path, stimulus, args.max_rows, args.interpolation
        )
        write_chunks(chunks, args.output)
    except (SpecError, ValueError) as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader went away (``| head``): end quietly, as SIGPIPE would
        with contextlib.suppress(OSError, ValueError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except OSError as exc:
        print(f"{parser.prog}: error: cannot write {args.output}: {exc}", file=sys.stderr)
        return 2
    return 0
