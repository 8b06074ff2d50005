"""Study files: YAML describing a parameter study (format ``vm-studio-study``, docs/studies.md).

Read as safely as the databases (:mod:`vm_studio.model.storage`: a SafeLoader without aliases or custom
tags, duplicate keys refused, files over :data:`~vm_studio.model.storage.MAX_FILE_BYTES` refused before
parsing); every problem is one :class:`~vm_studio.model.errors.VMFileError` naming the file, the line,
the field and what was expected. Paths inside the file (the muscle database, CSV inputs) are relative to
the study file's folder.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vm_studio.core.ranges import DT_RANGE_S
from vm_studio.core.signals import INTERPOLATIONS, MAX_OUTPUT_ROWS, SCHEMES, SpecError, read_spec
from vm_studio.model import schema, storage
from vm_studio.model.muscles import RECRUITMENT_MODES, MuscleDatabase
from vm_studio.study import yamlfile
from vm_studio.study.design import DESIGNS, UNIT_DESIGNS, Design, n_variants
from vm_studio.study.inputs import SHAPES, SIGNALS, InputSignal
from vm_studio.study.metrics import METRICS
from vm_studio.study.parameters import FIBER_TYPE_KEYS, MUSCLE_KEYS, VariedParameter
from vm_studio.study.yamlfile import Reader, kind_of

__all__ = [
    "MAX_VARIANTS",
    "STUDY_FORMAT",
    "TRACE_SIGNALS",
    "Sensitivity",
    "Study",
    "Traces",
    "load_study",
    "loads_study",
]

STUDY_FORMAT = "vm-studio-study"
STUDY_VERSION = 1
MAX_VARIANTS = 10_000_000
"""A design with more variants than this is refused (a typing error, not a study)."""
MAX_CHUNK_SIZE = 100_000
#: Signals a study can store as traces (the core's output columns and its inputs).
TRACE_SIGNALS = (
    "force_n",
    "force_f0",
    "fascicle_length_l0",
    "fascicle_velocity_l0_per_s",
    "activation",
    "path_length_m",
    "stimulus_pps",
)
DEFAULT_TRACE_SIGNALS = TRACE_SIGNALS[:4]
SENSITIVITY_METHODS = {"sobol": "saltelli", "morris": "morris"}


@dataclass(frozen=True)
class Traces:
    """Traces to store (``traces.zarr``): the signals, every ``decimate``-th output row."""

    decimate: int = 1
    signals: tuple[str, ...] = DEFAULT_TRACE_SIGNALS


@dataclass(frozen=True)
class Sensitivity:
    """Sensitivity analysis of the study's metrics: ``sobol`` (Saltelli design) or ``morris``."""

    method: str
    metrics: tuple[str, ...]


@dataclass
class Study:
    """A loaded study file (see docs/studies.md for every key)."""

    path: Path | None
    sha256: str
    muscle_db_path: Path
    muscle_db: MuscleDatabase
    muscles: tuple[str, ...]
    duration_s: float
    dt_s: float
    scheme: str
    interpolation: str
    inputs: dict[str, InputSignal]
    parameters: tuple[VariedParameter, ...]
    design: Design
    muscle_inputs: dict[str, dict[str, InputSignal]] = field(default_factory=dict)
    chunk_size: int = 100
    traces: Traces | None = None
    rise_time_onset_s: float = 0.0
    sensitivity: Sensitivity | None = None
    comments: str = ""
    _rows: list | None = field(default=None, repr=False)
    _points: Any = field(default=None, repr=False)

    def variant_rows(self):
        """The design's variants (one tuple of values per variant) and, for unit-interval designs, the
        points in [0, 1]^D they come from (computed once)."""
        if self._rows is None:
            from vm_studio.study.design import design_rows

            self._rows, self._points = design_rows(self.design, self.parameters)
        return self._rows, self._points

    @property
    def n_variants(self) -> int:
        return len(self.variant_rows()[0])


def load_study(path: str | Path) -> Study:
    """Load a study file (and the muscle database it names).

    Raises
    ------
    VMFileError
        For any problem, naming the file, the line, the field and what was expected (a problem in the
        muscle database names that file).
    """
    text, resolved, digest = yamlfile.read_text(path, "study file")
    return loads_study(text, resolved, digest)


def loads_study(text: str, path: str | Path | None = None, sha256: str | None = None) -> Study:
    """Parse the text of a study file; ``path`` locates the files it names (default: the current
    folder)."""
    p = None if path is None else Path(path)
    yamlfile.check_text_size(text, p, "study file")
    digest = sha256 or hashlib.sha256(text.encode("utf-8")).hexdigest()
    return _study_from_mapping(yamlfile.parse_yaml(text, p, STUDY_FORMAT, "study file"), p, digest)


# ================================================================================ the document
_TOP_KEYS = (
    "format",
    "version",
    "comments",
    "muscle_database",
    "muscles",
    "duration_s",
    "dt_s",
    "scheme",
    "interpolation",
    "inputs",
    "muscle_inputs",
    "parameters",
    "design",
    "chunk_size",
    "traces",
    "metrics",
    "sensitivity",
)


def _study_from_mapping(data: Any, path: Path | None, digest: str) -> Study:
    r = Reader(path)
    d = yamlfile.document(r, data, STUDY_FORMAT, STUDY_VERSION, "study file", _TOP_KEYS)
    base = path.parent if path is not None else Path.cwd()
    comments = r.text(d, "comments", "comments", "")

    rel = r.text(d, "muscle_database", "muscle_database")
    db_path = (base / rel).resolve()
    if not db_path.is_file():
        raise r.error(
            f"the muscle database {schema.excerpt(rel)} was not found (looked for {db_path})",
            d,
            "muscle_database",
            "muscle_database",
            "the path of a muscle database file, relative to the study file",
        )
    db = storage.load_muscle_db(db_path)
    names = [m.name for m in db.muscles]
    muscles = _muscles(r, d, names)

    duration = r.number(d, "duration_s", "duration_s")
    if not duration > 0.0:
        raise r.error(
            f"duration_s must be > 0, got {duration:g}", d, "duration_s", "duration_s", "a time > 0 s"
        )
    low, high = DT_RANGE_S
    dt = r.number(d, "dt_s", "dt_s", 1e-3, low, high)
    if duration / dt + 2 > MAX_OUTPUT_ROWS:
        raise r.error(
            f"duration_s / dt_s gives {duration / dt:.3g} time steps, more than {MAX_OUTPUT_ROWS}",
            d,
            "duration_s",
            "duration_s",
            f"at most {MAX_OUTPUT_ROWS} time steps per variant",
        )
    scheme = r.choice(d, "scheme", "scheme", SCHEMES, "auto")
    interpolation = r.choice(d, "interpolation", "interpolation", INTERPOLATIONS, "linear")
    inputs = _inputs(r, d, base)
    muscle_inputs = _muscle_inputs(r, d, base, muscles)
    parameters = _parameters(r, d, db, inputs)
    design = _design(r, d, parameters)
    chunk_size = r.number(d, "chunk_size", "chunk_size", 100, 1, MAX_CHUNK_SIZE, integer=True)
    traces = _traces(r, d)
    onset = 0.0
    if "metrics" in d:
        m = r.mapping(d, "metrics", "metrics")
        r.keys(m, ("rise_time_onset_s",), "metrics")
        onset = r.number(m, "rise_time_onset_s", "metrics.rise_time_onset_s", 0.0, 0.0)
    sensitivity = _sensitivity(r, d, design)
    return Study(
        path=path,
        sha256=digest,
        muscle_db_path=db_path,
        muscle_db=db,
        muscles=muscles,
        duration_s=duration,
        dt_s=dt,
        scheme=scheme,
        interpolation=interpolation,
        inputs=inputs,
        parameters=parameters,
        design=design,
        muscle_inputs=muscle_inputs,
        chunk_size=chunk_size,
        traces=traces,
        rise_time_onset_s=onset,
        sensitivity=sensitivity,
        comments=comments,
    )


def _muscles(r: Reader, d: Mapping, names: list[str]) -> tuple[str, ...]:
    listed = ", ".join(schema.excerpt(n) for n in names[:20]) + (", ..." if len(names) > 20 else "")
    expected = f"muscle names of the database ({listed or 'it has none'})"
    if "muscles" not in d:
        if not names:
            raise r.error("the muscle database has no muscles", d, None, "muscles", expected)
        return tuple(names)
    value = d["muscles"]
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, list) or not items:
        raise r.error(
            f"muscles must be a list of names, got {kind_of(value)}", d, "muscles", "muscles", expected
        )
    seen: list[str] = []
    for i, name in enumerate(items):
        where = f"muscles[{i}]"
        container, key = (items, i) if items is value else (d, "muscles")
        if not isinstance(name, str) or name not in names:
            raise r.error(
                f"no muscle {kind_of(name)} in the muscle database", container, key, where, expected
            )
        if name in seen:
            raise r.error(f"muscle {name!r} is listed twice", container, key, where, "each muscle once")
        seen.append(name)
    return tuple(seen)


def _signal(r: Reader, spec: Mapping, name: str, where: str, base: Path) -> InputSignal:
    """One input signal: a number, a CSV file (relative to the study file) or a shape."""
    value = spec[name]
    expected = "a number, the path of a CSV file 'time_s,value', or a mapping with 'shape'"
    if isinstance(value, bool) or value is None:
        raise r.error(f"{where} must be a signal, got {kind_of(value)}", spec, name, where, expected)
    if isinstance(value, int | float):
        return InputSignal("constant", {"value": r.number(spec, name, where)})
    if isinstance(value, str):
        try:
            table = read_spec(str(base / value), where)
        except SpecError as exc:
            raise r.error(str(exc), spec, name, where, expected) from None
        if isinstance(table, float):
            return InputSignal("constant", {"value": table})
        return InputSignal("table", table=table, source=value)
    if isinstance(value, Mapping):
        shape = r.choice(value, "shape", f"{where}.shape", tuple(SHAPES), ...)
        required, optional = SHAPES[shape]
        r.keys(value, ("shape", *required, *optional), where)
        params = {}
        for key in required:
            params[key] = r.number(value, key, f"{where}.{key}")
        for key, default in optional.items():
            params[key] = r.number(value, key, f"{where}.{key}", default)
        if shape == "ramp" and not params["end_s"] > params["start_s"]:
            raise r.error(
                "a ramp must end after it starts", value, "end_s", f"{where}.end_s", "end_s > start_s"
            )
        return InputSignal(shape, params)
    raise r.error(f"{where} must be a signal, got {kind_of(value)}", spec, name, where, expected)


def _inputs(r: Reader, d: Mapping, base: Path) -> dict[str, InputSignal]:
    spec = r.mapping(d, "inputs", "inputs", r.require(d, "inputs", "", "a mapping of input signals"))
    r.keys(spec, tuple(SIGNALS), "inputs")
    out: dict[str, InputSignal] = {}
    for name in SIGNALS:
        where = f"inputs.{name}"
        if name not in spec:
            if name == "stimulus_pps":
                continue
            raise r.error(f"missing key {name!r}", spec, None, where, "a number, a CSV file or a shape")
        out[name] = _signal(r, spec, name, where, base)
    return out


def _muscle_inputs(r: Reader, d: Mapping, base: Path, muscles) -> dict[str, dict[str, InputSignal]]:
    """``muscle_inputs``: per studied muscle, signals that replace the study's ``inputs`` for it."""
    if "muscle_inputs" not in d:
        return {}
    spec = r.mapping(d, "muscle_inputs", "muscle_inputs")
    out: dict[str, dict[str, InputSignal]] = {}
    for muscle in spec:
        where = f"muscle_inputs.{muscle}"
        if muscle not in muscles:
            raise r.error(
                f"muscle_inputs names {kind_of(muscle)}, not a muscle of the study",
                spec,
                muscle,
                where,
                "one of " + ", ".join(muscles),
            )
        signals = r.mapping(spec, muscle, where)
        r.keys(signals, tuple(SIGNALS), where)
        out[muscle] = {name: _signal(r, signals, name, f"{where}.{name}", base) for name in signals}
    return out


def parameter_target(
    r: Reader, entry: Mapping, where: str, name: str, db: MuscleDatabase, inputs
) -> tuple[tuple[str, ...], str]:
    """The parsed name and the value kind; errors name what names look like."""
    expected = (
        "muscle.<column>, composition.<type>.fraction|n_units, fiber_type.<type>.<key>, globals.<key>, "
        "recruitment_mode or inputs.<signal>.<parameter>"
    )
    parts = name.split(".")
    head = parts[0]
    fiber_db = db.fiber_db
    types = fiber_db.names()

    def fail(message: str, expect: str = expected):
        return r.error(message, entry, "name", f"{where}.name", expect)

    if head == "recruitment_mode" and len(parts) == 1:
        return ("recruitment_mode",), "str"
    if head == "muscle" and len(parts) == 2:
        if parts[1] not in MUSCLE_KEYS:
            raise fail(
                f"unknown muscle column {schema.excerpt(parts[1])}", "one of " + ", ".join(MUSCLE_KEYS)
            )
        return ("muscle", parts[1]), "float"
    if head == "globals" and len(parts) == 2:
        if parts[1] not in schema.GLOBALS.keys:
            raise fail(
                f"unknown global {schema.excerpt(parts[1])}", "one of " + ", ".join(schema.GLOBALS.keys)
            )
        return ("globals", parts[1]), "float"
    if head in ("composition", "fiber_type") and len(parts) >= 3:
        type_name, key = ".".join(parts[1:-1]), parts[-1]
        if type_name not in types:
            raise fail(
                f"no fibre type {schema.excerpt(type_name)} in the fibre-type database",
                "one of " + ", ".join(types),
            )
        if head == "composition":
            if key not in ("fraction", "n_units"):
                raise fail(f"unknown composition key {schema.excerpt(key)}", "fraction or n_units")
            return ("composition", type_name, key), "int" if key == "n_units" else "float"
        if key not in FIBER_TYPE_KEYS:
            raise fail(
                f"unknown fibre-type key {schema.excerpt(key)}",
                "a fibre-type key: " + ", ".join(FIBER_TYPE_KEYS),
            )
        return ("fiber_type", type_name, key), "int" if schema.param(key).kind == "int" else "float"
    if head == "inputs" and len(parts) == 3:
        signal, key = parts[1], parts[2]
        if signal not in inputs:
            raise fail(f"the study has no input {schema.excerpt(signal)}", "one of " + ", ".join(inputs))
        shape = inputs[signal].shape
        keys = (*SHAPES[shape][0], *SHAPES[shape][1]) if shape in SHAPES else ()
        if key not in keys:
            raise fail(
                f"inputs.{signal} is {'a table' if shape == 'table' else 'a ' + shape}, without a parameter "
                f"{schema.excerpt(key)}",
                "one of " + ", ".join(keys) if keys else "a shape (step, ramp, sine, constant) to vary",
            )
        return ("inputs", signal, key), "float"
    raise fail(f"unknown parameter name {schema.excerpt(name)}")


_PARAMETER_KEYS = ("name", "values", "lower", "upper", "n", "scale", "relative", "balance")


def _parameters(r: Reader, d: Mapping, db: MuscleDatabase, inputs) -> tuple[VariedParameter, ...]:
    entries = r.require(d, "parameters", "", "a list of parameters to vary")
    if not isinstance(entries, list) or not entries:
        raise r.error(
            f"parameters must be a non-empty list, got {kind_of(entries)}",
            d,
            "parameters",
            "parameters",
            "a list of parameters ('- name: ...')",
        )
    out: list[VariedParameter] = []
    for i, entry in enumerate(entries):
        where = f"parameters[{i}]"
        entry = r.mapping(entries, i, where)
        r.keys(entry, _PARAMETER_KEYS, where)
        name = r.text(entry, "name", f"{where}.name")
        if any(p.name == name for p in out):
            raise r.error(
                f"parameter {name!r} is listed twice", entry, "name", f"{where}.name", "each parameter once"
            )
        target, kind = parameter_target(r, entry, where, name, db, inputs)
        values = None
        if "values" in entry:
            raw = entry["values"]
            if not isinstance(raw, list) or not raw:
                raise r.error(
                    f"{where}.values must be a non-empty list, got {kind_of(raw)}",
                    entry,
                    "values",
                    f"{where}.values",
                    "a list of values",
                )
            if kind == "str":
                values = tuple(
                    r.choice(raw, k, f"{where}.values[{k}]", RECRUITMENT_MODES) for k in range(len(raw))
                )
            else:
                values = tuple(
                    r.number(raw, k, f"{where}.values[{k}]", integer=kind == "int") for k in range(len(raw))
                )
        elif kind == "str" and ("lower" in entry or "upper" in entry):
            raise r.error(
                "recruitment_mode takes values only", entry, None, f"{where}.values", "values: [natural, ...]"
            )
        lower = r.number(entry, "lower", f"{where}.lower", None, integer=kind == "int")
        upper = r.number(entry, "upper", f"{where}.upper", None, integer=kind == "int")
        if values is not None and (lower is not None or upper is not None):
            raise r.error(
                "give values or lower/upper, not both", entry, "values", f"{where}.values", "one of them"
            )
        if (lower is None) != (upper is None):
            missing = "upper" if lower is not None else "lower"
            raise r.error(
                f"missing key {missing!r}", entry, None, f"{where}.{missing}", "lower and upper, or values"
            )
        if lower is not None and not lower < upper:
            raise r.error(
                f"lower ({lower:g}) must be below upper ({upper:g})",
                entry,
                "upper",
                f"{where}.upper",
                "lower < upper",
            )
        n = r.number(entry, "n", f"{where}.n", None, 1, 1_000_000, integer=True)
        scale = r.choice(entry, "scale", f"{where}.scale", ("linear", "log"), "linear")
        if scale == "log" and lower is not None and not lower > 0.0:
            raise r.error(
                "a log scale needs lower > 0", entry, "lower", f"{where}.lower", "lower > 0 with scale: log"
            )
        relative = r.flag(entry, "relative", f"{where}.relative", False)
        if relative and target[0] not in ("muscle", "fiber_type", "globals"):
            raise r.error(
                "relative values apply to muscle columns, fibre-type keys and globals",
                entry,
                "relative",
                f"{where}.relative",
                "relative: false here",
            )
        balance = None
        if "balance" in entry:
            balance = r.text(entry, "balance", f"{where}.balance")
            if target[:1] != ("composition",) or target[2] != "fraction":
                raise r.error(
                    "balance applies to composition fractions",
                    entry,
                    "balance",
                    f"{where}.balance",
                    "no balance here",
                )
            if balance not in db.fiber_db.names() or balance == target[1]:
                raise r.error(
                    f"balance names {schema.excerpt(balance)}",
                    entry,
                    "balance",
                    f"{where}.balance",
                    "another fibre type of the fibre-type database",
                )
        out.append(VariedParameter(name, target, kind, values, lower, upper, n, scale, relative, balance))
    return tuple(out)


_DESIGN_KEYS = {
    "grid": ("type",),
    "list": ("type", "variants"),
    "random": ("type", "n", "seed"),
    "latin_hypercube": ("type", "n", "seed"),
    "sobol": ("type", "n", "seed"),
    "saltelli": ("type", "n", "seed", "second_order"),
    "morris": ("type", "n", "seed", "levels"),
}


def _design(r: Reader, d: Mapping, parameters) -> Design:
    raw = r.require(d, "design", "", "a design (type: grid, list, random, latin_hypercube, sobol, ...)")
    if isinstance(raw, str):
        spec: Mapping = {"type": raw}
        container, key = d, "design"
    else:
        spec = r.mapping(d, "design", "design")
        container, key = spec, "type"
    kind = raw if isinstance(raw, str) else r.choice(spec, "type", "design.type", DESIGNS)
    if kind not in DESIGNS:
        raise r.error(
            f"design is {schema.excerpt(kind)}", container, key, "design", "one of " + ", ".join(DESIGNS)
        )
    r.keys(spec, _DESIGN_KEYS[kind], "design")
    if isinstance(raw, str) and kind not in ("grid",):
        raise r.error(
            f"the {kind} design needs its options",
            d,
            "design",
            "design",
            "a mapping such as {type: "
            + kind
            + (", variants: [...]}" if kind == "list" else ", n: 256, seed: 1}"),
        )
    n = None
    if kind in UNIT_DESIGNS:
        n = r.number(spec, "n", "design.n", ..., 1, MAX_VARIANTS, integer=True)
        if kind in ("sobol", "saltelli") and n & (n - 1):
            raise r.error(
                f"design.n is {n}, not a power of 2",
                spec,
                "n",
                "design.n",
                "a power of 2 (balance of the Sobol sequence)",
            )
        if kind == "morris" and n < 2:
            raise r.error("design.n must be >= 2 trajectories", spec, "n", "design.n", "n >= 2")
    seed = r.number(spec, "seed", "design.seed", 0, 0, 2**63 - 1, integer=True)
    levels = r.number(spec, "levels", "design.levels", 4, 2, 1000, integer=True)
    second_order = r.flag(spec, "second_order", "design.second_order", False)
    variants: tuple = ()
    if kind != "list":
        for i, p in enumerate(parameters):
            if p.values is None and p.lower is None:
                raise r.error(
                    f"parameter {p.name!r} needs lower and upper, or values, for a {kind} design",
                    d["parameters"][i],
                    None,
                    f"parameters[{i}]",
                    "lower: <number>, upper: <number> (or values: [...])",
                )
    if kind == "grid":
        for i, p in enumerate(parameters):
            if p.values is None and p.n is None:
                entries = d["parameters"]
                raise r.error(
                    f"parameter {p.name!r} needs n (grid points) or values for a grid design",
                    entries[i],
                    None,
                    f"parameters[{i}].n",
                    "n: <number of points>",
                )
        total = math.prod(len(p.grid_values()) for p in parameters)
        if total > MAX_VARIANTS:
            raise r.error(f"the grid has {total} variants", spec, "type", "design", f"at most {MAX_VARIANTS}")
    elif kind == "list":
        variants = _list_variants(r, spec, parameters)
    else:
        total = n_variants(Design(kind, n, seed, levels, second_order), len(parameters))
        if total > MAX_VARIANTS:
            raise r.error(
                f"the design has {total} variants", spec, "n", "design.n", f"at most {MAX_VARIANTS}"
            )
        if kind == "morris" and len(parameters) < 2:
            raise r.error(
                "a Morris design needs at least 2 parameters",
                spec,
                "type",
                "design.type",
                ">= 2 parameters",
            )
    return Design(kind, n, seed, levels, second_order, variants)


def _list_variants(r: Reader, spec: Mapping, parameters) -> tuple:
    raw = r.require(spec, "variants", "design", "a list of variants (mappings parameter: value)")
    if not isinstance(raw, list) or not raw:
        raise r.error(
            f"design.variants must be a non-empty list, got {kind_of(raw)}",
            spec,
            "variants",
            "design.variants",
            "a list of mappings parameter: value",
        )
    if len(raw) > MAX_VARIANTS:
        raise r.error("too many variants", spec, "variants", "design.variants", f"at most {MAX_VARIANTS}")
    names = [p.name for p in parameters]
    rows = []
    for i, entry in enumerate(raw):
        where = f"design.variants[{i}]"
        entry = r.mapping(raw, i, where)
        r.keys(entry, names, where)
        row = []
        for p in parameters:
            at = f"{where}.{p.name}"
            if p.name not in entry:
                raise r.error(f"missing key {p.name!r}", entry, None, at, "a value for every parameter")
            if p.kind == "str":
                value = r.choice(entry, p.name, at, p.values or RECRUITMENT_MODES)
            else:
                value = r.number(entry, p.name, at, integer=p.kind == "int")
                if p.values is not None and value not in p.values:
                    raise r.error(
                        f"{at} is {schema.excerpt(value)}, not one of the parameter's values",
                        entry,
                        p.name,
                        at,
                        "one of " + ", ".join(f"{v:g}" for v in p.values),
                    )
            row.append(value)
        rows.append(tuple(row))
    return tuple(rows)


def _traces(r: Reader, d: Mapping) -> Traces | None:
    if "traces" not in d or d["traces"] is False:
        return None
    if d["traces"] is True:
        return Traces()
    spec = r.mapping(d, "traces", "traces")
    r.keys(spec, ("decimate", "signals"), "traces")
    decimate = r.number(spec, "decimate", "traces.decimate", 1, 1, 10**9, integer=True)
    signals = DEFAULT_TRACE_SIGNALS
    if "signals" in spec:
        raw = spec["signals"]
        if not isinstance(raw, list) or not raw:
            raise r.error(
                "traces.signals must be a non-empty list", spec, "signals", "traces.signals", "signal names"
            )
        signals = tuple(r.choice(raw, i, f"traces.signals[{i}]", TRACE_SIGNALS) for i in range(len(raw)))
    return Traces(decimate, tuple(dict.fromkeys(signals)))


def _sensitivity(r: Reader, d: Mapping, design: Design) -> Sensitivity | None:
    if "sensitivity" not in d:
        return None
    spec = r.mapping(d, "sensitivity", "sensitivity")
    r.keys(spec, ("method", "metrics"), "sensitivity")
    default = {"saltelli": "sobol", "morris": "morris"}.get(design.type, ...)
    method = r.choice(spec, "method", "sensitivity.method", tuple(SENSITIVITY_METHODS), default)
    if SENSITIVITY_METHODS[method] != design.type:
        raise r.error(
            f"{method} indices need the {SENSITIVITY_METHODS[method]} design, the study has {design.type}",
            spec,
            "method" if "method" in spec else None,
            "sensitivity.method",
            f"design: {{type: {SENSITIVITY_METHODS[method]}}}",
        )
    raw = spec.get("metrics", ["peak_force_n"])
    if not isinstance(raw, list) or not raw:
        raise r.error(
            "sensitivity.metrics must be a non-empty list",
            spec,
            "metrics",
            "sensitivity.metrics",
            "metric names",
        )
    metrics = tuple(r.choice(raw, i, f"sensitivity.metrics[{i}]", METRICS) for i in range(len(raw)))
    return Sensitivity(method, tuple(dict.fromkeys(metrics)))
