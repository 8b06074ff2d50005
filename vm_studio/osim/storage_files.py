"""OpenSim Storage files (.sto, .mot) written without OpenSim (docs/opensim.md "OpenSim out").

Layout (OpenSim's version-1 Storage, read by ``opensim.Storage`` and ``opensim.TimeSeriesTable``)::

    VM Studio simulation
    version=1
    nRows=3
    nColumns=3
    inDegrees=no
    units=time: s; force_N: N; activation: 1
    endheader
    time<TAB>force_N<TAB>activation
    0.0<TAB>0.0<TAB>0.1
    ...

``nColumns`` counts the time column. Values are written with Python's ``repr`` (shortest text that reads
back to the same double). The ``units`` line names each column's unit; by default the unit is taken
from the VM Studio name suffix (``force_N`` -> N, ``path_length_m`` -> m, ``fascicle_length_L0`` -> L0,
``fascicle_velocity_L0_per_s`` -> L0/s, ``activation`` -> 1), as in VM Studio's CSV header (decisions
item 7). Files are written under a temporary name and renamed when complete.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from vm_studio.core.signals import CSV_COLUMNS, CSV_HEADER, table_chunks, write_chunks

#: Unit of a column from the end of its name (longest suffix first); VM Studio names carry their unit.
UNIT_SUFFIXES = (
    ("_L0_per_s", "L0/s"),
    ("_m_per_s", "m/s"),
    ("_F0", "F0"),
    ("_L0", "L0"),
    ("_pps", "pps"),
    ("_deg", "deg"),
    ("_rad", "rad"),
    ("_cm", "cm"),
    ("_N", "N"),
    ("_m", "m"),
    ("_s", "s"),
    ("_g", "g"),
)
NAMED_UNITS = {"activation": "1", "time": "s"}
ROWS_PER_CHUNK = 100_000


def unit_of(name: str) -> str:
    """The unit of a column named the VM Studio way (``force_N`` -> ``N``); ``unspecified`` otherwise."""
    if name in NAMED_UNITS:
        return NAMED_UNITS[name]
    for suffix, unit in UNIT_SUFFIXES:
        if name.endswith(suffix) and len(name) > len(suffix):
            return unit
    return "unspecified"


def _check_label(label: str, what: str) -> None:
    if not isinstance(label, str) or not label:
        raise ValueError(f"{what} must be a non-empty text, got {label!r}")
    if any(c.isspace() or not c.isprintable() for c in label) or ";" in label:
        raise ValueError(f"{what} {label!r} must not contain spaces, tabs, line breaks or ';'")


def write_sto(
    path: str | Path,
    columns: Mapping[str, object],
    time: object,
    *,
    name: str = "VM Studio",
    in_degrees: bool = False,
    units: Mapping[str, str] | None = None,
) -> Path:
    """Write an OpenSim Storage file (.sto or .mot) with a ``time`` column and ``columns``.

    Parameters
    ----------
    path : str or Path
    columns : mapping of str to array_like
        Column name -> 1-D values (one per time), in output order. Names must not contain whitespace
        or ';', nor be ``time``.
    time : array_like
        Strictly increasing, finite times in s (OpenSim's independent column).
    name : str
        First header line (the Storage's name); one line.
    in_degrees : bool
        The ``inDegrees`` header: True when rotational coordinates are in degrees (motions).
    units : mapping of str to str, optional
        Unit per column; missing columns get :func:`unit_of` of their name.

    Returns
    -------
    Path

    Raises
    ------
    ValueError
        Naming the column (and row) for a bad name, a length other than that of ``time``, a non-finite
        value or times that do not increase.
    OSError
        If the file cannot be written (an existing file is then left untouched).
    """
    t = np.asarray(time, dtype=np.float64)
    if t.ndim != 1 or t.size == 0:
        raise ValueError(f"time must be a non-empty 1-D array, got shape {t.shape}")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise ValueError(f"time has a non-finite value at row {int(bad[0])}")
    if t.size > 1 and not np.all(np.diff(t) > 0.0):
        k = int(np.flatnonzero(np.diff(t) <= 0.0)[0])
        raise ValueError(
            f"time must increase strictly (OpenSim's rule): row {k + 1} at {float(t[k + 1])!r} s "
            f"follows {float(t[k])!r} s"
        )
    if "\n" in name or "\r" in name or not name.strip():
        raise ValueError(f"name must be one non-empty line, got {name!r}")
    data: list[tuple[str, np.ndarray]] = []
    for label, values in columns.items():
        _check_label(label, "column name")
        if label == "time":
            raise ValueError("'time' is the time column; give the times with the time argument")
        v = np.asarray(values, dtype=np.float64)
        if v.shape != t.shape:
            raise ValueError(f"column {label!r} has shape {v.shape}, time has {t.shape}")
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            k = int(bad[0])
            raise ValueError(
                f"column {label!r} has a non-finite value ({float(v[k])!r}) at row {k}, "
                f"time {float(t[k])!r} s"
            )
        data.append((label, v))
    unit_map = dict(units or {})
    unit_text = "; ".join(f"{label}: {unit_map.get(label, unit_of(label))}" for label in ["time", *columns])
    header = (
        f"{name.strip()}\nversion=1\nnRows={t.size}\nnColumns={len(data) + 1}\n"
        f"inDegrees={'yes' if in_degrees else 'no'}\nunits={unit_text}\nendheader\n"
        + "\t".join(["time", *(label for label, _ in data)])
        + "\n"
    )
    table = [t, *(v for _, v in data)]
    target = Path(path)
    write_chunks(table_chunks(header, table, "\t", ROWS_PER_CHUNK), str(target))
    return target


def write_simulation_sto(path: str | Path, result: object, name: str = "VM Studio simulation") -> Path:
    """Write a core ``SimulationResult`` (``vm-studio simulate``) as a .sto file.

    Columns as in the CSV (``activation``, ``path_length_m``, ``force_N``, ``force_F0``,
    ``fascicle_length_L0``, ``fascicle_velocity_L0_per_s``), with ``time`` for ``time_s`` (s).
    """
    columns = {
        header: np.asarray(getattr(result, attr), dtype=np.float64)
        for attr, header in zip(CSV_COLUMNS, CSV_HEADER, strict=True)
        if attr != "time_s"
    }
    return write_sto(path, columns, np.asarray(result.time_s, dtype=np.float64), name=name)  # type: ignore[attr-defined]


def write_mot(
    path: str | Path,
    time: object,
    coordinates: Mapping[str, object],
    *,
    in_degrees: bool = True,
    name: str = "VM Studio motion",
    units: Mapping[str, str] | None = None,
) -> Path:
    """Write a motion (.mot): coordinate values per time, rotational ones in degrees when ``in_degrees``.

    ``units`` defaults to ``deg`` (``rad`` when not ``in_degrees``) for every coordinate; give ``m``
    for translational coordinates.
    """
    default = "deg" if in_degrees else "rad"
    unit_map = {label: default for label in coordinates}
    unit_map.update(units or {})
    return write_sto(path, coordinates, time, name=name, in_degrees=in_degrees, units=unit_map)
