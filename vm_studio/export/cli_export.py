"""``vm-studio export``: write or rebuild a standalone block package.

::

    vm-studio export MUSCLE_DB [--muscle NAME ...] --output DIR [--force] [--format python|fmu]
    vm-studio export MUSCLE_DB [--muscle NAME ...] --update DIR [--force] [--format python|fmu]

Registered by ``vm_studio/cli.py`` through :func:`add_parser` and :func:`run`. Exit status: 0 on success,
1 when the export was refused (validation errors, name clash, not an export, unwritable folder; the
reasons are printed and nothing was written), 2 when the muscle database cannot be read.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["add_parser", "run"]

_DESCRIPTION = """\
Export muscles of a muscle database as a self-contained Python package of Virtual Muscle blocks
(needs only numpy at run time), or rebuild an existing export in place with --update.
Each block: from DIR.<module> import <Class>; python -m DIR.<module> --help for its command line."""


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> argparse.ArgumentParser:
    """Add the ``export`` subcommand to ``subparsers`` (from ``ArgumentParser.add_subparsers``)."""
    parser = subparsers.add_parser(
        "export",
        help="export muscles as standalone Python blocks (or rebuild an export with --update)",
        description=_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("muscle_db", metavar="MUSCLE_DB", help="muscle database file (YAML)")
    parser.add_argument(
        "--muscle",
        action="append",
        dest="muscles",
        metavar="NAME",
        help="muscle to export (repeat for several; default: all muscles)",
    )
    parser.add_argument(
        "--output", "-o", metavar="DIR", help="package folder to create (or, with --update, rebuild)"
    )
    parser.add_argument(
        "--update",
        nargs="?",
        const=True,
        default=None,
        metavar="DIR",
        help="rebuild the existing export DIR (or the --output folder): replace the blocks of these muscles, "
        "leave other blocks and your own files alone",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="export the muscles that validate and leave out those whose blocks would depend on a "
        "validation error (each named in the summary and the manifest); a block is never built from "
        "invalid parameters",
    )
    parser.add_argument(
        "--format",
        choices=("python", "fmu"),
        default="python",
        help="python: a block package (default); fmu: one FMU per muscle",
    )
    parser.set_defaults(run=run, func=run)
    return parser


def _output_dir(args: argparse.Namespace) -> tuple[Path | None, bool, str | None]:
    """(folder, update?, error message)."""
    update = args.update is not None
    update_dir = args.update if isinstance(args.update, str) else None
    if update_dir and args.output and Path(update_dir).absolute() != Path(args.output).absolute():
        return None, update, f"--update {update_dir} and --output {args.output} name different folders"
    folder = update_dir or args.output
    if not folder:
        return None, update, "give the package folder with --output DIR (or --update DIR)"
    return Path(folder), update, None


def run(args: argparse.Namespace) -> int:
    """Run ``vm-studio export`` with parsed ``args``; returns the exit status."""
    from vm_studio.export.package import ExportError, export_blocks, update_export

    out = sys.stdout
    err = sys.stderr
    output_dir, update, problem = _output_dir(args)
    if problem:
        print(f"vm-studio export: error: {problem}", file=err)
        return 2
    assert output_dir is not None

    try:
        from vm_studio.model.storage import load_muscle_db

        muscle_db = load_muscle_db(args.muscle_db)
    except Exception as exc:  # VMFileError, OSError: name the file and what went wrong
        print(f"vm-studio export: cannot read {args.muscle_db}: {exc}", file=err)
        return 2

    if args.format == "fmu":
        try:
            from vm_studio.export.fmu import export_fmus
        except ImportError:
            print("vm-studio export: error: FMU export is not available in this installation", file=err)
            return 2
        try:
            paths = export_fmus(
                muscle_db, output_dir, muscle_names=args.muscles, force=args.force, replace=update
            )
        except ExportError as exc:
            print(f"vm-studio export: {exc}", file=err)
            return 1
        for path in paths:
            print(path, file=out)
        return 0

    try:
        if update:
            report = update_export(muscle_db, output_dir, muscle_names=args.muscles, force=args.force)
        else:
            report = export_blocks(muscle_db, output_dir, muscle_names=args.muscles, force=args.force)
    except ExportError as exc:
        print(f"vm-studio export: {exc}", file=err)
        print("Nothing was changed.", file=err)
        return 1
    print(report.summary(), file=out)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry (``python -m vm_studio.export.cli_export``), same options as ``vm-studio export``."""
    parser = argparse.ArgumentParser(prog="vm-studio")
    add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return run(args)


if __name__ == "__main__":
    raise SystemExit(main())
