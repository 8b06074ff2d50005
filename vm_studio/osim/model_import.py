"""Build a VM Studio muscle database from the muscles of an OpenSim model (docs/opensim.md).

:func:`read_opensim_muscles` reads the properties every OpenSim ``Muscle`` has (``max_isometric_force``,
``optimal_fiber_length``, ``tendon_slack_length``, ``pennation_angle_at_optimal``: Thelen2003Muscle,
Millard2012EquilibriumMuscle, DeGrooteFregly2016Muscle and the other Muscle classes) and computes each
muscle's maximal musculotendon length with OpenSim (:mod:`vm_studio.osim.path_lmax`).
:func:`import_muscle_db` maps them to muscle rows (:mod:`vm_studio.osim.mapping`, spec 3.1, 3.2) linked
to a fibre-type database; :func:`save_imported` writes the file with
:func:`vm_studio.model.storage.save_muscle_db`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vm_studio.model import validation
from vm_studio.model.errors import VMFileError
from vm_studio.model.fibertypes import FiberTypeDatabase
from vm_studio.model.muscles import MuscleDatabase
from vm_studio.model.storage import load_fiber_db, save_muscle_db
from vm_studio.osim._opensim import load_model, muscle_names
from vm_studio.osim.composition_csv import read_composition_csv
from vm_studio.osim.mapping import ImportOptions, MappedMuscle, OpenSimMuscle, map_muscle, tendon_ratio
from vm_studio.osim.path_lmax import describe_coordinate_value, describe_range, path_lmax_of_muscles


@dataclass
class OpenSimModelInfo:
    """Identification of the imported model (for the database comments)."""

    path: Path
    name: str
    credits: str
    opensim_version: str


@dataclass
class ImportResult:
    """The imported database and what it was built from.

    Attributes
    ----------
    db : MuscleDatabase
        Linked to the fibre-type database (by its file path once saved).
    sources : list of OpenSimMuscle
        The OpenSim values of each muscle, in the database's row order.
    mapped : list of MappedMuscle
    model : OpenSimModelInfo
    issues : list of vm_studio.model.validation.Issue
        What ``vm-studio check`` reports for ``db`` (warnings such as a fascicle Lmax outside 1.0-1.6 L0
        point at the model's coordinate ranges or at the tendon ratio).
    notes : list of str
        Remarks for the user (muscles that got the default composition).
    """

    db: MuscleDatabase
    sources: list[OpenSimMuscle]
    mapped: list[MappedMuscle]
    model: OpenSimModelInfo
    issues: list[Any] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def _select(available: list[str], wanted: Sequence[str] | None, model_path: Path) -> list[str]:
    if not available:
        raise VMFileError(
            "the model has no muscles (no Muscle in its force set)",
            model_path,
            field="ForceSet",
            expected="an OpenSim model with muscles (Thelen2003Muscle, Millard2012EquilibriumMuscle, ...)",
        )
    if not wanted:
        return available
    chosen: list[str] = []
    for name in wanted:
        if name not in available:
            listed = ", ".join(available[:30]) + (", ..." if len(available) > 30 else "")
            raise VMFileError(
                f"no muscle {name!r} in the model", model_path, field="--muscle", expected=f"one of {listed}"
            )
        if name not in chosen:
            chosen.append(name)
    return chosen


def read_opensim_muscles(
    model_path: str | Path, names: Sequence[str] | None = None
) -> tuple[list[OpenSimMuscle], OpenSimModelInfo]:
    """The importer's view of the named muscles (all muscles if ``names`` is empty or None).

    Values are in SI units as in the file; ``path_lmax_m`` is the maximal musculotendon length over
    the coordinates each muscle crosses (:func:`vm_studio.osim.path_lmax.path_lmax_of_muscles`).

    Raises
    ------
    OpenSimUnavailableError
        Without the ``opensim`` package.
    VMFileError
        Not an OpenSim model, a model without muscles, or a name that is not one of its muscles.
    """
    osim, model, state = load_model(model_path)
    p = Path(model_path)
    chosen = _select(muscle_names(model), names, p)
    lmax = path_lmax_of_muscles(osim, model, state, chosen)
    muscles = model.getMuscles()
    out = []
    for name in chosen:
        m = muscles.get(name)
        found = lmax[name]
        if found.crossed:
            where = ", ".join(
                f"{c.name} = {describe_coordinate_value(c, found.pose[c.name])}" for c in found.crossed
            )
            ranges = ", ".join(describe_range(c) for c in found.crossed)
            text = (
                f"over {ranges} (maximum at {where}; computed with OpenSim {osim.__version__}: "
                f"{found.method}, {found.evaluations} poses)"
            )
        else:
            text = f"(the path crosses no free coordinate of the model; OpenSim {osim.__version__})"
        out.append(
            OpenSimMuscle(
                name=name,
                class_name=m.getConcreteClassName(),
                max_isometric_force_n=float(m.getMaxIsometricForce()),
                optimal_fiber_length_m=float(m.getOptimalFiberLength()),
                tendon_slack_length_m=float(m.getTendonSlackLength()),
                pennation_angle_at_optimal_rad=float(m.getPennationAngleAtOptimalFiberLength()),
                path_lmax_m=found.length_m,
                path_lmax_text=text,
            )
        )
    credits = ""
    try:
        credits = str(model.get_credits())
    except Exception:  # an OpenSim without the credits accessor
        credits = ""
    info = OpenSimModelInfo(p, model.getName(), " ".join(credits.split()), str(osim.__version__))
    return out, info


def _fiber_db(fiber_db: FiberTypeDatabase | str | Path) -> FiberTypeDatabase:
    db = fiber_db if isinstance(fiber_db, FiberTypeDatabase) else load_fiber_db(fiber_db)
    if db.path is None:
        raise ValueError("the fibre-type database needs a file path (the muscle database links it by path)")
    validation.require_valid(db, str(db.path))
    return db


def _database_comments(info: OpenSimModelInfo, fiber_db: FiberTypeDatabase, options: ImportOptions) -> str:
    ratio = tendon_ratio(fiber_db, options)
    st = float(fiber_db.globals["specific_tension_n_per_cm2"])
    lines = [
        f"Imported from the OpenSim model {info.name!r} ({info.path.name}) with vm-studio import-osim "
        f"(OpenSim {info.opensim_version}).",
    ]
    if info.credits:
        lines.append(f"Model credits: {info.credits}")
    lines += [
        "",
        "Mapping (docs/opensim.md; each muscle's comment gives its numbers):",
        "- l0_cm = optimal_fiber_length"
        + (
            " x cos(pennation_angle_at_optimal) (--pennation cosine)."
            if options.pennation == "cosine"
            else " (pennation not applied: Virtual Muscle has none)."
        ),
        f"- l0t_cm = tendon_slack_length / {ratio:.6f} (slack length in units of L0T"
        + (
            f": the tendon length at which FSE carries {options.slack_force_f0:g} F0)."
            if options.tendon_ratio is None
            else ", given with --tendon-ratio)."
        ),
        f"- mass_g = (max_isometric_force / {st:g} N/cm^2) x l0_cm x 1.06 g/cm^3, so PCSA = F / specific "
        "tension and F0 = max_isometric_force.",
        "- path_lmax_cm = maximal musculotendon length over the model's coordinate ranges, computed with "
        "OpenSim (Muscle.getLength after realizing Position).",
        f"- ur = {options.ur:g}; composition from the CSV or 50/50 of the two highest-rank fibre types, "
        f"default apportioning.",
    ]
    return "\n".join(lines) + "\n"


def import_muscle_db(
    model_path: str | Path,
    fiber_db: FiberTypeDatabase | str | Path,
    options: ImportOptions | None = None,
    muscles: Sequence[str] | None = None,
    composition_csv: str | Path | None = None,
) -> ImportResult:
    """Muscle database of the OpenSim model's muscles (mapping in :mod:`vm_studio.osim.mapping`).

    Parameters
    ----------
    model_path : str or Path
        OpenSim model (.osim).
    fiber_db : FiberTypeDatabase or path
        Fibre-type database with a file path (specific tension, tendon globals, fibre types).
    options : ImportOptions, optional
    muscles : sequence of str, optional
        OpenSim muscle names to import, in this order (default: every muscle, model order).
    composition_csv : path, optional
        Compositions (:mod:`vm_studio.osim.composition_csv`); muscles it does not name get the default.

    Raises
    ------
    OpenSimUnavailableError, VMFileError, ValueError
        Naming the file and field: a bad model, fibre-type database or CSV; an unknown muscle; a CSV
        naming a muscle that is not imported; a muscle property that cannot be mapped.
    """
    options = options or ImportOptions()
    ftdb = _fiber_db(fiber_db)
    compositions = {} if composition_csv is None else read_composition_csv(composition_csv, ftdb)
    sources, info = read_opensim_muscles(model_path, muscles)
    names = [s.name for s in sources]
    for name, comp in compositions.items():
        if name not in names:
            raise VMFileError(
                f"muscle {name!r} is not among the imported muscles",
                composition_csv,
                comp.lines[0],
                "muscle",
                f"one of {', '.join(names[:30])}",
            )
    mapped: list[MappedMuscle] = []
    defaulted = []
    for source in sources:
        comp = compositions.get(source.name)
        if comp is None:
            defaulted.append(source.name)
        mapped.append(
            map_muscle(
                source,
                ftdb,
                options,
                info.path.name,
                None if comp is None else comp.entries,
                "" if comp is None else comp.origin(Path(composition_csv)),  # type: ignore[arg-type]
            )
        )
    db = MuscleDatabase(
        ftdb,
        Path(ftdb.path).name if ftdb.path is not None else "",
        [m.muscle for m in mapped],
        _database_comments(info, ftdb, options),
    )
    notes = []
    if composition_csv is not None and defaulted:
        notes.append(
            f"not in {Path(composition_csv).name}, given the default composition: {', '.join(defaulted)}"
        )
    issues = validation.validate_fiber_db(ftdb) + validation.validate_muscle_db(db)
    return ImportResult(db, sources, mapped, info, issues, notes)


def check_output(output: str | Path, overwrite: bool = False) -> Path:
    """``output`` as a Path after checking that it can be written: its folder exists, and it does not
    exist unless ``overwrite`` (an existing database is never replaced by accident).

    Raises
    ------
    FileExistsError, FileNotFoundError, IsADirectoryError
        With a message naming the file or folder.
    """
    target = Path(output)
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(f"cannot write {target}: the folder {folder} does not exist")
    if target.is_dir():
        raise IsADirectoryError(f"cannot write {target}: it is a folder")
    if target.exists() and not overwrite:
        raise FileExistsError(f"{target} exists; use --force to replace it")
    return target


def save_imported(result: ImportResult, output: str | Path, overwrite: bool = False) -> Path:
    """Write ``result.db`` to ``output`` (atomically; the fibre-type database linked by a relative path).

    Raises
    ------
    FileExistsError, FileNotFoundError, IsADirectoryError
        See :func:`check_output`; nothing is written then.
    """
    return save_muscle_db(result.db, check_output(output, overwrite))


def summary_rows(result: ImportResult) -> list[dict[str, float | str]]:
    """One dict per muscle with the editor's columns (cm, g, cm², N, L0; spec 3.1, 3.2) for printing."""
    from vm_studio.model import derived

    rows: list[dict[str, float | str]] = []
    for m in result.db.muscles:
        rows.append(
            {
                "name": m.name,
                "mass_g": m.mass_g,
                "l0_cm": m.l0_cm,
                "l0t_cm": m.l0t_cm,
                "path_lmax_cm": m.path_lmax_cm,
                **derived.derived_values(m, result.db.fiber_db),
            }
        )
    return rows
