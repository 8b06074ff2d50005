"""Musculotendon path length along an OpenSim motion (.mot), computed with OpenSim (docs/opensim.md).

For each frame of the motion the model's coordinates are set from the motion's columns (rotational
coordinates converted from degrees when the header says ``inDegrees=yes``), the state is realized to
Position and ``Muscle.getLength(state)`` gives the path length in m: the path input of the VM block
(spec 5.1, SI ports of decisions item 7).

Column matching: a motion column belongs to a coordinate when its label is the coordinate's name
(``r_elbow_flex``), its path (``/jointset/r_elbow/r_elbow_flex``) or its value output
(``/jointset/r_elbow/r_elbow_flex/value``). Other columns (speeds, markers...) are ignored. Coordinates
without a column stay at their default value; if the muscle crosses one of them a warning says so.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from vm_studio.model.errors import VMFileError
from vm_studio.model.muscles import Muscle
from vm_studio.osim._opensim import (
    _opensim_message,
    check_regular_file,
    coordinate_kind,
    load_model,
    muscle_names,
)

MOTION_WHAT = "an OpenSim motion (.mot/.sto: header, endheader, a time column and coordinate columns)"
OPENSIM_MUSCLE_MARKER = re.compile(r"OpenSim muscle:\s*([^\s(]+)")
"""How a muscle row names its OpenSim muscle in its comments (written by the importer)."""


def _read_table(osim: Any, motion_path: Path) -> Any:
    try:
        return osim.TimeSeriesTable(str(motion_path))
    except Exception as exc:  # OpenSim raises RuntimeError with the reader's message
        raise VMFileError(
            f"OpenSim cannot read this motion: {_opensim_message(exc)}", motion_path, expected=MOTION_WHAT
        ) from None


def _in_degrees(table: Any, motion_path: Path, in_degrees: bool | None) -> bool:
    keys = list(table.getTableMetaDataKeys())
    stated = table.getTableMetaDataAsString("inDegrees").strip().lower() if "inDegrees" in keys else None
    if in_degrees is not None:
        return bool(in_degrees)
    if stated in ("yes", "true"):
        return True
    if stated in ("no", "false"):
        return False
    if stated is None:
        raise VMFileError(
            "the header has no inDegrees line, so the unit of the rotational coordinates is unknown",
            motion_path,
            field="inDegrees",
            expected="a header line inDegrees=yes (degrees) or inDegrees=no (radians)",
        )
    raise VMFileError(
        f"inDegrees is {stated!r}", motion_path, field="inDegrees", expected="inDegrees=yes or inDegrees=no"
    )


def _coordinate_columns(model: Any, labels: Sequence[str]) -> dict[str, tuple[Any, str]]:
    """Coordinate name -> (Coordinate, motion label) for each coordinate the motion gives."""
    out: dict[str, tuple[Any, str]] = {}
    coordinates = model.getCoordinateSet()
    for i in range(coordinates.getSize()):
        c = coordinates.get(i)
        path = c.getAbsolutePathString()
        for label in (c.getName(), path, path + "/value"):
            if label in labels:
                out[c.getName()] = (c, label)
                break
    return out


def path_length_from_motion(
    model_path: str | Path,
    motion_path: str | Path,
    muscle_name: str,
    in_degrees: bool | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Musculotendon length of one OpenSim muscle at each frame of a motion.

    Parameters
    ----------
    model_path : str or Path
        OpenSim model (.osim).
    motion_path : str or Path
        Motion (.mot or .sto) with a time column (s) and coordinate columns.
    muscle_name : str
        Name of the muscle in the OpenSim model.
    in_degrees : bool, optional
        Overrides the file's ``inDegrees`` header; needed when the header has none.

    Returns
    -------
    times_s, path_length_m : numpy.ndarray
        The motion's times (s, strictly increasing) and the path lengths (m) there.

    Raises
    ------
    OpenSimUnavailableError
        Without the ``opensim`` package.
    VMFileError
        A bad model or motion file, a motion without ``inDegrees`` (and no override), a motion with no
        column of the model's coordinates, a non-finite value, or an unknown muscle.

    Warns
    -----
    UserWarning
        When the muscle crosses a coordinate that the motion does not give (held at its default value).
    """
    osim, model, state = load_model(model_path)
    return _path_lengths(osim, model, state, Path(model_path), motion_path, muscle_name, in_degrees)


def _path_lengths(
    osim: Any,
    model: Any,
    state: Any,
    mpath: Path,
    motion_path: str | Path,
    muscle_name: str,
    in_degrees: bool | None,
) -> tuple[np.ndarray, np.ndarray]:
    names = muscle_names(model)
    if muscle_name not in names:
        raise VMFileError(
            f"no muscle {muscle_name!r} in the model",
            mpath,
            field="muscle",
            expected=f"one of {', '.join(names[:30]) or '(the model has no muscles)'}",
        )
    muscle = model.getMuscles().get(muscle_name)
    motion = check_regular_file(motion_path, MOTION_WHAT)
    table = _read_table(osim, motion)
    degrees = _in_degrees(table, motion, in_degrees)
    labels = list(table.getColumnLabels())
    matched = _coordinate_columns(model, labels)
    if not matched:
        coordinate_set = model.getCoordinateSet()
        model_coordinates = [coordinate_set.get(i).getName() for i in range(coordinate_set.getSize())]
        raise VMFileError(
            f"no column names a coordinate of {mpath.name} (columns: {', '.join(labels[:20]) or 'none'})",
            motion,
            field="column labels",
            expected=f"columns named after the coordinates: {', '.join(model_coordinates[:30])}",
        )
    times = np.asarray(table.getIndependentColumn(), dtype=np.float64)
    columns = []
    for coordinate, label in matched.values():
        values = np.asarray(table.getDependentColumn(label).to_numpy(), dtype=np.float64)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            k = int(bad[0])
            raise VMFileError(
                f"column {label!r} has a non-finite value at time {times[k]:g} s",
                motion,
                field=label,
                expected="finite coordinate values",
            )
        if degrees and coordinate_kind(osim, coordinate) == "rotational":
            values = np.radians(values)
        columns.append((coordinate, values))
    _warn_missing(osim, model, state, muscle, matched, motion)
    assemble = model.getConstraintSet().getSize() > 0
    lengths = np.empty(times.shape)
    for k in range(times.size):
        for coordinate, values in columns:
            coordinate.setValue(state, float(values[k]), False)
        if assemble:
            model.assemble(state)
        model.realizePosition(state)
        lengths[k] = muscle.getLength(state)
    return times, lengths


def _warn_missing(osim: Any, model: Any, state: Any, muscle: Any, matched: dict, motion: Path) -> None:
    """Warn when the muscle's length depends on a free coordinate the motion does not give."""
    from vm_studio.osim.path_lmax import CROSSING_TOL_M, _Poser, crossed_coordinates, free_coordinates

    missing = [c for c in free_coordinates(model, state, osim) if c.name not in matched]
    if not missing:
        return
    crossed = crossed_coordinates(_Poser(model, state, missing), missing, [muscle])[0]
    if crossed:
        warnings.warn(
            f"{motion.name} does not give {', '.join(c.name for c in crossed)}, which change the length of "
            f"{muscle.getName()} by more than {CROSSING_TOL_M * 1e6:g} um; they are held at their "
            "default values",
            UserWarning,
            stacklevel=4,
        )
    for c in missing:  # back to the default pose
        model.getCoordinateSet().get(c.name).setValue(state, c.default, False)


def opensim_muscle_name(muscle: Muscle, model_muscles: Sequence[str]) -> str:
    """The OpenSim muscle that a VM Studio muscle row stands for.

    The row's name when the model has a muscle of that name; otherwise the name after
    ``OpenSim muscle:`` in the row's comments (written by the importer, e.g. ``OpenSim muscle: BIClong``).

    Raises
    ------
    ValueError
        If neither names a muscle of the model (the message lists the model's muscles).
    """
    if muscle.name in model_muscles:
        return str(muscle.name)
    found = OPENSIM_MUSCLE_MARKER.search(muscle.comments)
    if found and found.group(1).rstrip(".,;") in model_muscles:
        return found.group(1).rstrip(".,;")
    listed = ", ".join(model_muscles[:30]) or "(none)"
    raise ValueError(
        f"muscle {muscle.name!r} is not a muscle of the OpenSim model and its comments name none "
        f"('OpenSim muscle: NAME'); the model's muscles: {listed}"
    )


def path_length_input(
    model_path: str | Path, motion_path: str | Path, muscle: Muscle, in_degrees: bool | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Path-length input of ``vm-studio simulate --osim MODEL --motion MOTION`` for a VM muscle row.

    Finds the OpenSim muscle with :func:`opensim_muscle_name` and returns (times_s, path_length_m) with
    the times shifted so that the motion's first frame is t = 0 (the simulation's start), ready for
    :func:`vm_studio.core.signals.linear` (linear between frames, constant beyond the ends).
    """
    osim, model, state = load_model(model_path)
    name = opensim_muscle_name(muscle, muscle_names(model))
    times, lengths = _path_lengths(osim, model, state, Path(model_path), motion_path, name, in_degrees)
    return times - times[0], lengths
