"""Fit files: recordings and the parameters to estimate from them (format ``vm-studio-fit``, docs/fitting.md).

Read as safely as study files (:mod:`vm_studio.study.studyfile`: plain YAML, no aliases or tags, duplicate
keys refused, size limited); every problem is one :class:`~vm_studio.model.errors.VMFileError` naming the
file, the line, the field and what was expected. Paths inside the file (databases, CSV recordings) are
relative to the fit file's folder. A recording's CSV header carries the unit of every column
(``time_s``, ``force_f0``, ...): a column without a unit is refused with its name.
"""

from __future__ import annotations

import csv
import hashlib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vm_studio.core.ranges import (
    DT_RANGE_S,
    FIBER_TEST_FREQUENCY_F05,
    FIBER_TEST_LENGTH_L0,
    FIBER_TEST_LMAX_L0,
)
from vm_studio.core.signals import MAX_SPEC_BYTES, SCHEMES
from vm_studio.model import derived, schema, storage
from vm_studio.model.fibertypes import FiberTypeDatabase
from vm_studio.model.muscles import MuscleDatabase
from vm_studio.study import yamlfile
from vm_studio.study.parameters import VariedParameter
from vm_studio.study.studyfile import parameter_target
from vm_studio.study.yamlfile import Reader, kind_of

__all__ = [
    "FIT_FORMAT",
    "FIT_VERSION",
    "Experiment",
    "Fit",
    "FitParameter",
    "load_fit",
    "loads_fit",
    "read_recording",
]

FIT_FORMAT = "vm-studio-fit"
FIT_VERSION = 1
MAX_RECORDING_ROWS = 2_000_000
"""A recording with more rows than this is refused (decimate it first)."""

#: Column name -> (quantity, factor to the model's unit). Units are part of every name.
COLUMN_UNITS: dict[str, tuple[str, float]] = {
    "time_s": ("time_s", 1.0),
    "time_ms": ("time_s", 1e-3),
    "frequency_f05": ("frequency_f05", 1.0),
    "length_l0": ("length_l0", 1.0),
    "force_f0": ("force_f0", 1.0),
    "activation": ("activation", 1.0),
    "stimulus_pps": ("stimulus_pps", 1.0),
    "path_length_m": ("path_length_m", 1.0),
    "path_length_cm": ("path_length_m", 1e-2),
    "path_length_mm": ("path_length_m", 1e-3),
    "force_n": ("force_n", 1.0),
    "weight": ("weight", 1.0),
}
#: Columns each kind of experiment needs, and those it may have.
REQUIRED = {
    "fiber": ("time_s", "frequency_f05", "length_l0", "force_f0"),
    "muscle": ("time_s", "path_length_m", "force_n"),
}
OPTIONAL = {"fiber": ("weight",), "muscle": ("activation", "stimulus_pps", "weight")}
#: Bare names that are a quantity without its unit.
_NO_UNIT = {
    "time": "time_s or time_ms",
    "t": "time_s or time_ms",
    "frequency": "frequency_f05 (units of f0.5)",
    "f_env": "frequency_f05 (units of f0.5)",
    "length": "length_l0 (fascicle length in L0) or path_length_m",
    "path_length": "path_length_m, path_length_cm or path_length_mm",
    "force": "force_f0 (isolated fibre) or force_n (whole muscle)",
    "stimulus": "stimulus_pps",
}
#: Parameter heads a fit can estimate (recruitment mode and input shapes cannot be fitted).
FIT_HEADS = ("fiber_type", "globals", "muscle", "composition", "scaled")
#: Keys of ``scaled.<type>.<key>``: values set with the auto-scaling rules of spec 2.2 and 2.3.
SCALED_KEYS = ("v_half_l0_per_s", "f_half_pps")
DEFAULT_FIBER_DT_S = 1e-4
DEFAULT_MUSCLE_DT_S = 1e-3
DEFAULT_MAX_EVALUATIONS = 200


@dataclass(frozen=True)
class FitParameter:
    """One estimated parameter: its name, bounds and start.

    ``varied`` applies a value to a database exactly as a study does; it is None for the parameters
    that move others with them, named by ``tied``: ``("pcsa",)`` for ``muscle.pcsa_cm2`` (sets the mass
    to PCSA · 1.06 g/cm³ · L0, spec 3.2), ``("scaled", type, key)`` for ``scaled.<type>.v_half_l0_per_s``
    (V0.5 with the FV and energy scaling of spec 2.2) and ``scaled.<type>.f_half_pps`` (f0.5 with the
    time constants Tf1..Tf4, spec 2.3)."""

    name: str
    lower: float
    upper: float
    start: float
    varied: VariedParameter | None
    unit: str = ""
    tied: tuple[str, ...] = ()


@dataclass(frozen=True)
class Experiment:
    """One recording and the protocol it was made with.

    ``kind`` is ``fiber`` (isolated-fibre protocol of ``target``, a fibre type; force in F0) or ``muscle``
    (the whole muscle ``target``; force in N). ``columns`` holds every column in the model's units
    (``time_s``, ``frequency_f05``, ``length_l0``, ``force_f0`` / ``activation``, ``stimulus_pps``,
    ``path_length_m``, ``force_n``, ``weight``); ``used`` marks the samples inside the time window with a
    positive weight, the ones that enter the residuals."""

    name: str
    kind: str
    target: str
    data_path: Path
    data_sha256: str
    columns: dict[str, np.ndarray]
    used: np.ndarray
    dt_s: float
    lmax_l0: float = 1.3
    scheme: str = "auto"
    time_window_s: tuple[float, float] | None = None

    @property
    def force(self) -> np.ndarray:
        return self.columns["force_f0" if self.kind == "fiber" else "force_n"]

    @property
    def weights(self) -> np.ndarray:
        return self.columns.get("weight", np.ones_like(self.columns["time_s"]))

    @property
    def force_unit(self) -> str:
        return "F0" if self.kind == "fiber" else "N"


@dataclass
class Fit:
    """A loaded fit file (docs/fitting.md lists every key)."""

    path: Path | None
    sha256: str
    fiber_db_path: Path | None
    muscle_db_path: Path | None
    fiber_db: FiberTypeDatabase
    muscle_db: MuscleDatabase | None
    experiments: tuple[Experiment, ...]
    parameters: tuple[FitParameter, ...]
    max_evaluations: int = DEFAULT_MAX_EVALUATIONS
    starts: int = 1
    seed: int = 0
    comments: str = ""
    force_scale: dict[str, float] = field(default_factory=dict)

    @property
    def muscles(self) -> tuple[str, ...]:
        """The muscles of the whole-muscle experiments, in order of first use."""
        return tuple(dict.fromkeys(e.target for e in self.experiments if e.kind == "muscle"))

    @property
    def n_residuals(self) -> int:
        return int(sum(int(e.used.sum()) for e in self.experiments))


def force_scales(
    experiments, fiber_db: FiberTypeDatabase, muscle_db: MuscleDatabase | None
) -> dict[str, float]:
    """Experiment name -> the force that is 1 in the residuals: F0 (N) of the muscle of a whole-muscle
    experiment, 1 for an isolated-fibre one (its force is in F0 already)."""
    scale = {}
    for e in experiments:
        if e.kind == "muscle":
            assert muscle_db is not None
            scale[e.name] = derived.f0_n(muscle_db.muscle(e.target), fiber_db)
        else:
            scale[e.name] = 1.0
    return scale


# ================================================================================ recordings
def read_recording(path: Path, kind: str, where: str) -> tuple[dict[str, np.ndarray], str]:
    """Read a recording CSV of an experiment of ``kind``; returns (columns in model units, sha256).

    Raises ValueError with one line naming the file (and the column or line) for any problem."""
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise ValueError(f"{where}: cannot read {path}: {exc.strerror or exc}") from None
    if size > MAX_SPEC_BYTES:
        raise ValueError(
            f"{where}: {path} is {size / 2**20:.0f} MiB, over the {MAX_SPEC_BYTES // 2**20} MiB limit"
        )
    try:
        data = path.read_bytes()
        text = data.decode("utf-8-sig")
    except OSError as exc:
        raise ValueError(f"{where}: cannot read {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise ValueError(f"{where}: {path} is not UTF-8 text (byte {exc.start})") from None
    try:
        rows = [row for row in csv.reader(text.splitlines()) if row and any(c.strip() for c in row)]
    except csv.Error as exc:
        raise ValueError(f"{where}: {path} is not a readable CSV file ({exc})") from None
    if not rows:
        raise ValueError(
            f"{where}: {path} is empty; expected a header line such as {','.join(REQUIRED[kind])}"
        )
    header = [c.strip() for c in rows[0]]
    allowed = REQUIRED[kind] + OPTIONAL[kind]
    quantities: list[tuple[str, float]] = []
    for name in header:
        low = name.lower()
        if low in _NO_UNIT:
            raise ValueError(
                f"{where}: {path}: column {schema.excerpt(name)} has no unit in its name; "
                f"expected {_NO_UNIT[low]}"
            )
        if low not in COLUMN_UNITS:
            raise ValueError(
                f"{where}: {path}: unknown column {schema.excerpt(name)} (every column's name ends with its "
                f"unit); expected columns of a {kind} experiment: {', '.join(allowed)}"
            )
        quantity, factor = COLUMN_UNITS[low]
        if quantity not in allowed:
            raise ValueError(
                f"{where}: {path}: column {schema.excerpt(name)} does not belong to a {kind} experiment; "
                f"expected {', '.join(allowed)}"
            )
        if any(q == quantity for q, _ in quantities):
            raise ValueError(f"{where}: {path}: {quantity} is given twice (column {schema.excerpt(name)})")
        quantities.append((quantity, factor))
    present = [q for q, _ in quantities]
    missing = [q for q in REQUIRED[kind] if q not in present]
    if kind == "muscle" and "activation" not in present and "stimulus_pps" not in present:
        missing.append("activation or stimulus_pps")
    if missing:
        raise ValueError(
            f"{where}: {path}: missing column(s) {', '.join(missing)} (header: {','.join(header)})"
        )
    if len(rows) - 1 > MAX_RECORDING_ROWS:
        raise ValueError(f"{where}: {path} has {len(rows) - 1} rows, more than {MAX_RECORDING_ROWS}")
    values = np.empty((len(rows) - 1, len(header)))
    for i, row in enumerate(rows[1:]):
        if len(row) != len(header):
            raise ValueError(f"{where}: {path} line {i + 2}: {len(row)} values, the header has {len(header)}")
        try:
            values[i] = [float(c) for c in row]
        except ValueError:
            raise ValueError(
                f"{where}: {path} line {i + 2}: expected numbers, got {schema.excerpt(','.join(row))}"
            ) from None
    if values.shape[0] < 2:
        raise ValueError(f"{where}: {path} needs at least 2 data rows")
    bad = np.argwhere(~np.isfinite(values))
    if bad.size:
        i, j = bad[0]
        raise ValueError(f"{where}: {path} line {i + 2}: column {header[j]} is not a finite number")
    columns = {q: values[:, j] * f for j, (q, f) in enumerate(quantities)}
    t = columns["time_s"]
    if np.any(np.diff(t) <= 0.0):
        k = int(np.flatnonzero(np.diff(t) <= 0.0)[0])
        raise ValueError(f"{where}: {path} line {k + 3}: time must be strictly increasing")
    _check_range(columns, "frequency_f05", *FIBER_TEST_FREQUENCY_F05, "units of f0.5", path, where)
    _check_range(columns, "length_l0", *FIBER_TEST_LENGTH_L0, "L0", path, where)
    _check_range(columns, "activation", 0.0, 1.0, "(a fraction, not a percentage)", path, where)
    _check_range(columns, "stimulus_pps", 0.0, 1000.0, "pulses/s", path, where)
    _check_range(columns, "weight", 0.0, math.inf, "", path, where)
    if "path_length_m" in columns and np.any(columns["path_length_m"] <= 0.0):
        k = int(np.flatnonzero(columns["path_length_m"] <= 0.0)[0])
        raise ValueError(f"{where}: {path} line {k + 2}: path_length_m must be > 0 (metres)")
    return columns, hashlib.sha256(data).hexdigest()


def _check_range(columns, name, low, high, unit, path, where) -> None:
    if name not in columns:
        return
    v = columns[name]
    bad = np.flatnonzero((v < low) | (v > high))
    if bad.size:
        k = int(bad[0])
        raise ValueError(
            f"{where}: {path} line {k + 2}: {name} is {v[k]:.6g}, outside [{low:g}, {high:g}] {unit}".rstrip()
        )


# ================================================================================ the document
_TOP_KEYS = (
    "format",
    "version",
    "comments",
    "fiber_database",
    "muscle_database",
    "experiments",
    "parameters",
    "max_evaluations",
    "starts",
    "seed",
)
_EXPERIMENT_KEYS = ("name", "fiber_type", "muscle", "data", "dt_s", "lmax_l0", "scheme", "time_window_s")
_PARAMETER_KEYS = ("name", "lower", "upper", "start", "balance")


def load_fit(path: str | Path) -> Fit:
    """Load a fit file, the databases and the recordings it names.

    Raises
    ------
    VMFileError
        For any problem, naming the file, the line, the field and what was expected (a problem in a
        database or a recording names that file).
    """
    text, resolved, digest = yamlfile.read_text(path, "fit file")
    return loads_fit(text, resolved, digest)


def loads_fit(text: str, path: str | Path | None = None, sha256: str | None = None) -> Fit:
    """Parse the text of a fit file; ``path`` locates the files it names (default: the current folder)."""
    p = None if path is None else Path(path)
    digest = sha256 or hashlib.sha256(text.encode("utf-8")).hexdigest()
    yamlfile.check_text_size(text, p, "fit file")
    return _fit_from_mapping(yamlfile.parse_yaml(text, p, FIT_FORMAT, "fit file"), p, digest)


def _database_path(r: Reader, d: Mapping, key: str, base: Path, what: str) -> Path | None:
    if key not in d:
        return None
    rel = r.text(d, key, key)
    resolved = (base / rel).resolve()
    if not resolved.is_file():
        raise r.error(
            f"the {what} {schema.excerpt(rel)} was not found (looked for {resolved})",
            d,
            key,
            key,
            f"the path of a {what} file, relative to the fit file",
        )
    return resolved


def _fit_from_mapping(data: Any, path: Path | None, digest: str) -> Fit:
    r = Reader(path)
    d = yamlfile.document(r, data, FIT_FORMAT, FIT_VERSION, "fit file", _TOP_KEYS)
    base = path.parent if path is not None else Path.cwd()
    comments = r.text(d, "comments", "comments", "")
    fiber_path = _database_path(r, d, "fiber_database", base, "fibre-type database")
    muscle_path = _database_path(r, d, "muscle_database", base, "muscle database")
    if fiber_path is None and muscle_path is None:
        raise r.error(
            "no database: give fiber_database, muscle_database or both",
            d,
            None,
            "fiber_database",
            "the path of a fibre-type database (isolated-fibre experiments) and/or a muscle database",
        )
    fiber_db = storage.load_fiber_db(fiber_path) if fiber_path is not None else None
    muscle_db = storage.load_muscle_db(muscle_path, fiber_db) if muscle_path is not None else None
    if fiber_db is None:
        assert muscle_db is not None
        fiber_db = muscle_db.fiber_db
    experiments = _experiments(r, d, base, fiber_db, muscle_db)
    holder = muscle_db if muscle_db is not None else MuscleDatabase(fiber_db)
    parameters = _parameters(r, d, holder, experiments)
    max_evaluations = r.number(
        d, "max_evaluations", "max_evaluations", DEFAULT_MAX_EVALUATIONS, 1, 1_000_000, integer=True
    )
    starts = r.number(d, "starts", "starts", 1, 1, 10_000, integer=True)
    seed = r.number(d, "seed", "seed", 0, 0, 2**63 - 1, integer=True)
    n = sum(int(e.used.sum()) for e in experiments)
    if n <= len(parameters):
        raise r.error(
            f"the experiments give {n} samples for {len(parameters)} parameters",
            d,
            "experiments",
            "experiments",
            "more samples (inside the time windows, weight > 0) than parameters",
        )
    scale = force_scales(experiments, fiber_db, muscle_db)
    return Fit(
        path=path,
        sha256=digest,
        fiber_db_path=fiber_path if fiber_path is not None else None,
        muscle_db_path=muscle_path,
        fiber_db=fiber_db,
        muscle_db=muscle_db,
        experiments=tuple(experiments),
        parameters=parameters,
        max_evaluations=max_evaluations,
        starts=starts,
        seed=seed,
        comments=comments,
        force_scale=scale,
    )


def _experiments(r: Reader, d: Mapping, base: Path, fiber_db, muscle_db) -> list[Experiment]:
    entries = r.require(d, "experiments", "", "a list of experiments ('- data: ...')")
    if not isinstance(entries, list) or not entries:
        raise r.error(
            f"experiments must be a non-empty list, got {kind_of(entries)}",
            d,
            "experiments",
            "experiments",
            "a list of experiments, each with fiber_type or muscle, and data",
        )
    out: list[Experiment] = []
    for i, entry in enumerate(entries):
        where = f"experiments[{i}]"
        entry = r.mapping(entries, i, where)
        r.keys(entry, _EXPERIMENT_KEYS, where)
        name = r.text(entry, "name", f"{where}.name", f"experiment_{i + 1}")
        if not name.strip() or any(c in name for c in "/\\\0") or name.startswith("."):
            raise r.error(
                f"{where}.name is {schema.excerpt(name)}",
                entry,
                "name",
                f"{where}.name",
                "a name usable in a file name (no slashes, not starting with a dot)",
            )
        if any(e.name == name for e in out):
            raise r.error(
                f"experiment {name!r} is listed twice", entry, "name", f"{where}.name", "unique names"
            )
        has_type, has_muscle = "fiber_type" in entry, "muscle" in entry
        if has_type == has_muscle:
            raise r.error(
                "an experiment names either fiber_type (isolated fibre) or muscle (whole muscle)",
                entry,
                "muscle" if has_muscle else None,
                f"{where}.fiber_type",
                "exactly one of fiber_type and muscle",
            )
        if has_type:
            kind = "fiber"
            target = r.text(entry, "fiber_type", f"{where}.fiber_type")
            if target not in fiber_db.names():
                raise r.error(
                    f"no fibre type {schema.excerpt(target)} in the fibre-type database",
                    entry,
                    "fiber_type",
                    f"{where}.fiber_type",
                    "one of " + ", ".join(fiber_db.names()),
                )
            for key in ("scheme",):
                if key in entry:
                    raise r.error(
                        f"{key} applies to whole-muscle experiments",
                        entry,
                        key,
                        f"{where}.{key}",
                        "no " + key,
                    )
        else:
            kind = "muscle"
            target = r.text(entry, "muscle", f"{where}.muscle")
            if muscle_db is None:
                raise r.error(
                    "a whole-muscle experiment needs muscle_database",
                    entry,
                    "muscle",
                    f"{where}.muscle",
                    "muscle_database: <file> at the top of the fit file",
                )
            names = [m.name for m in muscle_db.muscles]
            if target not in names:
                raise r.error(
                    f"no muscle {schema.excerpt(target)} in the muscle database",
                    entry,
                    "muscle",
                    f"{where}.muscle",
                    "one of " + ", ".join(schema.excerpt(n) for n in names[:20]),
                )
            if "lmax_l0" in entry:
                raise r.error(
                    "lmax_l0 applies to isolated-fibre experiments (a muscle has its own)",
                    entry,
                    "lmax_l0",
                    f"{where}.lmax_l0",
                    "no lmax_l0",
                )
        default_dt = DEFAULT_FIBER_DT_S if kind == "fiber" else DEFAULT_MUSCLE_DT_S
        dt = r.number(entry, "dt_s", f"{where}.dt_s", default_dt, *DT_RANGE_S)
        lmax = r.number(entry, "lmax_l0", f"{where}.lmax_l0", 1.3, *FIBER_TEST_LMAX_L0)
        scheme = r.choice(entry, "scheme", f"{where}.scheme", SCHEMES, "auto")
        rel = r.text(entry, "data", f"{where}.data")
        data_path = (base / rel).resolve()
        if not data_path.is_file():
            raise r.error(
                f"the recording {schema.excerpt(rel)} was not found (looked for {data_path})",
                entry,
                "data",
                f"{where}.data",
                "the path of a CSV file, relative to the fit file",
            )
        try:
            columns, sha = read_recording(data_path, kind, f"{where}.data")
        except ValueError as exc:
            raise r.error(str(exc), entry, "data", f"{where}.data", _expected_header(kind)) from None
        t = columns["time_s"]
        window = None
        used = np.ones(t.shape, dtype=bool)
        if "time_window_s" in entry:
            raw = entry["time_window_s"]
            if not isinstance(raw, list) or len(raw) != 2:
                raise r.error(
                    f"{where}.time_window_s must be a list [start, end], got {kind_of(raw)}",
                    entry,
                    "time_window_s",
                    f"{where}.time_window_s",
                    "[start_s, end_s]",
                )
            lo = r.number(raw, 0, f"{where}.time_window_s[0]")
            hi = r.number(raw, 1, f"{where}.time_window_s[1]")
            if not lo < hi:
                raise r.error(
                    f"the time window [{lo:g}, {hi:g}] s is empty",
                    entry,
                    "time_window_s",
                    f"{where}.time_window_s",
                    "start < end",
                )
            window = (lo, hi)
            used &= (t >= lo) & (t <= hi)
        if "weight" in columns:
            used &= columns["weight"] > 0.0
        if not used.any():
            raise r.error(
                f"no sample of {rel} lies inside the time window with a positive weight",
                entry,
                "time_window_s" if window else "data",
                f"{where}.time_window_s" if window else f"{where}.data",
                "a window that overlaps the recording's times",
            )
        out.append(Experiment(name, kind, target, data_path, sha, columns, used, dt, lmax, scheme, window))
    return out


def _expected_header(kind: str) -> str:
    optional = ", ".join(OPTIONAL[kind])
    return f"a CSV with the columns {', '.join(REQUIRED[kind])} (optional: {optional}); units in every name"


def _unit_of(varied_name: str) -> str:
    key = varied_name.rsplit(".", 1)[-1]
    if key == "pcsa_cm2":
        return "cm²"
    try:
        return schema.param(key).unit
    except KeyError:
        return ""


def _parameters(r: Reader, d: Mapping, holder: MuscleDatabase, experiments) -> tuple[FitParameter, ...]:
    entries = r.require(d, "parameters", "", "a list of parameters to estimate")
    if not isinstance(entries, list) or not entries:
        raise r.error(
            f"parameters must be a non-empty list, got {kind_of(entries)}",
            d,
            "parameters",
            "parameters",
            "a list of parameters ('- {name: ..., lower: ..., upper: ...}')",
        )
    has_muscles = any(e.kind == "muscle" for e in experiments)
    out: list[FitParameter] = []
    for i, entry in enumerate(entries):
        where = f"parameters[{i}]"
        entry = r.mapping(entries, i, where)
        r.keys(entry, _PARAMETER_KEYS, where)
        name = r.text(entry, "name", f"{where}.name")
        if any(p.name == name for p in out):
            raise r.error(f"parameter {name!r} is listed twice", entry, "name", f"{where}.name", "each once")
        head = name.split(".")[0]
        expected = (
            "fiber_type.<type>.<key>, globals.<key>, muscle.<column> (or muscle.pcsa_cm2), "
            "composition.<type>.fraction, scaled.<type>.v_half_l0_per_s or scaled.<type>.f_half_pps"
        )
        if head not in FIT_HEADS:
            raise r.error(
                f"{schema.excerpt(name)} cannot be estimated", entry, "name", f"{where}.name", expected
            )
        if head in ("muscle", "composition") and not has_muscles:
            raise r.error(
                f"{schema.excerpt(name)} needs a whole-muscle experiment",
                entry,
                "name",
                f"{where}.name",
                "a parameter the experiments depend on",
            )
        varied = None
        tied: tuple[str, ...] = ()
        current: float
        muscles = [
            m for m in holder.muscles if m.name in {e.target for e in experiments if e.kind == "muscle"}
        ]
        if name == "muscle.pcsa_cm2":
            current = derived.pcsa_cm2(muscles[0])
            tied = ("pcsa",)
        elif head == "scaled":
            parts = name.split(".")
            type_name, key = ".".join(parts[1:-1]), parts[-1]
            types = holder.fiber_db.names()
            if len(parts) < 3 or key not in SCALED_KEYS:
                raise r.error(
                    f"unknown scaled parameter {schema.excerpt(name)}",
                    entry,
                    "name",
                    f"{where}.name",
                    "scaled.<type>." + " or scaled.<type>.".join(SCALED_KEYS),
                )
            if type_name not in types:
                raise r.error(
                    f"no fibre type {schema.excerpt(type_name)} in the fibre-type database",
                    entry,
                    "name",
                    f"{where}.name",
                    "one of " + ", ".join(types),
                )
            current = float(holder.fiber_db.type_by_name(type_name).values[key])
            tied = ("scaled", type_name, key)
        else:
            target, kind = parameter_target(r, entry, where, name, holder, {})
            if kind != "float" or target[-1] == "n_units":
                raise r.error(
                    f"{schema.excerpt(name)} is a whole number and cannot be estimated",
                    entry,
                    "name",
                    f"{where}.name",
                    "a continuous parameter",
                )
            balance = None
            if "balance" in entry:
                balance = r.text(entry, "balance", f"{where}.balance")
                if (
                    target[0] != "composition"
                    or balance not in holder.fiber_db.names()
                    or balance == target[1]
                ):
                    raise r.error(
                        f"balance names {schema.excerpt(balance)}",
                        entry,
                        "balance",
                        f"{where}.balance",
                        "on a composition fraction: another fibre type (it takes 1 - the other fractions)",
                    )
            varied = VariedParameter(name, target, "float", balance=balance)
            if target[0] == "fiber_type":
                current = float(holder.fiber_db.type_by_name(target[1]).values[target[2]])
            elif target[0] == "globals":
                current = float(holder.fiber_db.globals[target[1]])
            elif target[0] == "muscle":
                current = float(getattr(muscles[0], target[1]))
            else:
                comp = muscles[0].composition.get(target[1])
                if comp is None:
                    raise r.error(
                        f"muscle {muscles[0].name!r} has no units of fibre type {target[1]!r}",
                        entry,
                        "name",
                        f"{where}.name",
                        "a fibre type the muscle uses",
                    )
                current = float(comp.fraction)
        lower = r.number(entry, "lower", f"{where}.lower")
        upper = r.number(entry, "upper", f"{where}.upper")
        if not lower < upper:
            raise r.error(
                f"lower ({lower:g}) must be below upper ({upper:g})",
                entry,
                "upper",
                f"{where}.upper",
                "lower < upper",
            )
        key = name.rsplit(".", 1)[-1]
        if tied[:1] == ("scaled",) or (
            varied is not None and varied.target[0] in ("fiber_type", "globals", "muscle")
        ):
            p = schema.param(key)
            for bound, value in (("lower", lower), ("upper", upper)):
                if not p.in_bounds(value):
                    raise r.error(
                        f"{where}.{bound}: {p.bound_error(value)}",
                        entry,
                        bound,
                        f"{where}.{bound}",
                        f"a value {p.bounds_text()} (the parameter's valid range)",
                    )
        elif varied is not None and not (lower >= 0.0 and upper <= 1.0):
            raise r.error(
                f"a fraction's bounds must lie in [0, 1], got [{lower:g}, {upper:g}]",
                entry,
                "lower",
                f"{where}.lower",
                "0 <= lower < upper <= 1",
            )
        elif tied == ("pcsa",) and not lower > 0.0:
            raise r.error("PCSA must be > 0", entry, "lower", f"{where}.lower", "lower > 0 cm²")
        start = r.number(entry, "start", f"{where}.start", current)
        if not lower <= start <= upper:
            said = "start" if "start" in entry else "start (the database's value)"
            raise r.error(
                f"{said} {start:g} lies outside the bounds [{lower:g}, {upper:g}]",
                entry,
                "start" if "start" in entry else None,
                f"{where}.start",
                f"a start in [{lower:g}, {upper:g}]",
            )
        out.append(FitParameter(name, lower, upper, start, varied, _unit_of(name), tied))
    return tuple(out)
