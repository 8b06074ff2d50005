"""The ``vm-studio`` command line.

Subcommands are small units with ``add_parser(subparsers)`` and ``run(args) -> int``. The built-in
ones are defined here (gui, simulate, fiber-test, check); other modules can contribute more by being
listed in :data:`SUBCOMMAND_MODULES` (``vm_studio.export.cli_export`` for ``export``): each such module
provides ``add_parser(subparsers)`` which must call ``parser.set_defaults(run=<callable(args) -> int>)``.
Every expected failure (bad argument, unreadable file, invalid model) prints one line
``vm-studio: error: ...`` on stderr and returns a non-zero exit code, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

import numpy as np

from vm_studio.core.ranges import FIBER_TEST_FREQUENCY_F05, FIBER_TEST_LENGTH_L0, FIBER_TEST_LMAX_L0
from vm_studio.core.signals import (
    MAX_OUTPUT_ROWS,
    linear,
    output_rows,
    read_spec,
    signals_on_grid,
    simulation_csv_chunks,
    table_chunks,
    time_grid,
    write_chunks,
)
from vm_studio.export.block_cli import add_signal_arguments, positive_float

__all__ = ["SUBCOMMAND_MODULES", "CliError", "main", "read_spec"]

#: Optional modules that add subcommands; a module that is not installed is skipped.
SUBCOMMAND_MODULES = (
    "vm_studio.export.cli_export",
    "vm_studio.osim.cli_osim",
    "vm_studio.study.cli_study",
    "vm_studio.study.cli_fit",
)

PROG = "vm-studio"


class CliError(Exception):
    """An expected, user-facing failure: printed as one line, exit code 2."""


def printable(value) -> str:
    """``value`` as one line of at most 80 characters: control characters and line breaks shown as
    escapes, long text cut with an ellipsis."""
    text = str(value)
    text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
    return text if len(text) <= 80 else text[:79] + "…"


def default_database_dir() -> Path:
    """The shipped ``databases`` folder (package data; ``<repo>/databases`` in a checkout)."""
    from vm_studio.data import databases_dir

    return databases_dir()


# ---------------------------------------------------------------------------------------- inputs
# The SPEC parsing, time grid and CSV text are the core's (vm_studio/core/signals.py), and the simulate
# options are the exported blocks' (vm_studio/export/block_cli.py, copied into every export), so
# `vm-studio simulate` and `python -m DIR.muscle` write byte-identical files. SpecError is a ValueError:
# main() reports it.


def _piecewise_constant(spec, t: np.ndarray) -> np.ndarray:
    """Right-continuous step evaluation: a value holds until the next time (the first before it)."""
    if isinstance(spec, float):
        return np.full_like(t, spec)
    times, values = spec
    index = np.searchsorted(times, t, side="right") - 1
    return values[np.clip(index, 0, len(values) - 1)]


def _write_table_csv(path: str | None, header, columns) -> None:
    """Write named columns as CSV (a chunk of rows at a time, atomically to a file)."""
    try:
        write_chunks(table_chunks(",".join(header) + "\n", columns), path)
    except BrokenPipeError:
        raise
    except OSError as exc:
        raise CliError(f"cannot write {path}: {exc.strerror or exc}") from None


# ---------------------------------------------------------------------------------------- gui
def _add_gui(subparsers) -> None:
    p = subparsers.add_parser(
        "gui",
        help="open the editors (the default without a subcommand)",
        description="Open the fibre-type and muscle editors.",
    )
    p.add_argument("fiber_db", nargs="?", help="fibre-type database (default databases/human.yaml)")
    p.add_argument("muscle_db", nargs="?", help="muscle database (default databases/human_arm.yaml)")
    p.set_defaults(run=run_gui)


def run_gui(args) -> int:
    """Open the GUI (vm_studio.gui.app.run, imported lazily)."""
    databases = default_database_dir()
    fiber = args.fiber_db or (str(databases / "human.yaml") if (databases / "human.yaml").exists() else None)
    muscle = args.muscle_db or (
        str(databases / "human_arm.yaml") if (databases / "human_arm.yaml").exists() else None
    )
    problem = missing_display()
    if problem:
        raise CliError(problem)
    try:
        from vm_studio.gui.app import run
    except ImportError as exc:
        raise CliError(f"the GUI is not available ({exc})") from None
    return int(run(fiber, muscle) or 0)


def missing_display(environ=None, platform: str | None = None) -> str | None:
    """Why the editors cannot open a window here, or None. On Linux and BSD Qt needs an X11 or Wayland
    display unless ``QT_QPA_PLATFORM`` names another platform (``offscreen``, ``vnc``...); without one it
    would abort the process with its own message."""
    import os

    env = os.environ if environ is None else environ
    platform = sys.platform if platform is None else platform
    if platform.startswith(("win", "darwin")) or env.get("QT_QPA_PLATFORM"):
        return None
    if env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"):
        return None
    return (
        "no display to open the editors on: DISPLAY and WAYLAND_DISPLAY are not set (log in to a desktop, "
        "use ssh -X, run under xvfb-run, or set QT_QPA_PLATFORM=offscreen)"
    )


# ---------------------------------------------------------------------------------------- simulate
def _add_simulate(subparsers) -> None:
    p = subparsers.add_parser(
        "simulate",
        help="simulate one muscle of a muscle database",
        description="Simulate one musculotendon block (muscle, tendon and moving mass) with the fixed-step "
        "integrator and write "
        "time_s, activation, path_length_m, force_N, force_F0, fascicle_length_L0, "
        "fascicle_velocity_L0_per_s, one row per step (row 0 = initial state).",
        epilog="SPEC is a number or a CSV file with the header 'time_s,value' (linear interpolation, "
        "constant beyond the ends). The path length comes from --path-length, or from an OpenSim model "
        "and motion (--osim MODEL.osim --motion MOTION.mot: OpenSim computes the muscle's length at every "
        "frame). An --output ending in .sto is written as an OpenSim Storage file.",
    )
    p.add_argument("muscle_db", metavar="MUSCLE_DB", help="muscle database (YAML)")
    p.add_argument("--muscle", required=True, metavar="NAME", help="muscle name")
    add_signal_arguments(p)
    for action in p._actions:
        if action.dest == "path_length":
            action.required = False
    p.add_argument(
        "--osim", metavar="MODEL.osim", help="OpenSim model giving the path length (with --motion)"
    )
    p.add_argument(
        "--motion",
        metavar="MOTION.mot",
        help="OpenSim motion (coordinates over time) driving the path length",
    )
    p.set_defaults(run=run_simulate)


def _load_muscle_db(path: str):
    from vm_studio.model.storage import load_muscle_db

    return load_muscle_db(path)


def run_simulate(args) -> int:
    """``vm-studio simulate``."""
    from vm_studio.core import MuscleBlock
    from vm_studio.model.compile import compile_muscle
    from vm_studio.model.validation import require_valid

    db = _load_muscle_db(args.muscle_db)
    names = [m.name for m in db.muscles]
    if args.muscle not in names:
        listed = ", ".join(printable(n) for n in names[:20]) + (", ..." if len(names) > 20 else "")
        raise CliError(
            f"no muscle {printable(args.muscle)} in {args.muscle_db} (muscles: {listed or 'none'})"
        )
    require_valid(db, args.muscle_db)  # what runs is what `vm-studio check` accepts
    params = compile_muscle(db, args.muscle)
    if (args.osim is None) != (args.motion is None):
        raise CliError("--osim and --motion go together")
    if args.motion is not None and args.path_length is not None:
        raise CliError("give --path-length or --osim with --motion, not both")
    if args.motion is None and args.path_length is None:
        raise CliError("give --path-length SPEC (or --osim MODEL.osim --motion MOTION.mot)")
    output_rows(args.duration, args.dt, args.max_rows)  # before anything is allocated
    block = MuscleBlock(params, dt=args.dt, scheme=args.scheme)
    activation_spec = read_spec(args.activation, "--activation")
    stimulus_spec = read_spec(args.stimulus, "--stimulus") if args.stimulus is not None else None
    if params.recruitment_mode == "fes" and stimulus_spec is None:
        raise CliError("this block uses FES recruitment: give --stimulus (pulses/s)")
    if args.motion is not None:  # OpenSim computes the path at every frame (first frame at t = 0)
        from vm_studio.osim import path_length_input

        path_spec = path_length_input(args.osim, args.motion, db.muscle(args.muscle))
    else:
        path_spec = read_spec(args.path_length, "--path-length")
    try:
        if args.output and args.output.lower().endswith(".sto"):
            from vm_studio.osim import write_simulation_sto

            t = time_grid(args.duration, args.dt, args.max_rows)
            signals = signals_on_grid(t, activation_spec, path_spec, stimulus_spec)
            result = block.simulate(t, *signals, interpolation=args.interpolation)
            write_simulation_sto(args.output, result, name=f"VM Studio simulation of {args.muscle}")
            return 0
        # CSV: simulated and written a piece at a time (memory independent of the duration)
        chunks = simulation_csv_chunks(
            block,
            args.duration,
            args.dt,
            activation_spec,
            path_spec,
            stimulus_spec,
            args.max_rows,
            args.interpolation,
        )
        write_chunks(chunks, args.output)
    except BrokenPipeError:
        raise
    except OSError as exc:
        raise CliError(f"cannot write {args.output}: {exc.strerror or exc}") from None
    return 0


# ---------------------------------------------------------------------------------------- fiber-test
def _add_fiber_test(subparsers) -> None:
    p = subparsers.add_parser(
        "fiber-test",
        help="isolated-fibre protocol of one fibre type",
        description="One motor unit of one fibre type with the fascicle length prescribed. Output columns: "
        "time_s, f_env, L, V, f_int, f_eff, L_eff, S, Y, Af, FL, FV, FPE1, FPE2, force_F0.",
        epilog="SPEC is a number or a CSV file with the header 'time_s,value'. The frequency (f0.5 units) is "
        "piecewise constant (a value holds until the next time); the length (L0) piecewise linear.",
    )
    p.add_argument("fiber_db", metavar="FIBER_DB", help="fibre-type database (YAML)")
    p.add_argument("--type", required=True, metavar="NAME", help="fibre-type name")
    p.add_argument("--duration", required=True, type=positive_float, metavar="S", help="simulated time in s")
    p.add_argument("--frequency", required=True, metavar="SPEC", help="f_env in units of f0.5")
    p.add_argument("--length", required=True, metavar="SPEC", help="fascicle length in L0")
    p.add_argument("--lmax", type=positive_float, default=1.3, metavar="X", help="fascicle Lmax in L0 (1.3)")
    p.add_argument("--dt", type=positive_float, default=1e-4, metavar="S", help="step in s (default 0.0001)")
    p.add_argument("--output", metavar="FILE.csv", help="output CSV (default: standard output)")
    p.add_argument(
        "--max-rows",
        type=int,
        default=MAX_OUTPUT_ROWS,
        metavar="N",
        help=f"refuse runs whose output has more than N rows (default {MAX_OUTPUT_ROWS})",
    )
    p.set_defaults(run=run_fiber_test)


def run_fiber_test(args) -> int:
    """``vm-studio fiber-test``."""
    from vm_studio.core import FIBER_COLUMNS, simulate_fiber
    from vm_studio.model.compile import compile_fiber
    from vm_studio.model.storage import load_fiber_db
    from vm_studio.model.validation import require_valid

    db = load_fiber_db(args.fiber_db)
    names = [ft.name for ft in db.types]
    if args.type not in names:
        listed = ", ".join(printable(n) for n in names if n)
        raise CliError(f"no fibre type {printable(args.type)} in {args.fiber_db} (types: {listed})")
    require_valid(db, args.fiber_db)
    lo, hi = FIBER_TEST_LMAX_L0
    if not lo <= args.lmax <= hi:
        raise CliError(f"--lmax must lie in [{lo:g}, {hi:g}] L0, got {args.lmax:g}")
    params = compile_fiber(db, args.type, args.lmax)
    frequency = read_spec(args.frequency, "--frequency")
    length = read_spec(args.length, "--length")
    t = time_grid(args.duration, args.dt, args.max_rows)
    if not isinstance(length, float):  # keep the length knots on the grid so that V is exact
        t = np.union1d(t, length[0][(length[0] > 0.0) & (length[0] < t[-1])])
    if not isinstance(frequency, float):
        t = np.union1d(t, frequency[0][(frequency[0] > 0.0) & (frequency[0] < t[-1])])
    f_env = _piecewise_constant(frequency, t)
    length_l0 = linear(length, t)
    f_lo, f_hi = FIBER_TEST_FREQUENCY_F05
    if np.any((f_env < f_lo) | (f_env > f_hi)):
        raise CliError(f"--frequency must lie in [{f_lo:g}, {f_hi:g}] (units of f0.5)")
    l_lo, l_hi = FIBER_TEST_LENGTH_L0
    if np.any((length_l0 < l_lo) | (length_l0 > l_hi)):
        raise CliError(
            f"--length must lie in [{l_lo:g}, {l_hi:g}] L0 (the range the fascicle equations are meant for)"
        )
    result = simulate_fiber(params, t, f_env, length_l0)
    columns = [np.asarray(result[c], dtype=np.float64) for c in FIBER_COLUMNS]
    for name, column in zip(FIBER_COLUMNS, columns, strict=True):
        bad = np.flatnonzero(~np.isfinite(column))
        if bad.size:
            k = int(bad[0])
            raise CliError(
                f"the run gave a non-finite {name} at t = {t[k]:g} s (frequency {f_env[k]:g} f0.5, "
                f"length {length_l0[k]:g} L0); nothing was written"
            )
    _write_table_csv(args.output, FIBER_COLUMNS, columns)
    return 0


# ---------------------------------------------------------------------------------------- check
def _add_check(subparsers) -> None:
    p = subparsers.add_parser(
        "check",
        help="validate a database file",
        description="List the validation issues of a fibre-type or muscle database; "
        "exit code 1 if there is any error.",
    )
    p.add_argument("db", metavar="DB.yaml", help="fibre-type or muscle database")
    p.set_defaults(run=run_check)


def run_check(args) -> int:
    """``vm-studio check``."""
    from vm_studio.model import storage, validation

    path = Path(args.db)
    db = storage.load_database(path)
    if isinstance(db, storage.MuscleDatabase):
        issues = validation.validate_fiber_db(db.fiber_db) + validation.validate_muscle_db(db)
    else:
        issues = validation.validate_fiber_db(db)
    for issue in issues:
        where = ", ".join(f"{k}={_one_line(str(v))}" for k, v in issue.location.items())
        text = _one_line(issue.message)
        print(f"{issue.severity}: {where}: {text}" if where else f"{issue.severity}: {text}")
    n_errors = sum(1 for i in issues if i.severity == "error")
    n_warnings = len(issues) - n_errors
    print(f"{path}: {n_errors} error(s), {n_warnings} warning(s)")
    return 1 if n_errors else 0


# ---------------------------------------------------------------------------------------- main
BUILTIN_SUBCOMMANDS = (_add_gui, _add_simulate, _add_fiber_test, _add_check)


def _version() -> str:
    import vm_studio

    return vm_studio.__version__


class _Parser(argparse.ArgumentParser):
    """An argument parser whose refusals are one line, like every other error of the command."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{PROG}: error: {_one_line(message)} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available subcommand."""
    parser = _Parser(
        prog=PROG,
        description="VM Studio: Virtual Muscle editors and simulator. Without a subcommand, "
        "opens the editors with the shipped human databases.",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {_version()}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for add in BUILTIN_SUBCOMMANDS:
        add(subparsers)
    for name in SUBCOMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name and (name == exc.name or name.startswith(exc.name + ".")):
                continue
            raise
        module.add_parser(subparsers)
    return parser


def main(argv=None) -> int:
    """Entry point of ``vm-studio``; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        args = parser.parse_args(["gui", *([] if argv is None else list(argv))])
    try:
        return int(args.run(args) or 0)
    except BrokenPipeError:
        return _broken_pipe()
    except CliError as exc:
        print(f"{PROG}: error: {_one_line(str(exc))}", file=sys.stderr)
        return 2
    except (ValueError, KeyError, OSError) as exc:  # VMFileError is a ValueError with file/line/field
        message = str(exc) if not isinstance(exc, KeyError) else f"missing {exc}"
        print(f"{PROG}: error: {_one_line(message)}", file=sys.stderr)
        return 2
    except MemoryError:
        print(f"{PROG}: error: out of memory (use a shorter --duration or a larger --dt)", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


def _broken_pipe() -> int:
    """The reader of standard output went away (``vm-studio ... | head``): end quietly, with the exit
    status of a process ended by SIGPIPE, as other command-line tools do (128 + 13)."""
    import contextlib
    import os

    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # Python's flush at exit must not fail again
    return 141


def _one_line(message: str) -> str:
    """An error message as one printable line (control characters escaped, never cut)."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in " ".join(message.split("\n")))


if __name__ == "__main__":
    sys.exit(main())
