"""``vm-studio import-osim``: a muscle database from the muscles of an OpenSim model (docs/opensim.md).

::

    vm-studio import-osim MODEL.osim --fiber-types FIBER_DB --output MUSCLE_DB.yaml
        [--muscle NAME ...] [--composition CSV] [--pennation ignore|cosine] [--tendon-ratio X] [--force]

Registered by ``vm_studio/cli.py`` through :func:`add_parser`. Prints one line per muscle with the
editor's columns and the validation issues of the written file (those of ``vm-studio check``). Exit
status: 0 when written without validation errors, 1 when written but ``vm-studio check`` reports
errors, 2 (``vm-studio: error: ...``) when nothing was written: a bad model, fibre-type database or
CSV, an unknown muscle, an existing output without ``--force``, or no ``opensim`` package.
"""

from __future__ import annotations

import argparse
import math
import sys

__all__ = ["add_parser", "run"]

_DESCRIPTION = """\
Build a VM Studio muscle database from the muscles of an OpenSim model (Thelen2003Muscle,
Millard2012EquilibriumMuscle, DeGrooteFregly2016Muscle, ...). Needs the opensim package.

  L0        = optimal_fiber_length (x cos(pennation_angle_at_optimal) with --pennation cosine)
  L0T       = tendon_slack_length / X (X = --tendon-ratio; default: the tendon length, in L0T, at which
              the fibre-type database's FSE carries 1 % F0 - 0.952102 for the shipped databases)
  PCSA      = max_isometric_force / specific tension; mass = PCSA x L0 x 1.06 g/cm^3 (F0 = the force)
  path Lmax = maximal musculotendon length over the model's coordinate ranges (computed with OpenSim)
  composition from --composition, else 50/50 of the two highest-rank fibre types, 5 units each; Ur 0.8.
Every number's origin is written into the muscle's comments."""


def _tendon_ratio(text: str) -> float:
    from vm_studio.osim.mapping import TENDON_RATIO_RANGE

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text[:40]!r}") from None
    lo, hi = TENDON_RATIO_RANGE
    if not (math.isfinite(value) and lo <= value <= hi):
        raise argparse.ArgumentTypeError(
            f"expected slack length / L0T in [{lo:g}, {hi:g}], got {text[:40]!r}"
        )
    return value


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``import-osim`` subcommand to ``subparsers`` (from ``ArgumentParser.add_subparsers``)."""
    p = subparsers.add_parser(
        "import-osim",
        help="build a muscle database from an OpenSim model's muscles",
        description=_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("model", metavar="MODEL.osim", help="OpenSim model file")
    p.add_argument(
        "--fiber-types",
        required=True,
        metavar="FIBER_DB",
        help="fibre-type database (e.g. databases/human.yaml)",
    )
    p.add_argument("--output", "-o", required=True, metavar="MUSCLE_DB.yaml", help="muscle database to write")
    p.add_argument(
        "--muscle",
        action="append",
        dest="muscles",
        metavar="NAME",
        help="OpenSim muscle to import (repeat for several; default: every muscle of the model)",
    )
    p.add_argument(
        "--composition",
        metavar="CSV",
        help="fibre-type fractions: a CSV with the header muscle,type,fraction[,n_units]; muscles it does "
        "not name get the default composition",
    )
    p.add_argument(
        "--pennation",
        choices=("ignore", "cosine"),
        default="ignore",
        help="ignore (default): L0 = optimal_fiber_length; cosine: L0 = optimal_fiber_length x "
        "cos(pennation_angle_at_optimal)",
    )
    p.add_argument(
        "--tendon-ratio",
        type=_tendon_ratio,
        default=None,
        metavar="X",
        help="tendon_slack_length / L0T (0.5-1; 1 uses the slack length as L0T). Default: the tendon "
        "length at which FSE carries 1 %% F0 (0.952102 with the shipped globals)",
    )
    p.add_argument("--force", action="store_true", help="replace MUSCLE_DB.yaml if it exists")
    p.set_defaults(run=run)
    return p


def run(args: argparse.Namespace, out=None) -> int:
    """``vm-studio import-osim``. Raises ValueError / OSError for the ``vm-studio: error:`` line."""
    from vm_studio.osim.mapping import ImportOptions
    from vm_studio.osim.model_import import check_output, import_muscle_db, save_imported, summary_rows

    out = out or sys.stdout
    options = ImportOptions(pennation=args.pennation, tendon_ratio=args.tendon_ratio)
    check_output(args.output, overwrite=args.force)  # before the import's OpenSim work
    result = import_muscle_db(args.model, args.fiber_types, options, args.muscles, args.composition)
    path = save_imported(result, args.output, overwrite=args.force)
    print(
        f"{path}: {len(result.db.muscles)} muscle(s) of {result.model.path.name}, fibre types "
        f"{result.db.fiber_db_path}",
        file=out,
    )
    header = ("muscle", "L0 cm", "L0T cm", "mass g", "PCSA cm2", "F0 N", "path Lmax cm", "fasc. Lmax L0")
    rows = [
        (
            str(r["name"]),
            f"{r['l0_cm']:.4g}",
            f"{r['l0t_cm']:.4g}",
            f"{r['mass_g']:.4g}",
            f"{r['pcsa_cm2']:.4g}",
            f"{r['f0_n']:.5g}",
            f"{r['path_lmax_cm']:.4g}",
            f"{r['fascicle_lmax_l0']:.4g}",
        )
        for r in summary_rows(result)
    ]
    widths = [max(len(row[i]) for row in [header, *rows]) for i in range(len(header))]
    for row in [header, *rows]:
        cells = [
            cell.ljust(w) if i == 0 else cell.rjust(w)
            for i, (cell, w) in enumerate(zip(row, widths, strict=True))
        ]
        print("  ".join(cells), file=out)
    for note in result.notes:
        print(f"note: {note}", file=out)
    for issue in result.issues:
        print(f"{issue.severity}: {' '.join(issue.message.split())}", file=out)
    n_errors = sum(1 for i in result.issues if i.severity == "error")
    print(f"{path}: {n_errors} error(s), {len(result.issues) - n_errors} warning(s)", file=out)
    return 1 if n_errors else 0
