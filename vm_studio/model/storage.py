"""YAML storage of fibre-type and muscle databases and of the VM Studio clipboard
(docs/file-formats.md; spec 3.5 "Files"; STYLE.md habit 5).

- Every file has ``format`` and ``version`` keys; units are in the key names.
- Reading uses a SafeLoader subclass (no custom tags, no Python objects) that records line numbers and
  refuses duplicate keys and aliases (``*name``: VM Studio never writes them, and they let a small text
  expand into millions of entries); files over :data:`MAX_FILE_BYTES` are refused before parsing, and so
  are absurdly deep nesting, numbers beyond the float range and more than :data:`MAX_TOTAL_UNITS` units.
- Any problem raises one :class:`~vm_studio.model.errors.VMFileError` naming the file, the line, the
  field and what was expected. Out-of-range values that still make a usable database (negative mass,
  Ur = 1, unknown fibre type...) load fine and are reported by :mod:`vm_studio.model.validation`.
- Floats are written with ``repr`` precision, so load -> save -> load is the identity. Free-text
  ``comments`` fields are kept verbatim (YAML ``#`` comments are not preserved by a save).
- Saves are atomic: the text is produced first, written to a temporary file in the same folder,
  flushed to disk and moved over the target with :func:`os.replace`.
- V0.5 is recomputed from Vmax/(cV0 + cV1 + 2) on load (spec 2.5); when the stored value differs, the
  recomputed one replaces it and a note is added to ``db.load_notes`` (a validation warning). The
  shipped databases store the recomputed values, so nothing changes for them.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import stat
import tempfile
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import EllipsisType
from typing import Any

import yaml

from vm_studio.model import schema
from vm_studio.model.apportion import MAX_FRACTION, MAX_UNITS_PER_TYPE, METHODS, apportion
from vm_studio.model.errors import VMFileError
from vm_studio.model.fibertypes import FiberType, FiberTypeDatabase, default_globals
from vm_studio.model.muscles import (
    DEFAULT_APPORTION_METHODS,
    RECRUITMENT_MODES,
    Muscle,
    MuscleDatabase,
    TypeComposition,
)
from vm_studio.model.schema import kind_of

FIBER_FORMAT = "vm-studio-fiber-types"
MUSCLE_FORMAT = "vm-studio-muscles"
CLIPBOARD_FORMAT = "vm-studio-clipboard"
FORMAT_VERSION = 1
MAX_FILE_BYTES = 20 * 1024 * 1024
"""Files larger than this (20 MiB) are refused: real databases are a few kB."""
MAX_TOTAL_UNITS = 1_000_000
"""At most this many motor units in one muscle file or clipboard text (a small file could otherwise ask
for billions of apportioned units)."""
MAX_LOADED_FRACTION = MAX_FRACTION
"""PCSA fractions above this are refused on load. Fractions are of the whole muscle (0-1); values up to
100 still load so that percentages typed for fractions reach the editor's rescale fix (spec 3.4 check 3)."""
V_HALF_NOTE_RTOL = 1e-12
OPTIONAL_ZERO_COEFFICIENTS = ("ch0", "ch1", "ch2", "ch3")
"""Energy constants (unused by the dynamics) may be omitted in files; they default to 0."""

__all__ = [
    "CLIPBOARD_FORMAT",
    "FIBER_FORMAT",
    "MAX_FILE_BYTES",
    "MUSCLE_FORMAT",
    "ClipboardContent",
    "VMFileError",
    "atomic_write_text",
    "dumps_fiber_db",
    "dumps_fiber_types",
    "dumps_muscle_db",
    "dumps_muscles",
    "fiber_db_from_mapping",
    "fiber_type_from_mapping",
    "load_database",
    "load_fiber_db",
    "load_muscle_db",
    "loads_clipboard",
    "loads_fiber_db",
    "loads_fiber_types",
    "loads_muscles",
    "muscle_db_from_mapping",
    "muscle_from_mapping",
    "save_fiber_db",
    "save_muscle_db",
]


# =============================================================================== YAML reading
class _LineDict(dict[Any, Any]):
    """A mapping that remembers its own line and the line of each key (1-based)."""

    line: int | None = None

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.lines: dict[Any, int] = {}


class _LineList(list[Any]):
    line: int | None = None

    def __init__(self, *args: Any) -> None:
        super().__init__(*args)
        self.lines: list[int] = []


class _Loader(yaml.SafeLoader):
    """SafeLoader that records line numbers and refuses duplicate keys and aliases."""

    def compose_node(self, parent, index):  # type: ignore[no-untyped-def]
        if self.check_event(yaml.AliasEvent):
            raise yaml.composer.ComposerError(
                None,
                None,
                "found an alias (*name); VM Studio files do not use YAML anchors and aliases",
                self.peek_event().start_mark,  # type: ignore[no-untyped-call]  # untyped in types-PyYAML
            )
        return super().compose_node(parent, index)


def _construct_map(loader: _Loader, node: yaml.MappingNode):  # type: ignore[no-untyped-def]
    if not isinstance(node, yaml.MappingNode):  # e.g. "!!map [1]"
        raise yaml.constructor.ConstructorError(
            None, None, "a '!!map' tag on something that is not a mapping", node.start_mark
        )
    loader.flatten_mapping(node)
    d = _LineDict()
    d.line = node.start_mark.line + 1
    yield d
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            hash(key)
        except TypeError:
            raise yaml.constructor.ConstructorError(
                None, None, "found a mapping key that is not a plain value", key_node.start_mark
            ) from None
        if key in d:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {schema.excerpt(key)}", key_node.start_mark
            )
        d[key] = loader.construct_object(value_node, deep=True)
        d.lines[key] = key_node.start_mark.line + 1


def _construct_seq(loader: _Loader, node: yaml.SequenceNode):  # type: ignore[no-untyped-def]
    if not isinstance(node, yaml.SequenceNode):  # e.g. "!!seq 5"
        raise yaml.constructor.ConstructorError(
            None, None, "a '!!seq' tag on something that is not a list", node.start_mark
        )
    lst = _LineList()
    lst.line = node.start_mark.line + 1
    yield lst
    for child in node.value:
        lst.lines.append(child.start_mark.line + 1)
        lst.append(loader.construct_object(child, deep=True))


MAX_NUMBER_DIGITS = 1000
"""Numbers written with more characters than this are refused (a 5000-digit integer is no parameter)."""


def _construct_number(loader: _Loader, node: yaml.ScalarNode):  # type: ignore[no-untyped-def]
    if len(str(node.value)) > MAX_NUMBER_DIGITS:
        raise yaml.constructor.ConstructorError(
            None,
            None,
            f"a number written with {len(str(node.value))} characters (at most {MAX_NUMBER_DIGITS})",
            node.start_mark,
        )
    constructor = (
        yaml.SafeLoader.construct_yaml_int
        if node.tag == "tag:yaml.org,2002:int"
        else yaml.SafeLoader.construct_yaml_float
    )
    try:
        return constructor(loader, node)
    except (ValueError, OverflowError, IndexError, KeyError, TypeError) as exc:
        raise yaml.constructor.ConstructorError(
            None, None, f"not a readable number ({schema.excerpt(str(exc))})", node.start_mark
        ) from None


def _construct_bool(loader: _Loader, node: yaml.ScalarNode):  # type: ignore[no-untyped-def]
    try:
        return yaml.SafeLoader.construct_yaml_bool(loader, node)
    except (KeyError, AttributeError, TypeError):
        raise yaml.constructor.ConstructorError(
            None, None, "a '!!bool' tag on a value that is not true or false", node.start_mark
        ) from None


def _construct_timestamp_as_text(loader: _Loader, node: yaml.ScalarNode):  # type: ignore[no-untyped-def]
    """VM Studio files hold no dates: a value that looks like one (``2024-01-31``) is kept as text."""
    return loader.construct_scalar(node)


_Loader.add_constructor("tag:yaml.org,2002:timestamp", _construct_timestamp_as_text)
_Loader.add_constructor("tag:yaml.org,2002:bool", _construct_bool)
_Loader.add_constructor("tag:yaml.org,2002:int", _construct_number)
_Loader.add_constructor("tag:yaml.org,2002:float", _construct_number)
_Loader.add_constructor("tag:yaml.org,2002:map", _construct_map)
_Loader.add_constructor("tag:yaml.org,2002:seq", _construct_seq)


def _parse_yaml(text: str, path: Path | None) -> Any:
    if len(text.encode("utf-8", errors="replace")) > MAX_FILE_BYTES:
        raise VMFileError(
            f"text is larger than the {MAX_FILE_BYTES // (1024 * 1024)} MB limit",
            path,
            expected="a VM Studio database of normal size",
        )
    try:
        return yaml.load(text, Loader=_Loader)
    except RecursionError:
        raise VMFileError(
            "not readable: lists or mappings are nested too deeply", path, expected="a VM Studio database"
        ) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        problem = exc.problem or str(exc)
        if not _looks_like_vm_studio(text):  # quote nothing of a file that may be any of the user's
            kind = (
                ": it uses a custom tag"
                if "tag" in problem
                else ": it uses anchors and aliases"
                if "alias" in problem
                else ""
            )
            raise VMFileError(
                f"not a VM Studio file (not readable as YAML{kind})",
                path,
                line,
                expected="a VM Studio database",
            ) from None
        expected = (
            "plain YAML (no custom tags)"
            if "tag" in problem
            else "plain YAML (no anchors or aliases)"
            if "alias" in problem
            else f"a number of at most {MAX_NUMBER_DIGITS} characters"
            if "a number written with" in problem
            else "well-formed YAML"
        )
        raise VMFileError(f"not readable as YAML: {problem}", path, line, expected=expected) from None
    except yaml.YAMLError as exc:
        if not _looks_like_vm_studio(text):
            raise VMFileError(
                "not a VM Studio file (not readable as YAML)", path, expected="a VM Studio database"
            ) from None
        raise VMFileError(
            f"not readable as YAML: {schema.excerpt(str(exc))}", path, expected="well-formed YAML"
        ) from None
    except (ValueError, TypeError, OverflowError, KeyError, IndexError, AttributeError) as exc:
        # a value PyYAML's own constructors cannot convert (e.g. "!!bool x", "!!int" on nothing)
        detail = f": {schema.excerpt(str(exc))}" if _looks_like_vm_studio(text) else ""
        raise VMFileError(
            f"not readable as YAML (a value that cannot be converted{detail})",
            path,
            expected="well-formed YAML",
        ) from None


def _looks_like_vm_studio(text: str) -> bool:
    """True when ``text`` names one of VM Studio's formats (only such a file's content may be quoted)."""
    head = text[:20000]
    return any(f"format: {name}" in head for name in (FIBER_FORMAT, MUSCLE_FORMAT, CLIPBOARD_FORMAT))


def _read_text(path: str | Path) -> tuple[str, Path]:
    p = Path(path)
    try:
        info = p.stat()
        size, mode = info.st_size, info.st_mode
    except FileNotFoundError:
        raise VMFileError("file not found", p, expected="an existing file") from None
    except OSError as exc:
        raise VMFileError(f"cannot read the file: {exc.strerror or exc}", p) from None
    if p.is_dir():
        raise VMFileError("this is a folder, not a file", p, expected="a YAML file")
    if not stat.S_ISREG(mode):  # a FIFO would block for ever, /dev/zero never ends
        raise VMFileError("not a regular file (a device, pipe or socket)", p, expected="a YAML file on disk")
    if size > MAX_FILE_BYTES:
        raise VMFileError(
            f"file is {size / (1024 * 1024):.1f} MB, "
            f"larger than the {MAX_FILE_BYTES // (1024 * 1024)} MB limit",
            p,
            expected="a VM Studio database of normal size (a few kB)",
        )
    try:
        with p.open("rb") as handle:
            data = handle.read(MAX_FILE_BYTES + 1)  # the file may have grown since stat
    except OSError as exc:
        raise VMFileError(f"cannot read the file: {exc.strerror or exc}", p) from None
    if len(data) > MAX_FILE_BYTES:
        raise VMFileError(
            f"file is larger than the {MAX_FILE_BYTES // (1024 * 1024)} MB limit",
            p,
            expected="a VM Studio database of normal size (a few kB)",
        )
    try:
        return data.decode("utf-8"), p
    except UnicodeDecodeError as exc:
        raise VMFileError(f"not UTF-8 text (byte {exc.start})", p, expected="a UTF-8 YAML file") from None


# =============================================================================== field parsing
class _Reader:
    """Typed access to a parsed mapping with errors that name file, line, field and expectation."""

    def __init__(self, path: Path | None) -> None:
        self.path = path

    def error(
        self,
        message: str,
        container: Any = None,
        key: Any = None,
        field: str | None = None,
        expected: str | None = None,
    ) -> VMFileError:
        line = None
        if container is not None:
            # a _LineDict / _LineList from the loader has lines and line; a plain dict or list (the
            # *_from_mapping functions accept to_dict() output) has neither
            lines = getattr(container, "lines", None)
            if (isinstance(lines, dict) and key in lines) or (
                isinstance(lines, list) and isinstance(key, int) and 0 <= key < len(lines)
            ):
                line = lines[key]
            else:
                line = getattr(container, "line", None)
        return VMFileError(message, self.path, line, field, expected)

    def mapping(self, value: Any, field: str, container: Any = None, key: Any = None) -> Mapping[Any, Any]:
        if not isinstance(value, Mapping):
            raise self.error(
                f"{field} must be a mapping (key: value lines), got {kind_of(value)}",
                container,
                key,
                field,
                "a mapping",
            )
        return value

    def check_keys(self, d: Mapping[Any, Any], allowed: Iterable[str], field: str) -> None:
        allowed = tuple(allowed)
        for k in d:
            if k not in allowed:
                raise self.error(
                    f"unknown key {schema.excerpt(k)} in {field}",
                    d,
                    k,
                    f"{field}.{k}" if field else str(k),
                    "one of " + ", ".join(allowed),
                )

    def require(self, d: Mapping[Any, Any], key: str, field: str) -> Any:
        if key not in d:
            raise self.error(
                f"missing key {schema.excerpt(key)}",
                d,
                None,
                _join(field, key),
                f"a value for {schema.excerpt(key)}",
            )
        return d[key]

    def number(
        self, d: Mapping[Any, Any], key: str, field: str, default: Any = ..., kind: str = "float"
    ) -> Any:
        if key not in d:
            if default is ...:
                raise self.error(
                    f"missing key {schema.excerpt(key)}",
                    d,
                    None,
                    _join(field, key),
                    f"a number for {schema.excerpt(key)}",
                )
            return default
        value = d[key]
        where = _join(field, key)
        if isinstance(value, bool) or not isinstance(value, int | float | str):
            raise self.error(f"{where} must be a number, got {kind_of(value)}", d, key, where, "a number")
        if isinstance(value, str):  # YAML 1.1 reads "5e-3" (no dot) as text; accept numeric text
            try:
                value = float(value.strip())
            except ValueError:
                raise self.error(
                    f"{where} must be a number, got the text {schema.excerpt(value)}",
                    d,
                    key,
                    where,
                    "a number",
                ) from None
        if not _finite(value):
            raise self.error(
                f"{where} must be a finite number, got {schema.excerpt(value)}",
                d,
                key,
                where,
                "a finite number",
            )
        if kind == "int":
            if float(value) != int(value):
                raise self.error(
                    f"{where} must be a whole number, got {schema.excerpt(value)}",
                    d,
                    key,
                    where,
                    "a whole number",
                )
            return int(value)
        return float(value)

    def text(self, d: Mapping[Any, Any], key: str, field: str, default: str | EllipsisType = ...) -> str:
        if key not in d:
            if default is ...:
                raise self.error(
                    f"missing key {schema.excerpt(key)}",
                    d,
                    None,
                    _join(field, key),
                    f"text for {schema.excerpt(key)}",
                )
            return default
        value = d[key]
        if value is None and default is not ...:
            return default
        if not isinstance(value, str):
            where = _join(field, key)
            raise self.error(
                f"{where} must be text, got {kind_of(value)}",
                d,
                key,
                where,
                "text (quote it if it looks like a number)",
            )
        return value

    def choice(
        self, d: Mapping[Any, Any], key: str, field: str, choices: Iterable[str], default: Any = ...
    ) -> str:
        value = self.text(d, key, field, default)
        choices = tuple(choices)
        if value not in choices:
            where = _join(field, key)
            raise self.error(
                f"{where} is {schema.excerpt(value)}", d, key, where, "one of " + ", ".join(choices)
            )
        return value

    def header(self, data: Any, expected_format: str, what: str) -> Mapping[Any, Any]:
        if data is None:
            raise VMFileError("the file is empty", self.path, expected=f"a {what}")
        # Nothing of a document that is not a VM Studio file is quoted: it may be any file of the user's.
        if not isinstance(data, Mapping):
            raise VMFileError(
                f"not a VM Studio file (the document is {_shape(data)}, not a mapping)",
                self.path,
                field="the document",
                expected=f"a {what} (format: {expected_format})",
            )
        d = data
        fmt = d.get("format")
        if fmt != expected_format:
            if "format" not in d:
                raise self.error(
                    "not a VM Studio file (no key 'format')", d, None, "format", f"format: {expected_format}"
                )
            known = isinstance(fmt, str) and fmt in (FIBER_FORMAT, MUSCLE_FORMAT, CLIPBOARD_FORMAT)
            raise self.error(
                f"this is a {fmt!r} file, not a {what}" if known else f"not a {what} (another 'format')",
                d,
                "format",
                "format",
                f"format: {expected_format}",
            )
        version = self.number(d, "version", "", kind="int")
        if version > FORMAT_VERSION:
            raise self.error(
                f"version {version} was written by a newer VM Studio",
                d,
                "version",
                "version",
                f"version <= {FORMAT_VERSION}",
            )
        if version < 1:
            raise self.error(f"version {version} is not valid", d, "version", "version", "version: 1")
        return d


def _shape(value: Any) -> str:
    """What a value is, without any of its content."""
    if isinstance(value, str):
        return "text"
    if isinstance(value, list):
        return "a list"
    return "a single value"


def _finite(value: float | int) -> bool:
    """True for a number representable as a finite float (a 400-digit YAML integer is not)."""
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


class _UnitBudget:
    """Counts the motor units of one document against :data:`MAX_TOTAL_UNITS`."""

    def __init__(self) -> None:
        self.remaining = MAX_TOTAL_UNITS


def _join(field: str, key: Any) -> str:
    return f"{field}.{key}" if field else str(key)


# ----------------------------------------------------------------------------- fibre types
_TYPE_KEYS = (*schema.FIRST_LEVEL.keys, "coefficients")


def fiber_type_from_mapping(
    d: Any, field: str = "fiber_type", path: Path | None = None, container: Any = None, key: Any = None
) -> tuple[FiberType, list[str]]:
    """Read one fibre-type entry (file / clipboard form). Returns the type and load notes.

    Required: ``name``, ``rank``, ``f_half_pps``, ``coefficients`` (every coefficient key except the
    unused energy constants ch0..ch3, which default to 0). Optional: ``v_half_l0_per_s`` (recomputed
    anyway, spec 2.5), ``fmin_f05`` (0.5), ``fmax_f05`` (2.0), ``comments`` ("").
    """
    r = _Reader(path)
    d = r.mapping(d, field, container, key)
    r.check_keys(d, _TYPE_KEYS, field)
    values: dict[str, Any] = {
        "name": r.text(d, "name", field),
        "rank": r.number(d, "rank", field, kind="int"),
        "f_half_pps": r.number(d, "f_half_pps", field),
        "fmin_f05": r.number(d, "fmin_f05", field, 0.5),
        "fmax_f05": r.number(d, "fmax_f05", field, 2.0),
        "comments": r.text(d, "comments", field, ""),
    }
    stored_v = r.number(d, "v_half_l0_per_s", field, None)
    cfield = _join(field, "coefficients")
    coeffs = r.mapping(r.require(d, "coefficients", field), cfield, d, "coefficients")
    r.check_keys(coeffs, schema.COEFFICIENTS.keys, cfield)
    for k in schema.COEFFICIENTS.keys:
        values[k] = r.number(coeffs, k, cfield, 0.0 if k in OPTIONAL_ZERO_COEFFICIENTS else ...)
    ft = FiberType(values)
    notes: list[str] = []
    recomputed = ft.recomputed_v_half()
    if recomputed is None:
        ft.values["v_half_l0_per_s"] = stored_v if stored_v is not None else 0.0
    else:
        ft.values["v_half_l0_per_s"] = recomputed
        if stored_v is not None and not math.isclose(
            stored_v, recomputed, rel_tol=V_HALF_NOTE_RTOL, abs_tol=1e-300
        ):
            notes.append(
                f"fibre type {ft.name!r}: stored V0.5 {stored_v!r} L0/s replaced by Vmax/(cV0+cV1+2) = "
                f"{recomputed!r} L0/s"
            )
    return ft, notes


def fiber_db_from_mapping(
    data: Any, path: Path | None = None, require_header: bool = True
) -> FiberTypeDatabase:
    """Build a :class:`FiberTypeDatabase` from parsed YAML / a plain dict (see docs/file-formats.md)."""
    r = _Reader(path)
    if require_header or (isinstance(data, Mapping) and "format" in data):
        d = r.header(data, FIBER_FORMAT, "fibre-type database")
    else:
        d = r.mapping(data, "the document")
    r.check_keys(d, ("format", "version", "comments", "globals", "fiber_types"), "")
    g_in = r.mapping(r.require(d, "globals", ""), "globals", d, "globals")
    r.check_keys(g_in, schema.GLOBALS.keys, "globals")
    g = default_globals()
    for k in schema.GLOBALS.keys:
        g[k] = r.number(g_in, k, "globals")
    g[schema.GLOBAL_COMMENTS_KEY] = r.text(d, "comments", "", "")
    types_in = r.require(d, "fiber_types", "")
    if not isinstance(types_in, list):
        raise r.error(
            f"fiber_types must be a list, got {kind_of(types_in)}",
            d,
            "fiber_types",
            "fiber_types",
            "a list of fibre types (lines starting with '- ')",
        )
    types, notes = [], []
    for i, entry in enumerate(types_in):
        ft, n = fiber_type_from_mapping(entry, f"fiber_types[{i}]", path, types_in, i)
        types.append(ft)
        notes += n
    db = FiberTypeDatabase(g, types, path)
    db.load_notes = notes
    return db


def loads_fiber_db(text: str, path: str | Path | None = None) -> FiberTypeDatabase:
    """Parse the text of a fibre-type database file."""
    p = None if path is None else Path(path)
    return fiber_db_from_mapping(_parse_yaml(text, p), p)


def load_fiber_db(path: str | Path) -> FiberTypeDatabase:
    """Load a fibre-type database file (``format: vm-studio-fiber-types``).

    Raises
    ------
    VMFileError
        For a missing, oversized, non-YAML or malformed file (naming file, line, field, expectation).
    """
    text, p = _read_text(path)
    return loads_fiber_db(text, p.resolve())


# ----------------------------------------------------------------------------- muscles
_MUSCLE_KEYS = (*schema.MUSCLE_COLUMNS.keys, "comments", "composition")
_COMPOSITION_KEYS = ("fraction", "n_units", "method", "geometric_g", "unit_pcsa")


def _composition_from_mapping(
    r: _Reader,
    d: Any,
    field: str,
    container: Any,
    key: Any,
    rank: int | None,
    default_method: str,
    default_g: float | None,
    budget: _UnitBudget | None = None,
) -> TypeComposition:
    d = r.mapping(d, field, container, key)
    r.check_keys(d, _COMPOSITION_KEYS, field)
    fraction = r.number(d, "fraction", field)
    n_units = r.number(d, "n_units", field, kind="int")
    if fraction < 0 or fraction > MAX_LOADED_FRACTION:
        raise r.error(
            f"{field}.fraction is {'negative' if fraction < 0 else 'too large'} ({fraction:g})",
            d,
            "fraction",
            _join(field, "fraction"),
            f"a PCSA fraction of the whole muscle in [0, {MAX_LOADED_FRACTION:g}]",
        )
    if n_units < 0:
        raise r.error(
            f"{field}.n_units is negative ({n_units})",
            d,
            "n_units",
            _join(field, "n_units"),
            "a number of units >= 0",
        )
    if n_units > MAX_UNITS_PER_TYPE or (budget is not None and n_units > budget.remaining):
        limit = (
            f"at most {MAX_UNITS_PER_TYPE} units per fibre type"
            if n_units > MAX_UNITS_PER_TYPE
            else f"at most {MAX_TOTAL_UNITS} motor units in one file"
        )
        raise r.error(
            f"{field}.n_units is {n_units}: too many motor units",
            d,
            "n_units",
            _join(field, "n_units"),
            limit,
        )
    if budget is not None:
        budget.remaining -= n_units
    if n_units == 0 and fraction != 0:
        raise r.error(
            f"{field} has a PCSA fraction of {fraction!r} but no motor units",
            d,
            "n_units",
            _join(field, "n_units"),
            "n_units >= 1 when fraction > 0",
        )
    method = r.choice(d, "method", field, METHODS, default_method)
    g = r.number(d, "geometric_g", field, None)
    if method == "geometric" and g is None:
        g = default_g
    if g is not None and not g > 0:
        raise r.error(
            f"{field}.geometric_g must be > 0, got {g!r}",
            d,
            "geometric_g",
            _join(field, "geometric_g"),
            "a fractional increase g > 0",
        )
    if "unit_pcsa" in d:
        raw = d["unit_pcsa"]
        ufield = _join(field, "unit_pcsa")
        if not isinstance(raw, list):
            raise r.error(
                f"{ufield} must be a list of numbers, got {kind_of(raw)}",
                d,
                "unit_pcsa",
                ufield,
                "a list like [0.072, 0.096]",
            )
        if len(raw) != n_units:
            raise r.error(
                f"{ufield} has {len(raw)} values but n_units is {n_units}",
                d,
                "unit_pcsa",
                ufield,
                f"{n_units} values",
            )
        units = []
        for j, v in enumerate(raw):
            if (
                isinstance(v, bool)
                or not isinstance(v, int | float)
                or not _finite(v)
                or not 0 <= v <= MAX_LOADED_FRACTION
            ):
                raise r.error(
                    f"{ufield}[{j}] must be a finite number in [0, {MAX_LOADED_FRACTION:g}], "
                    f"got {kind_of(v)}",
                    raw,
                    j,
                    f"{ufield}[{j}]",
                    "a unit PCSA fraction of the whole muscle",
                )
            units.append(float(v))
    else:
        if method == "manual":
            raise r.error(
                f"{field} uses method 'manual' but gives no unit_pcsa",
                d,
                None,
                _join(field, "unit_pcsa"),
                "unit_pcsa for manual apportioning",
            )
        if method == "geometric" and g is None:
            raise r.error(
                f"{field} uses method 'geometric' without geometric_g",
                d,
                None,
                _join(field, "geometric_g"),
                "a fractional increase g > 0",
            )
        try:
            units = apportion(fraction, n_units, rank if rank is not None else 0, method, g)
        except ValueError as exc:  # e.g. default apportioning with a negative rank
            raise r.error(
                f"{field}: cannot apportion the units: {exc}",
                d,
                None,
                _join(field, "unit_pcsa"),
                "unit_pcsa, or a method that works with this fibre type",
            ) from None
    return TypeComposition(fraction, n_units, units, method, g if method == "geometric" else None)


def muscle_from_mapping(
    d: Any,
    fiber_db: FiberTypeDatabase | None = None,
    field: str = "muscle",
    path: Path | None = None,
    container: Any = None,
    key: Any = None,
    default_method: str = "default",
    default_g: float | None = None,
    budget: _UnitBudget | None = None,
) -> Muscle:
    """Read one muscle entry (file / clipboard form).

    Required: ``name``, ``mass_g``, ``l0_cm``, ``l0t_cm``, ``path_lmax_cm``. Optional: ``ur`` (0.8),
    ``comments`` (""), ``composition`` ({}). Values out of range load fine (validation reports them).
    """
    r = _Reader(path)
    d = r.mapping(d, field, container, key)
    r.check_keys(d, _MUSCLE_KEYS, field)
    m = Muscle(
        name=r.text(d, "name", field),
        mass_g=r.number(d, "mass_g", field),
        l0_cm=r.number(d, "l0_cm", field),
        l0t_cm=r.number(d, "l0t_cm", field),
        path_lmax_cm=r.number(d, "path_lmax_cm", field),
        ur=r.number(d, "ur", field, 0.8),
        comments=r.text(d, "comments", field, ""),
    )
    comp_in = d.get("composition")
    if comp_in is None:
        return m
    cfield = _join(field, "composition")
    comp_in = r.mapping(comp_in, cfield, d, "composition")
    for type_name, entry in comp_in.items():
        if not isinstance(type_name, str):
            raise r.error(
                f"fibre-type name {type_name!r} in {cfield} must be text",
                comp_in,
                type_name,
                cfield,
                "a fibre-type name (quote it if it looks like a number)",
            )
        rank = None
        if fiber_db is not None and fiber_db.has_type(type_name):
            rank = int(fiber_db.type_by_name(type_name)["rank"])
        m.composition[type_name] = _composition_from_mapping(
            r, entry, _join(cfield, type_name), comp_in, type_name, rank, default_method, default_g, budget
        )
    return m


def muscle_db_from_mapping(
    data: Any, path: Path | None, fiber_db: FiberTypeDatabase | None = None
) -> MuscleDatabase:
    """Build a :class:`MuscleDatabase`; loads the linked fibre-type file unless ``fiber_db`` is given."""
    r = _Reader(path)
    d = r.header(data, MUSCLE_FORMAT, "muscle database")
    r.check_keys(
        d,
        (
            "format",
            "version",
            "fiber_type_database",
            "recruitment_mode",
            "default_apportion",
            "default_geometric_g",
            "comments",
            "muscles",
        ),
        "",
    )
    rel = r.text(d, "fiber_type_database", "")
    mode = r.choice(d, "recruitment_mode", "", RECRUITMENT_MODES, "natural")
    default_method = r.choice(d, "default_apportion", "", DEFAULT_APPORTION_METHODS, "default")
    default_g = r.number(d, "default_geometric_g", "", None)
    comments = r.text(d, "comments", "", "")
    if fiber_db is None:
        base = path.parent if path is not None else Path.cwd()
        target = base / rel
        if not target.is_file():
            raise r.error(
                f"the fibre-type database {rel!r} was not found (looked for {target})",
                d,
                "fiber_type_database",
                "fiber_type_database",
                "the path of a fibre-type database file, relative to this file",
            )
        fiber_db = load_fiber_db(target)
    muscles_in = r.require(d, "muscles", "")
    if muscles_in is None:
        muscles_in = []
    if not isinstance(muscles_in, list):
        raise r.error(
            f"muscles must be a list, got {kind_of(muscles_in)}",
            d,
            "muscles",
            "muscles",
            "a list of muscles (lines starting with '- ')",
        )
    budget = _UnitBudget()
    muscles = [
        muscle_from_mapping(
            entry, fiber_db, f"muscles[{i}]", path, muscles_in, i, default_method, default_g, budget
        )
        for i, entry in enumerate(muscles_in)
    ]
    return MuscleDatabase(fiber_db, rel, muscles, comments, default_method, mode, path, default_g)


def loads_muscle_db(
    text: str, path: str | Path | None = None, fiber_db: FiberTypeDatabase | None = None
) -> MuscleDatabase:
    """Parse the text of a muscle database file (``path`` locates the linked fibre-type file)."""
    p = None if path is None else Path(path)
    return muscle_db_from_mapping(_parse_yaml(text, p), p, fiber_db)


def load_muscle_db(path: str | Path, fiber_db: FiberTypeDatabase | None = None) -> MuscleDatabase:
    """Load a muscle database file and its linked fibre-type database (resolved relative to the file).

    Parameters
    ----------
    path : str or Path
    fiber_db : FiberTypeDatabase, optional
        Use this already-open database instead of loading ``fiber_type_database``.
    """
    text, p = _read_text(path)
    return loads_muscle_db(text, p.resolve(), fiber_db)


def load_database(path: str | Path) -> FiberTypeDatabase | MuscleDatabase:
    """Load a fibre-type or a muscle database, whichever the file's ``format`` says (one read).

    Raises
    ------
    VMFileError
        As :func:`load_fiber_db` / :func:`load_muscle_db`; a file of neither format is reported as not
        a fibre-type database.
    """
    text, p = _read_text(path)
    data = _parse_yaml(text, p.resolve())
    if isinstance(data, Mapping) and data.get("format") == MUSCLE_FORMAT:
        return muscle_db_from_mapping(data, p.resolve())
    return fiber_db_from_mapping(data, p.resolve())


# =============================================================================== YAML writing
class _Flow(list[float]):
    """A list written in flow style: ``[0.072, 0.096]``."""


class _FlowMap(dict[str, Any]):
    """A mapping written in flow style: ``{fraction: 0.6, n_units: 5}``."""


class _Dumper(yaml.SafeDumper):
    pass


def _represent_str(dumper: yaml.SafeDumper, data: str) -> yaml.Node:
    if "\n" in data:
        return dumper.represent_scalar("tag:yaml.org,2002:str", data, style="|")
    return dumper.represent_scalar("tag:yaml.org,2002:str", data)


def _represent_float(dumper: yaml.SafeDumper, data: float) -> yaml.Node:
    if not math.isfinite(data):
        raise ValueError(f"cannot save the non-finite number {data!r}")
    return yaml.SafeDumper.represent_float(dumper, data)


_Dumper.add_representer(str, _represent_str)
_Dumper.add_representer(float, _represent_float)
_Dumper.add_representer(_Flow, lambda d, v: d.represent_sequence("tag:yaml.org,2002:seq", v, flow_style=True))
_Dumper.add_representer(
    _FlowMap, lambda d, v: d.represent_mapping("tag:yaml.org,2002:map", v.items(), flow_style=True)
)
_Dumper.add_representer(_LineDict, lambda d, v: d.represent_dict(v.items()))
_Dumper.add_representer(_LineList, lambda d, v: d.represent_list(v))


def _dump(data: Any, header: str) -> str:
    body = yaml.dump(
        data, Dumper=_Dumper, sort_keys=False, default_flow_style=False, allow_unicode=True, width=100
    )
    return header + body


def _fiber_types_data(types: Iterable[FiberType]) -> list[dict[str, Any]]:
    return [ft.to_dict() for ft in types]


def _fiber_db_data(db: FiberTypeDatabase) -> dict[str, Any]:
    types = list(db.types)
    while types and types[-1].is_blank:  # spec 2.5: trailing empty columns are dropped on save
        types.pop()
    return {
        "format": FIBER_FORMAT,
        "version": FORMAT_VERSION,
        "comments": str(db.globals.get(schema.GLOBAL_COMMENTS_KEY, "")),
        "globals": {k: float(db.globals[k]) for k in schema.GLOBALS.keys},
        "fiber_types": _fiber_types_data(types),
    }


def _muscle_data(m: Muscle) -> dict[str, Any]:
    d = m.to_dict()
    d["composition"] = {}
    for name, c in m.composition.items():
        cd = c.to_dict()
        cd["unit_pcsa"] = _Flow(float(p) for p in c.unit_pcsa)
        d["composition"][name] = _FlowMap(cd)
    return d


def dumps_fiber_db(db: FiberTypeDatabase) -> str:
    """Text of a fibre-type database file."""
    return _dump(
        _fiber_db_data(db),
        "# VM Studio fibre-type database (docs/file-formats.md). Units are in the key names; times in ms.\n",
    )


def dumps_muscle_db(db: MuscleDatabase) -> str:
    """Text of a muscle database file (always with ``unit_pcsa``, so it round-trips exactly)."""
    data: dict[str, Any] = {
        "format": MUSCLE_FORMAT,
        "version": FORMAT_VERSION,
        "fiber_type_database": db.fiber_db_path,
        "recruitment_mode": db.recruitment_mode,
        "default_apportion": db.default_apportion,
    }
    if db.default_geometric_g is not None:
        data["default_geometric_g"] = float(db.default_geometric_g)
    data["comments"] = db.comments
    data["muscles"] = [_muscle_data(m) for m in db.muscles]
    return _dump(
        data,
        "# VM Studio muscle database (docs/file-formats.md). Mass in g, lengths in cm, "
        "PCSA fractions of the whole muscle.\n",
    )


def _remove_leftover_temporaries(folder: Path, name: str, keep: str) -> None:
    """Remove the temporary files that earlier saves of ``name`` left when they were killed (the
    ``.NAME.XXXXXXXX.tmp`` pattern of :func:`atomic_write_text`; nothing else is touched)."""
    pattern = re.compile(re.escape(f".{name}.") + r"[A-Za-z0-9_]{8}\.tmp")
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return
    for entry in entries:
        if entry.name != keep and pattern.fullmatch(entry.name) and entry.is_file(follow_symlinks=False):
            with contextlib.suppress(OSError):
                os.unlink(entry.path)


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically: temporary file in the same folder, fsync, os.replace.

    On any failure the temporary file is removed and an existing ``path`` is left untouched; temporary
    files of earlier saves of the same file that were killed before they could clean up are removed.
    """
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=folder)
    _remove_leftover_temporaries(folder, p.name, Path(tmp).name)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, (p.stat().st_mode & 0o777) if p.exists() else 0o644)
        os.replace(tmp, p)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def save_fiber_db(db: FiberTypeDatabase, path: str | Path | None = None) -> Path:
    """Save atomically to ``path`` (default ``db.path``); sets ``db.path``. Returns the path."""
    target = Path(path) if path is not None else db.path
    if target is None:
        raise ValueError("no file name given for saving the fibre-type database")
    text = dumps_fiber_db(db)  # serialise first: an error here touches no file
    atomic_write_text(target, text)
    db.path = target.resolve()
    return target


def save_muscle_db(db: MuscleDatabase, path: str | Path | None = None) -> Path:
    """Save atomically to ``path`` (default ``db.path``); sets ``db.path``.

    When the linked fibre-type database has a known path, ``fiber_db_path`` is re-derived relative to
    the new location so that the link keeps working after "Save as" into another folder.
    """
    target = Path(path) if path is not None else db.path
    if target is None:
        raise ValueError("no file name given for saving the muscle database")
    previous = db.fiber_db_path
    if db.fiber_db.path is not None:
        rel = os.path.relpath(Path(db.fiber_db.path).resolve(), target.resolve().parent)
        db.fiber_db_path = Path(rel).as_posix()
    try:
        text = dumps_muscle_db(db)
        atomic_write_text(target, text)
    except BaseException:  # a failed save changes nothing, not even the link
        db.fiber_db_path = previous
        raise
    db.path = target.resolve()
    return target


# =============================================================================== clipboard
@dataclass
class ClipboardContent:
    """Parsed VM Studio clipboard: ``kind`` is ``fiber_types`` or ``muscles``."""

    kind: str
    items: list[Any]
    sarcomere_length_um: float | None = None


def dumps_fiber_types(types: Iterable[FiberType], sarcomere_length_um: float | None = None) -> str:
    """Clipboard text carrying whole fibre types with every coefficient (STYLE.md habit 7).

    ``sarcomere_length_um`` of the source database lets the receiver offer the FL rescale (spec 2.1).
    """
    data: dict[str, Any] = {"format": CLIPBOARD_FORMAT, "version": FORMAT_VERSION, "kind": "fiber_types"}
    if sarcomere_length_um is not None:
        data["sarcomere_length_um"] = float(sarcomere_length_um)
    data["items"] = _fiber_types_data(types)
    return _dump(data, "")


def dumps_muscles(muscles: Iterable[Muscle]) -> str:
    """Clipboard text carrying whole muscles (with unit PCSAs and methods)."""
    data = {
        "format": CLIPBOARD_FORMAT,
        "version": FORMAT_VERSION,
        "kind": "muscles",
        "items": [_muscle_data(m) for m in muscles],
    }
    return _dump(data, "")


def loads_clipboard(text: str, fiber_db: FiberTypeDatabase | None = None) -> ClipboardContent:
    """Parse VM Studio clipboard text.

    Raises
    ------
    VMFileError
        If the text is not VM Studio clipboard content (``path`` is None).
    """
    r = _Reader(None)
    d = r.header(_parse_yaml(text, None), CLIPBOARD_FORMAT, "VM Studio clipboard")
    r.check_keys(d, ("format", "version", "kind", "sarcomere_length_um", "items"), "")
    kind = r.choice(d, "kind", "", ("fiber_types", "muscles"))
    items = r.require(d, "items", "")
    if not isinstance(items, list):
        raise r.error(f"items must be a list, got {kind_of(items)}", d, "items", "items", "a list")
    sl = r.number(d, "sarcomere_length_um", "", None)
    if kind == "fiber_types":
        parsed: list[Any] = [
            fiber_type_from_mapping(e, f"items[{i}]", None, items, i)[0] for i, e in enumerate(items)
        ]
    else:
        budget = _UnitBudget()
        parsed = [
            muscle_from_mapping(e, fiber_db, f"items[{i}]", None, items, i, budget=budget)
            for i, e in enumerate(items)
        ]
    return ClipboardContent(kind, parsed, sl)


def loads_fiber_types(text: str) -> list[FiberType]:
    """Fibre types from clipboard text (VMFileError if it carries something else)."""
    content = loads_clipboard(text)
    if content.kind != "fiber_types":
        raise VMFileError(
            f"the clipboard holds {content.kind}, not fibre types",
            None,
            field="kind",
            expected="kind: fiber_types",
        )
    return content.items


def loads_muscles(text: str, fiber_db: FiberTypeDatabase | None = None) -> list[Muscle]:
    """Muscles from clipboard text (VMFileError if it carries something else)."""
    content = loads_clipboard(text, fiber_db)
    if content.kind != "muscles":
        raise VMFileError(
            f"the clipboard holds {content.kind}, not muscles", None, field="kind", expected="kind: muscles"
        )
    return content.items
